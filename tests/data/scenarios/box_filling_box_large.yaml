# Overlay on scenarios/box_filling.yaml + box_filling_no_spares.yaml (tests/cells/box_filling_other_boxes.sh): a
# larger, deeper box (outer 0.34 × 0.24 × 0.10 m, walls 6 mm) 5 cm nearer the robot (at 0.17 its far wall lay on the
# camera image's edge); the co-worker only watches.
objects:
  - {id: box, pose: {xyz: [0.14, 0.12, 0.425]}, size: [0.34, 0.24, 0.10], wall_thickness: 0.006}
human:
  randomize: false
  script:
    - {action: stand, duration: 1.0}

params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
