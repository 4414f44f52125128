# team_carry.yaml — seed 001 P01 (Lippi & Marino, SYROCO 2018): three mobile manipulators carry one load from the
# picking conveyors to the deposit station while an operator stands by at a base station and then crosses the path.
#
# The three `smart_six_base` (Comau Smart SiX on a holonomic base, seed L377) stand around the load, 120 degrees
# apart, each tool on the load's top face (the start postures are the grasp: one IK solution of the tool 1.0 m in
# front of the base, 1.05 m high, pointing down; `cellmate ik --robot smart_six_base --xyz "1.0 0 1.05"
# --rpy "3.141593 0 3.141593" --seed "0 0 0 0 -1.5708 0 1.5708 0"`, solution 1). The load is a free plate held by
# the three tools (held_by: one connect constraint per tool; summary.json held_items says whether a grip opened).
# The cell's nominal path moves the team centroid 8 m along +x (to `deposit`) in 30 s; the trajectory scaling and,
# when it cannot suffice, the impedance mode keep the team's safety index F >= F_min (F_min from the Appendix for
# k1 = 1 /m, k2 = 1, d_min = 0.5 m). docs/cells/team_carry.md gives the run's figures.
# Validate with: cellmate check scenarios/team_carry.yaml
name: team_carry
cell: team_carry
duration: 75.0
seed: 1
timestep: 0.001

robots:
  - id: r1
    model: smart_six_base
    base: {xyz: [-1.35, 0.0, 0.0], rpy: [0, 0, 0]}
    initial_q: [0.06833, 0.0, 0.0, 0.38744, -1.94284, 0.0, 0.81130, 0.0]
    control_rate: 1000
    control_mode: torque
  - id: r2
    model: smart_six_base
    base: {xyz: [0.675, -1.16914, 0.0], rpy: [0, 0, 2.0943951]}
    initial_q: [0.06833, 0.0, 0.0, 0.38744, -1.94284, 0.0, 0.81130, 0.0]
    control_rate: 1000
    control_mode: torque
  - id: r3
    model: smart_six_base
    base: {xyz: [0.675, 1.16914, 0.0], rpy: [0, 0, -2.0943951]}
    initial_q: [0.06833, 0.0, 0.0, 0.38744, -1.94284, 0.0, 0.81130, 0.0]
    control_rate: 1000
    control_mode: torque

objects:
  - id: ps1                        # picking conveyors PS1, PS2 (seed L388), beside the start
    kind: table
    pose: {xyz: [-0.5, -3.2, 0.45]}
    size: [2.0, 0.6, 0.9]
  - id: ps2
    kind: table
    pose: {xyz: [-0.5, 3.2, 0.45]}
    size: [2.0, 0.6, 0.9]
  - id: deposit_station            # DS: the load ends above it
    kind: table
    pose: {xyz: [8.0, 0.0, 0.45]}
    size: [0.8, 0.8, 0.9]
  - id: load
    kind: item
    shape: box
    pose: {xyz: [0.0, 0.0, 1.03]}
    size: [0.9, 0.9, 0.04]
    mass: 6.0
    held_by: [r1, r2, r3]

sensors:
  - {id: joints1, kind: joint_state, robot: r1, rate: 1000}
  - {id: joints2, kind: joint_state, robot: r2, rate: 1000}
  - {id: joints3, kind: joint_state, robot: r3, rate: 1000}

human:
  randomize: false
  id: operator
  start: {xyz: [9.0, 3.0, 0.0], rpy: [0, 0, 3.14159265]}    # at base station BS1, beside the path
  avatar: {height: 1.75, shoulder_width: 0.42, arm_length: 0.7, mass: 75}
  script:
    - {action: stand, duration: 20.0}                               # stands by at BS1 while the team comes
    - {action: walk_to, target: [7.0, -10.0, 0.0], speed: 1.2}     # crosses the team's path ahead of it
    - {action: walk_to, target: [7.0, -16.0, 0.0], speed: 1.2}     # and leaves
    - {action: stand, duration: 60.0}

params:
  deposit: [8.0, 0.0, 1.05]        # the team centroid's goal (the tools' centroid), m
  path_start: 1.0
  path_duration: 30.0
