name: m
cell: demo
duration: 1
objects:
  - {id: m, kind: marker, size: [0.05, 0.05, 0.001], dictionary: apriltag_36h11, marker_id: 3}
  - {id: n, kind: marker, size: [0.05, 0.04, 0.001], dictionary: aruco_9x9, marker_id: -1}
