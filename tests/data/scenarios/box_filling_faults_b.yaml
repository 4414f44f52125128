# Overlay on scenarios/box_filling.yaml (tests/cells/box_filling_faults.sh, run B): the depth camera frozen 6–10 s.
faults:
  - {kind: sensor_stale, target: top_depth, start: 6.0, duration: 4.0}

params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
