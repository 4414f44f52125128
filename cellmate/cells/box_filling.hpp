// cellmate/cells/box_filling.hpp — seed 000's box-filling cell: the five modules of its Fig. 4 composed.
//
//   perception (cellmate/perception): conveyor localization (ArUco), box detection (depth), the box's occupancy
//     grid (log-odds Bayes filter, fused over frames), items detection (Hough) for the reorganizing mode;
//   items placing strategy (cellmate/placing): Alg. 1 (start, û), Alg. 2 when reorganizing;
//   adaptive Cartesian impedance (cellmate/control): stiff along û and compliant across it in "Place";
//   trajectory planner (cellmate/planning): point-to-point quintics and contact-detection motions;
//   the pick-and-place FSM of §3.5 (this file).
//
// FSM (seed 000 §3.5, one item per cycle; step() = guards, then one on_<phase>() returning the next phase):
//   pick:  locate_conveyor → approach_pick → descend_pick (contact 3 N along −z) → grasp (off the belt, close) →
//          grasp_settle → lift
//   start: move_to_start (Alg. 1 on the current OG, eq. (10) to the robot frame) → descend_box (contact 3 N)
//   place: relieve → place (contact 10 N projected on û, impedance adapted along û) → release_relieve → release
//          (peg-in-hole: descend_box → release) → retreat → locate_conveyor …
//   holds and faults: hold_full (no free subgrid; from locate_conveyor, approach_pick or lift, the item held or
//          not) → locate_conveyor / move_to_start; back_off → lift / locate_conveyor, or after max_retries
//          aside_approach → aside_descend → aside_open → aside_up → locate_conveyor; yield → lift / locate_conveyor
//   reorganize mode: locate_conveyor → park → detect (Alg. 2 in perceive()) → approach_pick …
// Guards, checked before the phase in this priority order (the first that fires decides the phase to enter):
//   pause (stale wrench; or the lifted item waits for a static box view) → paused, `interrupted` kept for the
//   resume > yield (a hand at the box) → yield > abort (force far above the expected one) → back_off >
//   slip (the held item fell out) → back_off.
// In reorganize mode (seed 000 §3.2 Alg. 2, Fig. 11; `reorganize`), picking from the box replaces the conveyor
// pick: park the arm beside the box (out of the camera's view), items detection (Hough) on the grey image with
// the box detected and static, Alg. 2 on the grid (OG*, the reorganized set), then approach the chosen item with
// the fingers closing along the freest side (the grid under both pads, the item itself excluded), descend to the
// floor (3 N), grasp, lift out, and place it with Alg. 1's start and û on OG* as in fill mode. After the release
// the item's measured final position (the TCP's) replaces its goal in the reorganized set. Two rules Alg. 2 leaves
// open (OG* ignores the items not reorganized yet): an item lying on the goal is picked first (it is moved to
// the goal it already covers), and a start subgrid that overlaps such an item in the real OG falls back to
// placing straight down at the goal (peg-in-hole). Done when every detected item stays reorganized for 10 s.
// Pauses and holds (each logged as an event with its reason):
//   - box not found, or occluded / non-static content (the co-worker's hand in the box): pause, resume when the
//     detection is static again (§3.5);
//   - no free subgrid: hold (at the retreat pose, or with the item above the box) until space appears;
//   - a stale or missing camera frame: wait; after `stale_pause_s`, pause with an event;
//   - the gripper closes on nothing (empty conveyor spot): open, back off, retry;
//   - the item slips out (gripper width collapses while carrying): event, back to the pick;
//   - a contact force far above the expected one: stop the motion, back off, retry the phase;
//   - NaN/Inf/stale joint input: the impedance controller's safe hold (cellmate/control).
// Real time: the perception runs in perceive() (hal::Cell's non-real-time hook, called on new camera frames):
// OpenCV's ArUco and Hough allocate inside (measured 12 099 and 191 operator new per frame). step() — FSM,
// planner, impedance controller — allocates nothing (tests/cells: counted over a simulated run).
// Not a certified safety function (ISO 13849): a design and validation aid beside the robot's own safety.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cellmate/cells/people_safety.hpp"
#include "cellmate/control/cartesian_impedance.hpp"
#include "cellmate/hal/cell_interface.hpp"
#include "cellmate/perception/box_detection.hpp"
#include "cellmate/perception/box_measurement.hpp"
#include "cellmate/perception/conveyor.hpp"
#include "cellmate/perception/grid_items.hpp"
#include "cellmate/perception/items_detection.hpp"
#include "cellmate/perception/layer.hpp"
#include "cellmate/perception/occupancy_grid.hpp"
#include "cellmate/placing/placing.hpp"
#include "cellmate/planning/trajectory_planner.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/robot/robot_model.hpp"
#include "cellmate/safety/force_guard.hpp"
#include "cellmate/safety/grasp_monitor.hpp"
#include "cellmate/safety/separation_monitor.hpp"

namespace cellmate::cells {

struct BoxFillingParams {
  // Items (motor shells, seed 000 §4) and the box.
  double item_diameter_m = 0.06;
  double item_height_m = 0.05;
  double item_mass_kg = 0.0;  ///< compensated while held (the gripper's own mass is in the model's payload)
  /// Seed 000 §3.1: the box's size, its walls and the bench height are measured from the depth frames
  /// (perception::BoxMeasurer, ranges in box_measurer) before anything is planned; the box_* and table_z_m below
  /// are then overwritten by the measurement. false: they are given (a known box) and only the pose is detected.
  bool measure_box = true;
  /// The cell accepts a measurement with all four corners seen and ≥ 85 % of the rim's perimeter (the arm at its
  /// start pose hides part of the box: a partial rim made a 0.34 m box 0.329 m long and 15 mm too low), fused over
  /// 15 frames (0.5 s at 30 Hz).
  perception::BoxMeasurerParams box_measurer = [] {
    perception::BoxMeasurerParams b;
    b.fuse_frames = 15;
    return b;
  }();
  double box_length_m = 0.26, box_width_m = 0.20, box_height_m = 0.08;  ///< outer (given, or measured)
  double box_wall_m = 0.005;
  double table_z_m = 0.75;  ///< world z of the bench top the box stands on (given, or measured)
  // Cameras (scenario sensor ids): a depth and a grey camera at the same place above the bench.
  std::string depth_sensor = "top_depth";
  std::string grey_sensor = "top_grey";
  double stale_image_s = 0.2;  ///< a frame older than this is stale: wait
  double stale_pause_s = 1.0;  ///< stale for longer: pause with an event
  /// The cell's depth processing (box detection, the grid, the layer and grasp-point checks) reads every n-th
  /// pixel along rows and columns (perception::decimated_depth); 1 = every pixel.
  int depth_stride = 1;
  // Conveyor localization (seed 000 §3.1): ArUco marker and the fixed marker-to-grasp transform.
  perception::ConveyorLocalizerParams conveyor;
  /// The grasp point in the marker frame (tool z down); the factory makes conveyor.marker_T_grasp from it. Not given
  /// in the scenario: the factory takes where the conveyor's drawing makes the first item stop
  /// (pick_point_on_conveyor).
  Vec3 grasp_offset_m{-0.08, 0.0, -0.0285};
  // Motions (seed 000 §3.4, §5).
  planning::CartesianLimits limits;  ///< point-to-point
  double approach_height_m = 0.10;   ///< above the grasp / start point
  double contact_speed_m_per_s = 0.03;
  double fast_descent_margin_m = 0.03;  ///< point-to-point down to this above the expected contact, then guarded
  double contact_force_z_N = 3.0;       ///< seed 000 §5: touching the conveyor or the box bottom
  double place_force_N = 10.0;          ///< seed 000 §5: sliding, projected on û
  int landing_probes =
      0;  ///< a high landing is probed (moment → contact side) and moved at most this often (off: docs)
  double landing_shift_m = 0.004;   ///< … by this much away from the contact
  double probe_press_m = 0.004;     ///< … pressed at most this far below where it met something
  double probe_force_N = 5.0;       ///< … and at most this force above the one it landed with (a contact motion)
  double probe_s = 0.25;            ///< … the wrench averaged this long (the moment's noise is 0.15 N·m per sample)
  double items_wait_s = 2.0;        ///< s: a place waits this long at most for the items seen again
  double place_debounce_s = 0.005;  ///< … held this long (a shell's impact on a neighbour peaks for ~1 ms)
  double preload_relief_m = 0.003;  ///< lift after touching the floor, before sliding
  double abort_force_N = 40.0;      ///< far above any expected contact: stop and back off
  double abort_debounce_s = 0.01;   ///< … sustained this long (an impact peak is not an overload)
  bool adaptive_impedance = true;   ///< false: the stiff controller of seed 000 Fig. 10
  control::CartesianImpedanceParams impedance;
  // Gripper.
  double gripper_open_m = 0.08;
  double grasp_settle_s = 0.4;
  double grasp_min_width_m = 0.03;  ///< narrower after closing, or while carrying for `slip_debounce_s`: no item
  /// Wider than the item by more than this after closing: something else is between the pads (measured: a pad that
  /// came down outside the box wall closed on wall + shell at 71 mm, and the lift raised the box; a shell alone
  /// gives 60 mm).
  double grasp_max_extra_m = 0.005;
  double slip_debounce_s = 0.03;
  double release_s = 0.4;
  double force_filter_s = 0.01;   ///< time constant of the low-pass the reported force peaks go through
  double release_extra_m = 0.01;  ///< in the box the fingers open to the item's diameter + this, not fully
  int max_retries = 3;
  /// Fill mode: where a held item that could not be placed in max_retries tries goes (world, the point its bottom
  /// centre is put down on, e.g. a spot on the bench within the arm's reach, outside the box). Without it the cell
  /// counts the failed placement and plans again with the item still held.
  std::optional<Vec3> set_aside;
  // The tool: the gripper's grasp point and what hangs below the flange (from the world model).
  Iso3 flange_T_tcp = Iso3::Identity();
  robot::Inertial payload;
  double resolution_m = 0.01;           ///< occupancy grid (seed 000 §5: 1 cm)
  int grid_min_points = 2;              ///< content points in a cell for an occupied measurement (occupancy_grid.hpp)
  double grid_occupied_fraction = 0.0;  ///< and this share of the cell's points (occupancy_grid.hpp)
  double grid_partial_cell = 1.0;       ///< a far-wall strip this share of a cell wide gets a cell (occupancy_grid.hpp)
  // Conveyor marker: the pick pose is locked after `marker_lock_frames` agreeing detections; later detections
  // that disagree by more than marker_tolerance_m (the arm hiding part of the marker gives poses off by
  // centimetres) are ignored unless `marker_lock_frames` of them agree with each other (the conveyor moved).
  int marker_lock_frames = 5;
  double marker_tolerance_m = 0.01;
  double box_event_debounce_s = 0.5;  ///< "box lost" is logged only after it stays lost this long
  double hand_margin_m = 0.20;  ///< a wrist this close to the box's footprint counts as at the box (it reaches fast)
  /// A wrist this close to the footprint is coming to the box: the arm does not set off for the box, turns back
  /// on its way there, and goes back in only when the hands are farther than this for yield_clear_s.
  double hand_approach_margin_m = 0.35;
  /// The hand must have left the box this long before the robot goes back in. 1 s was shorter than the co-worker's
  /// trip to the bench for the second item of a pair: the arm went back in, met the returning hand and yielded
  /// again, 3 times in 7 s (box_filling_stiff.yaml seed 2: the third time the hand touched the arm).
  double yield_clear_s = 3.0;
  // Speed and separation (after ISO/TS 15066 §5.5.4, simplified; NOT a certified safety function): the
  // separation d is the smallest distance between the tracked co-worker's body capsules and the arm's capsules.
  // Protective distance S_p = v_h (T_r + T_s) + v_r T_r + v_r T_s / 2 + Z_d + Z_r; the path speed scales
  // linearly from 0 at S_p to 1 at S_p + slow_band_m, and stops below S_p (resumes above S_p + resume_margin_m).
  // Computed by cellmate/safety/separation_monitor.hpp (the arm's capsules and a 6 cm sphere at the TCP).
  bool separation_monitoring = true;
  // v_h: the tracked co-worker's speed (ISO/TS 15066 allows the measured one): the fastest of the tracked points
  // over the last `speed_window` tracker frames (10 frames at 30 Hz: 1 cm point noise gives ~0.05 m/s), at
  // least human_speed_floor. A constant 1.6 m/s (ISO 13855) gives S_p ≈ 0.4 m, which stops the arm whenever the
  // co-worker stands at the bench beside the box (measured: stopped 124 of 150 s).
  double human_speed_floor_m_per_s = 0.2;
  int speed_window = 10;
  double reaction_time_s = 0.07;   ///< T_r: 30 Hz tracker + one frame of latency
  double stopping_time_s = 0.15;   ///< T_s: impedance hold from the path speed
  double tracking_error_m = 0.03;  ///< Z_d: tracker noise (1 cm) × 3
  double robot_error_m = 0.01;     ///< Z_r
  double slow_band_m = 0.25;
  double resume_margin_m = 0.05;
  double max_track_age_s = 0.25;  ///< a tracked co-worker older than this is stale: stop (safety/separation_monitor)
  // People (issue 21 §4): where the co-worker is, for the separation and for "a hand at the box".
  //   perceived (default): seed 001's detection pipeline on the bound people cameras (cells/people_safety.hpp:
  //     depth + thermal → clusters → P08's thermal check and simulated detector → tracker → SsmMonitor). The speed
  //     factor is k(d) of P08 (0 below S, 1 above νS) with S of eq. (2) (people_adaptive) or eq. (1); the hands at the
  //     box are the person points within hand_margin_m of its footprint (up to 40 cm above the rim), found per frame;
  //   oracle: the tracked skeleton (the simulator's truth + 1 cm noise) with the capsule monitor above and its wrists.
  // The separation parameters above (human_speed_floor … max_track_age) are the oracle's; the people_* ones the
  // pipeline's.
  PeopleSource people_source = PeopleSource::kPerceived;
  std::string people_depth_sensor, people_depth2_sensor, people_thermal_sensor;  ///< bound roles
  bool people_adaptive = true;                  ///< S(t) of eq. (2) with the fuzzy α; false: eq. (1)
  double people_sensor_uncertainty_m = 0.1067;  ///< Z_S — seed 001 L1011 (P03 Table 3)
  double people_intrusion_m = 0.20;             ///< C — seed 001 L1012
  double people_rated_speed_m_per_s = 1.0;      ///< v_R of eq. (1) (the constant S only)
  int people_stride = 1;                        ///< the people pipeline's pixel stride
  int people_min_cluster_points = 40;           ///< smallest cluster (points at the stride)
  double people_min_temperature_C = 29.0;       ///< the thermal check's lower bound (ssm_campaign's 29 °C)
  double people_max_frame_age_s = 0.15;         ///< a newest people frame older than this: k = 0
  /// Perceived: hand_approach_margin_m for the person points. The cloud has no body parts, and the co-worker's
  /// torso, standing at the bench front, is 0.33 m from the box's far wall (box_filling.yaml): inside the wrists'
  /// 0.35 m, it kept the arm from ever setting off for the box (40 s idle at the start, seed 7).
  double people_hand_approach_margin_m = 0.25;
  double people_nu = 2.0;  ///< ν: k = 1 beyond νS (seed 001 L2351: 2)
  /// Perceived: after a stop, the arm resumes only at d ≥ S + this (the capsule monitor's resume_margin_m; without it
  /// d hovering at S stopped and resumed the arm 17 times in 2 s, seed 7 at 49 s).
  double people_resume_margin_m = 0.05;
  // Reorganize mode (seed 000 Alg. 2): pick from the box instead of the conveyor (no conveyor marker needed).
  bool reorganize = false;
  perception::ItemsDetectorParams items;  ///< Hough items detection on the grey image
  double reorganize_settle_s = 1.0;       ///< parked beside the box this long before detecting (grid settles)
  /// Park pose (world offset from the box's floor centre) while detecting: outside the camera's view of the box
  /// and well inside the arm's reach (a pose between the box and the base folded the Panda's elbow to its limit).
  Vec3 park_offset_m{-0.05, -0.45, 0.25};
  /// Finger closing axis (world, horizontal) of the park pose, and the reference the pick's axis stays within
  /// ±90° of: the Panda's conveyor grasp has its fingers along −y (its wrist mid-range there).
  Vec3 park_finger_axis{0.0, -1.0, 0.0};
  /// The box's floor centre in the cell's layout (world), used only until the box is first detected.
  std::optional<Vec3> box_layout_centre;
  double finger_clearance_m = 0.005;  ///< around each pad's footprint when choosing the finger yaw
  bool goal_finger_yaw = false;       ///< fill mode: turn the held item so the pads close along the goal's freest axis
  /// Fill mode with goal_finger_yaw, a departure from Alg. 1 (0: its start as written): when the start subgrid leaves
  /// the pads no free cells on any closing axis, the start moves (5 mm steps, nearest first) up to this far to where
  /// the item and its pads come down on free cells; none within reach: Alg. 1's start (docs/box_filling.md).
  double start_refine_m = 0.0;
  /// Fill mode with goal_finger_yaw: the pads close along this angle (rad, from the box's length) or the one 90°
  /// from it, whichever is freer at the goal; unset: any of 12 angles by the pads' cost on the grid. π/4 needs the
  /// least wall gap (placing::corner_pad_gap) and fits the pads between square-lattice neighbours.
  std::optional<double> place_finger_angle;
  /// Fill mode, a departure from Alg. 1's one slide (off: as the seed): after the slide along û, a second one along
  /// the box axis û barely moved on, towards the grid's origin side, until contact (at most d/2): items that Alg. 1's
  /// 1 cm goals leave apart close up.
  bool compact_slide = false;
  /// Fill mode with start_refine_m, cellmate's (not in the seed): the start (and a peg-in-hole goal) moved to the
  /// nearest point where the item and its pads are 3 mm clear of the items seen in the box (the items detector's
  /// centres and the grid's unexplained content, exact circles) and of the walls (placing::refine_place), instead of
  /// the grid search above; without a detection yet, the grid search (docs/box_filling.md).
  bool refine_from_items = false;
  /// Fill mode with refine_from_items, cellmate's (not in the seed): when Alg. 1 finds no free subgrid, the first
  /// place in Alg. 1's order where the item and its pads are exact_fallback_clearance_m clear of the items seen and
  /// the walls is a peg-in-hole goal (pockets a few mm wider than the item, or disc-shaped ones, that 1 cm cells do not
  /// show; docs/box_filling.md).
  bool exact_fallback = false;
  double exact_fallback_clearance_m = 0.003;
  /// Fill mode, while holding a full box: a flat surface over the box's content (a sheet laid on a full layer) with
  /// room for an item under the rim becomes the grid's new floor (perception/layer.hpp); layer_frames in a row.
  bool new_layers = true;
  perception::SurfaceParams layer;
  int layer_frames = 15;
  double no_item_event_s = 10.0;  ///< no item at the pick point this long (waiting for one): said once
  double done_after_s = 10.0;     ///< reorganize mode: all reorganized this long: done
  /// Fill mode: a full box held this long ends the run as done; unset: the hold lasts until space appears (the
  /// co-worker takes items out, a new layer) or the scenario ends.
  std::optional<double> max_hold_s;
  /// Experiments only (default 0): added to Alg. 1's goal and start (box grid frame, m) before the motion, so û is
  /// unchanged — a perception error of known size, for seed 000 Fig. 10's "goal estimated beside the gap"
  /// (scripts/box_filling_fig10.sh). |each| ≤ 0.05 m.
  Vec2 place_error_m = Vec2::Zero();
};

}  // namespace cellmate::cells

namespace cellmate::cells {

/// The FSM's phases (box_filling.hpp's diagram). The to_string() text of each is in event texts and tests.
enum class BoxFillingPhase : std::uint8_t {
  kLocateConveyor,
  kApproachPick,
  kDescendPick,
  kGrasp,        ///< off the belt (or the box floor), then the fingers close
  kGraspSettle,  ///< closed for grasp_settle_s, then the width says: an item, nothing, or something wider
  kLift,
  kMoveToStart,
  kDescendBox,
  kProbeLanding,  ///< the held item came down on something: the wrench's moment says where; moved away, down again
  kRelieve,
  kPlace,
  kReleaseRelieve,  ///< after the place: back to the measured position before the fingers open
  kRelease,         ///< the fingers open for release_s
  kRetreat,
  kBackOff,
  kYield,          ///< the co-worker's hand came to the box: out of the box, beside it, until the hand has left
  kAsideApproach,  ///< giving up a held item (max_retries): over the set_aside spot, then fast down near it
  kAsideDescend,   ///< the contact motion onto the spot
  kAsideOpen,      ///< the fingers open for release_s
  kAsideUp,
  kHoldFull,  ///< fill mode: no free subgrid; waits (the item held or not) until Alg. 1 finds room again
  kPark,      ///< reorganize mode: to the park pose beside the box
  kDetect,    ///< reorganize mode: parked; perceive() plans Alg. 2, the pick starts from its plan
  kPaused,    ///< BoxFillingState::Fsm::interrupted is the phase the pause interrupted
};

/// Everything step() and perceive() change (the cell's configuration is const); plain data, read by state().
struct BoxFillingState {
  struct Perception {
    int depth_slot = -1, grey_slot = -1;
    double depth_stamp = -1, grey_stamp = -1;
    bool box_found = false, box_static = false;
    bool box_measured = false;  ///< measure_box: the box's size is known (always true when it is given)
    int measure_frames = 0;     ///< depth frames the measurement took
    Iso3 world_T_grid = Iso3::Identity();
    Iso3 world_T_box = Iso3::Identity();  ///< Σ_B of the box detection
    Iso3 world_T_camera = Iso3::Identity();
    int grid_frames = 0;  ///< static frames fused since the box was found
    std::uint64_t grid_version = 0;
    bool grasp_found = false;
    Iso3 world_T_grasp = Iso3::Identity();
    double grasp_stamp = -1;
    bool marker_locked = false;
    int marker_agree = 0, marker_outliers = 0;
    Iso3 marker_candidate = Iso3::Identity();
    bool box_seen = false;      ///< the box was found at least once (world_T_grid holds its last pose)
    bool box_reported = false;  ///< what the event log last said (found / lost)
    double box_lost_since = -1;
    int item_frames = 0;             ///< consecutive depth frames showing an item at the grasp point
    bool pick_view_blocked = false;  ///< the last frame saw something well above an item top at the pick point
    double no_item_since = -1;       ///< since when no item waits at the grasp point (kLocateConveyor)
    bool no_item_reported = false;
    double layer_z = 0.0;  ///< the current layer's floor above the box floor (m)
    int layer_frames = 0;
  };
  struct Safety {
    double hand_clear_since = -1;  ///< the co-worker's hands away from the box since
    double separation_m = 1e9, protective_m = 0, speed_scale = 1;
    bool ssm_stopped = false;
  };
  struct Fsm {
    BoxFillingPhase phase = BoxFillingPhase::kLocateConveyor;
    BoxFillingPhase interrupted = BoxFillingPhase::kLocateConveyor;  ///< kPaused: the phase the pause interrupted
    BoxFillingPhase resume = BoxFillingPhase::kLocateConveyor;       ///< after a back-off
    double t0 = 0;                                                   ///< the phase's entry time
    const char* pause_reason = "";
    Iso3 hold_pose = Iso3::Identity();  ///< the reference while paused
    /// A condition of the grid, not a phase: Alg. 1 (or Alg. 2) found no free subgrid. Set and cleared by the
    /// planners (also in perceive() when reorganizing); the grid carves and new layers are looked for while set.
    bool holding_full = false;
    double full_since = -1;
    bool done = false;
    bool carrying = false;  ///< a condition (an item between the fingers), read by many phases and guards
    int retries = 0;
    Vec6 bias = Vec6::Zero();
    placing::PlacingOutput placing;
    Vec3 u_world = Vec3::Zero();
    double place_travel = 0;
    /// The fast first part of this phase's descent has run (pre_descend()). Kept a flag: three phases share it
    /// and a phase of its own would rename 'approach pick' / 'move to start pose' in the events and the yield rule.
    bool pre_descended = false;
    /// kApproachPick: the room check above the belt passed / is waiting for a view (logged once). Conditions of
    /// that phase's one motion, reset on entry.
    bool room_checked = false, waiting_room = false;
    double contact_z = 0;  ///< world z of the TCP where the pick descent expects contact
    /// start_refine_m: the pads close along this grid angle (rad), free at the start; unset: chosen at the goal
    /// kPlace's steps: 0 the slide along û; compact_slide: 1 relieving its press, 2 the slide along compact_world.
    int place_step = 0;
    Vec3 compact_world = Vec3::Zero();
    bool place_phi_set = false;
    double place_phi = 0;
    /// Starts where the held item came down on something instead of the floor (grid metres): taken as occupied by
    /// the next plans, until an item is placed.
    std::array<Vec2, 8> blocked_starts{};
    int blocked_count = 0;
    int landing_probes = 0;          ///< kProbeLanding moves of this place (reset by each plan)
    Vec6 probe_sum = Vec6::Zero();   ///< Σ (wrench − bias) over kProbeLanding
    Vec6 probe_bias = Vec6::Zero();  ///< kProbeLanding: the bias of the descent (free air), for the moment
    int probe_n = 0;
    double probe_t0 = 0;
    int release_grid_frames = 0;  ///< grid_frames at the last release
    double tau = 0;               ///< task clock of the planner: advances by speed_scale · dt
    planning::MotionReference ref;
  };
  /// refine_from_items: the items in the box at the last static view with the arm away (grid metres).
  struct SeenItems {
    std::array<Vec2, 64> items{};
    int count = 0;
    bool valid = false;  ///< false after a non-static frame until the next detection
    double stamp = -1;
    int frames = 0;  ///< grey frames since the last detection
  };
  struct Metrics {
    int placed = 0, failed = 0, empty_grasps = 0, wide_grasps = 0, slips = 0, aborts = 0, pauses = 0;
    int set_aside = 0, layers = 0, yields = 0;
    double cycle_start = 0, cycle_sum = 0, cycle_max = 0;
    double max_force = 0, max_force_any = 0, paused_time = 0, full_time = 0;
    double max_force_raw = 0, max_force_any_raw = 0;  ///< unfiltered 1 kHz peaks
    bool was_contact = false;
    double f_contact_lp = 0, f_any_lp = 0;  ///< force_filter_s low-passed |F| (contact: minus the bias)
    int ssm_stops = 0;
    double ssm_stopped_time = 0, min_separation = 1e9;
    std::array<double, 32> cycles{};  ///< the first 32 cycle times, s
    int slots_initial = -1, slots_last = -1;
    int reorganized = 0, reorg_start_fallbacks = 0, blocked_goal_picks = 0;
    int grid_items_added = 0;  ///< the most the grid added to Hough's items in one plan
    int adopted = 0;           ///< items left in place: the walls leave no room for a pad (counted as reorganized)
    int start_moves = 0;       ///< start_refine_m: Alg. 1's starts moved for the pads
    int exact_places = 0;      ///< exact_fallback: places planned where Alg. 1 found no free subgrid
    int high_landings = 0;     ///< the held item met something above the floor at the start: lifted, planned again
  };
  /// Reorganize mode (Alg. 2). perceive() fills the plan while the arm is parked (kDetect); step() consumes it.
  struct Reorganize {
    std::vector<float> og_star;  ///< OG*, sized at create
    placing::ReorganizeState state;
    std::array<Vec2, placing::ReorganizeState::kCapacity> detected{};
    int detected_count = 0;
    int grid_items_last = 0;  ///< items the grid added in the last plan
    double parked_since = -1, stamp = -1;
    bool ready = false;         ///< a plan for step() to take
    int entry = -1;             ///< its entry in `state` (its goal, then its measured final pose)
    Vec2 pick = Vec2::Zero();   ///< grid metres
    Vec3 axis = Vec3::UnitY();  ///< finger closing axis, world
    placing::PlacingOutput placing;
    bool all_reorganized = false;
    double all_reorganized_since = -1;
  };
  struct Overlay {
    std::array<char, 1024> json{};
    std::uint64_t version = 0;
  };
  Perception perception;
  Safety safety;
  Fsm fsm;
  Metrics metrics;
  Reorganize reorg;
  SeenItems seen;
  Overlay overlay;
};

/// The box's inside (m), from its outer size and wall.
inline double inner_length(const BoxFillingParams& p) { return p.box_length_m - 2 * p.box_wall_m; }
inline double inner_width(const BoxFillingParams& p) { return p.box_width_m - 2 * p.box_wall_m; }
/// "A hand at the box": a point in the grid frame (inner bottom corner) within `margin_m` of the box's inside
/// footprint and at most 40 cm above the rim (the wrists of the oracle, the person points when perceived).
inline bool near_box_footprint(const BoxFillingParams& p, const Vec3& grid_point, double margin_m) {
  const Vec3& l = grid_point;
  return l.x() > -margin_m && l.x() < inner_length(p) + margin_m && l.y() > -margin_m &&
         l.y() < inner_width(p) + margin_m && l.z() < p.box_height_m + 0.40;
}

class BoxFillingCell final : public hal::Cell, public SsmSampleSource {
 public:
  /// `model`: the arm with its base (world_T_base); the TCP and payload from `params` are added here.
  static Result<std::unique_ptr<BoxFillingCell>> create(const robot::RobotModel& model, const BoxFillingParams& params);

  void start(const hal::CellInputs& in, hal::CellOutputs& out) override;
  void step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept override;
  /// Box detection, the occupancy grid, the conveyor marker and the item-at-grasp check on new frames.
  void perceive(const hal::CellInputs& in, hal::CellOutputs& out) override;
  std::vector<Metric> metrics() const override;
  /// Fill mode: the box stayed full (no free subgrid) for max_hold_s (unset: never; the hold lasts until space
  /// appears or the scenario ends). Reorganize mode: every item stayed reorganized for done_after_s.
  bool done() const noexcept override { return s_.fsm.done; }
  /// The job could not be done: a bound camera has no image stream, no depth frame ever arrived, or the box was
  /// never found.
  const char* failure() const noexcept override;
  /// people_source perceived: the SSM sample of the last step, for the supervisor (app/supervised_cell.hpp).
  bool ssm_sample(int robot, safety::SsmSample& out) const noexcept override;
  /// Evaluation only (the simulated detector's true box, the perceived-vs-true metrics): never read by the control.
  void set_truth_source(PeopleTruthSource t) { truth_ = std::move(t); }
  /// people_source perceived: the people component (nullptr for the oracle).
  const PeopleSafety* people_safety() const noexcept { return people_ ? &*people_ : nullptr; }

  using Phase = BoxFillingPhase;
  static const char* to_string(Phase p) noexcept;
  Phase phase() const noexcept { return s_.fsm.phase; }
  const BoxFillingState& state() const noexcept { return s_; }

 private:
  /// step()'s inputs, read once per step.
  struct Tick {
    double t = 0, dt = 1e-3;
    bool joints_ok = false, wrench_ok = false;
    Vec6 wrench = Vec6::Zero();  ///< the measured wrench, or the bias when it is not valid
    double force = 0;            ///< |F − bias| (N)
    double width = 0;            ///< the gripper's measured width
    bool ended = false;          ///< the planner's motion ended (after this step's planner advance)
    bool depth_stale = false;
    const char* why = nullptr;  ///< the reason a pause would give (nullptr: none)
    bool waiting_for_box = false;
    bool hand_in_box = false, hand_near_box = false, hand_clear = false;
  };

  /// What the box's size decides: its detector, the grid over its inside, the items detector (its walls).
  struct BoxParts {
    perception::BoxDetector box;
    perception::OccupancyGrid grid;
    perception::ItemsDetector items;
  };
  static Result<BoxParts> make_box_parts(const BoxFillingParams& p);
  BoxFillingCell(const robot::RobotModel& model, const BoxFillingParams& params, BoxParts parts,
                 perception::BoxMeasurer measurer, perception::ConveyorLocalizer conveyor,
                 safety::SeparationMonitor separation, safety::ForceGuard force_guard,
                 safety::GraspMonitor grasp_monitor);
  /// perceive(), measure_box: one depth frame into the measurement; once it settled, the box's size goes into p_
  /// and the box's parts are made for it (allocates, once: perceive() is the non-real-time hook).
  void measure_box(const perception::DepthSpan& depth, const perception::PinholeCamera& cam, hal::CellOutputs& out);
  /// The phase the FSM is in, the interrupted one while paused (what perception, metrics and events refer to).
  Phase active() const noexcept { return s_.fsm.phase == Phase::kPaused ? s_.fsm.interrupted : s_.fsm.phase; }
  void enter(Phase p, double t) noexcept;
  Tick read_inputs(const hal::CellInputs& in) noexcept;
  void force_metrics(const Tick& k) noexcept;
  /// Pause > yield > abort > slip (each guard's monitor steps every tick): the phase to enter, if one fired.
  std::optional<Phase> guards(const Tick& k, hal::CellOutputs& out) noexcept;
  std::optional<Phase> pause_guard(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase resume_from_pause(hal::CellOutputs& out) noexcept;
  std::optional<Phase> yield_guard(const Tick& k, hal::CellOutputs& out) noexcept;
  std::optional<Phase> abort_guard(const Tick& k, bool armed, hal::CellOutputs& out) noexcept;
  std::optional<Phase> slip_guard(const Tick& k, bool armed, hal::CellOutputs& out) noexcept;
  Phase run_phase(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_locate_conveyor(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_park(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_detect(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_hold_full(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_approach_pick(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_descend_pick(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_grasp(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_grasp_settle(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_lift(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_yield(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_move_to_start(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_descend_box(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_probe_landing(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase block_start_and_replan(double above_floor, const char* note, hal::CellOutputs& out) noexcept;
  double rim_clear_z() const noexcept;  ///< TCP height that lifts a held item clear of the rim (approach height above)
  Phase on_relieve(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_place(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_release_relieve(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_release(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_retreat(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_back_off(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_aside_approach(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_aside_descend(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_aside_open(const Tick& k, hal::CellOutputs& out) noexcept;
  Phase on_aside_up(const Tick& k, hal::CellOutputs& out) noexcept;
  /// Reorganize mode: all items reorganized for done_after_s while at the park (or on the way to it): done.
  void check_all_reorganized(double t, hal::CellOutputs& out) noexcept;
  /// Hold and done bookkeeping after the phase ran.
  void hold_bookkeeping(const Tick& k, hal::CellOutputs& out) noexcept;
  void control_and_telemetry(const Tick& k, hal::CellOutputs& out) noexcept;
  void drop_reorganize_entry() noexcept;
  /// Starts the fast part of a descent (once per phase); false when it is done or not needed.
  bool pre_descend(double contact_z) noexcept;
  double release_width() const noexcept;
  Vec3 goal_finger_axis(const Vec2& goal, const Vec2& start, const Vec3& current_axis) const noexcept;
  bool start_p2p(const Iso3& to) noexcept;
  bool start_up(double dz) noexcept;  ///< point-to-point straight up from the reference by dz
  bool start_contact(const Vec3& direction, double force_N, planning::ThresholdMode mode, double travel_m) noexcept;
  /// Separation to the tracked co-worker (m, +inf without a track) and the speed factor it allows.
  void separation(const hal::CellInputs& in, hal::CellOutputs& out) noexcept;
  /// Alg. 1 on the current grid; with `move`, also logs the decision and starts the motion above the start.
  bool plan_place(double t, hal::CellOutputs& out, bool move) noexcept;
  /// start_refine_m: Alg. 1's start moved to where the item and its pads come down on free cells of `og`.
  void refine_start(std::span<const float> og, hal::CellOutputs& out) noexcept;
  /// Every cell under the disc lies in the grid with OP below max_op (0.2: free; 0.65: not occupied).
  bool disc_below(std::span<const float> og, const Vec2& centre, double radius, float max_op) const noexcept;
  /// exact_fallback: plans a peg-in-hole at the clearest place between the items seen; false if none is clear enough.
  bool exact_place(hal::CellOutputs& out) noexcept;
  /// The motion above placing's start (eq. (10) to the robot frame); logs the decision.
  bool go_to_place(double t, hal::CellOutputs& out) noexcept;
  /// Reorganize mode, in perceive(): items detection and Alg. 2 on a new grey frame while parked.
  void plan_reorganize(const hal::ImageView& grey, hal::CellOutputs& out);
  /// The items detector on a grey frame of the detected box (allocates: perceive() only).
  const perception::ItemsDetection& detect_items(const hal::ImageView& grey);
  /// refine_from_items: Hough on the grey frame plus the grid's unexplained content into BoxFillingState::seen.
  void detect_seen_items(const hal::ImageView& grey);
  void refine_start_from_items(hal::CellOutputs& out) noexcept;
  /// The finger closing axis (world, unit, horizontal) whose pads land on the freest cells, open at the pick and
  /// closed at the goal.
  Vec3 free_finger_axis(const Vec2& pick, const Vec2& goal, const Vec3& current_axis, double& cost) const noexcept;
  /// The largest OP under the two pads (+ clearance) of a grasp closing along angle phi (grid frame) at `centre`,
  /// the pads `offset` from it; cells outside the grid are wall (1). `walls_only`: every inside cell counts 0.
  double pad_cost(std::span<const float> og, const Vec2& centre, double offset, double phi,
                  bool walls_only) const noexcept;
  /// The lowest pick pad cost over the 12 closing axes (gripper open), from the grid or from the walls alone.
  double best_pick_cost(const Vec2& pick, bool walls_only) const noexcept;
  Iso3 clear_view_pose() const noexcept;    ///< beside the box, above the rim: the yield and resume pose
  Iso3 pick_standby_pose() const noexcept;  ///< above and upstream of the pick point, out of the camera's way
  bool over_box(const Vec3& world_p, double margin_m) const noexcept;  ///< within the footprint + margin (xy)
  bool arm_in_view() const noexcept;  ///< the tool over the box (5 cm margin) and not at clear_view_pose()
  /// Items that still fit (greedy Alg. 1 on a copy of the grid, each goal then marked occupied).
  int free_item_slots() noexcept;
  void publish_overlay(double t) noexcept;
  const char* task_label() const noexcept;

  // Configuration.
  const robot::RobotModel model_;  // with TCP and payload
  BoxFillingParams p_;             // const but for box_* and table_z_m, which measure_box() writes once
  // The layers (cellmate/control, planning, perception, safety) and their input/output buffers (sized once, out of
  // step(); cin_.q keeps the last valid joint reading, which the controller's safe hold needs).
  control::CartesianImpedance controller_;
  control::CartesianImpedance::Input cin_;
  control::CartesianImpedance::Output cout_;
  planning::TrajectoryPlanner planner_;
  std::vector<float> depth_scratch_;  // the decimated depth frame (depth_stride > 1)
  perception::BoxDetector box_;
  perception::BoxMeasurer measurer_;
  perception::OccupancyGrid grid_;
  perception::ConveyorLocalizer conveyor_;
  perception::ItemsDetector items_;
  perception::GridItemsFinder grid_items_;  // items the grid shows and Hough missed (grid_items.hpp)
  safety::SeparationMonitor separation_monitor_;
  safety::SeparationMonitor::Input sep_in_;
  safety::SeparationMonitor::Output sep_out_;
  safety::ForceGuard force_guard_;
  safety::GraspMonitor grasp_monitor_;
  // People, perceived (people_source): the pipeline, its last output, the box-side flags of its last frame, and the
  // evaluation's truth (metrics, the simulated detector).
  std::optional<PeopleSafety> people_;
  PeopleSafety::Output pso_;
  PeopleTruthSource truth_;
  PeopleTruth truth_buf_;
  bool people_hand_in_box_ = false, people_hand_near_box_ = false;
  double people_unsafe_s_ = 0.0;    ///< time with k = 0 for a reason other than the distance (stale, learning)
  double reduced_s_ = 0.0;          ///< time at a speed scale in (0, 1) (both people sources)
  double people_min_true_m_ = 1e9;  ///< the true avatar–arm distance, least over the people frames (evaluation)
  double people_min_true_moving_m_ = 1e9;  ///< the same while the arm's reference moves (evaluation)
  long people_violation_frames_ = 0;       ///< frames with d_true < S while driven, not yielding (evaluation)
  /// perceive(): the people component on a new frame, and whether a person's points are at the box.
  void people_perceive(const hal::CellInputs& in);
  /// separation() with perceived people: k(d) of the SsmMonitor, the stop and its events.
  void people_separation(const hal::CellInputs& in, hal::CellOutputs& out) noexcept;
  robot::KinematicsData kin_;   // forward kinematics, once per step
  std::vector<float> og_work_;  // scratch for free_item_slots()
  std::vector<float> og_plan_;  // plan_place(): OG with the blocked starts marked
  // State.
  BoxFillingState s_;
};

}  // namespace cellmate::cells
