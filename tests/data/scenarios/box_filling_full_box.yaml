# Overlay on scenarios/box_filling.yaml + box_filling_no_spares.yaml (tests/cells/box_filling_{resume,layer}.sh): the
# box's first layer full, twelve shells 1 mm apart in a 4 x 3 packing, 0.5 mm off the walls: inner corner at world
# (0.345, 0.225), floor at z = 0.756 (box_filling_fig10.yaml). Row 0 along the near wall (the camera's side), row 2
# the far one.
objects:
  - {id: full_0_0, kind: item, shape: cylinder, pose: {xyz: [0.3755, 0.2555, 0.781]}, radius: 0.03, height: 0.05, mass: 0.15, friction: 0.6}
  - {id: full_0_1, kind: item, shape: cylinder, pose: {xyz: [0.4365, 0.2555, 0.781]}, radius: 0.03, height: 0.05, mass: 0.15, friction: 0.6}
  - {id: full_0_2, kind: item, shape: cylinder, pose: {xyz: [0.4975, 0.2555, 0.781]}, radius: 0.03, height: 0.05, mass: 0.15, friction: 0.6}
  - {id: full_0_3, kind: item, shape: cylinder, pose: {xyz: [0.5585, 0.2555, 0.781]}, radius: 0.03, height: 0.05, mass: 0.15, friction: 0.6}
  - {id: full_1_0, kind: item, shape: cylinder, pose: {xyz: [0.3755, 0.3165, 0.781]}, radius: 0.03, height: 0.05, mass: 0.15, friction: 0.6}
  - {id: full_1_1, kind: item, shape: cylinder, pose: {xyz: [0.4365, 0.3165, 0.781]}, radius: 0.03, height: 0.05, mass: 0.15, friction: 0.6}
  - {id: full_1_2, kind: item, shape: cylinder, pose: {xyz: [0.4975, 0.3165, 0.781]}, radius: 0.03, height: 0.05, mass: 0.15, friction: 0.6}
  - {id: full_1_3, kind: item, shape: cylinder, pose: {xyz: [0.5585, 0.3165, 0.781]}, radius: 0.03, height: 0.05, mass: 0.15, friction: 0.6}
  - {id: full_2_0, kind: item, shape: cylinder, pose: {xyz: [0.3755, 0.3775, 0.781]}, radius: 0.03, height: 0.05, mass: 0.15, friction: 0.6}
  - {id: full_2_1, kind: item, shape: cylinder, pose: {xyz: [0.4365, 0.3775, 0.781]}, radius: 0.03, height: 0.05, mass: 0.15, friction: 0.6}
  - {id: full_2_2, kind: item, shape: cylinder, pose: {xyz: [0.4975, 0.3775, 0.781]}, radius: 0.03, height: 0.05, mass: 0.15, friction: 0.6}
  - {id: full_2_3, kind: item, shape: cylinder, pose: {xyz: [0.5585, 0.3775, 0.781]}, radius: 0.03, height: 0.05, mass: 0.15, friction: 0.6}

params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
