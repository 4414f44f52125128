# Overlay on scenarios/box_filling.yaml + box_filling_no_spares.yaml (tests/cells/box_filling_fill_boxes.sh): a
# narrow box of four by two 5 cm shells (outer 0.23 × 0.14 × 0.07 m, inner 0.22 × 0.13; its hexagonal packing holds
# no more) turned −0.3 rad, the eight conveyor shells 5 cm across instead of 6 (the cell's item_diameter), filled by
# the robot alone; the camera calibrated exactly, as in box_filling_fill_small.yaml.
objects:
  - {id: box, pose: {xyz: [0.12, 0.16, 0.41], rpy: [0, 0, -0.3]}, size: [0.23, 0.14, 0.07]}
  - {id: shell1, radius: 0.025}
  - {id: shell2, radius: 0.025}
  - {id: shell3, radius: 0.025}
  - {id: shell4, radius: 0.025}
  - {id: shell5, radius: 0.025}
  - {id: shell6, radius: 0.025}
  - {id: shell7, radius: 0.025}
  - {id: shell8, radius: 0.025}
sensors:
  - {id: top_depth, calibration_error: [0.0, 0.0]}
  - {id: top_grey, calibration_error: [0.0, 0.0]}
human:
  randomize: false
  script:
    - {action: stand, duration: 1.0}
params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
  item_diameter: 0.05
  # no grasp_offset: the factory takes the pick point from the conveyor's drawing (pick_point_on_conveyor: the hold
  # zone stops every shell's centre 0.083 m before the marker, whatever its radius)
