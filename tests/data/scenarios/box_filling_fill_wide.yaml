# Overlay on scenarios/box_filling.yaml + box_filling_no_spares.yaml (tests/cells/box_filling_fill_boxes.sh): a box of
# four by two 6 cm shells (outer 0.27 × 0.16 × 0.07 m, inner 0.26 × 0.15: the main box's 20 mm of room along its
# length, 30 mm across; its hexagonal packing holds no more) turned −0.3 rad and 2 cm nearer the robot, filled by the
# robot alone with the eight conveyor shells; the camera calibrated exactly, as in box_filling_fill_small.yaml.
objects:
  - {id: box, pose: {xyz: [0.12, 0.15, 0.41], rpy: [0, 0, -0.3]}, size: [0.27, 0.16, 0.07]}
sensors:
  - {id: top_depth, calibration_error: [0.0, 0.0]}
  - {id: top_grey, calibration_error: [0.0, 0.0]}
human:
  randomize: false
  script:
    - {action: stand, duration: 1.0}

params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
