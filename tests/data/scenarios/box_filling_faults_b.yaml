# Overlay on scenarios/box_filling.yaml (tests/cells/box_filling_faults.sh, run B): the depth camera frozen 6–10 s.
faults:
  - {kind: sensor_stale, target: top_depth, start: 6.0, duration: 4.0}
