# Overlay on box_filling.yaml + box_filling_no_spares.yaml + box_filling_full_box.yaml
# (tests/cells/box_filling_resume.sh): from 6 s the co-worker takes the two middle shells of the far row out onto the
# bench beside the box, then leaves.
human:
  randomize: false   # pinned: the test times what the co-worker does (human.randomize is on when absent)
  script:
    - {action: walk_to, at: 0.5, target: [0.45, 1.0, 0.0], speed: 1.0}
    - {action: enter_zone, zone: bench_front}
    - {action: wait_clear, object: box, at: 6.0, distance: 0.10, timeout: 20}
    - {action: remove_item, object: full_2_1, target: [0.62, 0.55, 0.78], duration: 2.0}
    - {action: wait_clear, object: box, distance: 0.10, timeout: 20}
    - {action: remove_item, object: full_2_2, target: [0.70, 0.55, 0.78], duration: 2.0}
    - {action: leave_zone, zone: bench_front}
    - {action: walk_to, target: [0.45, 1.8, 0.0], speed: 1.0}

params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
