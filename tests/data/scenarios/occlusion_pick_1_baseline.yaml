# Overlay on scenarios/occlusion_pick_1.yaml (tests/cells/occlusion_pick_scenario.sh): seed 003 §9's baseline.
params:
  method: baseline
