# Overlay on scenarios/box_filling_fig10.yaml and _stiff.yaml (tests/cells/box_filling_fig10.sh): Alg. 1's goal and
# start shifted 15 mm across the pocket.
params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
  place_error: [0.015, 0.0]
