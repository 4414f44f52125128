# Overlay on box_filling.yaml + box_filling_no_spares.yaml + box_filling_full_box.yaml
# (tests/cells/box_filling_layer.sh): a box 12 cm tall (room for two layers of 5 cm shells), a sheet (22 x 16 cm,
# 4 mm) on the bench that the co-worker lays over the full first layer from 2 s, then they leave.
objects:
  - id: box
    pose: {xyz: [0.12, 0.17, 0.435]}
    size: [0.26, 0.20, 0.12]
  - {id: sheet, kind: item, shape: box, pose: {xyz: [0.62, 0.56, 0.752]}, size: [0.22, 0.16, 0.004], mass: 0.1,
     friction: 0.6}
human:
  randomize: false   # pinned: the test times what the co-worker does (human.randomize is on when absent)
  script:
    - {action: walk_to, at: 0.5, target: [0.45, 1.0, 0.0], speed: 1.0}
    - {action: enter_zone, zone: bench_front}
    - {action: wait_clear, object: box, at: 2.0, distance: 0.10, timeout: 20}
    - {action: pick_place, object: sheet, target: [0.0, 0.0, 0.012], relative_to: box, duration: 3.0}
    - {action: leave_zone, zone: bench_front}
    - {action: walk_to, target: [0.45, 1.8, 0.0], speed: 1.0}

params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
