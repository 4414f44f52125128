// cellmate/sim/cell_world.hpp — the whole cell of a Scenario as one MuJoCo world: robots (with grippers and
// wrist F/T sensors), tables, open-top boxes, conveyors, items, fixtures, curved panels on turning jigs and
// fiducial marker plates, plus the per-geom appearance the simulated cameras need.
//
// Units SI (m, kg, s, N, N·m) and radians. World frame: z up, the floor plane at z = 0.
//
// Frames and names:
//  - Robots: built from robot::builtin_robot(spec.model) or, when spec.urdf is set, from the URDF; placed with
//    RobotModel::with_base(spec.base) so the model exposed in CellRobot::model (base included) is exactly the one
//    the simulator integrates (see mjcf.hpp: body frame == link frame, qpos == q). Every MuJoCo name of a robot
//    is prefixed by "<robot id>/" (always, also with one robot): bodies "<id>/<link>", joints and arm actuators
//    "<id>/<joint>", tool site "<id>/tool".
//  - Gripper (spec.gripper): mounted at the flange (last link · tool()), or below the F/T sensor site when the
//    robot has one. Gripper frame: z out of the flange, fingers slide along ±y. Bodies "<id>/gripper" (palm),
//    "<id>/finger_left" (+y), "<id>/finger_right" (−y); slide joints and position actuators with the finger
//    names; site "<id>/gripper_tcp" between the pads (CellRobot::flange_T_tcp).
//  - F/T sensor (an ft_sensor SensorSpec of the robot): body and site "<id>/<sensor id>" welded to the flange at
//    sensor.pose (in the flange frame; in the last link's frame when sensor.link names the last link), MuJoCo
//    sensors "<sensor id>_force" and "<sensor id>_torque" at that site, expressed in the site frame.
//  - Objects: every object is a MuJoCo body named exactly its id, whose frame is the object's pose (its
//    bounding box centre, in the world or, with `parent`, in the parent object's frame). Static objects with a
//    parent are nested in the parent's body (welded to it, moving with it if it moves); free objects (boxes,
//    items with fixed = false) are top-level bodies with a free joint, placed at the world pose their parent
//    chain gives at build time. Helper names: "<id>_belt" (conveyor belt body and its slide joint),
//    "<id>_jig" (a panel's static jig body; its hinge joint is "<id>_hinge" on the panel body "<id>").
//
// Object geometry (size = full extents x y z):
//  - table: a solid static box, top at pose.z + size.z/2.
//  - box: open top; floor and four walls of wall_thickness inside the bounding box; `mass` split by volume.
//  - conveyor: a static frame body "<id>" (size.z − belt thickness high) and a belt body "<id>_belt" on a slide
//    along the conveyor's x whose top face is the bounding box top. pre_step() enforces the belt's qvel =
//    belt_speed and moves it back by kBeltWrap once it has travelled kBeltWrap/2 from its centre; the belt
//    geom is kBeltWrap longer than the frame, so the surface under the items is continuous through the jump
//    and items are carried by real friction (a sliding body, not a velocity hack on the items: contact,
//    slip and stopping against an obstacle stay physical). The belt is 1000 kg so items cannot slow it down
//    within a step.
//  - item: a free cylinder (radius, height; axis = local z) or box (size).
//  - fixture: a static box of `size`, or the mesh file when `mesh` is set.
//  - panel: an arc of thin box segments: arc length size.x along local x, thickness size.y, height size.z,
//    radius of curvature `radius`; its convex side faces +y and the mid-surface's bounding box is centred at
//    the pose. It sits on a static jig body and turns about its local z axis at jig_speed (qvel enforced by
//    pre_step(), with a large armature so contacts cannot stall it within a step).
//  - marker: a visual-only plate (contype = conaffinity = 0) on its parent's body (or the world) whose +z face
//    carries the fiducial.
//
// Gripper: palm 0.70 kg + two 0.015 kg fingers (0.73 kg, like the Franka Hand), 0–0.08 m opening, one position
// servo per finger (uncoupled; ctrl = that finger's opening) saturating at kGripperForceLimit = 70 N, so a
// closed grasp squeezes with 70 N. Pads: friction 1.2, condim 4 (torsional friction), priority 2 (their
// parameters win in pad contacts), solref 0.01 s, small margin. The gripper does not collide with its robot's
// links (the arm's self-collision is off too). Its mass properties are not in CellRobot::model: gripper_payload().
//
// Contact and solver choices (all in the generated MJCF): elliptic friction cones with impratio 10 (friction
// stiffer than the normal direction: grasps and belt transport do not creep); multiccd (multi-point convex
// collision: without it a cylinder on a box surface has one contact point and rocks); items with condim 6
// (rolling friction stops a lying cylinder), priority 1 and a stiff 2 ms solref so a dropped item does not sink
// through a 5 mm box wall; nconmax/njmax/nstack sized from the number of items and boxes
// (CellMjcfExtras::nconmax_extra reserves more, e.g. for the avatar).
//
// Rzeppa rig (kind rzeppa_rig, cellmate/sim/rzeppa_rig.hpp): a static support body "<id>" at the rig's pose
// (F_S) holding the tool shaft "<id>_tool" (cylinder from S along +z) and the support block "<id>_support"; and
// a body "<id>_housing" welded to the holding robot's last link at the flange: a cylinder "<id>_housing" from the
// flange along its z to H + housing_radius carrying the object's `mass` (solid-cylinder inertia about its own
// centre). Every rig geom is visual only (contype = conaffinity = 0): the engagement is RzeppaRig's spring.
// Albedo: the object's, else tool and support 0.1, housing 0.6. Sphere items: a free sphere of `radius`.
//
// Objects with a pose relative to a robot link are not supported (parents are objects). Only one ft_sensor per
// robot, on the flange (it carries the gripper).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/robot/robot_model.hpp"
#include "cellmate/sim/appearance.hpp"
#include "cellmate/sim/mjcf.hpp"
#include "cellmate/sim/sleep.hpp"

namespace cellmate::sim {

/// Gripper geometry and limits (Franka Hand-like).
inline constexpr double kGripperMaxWidth = 0.08;    ///< m, total opening (0.04 per finger)
inline constexpr double kGripperForceLimit = 70.0;  ///< N, grasp (squeeze) force limit of each finger's servo
inline constexpr double kGripperTcpZ =
    0.084;                                    ///< m, grasp point along the gripper's z from its mount (default fingers)
inline constexpr double kFingerBaseZ = 0.05;  ///< m, the palm's face (the fingers' base) from the mount
inline constexpr double kTcpAboveTips = 0.02;  ///< m, the grasp point above the pads' tips
/// The grasp point along the gripper's z for pads `finger_length` long (0.054 m gives kGripperTcpZ).
constexpr double gripper_tcp_z(double finger_length) noexcept { return kFingerBaseZ + finger_length - kTcpAboveTips; }
/// How far the conveyor belt body travels before it is moved back (m); the belt geom is this much longer than
/// the frame.
inline constexpr double kBeltWrap = 0.1;

/// Raw MJCF added to the generated document (e.g. the human avatar), and simulation options.
struct CellMjcfExtras {
  std::vector<std::string> bodies;  ///< children of <worldbody>
  std::string assets;               ///< children of <asset>
  std::string contact;              ///< children of <contact>
  std::string actuators;            ///< children of <actuator>
  std::string sensors;              ///< children of <sensor>
  /// Appearance of geoms of the extra bodies: the first entry whose prefix starts the geom's body name wins.
  std::vector<std::pair<std::string, GeomAppearance>> appearance_by_body_prefix;
  std::string integrator = "Euler";
  /// Free objects at rest sleep until something moving comes near (sleep.hpp); enabled by default.
  SleepOptions sleep;
  /// Contacts reserved beyond the cell's own estimate (100 + 20 per box or item), e.g. for the avatar's geoms.
  std::size_t nconmax_extra = 50;
};

/// Mass properties of what hangs below the flange (F/T sensor body + gripper), which the algorithms'
/// RobotModel does not contain. Flange frame (last link · tool()).
struct Payload {
  double mass = 0.0;            ///< kg
  Vec3 com = Vec3::Zero();      ///< m, in the flange frame
  Mat3 inertia = Mat3::Zero();  ///< kg·m², about the centre of mass, flange-frame axes
};

struct GripperBinding {
  int palm_body = -1;
  int finger_body[2] = {-1, -1};  ///< left (+y), right (−y)
  int finger_joint[2] = {-1, -1};
  int qpos_adr[2] = {-1, -1};
  int dof_adr[2] = {-1, -1};
  /// Position servos, one per finger (independent, not coupled: each closes until its own pad stalls, so an
  /// off-centre item is held where it is instead of being dragged to the centre). ctrl = finger opening, m.
  int actuator[2] = {-1, -1};
  int tcp_site = -1;
};

struct FtBinding {
  std::string sensor_id;
  int body = -1;
  int site = -1;
  int force_adr = -1;   ///< index into sensordata of fx fy fz (N, site frame)
  int torque_adr = -1;  ///< index into sensordata of mx my mz (N·m, site frame)
};

struct CellRobot {
  std::string id;
  std::string prefix;       ///< "<id>/"
  robot::RobotModel model;  ///< with the scenario's base: world_T_link0 matches the simulator
  RobotBinding binding;
  bool has_gripper = false;
  GripperBinding gripper;
  std::optional<FtBinding> ft;
  Iso3 flange_T_mount = Iso3::Identity();  ///< where the gripper (or F/T sensor) is mounted
  Iso3 flange_T_tcp = Iso3::Identity();    ///< the gripper's grasp point (pad centre), gripper frame axes
};

struct CellObject {
  std::string id;
  io::ObjectKind kind = io::ObjectKind::kTable;
  int body_id = -1;
  int qpos_adr = -1;  ///< free joint: 7 qpos (x y z, qw qx qy qz); −1 when static
  int dof_adr = -1;   ///< free joint: 6 dofs (linear world, angular body); −1 when static
};

/// A connect (ball-joint) equality holding an item to a robot's tool (io::ObjectSpec::held_by): its anchor is the
/// tool point at the start, fixed in the item's frame and in the robot's last link's; set by CellWorld::build after
/// the initial state (MuJoCo would take it from qpos0, not from initial_q). Several grips hold the item rigidly.
struct HeldGrip {
  std::string object_id;
  int robot = -1;        ///< index into robots()
  int eq_id = -1;        ///< mjModel equality id
  int object_body = -1;  ///< the item's body
  int link_body = -1;    ///< the robot's last link's body
};

struct ConveyorBinding {
  std::string object_id;
  int belt_body = -1;
  int joint = -1;
  int qpos_adr = -1;
  int dof_adr = -1;
  double speed = 0.0;  ///< m/s along the conveyor's x
  // Indexing (scenario `hold_zone`): the belt stops while an item's centre is within hold_zone of the
  // downstream end, on the belt (|y| inside, up to 0.2 m above its top), in the frame body's coordinates.
  double hold_zone = 0.0;
  int frame_body = -1;
  Vec3 half_size = Vec3::Zero();
  std::vector<int> item_bodies;  ///< the scenario's free items (filled at build; read in pre_step)
  bool holding = false;          ///< the sensor sees an item: the belt stands still
};

struct JigBinding {
  std::string object_id;
  int joint = -1;
  int qpos_adr = -1;
  int dof_adr = -1;
  double speed = 0.0;  ///< rad/s about the panel's z
};

/// The MJCF document of a scenario's cell (see the header comment), with `extras` spliced in.
Result<std::string> cell_mjcf(const io::Scenario& scenario, const CellMjcfExtras& extras = {});

class CellWorld {
 public:
  /// Generates, compiles and binds the cell; writes initial_q (and the position servos' ctrl), opens the
  /// grippers, sets belts and jigs moving and runs mj_forward.
  static Result<CellWorld> build(const io::Scenario& scenario, const CellMjcfExtras& extras = {});

  World& world() noexcept { return world_; }
  const World& world() const noexcept { return world_; }
  const std::string& mjcf() const noexcept { return mjcf_; }
  /// One entry per mjModel geom.
  const SceneAppearance& appearance() const noexcept { return appearance_; }

  const std::vector<CellRobot>& robots() const noexcept { return robots_; }
  const std::vector<CellObject>& objects() const noexcept { return objects_; }
  /// nullptr when no object has that id.
  const CellObject* object(std::string_view id) const noexcept;
  /// World pose of object `id`'s body (its bounding box centre frame) after the last mj_forward/mj_step;
  /// nullopt when no object has that id.
  std::optional<Iso3> object_pose(std::string_view id) const noexcept;
  /// World pose of robot `robot`'s gripper TCP site (between the pads, gripper axes); nullopt without a gripper.
  std::optional<Iso3> tcp_pose(int robot) const noexcept;
  const std::vector<ConveyorBinding>& conveyors() const noexcept { return conveyors_; }
  const std::vector<JigBinding>& jigs() const noexcept { return jigs_; }
  const std::vector<HeldGrip>& grips() const noexcept { return grips_; }
  /// The distance between grip k's two anchor points (its constraint's violation, m) after the last
  /// mj_forward/mj_step: 0 for a grip that holds exactly. NaN for k out of range. Allocation-free.
  double grip_error(std::size_t k) const noexcept;

  /// Enforces belt and jig velocities and wraps the belts; call before every mj_step. Allocation-free.
  void pre_step() noexcept;
  /// pre_step() then mj_step.
  void step() noexcept;

  /// Target opening of robot `robot`'s gripper (m, clamped to [0, kGripperMaxWidth]); false without a gripper.
  bool set_gripper(int robot, double width_m) noexcept;
  /// Current opening (distance between the pads, m); 0 without a gripper.
  double gripper_width(int robot) const noexcept;
  /// Mass properties of everything mounted below robot `robot`'s flange, at the current finger positions
  /// (uses the last mj_forward/mj_step's kinematics).
  Payload gripper_payload(int robot) const;
  /// Which free objects sleep (updated by pre_step()).
  SleepManager& sleeping() noexcept { return sleep_; }
  const SleepManager& sleeping() const noexcept { return sleep_; }

 private:
  World world_;
  std::string mjcf_;
  SceneAppearance appearance_;
  std::vector<CellRobot> robots_;
  std::vector<CellObject> objects_;
  std::vector<ConveyorBinding> conveyors_;
  std::vector<JigBinding> jigs_;
  std::vector<HeldGrip> grips_;
  SleepManager sleep_;
  CellWorld(World w) : world_(std::move(w)) {}
};

}  // namespace cellmate::sim
