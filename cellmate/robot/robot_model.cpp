#include "cellmate/robot/robot_model.hpp"

#include <cmath>
#include <set>
#include <sstream>

#include <Eigen/Eigenvalues>

namespace cellmate::robot {

const char* to_string(JointType type) noexcept {
  switch (type) {
    case JointType::kRevolute:
      return "revolute";
    case JointType::kPrismatic:
      return "prismatic";
  }
  return "?";
}

Iso3 rot_x(double angle) { return Iso3(AngleAxis(angle, Vec3::UnitX())); }
Iso3 rot_y(double angle) { return Iso3(AngleAxis(angle, Vec3::UnitY())); }
Iso3 rot_z(double angle) { return Iso3(AngleAxis(angle, Vec3::UnitZ())); }
Iso3 trans(double x, double y, double z) {
  Iso3 t = Iso3::Identity();
  t.translation() = Vec3(x, y, z);
  return t;
}

Iso3 joint_transform(const Joint& joint, double q) {
  // Fast paths for the common shapes (DH: pre = I and a z axis; URDF: post = I): this runs per joint in
  // every dynamics call.
  const double v = q + joint.offset;
  Iso3 motion = Iso3::Identity();
  if (joint.type == JointType::kRevolute) {
    if (joint.axis == Vec3::UnitZ()) {
      const double c = std::cos(v), s = std::sin(v);
      motion.linear() << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
    } else {
      motion.linear() = AngleAxis(v, joint.axis).toRotationMatrix();
    }
  } else {
    motion.translation() = v * joint.axis;
  }
  const bool pre_identity = joint.pre.matrix() == Mat4::Identity();
  const bool post_identity = joint.post.matrix() == Mat4::Identity();
  if (pre_identity && post_identity) return motion;
  if (pre_identity) return motion * joint.post;
  if (post_identity) return joint.pre * motion;
  return joint.pre * motion * joint.post;
}

// ---------------------------------------------------------------------------------------------
JointVector RobotModel::lower_limits() const {
  JointVector v(dof());
  for (int j = 0; j < dof(); ++j) v[j] = joints_[static_cast<size_t>(j)].limits.lower;
  return v;
}
JointVector RobotModel::upper_limits() const {
  JointVector v(dof());
  for (int j = 0; j < dof(); ++j) v[j] = joints_[static_cast<size_t>(j)].limits.upper;
  return v;
}
JointVector RobotModel::velocity_limits() const {
  JointVector v(dof());
  for (int j = 0; j < dof(); ++j) v[j] = joints_[static_cast<size_t>(j)].limits.velocity;
  return v;
}
JointVector RobotModel::effort_limits() const {
  JointVector v(dof());
  for (int j = 0; j < dof(); ++j) v[j] = joints_[static_cast<size_t>(j)].limits.effort;
  return v;
}

bool RobotModel::within_limits(const JointVector& q, double tolerance) const {
  if (q.size() != dof()) return false;
  for (int j = 0; j < dof(); ++j) {
    const JointLimits& l = joints_[static_cast<size_t>(j)].limits;
    if (!(q[j] >= l.lower - tolerance && q[j] <= l.upper + tolerance)) return false;
  }
  return true;
}

std::optional<int> RobotModel::link_index(std::string_view link_name) const {
  for (size_t k = 0; k < links_.size(); ++k)
    if (links_[k].name == link_name) return static_cast<int>(k);
  return std::nullopt;
}

std::optional<int> RobotModel::joint_index(std::string_view joint_name) const {
  for (size_t j = 0; j < joints_.size(); ++j)
    if (joints_[j].name == joint_name) return static_cast<int>(j);
  return std::nullopt;
}

RobotModel RobotModel::with_base(const Iso3& world_T_base) const {
  RobotModel m = *this;
  m.base_ = world_T_base;
  return m;
}

RobotModel RobotModel::with_tool(const Iso3& flange_T_tool) const {
  RobotModel m = *this;
  m.tool_ = flange_T_tool;
  return m;
}

RobotModel RobotModel::with_payload(const Inertial& payload) const {
  RobotModel m = *this;
  if (m.links_.empty() || !(payload.mass > 0.0)) return m;
  Inertial& a = m.links_.back().inertial;
  const double M = a.mass + payload.mass;
  const Vec3 c = (a.mass * a.com + payload.mass * payload.com) / M;
  // Parallel-axis theorem: each body's inertia about the common centre of mass, then summed.
  const auto shifted = [&](const Inertial& b) {
    const Vec3 r = b.com - c;
    return Mat3(b.inertia + b.mass * (r.squaredNorm() * Mat3::Identity() - r * r.transpose()));
  };
  const Mat3 I = shifted(a) + shifted(payload);
  a.mass = M;
  a.com = c;
  a.inertia = I;
  return m;
}

namespace {

bool finite(const Iso3& t) { return t.matrix().allFinite(); }

bool is_rigid(const Iso3& t) {
  const Mat3 r = t.linear();
  return finite(t) && (r.transpose() * r - Mat3::Identity()).norm() < 1e-9 && r.determinant() > 0.0;
}

std::string invalid(const RobotModel& m, const std::string& what) { return "robot '" + m.name() + "': " + what; }

Status check_inertial(const RobotModel& m, const Link& link) {
  const Inertial& in = link.inertial;
  auto fail = [&](const std::string& what) {
    return Status(make_error(ErrorCode::kInvalidModel, invalid(m, "link '" + link.name + "' " + what)));
  };
  if (!std::isfinite(in.mass) || in.mass < 0.0) return fail("has a negative or non-finite mass");
  if (!in.com.allFinite()) return fail("has a non-finite centre of mass");
  if (!in.inertia.allFinite()) return fail("has a non-finite inertia");
  if ((in.inertia - in.inertia.transpose()).norm() > 1e-12 * (1.0 + in.inertia.norm()))
    return fail("has a non-symmetric inertia");
  const Eigen::SelfAdjointEigenSolver<Mat3> es(in.inertia);
  const Vec3 p = es.eigenvalues();
  const double tol = 1e-12 * (1.0 + p.cwiseAbs().maxCoeff());
  if (p.minCoeff() < -tol) return fail("has an inertia that is not positive semi-definite");
  // Principal moments of a real body obey the triangle inequality (Ixx + Iyy ≥ Izz, ...).
  if (p[0] + p[1] < p[2] - tol) return fail("has principal moments that violate the triangle inequality");
  return {};
}

}  // namespace

Status RobotModel::validate() const {
  auto fail = [&](const std::string& what) {
    return Status(make_error(ErrorCode::kInvalidModel, invalid(*this, what)));
  };
  if (name_.empty()) return make_error(ErrorCode::kInvalidModel, "robot has no name");
  if (joints_.empty()) return fail("has no joints");
  if (dof() > kMaxDof) return fail("has " + std::to_string(dof()) + " joints; at most " + std::to_string(kMaxDof));
  if (links_.size() != joints_.size() + 1) return fail("needs one link per joint plus the base link");
  if (!is_rigid(base_)) return fail("base pose is not a rigid transform");
  if (!is_rigid(tool_)) return fail("tool pose is not a rigid transform");
  if (!gravity_.allFinite()) return fail("gravity is not finite");

  std::set<std::string> names;
  for (const Joint& j : joints_) {
    const std::string jn = "joint '" + j.name + "'";
    if (j.name.empty()) return fail("has a joint without a name");
    if (!names.insert("j:" + j.name).second) return fail("has two joints named '" + j.name + "'");
    if (!is_rigid(j.pre) || !is_rigid(j.post)) return fail(jn + " has a fixed transform that is not rigid");
    if (!j.axis.allFinite() || std::abs(j.axis.norm() - 1.0) > 1e-9) return fail(jn + " axis is not a unit vector");
    if (!std::isfinite(j.offset)) return fail(jn + " offset is not finite");
    const JointLimits& l = j.limits;
    if (std::isnan(l.lower) || std::isnan(l.upper) || !(l.lower <= l.upper))
      return fail(jn + " has lower limit above upper limit");
    if (!(l.velocity > 0.0)) return fail(jn + " velocity limit must be > 0");
    if (!(l.effort > 0.0)) return fail(jn + " effort limit must be > 0");
  }
  for (size_t k = 0; k < links_.size(); ++k) {
    const Link& link = links_[k];
    if (link.name.empty()) return fail("has a link without a name");
    if (!names.insert("l:" + link.name).second) return fail("has two links named '" + link.name + "'");
    if (k > 0) {
      if (Status s = check_inertial(*this, link); !s) return s;
    }
    for (const CollisionShape& c : link.collision) {
      if (!c.p0.allFinite() || !c.p1.allFinite() || !std::isfinite(c.radius) || !(c.radius > 0.0))
        return fail("link '" + link.name + "' has a collision shape with a bad size");
    }
  }
  return {};
}

// ---------------------------------------------------------------------------------------------
RobotModel::Builder::Builder(std::string name) { m_.name_ = std::move(name); }

RobotModel::Builder& RobotModel::Builder::source(std::string citation) {
  m_.source_ = std::move(citation);
  return *this;
}

RobotModel::Builder& RobotModel::Builder::base_link(Link link) {
  if (m_.links_.empty())
    m_.links_.push_back(std::move(link));
  else
    m_.links_[0] = std::move(link);
  return *this;
}

RobotModel::Builder& RobotModel::Builder::add_joint(Joint joint, Link link) {
  if (m_.links_.empty()) m_.links_.push_back(Link{"base_link", {}, {}});
  if (joint.name.empty()) joint.name = "joint" + std::to_string(m_.joints_.size() + 1);
  if (link.name.empty()) link.name = "link" + std::to_string(m_.joints_.size() + 1);
  m_.joints_.push_back(std::move(joint));
  m_.links_.push_back(std::move(link));
  return *this;
}

RobotModel::Builder& RobotModel::Builder::add_dh(DhConvention convention, JointType type, const DhParameters& dh,
                                                 const JointLimits& limits, Link link, std::string joint_name) {
  Joint j;
  j.name = std::move(joint_name);
  j.type = type;
  j.axis = Vec3::UnitZ();
  j.limits = limits;
  // The joint variable enters either θ (revolute) or d (prismatic); the other one is fixed.
  const Iso3 fixed_z = type == JointType::kRevolute ? trans(0, 0, dh.d) : rot_z(dh.theta);
  j.offset = type == JointType::kRevolute ? dh.theta : dh.d;
  if (convention == DhConvention::kStandard) {
    // Rz(θ) Tz(d) Tx(a) Rx(α); Rz and Tz commute, so the fixed one of them goes after the motion.
    j.pre = Iso3::Identity();
    j.post = fixed_z * trans(dh.a, 0, 0) * rot_x(dh.alpha);
  } else {
    // Rx(α) Tx(a) Rz(θ) Tz(d)
    j.pre = rot_x(dh.alpha) * trans(dh.a, 0, 0);
    j.post = fixed_z;
  }
  return add_joint(std::move(j), std::move(link));
}

RobotModel::Builder& RobotModel::Builder::base(const Iso3& world_T_base) {
  m_.base_ = world_T_base;
  return *this;
}
RobotModel::Builder& RobotModel::Builder::tool(const Iso3& flange_T_tool) {
  m_.tool_ = flange_T_tool;
  return *this;
}
RobotModel::Builder& RobotModel::Builder::gravity(const Vec3& g) {
  m_.gravity_ = g;
  return *this;
}

Result<RobotModel> RobotModel::Builder::build() const {
  if (Status s = m_.validate(); !s) return s.error();
  return m_;
}

}  // namespace cellmate::robot
