// cellmate/sim/mjcf.hpp — MuJoCo models (MJCF) generated from the RobotModel the algorithms use, so that
// simulator and algorithms agree on kinematics, inertias, limits and collision shapes.
//
// Frame mapping (one MuJoCo body per cellmate link, body frame == link frame):
//   cellmate:  link_j_T_link_{j+1}(q) = pre · Motion(axis, q + offset) · post
//   MuJoCo:    the child body is placed at  pre · Motion(axis, offset) · post  (its frame at qpos = 0), and
//              its hinge/slide sits at  pos = post⁻¹ · 0,  axis = post⁻¹.R · axis  in the child's own frame.
//   MuJoCo moves a body about (along) a joint axis through its anchor, both fixed in the child frame, by
//   qpos − ref (ref = 0). That motion is post⁻¹ · Motion(axis, q) · post, so the body ends up at
//   pre · Motion(axis, offset) · post · post⁻¹ · Motion(axis, q) · post = pre · Motion(axis, q + offset) · post.
//   Hence MuJoCo qpos == cellmate q, body xpos/xquat == forward_kinematics' world_T_link, and <inertial>,
//   geoms and joint ranges can be copied from the link/joint unchanged (all already in link frame / q units;
//   the inertia is written as principal axes + diaginertia, see mjcf.cpp for why not fullinertia).
//   Why not one body per joint frame (after `pre`): it would need extra bodies or re-expressed inertials, and
//   body poses would no longer be the link frames the algorithms, sensors and logs talk about.
//   Verified numerically in tests/sim/test_mjcf.cpp for every built-in robot and for random robots with
//   offsets, arbitrary pre/post/axes, prismatic joints, tilted bases and odd gravity: poses, mj_fullM and
//   qfrc_bias agree with forward_kinematics, mass_matrix and C(q, q̇)q̇ + g(q) to ~1e-15 (tested at 1e-12).
//
// What the generated model leaves at MuJoCo's defaults on purpose: joint armature (unless
// RobotMjcfOptions::armature sets it: a position servo's reflected motor inertia), damping and frictionloss
// are zero (MuJoCo's default), so mj_fullM == M(q) and qfrc_bias == C(q, q̇)q̇ + g(q) exactly; add them in a
// scenario if a real robot's friction is wanted, knowing the algorithms' models do not contain them.
//
// Self-collision is off by default: with it on, the built-in robots' collision envelopes (conservative
// capsules) already overlap between links two apart at q = 0 (lwr4, m20ia, smart_six, sia5f wrists), which
// MuJoCo would push apart. Pairs that always touch need excluding (SRDF-style) before self_collision is useful.
//
// MuJoCo 2.2.2 reports MJCF and compile errors through mj_loadXML (World::from_xml returns them), but
// calls mju_error, which exits the process, for a few internal failures (allocation, an empty VFS file —
// the latter is caught here); no error handler is installed.
//
// Names: every body, joint, geom, site and actuator is `prefix + name` (link names for bodies, joint names
// for joints and actuators, "<link>_geom<i>" for geoms, "tool" for the tool site), so several robots,
// even two of the same kind with different prefixes, can live in one world.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/robot/robot_model.hpp"

// MuJoCo's C types, forward-declared so that including this header does not pull in mujoco.h.
struct mjModel_;
struct mjData_;

namespace cellmate::sim {

enum class Actuation {
  kNone,      ///< no actuators (drive the joints through qfrc_applied)
  kMotor,     ///< torque/force motor per joint, gear 1, ctrl in N·m or N, ctrlrange ±effort limit
  kPosition,  ///< position servo per joint: τ = kp (ctrl − q) − kv q̇, ctrl in q units, force clamped to ±effort
};

struct RobotMjcfOptions {
  /// Prepended to every name; "" keeps the model's names (unique across different built-in robots).
  std::string prefix;
  Actuation actuation = Actuation::kMotor;
  /// Position-servo gains (Actuation::kPosition): one value for every joint, or one per joint. N·m/rad, N·m·s/rad.
  std::vector<double> kp{100.0};
  std::vector<double> kv{10.0};
  /// Joint armature (reflected motor inertia, kg·m² or kg): empty (0), one value for every joint, or one per joint.
  /// Non-zero armature makes mj_fullM = M(q) + diag(armature), no longer the algorithms' M(q).
  std::vector<double> armature;
  /// Collisions between the robot's own links. Adjacent links never collide, and the links the mount carries
  /// (link 1 and any behind prismatic joints only) never touch the world body's geoms (the floor): their
  /// collision envelopes overlap the surface they stand on.
  bool self_collision = false;
  /// world_T_link0; the model's base() when not set. To keep simulator and algorithms in agreement, prefer
  /// generating from model.with_base(pose): the algorithms then use the same base.
  std::optional<Iso3> base;
  /// MuJoCo collision bitmasks of the robot's geoms.
  int contype = 1;
  int conaffinity = 1;
  /// RGBA of the robot's geoms.
  Vec4 rgba{0.8, 0.8, 0.8, 1.0};
  /// MJCF placed in the last link's body right after the tool site (e.g. a gripper's body tree).
  std::string tool_children;
};

/// The robot's MJCF <body> tree (a child of <worldbody>): link 0 (static, at the base pose) holding links 1…n.
std::string robot_mjcf(const robot::RobotModel& model, const RobotMjcfOptions& options);
/// The robot's actuator elements (children of <actuator>), empty for Actuation::kNone.
std::string robot_actuators_mjcf(const robot::RobotModel& model, const RobotMjcfOptions& options);
/// <exclude> elements (children of <contact>): link 0–link 1, the carried links against the world body, and,
/// without self_collision, every pair of the robot's links.
std::string robot_contact_mjcf(const robot::RobotModel& model, const RobotMjcfOptions& options);

struct WorldRobot {
  robot::RobotModel model;
  RobotMjcfOptions options;
};

struct WorldMjcfOptions {
  std::string name = "cellmate";
  double timestep = 1e-3;  ///< s
  /// "Euler" (semi-implicit, MuJoCo's default), "RK4" or "implicit" (stable with large servo kv).
  std::string integrator = "Euler";
  /// World gravity; the robots' gravity() when not set (they must then all agree).
  std::optional<Vec3> gravity;
  bool ground_plane = true;
  /// Friction cone, "pyramidal" or "elliptic"; empty: MuJoCo's default (pyramidal).
  std::string cone;
  /// Frictional-to-normal constraint impedance ratio; MuJoCo's default (1) when not set.
  std::optional<double> impratio;
  /// Multi-point convex–convex collision (<flag multiccd="enable"/>).
  bool multiccd = false;
  /// Preallocated contacts and constraint rows and the stack (<size nconmax njmax nstack>); MuJoCo's defaults when
  /// not set.
  struct Size {
    std::size_t nconmax = 0;
    std::size_t njmax = 0;
    std::size_t nstack = 0;
  };
  std::optional<Size> size;
  /// Raw MJCF bodies appended to <worldbody> (items, tables, boxes, …).
  std::vector<std::string> extra_bodies;
  /// Raw MJCF appended to <asset>, <contact>, <actuator>, <sensor> (for the extra bodies).
  std::string extra_assets;
  std::string extra_contact;
  std::string extra_actuators;
  std::string extra_sensors;
  /// Raw MJCF for <equality> (joint couplings); the section is written only when this is not empty.
  std::string extra_equality;
};

/// A complete <mujoco> document with the robots at their base poses, a ground plane and the extra bodies.
/// Fails when robots' gravities differ and no gravity is given, a name prefix is repeated, or an option is out
/// of range (timestep ≤ 0, unknown integrator or cone, impratio ≤ 0, wrong number of servo gains).
Result<std::string> world_mjcf(const std::vector<WorldRobot>& robots, const WorldMjcfOptions& options);

/// A compiled MuJoCo model and its data, owned (move-only). Only cellmate/sim touches the raw pointers.
class World {
 public:
  /// Compiles an MJCF document held in memory (through MuJoCo's virtual file system); MuJoCo's own error
  /// message is returned on failure.
  static Result<World> from_xml(std::string_view mjcf);

  mjModel_* model() noexcept { return model_.get(); }
  const mjModel_* model() const noexcept { return model_.get(); }
  mjData_* data() noexcept { return data_.get(); }
  const mjData_* data() const noexcept { return data_.get(); }

 private:
  struct ModelDeleter {
    void operator()(mjModel_* m) const noexcept;
  };
  struct DataDeleter {
    void operator()(mjData_* d) const noexcept;
  };
  std::unique_ptr<mjModel_, ModelDeleter> model_;
  std::unique_ptr<mjData_, DataDeleter> data_;
};

/// Where one robot's joints, bodies and actuators live in a compiled world (looked up by name once, so that a
/// control loop indexes arrays directly).
struct RobotBinding {
  int dof = 0;
  std::vector<int> qpos_adr;     ///< per joint, index into qpos
  std::vector<int> dof_adr;      ///< per joint, index into qvel / qfrc_* / the rows of M
  std::vector<int> body_id;      ///< per link 0…n
  std::vector<int> actuator_id;  ///< per joint, −1 without actuators
  int tool_site = -1;
};

/// Looks the robot (with the prefix it was generated with) up in a compiled model.
Result<RobotBinding> bind_robot(const mjModel_* model, const robot::RobotModel& robot, const std::string& prefix);

}  // namespace cellmate::sim
