# Overlay on scenarios/box_filling.yaml (tests/cells/box_filling_slip.sh): the pads frictionless 10.0–10.5 s.
faults:
  - {kind: grasp_slip, target: arm, start: 10.0, duration: 0.5, magnitude: 0.0}
