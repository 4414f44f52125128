# Overlay on scenarios/box_filling.yaml (tests/cells/box_filling_snatched.sh): the co-worker stands across the belt
# and at 7.5 s takes the first shell off it while the arm comes down to grasp it (session 14: at 4 s, as before, the
# arm was still held by the separation stop and the cell saw the shell gone before grasping: no empty grasp).
human:
  randomize: false   # pinned: the test times what the co-worker does (human.randomize is on when absent)
  id: worker
  start: {xyz: [0.30, -1.05, 0.0], rpy: [0, 0, 1.5707963]}
  avatar: {height: 1.75, shoulder_width: 0.42, arm_length: 0.7, mass: 75}
  script:
    - {action: remove_item, at: 6.5, object: shell1, duration: 1.0}
    - {action: walk_to, target: [0.30, -1.6, 0.0], speed: 1.0}

params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
