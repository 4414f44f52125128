# box_filling.yaml — seed 000's box-filling cell, cellmate's main job.
#
# A Franka Panda on the bench picks motor shells from a moving conveyor (localized by its ArUco marker) and
# places them into a box on the bench with the human-inspired strategy (seed 000 §3.2: put down beside the
# goal, then slide towards it, stiff along the motion and compliant across it). A depth and a grey camera
# above the bench look down at the box and the conveyor's pick end, as the ASUS Xtion of seed 000 §4.
# The co-worker adds two items twice and moves and rotates the box once, as in seed 000 Fig. 9, until the
# box is full.
#
# Units: SI and radians; poses in the world frame (z up) unless `parent` is given.
# The box holds twelve shells (4 × 3); eight come on the conveyor, four to six from the co-worker.
name: box_filling
cell: box_filling
duration: 240.0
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
    size: [0.27, 0.21, 0.08]             # outer; inner 0.26 × 0.20: four by three 6 cm shells, and room for the
                                         # pads: a shell held at 45° needs 6.8 mm to a wall (docs/box_filling.md)
    wall_thickness: 0.005
    mass: 2.0                            # with friction 0.8 it takes ~16 N to slide: more than a place push
    friction: 0.8
  - id: conveyor
    kind: conveyor
    pose: {xyz: [0.0, -0.50, 0.40]}
    size: [1.2, 0.16, 0.80]              # belt top at z = 0.80
    belt_speed: 0.04
    hold_zone: 0.133                     # indexing: a presence sensor at the end stop halts the belt while a
                                         # shell waits there (its centre within 3 mm of the stop), so the next
                                         # ones queue apart inside the rails instead of pushing it sideways
  - id: end_stop                         # the shells queue against it at the pick end
    kind: fixture
    parent: conveyor
    pose: {xyz: [0.55, 0.0, 0.428]}
    size: [0.10, 0.16, 0.05]
  - id: rail_left                        # side guides keep the shells in single file on the belt; they end
    kind: fixture                        # 10 cm before the end stop, so the open fingers reach the first shell
    parent: conveyor
    pose: {xyz: [-0.10, 0.039, 0.425]}
    size: [1.0, 0.008, 0.04]
  - id: rail_right
    kind: fixture
    parent: conveyor
    pose: {xyz: [-0.10, -0.039, 0.425]}
    size: [1.0, 0.008, 0.04]
  - id: conveyor_marker                  # seed 000 §3.1: localizes the pick pose; on top of the end stop
    kind: marker
    parent: conveyor
    pose: {xyz: [0.55, 0.0, 0.4535]}
    size: [0.08, 0.08, 0.001]
    dictionary: aruco_4x4_50
    marker_id: 7
  - id: shell1
    kind: item
    shape: cylinder
    parent: conveyor
    pose: {xyz: [0.44, 0.0, 0.426]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: shell2
    kind: item
    shape: cylinder
    parent: conveyor
    pose: {xyz: [0.31, 0.0, 0.426]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: shell3
    kind: item
    shape: cylinder
    parent: conveyor
    pose: {xyz: [0.18, 0.0, 0.426]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: shell4
    kind: item
    shape: cylinder
    parent: conveyor
    pose: {xyz: [0.05, 0.0, 0.426]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: shell5
    kind: item
    shape: cylinder
    parent: conveyor
    pose: {xyz: [-0.08, 0.0, 0.426]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: shell6
    kind: item
    shape: cylinder
    parent: conveyor
    pose: {xyz: [-0.21, 0.0, 0.426]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: shell7
    kind: item
    shape: cylinder
    parent: conveyor
    pose: {xyz: [-0.34, 0.0, 0.426]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: shell8
    kind: item
    shape: cylinder
    parent: conveyor
    pose: {xyz: [-0.47, 0.0, 0.426]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: spare1                        # on the bench at the co-worker's edge
    kind: item
    shape: cylinder
    parent: bench
    pose: {xyz: [0.12, 0.40, 0.40]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: spare2                        # on the bench at the co-worker's edge
    kind: item
    shape: cylinder
    parent: bench
    pose: {xyz: [0.20, 0.40, 0.40]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: spare3                        # on the bench at the co-worker's edge
    kind: item
    shape: cylinder
    parent: bench
    pose: {xyz: [0.28, 0.40, 0.40]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: spare4                        # on the bench at the co-worker's edge
    kind: item
    shape: cylinder
    parent: bench
    pose: {xyz: [0.36, 0.40, 0.40]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: spare5                        # two more: a skipped pick_place (randomize) leaves the box still fillable;
    kind: item                        # beside the box, off the co-worker's way (at 0.04, 0.40 their arm swept one
    shape: cylinder                   # onto the floor, seed 7)
    parent: bench
    pose: {xyz: [0.44, 0.40, 0.40]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: spare6
    kind: item
    shape: cylinder
    parent: bench
    pose: {xyz: [0.44, 0.32, 0.40]}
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
    calibration_error: [0.002, 0.0035]   # extrinsic calibration, σ per axis: 2 mm, 0.2° (assumed, docs/box_filling.md)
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
    calibration_error: [0.002, 0.0035]   # the same mount as top_depth: the same error (one RGB-D sensor)
  # The co-worker is seen through seed 001's people pipeline (params people_source: perceived, the default): a
  # depth and a thermal camera high at the conveyor's far end, looking across the bench at the co-worker's side, as
  # ssm_campaign.yaml's (P08's 30 Hz, L2300; one frame of latency). The first frames learn the background of the
  # empty cell: the co-worker starts outside the view. From behind the robot (the first place tried) the robot's
  # rest pose hid a strip of the bench while learning; unknown background is foreground, and the strip, revealed
  # when the arm moved, joined the co-worker's cluster 0.26 m from the robot (seed 7, 3.7 s: a false stop).
  - id: people_depth
    kind: depth_camera
    rate: 30
    pose: {xyz: [1.6, -0.9, 2.0], rpy: [-2.0242, 0.0, 0.5948]}   # looking at (0.45, 0.8, 1.0)
    width: 160
    height: 120
    intrinsics: {fx: 120.0, fy: 120.0, cx: 80.0, cy: 60.0}
    near: 0.3
    far: 6.0
    log_rate: 1
    noise: {type: gaussian, stddev: 0.004}
    invalid_pixel_fraction: 0.01
    latency: 0.033
  - id: people_thermal
    kind: thermal_camera
    rate: 30
    pose: {xyz: [1.75, -0.9, 2.0], rpy: [-2.0079, 0.0, 0.6528]}   # beside it, at the same point
    width: 80
    height: 60
    intrinsics: {fx: 45.0, fy: 45.0, cx: 40.0, cy: 30.0}   # wider than the depth camera: it sees every cluster
    log_rate: 1
    noise: {type: gaussian, stddev: 0.1}
    latency: 0.033

human:
  id: worker
  start: {xyz: [1.8, 1.6, 0.0], rpy: [0, 0, -2.72]}   # outside the people cameras' view (they learn the empty cell)
  avatar: {height: 1.75, shoulder_width: 0.42, arm_length: 0.7, mass: 75}
  # Not written: randomize, i.e. the defaults (docs/scenario_reference.md, human randomize): with the seed, every
  # `at` ±3 s, durations ±20 %, each pick_place skipped with p = 0.1, the spares dealt in a random order, places
  # ±1 cm and one of the 2 free places nearest the preferred one, push and turn ±30 %. `randomize: false` runs the
  # script as written.
  script:
    - {action: walk_to, at: 2.0, target: [0.45, 1.0, 0.0], speed: 1.0}
    - {action: enter_zone, zone: bench_front}
    # A co-worker does not put an item where the robot's hand is: they wait (hands at the sides) until the arm is
    # 10 cm clear of the box (at most 20 s). Without this the kinematic avatar's hand met the arm placing in the box
    # (seed 7: an 1103 N impact at 85.4 s). An arm that comes back in while they reach yields to the hand.
    # The places are in the box's frame (relative_to: box, from its centre): the box the robot or the co-worker
    # moved is where they put them (world targets put a shell into the wall once the box had moved 2 cm). With
    # place: free_spot the target is only the preferred place: they put the shell on a free place of the box's
    # 4 × 3 lattice near it, as the box is when they reach (cellmate/sim/human.hpp, FreeSpot).
    - {action: wait_clear, object: box, at: 40.0, distance: 0.10, timeout: 20}
    - {action: pick_place, object: spare1, target: [0.085, 0.065, 0.03], relative_to: box, place: free_spot,
       duration: 2.5}
    - {action: wait_clear, object: box, distance: 0.10, timeout: 20}   # and before reaching in again
    - {action: pick_place, object: spare2, target: [0.025, 0.065, 0.03], relative_to: box, place: free_spot,
       duration: 2.5}
    - {action: reach, target: [0.40, 0.80, 0.95], duration: 1.0}   # the hand back from the box
    - {action: wait_clear, object: box, at: 80.0, distance: 0.10, timeout: 20}
    - {action: pick_place, object: spare3, target: [0.085, 0.005, 0.03], relative_to: box, place: free_spot,
       duration: 2.5}
    - {action: wait_clear, object: box, distance: 0.10, timeout: 20}   # and before reaching in again
    - {action: pick_place, object: spare4, target: [0.025, 0.005, 0.03], relative_to: box, place: free_spot,
       duration: 2.5}
    - {action: reach, target: [0.40, 0.80, 0.95], duration: 1.0}
    # Late top-ups (where the box still has room; none when it is full): with the skips of the randomization the
    # co-worker brings 4–6 shells, the conveyor 8, for the box's 12 places.
    - {action: wait_clear, object: box, at: 100.0, distance: 0.10, timeout: 20}
    - {action: pick_place, object: spare5, target: [-0.085, 0.065, 0.03], relative_to: box, place: free_spot,
       duration: 2.5}
    - {action: wait_clear, object: box, distance: 0.10, timeout: 20}
    - {action: pick_place, object: spare6, target: [-0.085, 0.005, 0.03], relative_to: box, place: free_spot,
       duration: 2.5}
    - {action: reach, target: [0.40, 0.80, 0.95], duration: 1.0}
    # Before touching the box the co-worker waits, hands at the sides, until the arm is 25 cm clear of it for
    # 0.5 s (it leaves for the conveyor each cycle), at most 20 s; then the cell yields to the reaching hand.
    # The push comes from the co-worker's side (away from them, −y): push_box stands behind the box along the
    # displacement, and the former [0.04, 0.03] put that stance on the robot's side, reached through the bench
    # (docs/box_filling.md).
    - {action: wait_clear, object: box, at: 120.0, distance: 0.25, timeout: 20}
    - {action: push_box, object: box, displacement: [0.0, -0.04, 0.0], duration: 1.5}
    - {action: wait_clear, object: box, distance: 0.25, timeout: 20}
    - {action: rotate_box, object: box, angle: 0.30, duration: 2.0}
    - {action: leave_zone, zone: bench_front}
    - {action: walk_to, target: [0.45, 1.8, 0.0], speed: 1.0}
    - {action: stand, duration: 1.0}

bindings:                            # the cell's roles (`cellmate params box_filling`); unbound: the one of its kind
  arm: arm
  wrench: ee_wrench
  box_depth: top_depth
  box_grey: top_grey
  box: box
  conveyor: conveyor_marker
  people_depth: people_depth
  people_thermal: people_thermal

params:
  max_hold: 20.0                     # s: done 20 s after the box is full (unset: hold until space appears or the run ends)
  item_diameter: 0.06
  item_height: 0.05
  depth_stride: 2                    # the 640×480 depth frame read at 320×240 (the detectors need no more; ~4× cheaper)
  goal_finger_yaw: true                  # the held shell turned so that the pads close along the goal's freest axis
  start_refine: 0.02                     # Alg. 1's start moved up to 2 cm where the pads would land on an item
  place_finger_angle: 0.7853981634      # pads across the box's diagonal: 6.8 mm from a wall, between lattice neighbours
  compact_slide: true                    # a second slide along the other box axis closes the gaps of 1 cm goals
  grid_occupied_fraction: 0.5            # a grid cell is content when half its points are (an item shows 6 cells, not 7)
  grid_partial_cell: 0.5                 # the 7 mm strip at the far wall (a 257 mm inside) gets a 26th column
  refine_from_items: true                # the start moved to where item and pads are clearest of the detected items
  exact_fallback: true                   # no free subgrid: the first pocket between the items seen 3 mm clear
  adaptive_impedance: true
  k_high: 1400                           # N/m along the motion vector (seed 000 §5)
  k_low: 200                             # N/m across it
  filter_f: 0.005                        # eq. (9) at 1 kHz
  contact_force_z: 3.0                   # N (seed 000 §5)
  place_force: 10.0                      # N, projected on û (seed 000 §5)
