# box_filling_fig10.yaml — seed 000 Fig. 10 as a controlled experiment: one placement into a pocket between two
# shells at the box's near wall, from the same start (the same box content, the same shell on the conveyor), with
# the impedance adaptation on; box_filling_fig10_stiff.yaml is the same file with it off. Fig. 10: "Being compliant
# on the y axis makes the robot insert the piece between the two items"; a stiff controller must push its way in.
#
# The pocket: shells A, B and C lie along the wall y_B = 0 (box frame B: the inner bottom corner, x along the
# length), A 5.5 mm from the corner, B and C packed against the far wall (so B cannot give way), a 6.4 cm gap
# between A and B (2 mm clearance a side). Alg. 1 (seed 7, measured) puts the goal at (0.100, 0.070) — the rows
# along the near wall are in its shadow, so the goal is the pocket's mouth — and the start diagonally above A at
# (0.040, 0.130): û = (0.71, −0.71), into the pocket; the slide goes on until the front pad meets the wall.
# The cell's `place_error` param shifts the goal and start by a known amount (a perception error); with 15 mm
# across the pocket the adaptive controller slides the shell in and the stiff one stops at the pocket's mouth
# (ctest scenario.box_filling_fig10). scripts/box_filling_fig10.sh sweeps the error, the gap and the seed for both
# controllers; docs/box_filling.md has the table.
# No co-worker. World frame; the box's inner corner is at (0.345, 0.225), its floor at z = 0.756.
# Keep the two files identical except for `name` and `adaptive_impedance`.
name: box_filling_fig10
cell: box_filling
duration: 40.0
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
  - id: pocket_a                       # box frame x 0.0355 (5.5 mm from the wall), y 0.031: the pocket's left side
    kind: item
    shape: cylinder
    pose: {xyz: [0.3805, 0.256, 0.781]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: pocket_b                       # box frame x 0.1595: the pocket's right side, gap 0.064 to A
    kind: item
    shape: cylinder
    pose: {xyz: [0.5045, 0.256, 0.781]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
  - id: pocket_c                       # box frame x 0.2195, against the far wall: backs B, so B cannot give way
    kind: item
    shape: cylinder
    pose: {xyz: [0.5645, 0.256, 0.781]}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6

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

bindings:                            # the cell's roles (`cellmate params box_filling`); unbound: the one of its kind
  arm: arm
  wrench: ee_wrench
  box_depth: top_depth
  box_grey: top_grey
  box: box
  conveyor: conveyor_marker

params:
  people_source: oracle                 # no co-worker in this experiment: nobody to perceive (no people cameras)
  depth_stride: 2                    # the 640×480 depth frame read at 320×240 (as box_filling.yaml)
  item_diameter: 0.06
  item_height: 0.05
  adaptive_impedance: true
  k_high: 1400                           # N/m along the motion vector (seed 000 §5)
  k_low: 200                             # N/m across it
  filter_f: 0.005                        # eq. (9) at 1 kHz
  contact_force_z: 3.0                   # N (seed 000 §5)
  place_force: 10.0                      # N, projected on û (seed 000 §5)
