// cellmate/cells/box_filling.hpp — seed 000's box-filling cell: the five modules of its Fig. 4 composed.
//
//   perception (cellmate/perception): conveyor localization (ArUco), box detection (depth), the box's occupancy
//     grid (log-odds Bayes filter, fused over frames), items detection (Hough) for the reorganizing mode;
//   items placing strategy (cellmate/placing): Alg. 1 (start, û), Alg. 2 when reorganizing;
//   adaptive Cartesian impedance (cellmate/control): stiff along û and compliant across it in "Place";
//   trajectory planner (cellmate/planning): point-to-point quintics and contact-detection motions;
//   the pick-and-place FSM of §3.5 (this file).
//
// FSM (seed 000 §3.5, one item per cycle):
//   locate_conveyor → approach_pick → descend_pick (contact 3 N along −z) → grasp → lift →
//   move_to_start (Alg. 1 on the current OG, eq. (10) to the robot frame) → descend_box (contact 3 N) →
//   place (contact 10 N projected on û, impedance adapted along û) → release → retreat → locate_conveyor …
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

#include "cellmate/control/cartesian_impedance.hpp"
#include "cellmate/hal/cell_interface.hpp"
#include "cellmate/perception/box_detection.hpp"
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
  // Items (motor shells, seed 000 §4) and the box (expected dimensions; the detector measures the pose).
  double item_diameter_m = 0.06;
  double item_height_m = 0.05;
  double item_mass_kg = 0.0;  ///< compensated while held (the gripper's own mass is in the model's payload)
  double box_length_m = 0.26, box_width_m = 0.20, box_height_m = 0.08;  ///< outer
  double box_wall_m = 0.005;
  double table_z_m = 0.75;  ///< world z of the bench top the box stands on
  // Cameras (scenario sensor ids): a depth and a grey camera at the same place above the bench.
  std::string depth_sensor = "top_depth";
  std::string grey_sensor = "top_grey";
  double stale_image_s = 0.2;  ///< a frame older than this is stale: wait
  double stale_pause_s = 1.0;  ///< stale for longer: pause with an event
  // Conveyor localization (seed 000 §3.1): ArUco marker and the fixed marker-to-grasp transform.
  perception::ConveyorLocalizerParams conveyor;
  /// The grasp point in the marker frame (tool z down); the factory makes conveyor.marker_T_grasp from it.
  Vec3 grasp_offset_m{-0.08, 0.0, -0.0285};
  // Motions (seed 000 §3.4, §5).
  planning::CartesianLimits limits;  ///< point-to-point
  double approach_height_m = 0.10;   ///< above the grasp / start point
  double contact_speed_m_per_s = 0.03;
  double fast_descent_margin_m = 0.03;  ///< point-to-point down to this above the expected contact, then guarded
  double contact_force_z_N = 3.0;       ///< seed 000 §5: touching the conveyor or the box bottom
  double place_force_N = 10.0;          ///< seed 000 §5: sliding, projected on û
  double preload_relief_m = 0.003;      ///< lift after touching the floor, before sliding
  double abort_force_N = 40.0;          ///< far above any expected contact: stop and back off
  double abort_debounce_s = 0.01;       ///< … sustained this long (an impact peak is not an overload)
  bool adaptive_impedance = true;       ///< false: the stiff controller of seed 000 Fig. 10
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
  double resolution_m = 0.01;  ///< occupancy grid (seed 000 §5: 1 cm)
  int grid_min_points = 2;     ///< content points in a cell for an occupied measurement (occupancy_grid.hpp)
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

class BoxFillingCell final : public hal::Cell {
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
  bool done() const noexcept override { return done_; }
  /// The job could not be done: a bound camera has no image stream, no depth frame ever arrived, or the box was
  /// never found.
  const char* failure() const noexcept override;

  enum class Phase : std::uint8_t {
    kLocateConveyor,
    kApproachPick,
    kDescendPick,
    kGrasp,
    kLift,
    kMoveToStart,
    kDescendBox,
    kRelieve,
    kPlace,
    kRelease,
    kRetreat,
    kBackOff,
    kYield,     ///< the co-worker's hand came to the box: out of the box, beside it, until the hand has left
    kSetAside,  ///< giving up a held item (max_retries): down on the set_aside spot, released, up again
  };
  static const char* to_string(Phase p) noexcept;
  Phase phase() const noexcept { return phase_; }

 private:
  BoxFillingCell(const robot::RobotModel& model, const BoxFillingParams& params, perception::BoxDetector box,
                 perception::OccupancyGrid grid, perception::ConveyorLocalizer conveyor,
                 perception::ItemsDetector items, safety::SeparationMonitor separation, safety::ForceGuard force_guard,
                 safety::GraspMonitor grasp_monitor);
  void enter(Phase p, double t) noexcept;
  void drop_reorganize_entry() noexcept;
  /// Starts the fast part of a descent (once per phase); false when it is done or not needed.
  bool pre_descend(double contact_z) noexcept;
  double release_width() const noexcept;
  Vec3 goal_finger_axis(const Vec2& goal, const Vec2& start, const Vec3& current_axis) const noexcept;
  bool start_p2p(const Iso3& to) noexcept;
  bool start_contact(const Vec3& direction, double force_N, planning::ThresholdMode mode, double travel_m) noexcept;
  /// Separation to the tracked co-worker (m, +inf without a track) and the speed factor it allows.
  void separation(const hal::CellInputs& in, hal::CellOutputs& out) noexcept;
  /// Alg. 1 on the current grid; with `move`, also logs the decision and starts the motion above the start.
  bool plan_place(double t, hal::CellOutputs& out, bool move) noexcept;
  /// The motion above placing_'s start (eq. (10) to the robot frame); logs the decision.
  bool go_to_place(double t, hal::CellOutputs& out) noexcept;
  /// Reorganize mode, in perceive(): items detection and Alg. 2 on a new grey frame while parked.
  void plan_reorganize(const hal::ImageView& grey, hal::CellOutputs& out);
  /// The finger closing axis (world, unit, horizontal) whose pads land on the freest cells, open at the pick and
  /// closed at the goal.
  Vec3 free_finger_axis(const Vec2& pick, const Vec2& goal, const Vec3& current_axis, double& cost) const noexcept;
  /// The largest OP under the two pads (+ clearance) of a grasp closing along angle phi (grid frame) at `centre`,
  /// the pads `offset` from it; cells outside the grid are wall (1). `walls_only`: every inside cell counts 0.
  double pad_cost(std::span<const float> og, const Vec2& centre, double offset, double phi,
                  bool walls_only) const noexcept;
  /// The lowest pick pad cost over the 12 closing axes (gripper open), from the grid or from the walls alone.
  double best_pick_cost(const Vec2& pick, bool walls_only) const noexcept;
  /// Items that still fit (greedy Alg. 1 on a copy of the grid, each goal then marked occupied).
  Iso3 clear_view_pose() const noexcept;    ///< beside the box, above the rim: the yield and resume pose
  Iso3 pick_standby_pose() const noexcept;  ///< above and upstream of the pick point, out of the camera's way
  bool over_box(const Vec3& world_p, double margin_m) const noexcept;  ///< within the footprint + margin (xy)
  int free_item_slots() noexcept;
  void publish_overlay(double t) noexcept;
  const char* task_label() const noexcept;

  robot::RobotModel model_;  // with TCP and payload
  BoxFillingParams p_;
  control::CartesianImpedance controller_;
  control::CartesianImpedance::Input cin_;
  control::CartesianImpedance::Output cout_;
  planning::TrajectoryPlanner planner_;
  planning::MotionReference ref_;
  perception::BoxDetector box_;
  perception::OccupancyGrid grid_;
  perception::ConveyorLocalizer conveyor_;
  perception::ItemsDetector items_;
  int depth_slot_ = -1, grey_slot_ = -1;
  double depth_stamp_ = -1, grey_stamp_ = -1;

  // Perception state.
  bool box_found_ = false, box_static_ = false;
  Iso3 world_T_grid_ = Iso3::Identity();
  Iso3 world_T_box_ = Iso3::Identity();  // Σ_B of the box detection
  Iso3 world_T_camera_ = Iso3::Identity();
  int grid_frames_ = 0;  // static frames fused since the box was found
  std::uint64_t grid_version_ = 0;
  bool grasp_found_ = false;
  Iso3 world_T_grasp_ = Iso3::Identity();
  double grasp_stamp_ = -1;
  bool marker_locked_ = false;
  int marker_agree_ = 0, marker_outliers_ = 0;
  Iso3 marker_candidate_ = Iso3::Identity();
  bool box_seen_ = false;      // the box was found at least once (world_T_grid_ holds its last pose)
  bool box_reported_ = false;  // what the event log last said (found / lost)
  double box_lost_since_ = -1;
  // The safety layer: separation and speed scaling, the overload abort, the slip check (cellmate/safety).
  safety::SeparationMonitor separation_monitor_;
  safety::SeparationMonitor::Input sep_in_;
  safety::SeparationMonitor::Output sep_out_;
  safety::ForceGuard force_guard_;
  safety::GraspMonitor grasp_monitor_;
  double hand_clear_since_ = -1;  // the co-worker's hands away from the box since
  int yields_ = 0;                // carrying with the fingers narrower than grasp_min_width_m since
  // Speed and separation.
  robot::KinematicsData kin_;
  double tau_ = 0;  // task clock of the planner: advances by speed_scale_ · dt
  double separation_m_ = 1e9, protective_m_ = 0, speed_scale_ = 1;
  bool ssm_stopped_ = false;
  int item_frames_ = 0;             // consecutive depth frames showing an item at the grasp point
  bool pick_view_blocked_ = false;  // the last frame saw something well above an item top at the pick point
  double no_item_since_ = -1;       // since when no item waits at the grasp point (kLocateConveyor)
  bool no_item_reported_ = false;
  double layer_z_ = 0.0;  // the current layer's floor above the box floor (m)
  int layer_frames_ = 0;
  int layers_ = 0;
  int aside_step_ = 0;  // kSetAside: 0 to above the spot, 1 down, 2 contact, 3 open, 4 up
  int set_aside_count_ = 0;
  bool closing_ = false;

  // FSM.
  Phase phase_ = Phase::kLocateConveyor;
  Phase resume_ = Phase::kLocateConveyor;  // after a back-off
  double phase_t0_ = 0;
  bool paused_ = false;
  const char* pause_reason_ = "";
  bool holding_full_ = false;
  double full_since_ = -1;
  bool done_ = false;
  bool carrying_ = false;
  int retries_ = 0;
  Iso3 hold_pose_ = Iso3::Identity();  // the reference while paused
  Vec6 bias_ = Vec6::Zero();
  placing::PlacingOutput placing_;
  Vec3 u_world_ = Vec3::Zero();
  double place_travel_ = 0;
  std::array<char, 1024> overlay_{};
  std::uint64_t overlay_version_ = 0;

  // Metrics.
  int placed_ = 0, failed_ = 0, empty_grasps_ = 0, slips_ = 0, aborts_ = 0, pauses_ = 0;
  double cycle_start_ = 0, cycle_sum_ = 0, cycle_max_ = 0;
  double max_force_ = 0, max_force_any_ = 0, paused_time_ = 0, full_time_ = 0;
  double max_force_raw_ = 0, max_force_any_raw_ = 0;  // unfiltered 1 kHz peaks
  bool was_contact_ = false;
  double f_contact_lp_ = 0, f_any_lp_ = 0;  // force_filter_s low-passed |F| (contact: minus the bias)
  int ssm_stops_ = 0;
  double ssm_stopped_time_ = 0, min_separation_ = 1e9;
  std::array<double, 32> cycles_{};  // the first 32 cycle times, s
  int slots_initial_ = -1, slots_last_ = -1;

  // Reorganize mode (Alg. 2). perceive() fills the plan while the arm is parked; step() consumes it.
  std::vector<float> og_star_;  // OG*, sized at create
  std::vector<float> og_work_;  // scratch for free_item_slots()
  placing::ReorganizeState reorg_state_;
  std::array<Vec2, placing::ReorganizeState::kCapacity> detected_{};
  int detected_count_ = 0;
  perception::GridItemsFinder grid_items_;  // items the grid shows and Hough missed (grid_items.hpp)
  int grid_items_added_ = 0;                // the most in one plan
  int grid_items_last_ = 0;                 // in the last plan
  bool parked_ = false;                     // the arm went to the park pose beside the box in this kLocateConveyor
  double parked_since_ = -1, reorg_stamp_ = -1;
  bool reorg_ready_ = false;         // a plan for step() to take
  int reorg_entry_ = -1;             // its entry in reorg_state_ (its goal, then its measured final pose)
  Vec2 reorg_pick_ = Vec2::Zero();   // grid metres
  Vec3 reorg_axis_ = Vec3::UnitY();  // finger closing axis, world
  placing::PlacingOutput reorg_placing_;
  bool all_reorganized_ = false;
  double all_reorganized_since_ = -1;
  int reorganized_ = 0, reorg_start_fallbacks_ = 0, blocked_goal_picks_ = 0;
  int release_grid_frames_ = 0;  // grid_frames_ at the last release
  bool pre_descended_ = false;   // the fast part of this phase's descent has run
  bool room_checked_ = false;    // above the belt: Alg. 1 found room on a grid fused after the last release
  bool release_open_ = true;     // kRelease: the fingers were told to open (after relieving the place's press)
  bool waiting_room_ = false;    // above the belt, waiting for a view of the box (logged once)
  double contact_z_ = 0;         // world z of the TCP where the pick descent expects contact
  int adopted_ = 0;              // items left in place: the walls leave no room for a pad (counted as reorganized)
  int wide_grasps_ = 0;          // grasps that closed wider than the item (a wall or a second item between the pads)
};

}  // namespace cellmate::cells
