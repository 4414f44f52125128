# Overlay on scenarios/box_filling.yaml (tests/cells/box_filling_slip.sh): the pads frictionless 10.0–10.5 s.
faults:
  - {kind: grasp_slip, target: arm, start: 10.0, duration: 0.5, magnitude: 0.0}

params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
