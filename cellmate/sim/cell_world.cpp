// cellmate/sim/cell_world.cpp — see cell_world.hpp.
#include "cellmate/sim/cell_world.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "cellmate/core/se3.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/urdf.hpp"
#include "cellmate/sim/markers.hpp"
#include "cellmate/sim/mjcf_text.hpp"

namespace cellmate::sim {
namespace {

using io::ObjectKind;
using io::ObjectSpec;

constexpr double kPi = 3.14159265358979323846;

// Gripper (Franka Hand-like: 0.73 kg, 80 mm stroke, 70 N continuous grasp force).
constexpr double kPalmMass = 0.70;     // kg
constexpr double kFingerMass = 0.015;  // kg each
constexpr double kPalmHalf[3] = {0.02, 0.09, 0.025};
constexpr double kPadHalfXY[2] = {0.01, 0.006};  // x (depth), y (thickness); z: half the robot's finger_length
static_assert(gripper_tcp_z(0.054) > kGripperTcpZ - 1e-12 && gripper_tcp_z(0.054) < kGripperTcpZ + 1e-12);
// Finger servo: saturates at kGripperForceLimit 7 mm short of its target, so a closed grasp squeezes with the
// full limit. Damping is the joint's (integrated implicitly by MuJoCo's Euler), not the actuator's kv (explicit,
// would need a smaller step); armature stands for the finger drive's reflected inertia and keeps
// kp·dt²/(m + armature) small.
constexpr double kFingerKp = 10000.0;     // N/m
constexpr double kFingerDamping = 200.0;  // N·s/m
constexpr double kFingerArmature = 0.05;  // kg

// Conveyor belt.
constexpr double kBeltThickness = 0.02;  // m
constexpr double kBeltMass = 1000.0;     // kg
// Panel jig armature: contacts cannot stall the jig within a step.
constexpr double kJigArmature = 100.0;  // kg·m²

// Appearance (albedo 0…1; temperatures °C).
constexpr float kRobotTemperature = 30.0f;

using mjcf_text::num;
using mjcf_text::pose_attrs;
using mjcf_text::quat;
using mjcf_text::vec;
inline std::string esc(std::string_view s) { return mjcf_text::xml_escape(s); }

// Items (free, small, fast when dropped) carry their own contact parameters, and priority 1 makes MuJoCo use
// them (instead of averaging with the other geom's) for every contact of an item. MuJoCo's default solref
// (0.02 s time constant) lets an item that falls 0.25 m (2.2 m/s) sink ~17 mm into what it hits: straight
// through a 5 mm box floor or wall. A 2 ms time constant (MuJoCo's floor is 2 timesteps) and a stiffer
// impedance keep that to ~1.5 mm. condim 6 adds rolling friction (1 mm lever) so a cylinder lying on its side
// comes to rest instead of rolling on for ever. Everything else keeps MuJoCo's softer defaults: a box pushed
// over a table with 2 ms contacts chatters and hops.
const char* const kItemSurface = "condim=\"6\" priority=\"1\" solref=\"0.002 1\" solimp=\"0.95 0.99 0.001\"";
std::string friction_attr(double mu) { return "friction=\"" + num(mu) + " 0.005 0.0001\""; }

Iso3 pose_of(const io::PoseSpec& p) { return pose_from_xyz_rpy(p.xyz, p.rpy); }

GeomAppearance app(float albedo, float temperature) {
  GeomAppearance a;
  a.albedo = albedo;
  a.temperature_C = temperature;
  return a;
}

struct RobotPlan {
  std::string id;
  std::string prefix;
  robot::RobotModel model;
  RobotMjcfOptions options;
  bool gripper = false;
  std::string ft_id;  // empty: no F/T sensor
  double finger_length = 0.054;
  Iso3 flange_T_mount = Iso3::Identity();
};

// Everything generated, plus what binding needs.
// Penetration between bodies at the start that build() refuses (m): beyond contact margins and resting contact.
constexpr double kStartOverlapTolerance = 0.002;

struct Generated {
  std::string xml;
  std::vector<RobotPlan> robots;
  std::map<std::string, GeomAppearance> by_body;  // every geom of the body
  std::map<std::string, GeomAppearance> by_geom;  // overrides
  std::vector<Texture> textures;                  // marker textures, indexed by GeomAppearance::texture
};

// The gripper tree (and the F/T sensor body above it), as MJCF inserted into the last link's body.
std::string mount_mjcf(const RobotPlan& r) {
  const std::string p = esc(r.prefix);
  std::ostringstream o;
  int open = 0;
  if (!r.ft_id.empty()) {
    // No geoms and no mass: the sensor's reading is exactly what the tool side transmits.
    o << "<body name=\"" << p << esc(r.ft_id) << "\" " << pose_attrs(r.flange_T_mount) << ">\n";
    o << "<site name=\"" << p << esc(r.ft_id) << "\" size=\"0.01\"/>\n";
    ++open;
  }
  if (r.gripper) {
    o << "<body name=\"" << p << "gripper\" " << pose_attrs(r.ft_id.empty() ? r.flange_T_mount : Iso3::Identity())
      << ">\n";
    o << "<geom name=\"" << p << "palm\" type=\"box\" size=\"" << vec(kPalmHalf[0], kPalmHalf[1], kPalmHalf[2])
      << "\" pos=\"" << vec(0, 0, kPalmHalf[2]) << "\" mass=\"" << num(kPalmMass) << "\"/>\n";
    o << "<site name=\"" << p << "gripper_tcp\" pos=\"" << vec(0, 0, gripper_tcp_z(r.finger_length))
      << "\" size=\"0.005\"/>\n";
    for (int s = 0; s < 2; ++s) {
      const char* side = s == 0 ? "left" : "right";
      const double sign = s == 0 ? 1.0 : -1.0;
      o << "<body name=\"" << p << "finger_" << side << "\" pos=\"" << vec(0, 0, kFingerBaseZ) << "\">\n";
      o << "<joint name=\"" << p << "finger_" << side << "\" type=\"slide\" axis=\"" << vec(0, sign, 0)
        << "\" limited=\"true\" range=\"0 " << num(kGripperMaxWidth / 2) << "\" damping=\"" << num(kFingerDamping)
        << "\" armature=\"" << num(kFingerArmature) << "\"/>\n";
      // The pad's inner face is at y = ±q: the opening is q_left + q_right. Pads: condim 4 adds torsional
      // friction, so a two-point grasp resists turning about the line between the pads; a stiffer-than-default
      // solref/solimp keeps the 70 N squeeze from sinking the pads in, and a 0.5 mm margin lets the contact
      // build up before the surfaces meet (less chatter when closing).
      o << "<geom name=\"" << p << "pad_" << side << "\" type=\"box\" size=\""
        << vec(kPadHalfXY[0], kPadHalfXY[1], 0.5 * r.finger_length) << "\" pos=\""
        << vec(0, sign * kPadHalfXY[1], 0.5 * r.finger_length) << "\" mass=\"" << num(kFingerMass)
        << "\" friction=\"1.2 0.01 0.0001\" condim=\"4\" priority=\"2\" solref=\"0.01 1\" solimp=\"0.95 0.99 0.001\" "
           "margin=\"0.0005\"/>\n";
      o << "</body>\n";
    }
    ++open;
  }
  for (int i = 0; i < open; ++i) o << "</body>\n";
  return o.str();
}

std::string gripper_actuators(const RobotPlan& r) {
  const std::string p = esc(r.prefix);
  std::ostringstream o;
  for (const char* side : {"left", "right"})
    o << "<general name=\"" << p << "finger_" << side << "\" joint=\"" << p << "finger_" << side
      << "\" gaintype=\"fixed\" biastype=\"affine\" gainprm=\"" << num(kFingerKp) << "\" biasprm=\"0 "
      << num(-kFingerKp) << " 0\" ctrllimited=\"true\" ctrlrange=\"0 " << num(kGripperMaxWidth / 2)
      << "\" forcelimited=\"true\" forcerange=\"" << num(-kGripperForceLimit) << " " << num(kGripperForceLimit)
      << "\"/>\n";
  return o.str();
}

// ---- objects ------------------------------------------------------------------------------------------------

struct ObjectGen {
  ObjectGen(const io::Scenario& s, std::map<std::string, GeomAppearance>& bb, std::map<std::string, GeomAppearance>& bg)
      : sc(s), by_body(bb), by_geom(bg) {}
  const io::Scenario& sc;
  std::map<std::string, size_t> index;
  std::vector<Iso3> world_T;                // per object, at build time
  std::vector<std::vector<size_t>> nested;  // static children nested in each object's body
  std::ostringstream bodies, contact, assets;
  std::map<std::string, GeomAppearance>& by_body;
  std::map<std::string, GeomAppearance>& by_geom;

  bool is_free(const ObjectSpec& o) const {
    return !o.fixed && (o.kind == ObjectKind::kBox || o.kind == ObjectKind::kItem);
  }

  Status resolve() {
    for (size_t i = 0; i < sc.objects.size(); ++i) {
      if (!index.emplace(sc.objects[i].id, i).second)
        return make_error(ErrorCode::kInvalidModel, "cell: object id '" + sc.objects[i].id + "' used twice");
    }
    world_T.assign(sc.objects.size(), Iso3::Identity());
    nested.assign(sc.objects.size(), {});
    for (size_t i = 0; i < sc.objects.size(); ++i) {
      // Walk up the parent chain; meeting an object twice means a cycle.
      Iso3 t = pose_of(sc.objects[i].pose);
      std::string chain = sc.objects[i].id;
      std::set<size_t> seen{i};
      for (size_t cur = i; !sc.objects[cur].parent.empty();) {
        const std::string& parent = sc.objects[cur].parent;
        auto it = index.find(parent);
        if (it == index.end())
          return make_error(ErrorCode::kInvalidModel,
                            "cell: object '" + sc.objects[cur].id + "': parent '" + parent + "' is not an object");
        chain += " -> " + parent;
        if (!seen.insert(it->second).second)
          return make_error(ErrorCode::kInvalidModel,
                            "cell: object '" + sc.objects[i].id + "': its parent chain has a cycle (" + chain + ")");
        cur = it->second;
        t = pose_of(sc.objects[cur].pose) * t;
      }
      world_T[i] = t;
      const ObjectSpec& o = sc.objects[i];
      if (!o.parent.empty() && !is_free(o)) nested[index.at(o.parent)].push_back(i);
    }
    return {};
  }

  std::vector<Texture> textures;  // marker textures, indexed by GeomAppearance::texture

  float albedo_override = -1.0f;  // the object being emitted's `albedo`, < 0: the kind's
  void geom(const std::string& name, const std::string& attrs, GeomAppearance a) {
    bodies << "<geom name=\"" << esc(name) << "\" " << attrs << "/>\n";
    if (albedo_override >= 0) a.albedo = albedo_override;
    by_geom[name] = a;
  }

  std::string box_geom(const Vec3& half, const Vec3& pos, double mass, double mu) {
    std::string s = "type=\"box\" size=\"" + vec(half) + "\" pos=\"" + vec(pos) + "\" " + friction_attr(mu);
    if (mass > 0) s += " mass=\"" + num(mass) + "\"";
    return s;
  }

  Status emit(size_t i, const Iso3& local) {
    const ObjectSpec& o = sc.objects[i];
    const std::string id = esc(o.id);
    const float temp = static_cast<float>(o.temperature_C);
    const Vec3 h = 0.5 * o.size;
    albedo_override = static_cast<float>(o.albedo);
    switch (o.kind) {
      case ObjectKind::kTable:
        bodies << "<body name=\"" << id << "\" " << pose_attrs(local) << ">\n";
        geom(o.id + "_top", box_geom(h, Vec3::Zero(), 0, o.friction), app(0.8f, temp));
        break;
      case ObjectKind::kBox: {
        bodies << "<body name=\"" << id << "\" " << pose_attrs(local) << ">\n";
        if (is_free(o)) bodies << "<freejoint name=\"" << id << "\"/>\n";
        const double t = o.wall_thickness;
        if (!(t > 0) || 2 * t >= o.size.x() || 2 * t >= o.size.y() || t >= o.size.z())
          return make_error(ErrorCode::kInvalidModel,
                            "cell: box '" + o.id + "': wall_thickness " + num(t) + " does not fit its size");
        const double wall_h = 0.5 * (o.size.z() - t);
        struct Part {
          const char* name;
          Vec3 half, pos;
        };
        const Part parts[5] = {
            {"_floor", {h.x(), h.y(), 0.5 * t}, {0, 0, -h.z() + 0.5 * t}},
            {"_wall_px", {0.5 * t, h.y(), wall_h}, {h.x() - 0.5 * t, 0, 0.5 * t}},
            {"_wall_nx", {0.5 * t, h.y(), wall_h}, {-h.x() + 0.5 * t, 0, 0.5 * t}},
            {"_wall_py", {h.x() - t, 0.5 * t, wall_h}, {0, h.y() - 0.5 * t, 0.5 * t}},
            {"_wall_ny", {h.x() - t, 0.5 * t, wall_h}, {0, -h.y() + 0.5 * t, 0.5 * t}},
        };
        double volume = 0;
        for (const Part& p : parts) volume += 8 * p.half.prod();
        for (const Part& p : parts)
          geom(o.id + p.name, box_geom(p.half, p.pos, o.mass * 8 * p.half.prod() / volume, o.friction),
               app(0.5f, temp));
        break;
      }
      case ObjectKind::kConveyor: {
        bodies << "<body name=\"" << id << "\" " << pose_attrs(local) << ">\n";
        const double frame_h = o.size.z() - kBeltThickness;
        if (!(frame_h > 0))
          return make_error(
              ErrorCode::kInvalidModel,
              "cell: conveyor '" + o.id + "': height must exceed the belt thickness " + num(kBeltThickness) + " m");
        geom(o.id + "_frame", box_geom({h.x(), h.y(), 0.5 * frame_h}, {0, 0, -h.z() + 0.5 * frame_h}, 0, o.friction),
             app(0.3f, temp));
        // The belt: a 1000 kg body sliding along x (see the header for why a body and not a velocity trick).
        bodies << "<body name=\"" << id << "_belt\" pos=\"" << vec(0, 0, h.z() - 0.5 * kBeltThickness) << "\">\n";
        bodies << "<joint name=\"" << id << "_belt\" type=\"slide\" axis=\"1 0 0\" limited=\"false\"/>\n";
        bodies << "<inertial pos=\"0 0 0\" mass=\"" << num(kBeltMass) << "\" diaginertia=\"1 1 1\"/>\n";
        geom(o.id + "_belt",
             box_geom({h.x() + 0.5 * kBeltWrap, h.y(), 0.5 * kBeltThickness}, Vec3::Zero(), 0, o.friction),
             app(0.1f, temp));
        bodies << "</body>\n";
        contact << mjcf_text::exclude(o.id, o.id + "_belt");
        break;
      }
      case ObjectKind::kItem: {
        bodies << "<body name=\"" << id << "\" " << pose_attrs(local) << ">\n";
        if (is_free(o)) bodies << "<freejoint name=\"" << id << "\"/>\n";
        std::string attrs;
        if (o.shape == io::ItemShape::kCylinder)
          attrs = "type=\"cylinder\" size=\"" + num(o.radius) + " " + num(0.5 * o.height) + "\" ";
        else if (o.shape == io::ItemShape::kSphere)
          attrs = "type=\"sphere\" size=\"" + num(o.radius) + "\" ";
        else
          attrs = "type=\"box\" size=\"" + vec(h) + "\" ";
        attrs += "friction=\"" + num(o.friction) + " 0.005 0.001\" " + std::string(kItemSurface) + " mass=\"" +
                 num(o.mass) + "\"";
        geom(o.id + "_geom", attrs, app(0.7f, temp));
        break;
      }
      case ObjectKind::kFixture:
        bodies << "<body name=\"" << id << "\" " << pose_attrs(local) << ">\n";
        if (!o.mesh.empty()) {
          assets << "<mesh name=\"" << id << "_mesh\" file=\"" << esc(o.mesh) << "\"/>\n";
          geom(o.id + "_geom", "type=\"mesh\" mesh=\"" + id + "_mesh\" " + friction_attr(o.friction), app(0.45f, temp));
        } else {
          geom(o.id + "_geom", box_geom(h, Vec3::Zero(), 0, o.friction), app(0.45f, temp));
        }
        break;
      case ObjectKind::kPanel: {
        if (!(o.radius > 0) || !(o.size.x() > 0) || o.size.x() / o.radius > 2 * kPi)
          return make_error(ErrorCode::kInvalidModel, "cell: panel '" + o.id + "': arc length " + num(o.size.x()) +
                                                          " m does not fit radius " + num(o.radius) + " m");
        bodies << "<body name=\"" << id << "_jig\" " << pose_attrs(local) << ">\n";
        bodies << "<body name=\"" << id << "\">\n";
        bodies << "<joint name=\"" << id << "_hinge\" type=\"hinge\" axis=\"0 0 1\" limited=\"false\" armature=\""
               << num(kJigArmature) << "\"/>\n";
        const double phi = o.size.x() / o.radius;
        const int n = std::clamp(static_cast<int>(std::ceil(phi / 0.05)), 4, 64);
        const double seg = o.size.x() / n;  // arc length ≥ chord: neighbours overlap a little, no gaps
        const double sagitta = o.radius * (1 - std::cos(0.5 * phi));
        for (int k = 0; k < n; ++k) {
          const double a = -0.5 * phi + (k + 0.5) * phi / n;
          const Vec3 pos(o.radius * std::sin(a), o.radius * std::cos(a) - o.radius + 0.5 * sagitta, 0);
          const Mat3 r = AngleAxis(-a, Vec3::UnitZ()).toRotationMatrix();
          geom(o.id + "_seg" + std::to_string(k),
               "type=\"box\" size=\"" + vec(0.5 * seg, h.y(), h.z()) + "\" pos=\"" + vec(pos) + "\" quat=\"" + quat(r) +
                   "\" " + friction_attr(o.friction) + " mass=\"" + num(o.mass / n) + "\"",
               app(0.6f, temp));
        }
        break;
      }
      case ObjectKind::kRzeppaRig: {
        // The support frame F_S: the tool shaft from S along +z and the support block at its end (visual only).
        const io::RzeppaSpec& z = o.rzeppa;
        bodies << "<body name=\"" << id << "\" " << pose_attrs(local) << ">\n";
        geom(o.id + "_tool",
             "type=\"cylinder\" size=\"" + num(z.tool_radius) + " " + num(0.5 * z.tool_length) + "\" pos=\"" +
                 vec(0, 0, 0.5 * z.tool_length) + "\" contype=\"0\" conaffinity=\"0\" mass=\"0.1\"",
             app(0.1f, temp));
        geom(o.id + "_support",
             "type=\"box\" size=\"" + vec(0.05, 0.05, 0.02) + "\" pos=\"" + vec(0, 0, z.tool_length + 0.02) +
                 "\" contype=\"0\" conaffinity=\"0\" mass=\"1\"",
             app(0.1f, temp));
        break;
      }
      case ObjectKind::kMarker: {
        bodies << "<body name=\"" << id << "\" " << pose_attrs(local) << ">\n";
        // The printed marker (black square of side size.x) plus its white quiet zone on the plate's +z face.
        auto tex = marker_texture(o.dictionary, o.marker_id, o.size.x());
        if (!tex) return make_error(tex.error().code, "cell: marker '" + o.id + "': " + tex.error().message);
        const double plate_side = tex->plate_side_m;
        GeomAppearance a = app(1.0f, temp);
        a.texture = int(textures.size());
        textures.push_back(std::move(tex->texture));
        geom(o.id + "_plate",
             "type=\"box\" size=\"" + vec(0.5 * plate_side, 0.5 * plate_side, h.z()) +
                 "\" contype=\"0\" conaffinity=\"0\" mass=\"0.001\"",
             a);
        break;
      }
    }
    for (size_t c : nested[i]) {
      const Status s = emit(c, pose_of(sc.objects[c].pose));
      if (!s) return s;
    }
    if (o.kind == ObjectKind::kPanel) bodies << "</body>\n";  // the jig
    bodies << "</body>\n";
    return {};
  }

  Status generate() {
    if (Status s = resolve(); !s) return s;
    for (size_t i = 0; i < sc.objects.size(); ++i) {
      const ObjectSpec& o = sc.objects[i];
      if (!o.parent.empty() && !is_free(o)) continue;  // nested in its parent
      if (Status s = emit(i, world_T[i]); !s) return s;
    }
    return {};
  }
};

Result<robot::RobotModel> load_robot(const io::RobotSpec& spec) {
  if (!spec.urdf.empty()) {
    auto m = robot::robot_from_urdf_file(spec.urdf);
    if (!m) return make_error(m.error().code, "cell: robot '" + spec.id + "': URDF: " + m.error().message);
    return m;
  }
  auto m = robot::builtin_robot(spec.model);
  if (!m) return make_error(m.error().code, "cell: robot '" + spec.id + "': " + m.error().message);
  return m;
}

Result<Generated> generate(const io::Scenario& sc, const CellMjcfExtras& ex) {
  Generated g;
  std::ostringstream robot_bodies, contact, actuators, sensors, equality;
  std::set<std::string> ids;
  for (const io::RobotSpec& spec : sc.robots) {
    if (!ids.insert(spec.id).second)
      return make_error(ErrorCode::kInvalidModel, "cell: robot id '" + spec.id + "' used twice");
    auto loaded = load_robot(spec);
    if (!loaded) return loaded.error();
    robot::RobotModel model = loaded->with_base(pose_of(spec.base));
    if (!spec.initial_q.empty() && static_cast<int>(spec.initial_q.size()) != model.dof())
      return make_error(ErrorCode::kInvalidModel, "cell: robot '" + spec.id + "': initial_q has " +
                                                      std::to_string(spec.initial_q.size()) + " values, the model " +
                                                      std::to_string(model.dof()) + " joints");
    RobotMjcfOptions opt;
    opt.prefix = spec.id + "/";
    opt.actuation = spec.control_mode == io::ControlMode::kTorque ? Actuation::kMotor : Actuation::kPosition;
    opt.kp = spec.servo.kp;  // the scenario's position servo (io::ServoSpec; kp 100, kv 10 by default)
    opt.kv = spec.servo.kv;
    if (spec.control_mode == io::ControlMode::kPosition) opt.armature = spec.servo.armature;
    if (!opt.armature.empty() && opt.armature.size() != 1 && opt.armature.size() != static_cast<size_t>(model.dof()))
      return make_error(ErrorCode::kInvalidArgument, "cell: robot '" + spec.id + "': servo armature needs 1 or " +
                                                         std::to_string(model.dof()) + " values");
    for (const auto* gains : {&opt.kp, &opt.kv})
      if (gains->size() != 1 && gains->size() != static_cast<size_t>(model.dof()))
        return make_error(ErrorCode::kInvalidArgument, "cell: robot '" + spec.id + "': servo gains need 1 or " +
                                                           std::to_string(model.dof()) + " values");
    RobotPlan plan{spec.id, opt.prefix, model, opt, spec.gripper, {}, spec.finger_length, Iso3::Identity()};
    const std::string last = model.link(model.dof()).name;
    for (const io::SensorSpec& s : sc.sensors) {
      if (s.kind != io::SensorKind::kFtSensor || s.robot != spec.id) continue;
      if (!plan.ft_id.empty())
        return make_error(ErrorCode::kInvalidModel, "cell: robot '" + spec.id + "': more than one ft_sensor ('" +
                                                        plan.ft_id + "', '" + s.id + "')");
      if (!s.link.empty() && s.link != last)
        return make_error(ErrorCode::kInvalidModel, "cell: ft_sensor '" + s.id + "': only the flange (link '" + last +
                                                        "') can carry an F/T sensor, not '" + s.link + "'");
      plan.ft_id = s.id;
      plan.flange_T_mount = s.link.empty() ? Iso3(pose_of(s.pose)) : Iso3(model.tool().inverse() * pose_of(s.pose));
    }
    // The MJCF of the robot with the mount tree in the last link's body, after the tool site. The mount is given
    // relative to the flange; the last link's body frame is the link frame.
    RobotPlan mount = plan;
    mount.flange_T_mount = model.tool() * plan.flange_T_mount;
    RobotMjcfOptions with_mount = opt;
    with_mount.tool_children = mount_mjcf(mount);
    for (const ObjectSpec& o : sc.objects)  // a rzeppa_rig's housing, welded to the flange of the robot holding it
      if (o.kind == ObjectKind::kRzeppaRig && !o.held_by.empty() && o.held_by.front() == spec.id) {
        const io::RzeppaSpec& z = o.rzeppa;
        const double len = z.radius + z.housing_radius, rad = z.housing_radius;
        const double ixx = o.mass * (3 * rad * rad + len * len) / 12.0, izz = 0.5 * o.mass * rad * rad;
        std::ostringstream hb;
        hb << "<body name=\"" << esc(o.id) << "_housing\" " << pose_attrs(model.tool()) << ">\n";
        hb << "<inertial pos=\"" << vec(0, 0, 0.5 * len) << "\" mass=\"" << num(o.mass) << "\" diaginertia=\""
           << vec(ixx, ixx, izz) << "\"/>\n";
        hb << "<geom name=\"" << esc(o.id) << "_housing\" type=\"cylinder\" size=\"" << num(rad) << " "
           << num(0.5 * len) << "\" pos=\"" << vec(0, 0, 0.5 * len) << "\" contype=\"0\" conaffinity=\"0\"/>\n";
        hb << "</body>\n";
        with_mount.tool_children += hb.str();
        GeomAppearance ha = app(o.albedo >= 0 ? static_cast<float>(o.albedo) : 0.6f, kRobotTemperature);
        g.by_geom[o.id + "_housing"] = ha;
      }
    robot_bodies << robot_mjcf(model, with_mount);
    contact << robot_contact_mjcf(model, opt);
    actuators << robot_actuators_mjcf(model, opt);
    if (plan.gripper) {
      actuators << gripper_actuators(plan);
      // The Franka Hand's fingers are driven by one motor through a rack and pinion: they move symmetrically about
      // the hand (franka_description's URDF: finger_joint2 mimics finger_joint1). Independent fingers held a shell
      // grasped 10 mm off the hand's centre, and a symmetric release then pushed it into the wall
      // (docs/box_filling.md).
      equality << "<joint joint1=\"" << esc(opt.prefix) << "finger_left\" joint2=\"" << esc(opt.prefix)
               << "finger_right\" polycoef=\"0 1 0 0 0\" solref=\"0.005 1\" solimp=\"0.95 0.99 0.001\"/>\n";
      // Self-collision of the arm is off, so the gripper skips the arm's links as well (it would otherwise
      // touch the last links it is bolted to); finger-to-finger contact is skipped (they meet when closed).
      const std::string& p = opt.prefix;
      for (const char* part : {"gripper", "finger_left", "finger_right"})
        for (const robot::Link& l : model.links()) contact << mjcf_text::exclude(p + part, p + l.name);
      contact << mjcf_text::exclude(p + "finger_left", p + "finger_right");
      GeomAppearance palm = app(static_cast<float>(spec.albedo), kRobotTemperature),
                     pad = app(0.15f, kRobotTemperature);
      g.by_geom[opt.prefix + "palm"] = palm;
      g.by_geom[opt.prefix + "pad_left"] = pad;
      g.by_geom[opt.prefix + "pad_right"] = pad;
    }
    if (!plan.ft_id.empty()) {
      const std::string site_name = esc(opt.prefix + plan.ft_id);
      sensors << "<force name=\"" << esc(plan.ft_id) << "_force\" site=\"" << site_name << "\"/>\n";
      sensors << "<torque name=\"" << esc(plan.ft_id) << "_torque\" site=\"" << site_name << "\"/>\n";
    }
    for (const robot::Link& l : model.links())
      g.by_body[opt.prefix + l.name] = app(static_cast<float>(spec.albedo), kRobotTemperature);
    g.robots.push_back(std::move(plan));
  }

  ObjectGen og(sc, g.by_body, g.by_geom);
  if (Status s = og.generate(); !s) return s.error();
  g.textures = std::move(og.textures);
  // Robot links standing on static objects (a table top): the links the mount carries skip them like they
  // skip the floor (their collision envelopes reach into what the base stands on).
  for (const RobotPlan& r : g.robots)
    for (int j = 0; j < r.model.dof(); ++j) {
      for (const ObjectSpec& o : sc.objects)
        if (!og.is_free(o) && o.kind != ObjectKind::kMarker && o.kind != ObjectKind::kPanel)
          contact << mjcf_text::exclude(o.id, r.prefix + r.model.link(j + 1).name);
      if (r.model.joint(j).type != robot::JointType::kPrismatic) break;
    }

  // Items held by robots' tools (held_by): one connect equality per robot (anchors set by build()) and no contact
  // between the item and the robots holding it.
  for (const ObjectSpec& o : sc.objects)
    for (const std::string& rid : o.held_by)
      if (o.kind == ObjectKind::kItem)  // a rzeppa_rig's held_by names the robot carrying its housing
        for (const RobotPlan& r : g.robots) {
          if (r.id != rid) continue;
          equality << "<connect name=\"" << esc(o.id + "/grip/" + rid) << "\" body1=\"" << esc(o.id) << "\" body2=\""
                   << esc(r.prefix + r.model.link(r.model.dof()).name) << "\" anchor=\"0 0 0\"/>\n";
          for (const robot::Link& l : r.model.links()) contact << mjcf_text::exclude(o.id, r.prefix + l.name);
        }

  WorldMjcfOptions wo;
  wo.name = sc.name.empty() ? "cell" : sc.name;
  wo.timestep = sc.timestep_s;
  wo.integrator = ex.integrator;
  wo.gravity = g.robots.empty() ? Vec3(0, 0, -9.81) : g.robots.front().model.gravity();
  wo.extra_bodies.push_back(robot_bodies.str());
  wo.extra_bodies.push_back(og.bodies.str());
  for (const std::string& b : ex.bodies) wo.extra_bodies.push_back(b);
  wo.extra_assets = og.assets.str() + ex.assets;
  wo.extra_contact = contact.str() + og.contact.str() + ex.contact;
  wo.extra_actuators = actuators.str() + ex.actuators;
  wo.extra_sensors = sensors.str() + ex.sensors;
  wo.extra_equality = equality.str();
  // Options beyond world_mjcf's defaults:
  //  - multiccd: MuJoCo's convex-convex collision (cylinder against box: items on belts, in boxes, between pads)
  //    returns a single contact point without it, on which a standing cylinder rocks and a grasp pivots.
  //  - elliptic cones with impratio 10: friction constraints stiffer than normal ones, as MuJoCo recommends for
  //    grasping; with pyramidal cones a held item creeps out of the pads.
  wo.cone = "elliptic";
  wo.impratio = 10.0;
  wo.multiccd = true;
  // MuJoCo 2.2.2 preallocates 100 contacts and 500 constraint rows and drops the rest (with a warning): a cell
  // with a dozen items resting on multi-point contacts needs more. Its default stack grows with njmax² (a
  // 2000-row njmax costs ~150 MB and half a second in mj_makeData), while the Newton solver needs far less, so
  // the stack is sized explicitly (~linear in njmax).
  const size_t nitems =
      static_cast<size_t>(std::count_if(sc.objects.begin(), sc.objects.end(), [](const ObjectSpec& o) {
        return o.kind == ObjectKind::kItem || o.kind == ObjectKind::kBox;
      }));
  const size_t ncon = 100 + 20 * nitems + ex.nconmax_extra;
  const size_t njmax = 4 * ncon;
  wo.size = WorldMjcfOptions::Size{ncon, njmax, 1000000 + 500 * njmax};
  auto xml = world_mjcf({}, wo);
  if (!xml) return xml.error();
  g.xml = std::move(*xml);
  return g;
}

int id_of(const mjModel* m, mjtObj type, const std::string& name) { return mj_name2id(m, type, name.c_str()); }

}  // namespace

Result<std::string> cell_mjcf(const io::Scenario& scenario, const CellMjcfExtras& extras) {
  auto g = generate(scenario, extras);
  if (!g) return g.error();
  return std::move(g->xml);
}

Result<CellWorld> CellWorld::build(const io::Scenario& sc, const CellMjcfExtras& extras) {
  auto gen = generate(sc, extras);
  if (!gen) return gen.error();
  auto compiled = World::from_xml(gen->xml);
  if (!compiled) return compiled.error();
  CellWorld cw(std::move(*compiled));
  cw.mjcf_ = std::move(gen->xml);
  const mjModel* m = cw.world_.model();
  mjData* d = cw.world_.data();

  for (size_t r = 0; r < gen->robots.size(); ++r) {
    const RobotPlan& plan = gen->robots[r];
    auto bound = bind_robot(m, plan.model, plan.prefix);
    if (!bound) return bound.error();
    CellRobot cr{plan.id,
                 plan.prefix,
                 plan.model,
                 *bound,
                 plan.gripper,
                 {},
                 {},
                 plan.flange_T_mount,
                 plan.flange_T_mount * Iso3(Eigen::Translation3d(0, 0, gripper_tcp_z(plan.finger_length)))};
    if (plan.gripper) {
      GripperBinding& gb = cr.gripper;
      gb.palm_body = id_of(m, mjOBJ_BODY, plan.prefix + "gripper");
      gb.tcp_site = id_of(m, mjOBJ_SITE, plan.prefix + "gripper_tcp");
      for (int s = 0; s < 2; ++s) {
        const std::string name = plan.prefix + (s == 0 ? "finger_left" : "finger_right");
        gb.finger_body[s] = id_of(m, mjOBJ_BODY, name);
        gb.finger_joint[s] = id_of(m, mjOBJ_JOINT, name);
        gb.actuator[s] = id_of(m, mjOBJ_ACTUATOR, name);
        if (gb.finger_body[s] < 0 || gb.finger_joint[s] < 0 || gb.actuator[s] < 0)
          return make_error(ErrorCode::kInternal, "cell: gripper '" + name + "' not found in the compiled model");
        gb.qpos_adr[s] = m->jnt_qposadr[gb.finger_joint[s]];
        gb.dof_adr[s] = m->jnt_dofadr[gb.finger_joint[s]];
        // Open.
        d->qpos[gb.qpos_adr[s]] = kGripperMaxWidth / 2;
        d->ctrl[gb.actuator[s]] = kGripperMaxWidth / 2;
      }
    }
    if (!plan.ft_id.empty()) {
      FtBinding fb;
      fb.sensor_id = plan.ft_id;
      fb.body = id_of(m, mjOBJ_BODY, plan.prefix + plan.ft_id);
      fb.site = id_of(m, mjOBJ_SITE, plan.prefix + plan.ft_id);
      const int fs = id_of(m, mjOBJ_SENSOR, plan.ft_id + "_force");
      const int ts = id_of(m, mjOBJ_SENSOR, plan.ft_id + "_torque");
      if (fb.body < 0 || fb.site < 0 || fs < 0 || ts < 0)
        return make_error(ErrorCode::kInternal, "cell: F/T sensor '" + plan.ft_id + "' not found in the model");
      fb.force_adr = m->sensor_adr[fs];
      fb.torque_adr = m->sensor_adr[ts];
      cr.ft = fb;
    }
    const io::RobotSpec& spec = sc.robots[r];
    for (int j = 0; j < cr.binding.dof; ++j) {
      const double q = spec.initial_q.empty() ? 0.0 : spec.initial_q[static_cast<size_t>(j)];
      d->qpos[cr.binding.qpos_adr[static_cast<size_t>(j)]] = q;
      if (spec.control_mode == io::ControlMode::kPosition && cr.binding.actuator_id[static_cast<size_t>(j)] >= 0)
        d->ctrl[cr.binding.actuator_id[static_cast<size_t>(j)]] = q;
    }
    cw.robots_.push_back(std::move(cr));
  }

  for (const ObjectSpec& o : sc.objects) {
    CellObject co{o.id, o.kind, id_of(m, mjOBJ_BODY, o.id), -1, -1};
    if (co.body_id < 0) return make_error(ErrorCode::kInternal, "cell: object body '" + o.id + "' not found");
    const int jnt = m->body_jntnum[co.body_id] > 0 ? m->body_jntadr[co.body_id] : -1;
    if (jnt >= 0 && m->jnt_type[jnt] == mjJNT_FREE) {
      co.qpos_adr = m->jnt_qposadr[jnt];
      co.dof_adr = m->jnt_dofadr[jnt];
    }
    if (o.kind == ObjectKind::kConveyor) {
      ConveyorBinding cb;
      cb.object_id = o.id;
      cb.belt_body = id_of(m, mjOBJ_BODY, o.id + "_belt");
      cb.joint = id_of(m, mjOBJ_JOINT, o.id + "_belt");
      cb.speed = o.belt_speed;
      if (cb.belt_body < 0 || cb.joint < 0)
        return make_error(ErrorCode::kInternal, "cell: conveyor belt of '" + o.id + "' not found");
      cb.qpos_adr = m->jnt_qposadr[cb.joint];
      cb.dof_adr = m->jnt_dofadr[cb.joint];
      cb.hold_zone = o.hold_zone;
      cb.frame_body = co.body_id;
      cb.half_size = 0.5 * o.size;
      for (const io::ObjectSpec& it : sc.objects)
        if (it.kind == io::ObjectKind::kItem)
          if (const int b = id_of(m, mjOBJ_BODY, it.id); b >= 0) cb.item_bodies.push_back(b);
      cw.conveyors_.push_back(cb);
    }
    if (o.kind == ObjectKind::kPanel) {
      JigBinding jb{o.id, id_of(m, mjOBJ_JOINT, o.id + "_hinge"), -1, -1, o.jig_speed};
      if (jb.joint < 0) return make_error(ErrorCode::kInternal, "cell: jig of panel '" + o.id + "' not found");
      jb.qpos_adr = m->jnt_qposadr[jb.joint];
      jb.dof_adr = m->jnt_dofadr[jb.joint];
      cw.jigs_.push_back(jb);
    }
    cw.objects_.push_back(std::move(co));
  }

  // Appearance: by geom name, else by body name, else by the extras' body prefixes, else neutral.
  SceneAppearance& sa = cw.appearance_;
  sa.textures = gen->textures;
  sa.geoms.assign(static_cast<size_t>(m->ngeom), GeomAppearance{});
  for (int gi = 0; gi < m->ngeom; ++gi) {
    GeomAppearance& a = sa.geoms[static_cast<size_t>(gi)];
    a.temperature_C = sa.ambient_temperature_C;
    const char* gname = mj_id2name(m, mjOBJ_GEOM, gi);
    const char* bname = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[gi]);
    const std::string gn = gname ? gname : "", bn = bname ? bname : "";
    if (auto it = gen->by_geom.find(gn); !gn.empty() && it != gen->by_geom.end()) {
      a = it->second;
    } else if (auto ib = gen->by_body.find(bn); !bn.empty() && ib != gen->by_body.end()) {
      a = ib->second;
    } else if (gn == "ground") {
      a = app(0.4f, sa.ambient_temperature_C);
    } else {
      for (const auto& [prefix, pa] : extras.appearance_by_body_prefix)
        if (bn.rfind(prefix, 0) == 0) {
          a = pa;
          break;
        }
    }
  }

  for (const ObjectSpec& o : sc.objects)
    for (const std::string& rid : o.held_by)
      if (o.kind == ObjectKind::kItem)  // a rzeppa_rig's held_by names the robot carrying its housing
        for (size_t r = 0; r < cw.robots_.size(); ++r) {
          if (cw.robots_[r].id != rid) continue;
          HeldGrip hg{o.id, int(r), id_of(m, mjOBJ_EQUALITY, o.id + "/grip/" + rid), id_of(m, mjOBJ_BODY, o.id),
                      cw.robots_[r].binding.body_id.back()};
          if (hg.eq_id < 0 || hg.object_body < 0 || hg.link_body < 0)
            return make_error(ErrorCode::kInternal, "cell: grip of '" + o.id + "' by '" + rid + "' not found");
          cw.grips_.push_back(hg);
        }
  std::vector<int> free_bodies;
  for (const CellObject& o : cw.objects_) {
    const bool held = std::any_of(cw.grips_.begin(), cw.grips_.end(),
                                  [&](const HeldGrip& hg) { return hg.object_body == o.body_id; });
    if (o.qpos_adr >= 0 && !held) free_bodies.push_back(o.body_id);  // a held item never sleeps
  }
  cw.sleep_ = SleepManager(m, free_bodies, extras.sleep);
  cw.pre_step();
  mj_forward(m, d);
  if (!cw.grips_.empty()) {
    // The grips' anchors: the tool point at the start, in the item's and in the link's frame (eq_data[0..2] and
    // [3..5] of a connect), so that each grip holds where it is now.
    mjModel* mm = cw.world_.model();
    for (const HeldGrip& hg : cw.grips_) {
      const int site = cw.robots_[size_t(hg.robot)].binding.tool_site;
      const mjtNum* p = d->site_xpos + 3 * site;
      for (int k = 0; k < 2; ++k) {
        const int b = k == 0 ? hg.object_body : hg.link_body;
        mjtNum rel[3] = {p[0] - d->xpos[3 * b], p[1] - d->xpos[3 * b + 1], p[2] - d->xpos[3 * b + 2]};
        mju_rotVecMatT(mm->eq_data + mjNEQDATA * hg.eq_id + 3 * k, rel, d->xmat + 9 * b);
      }
    }
    mj_forward(m, d);
  }
  // Objects placed into each other explode on the first step (MuJoCo pushes them apart at once); say which.
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if (c.exclude || c.dist > -kStartOverlapTolerance) continue;
    const char* b1 = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[c.geom1]);
    const char* b2 = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[c.geom2]);
    return make_error(ErrorCode::kInvalidModel, std::string("cell: '") + (b1 ? b1 : "world") + "' and '" +
                                                    (b2 ? b2 : "world") + "' overlap by " +
                                                    num(std::round(-c.dist * 1e4) / 10) + " mm at the start");
  }
  return cw;
}

double CellWorld::grip_error(std::size_t k) const noexcept {
  if (k >= grips_.size()) return std::numeric_limits<double>::quiet_NaN();
  const HeldGrip& hg = grips_[k];
  const mjModel* m = world_.model();
  const mjData* d = world_.data();
  mjtNum w[2][3];
  for (int j = 0; j < 2; ++j) {
    const int b = j == 0 ? hg.object_body : hg.link_body;
    mju_rotVecMat(w[j], m->eq_data + mjNEQDATA * hg.eq_id + 3 * j, d->xmat + 9 * b);
    for (int c = 0; c < 3; ++c) w[j][c] += d->xpos[3 * b + c];
  }
  return std::sqrt((w[0][0] - w[1][0]) * (w[0][0] - w[1][0]) + (w[0][1] - w[1][1]) * (w[0][1] - w[1][1]) +
                   (w[0][2] - w[1][2]) * (w[0][2] - w[1][2]));
}

const CellObject* CellWorld::object(std::string_view id) const noexcept {
  for (const CellObject& o : objects_)
    if (o.id == id) return &o;
  return nullptr;
}

std::optional<Iso3> CellWorld::object_pose(std::string_view id) const noexcept {
  const CellObject* o = object(id);
  if (!o) return std::nullopt;
  const mjData* d = world_.data();
  const int b = o->body_id;
  Iso3 T = Iso3::Identity();
  T.translation() = Vec3(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
  T.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * b);
  return T;
}

std::optional<Iso3> CellWorld::tcp_pose(int robot) const noexcept {
  if (robot < 0 || robot >= static_cast<int>(robots_.size())) return std::nullopt;
  const CellRobot& r = robots_[static_cast<size_t>(robot)];
  if (!r.has_gripper || r.gripper.tcp_site < 0) return std::nullopt;
  const mjData* d = world_.data();
  const int s = r.gripper.tcp_site;
  Iso3 T = Iso3::Identity();
  T.translation() = Vec3(d->site_xpos[3 * s], d->site_xpos[3 * s + 1], d->site_xpos[3 * s + 2]);
  T.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * s);
  return T;
}

void CellWorld::pre_step() noexcept {
  mjData* d = world_.data();
  for (ConveyorBinding& c : conveyors_) {
    if (c.hold_zone > 0) {
      const int f = c.frame_body;
      const Vec3 o(d->xpos[3 * f], d->xpos[3 * f + 1], d->xpos[3 * f + 2]);
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->xmat + 9 * f);
      const double end = c.speed >= 0 ? c.half_size.x() : -c.half_size.x();
      c.holding = false;
      for (const int b : c.item_bodies) {
        const Vec3 l = R.transpose() * (Vec3(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]) - o);
        if (std::abs(l.y()) < c.half_size.y() && l.z() > c.half_size.z() - 0.01 && l.z() < c.half_size.z() + 0.2 &&
            std::abs(end - l.x()) < c.hold_zone)
          c.holding = true;
      }
    }
    d->qvel[c.dof_adr] = c.holding ? 0.0 : c.speed;
    // Belt travel kept within ±kBeltWrap/2 of its centre (the geom overhangs the frame by that much each end).
    double& x = d->qpos[c.qpos_adr];
    if (x > 0.5 * kBeltWrap)
      x -= kBeltWrap;
    else if (x < -0.5 * kBeltWrap)
      x += kBeltWrap;
  }
  for (const JigBinding& j : jigs_) {
    d->qvel[j.dof_adr] = j.speed;
    double& a = d->qpos[j.qpos_adr];
    if (a > kPi)
      a -= 2 * kPi;  // exact for a hinge, keeps qpos small
    else if (a < -kPi)
      a += 2 * kPi;
  }
  sleep_.update(world_.model(), d);
}

void CellWorld::step() noexcept {
  pre_step();
  mj_step(world_.model(), world_.data());
}

bool CellWorld::set_gripper(int robot, double width_m) noexcept {
  if (robot < 0 || robot >= static_cast<int>(robots_.size()) || !robots_[static_cast<size_t>(robot)].has_gripper)
    return false;
  const GripperBinding& g = robots_[static_cast<size_t>(robot)].gripper;
  const double half = 0.5 * std::clamp(width_m, 0.0, kGripperMaxWidth);
  world_.data()->ctrl[g.actuator[0]] = half;
  world_.data()->ctrl[g.actuator[1]] = half;
  return true;
}

double CellWorld::gripper_width(int robot) const noexcept {
  if (robot < 0 || robot >= static_cast<int>(robots_.size()) || !robots_[static_cast<size_t>(robot)].has_gripper)
    return 0.0;
  const GripperBinding& g = robots_[static_cast<size_t>(robot)].gripper;
  return world_.data()->qpos[g.qpos_adr[0]] + world_.data()->qpos[g.qpos_adr[1]];
}

Payload CellWorld::gripper_payload(int robot) const {
  Payload p;
  if (robot < 0 || robot >= static_cast<int>(robots_.size())) return p;
  const CellRobot& r = robots_[static_cast<size_t>(robot)];
  const mjModel* m = world_.model();
  const mjData* d = world_.data();
  const int flange_body = r.binding.body_id.back();
  const int mount = r.ft ? r.ft->body : r.gripper.palm_body;
  if (mount < 0) return p;
  // Bodies of the mount's subtree (bodies are numbered so that a parent precedes its children).
  std::vector<bool> below(static_cast<size_t>(m->nbody), false);
  below[static_cast<size_t>(mount)] = true;
  for (int b = mount + 1; b < m->nbody; ++b)
    below[static_cast<size_t>(b)] = below[static_cast<size_t>(m->body_parentid[b])];
  double mass = 0;
  Vec3 com = Vec3::Zero();
  for (int b = mount; b < m->nbody; ++b)
    if (below[static_cast<size_t>(b)]) {
      mass += m->body_mass[b];
      com += m->body_mass[b] * Vec3(d->xipos[3 * b], d->xipos[3 * b + 1], d->xipos[3 * b + 2]);
    }
  if (mass <= 0) return p;
  com /= mass;
  Mat3 inertia = Mat3::Zero();
  for (int b = mount; b < m->nbody; ++b)
    if (below[static_cast<size_t>(b)]) {
      const Mat3 rot = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->ximat + 9 * b);
      const Vec3 diag(m->body_inertia[3 * b], m->body_inertia[3 * b + 1], m->body_inertia[3 * b + 2]);
      const Vec3 off = Vec3(d->xipos[3 * b], d->xipos[3 * b + 1], d->xipos[3 * b + 2]) - com;
      inertia += rot * diag.asDiagonal() * rot.transpose() +
                 m->body_mass[b] * (off.squaredNorm() * Mat3::Identity() - off * off.transpose());
    }
  Iso3 world_T_link = Iso3::Identity();
  world_T_link.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * flange_body);
  world_T_link.translation() =
      Vec3(d->xpos[3 * flange_body], d->xpos[3 * flange_body + 1], d->xpos[3 * flange_body + 2]);
  const Iso3 world_T_flange = world_T_link * r.model.tool();
  const Mat3 rt = world_T_flange.linear().transpose();
  p.mass = mass;
  p.com = world_T_flange.inverse() * com;
  p.inertia = rt * inertia * rt.transpose();
  return p;
}

}  // namespace cellmate::sim
