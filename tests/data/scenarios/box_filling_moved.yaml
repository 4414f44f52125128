# Overlay on scenarios/box_filling.yaml + box_filling_no_spares.yaml (tests/cells/box_filling_moved.sh): from 0.5 s
# the co-worker pushes the box 4 cm away from them, turns it by 0.30 rad, and leaves.
human:
  randomize: false   # pinned: the test times what the co-worker does (human.randomize is on when absent)
  script:
    - {action: walk_to, at: 0.5, target: [0.45, 1.0, 0.0], speed: 1.0}
    - {action: enter_zone, zone: bench_front}
    - {action: push_box, object: box, displacement: [0.0, -0.04, 0.0], duration: 1.5}
    - {action: rotate_box, object: box, angle: 0.30, duration: 2.0}
    - {action: leave_zone, zone: bench_front}
    - {action: walk_to, target: [0.45, 1.8, 0.0], speed: 1.0}

params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
