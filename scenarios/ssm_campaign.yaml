# ssm_campaign.yaml — seed 001's speed and separation monitoring in a closed loop (issue 21 §5): a Panda repeats a
# cyclic joint path (cell ssm_cycle) while a randomized co-worker enters the cell, works beside the robot (moves a
# warm tool case, pushes a cold mannequin aside, reaches towards the robot, pauses) and leaves. The robot sees people
# only through a depth camera and a thermal camera (P08's rig, L2066) and the detection pipeline; an occluding panel
# hides part of the floor. `scripts/ssm_campaign.sh N` runs it over seeds, adaptive S(t) against the constant S.
#
# The cameras are as small and slow as the pipeline honestly allows: 160 × 120 depth and 80 × 60 thermal at 30 Hz
# (P08's 30 Hz, L2300) with one frame of latency. The first 10 depth frames (0.33 s) learn the background: the
# co-worker starts behind the cameras.
# Validate with: cellmate check scenarios/ssm_campaign.yaml
name: ssm_campaign
cell: ssm_cycle
duration: 32.0
seed: 1
timestep: 0.001

robots:
  - id: arm
    model: panda
    base: {xyz: [0.0, 0.0, 0.75], rpy: [0, 0, 0]}
    initial_q: [0.0, -0.5, 0.0, -2.2, 0.0, 1.7, 0.785]
    control_rate: 1000
    control_mode: torque
    gripper: false

objects:
  - id: table
    kind: table
    pose: {xyz: [0.4, 0.0, 0.375]}
    size: [1.2, 0.8, 0.75]
  - id: occluder                     # a standing panel between the cameras and part of the cell floor
    kind: fixture
    pose: {xyz: [1.55, 1.25, 0.45]}
    size: [0.5, 0.04, 0.9]
    temperature_C: 22.0
  - id: mannequin                    # a cold mannequin on a base: not a person (P08's thermal check, L2134)
    kind: box
    pose: {xyz: [1.5, 0.0, 0.6]}
    size: [0.40, 0.35, 1.2]
    wall_thickness: 0.04
    fixed: false
    mass: 6.0
    friction: 0.5
    temperature_C: 20.0
  - id: warm_case                    # a 28 °C case (P08's "28 °C notepad"): warm, but not a person's temperature
    kind: item
    shape: box
    parent: table
    pose: {xyz: [0.35, 0.32, 0.455]}
    size: [0.16, 0.10, 0.16]
    mass: 0.4
    friction: 0.8
    temperature_C: 28.0

sensors:
  - id: joints
    kind: joint_state
    robot: arm
    rate: 1000
    noise: {type: gaussian, stddev: 1.0e-4}
  - id: depth
    kind: depth_camera
    rate: 30
    pose: {xyz: [2.7, 2.3, 2.3], rpy: [-2.038, 0.0, 2.3086]}   # looking at (0.5, 0.3, 0.8)
    width: 160
    height: 120
    intrinsics: {fx: 120.0, fy: 120.0, cx: 80.0, cy: 60.0}
    near: 0.3
    far: 8.0
    noise: {type: gaussian, stddev: 0.004}
    invalid_pixel_fraction: 0.01
    latency: 0.033
  - id: depth2                       # the robot's side: sees the front of a co-worker who faces the robot
    kind: depth_camera
    rate: 30
    pose: {xyz: [-0.7, -1.0, 2.3], rpy: [-2.0974, 0.0, -0.7266]}   # looking at (0.9, 0.8, 0.9)
    width: 160
    height: 120
    intrinsics: {fx: 120.0, fy: 120.0, cx: 80.0, cy: 60.0}
    near: 0.3
    far: 8.0
    noise: {type: gaussian, stddev: 0.004}
    invalid_pixel_fraction: 0.01
    latency: 0.033
  - id: thermal
    kind: thermal_camera
    rate: 30
    pose: {xyz: [2.7, 2.15, 2.3], rpy: [-2.0518, 0.0, 2.27]}   # beside it, at the same point
    width: 80
    height: 60
    intrinsics: {fx: 60.0, fy: 60.0, cx: 40.0, cy: 30.0}
    noise: {type: gaussian, stddev: 0.1}
    latency: 0.033

human:
  id: worker
  randomize: {at_jitter: 1.0, duration_jitter: 0.3, skip_probability: 0.0}
  start: {xyz: [4.2, -2.5, 0.0], rpy: [0, 0, 2.3]}    # outside both depth cameras' views
  avatar: {height: 1.75, shoulder_width: 0.42, arm_length: 0.7, mass: 75}
  script:
    - {action: walk_to, at: 1.5, target: [1.2, 1.0, 0.0], speed: 1.2,
       randomize: {position_jitter: 0.35, speed_range: [0.8, 1.6]}}
    - {action: push_box, object: mannequin, displacement: [0.25, 0.0, 0.0], duration: 1.2}
    - {action: pick_place, object: warm_case, target: [0.75, -0.25, 0.83], duration: 2.0}
    - {action: reach, target: [0.6, 0.25, 1.0], duration: 1.5, hand: right,
       randomize: {start_jitter: 0.5, position_jitter: 0.15}}
    - {action: stand, duration: 1.5, randomize: {start_jitter: 1.0}}
    - {action: walk_to, target: [0.9, 0.85, 0.0], speed: 1.0,
       randomize: {position_jitter: 0.25, speed_range: [0.5, 1.6]}}
    - {action: reach, target: [0.45, 0.15, 1.1], duration: 1.5, hand: left,
       randomize: {position_jitter: 0.15}}
    - {action: walk_to, target: [4.2, -2.5, 0.0], speed: 1.4,
       randomize: {position_jitter: 0.3, speed_range: [1.0, 1.6]}}
    - {action: stand, duration: 3.0}

bindings: {depth: depth, depth2: depth2, thermal: thermal}

params:
  adaptive: true
