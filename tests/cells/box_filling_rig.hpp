// tests/cells/box_filling_rig.hpp — the box-filling cell (cellmate/cells/box_filling.hpp) against a synthetic world,
// no simulator: the cell is built from scenarios/box_filling.yaml as app::make_cell builds it (params, bindings,
// the box and the conveyor marker from the scenario's objects), the cameras' frames are rendered analytically (depth:
// tests/perception/synthetic_scene.hpp's ray casts of the table, the box, the conveyor and the items; grey: the
// conveyor's ArUco marker, tests/perception/synthetic_marker.hpp), and the arm is a kinematic
// follower of the cell's desired TCP pose (damped least squares). Contacts are springs on the reference's
// penetration of a surface (what an impedance-controlled arm pressing on a rigid surface measures); the gripper
// stops on an item between its pads. Not physics: enough for the FSM's transitions to happen for their reasons.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "../perception/synthetic_marker.hpp"
#include "../perception/synthetic_scene.hpp"
#include "../support/alloc_counter.hpp"
#include "cellmate/cells/box_filling.hpp"
#include "cellmate/cells/cell_params.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/perception/conveyor.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kinematics.hpp"

namespace cellmate::cells::testing {

namespace pt = perception::testing;

/// The world pose of a scenario object (its pose composed with its parents').
inline Iso3 object_pose(const io::Scenario& s, const std::string& id) {
  for (const io::ObjectSpec& o : s.objects)
    if (o.id == id) {
      const Iso3 local = pose_from_xyz_rpy(o.pose.xyz, o.pose.rpy);
      return o.parent.empty() ? local : object_pose(s, o.parent) * local;
    }
  return Iso3::Identity();
}
inline const io::ObjectSpec* object(const io::Scenario& s, const std::string& id) {
  for (const io::ObjectSpec& o : s.objects)
    if (o.id == id) return &o;
  return nullptr;
}
inline const io::SensorSpec* sensor(const io::Scenario& s, const std::string& id) {
  for (const io::SensorSpec& x : s.sensors)
    if (x.id == id) return &x;
  return nullptr;
}

/// What make_box_filling (cellmate/app/cell_factory.cpp) reads from the scenario and the simulated world, without
/// the world: the box pose from the object tree, the TCP from sim::gripper_tcp_z's formula, the gripper's mass.
inline BoxFillingParams params_from_scenario(const io::Scenario& s) {
  BoxFillingParams p;
  p.measure_box = false;  // the rig's tests give the box; measuring it is tested on the simulator's frames
  for (const io::ObjectSpec& o : s.objects)
    if (o.kind == io::ObjectKind::kItem) {
      p.item_mass_kg = o.mass;
      break;
    }
  const std::string why = box_filling_params().apply(p, s.params, s.bindings);  // the scenario binds every role
  if (!why.empty()) std::fprintf(stderr, "params: %s\n", why.c_str());
  p.people_source = PeopleSource::kOracle;  // the rig's co-worker is a synthetic skeleton (no people cameras)
  const io::ObjectSpec* box = object(s, s.bindings.at("box"));
  const io::ObjectSpec* marker = object(s, s.bindings.at("conveyor"));
  p.box_length_m = std::max(box->size.x(), box->size.y());
  p.box_width_m = std::min(box->size.x(), box->size.y());
  p.box_height_m = box->size.z();
  p.box_wall_m = box->wall_thickness;
  const Iso3 box_pose = object_pose(s, box->id);
  p.table_z_m = box_pose.translation().z() - 0.5 * box->size.z();
  p.box_layout_centre = Vec3(box_pose.translation().x(), box_pose.translation().y(), p.table_z_m + box->wall_thickness);
  p.conveyor.dictionary = perception::aruco_dictionary(io::to_string(marker->dictionary));
  p.conveyor.marker_id = marker->marker_id, p.conveyor.marker_side_m = marker->size.x();
  p.conveyor.marker_T_grasp = Iso3::Identity();
  p.conveyor.marker_T_grasp.translation() = p.grasp_offset_m;
  p.conveyor.marker_T_grasp.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  // sim::gripper_tcp_z: palm face 5 cm below the mount, the grasp point 2 cm above the pads' tips.
  p.flange_T_tcp = Iso3(Eigen::Translation3d(0, 0, 0.05 + s.robots[0].finger_length - 0.02));
  p.payload.mass = 0.73;  // sim's palm 0.70 kg + two 15 g fingers (only the controller's gravity terms see it)
  p.payload.com = Vec3(0, 0, 0.06);
  p.payload.inertia = 1e-3 * Mat3::Identity();
  return p;
}

struct Event {
  double t;
  std::string text;
};

/// The rig: world state, the cell, and one 1 ms tick as the simulator's runner orders it (sensors sampled at t,
/// perceive() on a new frame, step(), then the arm and the gripper move to t + dt).
class Rig {
 public:
  // Scene (world frame).
  io::Scenario scenario;
  BoxFillingParams params;
  Iso3 world_T_box = Iso3::Identity();  ///< bottom centre of the box on the bench
  double table_z = 0.75, belt_top = 0.80;
  Vec3 item_at_stop = Vec3::Zero();  ///< bottom centre of the shell waiting at the end stop
  double item_r = 0.03, item_h = 0.05;
  bool belt_item = true;        ///< a shell waits at the pick point (the depth image shows it)
  bool belt_item_solid = true;  ///< … and the pads can close on it (false: the image shows one, the gripper finds none)
  double refill_after_s = 1.0;  ///< the belt brings the next shell this long after a pick (< 0: never)
  std::vector<Vec2> box_items;  ///< centres (box frame, from the box's centre) of shells standing on the floor
  // Faults a test injects.
  bool depth_frames = true, grey_frames = true;  ///< false: the camera stops (the last frame keeps its stamp)
  bool wrench_fresh = true;
  bool nan_joint = false;  ///< the joint reading's q[3] is NaN (a faulty driver)
  Vec6 injected_wrench = Vec6::Zero();
  std::function<void(Rig&)> before_step;  ///< called every tick before the cell runs (tests' scripts)

  std::unique_ptr<BoxFillingCell> cell;
  hal::CellInputs in;
  hal::CellOutputs out;
  std::vector<Event> events;
  std::vector<std::string> phases, task_states;  ///< each value as it changed (to_string of the phase; task_state)
  long step_allocations = 0;
  long steps = 0;

  // Arm and gripper.
  std::optional<robot::RobotModel> tcp_model;  ///< the arm with the cell's TCP (the cell's desired pose's point)
  JointVector q, dq, q_rest;
  double width = 0.08, width_cmd = 0.08;
  bool held = false;
  double hold_offset = 0.0;  ///< TCP z − held item's bottom z
  double picked_at = -1;
  Vec3 force_on_robot = Vec3::Zero();
  int items_released_in_box = 0, items_set_down_elsewhere = 0;

  enum class Streams { kBoth, kNoDepthStream, kDepthNeverArrives };

  explicit Rig(const std::function<void(BoxFillingParams&)>& tweak = {}, Streams streams = Streams::kBoth) {
    io::ScenarioResult loaded =
        io::load_scenario_file(std::string(CELLMATE_SOURCE_DIR) + "/scenarios/box_filling.yaml");
    if (!loaded.ok()) {
      std::fprintf(stderr, "scenario: %s\n", loaded.problems().front().message.c_str());
      std::abort();
    }
    scenario = *loaded;
    params = params_from_scenario(scenario);
    if (tweak) tweak(params);
    const io::ObjectSpec* box = object(scenario, scenario.bindings.at("box"));
    world_T_box = object_pose(scenario, box->id) * Eigen::Translation3d(0, 0, -0.5 * box->size.z());
    table_z = params.table_z_m;
    const io::ObjectSpec* conv = object(scenario, "conveyor");
    belt_top = object_pose(scenario, conv->id).translation().z() + 0.5 * conv->size.z();
    // The shell queued against the end stop (the belt's indexing stop): its upstream face minus the radius.
    const Iso3 stop = object_pose(scenario, "end_stop");
    const io::ObjectSpec* stop_spec = object(scenario, "end_stop");
    item_r = 0.5 * params.item_diameter_m, item_h = params.item_height_m;
    item_at_stop = Vec3(stop.translation().x() - 0.5 * stop_spec->size.x() - item_r, stop.translation().y(), belt_top);

    const io::RobotSpec& arm = scenario.robots[0];
    robot::RobotModel model = builtin_robot_or_die(arm.model).with_base(pose_from_xyz_rpy(arm.base.xyz, arm.base.rpy));
    tcp_model = model.with_tool(model.tool() * params.flange_T_tcp);
    auto created = BoxFillingCell::create(model, params);
    if (!created) {
      std::fprintf(stderr, "cell: %s\n", created.error().message.c_str());
      std::abort();
    }
    cell = std::move(*created);
    q = JointVector::Zero(model.dof());
    for (int j = 0; j < model.dof(); ++j) q[j] = arm.initial_q[std::size_t(j)];
    q_rest = q;
    dq = JointVector::Zero(model.dof());

    // Cameras: intrinsics and poses from the scenario (the loader turned fov_y into fx, fy, cx, cy).
    for (const char* role : {"box_depth", "box_grey"}) {
      const io::SensorSpec* s = sensor(scenario, scenario.bindings.at(role));
      perception::PinholeCamera c;
      c.width = s->camera.width, c.height = s->camera.height;
      c.fx = s->camera.fx, c.fy = s->camera.fy, c.cx = s->camera.cx, c.cy = s->camera.cy;
      c.world_T_camera = pose_from_xyz_rpy(s->pose.xyz, s->pose.rpy);
      (std::string(role) == "box_depth" ? depth_cam : grey_cam) = c;
      if (std::string(role) == "box_depth" && streams == Streams::kNoDepthStream) continue;
      hal::ImageView v;
      v.sensor_id = s->id;  // the scenario copy outlives the inputs
      v.encoding = s->kind == io::SensorKind::kDepthCamera ? hal::ImageEncoding::kDepth32F : hal::ImageEncoding::kMono8;
      v.width = c.width, v.height = c.height, v.fx = c.fx, v.fy = c.fy, v.cx = c.cx, v.cy = c.cy;
      v.O_T_C = c.world_T_camera;
      in.images.push_back(v);
      (v.encoding == hal::ImageEncoding::kDepth32F ? depth_slot : grey_slot) = int(in.images.size()) - 1;
    }
    if (streams == Streams::kDepthNeverArrives) depth_frames = false;
    const io::SensorSpec* ds = sensor(scenario, scenario.bindings.at("box_depth"));
    const io::SensorSpec* gs = sensor(scenario, scenario.bindings.at("box_grey"));
    depth_period = int(std::lround(1.0 / (ds->rate_Hz * dt)));
    grey_period = int(std::lround(1.0 / (gs->rate_Hz * dt)));
    const io::ObjectSpec* mk = object(scenario, scenario.bindings.at("conveyor"));
    Iso3 world_T_marker = object_pose(scenario, mk->id);
    world_T_marker.translation() += world_T_marker.linear() * Vec3(0, 0, 0.5 * mk->size.z());  // its +z face
    grey = perception::testing::render_aruco_marker(grey_cam, world_T_marker, params.conveyor.dictionary, mk->marker_id,
                                                    mk->size.x(), 20);

    in.period_s = dt;
    in.robots.resize(1);
    hal::RobotState& st = in.robots[0];
    st.q = q, st.dq = dq, st.tau_J = JointVector::Zero(model.dof());
    st.joints_valid = st.wrench_valid = true;
    st.stamp_s = st.wrench_stamp_s = 0;
    st.gripper_width_m = width;
    cell->start(in, out);
  }

  double time() const { return double(k) * dt; }
  std::string task_state() const { return std::string(out.task_state); }
  std::string phase() const { return BoxFillingCell::to_string(cell->phase()); }
  Iso3 tcp() const { return robot::tool_pose(*tcp_model, q); }
  bool inside_box(const Vec3& w, double margin = 0.0) const {
    const Vec3 b = world_T_box.inverse() * w;
    return std::abs(b.x()) < 0.5 * params.box_length_m + margin && std::abs(b.y()) < 0.5 * params.box_width_m + margin;
  }
  double metric(const std::string& name) const {
    for (const hal::Cell::Metric& m : cell->metrics())
      if (m.name == name) return m.value;
    return -1.0;
  }
  int count_events(const std::string& text) const {
    int n = 0;
    for (const Event& e : events) n += e.text.find(text) != std::string::npos;
    return n;
  }
  bool has_event(const std::string& text) const { return count_events(text) > 0; }
  /// The time of the first event containing `text` after `after`, or -1.
  double event_time(const std::string& text, double after = -1.0) const {
    for (const Event& e : events)
      if (e.t > after && e.text.find(text) != std::string::npos) return e.t;
    return -1.0;
  }
  std::string event_log() const {
    std::string s;
    for (const Event& e : events) s += std::to_string(e.t).substr(0, 7) + " " + e.text + "\n";
    return s;
  }
  /// Ticks until `done(rig)` or `max_s` of simulated time; true when `done` came.
  bool run_until(const std::function<bool(const Rig&)>& done, double max_s) {
    const double end = time() + max_s;
    while (time() < end) {
      tick();
      if (done(*this)) return true;
    }
    return false;
  }
  bool run_until_event(const std::string& text, double max_s) {
    const std::size_t from = events.size();
    return run_until(
        [&](const Rig& r) {
          for (std::size_t i = from; i < r.events.size(); ++i)
            if (r.events[i].text.find(text) != std::string::npos) return true;
          return false;
        },
        max_s);
  }
  void run_for(double s) {
    run_until([](const Rig&) { return false; }, s);
  }

  void tick() {
    const double t = time();
    if (before_step) before_step(*this);
    // Sensors at t.
    hal::RobotState& st = in.robots[0];
    st.q = q, st.dq = dq, st.stamp_s = t;
    if (nan_joint) st.q[3] = std::numeric_limits<double>::quiet_NaN();
    st.O_F_ext.setZero();
    st.O_F_ext.head<3>() = force_on_robot;
    st.O_F_ext += injected_wrench;
    if (wrench_fresh) st.wrench_stamp_s = t;
    st.gripper_width_m = width;
    bool new_image = false;
    if (depth_slot >= 0 && depth_frames && k % depth_period == 0) {
      if (rendered_version != scene_version()) render_depth();
      hal::ImageView& v = in.images[std::size_t(depth_slot)];
      v.data = depth.data(), v.valid = true, v.stamp_s = t;
      new_image = true;
    }
    if (grey_slot >= 0 && grey_frames && k % grey_period == 0) {
      hal::ImageView& v = in.images[std::size_t(grey_slot)];
      v.data = grey.data(), v.valid = true, v.stamp_s = t;
      new_image = true;
    }
    if (k % 33 == 0) in.human.stamp_s = t;  // a 30 Hz tracker
    in.time_s = t;
    out.event_count = 0;
    if (new_image) cell->perceive(in, out);
    const long a0 = cellmate::test::allocation_count();
    cell->step(in, out);
    step_allocations += cellmate::test::allocation_count() - a0;
    ++steps;
    for (int i = 0; i < out.event_count; ++i) events.push_back({t, out.events[std::size_t(i)].text.data()});
    if (phases.empty() || phases.back() != phase()) phases.push_back(phase());
    if (task_states.empty() || task_states.back() != task_state()) task_states.push_back(task_state());
    if (out.commands[0].gripper_width_m >= 0) width_cmd = out.commands[0].gripper_width_m;
    move_arm();
    move_gripper();
    if (!belt_item && refill_after_s >= 0 && picked_at >= 0 && t - picked_at >= refill_after_s)
      belt_item = true, picked_at = -1;
    ++k;
  }

  /// Whether `seq` holds `sub` in order (other values may come between).
  static bool in_order(const std::vector<std::string>& seq, const std::vector<std::string>& sub) {
    std::size_t i = 0;
    for (const std::string& x : seq)
      if (i < sub.size() && x == sub[i]) ++i;
    return i == sub.size();
  }
  static std::string join(const std::vector<std::string>& v) {
    std::string s;
    for (const std::string& x : v) s += (s.empty() ? "" : " > ") + x;
    return s;
  }
  /// Takes the held item out of the gripper (a slip): the fingers then close on nothing.
  void drop_held_item() { held = false; }

 private:
  static robot::RobotModel builtin_robot_or_die(const std::string& name) {
    auto m = robot::builtin_robot(name);
    if (!m) std::abort();
    return *m;
  }

  std::uint64_t scene_version() const {
    std::uint64_t h = belt_item ? 1 : 0;
    for (const Vec2& c : box_items) h = h * 1315423911u + std::uint64_t(std::llround(1e4 * c.x() + 7e4 * c.y() + 3e8));
    return h * 31 + box_items.size();
  }

  void render_depth() {
    pt::Scene s;
    s.table_z = table_z;
    const double l = params.box_length_m, w = params.box_width_m, h = params.box_height_m, t = params.box_wall_m;
    pt::add_open_box(s, world_T_box, l, w, h, t, t);
    const auto solid = [&](const std::string& id) {
      const io::ObjectSpec* o = object(scenario, id);
      if (o) s.boxes.push_back({object_pose(scenario, id), 0.5 * o->size});
    };
    for (const char* id : {"conveyor", "end_stop", "rail_left", "rail_right", "conveyor_marker"}) solid(id);
    if (belt_item) s.cylinders.push_back({item_at_stop, item_r, item_h});
    for (const Vec2& c : box_items) s.cylinders.push_back({world_T_box * Vec3(c.x(), c.y(), t), item_r, item_h});
    depth = pt::render_depth(s, depth_cam);
    rendered_version = scene_version();
  }

  /// The lowest TCP height at horizontal position xy: the pads' tips (2 cm below the TCP) on the surface under
  /// them, and a held item's bottom on the floor or on another item.
  double lowest_tcp_z(const Vec3& p) const {
    double surface = table_z;
    const Vec3 b = world_T_box.inverse() * p;
    const bool in_box = inside_box(p);
    if (in_box) surface = table_z + params.box_wall_m;
    const Vec3 belt = object_pose(scenario, "conveyor").inverse() * p;
    const io::ObjectSpec* conv = object(scenario, "conveyor");
    if (std::abs(belt.x()) < 0.5 * conv->size.x() && std::abs(belt.y()) < 0.5 * conv->size.y()) surface = belt_top;
    double z = surface + 0.02;
    if (held) {
      double floor = surface;
      if (in_box)
        for (const Vec2& c : box_items)
          if ((c - b.head<2>()).norm() < 2 * item_r - 1e-3)
            floor = std::max(floor, table_z + params.box_wall_m + item_h);
      z = std::max(z, floor + hold_offset);
    }
    return z;
  }

  /// A held item below the rim stays inside the walls and out of the other items (box frame, its centre at p).
  Vec3 keep_item_in_box(const Vec3& p) const {
    if (!held || !inside_box(p, 0.02)) return p;
    if (p.z() - hold_offset > table_z + params.box_height_m) return p;  // above the rim
    Vec3 b = world_T_box.inverse() * p;
    const double hx = 0.5 * params.box_length_m - params.box_wall_m - item_r;
    const double hy = 0.5 * params.box_width_m - params.box_wall_m - item_r;
    b.x() = std::clamp(b.x(), -hx, hx), b.y() = std::clamp(b.y(), -hy, hy);
    for (const Vec2& c : box_items) {
      const Vec2 d = b.head<2>() - c;
      if (d.norm() < 2 * item_r && d.norm() > 1e-9) b.head<2>() = c + 2 * item_r * d.normalized();
    }
    return world_T_box * b;
  }

  void move_arm() {
    if (!out.telemetry.robots[0].has_target) return;
    const Iso3& desired = out.telemetry.robots[0].O_T_EE_d;
    if (!desired.matrix().allFinite()) return;
    // The reachable target: the desired pose with its penetration of surfaces removed; the spring force of that
    // penetration is what the arm's wrench estimate sees (k = 1000 N/m, the impedance's order of stiffness).
    Vec3 p = desired.translation();
    p.z() = std::max(p.z(), lowest_tcp_z(p));
    p = keep_item_in_box(p);
    p.z() = std::max(p.z(), lowest_tcp_z(p));
    force_on_robot = 1000.0 * (p - desired.translation());
    // Damped least squares towards it, 1 ms: converges within a few ticks (a stiff, well-tuned arm).
    robot::forward_kinematics(*tcp_model, q, kin);
    const Iso3& cur = kin.world_T_tool;
    Vec6 e;
    e.head<3>() = p - cur.translation();
    const Eigen::AngleAxisd rot(desired.linear() * cur.linear().transpose());
    e.tail<3>() = rot.angle() * rot.axis();
    const Jacobian J = robot::tool_jacobian(*tcp_model, kin);
    const Mat6 JJt = J * J.transpose() + 1e-4 * Mat6::Identity();
    const Vec6 y = JJt.ldlt().solve(0.5 * e);
    JointVector step = J.transpose() * y;
    // Null space: a slow pull towards the start posture keeps the redundant joint from drifting.
    const JointVector ns = 0.002 * (q_rest - q);
    step += ns - J.transpose() * JJt.ldlt().solve(J * ns);
    const double cap = 3.0 * dt;  // 3 rad/s
    if (step.cwiseAbs().maxCoeff() > cap) step *= cap / step.cwiseAbs().maxCoeff();
    q += step;
    dq = step / dt;
  }

  void move_gripper() {
    const double speed = 0.25;  // m/s of opening: open to closed in 0.32 s, within the cell's grasp_settle_s
    const double before = width;
    double target = width_cmd;
    const Vec3 p = tcp().translation();
    const Vec3 c = item_at_stop + Vec3(0, 0, 0.5 * item_h);
    const bool between = belt_item && belt_item_solid && (p.head<2>() - c.head<2>()).norm() < 0.015 &&
                         std::abs(p.z() - c.z()) < 0.5 * item_h;
    if (held || between) target = std::max(target, 2 * item_r);
    width += std::clamp(target - width, -speed * dt, speed * dt);
    if (!held && between && width <= 2 * item_r + 1e-9 && before > width - 1e-12 && width_cmd < 2 * item_r) {
      held = true, hold_offset = p.z() - item_at_stop.z();
      belt_item = false, picked_at = time();
    } else if (held && width > 2 * item_r + 0.002) {  // opened: the item stays where it is
      held = false;
      if (inside_box(p)) {
        const Vec3 b = world_T_box.inverse() * p;
        box_items.push_back(b.head<2>());
        ++items_released_in_box;
      } else {
        ++items_set_down_elsewhere;
      }
    }
  }

  static constexpr double dt = 1e-3;
  long k = 0;
  int depth_slot = -1, grey_slot = -1, depth_period = 33, grey_period = 100;
  perception::PinholeCamera depth_cam, grey_cam;
  std::vector<float> depth;
  std::vector<std::uint8_t> grey;
  std::uint64_t rendered_version = ~std::uint64_t(0);
  robot::KinematicsData kin;
};

}  // namespace cellmate::cells::testing
