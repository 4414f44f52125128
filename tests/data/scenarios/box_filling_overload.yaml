# Overlay on scenarios/box_filling.yaml (tests/cells/box_filling_overload.sh): the force abort at 5 N (default 40 N).
params:
  abort_force: 5.0
