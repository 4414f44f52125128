#include "cellmate/sim/mjcf.hpp"

#include "cellmate/sim/mjcf_text.hpp"

#include <mujoco/mujoco.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>
#include <sstream>

namespace cellmate::sim {
namespace {

using robot::CollisionShape;
using robot::JointType;
using robot::RobotModel;

// Limits at or beyond this are cellmate's "unbounded" defaults (1e9): no MuJoCo range for them.
constexpr double kUnbounded = 1e8;

using mjcf_text::num;
using mjcf_text::pose_attrs;
using mjcf_text::quat;
using mjcf_text::vec;
using mjcf_text::xml_escape;

std::string name_attr(const RobotMjcfOptions& o, std::string_view name) {
  return "name=\"" + xml_escape(o.prefix) + xml_escape(name) + "\"";
}

Iso3 motion(const robot::Joint& j, double value) {
  Iso3 t = Iso3::Identity();
  if (j.type == JointType::kRevolute)
    t.linear() = AngleAxis(value, j.axis.normalized()).toRotationMatrix();
  else
    t.translation() = j.axis.normalized() * value;
  return t;
}

void write_geoms(std::ostringstream& out, const robot::Link& link, const RobotMjcfOptions& o,
                 const std::string& indent) {
  const std::string rgba = num(o.rgba[0]) + " " + num(o.rgba[1]) + " " + num(o.rgba[2]) + " " + num(o.rgba[3]);
  for (size_t i = 0; i < link.collision.size(); ++i) {
    const CollisionShape& s = link.collision[i];
    out << indent << "<geom " << name_attr(o, link.name + "_geom" + std::to_string(i));
    // A capsule whose ends coincide is a sphere; MuJoCo rejects a zero-length fromto.
    if (s.kind == CollisionShape::Kind::kSphere || (s.p1 - s.p0).norm() < 1e-12)
      out << " type=\"sphere\" pos=\"" << vec(s.p0) << "\" size=\"" << num(s.radius) << "\"";
    else
      out << " type=\"capsule\" fromto=\"" << vec(s.p0) << " " << vec(s.p1) << "\" size=\"" << num(s.radius) << "\"";
    out << " contype=\"" << o.contype << "\" conaffinity=\"" << o.conaffinity << "\" rgba=\"" << rgba << "\"/>\n";
  }
}

// Principal axes computed here rather than by MuJoCo's fullinertia: its compiler diagonalises with an
// iterative eig3 that stops near 1e-8 relative (measured: M off by 3e-8 for the Panda), Eigen's solver is
// exact to rounding, so M and the bias forces agree to ~1e-15.
std::string inertial_mjcf(const robot::Inertial& in) {
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(0.5 * (in.inertia + in.inertia.transpose()));
  Mat3 axes = eig.eigenvectors();
  if (axes.determinant() < 0.0) axes.col(2) = -axes.col(2);  // a rotation, not a reflection
  const Vec3 d = eig.eigenvalues();
  return "<inertial pos=\"" + vec(in.com) + "\" quat=\"" + quat(axes) + "\" mass=\"" + num(in.mass) +
         "\" diaginertia=\"" + vec(d) + "\"/>";
}

double gain(const std::vector<double>& g, int j) { return g.size() == 1 ? g[0] : g[static_cast<size_t>(j)]; }

}  // namespace

std::string robot_mjcf(const RobotModel& model, const RobotMjcfOptions& o) {
  std::ostringstream out;
  const Iso3 base = o.base.value_or(model.base());
  out << "<body " << name_attr(o, model.link(0).name) << " " << pose_attrs(base) << ">\n";
  write_geoms(out, model.link(0), o, "  ");
  for (int j = 0; j < model.dof(); ++j) {
    const robot::Joint& jt = model.joint(j);
    const robot::Link& link = model.link(j + 1);
    const std::string ind(2 * static_cast<size_t>(j + 1), ' ');
    // The body frame at qpos = 0 is the link frame at q = 0, offset included (see the header).
    const Iso3 body = jt.pre * motion(jt, jt.offset) * jt.post;
    const Iso3 post_inv = jt.post.inverse();
    out << ind << "<body " << name_attr(o, link.name) << " " << pose_attrs(body) << ">\n";
    out << ind << "  <joint " << name_attr(o, jt.name) << " type=\""
        << (jt.type == JointType::kRevolute ? "hinge" : "slide") << "\" pos=\"" << vec(post_inv.translation())
        << "\" axis=\"" << vec(post_inv.linear() * jt.axis.normalized()) << "\"";
    if (jt.limits.lower > -kUnbounded || jt.limits.upper < kUnbounded)
      out << " limited=\"true\" range=\"" << num(std::max(jt.limits.lower, -kUnbounded)) << " "
          << num(std::min(jt.limits.upper, kUnbounded)) << "\"";
    else
      out << " limited=\"false\"";
    // Explicit zeros: MuJoCo's defaults today, but M and the bias forces must match cellmate's dynamics.
    const double armature = o.armature.empty() ? 0.0 : o.armature[o.armature.size() == 1 ? 0 : size_t(j)];
    out << " armature=\"" << num(armature) << "\" damping=\"0\" frictionloss=\"0\" stiffness=\"0\"/>\n";
    out << ind << "  " << inertial_mjcf(link.inertial) << "\n";
    write_geoms(out, link, o, ind + "  ");
  }
  {
    const std::string ind(2 * static_cast<size_t>(model.dof() + 1), ' ');
    out << ind << "<site " << name_attr(o, "tool") << " " << pose_attrs(model.tool()) << " size=\"0.005\"/>\n";
    out << o.tool_children;
  }
  for (int j = model.dof(); j >= 0; --j) out << std::string(2 * static_cast<size_t>(j), ' ') << "</body>\n";
  return out.str();
}

std::string robot_actuators_mjcf(const RobotModel& model, const RobotMjcfOptions& o) {
  std::ostringstream out;
  if (o.actuation == Actuation::kNone) return {};
  for (int j = 0; j < model.dof(); ++j) {
    const robot::Joint& jt = model.joint(j);
    const double effort = jt.limits.effort;
    const bool effort_limited = effort < kUnbounded;
    const std::string joint = xml_escape(o.prefix) + xml_escape(jt.name);
    if (o.actuation == Actuation::kMotor) {
      out << "<motor " << name_attr(o, jt.name) << " joint=\"" << joint << "\" gear=\"1\"";
      if (effort_limited) out << " ctrllimited=\"true\" ctrlrange=\"" << num(-effort) << " " << num(effort) << "\"";
      out << "/>\n";
    } else {
      // <general> rather than <position>: MuJoCo 2.2.2's <position> has no kv; affine bias gives
      // τ = kp·ctrl − kp·q − kv·q̇.
      const double kp = gain(o.kp, j);
      const double kv = gain(o.kv, j);
      out << "<general " << name_attr(o, jt.name) << " joint=\"" << joint
          << "\" gaintype=\"fixed\" biastype=\"affine\" gainprm=\"" << num(kp) << "\" biasprm=\"0 " << num(-kp) << " "
          << num(-kv) << "\"";
      if (jt.limits.lower > -kUnbounded && jt.limits.upper < kUnbounded)
        out << " ctrllimited=\"true\" ctrlrange=\"" << num(jt.limits.lower) << " " << num(jt.limits.upper) << "\"";
      if (effort_limited) out << " forcelimited=\"true\" forcerange=\"" << num(-effort) << " " << num(effort) << "\"";
      out << "/>\n";
    }
  }
  return out.str();
}

std::string robot_contact_mjcf(const RobotModel& model, const RobotMjcfOptions& o) {
  std::ostringstream out;
  const std::string& p = o.prefix;
  auto exclude = [&](const std::string& a, const std::string& b) { out << mjcf_text::exclude(a, b); };
  // MuJoCo skips parent–child pairs except when the parent is welded to the world, as link 0 is. The links a
  // mount carries — link 1 and every link behind prismatic joints only (a slide's carriage, a mobile
  // platform) — would meet the floor, rail or table they stand on through their collision envelopes:
  // spurious contacts. They skip the world body's geoms; all other links collide with the world.
  if (model.dof() > 0) exclude(p + model.link(0).name, p + model.link(1).name);
  for (int j = 0; j < model.dof(); ++j) {
    exclude("world", p + model.link(j + 1).name);
    if (model.joint(j).type != JointType::kPrismatic) break;
  }
  if (!o.self_collision)
    for (int a = 0; a < model.num_links(); ++a)
      for (int b = a + 1; b < model.num_links(); ++b)
        if (a != 0 || b != 1) exclude(p + model.link(a).name, p + model.link(b).name);
  return out.str();
}

Result<std::string> world_mjcf(const std::vector<WorldRobot>& robots, const WorldMjcfOptions& options) {
  if (!(options.timestep > 0.0) || !std::isfinite(options.timestep))
    return make_error(ErrorCode::kInvalidArgument, "world_mjcf: timestep must be > 0, got " + num(options.timestep));
  if (options.integrator != "Euler" && options.integrator != "RK4" && options.integrator != "implicit")
    return make_error(ErrorCode::kInvalidArgument,
                      "world_mjcf: integrator must be Euler, RK4 or implicit, got '" + options.integrator + "'");
  if (!options.cone.empty() && options.cone != "pyramidal" && options.cone != "elliptic")
    return make_error(ErrorCode::kInvalidArgument,
                      "world_mjcf: cone must be pyramidal or elliptic, got '" + options.cone + "'");
  if (options.impratio && (!(*options.impratio > 0.0) || !std::isfinite(*options.impratio)))
    return make_error(ErrorCode::kInvalidArgument, "world_mjcf: impratio must be > 0, got " + num(*options.impratio));
  Vec3 gravity = options.gravity.value_or(robots.empty() ? Vec3(0, 0, -9.81) : robots.front().model.gravity());
  std::set<std::string> prefixes;
  for (const WorldRobot& r : robots) {
    if (!options.gravity && !r.model.gravity().isApprox(gravity, 1e-12))
      return make_error(ErrorCode::kInvalidArgument, "world_mjcf: robots disagree on gravity (" + r.model.name() +
                                                         "); set WorldMjcfOptions::gravity");
    if (!prefixes.insert(r.options.prefix).second)
      return make_error(ErrorCode::kInvalidArgument,
                        "world_mjcf: name prefix '" + r.options.prefix + "' used twice (robot " + r.model.name() + ")");
    const size_t n = static_cast<size_t>(r.model.dof());
    if (!r.options.armature.empty() && r.options.armature.size() != 1 && r.options.armature.size() != n)
      return make_error(ErrorCode::kInvalidArgument,
                        "world_mjcf: " + r.model.name() + ": armature needs 1 or " + std::to_string(n) + " values");
    for (const auto* g : {&r.options.kp, &r.options.kv})
      if (g->size() != 1 && g->size() != n)
        return make_error(ErrorCode::kInvalidArgument,
                          "world_mjcf: " + r.model.name() + ": servo gains need 1 or " + std::to_string(n) + " values");
  }

  std::ostringstream out;
  out << "<mujoco model=\"" << xml_escape(options.name) << "\">\n";
  // Radians like cellmate. Every robot body has an <inertial>, which MuJoCo's default inertiafromgeom="auto"
  // prefers over its geoms (collision envelopes, not mass); extra bodies may still take mass from geoms.
  out << "<compiler angle=\"radian\"/>\n";
  if (options.size)
    out << "<size nconmax=\"" << options.size->nconmax << "\" njmax=\"" << options.size->njmax << "\" nstack=\""
        << options.size->nstack << "\"/>\n";
  out << "<option timestep=\"" << num(options.timestep) << "\" gravity=\"" << vec(gravity) << "\" integrator=\""
      << options.integrator << "\"";
  if (!options.cone.empty()) out << " cone=\"" << options.cone << "\"";
  if (options.impratio) out << " impratio=\"" << num(*options.impratio) << "\"";
  out << (options.multiccd ? "><flag multiccd=\"enable\"/></option>\n" : "/>\n");
  out << "<asset>\n";
  if (options.ground_plane)
    out << "<texture name=\"cm_grid\" type=\"2d\" builtin=\"checker\" rgb1=\".6 .6 .6\" rgb2=\".5 .5 .5\" "
           "width=\"256\" height=\"256\"/>\n"
           "<material name=\"cm_floor\" texture=\"cm_grid\" texrepeat=\"8 8\"/>\n";
  out << options.extra_assets << "</asset>\n";
  out << "<worldbody>\n";
  if (options.ground_plane)
    out << "<geom name=\"ground\" type=\"plane\" size=\"0 0 0.05\" material=\"cm_floor\"/>\n"
           "<light name=\"sun\" pos=\"0 0 5\" dir=\"0 0 -1\" directional=\"true\"/>\n";
  for (const WorldRobot& r : robots) out << robot_mjcf(r.model, r.options);
  for (const std::string& b : options.extra_bodies) out << b << "\n";
  out << "</worldbody>\n";
  out << "<contact>\n";
  for (const WorldRobot& r : robots) out << robot_contact_mjcf(r.model, r.options);
  out << options.extra_contact << "</contact>\n";
  out << "<actuator>\n";
  for (const WorldRobot& r : robots) out << robot_actuators_mjcf(r.model, r.options);
  out << options.extra_actuators << "</actuator>\n";
  if (!options.extra_equality.empty()) out << "<equality>\n" << options.extra_equality << "</equality>\n";
  out << "<sensor>\n" << options.extra_sensors << "</sensor>\n";
  out << "</mujoco>\n";
  return out.str();
}

void World::ModelDeleter::operator()(mjModel* m) const noexcept { mj_deleteModel(m); }
void World::DataDeleter::operator()(mjData* d) const noexcept { mj_deleteData(d); }

Result<World> World::from_xml(std::string_view mjcf) {
  // mjVFS holds 2000 file names of 1000 bytes: far too big for the stack.
  // MuJoCo calls mju_error (which exits) for an empty VFS file, so refuse that here.
  if (mjcf.empty()) return make_error(ErrorCode::kParseError, "MuJoCo: empty MJCF document");
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  static constexpr char kFile[] = "cellmate_world.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), kFile, static_cast<int>(mjcf.size())) != 0)
    return make_error(ErrorCode::kInternal, "World::from_xml: cannot create MuJoCo's in-memory file");
  const int index = mj_findFileVFS(vfs.get(), kFile);
  std::memcpy(vfs->filedata[index], mjcf.data(), mjcf.size());
  char error[1024] = "";
  mjModel* m = mj_loadXML(kFile, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (m == nullptr) return make_error(ErrorCode::kParseError, std::string("MuJoCo: ") + error);
  World w;
  w.model_.reset(m);
  w.data_.reset(mj_makeData(m));
  if (!w.data_) return make_error(ErrorCode::kInternal, "MuJoCo: mj_makeData failed");
  mj_forward(w.model_.get(), w.data_.get());
  return w;
}

Result<RobotBinding> bind_robot(const mjModel* m, const RobotModel& robot, const std::string& prefix) {
  RobotBinding b;
  b.dof = robot.dof();
  for (int k = 0; k < robot.num_links(); ++k) {
    const std::string name = prefix + robot.link(k).name;
    const int id = mj_name2id(m, mjOBJ_BODY, name.c_str());
    if (id < 0) return make_error(ErrorCode::kNotFound, "bind_robot: no body '" + name + "' in the MuJoCo model");
    b.body_id.push_back(id);
  }
  for (int j = 0; j < robot.dof(); ++j) {
    const std::string name = prefix + robot.joint(j).name;
    const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    if (id < 0) return make_error(ErrorCode::kNotFound, "bind_robot: no joint '" + name + "' in the MuJoCo model");
    b.qpos_adr.push_back(m->jnt_qposadr[id]);
    b.dof_adr.push_back(m->jnt_dofadr[id]);
    b.actuator_id.push_back(mj_name2id(m, mjOBJ_ACTUATOR, name.c_str()));
  }
  b.tool_site = mj_name2id(m, mjOBJ_SITE, (prefix + "tool").c_str());
  return b;
}

}  // namespace cellmate::sim
