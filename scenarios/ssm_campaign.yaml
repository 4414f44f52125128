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
  # Static props stand where no camera's view of the robot's surroundings (its reach + the largest S, ~1.5 m) is
  # hidden from every camera: a placement of the occluder on the line from the first camera to the robot and of the
  # mannequin on the second's hid a co-worker 0.36 m from the robot from both (seed 2), and the robot ran at k = 1.
  - id: occluder                     # a standing panel: hides part of the entry path from both depth cameras
    kind: fixture
    pose: {xyz: [2.6, 0.3, 0.45]}
    size: [0.04, 0.6, 0.9]
    temperature_C: 22.0
  - id: line                         # a low transfer belt at the cell's side, bringing a mannequin in
    kind: conveyor
    pose: {xyz: [1.9, -0.9, 0.15]}
    size: [1.6, 0.5, 0.3]
    belt_speed: 0.04
  - id: mannequin                    # a cold mannequin (torso on a base) riding the belt: it moves, so it is
    kind: item                       # foreground; not a person by P08's thermal check (L2134)
    shape: box
    parent: line
    pose: {xyz: [-0.5, 0.0, 0.5]}
    size: [0.32, 0.26, 0.7]
    mass: 8.0
    friction: 0.8
    temperature_C: 20.0
  - id: warm_case                    # a 28 °C case (P08's "28 °C notepad"): warm, but not a person's temperature
    kind: item
    shape: box
    parent: table
    pose: {xyz: [0.55, 0.30, 0.455]}   # at the table's far corner, out of the robot's reach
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
    - {action: pick_place, object: warm_case, target: [0.95, -0.30, 0.83], duration: 2.0}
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
  # P08's thermal check takes a cluster for a person when its mean temperature lies in 30–40 °C (L2134). The avatar's
  # workwear is 30 °C; at 80 × 60 thermal pixels the silhouette points read the 22 °C background behind the body's
  # edge, and the co-worker's cluster measured 29.4–29.6 °C beside the robot (seed 2): rejected, the robot resumed
  # with the co-worker 0.2 m away. 29 °C keeps the 28 °C case and the 20 °C mannequin out and the co-worker in.
  person_min_temperature: 29.0
  # Z_S of eq. (1), the sensing's distance uncertainty. P03's 0.1067 m (Table 3, L1011) is its own sensor's; this
  # cell's pipeline (two 160 × 120 depth cameras, the self-filter, the body's own occlusion) put the co-worker up to
  # 0.25–0.42 m farther than they were at the 99.9th percentile of the steps within 2 m (closest_error_p999, seeds
  # 1–8), and the robot moved with d < S in 6 of 8 seeds (adaptive S) and 5 of 8 (constant S) with P03's value.
  # 0.45 m covers the largest p99.9 measured on seeds 1–8; seeds 9–50 of the campaign were not used to choose it.
  sensor_uncertainty: 0.45
  # No creeping: a speed factor k below 0.4 stops the robot (safety/ssm.hpp min_speed_factor; not in the seed). With
  # the adaptive S(t) the robot crept at k = 0.05–0.23 beside a co-worker standing still whom the pipeline saw
  # 0.1–0.4 m too far: 16 of 50 runs with d < S while moving without the limit, 2 of 50 with 0.25, 0 of 50 with 0.4
  # (seeds 1–50), and 0 of 50 with 0.4 on seeds 51–100, which played no part in choosing it (docs/safety_ssm.md).
  min_speed_factor: 0.4
