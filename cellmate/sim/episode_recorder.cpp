// cellmate/sim/episode_recorder.cpp — see episode_recorder.hpp.
#include "cellmate/sim/episode_recorder.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "cellmate/io/cdr.hpp"
#include "cellmate/sim/cell_world.hpp"
#include "cellmate/sim/ros_conventions.hpp"
#include "cellmate/sim/simulation.hpp"

namespace cellmate::sim {
namespace {

namespace m = io::msg;

m::Time stamp(double t) { return m::Time::from_ns(std::int64_t(std::llround(t * 1e9))); }

}  // namespace

// rosbag2's "offered_qos_profiles" channel metadata (MCAP ros2 profile), as ROS 2 Humble writes it: a YAML list
// of one profile with the rmw enums as numbers (history 1 = keep_last; reliability 1 = reliable; durability
// 1 = transient_local, 2 = volatile; liveliness 1 = automatic) and "infinite" durations.
std::string offered_qos_yaml(bool transient_local) {
  static const char* kInf = "\n    sec: 9223372036\n    nsec: 854775807";
  return std::string("- history: 1\n  depth: ") + (transient_local ? "1" : "10") +
         "\n  reliability: 1\n  durability: " + (transient_local ? "1" : "2") + "\n  deadline:" + kInf +
         "\n  lifespan:" + kInf + "\n  liveliness: 1\n  liveliness_lease_duration:" + kInf +
         "\n  avoid_ros_namespace_conventions: false";
}

namespace {

// One Schema record per message type (the writer adds one per call), QoS metadata on every channel.
template <typename T>
std::uint16_t channel(io::McapWriter& w, std::map<std::string, std::uint16_t>& schemas, const std::string& topic,
                      bool transient_local = false) {
  const io::Ros2Schema& s = io::schema_of<T>();
  auto it = schemas.find(s.name);
  if (it == schemas.end()) it = schemas.emplace(s.name, w.add_schema(s.name, "ros2msg", s.text)).first;
  return w.add_channel(topic, it->second, "cdr", {{"offered_qos_profiles", offered_qos_yaml(transient_local)}});
}

m::Transform transform_of(const Iso3& T) {
  m::Transform x;
  x.translation = {T.translation().x(), T.translation().y(), T.translation().z()};
  const Eigen::Quaterniond q(T.rotation());
  x.rotation = {q.x(), q.y(), q.z(), q.w()};
  return x;
}

Iso3 body_pose(const mjData* d, int b) {
  Iso3 T = Iso3::Identity();
  T.translation() = Vec3(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
  T.linear() = Eigen::Quaterniond(d->xquat[4 * b], d->xquat[4 * b + 1], d->xquat[4 * b + 2], d->xquat[4 * b + 3])
                   .normalized()
                   .toRotationMatrix();
  return T;
}

std::uint8_t log_level(hal::EventKind k) {
  switch (k) {
    case hal::EventKind::kSafety:
      return m::Log::kError;
    case hal::EventKind::kFaultReaction:
      return m::Log::kWarn;
    default:
      return m::Log::kInfo;
  }
}

m::Pose pose_of(const Iso3& T) {
  m::Pose p;
  p.position = {T.translation().x(), T.translation().y(), T.translation().z()};
  const Eigen::Quaterniond q(T.rotation());
  p.orientation = {q.x(), q.y(), q.z(), q.w()};
  return p;
}

// Every visible geom as a Marker in its body's frame (MuJoCo geom types mapped to the closest Marker type).
m::MarkerArray scene_markers(const mjModel* mm) {
  m::MarkerArray arr;
  for (int g = 0; g < mm->ngeom; ++g) {
    const float* rgba = mm->geom_rgba + 4 * g;
    if (mm->geom_matid[g] >= 0) rgba = mm->mat_rgba + 4 * mm->geom_matid[g];
    if (rgba[3] <= 0.0f) continue;
    const int b = mm->geom_bodyid[g];
    const char* body = b == 0 ? "world" : mj_id2name(mm, mjOBJ_BODY, b);
    m::Marker k;
    k.header.frame_id = body ? std::string(body) : "body_" + std::to_string(b);  // as cell_frames() names it
    k.ns = k.header.frame_id;
    k.id = g;
    k.frame_locked = true;
    k.color = {rgba[0], rgba[1], rgba[2], rgba[3]};
    k.pose.position = {mm->geom_pos[3 * g], mm->geom_pos[3 * g + 1], mm->geom_pos[3 * g + 2]};
    k.pose.orientation = {mm->geom_quat[4 * g + 1], mm->geom_quat[4 * g + 2], mm->geom_quat[4 * g + 3],
                          mm->geom_quat[4 * g]};
    const mjtNum* sz = mm->geom_size + 3 * g;
    switch (mm->geom_type[g]) {
      case mjGEOM_PLANE: {
        const double hx = sz[0] > 0 ? sz[0] : 5.0, hy = sz[1] > 0 ? sz[1] : 5.0;
        k.type = m::Marker::kCube;
        k.scale = {2 * hx, 2 * hy, 0.002};
        k.pose.position.z -= 0.001;
        break;
      }
      case mjGEOM_SPHERE:
        k.type = m::Marker::kSphere;
        k.scale = {2 * sz[0], 2 * sz[0], 2 * sz[0]};
        break;
      case mjGEOM_ELLIPSOID:
        k.type = m::Marker::kSphere;
        k.scale = {2 * sz[0], 2 * sz[1], 2 * sz[2]};
        break;
      case mjGEOM_CYLINDER:
        k.type = m::Marker::kCylinder;
        k.scale = {2 * sz[0], 2 * sz[0], 2 * sz[1]};
        break;
      case mjGEOM_CAPSULE: {
        // No capsule Marker: a cylinder and a sphere at each end (ids offset so they stay unique).
        k.type = m::Marker::kCylinder;
        k.scale = {2 * sz[0], 2 * sz[0], 2 * sz[1]};
        const Eigen::Quaterniond q(mm->geom_quat[4 * g], mm->geom_quat[4 * g + 1], mm->geom_quat[4 * g + 2],
                                   mm->geom_quat[4 * g + 3]);
        const Vec3 c(mm->geom_pos[3 * g], mm->geom_pos[3 * g + 1], mm->geom_pos[3 * g + 2]);
        for (int e = 0; e < 2; ++e) {
          m::Marker cap = k;
          cap.id = mm->ngeom * (e + 1) + g;
          cap.type = m::Marker::kSphere;
          cap.scale = {2 * sz[0], 2 * sz[0], 2 * sz[0]};
          const Vec3 p = c + q * Vec3(0, 0, e == 0 ? -sz[1] : sz[1]);
          cap.pose.position = {p.x(), p.y(), p.z()};
          arr.markers.push_back(std::move(cap));
        }
        break;
      }
      case mjGEOM_BOX:
        k.type = m::Marker::kCube;
        k.scale = {2 * sz[0], 2 * sz[1], 2 * sz[2]};
        break;
      case mjGEOM_MESH: {
        const int mesh = mm->geom_dataid[g];
        if (mesh < 0) continue;
        k.type = m::Marker::kTriangleList;
        k.scale = {1, 1, 1};
        const float* vert = mm->mesh_vert + 3 * mm->mesh_vertadr[mesh];
        const int* face = mm->mesh_face + 3 * mm->mesh_faceadr[mesh];
        for (int f = 0; f < mm->mesh_facenum[mesh]; ++f)
          for (int v = 0; v < 3; ++v) {
            const float* p = vert + 3 * face[3 * f + v];
            k.points.push_back({p[0], p[1], p[2]});
          }
        break;
      }
      default:
        continue;  // height fields: not drawn
    }
    arr.markers.push_back(std::move(k));
  }
  return arr;
}

std::int8_t grid_value(float p) {
  if (!std::isfinite(p)) return -1;
  return std::int8_t(std::lround(std::clamp(double(p), 0.0, 1.0) * 100.0));
}

}  // namespace

Result<std::unique_ptr<EpisodeRecorder>> EpisodeRecorder::open(const std::string& path, Simulation& sim,
                                                               const EpisodeRecorderOptions& options) {
  if (!(options.tf_rate_Hz > 0) || !std::isfinite(options.tf_rate_Hz))
    return make_error(ErrorCode::kInvalidArgument, "episode log: tf_rate_Hz must be > 0");
  io::McapWriterOptions wo;
  wo.flush_interval_ms = options.flush_interval_ms;
  wo.compression = options.compression;
  auto w = io::McapWriter::open(path, wo);
  if (!w) return w.error();
  std::unique_ptr<EpisodeRecorder> r(new EpisodeRecorder(std::move(*w)));
  r->opt_ = options;
  io::McapWriter& mw = r->writer_;
  auto& schemas = r->schemas_;
  const io::Scenario& sc = sim.scenario();
  CellWorld& world = sim.world();
  const mjModel* mm = world.world().model();
  for (std::size_t i = 0; i < sc.robots.size() && i < world.robots().size(); ++i) {
    const io::RobotSpec& rs = sc.robots[i];
    const CellRobot& cr = world.robots()[i];
    RobotChannels c;
    c.joints = channel<m::JointState>(mw, schemas, "/" + rs.id + "/joint_states");
    c.wrench = channel<m::WrenchStamped>(mw, schemas, "/" + rs.id + "/wrench");
    c.ft = channel<m::WrenchStamped>(mw, schemas, "/" + rs.id + "/ft");
    c.pose = channel<m::PoseStamped>(mw, schemas, "/" + rs.id + "/ee_pose");
    c.pose_desired = channel<m::PoseStamped>(mw, schemas, "/" + rs.id + "/ee_pose_desired");
    c.control = channel<m::ControlState>(mw, schemas, "/" + rs.id + "/control");
    c.base_frame = cr.prefix + cr.model.link(0).name;
    c.tool_frame =
        cr.binding.tool_site >= 0 ? std::string(mj_id2name(mm, mjOBJ_SITE, cr.binding.tool_site)) : c.base_frame;
    c.ft_frame = cr.ft ? cr.prefix + cr.ft->sensor_id : c.tool_frame;
    // Arm joints as MuJoCo names them ("<id>/<joint>", = the URDF's), then the gripper's fingers.
    for (const auto& j : cr.model.joints()) c.joint_names.push_back(cr.prefix + j.name);
    if (cr.has_gripper)
      for (int k = 0; k < 2; ++k) {
        const int j = cr.gripper.finger_joint[k];
        if (j < 0) continue;
        c.joint_names.push_back(mj_id2name(mm, mjOBJ_JOINT, j));
        c.finger_qpos.push_back(cr.gripper.qpos_adr[k]);
        c.finger_dof.push_back(cr.gripper.dof_adr[k]);
        c.finger_actuator.push_back(cr.gripper.actuator[k]);
      }
    r->robots_.push_back(std::move(c));
  }
  r->grid_ = channel<m::OccupancyGrid>(mw, schemas, "/cellmate/occupancy_grid");
  r->summary_ = channel<m::String>(mw, schemas, "/cellmate/summary");
  r->panels_ = channel<m::String>(mw, schemas, "/cellmate/panels");
  const std::uint16_t info = channel<m::String>(mw, schemas, "/cellmate/run_info", true);
  const std::uint16_t scene = channel<m::MarkerArray>(mw, schemas, "/scene", true);
  const std::uint16_t tf_static = channel<m::TFMessage>(mw, schemas, "/tf_static", true);
  const std::uint16_t description = channel<m::String>(mw, schemas, "/robot_description", true);
  if (Status st =
          r->write(info, 0.0, io::serialize(m::String{options.run_info_json.empty() ? "{}" : options.run_info_json}));
      !st)
    return st.error();
  if (Status st = r->write(scene, 0.0, io::serialize(scene_markers(mm))); !st) return st.error();
  // The frame tree: constant edges once on /tf_static (stamp 0), moving ones prepared for /tf.
  m::TFMessage statics;
  for (const TfFrame& f : cell_frames(world, sc)) {
    m::TransformStamped ts;
    ts.header = {stamp(0.0), f.parent};
    ts.child_frame_id = f.name;
    if (!f.dynamic) {
      ts.transform = transform_of(f.parent_T_child);
      statics.transforms.push_back(std::move(ts));
    } else {
      r->tf_msg_.transforms.push_back(std::move(ts));
      r->tf_bodies_.push_back({f.body, f.parent_body});
    }
  }
  if (Status st = r->write(tf_static, 0.0, io::serialize(statics)); !st) return st.error();
  if (!world.robots().empty())
    if (Status st = r->write(description, 0.0, io::serialize(m::String{cell_urdf(world)})); !st) return st.error();
  r->tf_ = channel<m::TFMessage>(mw, schemas, "/tf");
  r->clock_ = channel<m::Clock>(mw, schemas, "/clock");
  r->task_ = channel<m::TaskState>(mw, schemas, "/cellmate/task_state");
  r->events_ = channel<m::SafetyEvent>(mw, schemas, "/cellmate/events");
  r->rosout_ = channel<m::Log>(mw, schemas, "/rosout");
  r->metrics_ = channel<m::Metric>(mw, schemas, "/cellmate/metrics");
  for (const hal::ImageView& v : sim.inputs().images) {
    ImageChannels ic;
    const std::string ns = "/camera/" + std::string(v.sensor_id);
    for (const io::SensorSpec& s : sc.sensors)
      if (s.id == v.sensor_id) ic.rate_Hz = io::image_log_rate_Hz(s);
    if (options.image_decimation != 0) {
      ic.image = channel<m::Image>(mw, schemas, ns + "/image");
      ic.info = channel<m::CameraInfo>(mw, schemas, ns + "/camera_info");
      if (v.encoding == hal::ImageEncoding::kTemperature32F)
        ic.color = channel<m::Image>(mw, schemas, ns + "/image_color");
    }
    r->images_.push_back(ic);
  }
  return r;
}

Status EpisodeRecorder::write(std::uint16_t ch, double t, const std::vector<std::uint8_t>& data) {
  const std::uint64_t ns = std::uint64_t(std::llround(std::max(0.0, t) * 1e9));
  return writer_.write(ch, seq_[ch]++, ns, ns, data);
}

Status EpisodeRecorder::record(Simulation& sim) {
  const auto t0 = std::chrono::steady_clock::now();
  const hal::CellInputs& in = sim.inputs();
  const double t = sim.time_s();
  CellWorld& world = sim.world();
  const mjData* d = world.world().data();
  Status st;
  for (std::size_t r = 0; r < robots_.size() && r < in.robots.size(); ++r) {
    RobotChannels& c = robots_[r];
    const hal::RobotState& rs = in.robots[r];
    if (rs.joints_valid && rs.stamp_s != c.joints_stamp) {
      c.joints_stamp = rs.stamp_s;
      m::JointState& js = c.js;  // reused: names set once, vectors keep their capacity
      js.header.stamp = stamp(rs.stamp_s);
      if (js.name.empty()) js.name = c.joint_names, js.header.frame_id = c.base_frame;
      js.position.clear(), js.velocity.clear(), js.effort.clear();
      for (int k = 0; k < rs.q.size(); ++k) {
        js.position.push_back(rs.q[k]);
        js.velocity.push_back(rs.dq[k]);
        js.effort.push_back(rs.tau_J[k]);
      }
      // The fingers (m, m/s, N): the simulator's state, no sensor noise (a gripper driver reports its own).
      for (std::size_t k = 0; k < c.finger_qpos.size(); ++k) {
        js.position.push_back(d->qpos[c.finger_qpos[k]]);
        js.velocity.push_back(d->qvel[c.finger_dof[k]]);
        js.effort.push_back(c.finger_actuator[k] >= 0 ? d->actuator_force[c.finger_actuator[k]] : 0.0);
      }
      if (st = write(c.joints, rs.stamp_s, io::serialize(js)); !st) return st;
    }
    const auto wrench = [&](std::uint16_t ch, double s, const Vec6& w, const std::string& frame) {
      m::WrenchStamped ws;
      ws.header = {stamp(s), frame};
      ws.wrench.force = {w[0], w[1], w[2]};
      ws.wrench.torque = {w[3], w[4], w[5]};
      return write(ch, s, io::serialize(ws));
    };
    if (rs.wrench_valid && rs.wrench_stamp_s != c.wrench_stamp) {
      c.wrench_stamp = rs.wrench_stamp_s;
      // O_F_ext acts at the tool frame's origin, world axes: expressed in the tool frame's axes at the current
      // step (the reading's stamp is this step's unless a latency fault delays it).
      const int site = world.robots()[r].binding.tool_site;
      Mat3 R = Mat3::Identity();
      if (site >= 0)
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) R(i, j) = d->site_xmat[9 * site + 3 * i + j];
      if (st = wrench(c.wrench, rs.wrench_stamp_s, wrench_in_frame(R, rs.O_F_ext), c.tool_frame); !st) return st;
    }
    if (rs.ft_valid && rs.ft_stamp_s != c.ft_stamp) {
      c.ft_stamp = rs.ft_stamp_s;
      if (st = wrench(c.ft, rs.ft_stamp_s, rs.S_F_ft, c.ft_frame); !st) return st;
    }
  }
  if (t >= next_tf_) {
    next_tf_ = t + 1.0 / opt_.tf_rate_Hz - 1e-12;
    // Moving frames in their parent's frame: parent_T_child = world_T_parent⁻¹ · world_T_child.
    for (std::size_t k = 0; k < tf_bodies_.size(); ++k) {
      m::TransformStamped& ts = tf_msg_.transforms[k];
      ts.header.stamp = stamp(t);
      const auto [body, parent] = tf_bodies_[k];
      ts.transform =
          transform_of(parent > 0 ? body_pose(d, parent).inverse() * body_pose(d, body) : body_pose(d, body));
    }
    if (st = write(tf_, t, io::serialize(tf_msg_)); !st) return st;
    if (st = write(clock_, t, io::serialize(m::Clock{stamp(t)})); !st) return st;
    const hal::CellOutputs& cell_out = sim.outputs();
    for (std::size_t r = 0; r < robots_.size(); ++r) {
      const RobotBinding& b = world.robots()[r].binding;
      m::PoseStamped ps;
      ps.header = {stamp(t), "world"};
      if (r < cell_out.telemetry.robots.size() && cell_out.telemetry.robots[r].has_ee) {
        // The cell's own end-effector point (e.g. the gripper's TCP), the one its desired pose refers to.
        ps.pose = pose_of(cell_out.telemetry.robots[r].O_T_EE);
        if (st = write(robots_[r].pose, t, io::serialize(ps)); !st) return st;
        continue;
      }
      ps.pose.position = {d->site_xpos[3 * b.tool_site], d->site_xpos[3 * b.tool_site + 1],
                          d->site_xpos[3 * b.tool_site + 2]};
      mjtNum q[4];
      mju_mat2Quat(q, d->site_xmat + 9 * b.tool_site);
      ps.pose.orientation = {q[1], q[2], q[3], q[0]};
      if (st = write(robots_[r].pose, t, io::serialize(ps)); !st) return st;
    }
    const hal::CellOutputs& out = sim.outputs();
    for (std::size_t r = 0; r < robots_.size() && r < out.telemetry.robots.size(); ++r) {
      const hal::RobotTelemetry& tm = out.telemetry.robots[r];
      if (tm.has_target) {
        m::PoseStamped ps;
        ps.header = {stamp(t), "world"};
        ps.pose = pose_of(tm.O_T_EE_d);
        if (st = write(robots_[r].pose_desired, t, io::serialize(ps)); !st) return st;
      }
      m::ControlState cs;
      cs.header = {stamp(t), "world"};
      if (tm.has_impedance) {
        cs.stiffness.assign(tm.K_diag.data(), tm.K_diag.data() + 6);
        cs.damping.assign(tm.D_diag.data(), tm.D_diag.data() + 6);
      }
      cs.separation = tm.separation_m;
      cs.protective_distance = tm.protective_distance_m;
      cs.warning_distance = tm.warning_distance_m;
      cs.speed_scale = tm.speed_scale;
      const double truth = sim.human_robot_distance();
      cs.separation_true = std::isfinite(truth) ? truth : std::numeric_limits<double>::quiet_NaN();
      if (st = write(robots_[r].control, t, io::serialize(cs)); !st) return st;
    }
  }
  if (const hal::GridView& g = sim.outputs().telemetry.grid;
      g.rows > 0 && g.cols > 0 && g.probability && g.version != grid_version_) {
    grid_version_ = g.version;
    m::OccupancyGrid og;
    og.header = {stamp(g.stamp_s >= 0 ? g.stamp_s : t), "world"};
    og.info.map_load_time = og.header.stamp;
    og.info.resolution = float(g.resolution_m);
    og.info.width = std::uint32_t(g.cols);
    og.info.height = std::uint32_t(g.rows);
    og.info.origin = pose_of(g.O_T_grid);
    og.data.resize(std::size_t(g.rows) * std::size_t(g.cols));
    for (std::size_t i = 0; i < og.data.size(); ++i) og.data[i] = grid_value(g.probability[i]);
    if (st = write(grid_, t, io::serialize(og)); !st) return st;
  }
  for (std::size_t i = 0; i < images_.size() && i < in.images.size(); ++i) {
    const hal::ImageView& v = in.images[i];
    ImageChannels& ic = images_[i];
    if (opt_.image_decimation == 0 || !v.valid || v.stamp_s == ic.stamp || !v.data) continue;
    ic.stamp = v.stamp_s;
    // --image-every N (> 0): every N-th frame; otherwise the first frame of each 1 / log_rate interval of time,
    // so that the log keeps log_rate frames per second on average whatever the camera's period.
    const auto slot = std::int64_t(std::floor(v.stamp_s * ic.rate_Hz + 1e-9));
    if (opt_.image_decimation > 0 ? ic.count++ % opt_.image_decimation != 0 : slot == ic.slot) continue;
    ic.slot = slot;
    const std::size_t n = std::size_t(v.width) * std::size_t(v.height);
    m::Image& img = ic.msg;
    img.header = {stamp(v.stamp_s), std::string(v.sensor_id)};
    img.width = std::uint32_t(v.width);
    img.height = std::uint32_t(v.height);
    if (v.encoding == hal::ImageEncoding::kMono8) {
      img.encoding = "mono8";
      img.step = img.width;
      const auto* px = static_cast<const std::uint8_t*>(v.data);
      img.data.assign(px, px + n);
    } else if (v.encoding == hal::ImageEncoding::kDepth32F) {
      img.encoding = "16UC1";  // mm, 0 = invalid
      img.step = img.width * 2;
      img.data.resize(2 * n);
      const auto* px = static_cast<const float*>(v.data);
      for (std::size_t k = 0; k < n; ++k) {
        const std::uint16_t mm = depth_to_mm(px[k]);
        std::memcpy(img.data.data() + 2 * k, &mm, 2);  // little endian (is_bigendian = 0)
      }
    } else {
      img.encoding = "32FC1";  // °C
      img.step = img.width * 4;
      const auto* px = static_cast<const std::uint8_t*>(v.data);
      img.data.assign(px, px + 4 * n);
    }
    if (st = write(ic.image, v.stamp_s, io::serialize(img)); !st) return st;
    if (st = write(ic.info, v.stamp_s, io::serialize(camera_info(v))); !st) return st;
    if (v.encoding == hal::ImageEncoding::kTemperature32F) {
      img.encoding = "rgb8";
      img.step = img.width * 3;
      img.data.resize(3 * n);
      const auto* px = static_cast<const float*>(v.data);
      for (std::size_t k = 0; k < n; ++k) {
        const auto c = thermal_colour(px[k]);
        std::memcpy(img.data.data() + 3 * k, c.data(), 3);
      }
      if (st = write(ic.color, v.stamp_s, io::serialize(img)); !st) return st;
    }
  }
  const auto& panels = sim.outputs().telemetry.panels;
  for (std::size_t i = 0; i < panels.size() && i < panel_version_.size(); ++i) {
    if (panels[i].json.empty() || panels[i].version == panel_version_[i]) continue;
    panel_version_[i] = panels[i].version;
    if (st = write(panels_, t, io::serialize(m::String{std::string(panels[i].json)})); !st) return st;
  }
  const std::string state(sim.task_state());
  if (state != last_state_) {
    m::TaskState ts{stamp(t), state, last_state_};
    last_state_ = state;
    if (st = write(task_, t, io::serialize(ts)); !st) return st;
  }
  const auto& ev = sim.events();
  for (; events_written_ < ev.size(); ++events_written_) {
    const RunEvent& e = ev[events_written_];
    m::SafetyEvent se{stamp(e.time_s), hal::to_string(e.kind), e.source + ": " + e.text};
    if (st = write(events_, e.time_s, io::serialize(se)); !st) return st;
    m::Log lg;
    lg.stamp = se.stamp;
    lg.level = log_level(e.kind);
    lg.name = "cellmate/" + e.source;
    lg.msg = e.text;
    lg.file = "episode_recorder.cpp";  // rcl fills file/function/line with the logging call's; here: the recorder
    lg.function = hal::to_string(e.kind);
    if (st = write(rosout_, e.time_s, io::serialize(lg)); !st) return st;
  }
  wall_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {};
}

Status EpisodeRecorder::close(const std::vector<hal::Cell::Metric>& metrics, double time_s,
                              const std::string& summary_json) {
  for (const hal::Cell::Metric& mt : metrics) {
    m::Metric msg{stamp(time_s), mt.name, mt.value, mt.unit};
    if (Status st = write(metrics_, time_s, io::serialize(msg)); !st) return st;
  }
  if (!summary_json.empty())
    if (Status st = write(summary_, time_s, io::serialize(m::String{summary_json})); !st) return st;
  return writer_.close();
}

}  // namespace cellmate::sim
