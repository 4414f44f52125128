// cellmate/sim/human.hpp — a simulated human co-worker: a kinematic avatar of capsules (MuJoCo mocap bodies),
// its ground-truth skeleton and ergonomic posture, and the executor of the scenario's human script.
//
// Frames and units: world frame, z up, floor at z = 0; SI units (m, s, m/s) and radians. The avatar's body
// frame ("heading frame") sits on the floor below the pelvis with x forward, y to the avatar's left, z up; its
// yaw is the heading (0 faces world +x).
//
// Avatar: one mocap body per segment, each holding one capsule (the head a sphere) with contype/conaffinity 1.
// Mocap bodies are kinematic: MuJoCo moves them where update() puts them and never integrates them, so a hand
// pushes a free box or knocks an item over through ordinary contacts but is itself never pushed. MuJoCo skips
// contacts between two bodies welded to the world (mocap and static bodies alike), so the avatar neither
// collides with itself nor with the floor or fixed tables.
//
// Behaviour: HumanBehaviour turns the script into a timeline once (randomization drawn from Rng(seed): each
// action's own `randomize`, and the script-wide io::CoworkerRandomization — on unless the scenario says
// `randomize: false` — in a fork of it; see TimelineEntry), then
// update(t) poses the avatar for simulated time t and performs the interactions (grasp/carry/release, pushes).
// update() never allocates after create() + bind(): all storage (phase queue, events, labels) is reserved up
// front (checked in tests/sim/test_human.cpp with mallinfo2).
//
// Speed limit: the pelvis and both hands never move faster than max_speed() (2 m/s, the human approach speed
// ISO 13855 / ISO/TS 15066 assume), by construction of every motion phase (see human.cpp); a
// human_speed_override fault replaces the limit and the speeds through set_speed_override(). (A hand following
// a moving item, e.g. on a conveyor, adds the item's speed.)
//
// Timing: an action with start_s ≥ 0 starts at start_s (+ jitter) or when the previous action ends, whichever
// is later; start_s < 0 starts when the previous one ends (+ a non-negative jitter delay). Durations of the
// motions are fixed when each stage begins, from the avatar's exact state and the objects' positions then, so
// relative start times are known only at run time (action_start()); the randomized parts are fixed in
// timeline() at create().
//
// Actions (hand: "left"/"right"; "hand point" = HumanJoint::kHandL/R):
//  walk_to / enter_zone: arms stowed (hanging, or the carry pose when holding an item) and trunk upright, turn
//    in place (min-jerk, ≤ 2 rad/s) to face the target, walk a straight line at `speed` (or distance/duration
//    when duration > 0), ending facing the direction of travel. Gait: step 0.7 m, pelvis bob, arm swing, with
//    amplitudes reduced as the speed nears the cap. No obstacle avoidance. enter_zone goes to the zone centre
//    (xy); leave_zone walks to the nearest side of the zone's footprint + 0.3 m (nothing if already outside).
//  reach: stand (turn, and step at 1 m/s only if needed) so the target is ahead of that shoulder, lean the
//    trunk up to 1 rad if needed, and move the hand point to the target over max(duration, speed-limited time)
//    on straight min-jerk paths via a point 10 cm above it, then down (arms stowed before walking lift 10 cm
//    first): hands go into and out of boxes over their walls, not through them. Analytic
//    two-link IK, elbow pole down/out/back. Targets out of reach (e.g. the floor, 3 m up) are clamped to the
//    reachable sphere and counted (clamped_reaches(), event "reach clamped…").
//  pick_place / remove_item / insert_ball: hand above the item's top (tracking it), grasp, lift clear of any
//    open box the item is in (≥ 10 cm), carry (walking in the carry pose if the target is out of reach), release
//    with the item's centre at the target (remove_item without target: 0.5 m beside the avatar at hip height),
//    retreat 8 cm up. duration > 0 is split evenly between reaching the item and placing it. pick_place with
//    `relative_to: OBJECT`: the target is in that object's frame, read when the item is carried there (a box
//    that was moved meanwhile). `place: free_spot`: a free place of that box instead (FreeSpot below); a pick_place
//    the randomization skips ends at once (event "skipped (randomize): …"), the item left where it is.
//  push_box: stand behind the box along the displacement, hand to its side, push by |displacement| + 1 cm
//    (the stand-off) over `duration` through contact, retreat. rotate_box: push the face towards the human near
//    one end (lever 0.7 of the half width), re-measuring and pushing again up to 4 times.
//  hand_near: hand point to `distance` from the object's origin, towards the shoulder; hold for duration.
//  stand: hold the current pose for duration.
//  wait_clear: stow the arms and stand upright, then wait until every robot link keeps more than `distance` from
//    the watched region — the object's box (its oriented bounding box: footprint × height, from the body's pose
//    now) or the point `target` — continuously for kWaitClearSettle_s (0.5 s: a robot that only passes by does
//    not end the wait), or until `timeout` s after the wait began (then event "wait_clear timed out …" and the
//    script goes on). The robots are seen through RobotClearance (ground truth the Simulation provides: the
//    co-worker's own eyes); without one, nothing is in the way and the wait ends after the settle time. The
//    wait keeps the hands at the sides, away from the region: a cell that yields to a hand at the box is not
//    prompted by the waiting co-worker, so the wait ends when the robot leaves by itself (box_filling: when it
//    goes to the conveyor), else at the timeout — after which the co-worker's reach is the robot's cue to yield.
//  wait_still: arms stowed, wait until the object's origin (a rzeppa_rig's: its housing body, the part the robot
//    moves) has stayed within `distance` of where it is now over the last `duration` s (1 s when not given),
//    sampled every max(10 ms, duration / 200), or until `timeout` s (event "wait_still timed out …").
//  guide (seed 004 §5.2 teaching): the hand goes to the rig's grasp point G at ψ = 0 on its TRUE arc (G(ψ) = S +
//    W_R_S Rx(ψ) Ry(β) grip, RzeppaSpec::grip, the flange's arc pose of seed L261), then sweeps ψ 0 → from, then
//    `passes` traversals between from and to, then → 0, each leg a raised cosine in time at the mean flange speed
//    `speed` along the arc (ψ̇ = speed / R on average), with the off-plane wobble β(t) = 0.1 (0.6 sin(2π 0.23 t +
//    φ1) + 0.4 sin(2π 0.61 t + φ2)) rad and a 0.5 mm, 9 Hz tremor per axis (random phases from the seed), as
//    planning::simulate_teaching; holds G(0) for 0.5 s, then lets go (guiding() false) and draws the hand 0.3 m
//    back towards the body. The force on the housing is the rig's (rzeppa_rig.hpp: a spring from the hand to G
//    while guiding()): the hand is kinematic, the robot follows only through its own control.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/sim/appearance.hpp"

struct mjModel_;
struct mjData_;

namespace cellmate::sim {

enum Side : int { kLeft = 0, kRight = 1 };

/// Skeleton joints (ground truth for perception and ergonomics). Left/right are the avatar's own.
enum class HumanJoint : int {
  kPelvis,  ///< mid-pelvis (lumbo-sacral region), the trunk's pivot
  kSpine,   ///< mid-chest on the trunk line (≈ T8)
  kNeck,    ///< base of the neck (≈ C7)
  kHead,    ///< head centre (≈ eye level)
  kShoulderL,
  kShoulderR,
  kElbowL,
  kElbowR,
  kWristL,
  kWristR,
  kHandL,  ///< hand point: centre of the hand capsule's distal cap (≈ knuckles); what reaches and grasps
  kHandR,
  kHipL,
  kHipR,
  kKneeL,
  kKneeR,
  kAnkleL,
  kAnkleR,
  kToeL,
  kToeR,
  kCount
};
inline constexpr int kHumanJointCount = static_cast<int>(HumanJoint::kCount);
const char* to_string(HumanJoint j) noexcept;

/// Joint positions in the world frame (m).
struct Skeleton {
  std::array<Vec3, kHumanJointCount> p{};
  Vec3& operator[](HumanJoint j) noexcept { return p[static_cast<std::size_t>(j)]; }
  const Vec3& operator[](HumanJoint j) const noexcept { return p[static_cast<std::size_t>(j)]; }
};

/// Body segments, one mocap body + one geom each.
enum class HumanSegment : int {
  kTorso,      ///< pelvis → neck
  kShoulders,  ///< shoulder girdle, shoulder L → R
  kHips,       ///< pelvic girdle, hip L → R
  kHead,       ///< sphere at the head centre
  kUpperArmL,
  kUpperArmR,
  kForearmL,
  kForearmR,
  kHandL,  ///< wrist → hand point
  kHandR,
  kThighL,
  kThighR,
  kShankL,
  kShankR,
  kFootL,  ///< ankle → toe
  kFootR,
  kCount
};
inline constexpr int kHumanSegmentCount = static_cast<int>(HumanSegment::kCount);
const char* to_string(HumanSegment s) noexcept;

/// Ergonomic angles (rad) derived from a skeleton (see posture()). The trunk frame has z from pelvis to neck,
/// y from the right hip to the left hip (made orthogonal), x = y × z forward.
struct ArmPosture {
  double shoulder_flexion = 0;    ///< upper arm projected on the trunk's sagittal plane, from hanging down (0) to
                                  ///< forward (+π/2) / backward (−, extension)
  double shoulder_abduction = 0;  ///< upper arm projected on the frontal plane, from down (0) to outward (+π/2)
  double elbow_flexion = 0;       ///< angle between upper arm and forearm; 0 straight
};
struct Posture {
  double trunk_flexion = 0;              ///< trunk vs world vertical in the sagittal plane; + forward bend
  double trunk_lateral_bend = 0;         ///< trunk vs vertical in the frontal plane; + towards the avatar's left
  std::array<ArmPosture, 2> arm{};       ///< [kLeft], [kRight]
  std::array<double, 2> hip_flexion{};   ///< thigh vs trunk in the sagittal plane, + thigh forward
  std::array<double, 2> knee_flexion{};  ///< angle between thigh and shank; 0 straight
};
Posture posture(const Skeleton& s) noexcept;

/// Segment lengths and radii (m) derived from AvatarDims (see human.cpp for the anthropometric ratios).
struct AvatarGeometry {
  double height = 0;
  double pelvis_z = 0, hip_z = 0, shoulder_above_pelvis = 0, neck_above_pelvis = 0, head_above_pelvis = 0,
         spine_above_pelvis = 0;
  double hip_half_width = 0, shoulder_half_width = 0;
  double upper_arm = 0, forearm = 0, hand = 0;  ///< shoulder→elbow, elbow→wrist, wrist→hand point
  double thigh = 0, shank = 0, foot = 0, ankle_z = 0, foot_pitch = 0;
  std::array<double, kHumanSegmentCount> radius{};
  double arm_reach() const noexcept { return upper_arm + forearm + hand; }  ///< shoulder → hand point, straight
};
AvatarGeometry avatar_geometry(const io::AvatarDims& dims) noexcept;

/// The avatar's <body mocap="true"> elements (children of <worldbody>), standing at spec.start. Body names are
/// prefix + segment name ("human_forearm_r"), geom names the body name + "_geom".
std::string human_mjcf(const io::HumanSpec& spec, const std::string& prefix = "human_");

/// Where the avatar lives in a compiled model.
struct HumanBinding {
  std::array<int, kHumanSegmentCount> body{};
  std::array<int, kHumanSegmentCount> mocap{};
  std::array<int, kHumanSegmentCount> geom{};
};
Result<HumanBinding> bind_human(const mjModel_* model, const std::string& prefix = "human_");

/// Skin (head, forearms, hands: 34 °C, albedo 0.45) and clothing (30 °C, albedo 0.25; shoes 28 °C, 0.1):
/// forearms are bare because sleeves are rolled up at assembly work; clothing reads ~4 K below skin on
/// thermal imagers. The hands' albedo is `glove_albedo` (io::AvatarDims::glove_albedo; 0.45 = bare skin, white
/// gloves ~0.9, seed 004 L363). Resizes appearance.geoms to model->ngeom if it is smaller.
void human_appearance(const mjModel_* model, const HumanBinding& binding, SceneAppearance& appearance,
                      float glove_albedo = 0.45f);

/// A region the co-worker watches (wait_clear): an oriented box, world frame; half = 0 is a point.
struct WatchRegion {
  Vec3 center = Vec3::Zero();
  Mat3 R = Mat3::Identity();  ///< box axes in the world (columns)
  Vec3 half = Vec3::Zero();   ///< half extents (m), ≥ 0
  /// Distance (m) from the capsule (segment a–b, radius r) to the box; negative (−r) when the segment touches it.
  double capsule_distance(const Vec3& a, const Vec3& b, double r) const noexcept;
};

/// What the co-worker sees of the robots, for wait_clear: the Simulation implements it from its robot geometry
/// (ground truth). Called from update() at the update's time; must not allocate.
class RobotClearance {
 public:
  /// Smallest distance (m) between any robot link and the region now; +inf when there is no robot.
  virtual double robot_distance(const WatchRegion& region) const noexcept = 0;

 protected:
  ~RobotClearance() = default;
};

/// wait_clear: how long the robots must stay clear before the co-worker goes on (s).
inline constexpr double kWaitClearSettle_s = 0.5;

/// One resolved script action: randomization applied (drawn once at create(), in script order: 5 numbers per
/// action for its own `randomize`, then — from a fork of the seed's generator, so either set of draws can change
/// without moving the other — 8 per action for `human.randomize` and last the items' shuffle).
struct TimelineEntry {
  io::ActionType type = io::ActionType::kStand;
  /// ≥ 0: absolute earliest start (start_s + jitter, ≥ 0); the action waits for the previous one if that is
  /// still running. < 0: starts when the previous action ends, plus delay_s.
  double start_s = -1.0;
  double delay_s = 0.0;        ///< relative starts only: max(0, jitter) — jitter never makes actions overlap
  double speed = 1.0;          ///< m/s, uniform in [speed_min, speed_max] when given, clamped to (0, 2]
  std::optional<Vec3> target;  ///< jittered target (or zone centre) in a cube of ±position_jitter_m
  int target_frame = -1;       ///< pick_place: index into objects_ whose pose `target` is given in, or −1 (world)
  double duration_s = 0.0;     ///< the action's duration × the human.randomize factor
  Vec3 displacement = Vec3::Zero();     ///< push_box, × the factor
  double angle = 0.0;                   ///< rotate_box, × the factor
  bool skipped = false;                 ///< pick_place left out (human.randomize skip_probability)
  Vec2 place_jitter = Vec2::Zero();     ///< pick_place: xy offset of the place point (m, target's frame)
  double place_u = 0.0;                 ///< free_spot: uniform in [0, 1), which of the nearest free places
  std::array<double, 5> guide_phase{};  ///< guide: wobble φ1, φ2 and tremor phases x y z (rad), from a fork
};

/// free_spot placement (pick_place with `place: free_spot`, `relative_to: BOX`), decided from the simulator's ground
/// truth when the co-worker goes for the item and again when they carry it to the box:
///  - places: a lattice of pitch d = the carried item's diameter over the box's inner floor (inner = outer size −
///    2 walls), n = ⌊inner / d⌋ per axis, centred (box_filling's 0.25 × 0.19 m box and 6 cm shells: 4 × 3);
///  - a place is taken when any other item within the box's footprint (between its floor and 0.3 m above the rim:
///    also one the robot is bringing) has its centre closer than r + r_other − 5 mm in xy (box frame);
///  - of the free places sorted by distance to the preferred point (`target` xy, box frame), the co-worker takes
///    number ⌊u · min(place_choices, free)⌋ (u drawn at create(); place_choices 1 or randomize off: the nearest);
///  - the point is then moved by place_jitter and pushed (3 passes) away from neighbours and walls it would
///    overlap, keeping 2 mm; z is `target`'s;
///  - place_slide (HumanSpec, on by default): then slid along ±x or ±y to the nearest neighbour or wall, and along the
///    other axis to the nearest there, stopping 2 mm short (seed 000 §2: the subjects put an item down in free space
///    and slid it to contact);
///  - none free when going for the item: the action ends, the item stays (event "no free spot in BOX for ITEM: not
///    placed"); none free any more when about to place (the robot filled it meanwhile): the item is put back where
///    it was picked (event "no free spot left in BOX: ITEM put back").
struct FreeSpot {
  bool found = false;
  Vec3 local = Vec3::Zero();  ///< the place point in the box frame (m)
  int ix = -1, iy = -1;       ///< its lattice indices
  int free = 0, total = 0;    ///< free and all lattice places
};

struct HumanEvent {
  double t = 0;      ///< s, simulated time
  std::string what;  ///< "started reach", "picked item1", "released item1", "entered zone z", "left zone z", …
};

class HumanBehaviour {
 public:
  /// Validates the script against the scenario (objects and zones exist, targets finite, required fields
  /// present, hands "left"/"right", avatar dimensions plausible) and resolves the timeline.
  static Result<HumanBehaviour> create(const io::HumanSpec& spec, const io::Scenario& scenario, std::uint64_t seed);

  /// Finds the avatar (prefix) and every object the script uses in the compiled model; objects that are
  /// carried or pushed must be free bodies. Call once before update().
  Status bind(const mjModel_* model, const std::string& prefix = "human_");

  /// Poses the avatar for simulated time t (s; a t below the last one is treated as the last one) and acts on
  /// the world: writes mocap_pos/mocap_quat, and while carrying the item's free-joint qpos (hand + grasp
  /// offset, orientation frozen at grasp) with its qvel zeroed. Call before each mj_step. No allocation.
  /// Returns false (and does nothing) when not bound or model is not the bound one.
  bool update(double t, const mjModel_* model, mjData_* data);

  /// The co-worker's view of the robots for wait_clear (not owned; null: no robot to wait for).
  void set_robot_clearance(const RobotClearance* clearance) noexcept { clearance_ = clearance; }
  /// wait_clear actions that ended at their timeout, not because the robot was clear.
  int wait_timeouts() const noexcept { return wait_timeouts_; }
  /// The robots' distance to the region of the running wait_clear at the last update (m); NaN outside a wait.
  double wait_distance() const noexcept { return wait_distance_; }
  /// wait_still actions that ended at their timeout.
  int still_timeouts() const noexcept { return still_timeouts_; }
  /// A guide action's hand holds the rig's housing now (the rig applies the hand's spring).
  bool guiding() const noexcept { return phase_active_ && cur_.kind == PhaseKind::kGuide; }
  int guide_hand() const noexcept { return guiding() ? cur_.end_arm : kRight; }
  /// The guide path's hand target at time t of the running guide phase (world, m); the true-arc point G(ψ(t)) with
  /// wobble and tremor. Public for tests.
  Vec3 guide_point(double t) const noexcept;
  /// ψ of the guide path at time t of the running guide phase (rad).
  double guide_psi(double t) const noexcept;

  /// Fault injection (human_speed_override): v > 0 replaces the 2 m/s cap and makes every motion started from
  /// now on run at v (walks at v, hand moves at peak speed v). v ≤ 0 or NaN restores normal behaviour.
  void set_speed_override(double v) noexcept;
  /// Current speed cap of pelvis and hands (m/s): 2, or the override.
  double max_speed() const noexcept;

  const std::vector<TimelineEntry>& timeline() const noexcept { return timeline_; }
  /// Index of the running action; −1 before the first, script size when all are done.
  int current_action() const noexcept { return current_; }
  std::optional<io::ActionType> current_action_type() const noexcept;
  bool finished() const noexcept { return current_ >= static_cast<int>(timeline_.size()); }
  /// Actual start time of action i (s), NaN until it starts.
  double action_start(int i) const noexcept { return actual_start_[static_cast<std::size_t>(i)]; }
  double action_end(int i) const noexcept { return actual_end_[static_cast<std::size_t>(i)]; }
  /// Human-readable state, e.g. "3 reach: moving hand"; valid until the next update().
  std::string_view state() const noexcept { return std::string_view(state_.data()); }
  /// Pelvis xy inside zone i (scenario order, i < scenario.zones.size()) — the floor-plan footprint of the zone.
  bool in_zone(std::size_t i) const noexcept { return in_zone_[i] != 0; }
  bool in_zone(std::string_view zone_id) const noexcept;
  std::span<const HumanEvent> events() const noexcept { return {events_.data(), n_events_}; }
  std::size_t events_dropped() const noexcept { return events_dropped_; }
  /// Reaches whose target was out of the avatar's reach (hand went to the nearest reachable point).
  int clamped_reaches() const noexcept { return clamped_reaches_; }
  bool carrying() const noexcept { return carry_object_ >= 0; }
  /// Id of the object carried now, empty when none.
  std::string_view carried_id() const noexcept;
  /// Id of the object action i acts on after the human.randomize item shuffle ("" when none).
  std::string_view action_object(int i) const noexcept;
  /// The free_spot choice for placing object `item` into box `box` now (see FreeSpot); preferred point, draw u and
  /// jitter as the timeline gives them. Needs bind(); public for tests.
  FreeSpot free_spot(int box, int item, const Vec2& preferred, double u, const Vec2& jitter,
                     const mjData_* d) const noexcept;
  /// Index of object `id` in the behaviour's object table, −1 if it has none.
  int object_index(std::string_view id) const noexcept;

  const Skeleton& skeleton() const noexcept { return skel_; }
  Posture posture() const noexcept { return sim::posture(skel_); }
  double heading() const noexcept { return st_.heading; }
  const AvatarGeometry& geometry() const noexcept { return geo_; }

  enum class ArmMode : std::uint8_t { kRest, kWorld, kBody };
  struct ArmState {
    ArmMode mode = ArmMode::kRest;
    Vec3 p = Vec3::Zero();  ///< hand point target: world (kWorld) or heading frame (kBody)
  };
  /// The whole kinematic state; the skeleton is a function of it.
  struct BodyState {
    Vec2 base = Vec2::Zero();  ///< floor point below the pelvis
    double heading = 0, lean = 0, gait_phase = 0, gait_k = 0;
    std::array<ArmState, 2> arm{};
  };

  // Public for the implementation's helper types; not meant for callers.
  enum class PhaseKind : std::uint8_t { kHold, kTurn, kWalk, kHand, kWaitClear, kWaitStill, kGuide };
  enum class PhaseEnd : std::uint8_t { kNone, kGrasp, kRelease };
  struct ArmMove {
    bool active = false;
    Vec3 from = Vec3::Zero(), to = Vec3::Zero();
    int track_object = -1;  ///< object index whose current position + `to` is the target
    ArmMode end_mode = ArmMode::kWorld;
    Vec3 end_local = Vec3::Zero();  ///< kBody end mode: heading-frame hand point
  };
  struct Phase {
    PhaseKind kind = PhaseKind::kHold;
    double t0 = 0, dur = 0;
    Vec2 p0 = Vec2::Zero(), p1 = Vec2::Zero();
    double speed = 0, gait_k = 0, phase0 = 0;
    double psi0 = 0, psi1 = 0, lean0 = 0, lean1 = 0;
    std::array<ArmMove, 2> arm{};
    PhaseEnd end = PhaseEnd::kNone;
    int end_arm = kRight;
    int end_object = -1;
    const char* label = "";
  };
  struct ObjectRef {
    std::string id;
    io::ObjectKind kind = io::ObjectKind::kItem;
    Vec3 half = Vec3::Zero();  ///< half extents (items: radius/half height)
    int body = -1, qpos = -1, dof = -1;
    bool needs_free = false;
    bool used = false;  ///< the script acts on it or watches it (its body must exist)
    double wall = 0.0;  ///< boxes: wall thickness (m)
  };

 private:
  HumanBehaviour() = default;
  // Planning (at phase boundaries only).
  void start_action(int i, double t);
  bool plan_stage();
  void finish_phase(mjData_* d);
  void activate(double t0);
  bool next_phase(double t0);
  void end_action(double te);
  void push(const Phase& ph);
  void push_hold(double dur, const char* label);
  void push_stow(const char* label);
  void push_turn(double psi, const char* label);
  void push_walk(const Vec2& to, double speed, const char* label);
  void push_walk_to(const Vec2& to, double speed);
  void push_step_back(double speed);
  bool push_go_hand(int arm, const Vec3& target, double min_dur, double hand_speed, int track_object,
                    const Vec3* approach_dir, PhaseEnd end, int end_object);
  void push_hand(int arm, const Vec3& target, double min_dur, double hand_speed, int track, PhaseEnd end,
                 int end_object, const char* label, double lean1);
  void evaluate(const Phase& ph, double t, const mjData_* d, BodyState& out) const;
  void compute_skeleton(const BodyState& s, Skeleton& out) const;
  Vec3 object_pos(int obj, const mjData_* d) const;
  Mat3 object_rot(int obj, const mjData_* d) const;
  Vec3 rest_hand(const BodyState& s, int arm) const;
  Vec3 carry_local(int arm) const;
  double speed_of(double requested) const noexcept;
  void add_event(double t, const char* a, const char* b);
  void set_state_text(const char* phase_label);
  void poll_wait(double t, const mjData_* d);
  void poll_still(double t, const mjData_* d);

  io::HumanSpec spec_;
  AvatarGeometry geo_;
  std::vector<TimelineEntry> timeline_;
  std::vector<int> action_object_;  ///< per action: index into objects_, or −1
  std::vector<int> action_zone_;    ///< per action: index into zones_, or −1
  std::vector<std::string> labels_;
  std::vector<double> actual_start_, actual_end_;
  std::vector<ObjectRef> objects_;
  std::vector<int> boxes_;           ///< objects_ indices of open boxes (containers, for lift heights)
  std::vector<int> items_;           ///< objects_ indices of every item of the scenario (free_spot occupancy)
  Vec3 pick_origin_ = Vec3::Zero();  ///< pick_place: where the item was when grasped (put back there)
  std::vector<io::ZoneSpec> zones_;
  /// Floor footprints of the static furniture (tables, conveyors): centre, yaw, half extents (m). leave_zone picks
  /// an exit whose straight path does not walk through them (the avatar is kinematic: a walk through a bench
  /// sweeps whatever stands on it off — measured once: the box and two shells thrown off the bench).
  struct Footprint {
    Vec2 centre = Vec2::Zero();
    double yaw = 0;
    Vec2 half = Vec2::Zero();
  };
  std::vector<Footprint> furniture_;
  /// Distance (m) from p to footprint f (0 inside).
  static double footprint_distance(const Footprint& f, const Vec2& p) noexcept;
  /// Closest approach to any furniture along the straight path a → b (sampled every 2 cm).
  double path_clearance(const Vec2& a, const Vec2& b) const noexcept;
  std::vector<char> in_zone_;
  std::vector<HumanEvent> events_;
  std::size_t n_events_ = 0, events_dropped_ = 0;
  std::array<char, 160> state_{};

  const mjModel_* model_ = nullptr;
  HumanBinding binding_{};
  bool bound_ = false;

  static constexpr int kQueue = 16;
  std::array<Phase, kQueue> queue_{};
  int q_head_ = 0, q_size_ = 0;
  bool phase_active_ = false;
  Phase cur_{};
  BodyState st_;                   ///< state at the last update (or at the end of the last finished phase)
  BodyState plan_;                 ///< state at the end of the queued phases (planning cursor)
  BodyState ph_start_;             ///< state when the current phase began
  const mjData_* data_ = nullptr;  ///< the data of the running update() (for planning reads)
  Skeleton skel_;
  double t_ = 0;
  int current_ = -1, stage_ = 0;
  bool action_running_ = false;
  double prev_end_ = 0;
  int carry_object_ = -1, carry_arm_ = kRight;
  Vec3 grasp_offset_ = Vec3::Zero();
  std::array<double, 4> grasp_quat_{1, 0, 0, 0};
  Vec3 scratch_ = Vec3::Zero();  ///< per-action planning value (place offset, push direction, …)
  Vec3 scratch2_ = Vec3::Zero();
  double override_ = 0;
  double rot_goal_yaw_ = 0;  ///< rotate_box: box yaw to reach
  int rot_round_ = 0;        ///< rotate_box: pushes done
  int clamped_reaches_ = 0;
  const RobotClearance* clearance_ = nullptr;
  double clear_since_ = -1.0;  ///< wait_clear: time the robots became clear (−1: not clear)
  bool wait_over_ = false;     ///< wait_clear: the running wait phase has ended (clear or timed out)
  int wait_timeouts_ = 0;
  double wait_distance_ = std::numeric_limits<double>::quiet_NaN();
  // wait_still: samples (t, x, y, z) of the watched origin in a ring.
  static constexpr int kStillRing = 256;
  std::array<std::array<double, 8>, kStillRing> still_ring_{};  // t, origin, orientation (w x y z)
  int still_n_ = 0, still_head_ = 0;
  double still_next_t_ = 0.0;
  int still_timeouts_ = 0;
  // guide: the scenario's rzeppa_rig (its true frame, radius and grip) and the running sweep.
  bool has_rig_ = false;
  Iso3 rig_W_T_S_ = Iso3::Identity();
  double rig_R_ = 0.241;
  Vec3 rig_grip_ = Vec3::Zero();
  static constexpr int kGuideMaxLegs = 24;
  std::array<double, kGuideMaxLegs + 1> guide_psi_{};  ///< ψ waypoints
  std::array<double, kGuideMaxLegs + 1> guide_t_{};    ///< s from the phase start at each waypoint
  int guide_legs_ = 0;
  std::array<double, 5> guide_phase_{};
};

}  // namespace cellmate::sim
