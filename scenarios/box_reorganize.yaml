# box_reorganize.yaml — seed 000's items reorganizing strategy (Alg. 2, Fig. 11).
#
# The same bench, box, cameras and Panda as box_filling.yaml, without the conveyor: three motor shells lie
# uncompacted in the box (as a co-worker left them). The robot picks them from the box one by one and places
# each with Alg. 1 on OG* (the grid of the items it has already reorganized), so that they end up packed from the
# grid's corner and the box has room for more. During the second iteration the co-worker adds a shell to the
# box, as in Fig. 11 step 2, which the robot then reorganizes too.
#
# Units: SI and radians; poses in the world frame (z up) unless `parent` is given.
name: box_reorganize
cell: box_filling
duration: 150.0
seed: 7
timestep: 0.001

robots:
  - id: arm
    model: panda
    base: {xyz: [0.0, 0.0, 0.75], rpy: [0, 0, 0]}
    initial_q: [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]
    control_rate: 1000
    control_mode: torque
    gripper: true
    finger_length: 0.08                  # seed 000 §4: longer fingers; the palm clears the 8 cm rim (docs/box_filling.md)

objects:
  - id: bench
    kind: table
    pose: {xyz: [0.35, 0.15, 0.375]}
    size: [1.1, 0.9, 0.75]
  - id: box
    kind: box
    parent: bench
    pose: {xyz: [0.12, 0.17, 0.415]}     # bench frame: the box's centre, 4 cm above the bench's centre plane top
    size: [0.26, 0.20, 0.08]             # outer; inner 0.25 × 0.19: four by three 6 cm shells
    wall_thickness: 0.005
    mass: 2.0                            # with friction 0.8 it takes ~16 N to slide: more than a place push
    friction: 0.8
  - id: loose1                         # left in the box, uncompacted (world frame)
    kind: item
    shape: cylinder
    pose: {xyz: [0.43, 0.34, 0.781]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: loose2
    kind: item
    shape: cylinder
    pose: {xyz: [0.53, 0.37, 0.781]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: loose3
    kind: item
    shape: cylinder
    pose: {xyz: [0.51, 0.275, 0.781]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: spare1                         # on the bench at the co-worker's edge
    kind: item
    shape: cylinder
    parent: bench
    pose: {xyz: [0.12, 0.40, 0.40]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6

zones:
  - id: bench_front                      # the co-worker's side of the bench
    center: [0.4, 0.95, 1.0]
    size: [1.2, 0.6, 2.0]

sensors:
  - id: joints
    kind: joint_state
    robot: arm
    rate: 1000
    noise: {type: gaussian, stddev: 1.0e-4}
  - id: ee_wrench
    kind: wrench
    robot: arm
    rate: 1000
    bias: [0.4, -0.3, 0.8, 0.0, 0.0, 0.0]
    noise: {type: gaussian, stddev: 0.15}
  - id: top_depth                        # the RGB-D camera above the bench (seed 000 §4), depth part
    kind: depth_camera
    rate: 30
    pose: {xyz: [0.47, -0.08, 1.75], rpy: [3.14159265, 0, 1.57079633]}   # looking down, image width along y
    width: 640                           # the ASUS Xtion's depth stream: 640×480 at 30 Hz (seed 000 §4)
    height: 480
    fov_y: 0.80
    near: 0.3
    far: 2.5
    log_rate: 0.25                       # frames kept in the episode log (the cell gets all 30 Hz): 1 in 4 s
    latency: 0.033                       # one frame (assumed: the seed does not give it); rendered on a second thread
    noise: {type: gaussian, stddev: 0.0015}
    invalid_pixel_fraction: 0.005
  - id: top_grey                         # and its image part
    kind: intensity_camera
    rate: 10
    synced_with: top_depth               # every 3rd depth frame (10.1 Hz), from the same render (one RGB-D sensor)
    pose: {xyz: [0.47, -0.08, 1.75], rpy: [3.14159265, 0, 1.57079633]}
    width: 640
    height: 480
    fov_y: 0.80
    log_rate: 0.25
    latency: 0.05                        # assumed; rendered on the second thread too
    noise: {type: gaussian, stddev: 2.0}

human:
  id: worker
  start: {xyz: [0.45, 1.6, 0.0], rpy: [0, 0, -1.5707963]}
  avatar: {height: 1.75, shoulder_width: 0.42, arm_length: 0.7, mass: 75}
  randomize: false                     # a scripted demonstration of Alg. 2: the spare goes where the script says
  script:
    - {action: walk_to, at: 2.0, target: [0.45, 1.0, 0.0], speed: 1.0}
    - {action: enter_zone, zone: bench_front}
    # As in box_filling.yaml: wait until the arm is 10 cm clear of the box (the hand met the stopped arm in a run
    # without it: 11 contacts at 42-47 s), then place in the box's frame.
    - {action: wait_clear, object: box, at: 40.0, distance: 0.10, timeout: 20}
    - {action: pick_place, object: spare1, target: [-0.09, 0.065, 0.01], relative_to: box, duration: 2.5}
    - {action: reach, target: [0.40, 0.80, 0.95], duration: 1.0}   # the hand back from the box
    - {action: leave_zone, zone: bench_front}
    - {action: walk_to, target: [0.45, 1.8, 0.0], speed: 1.0}
    - {action: stand, duration: 1.0}

bindings:                            # the cell's roles (`cellmate params box_filling`); unbound: the one of its kind
  arm: arm
  wrench: ee_wrench
  box_depth: top_depth
  box_grey: top_grey
  box: box

params:
  # The co-worker from the simulator's skeleton, not seed 001's people pipeline (the default): with the perceived
  # co-worker (people cameras as in box_filling.yaml) seed 7 ended with loose3 on the bench instead of in the box
  # (session 22, not traced yet); this scenario demonstrates Alg. 2 (scenario.box_reorganize_short).
  people_source: oracle
  depth_stride: 2                    # the 640×480 depth frame read at 320×240 (as box_filling.yaml)
  item_diameter: 0.06
  item_height: 0.05
  reorganize: true                       # Alg. 2: pick from the box instead of the conveyor
  adaptive_impedance: true
  k_high: 1400                           # N/m along the motion vector (seed 000 §5)
  k_low: 200                             # N/m across it
  filter_f: 0.005                        # eq. (9) at 1 kHz
  contact_force_z: 3.0                   # N (seed 000 §5)
  place_force: 10.0                      # N, projected on û (seed 000 §5)
