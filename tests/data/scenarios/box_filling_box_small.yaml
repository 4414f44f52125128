# Overlay on scenarios/box_filling.yaml + box_filling_no_spares.yaml (tests/cells/box_filling_other_boxes.sh): a
# smaller, shallower box (outer 0.21 × 0.15 × 0.07 m), turned 0.4 rad on the bench; the co-worker only watches.
objects:
  - {id: box, pose: {xyz: [0.10, 0.17, 0.41], rpy: [0, 0, 0.4]}, size: [0.21, 0.15, 0.07]}
human:
  randomize: false
  script:
    - {action: stand, duration: 1.0}

params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
