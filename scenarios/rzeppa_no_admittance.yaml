# rzeppa_no_admittance.yaml — rzeppa.yaml with the admittance of seed 004 §6 switched off (admittance: false): the
# nominal trajectory alone, replayed by the position-controlled arm, on the arc identified from a live teaching in
# the simulator (data/rzeppa_taught_live.csv: rzeppa_teach.yaml's operator, seed 1; its centre 5.3 mm off the rig's).
# The paper reports blockage as systematic then (L442): here τ_s stops the arm at the first opening and it stays
# blocked. With the admittance, the same taught points assemble five balls (docs/rzeppa_assembly.md); with the
# synthetic teaching of rzeppa.yaml (0.2 mm off) the run without it does not block.
# Validate with: cellmate check scenarios/rzeppa_no_admittance.yaml
name: rzeppa_no_admittance
cell: rzeppa_assembly
duration: 230.0
seed: 1
timestep: 0.001

robots:
  - id: lwr
    model: lwr4
    base: {xyz: [0.0, 0.0, 0.7]}
    initial_q: [0.18568, 0.05154, 0.62582, -1.26724, -0.04692, 1.30907, 0.03028]   # 10 cm out of the tool (IK)
    control_rate: 1000
    control_mode: position
    albedo: 0.15                       # dark links: the hand is the lighter area (L363)
    # The LWR's joint position control with its gravity compensation (docs/rzeppa_rig.md: 37 kN/m at the joint centre)
    servo: {kp: [60000, 60000, 30000, 30000, 15000, 10000, 10000], kv: [300, 300, 150, 150, 60, 40, 40],
            armature: [1.0, 1.0, 0.5, 0.5, 0.25, 0.15, 0.15], gravity_compensation: true}

objects:
  - id: pedestal
    kind: fixture
    pose: {xyz: [0.0, 0.0, 0.35]}
    size: [0.3, 0.3, 0.7]
    albedo: 0.1
  - id: mat                            # the black floor below the tool (L363)
    kind: fixture
    pose: {xyz: [-0.5, -0.5, 0.005]}
    size: [2.5, 2.5, 0.01]
    albedo: 0.04
  - id: rig                            # the true support frame F_S (the cell does not read it)
    kind: rzeppa_rig
    held_by: [lwr]
    mass: 2.0                          # gripper + housing + cage + inner race + ball I
    pose: {xyz: [-0.432, -0.421, 1.148], rpy: [3.141592653589793, -0.5235987755982989, -2.3690894377903575]}
    albedo: 0.12
    rzeppa:
      radius: 0.241                    # seed 004 L393
      grip: [0.0, 0.05, -0.18]         # the operator holds the gripper, 18 cm from the centre towards the flange
      balls: [ball2, ball3, ball4, ball5, ball6, ball7]
  - id: tray
    kind: table
    pose: {xyz: [-0.95, -0.55, 0.45]}
    size: [0.3, 0.3, 0.9]
    albedo: 0.1
  - {id: ball2, kind: item, shape: sphere, radius: 0.0095, mass: 0.03, parent: tray, pose: {xyz: [-0.08, -0.08, 0.46]}, fixed: false, albedo: 0.5}
  - {id: ball3, kind: item, shape: sphere, radius: 0.0095, mass: 0.03, parent: tray, pose: {xyz: [0.0, -0.08, 0.46]}, fixed: false, albedo: 0.5}
  - {id: ball4, kind: item, shape: sphere, radius: 0.0095, mass: 0.03, parent: tray, pose: {xyz: [0.08, -0.08, 0.46]}, fixed: false, albedo: 0.5}
  - {id: ball5, kind: item, shape: sphere, radius: 0.0095, mass: 0.03, parent: tray, pose: {xyz: [-0.04, 0.0, 0.46]}, fixed: false, albedo: 0.5}
  - {id: ball6, kind: item, shape: sphere, radius: 0.0095, mass: 0.03, parent: tray, pose: {xyz: [0.04, 0.0, 0.46]}, fixed: false, albedo: 0.5}
  - {id: ball7, kind: item, shape: sphere, radius: 0.0095, mass: 0.03, parent: tray, pose: {xyz: [0.0, 0.08, 0.46]}, fixed: false, albedo: 0.5}   # a spare

sensors:
  - id: joints
    kind: joint_state
    robot: lwr
    rate: 1000
    noise: {type: gaussian, stddev: 1.0e-5}
  - id: cam                            # over the tool, looking down (§7.2); 1600 px focal: d_m = 300 px is 15 cm at S
    kind: intensity_camera
    rate: 10
    pose: {xyz: [-0.432, -0.421, 1.948], rpy: [3.141592653589793, 0.0, 0.0]}
    width: 1024
    height: 768
    intrinsics: {fx: 1600.0, fy: 1600.0, cx: 512.0, cy: 384.0}
    noise: {type: gaussian, stddev: 2.0}

human:
  id: operator
  start: {xyz: [-0.72, -0.98, 0.0], rpy: [0, 0, 1.05]}
  avatar: {glove_albedo: 0.95}
  randomize: {at_jitter: 0.2, duration_jitter: 0.1, skip_probability: 0.0, shuffle_items: false}
  script:
    - {action: wait_still, object: rig, distance: 0.002, duration: 1.5, timeout: 200}   # the cage stands open
    - {action: insert_ball, object: ball2, target: [-0.422, -0.467, 1.105], speed: 0.6}
    - {action: reach, target: [-0.80, -0.80, 1.0], speed: 0.8}
    - {action: wait_still, object: rig, distance: 0.002, duration: 1.5, timeout: 200}   # the cage stands open
    - {action: insert_ball, object: ball3, target: [-0.422, -0.467, 1.105], speed: 0.6}
    - {action: reach, target: [-0.80, -0.80, 1.0], speed: 0.8}
    - {action: wait_still, object: rig, distance: 0.002, duration: 1.5, timeout: 200}   # the cage stands open
    - {action: insert_ball, object: ball4, target: [-0.422, -0.467, 1.105], speed: 0.6}
    - {action: reach, target: [-0.80, -0.80, 1.0], speed: 0.8}
    - {action: wait_still, object: rig, distance: 0.002, duration: 1.5, timeout: 200}   # the cage stands open
    - {action: insert_ball, object: ball5, target: [-0.422, -0.467, 1.105], speed: 0.6}
    - {action: reach, target: [-0.80, -0.80, 1.0], speed: 0.8}
    - {action: wait_still, object: rig, distance: 0.002, duration: 1.5, timeout: 200}   # the cage stands open
    - {action: insert_ball, object: ball6, target: [-0.422, -0.467, 1.105], speed: 0.6}
    - {action: reach, target: [-0.80, -0.80, 1.0], speed: 0.8}
    - {action: wait_still, object: rig, distance: 0.002, duration: 1.5, timeout: 200}   # the spare, if one fell
    - {action: insert_ball, object: ball7, target: [-0.422, -0.467, 1.105], speed: 0.6}
    - {action: reach, target: [-0.80, -0.80, 1.0], speed: 0.8}

bindings: {arm: lwr, camera: cam}

params:
  admittance: false
  teaching: file
  taught_points: data/rzeppa_taught_live.csv
  damping: [2000, 2000, 2000, 20, 20, 20]   # B of eq. (18) against the simulated arm + tool (docs/rzeppa_assembly.md)
  operator_right: [-0.62, -0.604, 0.5]   # roughly: X of F_S to the operator's right (L253)
  psi_open: -0.85
  psi_close: 0.9                         # beyond the cage's closing stop (0.8), so that tau_2b sees the closure (L257)
  payload_mass: 2.0                      # the LWR's load data
  payload_com: [0.0, 0.0, 0.143]
  rotor_inertia: [1.0, 1.0, 0.5, 0.5, 0.25, 0.15, 0.15]   # the drives (the servo armature above)
