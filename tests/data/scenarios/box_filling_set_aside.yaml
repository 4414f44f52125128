# Overlay on scenarios/box_filling.yaml (tests/cells/box_filling_set_aside.sh): every slide aborts, one retry, then
# the shell is put down on the bench beside the box.
params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
  abort_force: 5.0
  max_retries: 1
  set_aside: [0.20, 0.45, 0.75]
