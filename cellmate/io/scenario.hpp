// cellmate/io/scenario.hpp — one YAML file describes a whole cell run; this is its typed form and its loader.
//
// The loader never throws and never stops at the first problem: it walks the whole document and
// returns either a Scenario or every problem it found as `file:line:column: message` (1-based), so
// that `cellmate check` can report a broken file in one pass, before any simulation starts.
//
// Schema (top-level keys; see scenarios/demo.yaml for a full example):
//   name, cell, duration, seed, timestep, robots, objects, sensors, zones, human, params, faults.
// Units are SI (m, s, kg, Hz, N, N·m) and radians; poses are {xyz: [x, y, z], rpy: [roll, pitch, yaw]}
// with rpy as in cellmate/core/se3.hpp (R = Rz(yaw) Ry(pitch) Rx(roll)).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "cellmate/core/params.hpp"
#include "cellmate/core/types.hpp"

namespace cellmate::io {

enum class CellType { kBoxFilling, kOcclusionPick, kRzeppaAssembly, kLaborFuselage, kDemo, kTeamCarry, kSsmCycle };

/// A pose as written in the file: position (m) and roll-pitch-yaw (rad), in the parent frame.
struct PoseSpec {
  Vec3 xyz = Vec3::Zero();
  Vec3 rpy = Vec3::Zero();
};

enum class ControlMode { kTorque, kPosition };

/// A position-mode robot's joint servo (robots[].servo): τ = kp (q_d − q) − kv q̇ per joint, plus, with
/// gravity_compensation, the true gravity + Coriolis torques (MuJoCo's qfrc_bias of the robot's dofs) added each
/// physics step — what the KUKA LWR's own drive does in position mode. Armature: each joint's reflected motor
/// inertia (kg·m², MuJoCo's `armature`), which is what makes a stiff servo stable at a 1 ms explicit step.
struct ServoSpec {
  std::vector<double> kp{100.0};   ///< N·m/rad, one value for every joint or one per joint
  std::vector<double> kv{10.0};    ///< N·m·s/rad, one value or one per joint
  std::vector<double> armature{};  ///< kg·m², empty (none), one value or one per joint
  bool gravity_compensation = false;
};

struct RobotSpec {
  std::string id;     ///< unique among robots; sensors and faults refer to it
  std::string model;  ///< built-in robot name (cellmate::robot::builtin_robot_names()), or the URDF's name
  std::string urdf;   ///< URDF path (absolute, resolved from the scenario's dir), used when `model` is absent
  PoseSpec base;      ///< world_T_base
  std::vector<double> initial_q;    ///< rad or m, size dof(); empty means all zeros
  double control_rate_Hz = 1000.0;  ///< controller rate
  ControlMode control_mode = ControlMode::kTorque;
  bool gripper = false;  ///< two-finger parallel gripper on the flange
  /// m, the gripper's pads from the palm's face to their tips (Franka Hand: 0.054). Longer fingers keep the palm
  /// above a box's rim while the pads hold an item on its floor (seed 000 §4: "modified with longer fingers").
  double finger_length = 0.054;
  ServoSpec servo;       ///< position mode only
  double albedo = 0.85;  ///< [0, 1], the links' (and gripper palm's) grey for intensity cameras
  int dof = 0;           ///< filled in by the loader from the model
};

enum class ObjectKind { kTable, kBox, kConveyor, kItem, kFixture, kPanel, kMarker, kRzeppaRig };
/// Fiducial dictionaries a `marker` object can carry (OpenCV ArUco predefined dictionaries, AprilTag 36h11).
enum class MarkerDictionary { kAruco4x4_50, kAruco5x5_100, kAruco6x6_250, kAprilTag36h11 };
enum class ItemShape { kBox, kCylinder, kSphere };

/// The simulated Rzeppa assembly rig of seed 004 (object kind rzeppa_rig, cellmate/sim/rzeppa_rig.hpp): the
/// robot (held_by) carries the housing at its flange, the insertion tool is fixed to the world. The object's pose
/// is the support frame F_S: origin S (the joint centre when engaged), x the cage's inclination axis, z the tool
/// axis (from the robot's side into the joint; the tool extends from S along +z), y = z × x. Rig frame = F_S.
struct RzeppaSpec {
  double radius = 0.241;                  ///< m, flange origin → joint centre along the flange z (seed 004 L393)
  double housing_radius = 0.045;          ///< m, visual cylinder flange → H + housing_radius
  double tool_radius = 0.012;             ///< m, visual shaft from S along +z
  double tool_length = 0.12;              ///< m
  double stiffness = 20000.0;             ///< N/m, engagement spring on H − S
  double damping = 50.0;                  ///< N·s/m, on the velocity of H while sprung
  double clearance = 0.0005;              ///< m, dead zone of the spring (backlash, seed L230)
  double insert_depth = 0.03;             ///< m, free while (H − S)·z < −insert_depth (and not latched)
  double open_stop = -0.90;               ///< rad, cage end stop on ψ (open side)
  double close_stop = 0.80;               ///< rad, cage end stop on ψ (closed side)
  double stop_stiffness = 300.0;          ///< N·m/rad beyond a stop
  std::vector<std::string> balls;         ///< item ids (free spheres) the operator inserts
  Vec3 opening = Vec3(0.0, -0.04, 0.05);  ///< m, the open cage's ball opening, rig frame
  double capture_distance = 0.03;         ///< m
  int jam_ball = 0;                       ///< 0: none; k: the k-th captured ball jams the cage
  double jam_stiffness = 600.0;           ///< N·m/rad, the jammed cage's lock on ψ
  double unblock_time = 1.5;              ///< s, a hand this long near S frees the jam
  double unblock_distance = 0.12;         ///< m
  double hand_stiffness = 1500.0;         ///< N/m, the guiding hand's spring to the grasp point G
  double hand_damping = 30.0;             ///< N·s/m
  double hand_force_limit = 60.0;         ///< N, clamp of the guiding force
  Vec3 grip = Vec3(0.05, 0.0, -0.06);     ///< m, G − H in the flange frame (the operator's grip)
};

struct ObjectSpec {
  std::string id;
  ObjectKind kind = ObjectKind::kTable;
  PoseSpec pose;                  ///< of the bounding box's centre, in the world or in `parent`'s frame
  std::string parent;             ///< optional object id the pose is relative to
  Vec3 size = Vec3::Zero();       ///< m, full extents x y z (table, box, conveyor, fixture, box item, panel)
  double wall_thickness = 0.005;  ///< m, open-top box walls and floor
  double belt_speed = 0.0;        ///< m/s along the conveyor's +x (may be negative)
  /// Conveyor: an indexing belt's presence sensor. The belt stops while the centre of an item on it lies within
  /// `hold_zone` m of its downstream end (the end belt_speed moves towards), and runs again once it is taken
  /// away. 0: a belt that never stops.
  double hold_zone = 0.0;
  ItemShape shape = ItemShape::kBox;  ///< items only
  double radius = 0.0;                ///< m: cylinder item radius, or panel curvature radius
  double height = 0.0;                ///< m, cylinder item height
  double jig_speed = 0.0;             ///< rad/s, rotation of a panel's jig about its z axis
  std::string mesh;                   ///< optional mesh file (absolute path) for fixtures
  double mass = 1.0;                  ///< kg (> 0)
  bool fixed = true;                  ///< static (welded to the world or parent) or free body
  double friction = 1.0;              ///< sliding friction coefficient (>= 0)
  double temperature_C = 22.0;  ///< surface temperature seen by thermal cameras, °C (not SI: what datasheets use)
  /// Markers only: a square fiducial printed on the +z face of a thin plate of `size` [side, side, thickness]
  /// (side = the marker's outer black border, as OpenCV and AprilTag measure it), centred at `pose`.
  MarkerDictionary dictionary = MarkerDictionary::kAruco4x4_50;
  int marker_id = 0;  ///< index in the dictionary
  /// Items only: the robots whose tools hold the item from the start — the simulator joins the item to each tool
  /// with a connect (ball-joint) equality at the start pose, so that together they hold it rigidly (seed 001 P01's
  /// carried load). Empty: a loose item.
  std::vector<std::string> held_by;
  /// [0, 1] grey of every geom of the object for intensity cameras; < 0: the kind's default (rzeppa_rig: 0.1).
  double albedo = -1.0;
  RzeppaSpec rzeppa;  ///< rzeppa_rig only
};

enum class SensorKind { kJointState, kWrench, kFtSensor, kDepthCamera, kIntensityCamera, kThermalCamera };
enum class NoiseType { kNone, kGaussian, kUniform };

/// Additive noise on every channel: gaussian (stddev) or uniform (±half_width), plus a constant bias.
struct NoiseModel {
  NoiseType type = NoiseType::kNone;
  double stddev = 0.0;      ///< in the sensor's unit (rad, N, m, grey level, K)
  double half_width = 0.0;  ///< uniform noise
  double bias = 0.0;
};

/// How a camera's images are made: the z-buffer rasterizer (sim/raster.hpp) or the reference ray caster
/// (sim/camera.hpp); both give the same images up to silhouette pixels (tests/sim/test_raster.cpp).
enum class CameraRendering { kRaster, kRayCast };

/// Pinhole intrinsics in pixels; given directly or computed from a vertical field of view.
struct CameraSpec {
  int width = 0, height = 0;              ///< pixels (> 0)
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< pixels
  double near = 0.05, far = 10.0;         ///< m, depth range
  double invalid_pixel_fraction = 0.0;    ///< [0, 1): depth pixels reported invalid (0) at random
  /// s from capture to delivery, in [0, 1 / rate]: the cell gets the frame of time t at t + latency. > 0 lets the
  /// simulator render it on a second thread while the physics of the latency goes on.
  double latency_s = 0.0;
  CameraRendering renderer = CameraRendering::kRaster;
  /// Hz, how often the episode log keeps a frame (the cell still gets every frame), in (0, rate]; 0 = not given:
  /// kDefaultImageLogRate_Hz, or the sensor's rate when that is lower (image_log_rate_Hz()).
  double log_rate_Hz = 0.0;
  /// Extrinsic calibration error, standard deviations per axis (m, rad), ≥ 0: the pose the cell is told
  /// (ImageView::O_T_C) is the true one composed with an error drawn once per episode from the seed; cameras on the
  /// same mount (same link and pose) share the draw, as one RGB-D sensor's depth and colour streams share one
  /// calibration. 0: the cell knows the true pose.
  double calibration_error_m = 0.0, calibration_error_rad = 0.0;
  /// Another camera's id: this one is that camera's other stream (an RGB-D sensor's image beside its depth),
  /// captured with its every n-th frame, n = round(its rate / rate) >= 1, so the actual rate is its rate / n. The
  /// simulator renders the two from one pass when they share link, pose, intrinsics and renderer, the other is a
  /// depth camera and both have a latency, this one's no shorter. Empty: captured on its own clock.
  std::string synced_with;
};
inline constexpr double kDefaultImageLogRate_Hz = 2.0;

struct SensorSpec {
  std::string id;
  SensorKind kind = SensorKind::kJointState;
  double rate_Hz = 1000.0;
  std::string robot;  ///< robot id: required for joint_state/wrench/ft_sensor, optional for cameras
  std::string link;   ///< link of `robot` the sensor (or camera) is attached to; empty: flange/world
  PoseSpec pose;      ///< in the world, or in `link`'s frame when attached
  NoiseModel noise;
  Vec6 wrench_bias = Vec6::Zero();  ///< N, N·m: [f; m] added to wrench and ft readings
  CameraSpec camera;                ///< cameras only
};

/// The rate a camera's frames are logged at: its log_rate, or min(kDefaultImageLogRate_Hz, rate) when not given.
inline double image_log_rate_Hz(const SensorSpec& s) {
  return s.camera.log_rate_Hz > 0 ? s.camera.log_rate_Hz
                                  : (s.rate_Hz < kDefaultImageLogRate_Hz ? s.rate_Hz : kDefaultImageLogRate_Hz);
}

/// An axis-aligned box region of the floor plan (m) that the human enters and leaves.
struct ZoneSpec {
  std::string id;
  Vec3 center = Vec3::Zero();
  Vec3 size = Vec3::Ones();
};

enum class ActionType {
  kWalkTo,
  kReach,
  kPickPlace,
  kRemoveItem,
  kPushBox,
  kRotateBox,
  kInsertBall,
  kHandNear,
  kEnterZone,
  kLeaveZone,
  kStand,
  kWaitClear,  ///< wait until the robots keep `distance` from an object or a target (or `timeout` passes)
  kWaitStill,  ///< wait until an object's origin moved less than `distance` over `duration` (or `timeout` passes)
  kGuide       ///< hand-guide a rzeppa_rig's housing along its arc (seed 004 §5.2 teaching)
};

/// Seeded randomization of one action for validation campaigns.
struct Randomization {
  double start_jitter_s = 0.0;              ///< start time uniform in ±jitter
  double position_jitter_m = 0.0;           ///< target uniform in a cube of ±jitter
  double speed_min = 0.0, speed_max = 0.0;  ///< m/s; both 0: keep `speed`
};

/// pick_place: where the item goes. kTarget: at `target`. kFreeSpot: at a free place of the box `relative_to`
/// (a lattice of the item's diameter over its inner floor), the one nearest `target` (the preferred point, box
/// frame) or, randomized, one of the few nearest; none free: the item is not placed (cellmate/sim/human.hpp).
enum class PlaceMode { kTarget, kFreeSpot };

struct HumanAction {
  ActionType type = ActionType::kStand;
  double start_s = -1.0;             ///< s; < 0 means right after the previous action ends
  double duration_s = 0.0;           ///< s; 0 means "as long as the motion takes" (walk_to at `speed`)
  double speed = 1.0;                ///< m/s (hand or walking speed), (0, 2]
  std::optional<Vec3> target;        ///< m, world position (walk_to, reach, pick_place place point, insert_ball)
  Vec3 displacement = Vec3::Zero();  ///< m, push_box
  double angle = 0.0;                ///< rad, rotate_box about z
  double distance = 0.1;             ///< m, hand_near: distance kept from the object; wait_clear: the clearance
                                     ///< every robot link must keep from the object (or target)
  double timeout_s = 0.0;            ///< s, wait_clear, wait_still: give up waiting after this long (> 0, required)
  double from = -0.8;                ///< rad, guide: one end of the sweep of ψ
  double to = 0.7;                   ///< rad, guide: the other end
  int passes = 3;                    ///< guide: traversals from → to or to → from
  std::string object;          ///< object id (pick_place, remove_item, push_box, rotate_box, insert_ball, hand_near,
                               ///< wait_clear)
  std::string zone;            ///< zone id (enter_zone, leave_zone)
  std::string hand = "right";  ///< "left" or "right"
  /// pick_place: `target` is in this object's frame (its pose when the item is carried there), e.g. a box the
  /// robot or the co-worker may have moved; empty: world frame.
  std::string relative_to;
  PlaceMode place = PlaceMode::kTarget;  ///< pick_place only; kFreeSpot needs `relative_to` a box
  Randomization randomize;
};

/// The co-worker's seeded variation over the whole script (`human.randomize`), drawn from the scenario's seed in
/// the co-worker's own stream (sensor noise draws do not change it). On when the key is absent, with these
/// ranges; `randomize: false` or `{enabled: false}` runs the script as written (an action's own `randomize` still
/// applies). Every draw is uniform.
struct CoworkerRandomization {
  bool enabled = true;
  double at_jitter_s = 3.0;       ///< s, every explicit `at` moved by up to ±at_jitter (never below 0)
  double duration_jitter = 0.2;   ///< every `duration` scaled by a factor in [1 − j, 1 + j]
  double skip_probability = 0.1;  ///< each pick_place is left out (the item stays where it is) with this probability
  bool shuffle_items = true;      ///< the pick_place actions' items dealt to them in a random order
  double place_jitter_m = 0.01;   ///< m, a pick_place place point moved by up to ±jitter in x and y (box frame with
                                  ///< relative_to; in free_spot mode kept clear of the neighbours and walls)
  int place_choices = 2;          ///< free_spot: the place is one of this many free places nearest the preferred one
  double push_jitter = 0.3;       ///< push_box displacement scaled by a factor in [1 − j, 1 + j]
  double rotate_jitter = 0.3;     ///< rotate_box angle scaled by a factor in [1 − j, 1 + j]
};

struct AvatarDims {
  double height = 1.75;          ///< m, standing height
  double shoulder_width = 0.42;  ///< m
  double arm_length = 0.70;      ///< m, shoulder to wrist
  double mass = 75.0;            ///< kg
  double glove_albedo = 0.45;    ///< [0, 1], the hands' grey for intensity cameras (white gloves, seed 004 L363)
};

struct HumanSpec {
  std::string id = "human";
  PoseSpec start;  ///< initial pose on the floor
  AvatarDims avatar;
  std::vector<HumanAction> script;
  CoworkerRandomization randomize;
  /// free_spot places: the item slid from its place point against the nearest neighbour or wall, then along the other
  /// axis against the next, as seed 000 §2's subjects place (put down in free space, slid to contact); false: put
  /// down at the point.
  bool place_slide = true;
};

enum class FaultKind {
  kSensorDropout,
  kSensorNan,
  kSensorStale,
  kCameraBlackout,
  kFrameDrop,
  kNoiseBurst,
  kWrenchSpike,
  kLatency,
  kJointTorqueBias,
  kHumanSpeedOverride,
  kGraspSlip
};

struct FaultSpec {
  FaultKind kind = FaultKind::kSensorDropout;
  std::string target;       ///< sensor id, robot id (joint_torque_bias, grasp_slip) or the human's id
  double start_s = 0.0;     ///< s, in [0, duration)
  double duration_s = 0.0;  ///< s (> 0)
  double magnitude = 0.0;   ///< fault-specific: N·m bias, noise stddev, N spike, s latency, m/s speed, friction scale
  int channel = -1;         ///< joint or channel index; -1 for all
};

/// A free algorithm parameter: a number, a bool, a string or a list of numbers (checked against the cell's
/// declaration, cellmate/core/params.hpp, by app::check_cell).
using ParamValue = cellmate::ParamValue;

/// A place in the scenario file, 1-based (0: unknown).
struct SourcePos {
  int line = 0;
  int column = 0;
};

struct Scenario {
  std::string name;
  CellType cell = CellType::kDemo;
  double duration_s = 0.0;    ///< simulated time of the run (> 0)
  std::uint64_t seed = 0;     ///< drives every random choice (noise, human randomization)
  double timestep_s = 0.001;  ///< physics step (1 kHz default)
  std::vector<RobotSpec> robots;
  std::vector<ObjectSpec> objects;
  std::vector<SensorSpec> sensors;
  std::vector<ZoneSpec> zones;
  std::optional<HumanSpec> human;
  std::map<std::string, ParamValue> params;  ///< for the cell's algorithms
  /// The cell's roles bound to ids (role: robot, sensor or object id); `cellmate params CELL` lists the roles.
  std::map<std::string, std::string> bindings;
  std::vector<FaultSpec> faults;
  std::string source;  ///< the origin the scenario was loaded from
  /// Where keys and values were written, for the checks that need the cell's declaration (app::check_cell):
  /// "cell", "cell=" (its value), "params.NAME", "params.NAME=", "bindings.ROLE", "bindings.ROLE=".
  std::map<std::string, SourcePos> positions;
};

/// One problem in a scenario file; line and column are 1-based (0 when the problem has no position).
struct Diagnostic {
  std::string origin;
  int line = 0;
  int column = 0;
  std::string message;
  /// "origin:line:column: message", one line.
  std::string to_string() const;
};

/// A diagnostic at a recorded position of `s` (see Scenario::positions); line 0 when none was recorded.
Diagnostic diagnostic_at(const Scenario& s, const std::string& where, std::string message);

/// Either a Scenario or every problem found (at least one).
class [[nodiscard]] ScenarioResult {
 public:
  explicit ScenarioResult(Scenario s) : scenario_(std::move(s)) {}
  explicit ScenarioResult(std::vector<Diagnostic> problems) : problems_(std::move(problems)) {}
  bool ok() const noexcept { return scenario_.has_value(); }
  explicit operator bool() const noexcept { return ok(); }
  const Scenario& value() const { return *scenario_; }
  const Scenario& operator*() const { return *scenario_; }
  const Scenario* operator->() const { return &*scenario_; }
  const std::vector<Diagnostic>& problems() const noexcept { return problems_; }

 private:
  std::optional<Scenario> scenario_;
  std::vector<Diagnostic> problems_;
};

/// Loads and validates a scenario file; paths inside it are relative to its directory.
ScenarioResult load_scenario_file(const std::string& path) noexcept;
/// Same from text; `origin` names it in messages, `base_dir` resolves relative paths (empty: cwd).
ScenarioResult load_scenario_string(const std::string& text, const std::string& origin = "scenario",
                                    const std::string& base_dir = "") noexcept;

/// The scenario as YAML that load_scenario_string() reads back to an equal Scenario (numbers in the
/// shortest form that reads back bit for bit; paths as resolved, i.e. absolute; camera intrinsics explicit even if
/// given as fov_y).
std::string to_yaml(const Scenario& s);

const char* to_string(CellType c) noexcept;
const char* to_string(ObjectKind k) noexcept;
const char* to_string(MarkerDictionary d) noexcept;
/// Number of markers in a dictionary (valid marker_id values are 0 … size−1).
int dictionary_size(MarkerDictionary d) noexcept;
const char* to_string(SensorKind k) noexcept;
const char* to_string(ActionType a) noexcept;
const char* to_string(FaultKind f) noexcept;

}  // namespace cellmate::io
