# Overlay on scenarios/box_filling.yaml + box_filling_no_spares.yaml (tests/cells/box_filling_fill_boxes.sh): a box
# of three by two 6 cm shells (outer 0.22 × 0.16 × 0.07 m, inner 0.21 × 0.15: 30 mm of room per axis for the pads)
# turned 0.4 rad on the bench, filled by the robot alone; the camera calibrated exactly (calibration_error 0): with
# the main job's 2 mm / 0.2° draw the last place is out of reach (docs/box_filling.md, session 20).
objects:
  - {id: box, pose: {xyz: [0.10, 0.17, 0.41], rpy: [0, 0, 0.4]}, size: [0.22, 0.16, 0.07]}
sensors:
  - {id: top_depth, calibration_error: [0.0, 0.0]}
  - {id: top_grey, calibration_error: [0.0, 0.0]}
human:
  randomize: false
  script:
    - {action: stand, duration: 1.0}

params:
  people_source: oracle   # seed 000's reactions at pinned phases: the skeleton (the perceived co-worker slows the cycle; box_filling_short tests that path)
