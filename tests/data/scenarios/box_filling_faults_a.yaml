# Overlay on scenarios/box_filling.yaml (tests/cells/box_filling_faults.sh, run A): both cameras black 6–10 s, the
# wrench sensor stale 0.3 s at 17.5 s.
faults:
  - {kind: camera_blackout, target: top_depth, start: 6.0, duration: 4.0}
  - {kind: camera_blackout, target: top_grey, start: 6.0, duration: 4.0}
  - {kind: sensor_stale, target: ee_wrench, start: 17.5, duration: 0.3}

params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
