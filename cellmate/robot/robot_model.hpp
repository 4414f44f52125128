// cellmate/robot/robot_model.hpp — the immutable description of a serial robot.
//
// Like MuJoCo's mjModel: a RobotModel is built once (RobotModel::Builder), validated, and then only
// read. Everything that changes with the robot's state (frames, Jacobians, ...) lives in the
// functions of kinematics.hpp / dynamics.hpp and their small data structs.
//
// Frames and numbering (as in the seeds' DH tables):
//  - link 0 is the base (it does not move); link k (1 ≤ k ≤ n) is moved by joint k−1 (0-based in
//    code, joint k in the papers' 1-based numbering). Link k's frame is DH frame k.
//  - `base()` is world_T_link0, where the robot stands; `tool()` is linkn_T_tool (flange to TCP).
//  - Joint j moves link j+1 relative to link j as
//        link_j_T_link_{j+1}(q_j) = pre_j · Motion(axis_j, q_j + offset_j) · post_j
//    where Motion is a rotation about `axis` (revolute) or a translation along it (prismatic).
//    This one form holds standard DH, modified DH and URDF joints, and maps 1:1 onto KDL segments.
//  - `offset` turns the user's joint convention (the manufacturer's, the one the controller and
//    the papers' tables use) into the geometric angle of the kinematic model.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"

namespace cellmate::robot {

enum class JointType { kRevolute, kPrismatic };

const char* to_string(JointType type) noexcept;

/// Limits in the user's joint convention (of q, not of q + offset).
struct JointLimits {
  double lower = -1e9;    ///< rad (revolute) or m (prismatic)
  double upper = 1e9;     ///< rad or m
  double velocity = 1e9;  ///< rad/s or m/s, > 0
  double effort = 1e9;    ///< N·m or N, > 0
};

/// Mass properties of one link.
struct Inertial {
  double mass = 0.0;            ///< kg, ≥ 0
  Vec3 com = Vec3::Zero();      ///< centre of mass in the link frame, m
  Mat3 inertia = Mat3::Zero();  ///< rotational inertia about the centre of mass, link-frame axes, kg·m²
};

/// A collision primitive attached to a link, in the link frame.
struct CollisionShape {
  enum class Kind { kSphere, kCapsule };
  Kind kind = Kind::kSphere;
  Vec3 p0 = Vec3::Zero();  ///< sphere centre, or first end of the capsule's segment, m
  Vec3 p1 = Vec3::Zero();  ///< second end of the capsule's segment (unused for a sphere), m
  double radius = 0.0;     ///< m, > 0

  static CollisionShape sphere(const Vec3& centre, double radius) { return {Kind::kSphere, centre, centre, radius}; }
  static CollisionShape capsule(const Vec3& a, const Vec3& b, double radius) { return {Kind::kCapsule, a, b, radius}; }
};

struct Joint {
  std::string name;
  JointType type = JointType::kRevolute;
  Iso3 pre = Iso3::Identity();   ///< fixed transform before the joint motion
  Vec3 axis = Vec3::UnitZ();     ///< unit axis, in the frame after `pre`
  double offset = 0.0;           ///< geometric value = q + offset (rad or m)
  Iso3 post = Iso3::Identity();  ///< fixed transform after the joint motion
  JointLimits limits;
};

struct Link {
  std::string name;
  Inertial inertial;  ///< ignored for link 0 (the base does not move)
  std::vector<CollisionShape> collision;
};

/// One row of a DH table. For a revolute joint `theta` is the offset added to q; for a prismatic
/// joint `d` is.
struct DhParameters {
  double a = 0.0;      ///< m
  double alpha = 0.0;  ///< rad
  double d = 0.0;      ///< m
  double theta = 0.0;  ///< rad
};

/// Standard (distal, Denavit–Hartenberg 1955 / Spong): T = Rz(θ) Tz(d) Tx(a) Rx(α).
/// Modified (proximal, Craig): T = Rx(α) Tx(a) Rz(θ) Tz(d), with (a, α) of the previous link.
enum class DhConvention { kStandard, kModified };

class RobotModel {
 public:
  class Builder;

  const std::string& name() const noexcept { return name_; }
  /// Where the model's numbers come from (seed, datasheet, paper): shown by `cellmate robots`.
  const std::string& source() const noexcept { return source_; }
  int dof() const noexcept { return static_cast<int>(joints_.size()); }
  const std::vector<Joint>& joints() const noexcept { return joints_; }
  const Joint& joint(int j) const { return joints_.at(static_cast<size_t>(j)); }
  /// links()[0] is the base, links()[k] is moved by joint k−1; size dof() + 1.
  const std::vector<Link>& links() const noexcept { return links_; }
  const Link& link(int k) const { return links_.at(static_cast<size_t>(k)); }
  int num_links() const noexcept { return static_cast<int>(links_.size()); }
  /// world_T_link0.
  const Iso3& base() const noexcept { return base_; }
  /// link_n_T_tool.
  const Iso3& tool() const noexcept { return tool_; }
  /// Gravity acceleration in the world frame, m/s².
  const Vec3& gravity() const noexcept { return gravity_; }

  JointVector lower_limits() const;
  JointVector upper_limits() const;
  JointVector velocity_limits() const;
  JointVector effort_limits() const;
  /// True when every q_j lies within its limits (with `tolerance`, rad or m).
  bool within_limits(const JointVector& q, double tolerance = 0.0) const;

  std::optional<int> link_index(std::string_view link_name) const;
  std::optional<int> joint_index(std::string_view joint_name) const;

  /// Checks every invariant; the Builder calls it, so a RobotModel you hold is always valid.
  Status validate() const;

  /// A copy standing at another place in the world (base pose) — a model is otherwise immutable.
  RobotModel with_base(const Iso3& world_T_base) const;
  /// A copy with another tool (flange to TCP).
  RobotModel with_tool(const Iso3& flange_T_tool) const;
  /// A copy carrying a rigid payload on the last link (a gripper, a held part): `payload` in the last link's
  /// (flange) frame is merged into that link's inertial (mass, centre of mass, parallel-axis inertia), so that
  /// gravity and dynamics terms include it. Adding a payload of mass 0 returns an identical model.
  RobotModel with_payload(const Inertial& payload) const;

 private:
  RobotModel() = default;
  std::string name_;
  std::string source_;
  std::vector<Joint> joints_;
  std::vector<Link> links_;
  Iso3 base_ = Iso3::Identity();
  Iso3 tool_ = Iso3::Identity();
  Vec3 gravity_{0.0, 0.0, -9.81};
};

class RobotModel::Builder {
 public:
  explicit Builder(std::string name);

  Builder& source(std::string citation);
  /// The base link (link 0): name and collision shapes; its inertia is ignored.
  Builder& base_link(Link link);
  /// Appends a joint and the link it moves.
  Builder& add_joint(Joint joint, Link link);
  /// Appends a joint from one DH row (see DhConvention) and the link it moves.
  Builder& add_dh(DhConvention convention, JointType type, const DhParameters& dh, const JointLimits& limits, Link link,
                  std::string joint_name = {});
  Builder& base(const Iso3& world_T_base);
  Builder& tool(const Iso3& flange_T_tool);
  Builder& gravity(const Vec3& g);

  /// Validates and returns the model, or the first inconsistency found.
  Result<RobotModel> build() const;

 private:
  RobotModel m_;
};

/// The joint transform pre · Motion(axis, q + offset) · post for one joint.
Iso3 joint_transform(const Joint& joint, double q);

/// Elementary transforms (handy for writing robot descriptions).
Iso3 rot_x(double angle);
Iso3 rot_y(double angle);
Iso3 rot_z(double angle);
Iso3 trans(double x, double y, double z);

}  // namespace cellmate::robot
