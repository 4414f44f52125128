// cellmate/sim/simulation.cpp — see simulation.hpp.
#include "cellmate/sim/simulation.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "cellmate/core/geometry.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/sim/camera.hpp"
#include "cellmate/sim/cell_world.hpp"
#include "cellmate/sim/faults.hpp"
#include "cellmate/sim/human.hpp"
#include "cellmate/sim/pfl_contacts.hpp"
#include "cellmate/sim/raster.hpp"
#include "cellmate/sim/render_worker.hpp"
#include "cellmate/sim/rzeppa_rig.hpp"

namespace cellmate::sim {
namespace {

using io::SensorKind;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const std::string kHumanPrefix = "human_";

double noise_sample(const io::NoiseModel& n, Rng& rng) {
  switch (n.type) {
    case io::NoiseType::kGaussian:
      return n.bias + rng.normal(0.0, n.stddev);
    case io::NoiseType::kUniform:
      return n.bias + rng.uniform(-n.half_width, n.half_width);
    case io::NoiseType::kNone:
      return n.bias;
  }
  return 0.0;
}

Iso3 iso_from_pose(const io::PoseSpec& p) {
  Iso3 T = Iso3::Identity();
  T.linear() = rpy_to_rotation(p.rpy);
  T.translation() = p.xyz;
  return T;
}

Iso3 body_pose(const mjData* d, int body) {
  Iso3 T = Iso3::Identity();
  for (int i = 0; i < 3; ++i) {
    T.translation()[i] = d->xpos[3 * body + i];
    for (int j = 0; j < 3; ++j) T.linear()(i, j) = d->xmat[9 * body + 3 * i + j];
  }
  return T;
}

int steps_for(double rate_Hz, double dt) { return std::max(1, int(std::lround(1.0 / (rate_Hz * dt)))); }

/// Robot-state readings of one sample, kept in a short history for latency faults.
struct Sample {
  double stamp = -1.0;
  Vec6 v6 = Vec6::Zero();
  JointVector q, dq, tau;
};

struct SensorRt {
  io::SensorSpec spec;
  int index = 0;
  int robot = -1;  // robot index, −1 when not attached to one
  int body = -1;   // MuJoCo body a camera rides on (−1: world)
  int period_steps = 1;
  Rng rng{0};
  std::int64_t samples = 0;
  double cost_s = 0.0;
  // robot-state sensors
  std::vector<Sample> history;  // ring
  int head = -1;
  Sample published;
  bool have_published = false;
  // cameras
  std::unique_ptr<CameraRenderer> caster;  // Rasterizer, or RayCaster when the scenario says renderer: ray_cast
  CameraNoise noise;
  DepthImage depth;
  GreyImage grey;
  ThermalImage thermal;
  int image_slot = -1;
  // Cameras with a latency: the frame captured at capture_t is rendered into the back buffers (on the render
  // worker) and swapped in at step deliver_k. The renderers read the geom poses only, so the job gets a snapshot of
  // geom_xpos/geom_xmat in an otherwise empty mjData.
  struct Job final : RenderJob {
    SensorRt* s = nullptr;
    bool with_partner = false;  // this frame renders the partner's channel too (set before submit)
    void run() override;
  };
  int latency_steps = 0;
  bool in_flight = false;
  std::int64_t deliver_k = 0;
  double capture_t = 0.0;
  Iso3 capture_pose = Iso3::Identity();
  Iso3 calibration_error = Iso3::Identity();  // true camera → the pose the cell is told (spec.camera.calibration_*)
  bool capture_blackout = false;
  CameraNoise capture_noise;
  Status render_status;
  DepthImage depth_back;
  GreyImage grey_back;
  ThermalImage thermal_back;
  std::vector<mjtNum> snap_xpos, snap_xmat;
  mjData snap{};
  Job job;
  // One render for two cameras at one mount (an RGB-D sensor's depth and image streams): the depth camera (the
  // host) also renders its partner's channel whenever both capture at the same step (SimulationOptions).
  SensorRt* partner = nullptr;      // on the host
  SensorRt* host = nullptr;         // on the partner
  std::int64_t job_serial = 0;      // host: frames submitted so far
  std::int64_t shared_serial = -1;  // partner: the host's frame that renders its frame in flight (−1: its own)
  std::int64_t shared_frames = 0;   // partner: frames the host rendered for it
};

void SensorRt::Job::run() {
  const auto t0 = std::chrono::steady_clock::now();
  FrameOutputs fo;
  if (s->spec.kind == SensorKind::kDepthCamera) fo.depth = &s->depth_back;
  if (s->spec.kind == SensorKind::kIntensityCamera) fo.grey = &s->grey_back;
  if (s->spec.kind == SensorKind::kThermalCamera) fo.thermal = &s->thermal_back;
  CameraNoise noise = s->capture_noise;
  SensorRt* p = with_partner ? s->partner : nullptr;
  if (p != nullptr) {  // its channel, its noise model and its own noise stream: the images of two renders
    if (p->spec.kind == SensorKind::kIntensityCamera)
      fo.grey = &p->grey_back, fo.grey_rng = &p->rng, noise.grey = p->capture_noise.grey;
    else
      fo.thermal = &p->thermal_back, fo.thermal_rng = &p->rng, noise.thermal = p->capture_noise.thermal;
  }
  s->render_status = s->caster->render(&s->snap, s->capture_pose, fo, &noise, &s->rng);
  if (p != nullptr) p->render_status = s->render_status;
  s->cost_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

namespace {
// MuJoCo reports warnings (instability, contact buffer full) through a global hook that prints to stderr and
// appends to MUJOCO_LOG.TXT; route them into the running simulation's events instead.
thread_local std::vector<RunEvent>* g_events = nullptr;
thread_local double g_time = 0.0;
void record_warning(const char* message) {
  if (g_events)
    g_events->push_back(RunEvent{g_time, hal::EventKind::kInfo, "physics", std::string("MuJoCo: ") + message});
}
}  // namespace

struct Simulation::Impl {
  io::Scenario scenario;
  std::uint64_t seed = 0;
  std::unique_ptr<CellWorld> world;
  std::unique_ptr<HumanBehaviour> human;
  std::vector<robot::RobotModel> models;
  std::vector<hal::CommandMode> modes;
  FaultSchedule faults;
  std::vector<SensorRt> sensors;
  hal::Cell* cell = nullptr;
  hal::CellInputs in;
  hal::CellOutputs out;
  std::vector<hal::RobotCommand> latched;
  std::vector<char> refused_now;  // per robot: the latched command was refused
  int control_period = 1;
  std::int64_t k = 0;  // physics steps done
  std::int64_t total_steps = 0;
  double dt = 1e-3;
  std::vector<RunEvent> events;
  std::string_view task_state = "idle";
  std::int64_t refused = 0;
  double min_distance = std::numeric_limits<double>::infinity();
  double distance_now = std::numeric_limits<double>::infinity();
  HumanRobotContacts contacts;
  bool touching = false;
  Rng tracker_rng{0};
  int tracker_period = 33;
  // For the wrench estimate: robot index whose end-effector subtree a body belongs to, −1 for none.
  std::vector<int> ee_owner;
  std::vector<int> robot_of_body;  // any link of robot r (for the separation metric)
  StepCosts costs;
  std::vector<std::uint8_t> human_geom;  // 1 for the co-worker's geoms (contacts with the robots' non-capsule geoms)
  PflContactSampler pfl;                 // PFL samples of the human–robot contacts (with a co-worker only)
  bool done = false;
  bool new_image = false;      // a camera frame arrived since the cell's last perceive()
  SceneAppearance appearance;  // the world's, plus the co-worker's skin and clothes
  HumanBinding human_binding;
  std::optional<RzeppaRig> rig;  // the scenario's rzeppa_rig, if any
  // Position servos with gravity_compensation: per robot 1/0, and the compensation torques applied at the last
  // step (N·m, per joint), which joint_state adds to qfrc_actuator for tau_J.
  std::vector<char> gravity_comp;
  std::vector<JointVector> gc_torque;
  bool split_step = false;  // mj_step1 + (compensation, rig) + mj_step2 instead of mj_step
  double speed_cap = -1.0;
  std::size_t human_events_seen = 0;

  Vec6 ft_reading(const SensorRt& s) const {
    const CellRobot& cr = world->robots()[std::size_t(s.robot)];
    Vec6 w = Vec6::Zero();
    if (!cr.ft) return w;
    const mjData* dd = world->world().data();
    for (int i = 0; i < 3; ++i)
      w[i] = dd->sensordata[cr.ft->force_adr + i], w[3 + i] = dd->sensordata[cr.ft->torque_adr + i];
    return w;
  }

  mjModel* m() { return world->world().model(); }
  mjData* d() { return world->world().data(); }

  void event(hal::EventKind kind, std::string source, std::string text) {
    events.push_back(RunEvent{k * dt, kind, std::move(source), std::move(text)});
  }

  Status setup(const SimulationOptions& options);
  /// The operator as the rig sees it (hand points, carried ball, guiding).
  RigHands rig_hands() const noexcept {
    RigHands h;
    if (!human || !rig) return h;
    h.valid = true;
    h.hand[0] = human->skeleton()[HumanJoint::kHandL];
    h.hand[1] = human->skeleton()[HumanJoint::kHandR];
    h.carried_ball = human->carrying() ? rig->ball_index(human->carried_id()) : -1;
    h.guiding = human->guiding();
    h.guide_hand = human->guide_hand();
    return h;
  }
  void sample_robot_sensor(SensorRt& s, double t);
  void sample_camera(SensorRt& s, double t);
  /// The host camera h renders its partner's frame too at this step: both capture now and neither drops it.
  bool shared_capture(const SensorRt& h, double t) const;
  /// A capture's pose, time, blackout and noise.
  void begin_capture(SensorRt& s, double t, const SensorFaultEffect& fx);
  void deliver_camera(SensorRt& s);
  void publish_camera(SensorRt& s);
  std::unique_ptr<RenderWorker> render_worker;  // when a camera has a latency (and async_cameras)
  void sample_tracker(double t);
  Vec6 external_wrench(int r) const;
  void apply_commands(double t);
  void separation();
  double robot_distance(const WatchRegion& region) const noexcept;

  // The co-worker's view of the robots (wait_clear): a thin adapter, so HumanBehaviour sees a distance query
  // and nothing of the world or the cell.
  struct Clearance final : RobotClearance {
    const Impl* x = nullptr;
    double robot_distance(const WatchRegion& region) const noexcept override { return x->robot_distance(region); }
  };
  Clearance clearance;
  std::vector<int> robot_geoms;  // geoms of every robot body (links, gripper)
  // grasp_slip: each gripper pad geom, its robot and its friction as built (scaled from these, never compounded).
  struct Pad {
    int geom = -1;
    int robot = -1;
    mjtNum friction[3] = {0, 0, 0};
  };
  std::vector<Pad> pads;
  std::vector<double> pad_scale;  // per robot, the factor now on its pads
  void apply_grip_faults(double t) noexcept;
};

Status Simulation::Impl::setup(const SimulationOptions& options) {
  seed = options.seed.value_or(scenario.seed);
  dt = scenario.timestep_s;
  total_steps = std::int64_t(std::llround(scenario.duration_s / dt));

  CellMjcfExtras extras;
  extras.sleep.enabled = options.sleep;
  if (scenario.human) extras.bodies.push_back(human_mjcf(*scenario.human, kHumanPrefix));
  auto built = CellWorld::build(scenario, extras);
  if (!built) return built.error();
  world = std::make_unique<CellWorld>(std::move(*built));
  const int nrob = int(scenario.robots.size());
  for (int r = 0; r < nrob; ++r) models.push_back(world->robots()[std::size_t(r)].model);
  for (const io::RobotSpec& rs : scenario.robots)
    modes.push_back(rs.control_mode == io::ControlMode::kPosition ? hal::CommandMode::kPosition
                                                                  : hal::CommandMode::kTorque);
  std::vector<std::string> sensor_ids, robot_ids;
  for (const io::SensorSpec& s : scenario.sensors) sensor_ids.push_back(s.id);
  for (const io::RobotSpec& r : scenario.robots) robot_ids.push_back(r.id);
  faults = FaultSchedule(scenario.faults, sensor_ids, robot_ids, scenario.human ? scenario.human->id : "");
  const Rng root(seed);
  appearance = world->appearance();
  if (scenario.human) {
    Rng human_seed = root.fork(1000);
    auto hb = HumanBehaviour::create(*scenario.human, scenario, human_seed.next_u64());
    if (!hb) return make_error(hb.error().code, "human: " + hb.error().message);
    human = std::make_unique<HumanBehaviour>(std::move(*hb));
    // A speed override active from t = 0 must reach the first motion, which bind() may already plan.
    speed_cap = faults.human_speed_cap(0.0);
    human->set_speed_override(speed_cap);
    if (const Status st = human->bind(m(), kHumanPrefix); !st)
      return make_error(st.error().code, "human: " + st.error().message);
    auto hbind = bind_human(m(), kHumanPrefix);
    if (!hbind) return hbind.error();
    human_binding = *hbind;
    human_appearance(m(), human_binding, appearance, static_cast<float>(scenario.human->avatar.glove_albedo));
    tracker_rng = root.fork(1001);
  }

  gravity_comp.assign(std::size_t(nrob), 0);
  gc_torque.assign(std::size_t(nrob), JointVector());
  for (int r = 0; r < nrob; ++r) {
    const io::RobotSpec& rs = scenario.robots[std::size_t(r)];
    gravity_comp[std::size_t(r)] = rs.control_mode == io::ControlMode::kPosition && rs.servo.gravity_compensation;
    gc_torque[std::size_t(r)] = JointVector::Zero(models[std::size_t(r)].dof());
    if (gravity_comp[std::size_t(r)]) split_step = true;
  }
  for (const io::ObjectSpec& o : scenario.objects)
    if (o.kind == io::ObjectKind::kRzeppaRig) {
      auto r = RzeppaRig::create(*world, o);
      if (!r) return r.error();
      rig.emplace(std::move(*r));
      split_step = true;
    }

  // Ownership of bodies: the end-effector subtree (last link and below) and any link of each robot.
  ee_owner.assign(std::size_t(m()->nbody), -1);
  robot_of_body.assign(std::size_t(m()->nbody), -1);
  for (int r = 0; r < nrob; ++r) {
    const RobotBinding& b = world->robots()[std::size_t(r)].binding;
    const int last = b.body_id.back();
    for (int body = 1; body < m()->nbody; ++body) {
      for (int a = body; a > 0; a = m()->body_parentid[a]) {
        if (a == last) ee_owner[std::size_t(body)] = r;
        if (std::find(b.body_id.begin(), b.body_id.end(), a) != b.body_id.end()) robot_of_body[std::size_t(body)] = r;
      }
    }
  }
  for (int g = 0; g < m()->ngeom; ++g)
    if (robot_of_body[std::size_t(m()->geom_bodyid[g])] >= 0) robot_geoms.push_back(g);
  human_geom.assign(std::size_t(m()->ngeom), 0);
  if (human)
    for (int hg : human_binding.geom)
      if (hg >= 0 && hg < m()->ngeom) human_geom[std::size_t(hg)] = 1;
  if (human) pfl.setup(m(), human_binding, robot_of_body);
  clearance.x = this;
  if (human) human->set_robot_clearance(&clearance);
  pad_scale.assign(std::size_t(nrob), 1.0);
  for (int r = 0; r < nrob; ++r) {
    const CellRobot& cr = world->robots()[std::size_t(r)];
    if (!cr.has_gripper) continue;
    for (const char* side : {"pad_left", "pad_right"}) {
      Pad pad;
      pad.geom = mj_name2id(m(), mjOBJ_GEOM, (cr.prefix + side).c_str());
      if (pad.geom < 0) return make_error(ErrorCode::kInternal, "robot " + cr.id + ": no geom " + cr.prefix + side);
      pad.robot = r;
      for (int i = 0; i < 3; ++i) pad.friction[i] = m()->geom_friction[3 * pad.geom + i];
      pads.push_back(pad);
    }
  }

  in.robots.resize(std::size_t(nrob));
  for (int r = 0; r < nrob; ++r) {
    hal::RobotState& st = in.robots[std::size_t(r)];
    const int n = models[std::size_t(r)].dof();
    st.q = st.dq = st.tau_J = JointVector::Zero(n);
  }
  control_period = nrob > 0 ? steps_for(scenario.robots[0].control_rate_Hz, dt) : steps_for(100.0, dt);
  tracker_period = steps_for(30.0, dt);

  sensors.resize(scenario.sensors.size());
  for (std::size_t i = 0; i < scenario.sensors.size(); ++i) {
    SensorRt& s = sensors[i];
    s.spec = scenario.sensors[i];
    s.index = int(i);
    s.period_steps = steps_for(s.spec.rate_Hz, dt);
    for (const io::SensorSpec& o : scenario.sensors)  // the other stream of an RGB-D sensor: its every n-th frame
      if (!s.spec.camera.synced_with.empty() && o.id == s.spec.camera.synced_with)
        s.period_steps = steps_for(o.rate_Hz, dt) * std::max(1, int(std::lround(o.rate_Hz / s.spec.rate_Hz)));
    s.rng = root.fork(100 + i);
    if (s.spec.camera.calibration_error_m > 0 || s.spec.camera.calibration_error_rad > 0) {
      // One draw per mount: the stream is keyed by the link and pose, so a depth and a grey camera at one pose
      // (one RGB-D sensor) are told the same wrong pose.
      std::uint64_t key = 1469598103934665603ull;  // FNV-1a over robot/link: the same on every platform
      for (const char ch : s.spec.robot + "/" + s.spec.link) key = (key ^ std::uint8_t(ch)) * 1099511628211ull;
      for (int a = 0; a < 3; ++a)
        key = key * 1000003u ^ std::uint64_t(std::llround(s.spec.pose.xyz[a] * 1e6)) * 31u ^
              std::uint64_t(std::llround(s.spec.pose.rpy[a] * 1e6));
      Rng cal = root.fork(0xCA1B0000u ^ key);
      const double sm = s.spec.camera.calibration_error_m, sr = s.spec.camera.calibration_error_rad;
      const Vec3 dt(cal.normal(0, sm), cal.normal(0, sm), cal.normal(0, sm));
      const Vec3 dr(cal.normal(0, sr), cal.normal(0, sr), cal.normal(0, sr));
      s.calibration_error.linear() =
          dr.norm() > 0 ? Mat3(Eigen::AngleAxisd(dr.norm(), dr.normalized())) : Mat3::Identity();
      s.calibration_error.translation() = dt;
    }
    for (int r = 0; r < nrob; ++r)
      if (scenario.robots[std::size_t(r)].id == s.spec.robot) s.robot = r;
    const bool camera = s.spec.kind == SensorKind::kDepthCamera || s.spec.kind == SensorKind::kIntensityCamera ||
                        s.spec.kind == SensorKind::kThermalCamera;
    if (!camera) {
      const int n = models[std::size_t(s.robot)].dof();
      Sample blank;
      blank.q = blank.dq = blank.tau = JointVector::Zero(n);
      s.history.assign(512, blank);  // 0.5 s of latency at 1 kHz
      s.published = blank;
      continue;
    }
    if (s.robot >= 0) {
      const RobotBinding& b = world->robots()[std::size_t(s.robot)].binding;
      const robot::RobotModel& model = models[std::size_t(s.robot)];
      s.body = b.body_id.back();
      for (std::size_t l = 0; l < model.links().size(); ++l)
        if (model.links()[l].name == s.spec.link) s.body = b.body_id[l];
    }
    auto k = intrinsics_from_spec(s.spec.camera);
    if (!k) return make_error(k.error().code, "sensor " + s.spec.id + ": " + k.error().message);
    RenderOptions ro;
    ro.exclude_body = s.body;
    auto made = make_camera(m(), &appearance, *k, ro, s.spec.camera.renderer);
    if (!made) return make_error(made.error().code, "sensor " + s.spec.id + ": " + made.error().message);
    s.caster = std::move(*made);
    if (s.spec.kind == SensorKind::kDepthCamera) s.noise.depth = s.spec.noise;
    if (s.spec.kind == SensorKind::kIntensityCamera) s.noise.grey = s.spec.noise;
    if (s.spec.kind == SensorKind::kThermalCamera) s.noise.thermal = s.spec.noise;
    s.noise.invalid_pixel_fraction = s.spec.camera.invalid_pixel_fraction;
    s.image_slot = int(in.images.size());
    hal::ImageView v;
    v.sensor_id = scenario.sensors[i].id;  // the scenario copy outlives the inputs
    v.encoding = s.spec.kind == SensorKind::kDepthCamera       ? hal::ImageEncoding::kDepth32F
                 : s.spec.kind == SensorKind::kIntensityCamera ? hal::ImageEncoding::kMono8
                                                               : hal::ImageEncoding::kTemperature32F;
    v.width = k->width, v.height = k->height, v.fx = k->fx, v.fy = k->fy, v.cx = k->cx, v.cy = k->cy;
    in.images.push_back(v);
    s.latency_steps = std::min(s.period_steps, int(std::lround(s.spec.camera.latency_s / dt)));
    s.snap_xpos.assign(std::size_t(3 * m()->ngeom), 0.0);
    s.snap_xmat.assign(std::size_t(9 * m()->ngeom), 0.0);
  }
  std::size_t delayed = 0;
  for (SensorRt& s : sensors) {  // the vector is final: the jobs may point into it
    s.job.s = &s;
    s.snap.geom_xpos = s.snap_xpos.data();
    s.snap.geom_xmat = s.snap_xmat.data();
    delayed += s.caster && s.latency_steps > 0;
  }
  if (delayed > 0) render_worker = std::make_unique<RenderWorker>(delayed, !options.async_cameras);
  // Partners: an image or thermal camera on the same link, pose, intrinsics and renderer as a depth camera, both
  // rendered on the second thread, its period a multiple of the depth camera's and its latency no shorter (so the
  // host's frame is delivered first and its next one cannot be the shared one).
  for (SensorRt& b : sensors) {
    if (!options.share_camera_renders || !b.caster || b.latency_steps == 0) continue;
    if (b.spec.kind != SensorKind::kIntensityCamera && b.spec.kind != SensorKind::kThermalCamera) continue;
    for (SensorRt& a : sensors) {
      if (!a.caster || a.latency_steps == 0 || a.spec.kind != SensorKind::kDepthCamera || a.partner) continue;
      const CameraIntrinsics& ka = a.caster->intrinsics();
      const CameraIntrinsics& kb = b.caster->intrinsics();
      const bool same = a.body == b.body && a.spec.pose.xyz == b.spec.pose.xyz && a.spec.pose.rpy == b.spec.pose.rpy &&
                        ka.width == kb.width && ka.height == kb.height && ka.fx == kb.fx && ka.fy == kb.fy &&
                        ka.cx == kb.cx && ka.cy == kb.cy && a.spec.camera.renderer == b.spec.camera.renderer &&
                        b.period_steps % a.period_steps == 0 && a.latency_steps <= b.latency_steps;
      if (!same) continue;
      a.partner = &b, b.host = &a;
      break;
    }
  }

  out.commands.resize(std::size_t(nrob));
  out.telemetry.robots.resize(std::size_t(nrob));
  latched.resize(std::size_t(nrob));
  refused_now.assign(std::size_t(nrob), 0);
  for (int r = 0; r < nrob; ++r) {
    hal::RobotCommand& c = latched[std::size_t(r)];
    c.mode = modes[std::size_t(r)];
    const int n = models[std::size_t(r)].dof();
    c.tau = JointVector::Zero(n);
    c.q_d = JointVector::Zero(n);
    for (int j = 0; j < n; ++j) c.q_d[j] = d()->qpos[world->robots()[std::size_t(r)].binding.qpos_adr[std::size_t(j)]];
    out.commands[std::size_t(r)] = c;
  }
  mj_forward(m(), d());
  return {};
}

Vec6 Simulation::Impl::external_wrench(int r) const {
  const mjModel* mm = world->world().model();
  const mjData* dd = world->world().data();
  const RobotBinding& b = world->robots()[std::size_t(r)].binding;
  Vec3 p_ee(dd->site_xpos[3 * b.tool_site], dd->site_xpos[3 * b.tool_site + 1], dd->site_xpos[3 * b.tool_site + 2]);
  Vec3 f = Vec3::Zero(), tau = Vec3::Zero();
  for (int i = 0; i < dd->ncon; ++i) {
    const mjContact& c = dd->contact[i];
    if (c.exclude) continue;
    const int b1 = mm->geom_bodyid[c.geom1], b2 = mm->geom_bodyid[c.geom2];
    const bool in1 = ee_owner[std::size_t(b1)] == r, in2 = ee_owner[std::size_t(b2)] == r;
    if (in1 == in2) continue;  // internal to the end effector, or not touching it
    mjtNum local[6];
    mj_contactForce(mm, dd, i, local);
    // The contact frame's rows are its axes in world; its force acts on geom2 (equal and opposite on geom1).
    Vec3 fw = Vec3::Zero(), tw = Vec3::Zero();
    for (int a = 0; a < 3; ++a)
      for (int j = 0; j < 3; ++j) {
        fw[j] += c.frame[3 * a + j] * local[a];
        tw[j] += c.frame[3 * a + j] * local[3 + a];
      }
    if (in1) fw = -fw, tw = -tw;
    const Vec3 pc(c.pos[0], c.pos[1], c.pos[2]);
    f += fw;
    tau += tw + (pc - p_ee).cross(fw);
  }
  Vec6 w;
  w << f, tau;
  return w;
}

void Simulation::Impl::sample_robot_sensor(SensorRt& s, double t) {
  const SensorFaultEffect fx = faults.sensor_effect(s.index, t);
  const RobotBinding& b = world->robots()[std::size_t(s.robot)].binding;
  hal::RobotState& st = in.robots[std::size_t(s.robot)];
  // Sample the truth into the history ring.
  s.head = (s.head + 1) % int(s.history.size());
  Sample& smp = s.history[std::size_t(s.head)];
  smp.stamp = t;
  const double extra = fx.extra_noise;
  const auto noisy = [&](double v) {
    double x = v + noise_sample(s.spec.noise, s.rng);
    if (extra > 0) x += s.rng.normal(0.0, extra);
    return x;
  };
  if (s.spec.kind == SensorKind::kJointState) {
    for (int j = 0; j < b.dof; ++j) {
      smp.q[j] = noisy(d()->qpos[b.qpos_adr[std::size_t(j)]]);
      smp.dq[j] = noisy(d()->qvel[b.dof_adr[std::size_t(j)]]);
      // The drive's whole torque: the servo's plus the gravity compensation it added (position mode with it).
      smp.tau[j] = noisy(d()->qfrc_actuator[b.dof_adr[std::size_t(j)]] + gc_torque[std::size_t(s.robot)][j]);
    }
    if (fx.nan)
      for (int j = 0; j < b.dof; ++j)
        if (fx.nan_channel < 0 || fx.nan_channel == j) smp.q[j] = kNaN;
  } else {
    Vec6 w = s.spec.kind == SensorKind::kWrench ? external_wrench(s.robot) : ft_reading(s);
    for (int c = 0; c < 6; ++c) w[c] = noisy(w[c]) + s.spec.wrench_bias[c];
    if (fx.spike != 0) w[fx.spike_channel >= 0 ? fx.spike_channel % 6 : 2] += fx.spike;
    if (fx.nan)
      for (int c = 0; c < 6; ++c)
        if (fx.nan_channel < 0 || fx.nan_channel == c) w[c] = kNaN;
    smp.v6 = w;
  }
  ++s.samples;
  // Publish: a stale or dropped-out sensor publishes nothing new; latency publishes an older sample.
  if (fx.dropout) {
    if (s.spec.kind == SensorKind::kJointState) st.joints_valid = false;
    if (s.spec.kind == SensorKind::kWrench) st.wrench_valid = false;
    if (s.spec.kind == SensorKind::kFtSensor) st.ft_valid = false;
    return;
  }
  if (fx.stale) return;
  const Sample* pub = &smp;
  if (fx.latency_s > 0) {
    pub = nullptr;
    for (int back = 0; back < int(s.history.size()); ++back) {
      const Sample& h = s.history[std::size_t((s.head - back + int(s.history.size())) % int(s.history.size()))];
      if (h.stamp < 0) break;
      if (h.stamp <= t - fx.latency_s + 1e-12) {
        pub = &h;
        break;
      }
    }
    if (!pub) return;
  }
  if (s.spec.kind == SensorKind::kJointState) {
    st.q = pub->q, st.dq = pub->dq, st.tau_J = pub->tau;
    st.stamp_s = pub->stamp;
    st.joints_valid = true;
    // The finger opening comes with the joint state (as libfranka's GripperState would, at its own rate):
    // the current value, not delayed.
    st.gripper_width_m = world->robots()[std::size_t(s.robot)].has_gripper ? world->gripper_width(s.robot) : 0.0;
  } else if (s.spec.kind == SensorKind::kWrench) {
    st.O_F_ext = pub->v6;
    st.wrench_stamp_s = pub->stamp;
    st.wrench_valid = true;
  } else {
    st.S_F_ft = pub->v6;
    st.ft_stamp_s = pub->stamp;
    st.ft_valid = true;
  }
}

bool Simulation::Impl::shared_capture(const SensorRt& h, double t) const {
  if (h.partner == nullptr || k % h.period_steps != 0 || k % h.partner->period_steps != 0) return false;
  for (const SensorRt* s : {&h, static_cast<const SensorRt*>(h.partner)}) {
    const SensorFaultEffect fx = faults.sensor_effect(s->index, t);
    if (fx.frame_drop || fx.dropout || fx.stale) return false;
  }
  return true;
}

void Simulation::Impl::begin_capture(SensorRt& s, double t, const SensorFaultEffect& fx) {
  const Iso3 world_T_parent = s.body >= 0 ? body_pose(d(), s.body) : Iso3::Identity();
  s.capture_pose = world_T_parent * iso_from_pose(s.spec.pose);
  s.capture_t = t;
  s.capture_blackout = fx.blackout;
  s.capture_noise = s.noise;
  if (fx.extra_noise > 0) {
    io::NoiseModel& n = s.spec.kind == SensorKind::kDepthCamera       ? s.capture_noise.depth
                        : s.spec.kind == SensorKind::kIntensityCamera ? s.capture_noise.grey
                                                                      : s.capture_noise.thermal;
    n.type = io::NoiseType::kGaussian;
    n.stddev = std::hypot(n.stddev, fx.extra_noise);
  }
}

void Simulation::Impl::sample_camera(SensorRt& s, double t) {
  const SensorFaultEffect fx = faults.sensor_effect(s.index, t);
  if (fx.frame_drop || fx.dropout || fx.stale) return;  // the previous frame stays, with its stamp
  if (s.in_flight) deliver_camera(s);  // guard: step() already delivered it (latency <= period), one job per camera
  const bool shared = shared_capture(s, t);
  if (shared && s.partner->in_flight) deliver_camera(*s.partner);
  const auto t0 = std::chrono::steady_clock::now();
  begin_capture(s, t, fx);
  mj_kinematics(m(), d());  // geom poses at t (mj_step left them at the previous step's state)
  if (shared) {             // the partner's capture too, before the job that renders it is submitted
    SensorRt& p = *s.partner;
    begin_capture(p, t, faults.sensor_effect(p.index, t));
    p.in_flight = true;
    p.deliver_k = k + p.latency_steps;
    p.shared_serial = s.job_serial + 1;
    ++p.shared_frames;
  }
  if (s.latency_steps == 0) {  // rendered now, from the live data, straight into the frame the cell reads
    FrameOutputs fo;
    if (s.spec.kind == SensorKind::kDepthCamera) fo.depth = &s.depth;
    if (s.spec.kind == SensorKind::kIntensityCamera) fo.grey = &s.grey;
    if (s.spec.kind == SensorKind::kThermalCamera) fo.thermal = &s.thermal;
    s.render_status = s.caster->render(d(), s.capture_pose, fo, &s.capture_noise, &s.rng);
    s.cost_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    publish_camera(s);
    return;
  }
  std::copy_n(d()->geom_xpos, s.snap_xpos.size(), s.snap_xpos.begin());
  std::copy_n(d()->geom_xmat, s.snap_xmat.size(), s.snap_xmat.begin());
  s.in_flight = true;
  s.deliver_k = k + s.latency_steps;
  s.cost_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.job.with_partner = shared;
  ++s.job_serial;
  if (!render_worker->submit(s.job)) s.job.run();  // cannot happen (one job per camera, capacity = cameras)
}

void Simulation::Impl::deliver_camera(SensorRt& s) {
  const auto t0 = std::chrono::steady_clock::now();
  if (s.shared_serial >= 0) {  // rendered by the host: its job, unless a later one has replaced it (then ours ran)
    if (s.host->job_serial == s.shared_serial) render_worker->wait(s.host->job);
    s.shared_serial = -1;
  } else {
    render_worker->wait(s.job);
  }
  costs.camera_wait_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.in_flight = false;
  std::swap(s.depth, s.depth_back);  // the images' vectors swap their storage: no copy, no allocation
  std::swap(s.grey, s.grey_back);
  std::swap(s.thermal, s.thermal_back);
  publish_camera(s);
}

void Simulation::Impl::publish_camera(SensorRt& s) {
  hal::ImageView& v = in.images[std::size_t(s.image_slot)];
  v.valid = s.render_status.ok();
  if (s.capture_blackout) {
    std::fill(s.depth.pixels.begin(), s.depth.pixels.end(), 0.0f);
    std::fill(s.grey.pixels.begin(), s.grey.pixels.end(), std::uint8_t(0));
    std::fill(s.thermal.pixels.begin(), s.thermal.pixels.end(), appearance.ambient_temperature_C);
  }
  v.stamp_s = s.capture_t;
  new_image = true;
  v.O_T_C = s.capture_pose * s.calibration_error;
  v.data = s.spec.kind == SensorKind::kDepthCamera       ? static_cast<const void*>(s.depth.pixels.data())
           : s.spec.kind == SensorKind::kIntensityCamera ? static_cast<const void*>(s.grey.pixels.data())
                                                         : static_cast<const void*>(s.thermal.pixels.data());
  ++s.samples;
}

void Simulation::Impl::sample_tracker(double t) {
  if (!human) return;
  const Skeleton& sk = human->skeleton();
  hal::TrackedHuman& h = in.human;
  using J = HumanJoint;
  const auto n = [&](const Vec3& p) {
    return Vec3(p.x() + tracker_rng.normal(0, 0.01), p.y() + tracker_rng.normal(0, 0.01),
                p.z() + tracker_rng.normal(0, 0.01));
  };
  h.stamp_s = t;
  h.valid = true;
  h.head = n(sk[J::kHead]);
  h.pelvis = n(sk[J::kPelvis]);
  h.shoulder[0] = n(sk[J::kShoulderL]), h.shoulder[1] = n(sk[J::kShoulderR]);
  h.elbow[0] = n(sk[J::kElbowL]), h.elbow[1] = n(sk[J::kElbowR]);
  h.wrist[0] = n(sk[J::kWristL]), h.wrist[1] = n(sk[J::kWristR]);
}

void Simulation::Impl::apply_commands(double t) {
  for (std::size_t r = 0; r < latched.size(); ++r) {
    const hal::RobotCommand& c = latched[r];
    const RobotBinding& b = world->robots()[r].binding;
    const JointVector& v = c.mode == hal::CommandMode::kTorque ? c.tau : c.q_d;
    const bool ok = v.size() == b.dof && v.allFinite() && c.mode == modes[r];
    if (!ok) {
      if (!refused_now[r])
        event(hal::EventKind::kSafety, "runner",
              "robot " + scenario.robots[r].id + ": command refused (" +
                  (v.size() != b.dof    ? "wrong size"
                   : c.mode != modes[r] ? "wrong mode"
                                        : "non-finite") +
                  "); joints braked");
      refused_now[r] = 1;
      ++refused;
    } else {
      refused_now[r] = 0;
    }
    for (int j = 0; j < b.dof; ++j) {
      const int act = b.actuator_id[std::size_t(j)];
      if (act < 0) continue;
      const int dof = b.dof_adr[std::size_t(j)];
      if (!ok) {
        // Reflex: hold where it is. Torque mode: the true bias forces plus strong damping (the driver's brake).
        if (modes[r] == hal::CommandMode::kTorque)
          d()->ctrl[act] = d()->qfrc_bias[dof] - 50.0 * d()->qvel[dof];
        else
          d()->ctrl[act] = d()->qpos[b.qpos_adr[std::size_t(j)]];
        continue;
      }
      d()->ctrl[act] = v[j] + (modes[r] == hal::CommandMode::kTorque ? faults.torque_bias(int(r), j, t) : 0.0);
    }
    if (c.gripper_width_m >= 0 && std::isfinite(c.gripper_width_m) && world->robots()[r].has_gripper)
      world->set_gripper(int(r), c.gripper_width_m);
  }
}

void Simulation::Impl::apply_grip_faults(double t) noexcept {
  // MuJoCo reads geom_friction at every collision, and the pads' priority makes theirs the contact's friction.
  for (std::size_t r = 0; r < pad_scale.size(); ++r) {
    const double scale = faults.grip_friction_scale(int(r), t);
    if (scale == pad_scale[r]) continue;
    pad_scale[r] = scale;
    for (const Pad& p : pads)
      if (p.robot == int(r))
        for (int i = 0; i < 3; ++i) m()->geom_friction[3 * p.geom + i] = scale * p.friction[i];
  }
}

void Simulation::Impl::separation() {
  if (!human) return;
  distance_now = std::numeric_limits<double>::infinity();
  // Capsule–capsule distance between the avatar's segments and the robots' link capsules, from MuJoCo's geoms.
  const mjModel* mm = m();
  const mjData* dd = d();
  for (int hg : human_binding.geom) {
    if (hg < 0) continue;
    if (mm->geom_type[hg] != mjGEOM_CAPSULE && mm->geom_type[hg] != mjGEOM_SPHERE) continue;
    const auto seg = [&](int g, Vec3& a, Vec3& b, double& rad) {
      const Vec3 c(dd->geom_xpos[3 * g], dd->geom_xpos[3 * g + 1], dd->geom_xpos[3 * g + 2]);
      const Vec3 z(dd->geom_xmat[9 * g + 2], dd->geom_xmat[9 * g + 5], dd->geom_xmat[9 * g + 8]);
      const double half = mm->geom_type[g] == mjGEOM_CAPSULE ? mm->geom_size[3 * g + 1] : 0.0;
      a = c - half * z, b = c + half * z, rad = mm->geom_size[3 * g];
    };
    Vec3 h0, h1;
    double hr;
    seg(hg, h0, h1, hr);
    for (int g = 0; g < mm->ngeom; ++g) {
      if (robot_of_body[std::size_t(mm->geom_bodyid[g])] < 0) continue;
      if (mm->geom_type[g] != mjGEOM_CAPSULE && mm->geom_type[g] != mjGEOM_SPHERE) continue;
      Vec3 r0, r1;
      double rr;
      seg(g, r0, r1, rr);
      distance_now = std::min(distance_now, capsule_distance(h0, h1, hr, r0, r1, rr));
    }
  }
  // The capsules above are the arm's links; the gripper's boxes (hand, fingers, pads) are not capsules. A touch of
  // those is taken from MuJoCo's contacts of this step (penetration < 0 between a co-worker geom and a robot geom):
  // the co-worker's kinematic hand twisted a stopped gripper by ~40° uncounted before (box_filling_snatched).
  double gripper_overlap = 0.0;
  for (int i = 0; i < dd->ncon; ++i) {
    const mjContact& c = dd->contact[i];
    if (c.exclude || c.dist >= 0.0) continue;
    const int g1 = c.geom1, g2 = c.geom2;
    if (g1 < 0 || g2 < 0) continue;
    const bool h1 = human_geom[std::size_t(g1)] != 0, h2 = human_geom[std::size_t(g2)] != 0;
    const int other = h1 ? g2 : h2 ? g1 : -1;
    if (other < 0 || h1 == h2) continue;
    if (robot_of_body[std::size_t(mm->geom_bodyid[other])] < 0) continue;
    gripper_overlap = std::max(gripper_overlap, -c.dist);
  }
  const bool by_gripper = gripper_overlap > 0.0 && -gripper_overlap < distance_now;
  if (by_gripper) distance_now = -gripper_overlap;
  min_distance = std::min(min_distance, distance_now);
  const bool now = distance_now < 0.0;  // checked every 10 steps (see step())
  if (now && !touching) {
    ++contacts.episodes;
    if (contacts.episodes <= 50) {  // ground truth for the log; a bounded number (a pinned arm would flood it)
      char text[96];
      std::snprintf(text, sizeof text, "co-worker touches a robot (%s, overlap %.1f mm)",
                    by_gripper ? "gripper" : "link capsules", -distance_now * 1e3);
      event(hal::EventKind::kSafety, "runner", text);
    }
  }
  if (now) contacts.time_s += 10 * dt;
  touching = now;
  pfl.sample(mm, dd, k * dt);  // the PFL check of this check's contacts (pfl_contacts.hpp)
}

double Simulation::Impl::robot_distance(const WatchRegion& region) const noexcept {
  const mjModel* mm = world->world().model();
  const mjData* dd = world->world().data();
  double best = std::numeric_limits<double>::infinity();
  for (int g : robot_geoms) {
    const Vec3 c(dd->geom_xpos[3 * g], dd->geom_xpos[3 * g + 1], dd->geom_xpos[3 * g + 2]);
    const mjtNum* xm = dd->geom_xmat + 9 * g;  // row-major: column k is (xm[k], xm[3 + k], xm[6 + k])
    const mjtNum* sz = mm->geom_size + 3 * g;
    Vec3 a = c, b = c;
    double r = mm->geom_rbound[g];
    if (mm->geom_type[g] == mjGEOM_CAPSULE) {
      const Vec3 z(xm[2], xm[5], xm[8]);
      a = c - sz[1] * z, b = c + sz[1] * z, r = sz[0];
    } else if (mm->geom_type[g] == mjGEOM_SPHERE) {
      r = sz[0];
    } else if (mm->geom_type[g] == mjGEOM_BOX) {
      int k = 0;
      for (int i = 1; i < 3; ++i)
        if (sz[i] > sz[k]) k = i;
      const Vec3 axis(xm[k], xm[3 + k], xm[6 + k]);
      const double o1 = sz[(k + 1) % 3], o2 = sz[(k + 2) % 3];
      r = std::sqrt(o1 * o1 + o2 * o2);
      // Contains the box: every point of it is within √(o1² + o2²) of the axis segment of half length sz[k].
      a = c - sz[k] * axis, b = c + sz[k] * axis;
    }
    best = std::min(best, region.capsule_distance(a, b, r));
  }
  return best;
}

Simulation::Simulation() : impl_(std::make_unique<Impl>()) {}
Simulation::~Simulation() = default;

Result<std::unique_ptr<Simulation>> Simulation::create(const io::Scenario& scenario, const SimulationOptions& options) {
  std::unique_ptr<Simulation> sim(new Simulation());
  sim->impl_->scenario = scenario;
  const Status st = sim->impl_->setup(options);
  if (!st) return st.error();
  return sim;
}

const std::vector<robot::RobotModel>& Simulation::robot_models() const noexcept { return impl_->models; }
std::vector<hal::CommandMode> Simulation::command_modes() const { return impl_->modes; }

void Simulation::attach(hal::Cell* cell) {
  Impl& x = *impl_;
  x.cell = cell;
  // Inputs at t = 0 so that start() sees sizes and the initial state.
  for (SensorRt& s : x.sensors)
    if (!s.caster) x.sample_robot_sensor(s, 0.0);
  x.sample_tracker(0.0);
  if (cell) {
    cell->start(x.in, x.out);
    x.latched = x.out.commands;
  }
}

bool Simulation::step() {
  Impl& x = *impl_;
  if (x.done || x.k >= x.total_steps) return false;
  const double t = double(x.k) * x.dt;
  using Clock = std::chrono::steady_clock;
  const auto since = [](Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); };
  if (x.human) {
    const auto t0 = Clock::now();
    const double cap = x.faults.human_speed_cap(t);
    if (cap != x.speed_cap) x.human->set_speed_override(cap), x.speed_cap = cap;
    x.human->update(t, x.m(), x.d());
    const auto hev = x.human->events();
    for (; x.human_events_seen < hev.size(); ++x.human_events_seen)
      x.events.push_back(
          RunEvent{hev[x.human_events_seen].t, hal::EventKind::kInfo, "human", hev[x.human_events_seen].what});
    x.costs.human_s += since(t0);
  }
  x.world->pre_step();
  for (SensorRt& s : x.sensors)  // frames whose latency is over, before this step's captures and control
    if (s.in_flight && x.k >= s.deliver_k) x.deliver_camera(s);
  for (SensorRt& s : x.sensors) {
    if (x.k % s.period_steps != 0) continue;
    if (s.host != nullptr && x.shared_capture(*s.host, t)) continue;  // its host renders this frame
    if (s.caster)
      x.sample_camera(s, t);
    else
      x.sample_robot_sensor(s, t);
  }
  if (x.k % x.tracker_period == 0) x.sample_tracker(t);
  if (x.k % x.control_period == 0) {
    x.in.time_s = t;
    x.in.period_s = x.control_period * x.dt;
    if (x.cell) {
      x.out.event_count = 0;
      if (x.new_image) {  // perception first, outside step()'s real-time rules (hal::Cell::perceive)
        x.new_image = false;
        const auto t0 = Clock::now();
        x.cell->perceive(x.in, x.out);
        x.costs.perceive_s += since(t0);
      }
      const auto t0 = Clock::now();
      x.cell->step(x.in, x.out);
      x.costs.cell_step_s += since(t0);
      for (std::size_t r = 0; r < x.latched.size(); ++r) {
        hal::RobotCommand& dst = x.latched[r];
        const hal::RobotCommand& src = x.out.commands[r];
        dst.mode = src.mode;
        dst.tau = src.tau;  // fixed-capacity vectors: no allocation
        dst.q_d = src.q_d;
        dst.gripper_width_m = src.gripper_width_m;
      }
      x.task_state = x.out.task_state;
      for (int i = 0; i < x.out.event_count; ++i)
        x.event(x.out.events[std::size_t(i)].kind, "cell", x.out.events[std::size_t(i)].text.data());
      if (x.cell->done()) x.done = true;
    } else {
      // No cell: hold with the true gravity compensation (torque) or the current posture (position).
      for (std::size_t r = 0; r < x.latched.size(); ++r) {
        const RobotBinding& b = x.world->robots()[r].binding;
        for (int j = 0; j < b.dof; ++j) {
          x.latched[r].tau[j] = x.d()->qfrc_bias[b.dof_adr[std::size_t(j)]];
        }
      }
    }
  }
  x.apply_commands(t);
  x.apply_grip_faults(t);
  if (x.human && x.k % 10 == 0) {
    const auto t0 = Clock::now();
    x.separation();
    x.costs.separation_s += since(t0);
  }
  g_events = &x.events;
  g_time = t;
  mju_user_warning = record_warning;
  const auto t_physics = Clock::now();
  if (x.split_step) {
    // Positions and velocities of this step first, so that the compensation and the rig see the exact state.
    mj_step1(x.m(), x.d());
    for (std::size_t r = 0; r < x.gravity_comp.size(); ++r) {
      if (!x.gravity_comp[r]) continue;
      const RobotBinding& b = x.world->robots()[r].binding;
      for (int j = 0; j < b.dof; ++j) {
        const int dof = b.dof_adr[std::size_t(j)];
        x.gc_torque[r][j] = x.d()->qfrc_bias[dof];
        x.d()->qfrc_applied[dof] = x.d()->qfrc_bias[dof];
      }
    }
    if (x.rig) {
      x.rig->pre_step(x.m(), x.d(), t, x.rig_hands());
      for (int i = 0; i < x.rig->event_count(); ++i)
        x.events.push_back(RunEvent{x.rig->event(i).t_s, hal::EventKind::kInfo, "rig", x.rig->event(i).text.data()});
      x.rig->clear_events();
    }
    mj_step2(x.m(), x.d());
  } else {
    mj_step(x.m(), x.d());
  }
  x.costs.physics_s += since(t_physics);
  g_events = nullptr;
  ++x.k;
  if (x.d()->warning[mjWARN_BADQACC].number > 0 && !x.done) {
    x.event(hal::EventKind::kInfo, "runner", "physics became unstable (bad qacc); run stopped");
    x.done = true;
  }
  return !x.done && x.k < x.total_steps;
}

void Simulation::run(std::int64_t max_steps) {
  for (std::int64_t i = 0; max_steps < 0 || i < max_steps; ++i)
    if (!step()) break;
}

double Simulation::time_s() const noexcept { return double(impl_->k) * impl_->dt; }
double Simulation::duration_s() const noexcept { return impl_->scenario.duration_s; }
double Simulation::timestep_s() const noexcept { return impl_->dt; }
std::uint64_t Simulation::seed() const noexcept { return impl_->seed; }
std::string_view Simulation::task_state() const noexcept { return impl_->task_state; }
const hal::CellInputs& Simulation::inputs() const noexcept { return impl_->in; }
const std::vector<RunEvent>& Simulation::events() const noexcept { return impl_->events; }
double Simulation::min_human_robot_distance() const noexcept { return impl_->min_distance; }
HumanRobotContacts Simulation::human_robot_contacts() const noexcept { return impl_->contacts; }
const PflContactSampler* Simulation::pfl() const noexcept { return impl_->pfl.bound() ? &impl_->pfl : nullptr; }
double Simulation::human_robot_distance() const noexcept { return impl_->distance_now; }
const hal::CellOutputs& Simulation::outputs() const noexcept { return impl_->out; }
std::int64_t Simulation::refused_commands() const noexcept { return impl_->refused; }
const io::Scenario& Simulation::scenario() const noexcept { return impl_->scenario; }
CellWorld& Simulation::world() noexcept { return *impl_->world; }
const CellWorld& Simulation::world() const noexcept { return *impl_->world; }
HumanBehaviour* Simulation::human() noexcept { return impl_->human.get(); }
const HumanBehaviour* Simulation::human() const noexcept { return impl_->human.get(); }
const RzeppaRig* Simulation::rzeppa_rig() const noexcept { return impl_->rig ? &*impl_->rig : nullptr; }
double Simulation::robot_distance(const WatchRegion& region) const noexcept { return impl_->robot_distance(region); }

std::vector<FaultReport> Simulation::fault_reports() const {
  std::vector<FaultReport> out;
  const auto& fs = impl_->faults.faults();
  for (std::size_t i = 0; i < fs.size(); ++i) {
    FaultReport r;
    r.spec = fs[i];
    r.triggered = impl_->faults.triggered(i);
    const double t0 = fs[i].start_s, t1 = fs[i].start_s + fs[i].duration_s + 0.5;
    for (const RunEvent& e : impl_->events)
      if (e.time_s >= t0 && e.time_s <= t1 && e.source != "human") r.reactions.push_back(e.text);
    out.push_back(std::move(r));
  }
  return out;
}

StepCosts Simulation::step_costs() const noexcept { return impl_->costs; }

std::vector<SensorStats> Simulation::sensor_stats() const {
  for (SensorRt& s : impl_->sensors)  // a frame still rendering writes its sensor's cost: let it finish
    if (s.in_flight) impl_->render_worker->wait(s.job);
  std::vector<SensorStats> out;
  for (const SensorRt& s : impl_->sensors)
    out.push_back({s.spec.id, s.spec.kind, s.period_steps * impl_->dt, s.samples, s.cost_s,
                   s.caster && s.latency_steps > 0 && !impl_->render_worker->inline_mode(),
                   s.host != nullptr ? s.host->spec.id : std::string(), s.shared_frames});
  return out;
}

}  // namespace cellmate::sim
