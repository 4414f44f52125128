# rzeppa_teach.yaml — seed 004 (Cherubini et al. 2016) from scratch: the operator back-drives the LWR along the cage's
# arc three times (§5.2, the admittance as a damper), the cell identifies the arc (eqs. (7)–(9)), replays it by CLIK
# (§5.3, eqs. (2), (21)), builds the nominal trajectory (eqs. (11)–(14)) and assembles the joint on it while the
# operator inserts balls II…VI (§5.1, Fig. 5). (rzeppa.yaml and the others read a stored, synthetic teaching
# instead: scenarios/data/rzeppa_taught.csv; `save_taught_points: FILE` writes this one's.)
#
# The rig (cellmate/sim/rzeppa_rig.hpp, docs/rzeppa_rig.md) is placed as seed 004 §8.1 gives it (L393): the joint
# centre S = [−0.432 −0.421 0.448] m in the robot's base frame, R = 0.241 m; where P lies on the sphere and the arc's
# plane are not given: P 60° above S towards the base, the plane across the base direction (tests/planning/
# test_clik.cpp: one of the two placements of twelve that replay inside the LWR's limits). The base stands on a
# 0.7 m pedestal, so S is at 1.148 m in the world. The cell is told none of this: it finds S, R and the plane.
# The arm starts engaged at P (the operator put it there, L239).
# Validate with: cellmate check scenarios/rzeppa_teach.yaml
name: rzeppa_teach
cell: rzeppa_assembly
duration: 260.0
seed: 1
timestep: 0.001

robots:
  - id: lwr
    model: lwr4
    base: {xyz: [0.0, 0.0, 0.7]}
    initial_q: [0.24435, 0.16140, 0.62217, -1.39043, -0.14063, 1.09775, 0.09345]   # engaged at the true P (IK)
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
      grip: [0.0, 0.05, -0.08]         # the operator holds the housing 8 cm from the centre (at 18 cm, by the wrist,
                                       # the kinematic hand pushed link 7 and drew the housing out of the bore)
      hand_stiffness: 4000             # a firm grip: the arm follows the hand's wobble off the plane, which eq. (7) needs
      balls: [ball2, ball3, ball4, ball5, ball6]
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
    - {action: guide, object: rig, at: 1.0, from: -0.85, to: 0.78, passes: 3, speed: 0.06}
    - {action: reach, target: [-0.80, -0.80, 1.0], speed: 0.8}
    - {action: wait_still, object: rig, distance: 0.002, duration: 1.5, timeout: 200}
    - {action: insert_ball, object: ball2, target: [-0.422, -0.467, 1.105], speed: 0.6}
    - {action: reach, target: [-0.80, -0.80, 1.0], speed: 0.8}
    - {action: wait_still, object: rig, distance: 0.002, duration: 1.5, timeout: 200}
    - {action: insert_ball, object: ball3, target: [-0.422, -0.467, 1.105], speed: 0.6}
    - {action: reach, target: [-0.80, -0.80, 1.0], speed: 0.8}
    - {action: wait_still, object: rig, distance: 0.002, duration: 1.5, timeout: 200}
    - {action: insert_ball, object: ball4, target: [-0.422, -0.467, 1.105], speed: 0.6}
    - {action: reach, target: [-0.80, -0.80, 1.0], speed: 0.8}
    - {action: wait_still, object: rig, distance: 0.002, duration: 1.5, timeout: 200}
    - {action: insert_ball, object: ball5, target: [-0.422, -0.467, 1.105], speed: 0.6}
    - {action: reach, target: [-0.80, -0.80, 1.0], speed: 0.8}
    - {action: wait_still, object: rig, distance: 0.002, duration: 1.5, timeout: 200}
    - {action: insert_ball, object: ball6, target: [-0.422, -0.467, 1.105], speed: 0.6}
    - {action: reach, target: [-0.80, -0.80, 1.0], speed: 0.8}

bindings: {arm: lwr, camera: cam}

params:
  teach_damping: [2000, 2000, 2000, 10, 10, 10]   # the teaching's damper: stiff against the tool, light in rotation
  damping: [2000, 2000, 2000, 20, 20, 20]   # B of eq. (18) against the simulated arm + tool (docs/rzeppa_assembly.md)
  teaching: live
  operator_right: [-0.62, -0.604, 0.5]   # roughly: X of F_S to the operator's right (L253)
  psi_open: -0.85
  psi_close: 0.95                        # beyond the cage's closing stop, so that tau_2b sees the closure (L257)
  payload_mass: 2.0                      # the LWR's load data
  payload_com: [0.0, 0.0, 0.143]
  rotor_inertia: [1.0, 1.0, 0.5, 0.5, 0.25, 0.15, 0.15]   # the drives (the servo armature above)
