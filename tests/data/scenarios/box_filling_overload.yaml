# Overlay on scenarios/box_filling.yaml (tests/cells/box_filling_overload.sh): the force abort at 5 N (default 40 N).
params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
  abort_force: 5.0
