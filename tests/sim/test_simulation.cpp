// The runner: determinism, sensor rates, every fault kind's effect on the readings, the refusal of non-finite
// commands, and the contact-based wrench estimate against a known push.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cellmate/cells/demo_cell.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/robot/dynamics.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/sim/cell_world.hpp"
#include "cellmate/sim/human.hpp"
#include "cellmate/sim/pfl_contacts.hpp"
#include "cellmate/sim/simulation.hpp"

namespace cellmate::sim {
namespace {

const std::string kRobot =
    "robots:\n"
    "  - {id: arm, model: panda, base: {xyz: [0, 0, 0.0]}, initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]}\n";
const std::string kSensors =
    "sensors:\n"
    "  - {id: joints, kind: joint_state, robot: arm, rate: 1000, noise: {type: gaussian, stddev: 1.0e-3}}\n"
    "  - {id: wrench, kind: wrench, robot: arm, rate: 500}\n"
    "  - {id: depth, kind: depth_camera, rate: 30, pose: {xyz: [0.3, 0, 1.5], rpy: [3.14159265, 0, 0]},"
    " width: 32, height: 24, fov_y: 1.0, noise: {type: gaussian, stddev: 0.001}}\n";

std::unique_ptr<Simulation> make(const std::string& body, double duration = 1.0, std::uint64_t seed = 3,
                                 const SimulationOptions& options = {}) {
  const std::string text =
      "name: t\ncell: demo\nduration: " + std::to_string(duration) + "\nseed: " + std::to_string(seed) + "\n" + body;
  const io::ScenarioResult s = io::load_scenario_string(text, "t.yaml");
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.problems().front().to_string());
  if (!s) return nullptr;
  auto sim = Simulation::create(*s, options);
  EXPECT_TRUE(sim.ok()) << (sim.ok() ? "" : sim.error().message);
  return sim ? std::move(*sim) : nullptr;
}

/// A cell that commands gravity compensation from the measured q plus a constant wrench at the tool.
class PushCell final : public hal::Cell {
 public:
  PushCell(robot::RobotModel m, Vec6 wrench) : m_(std::move(m)), w_(wrench) {}
  void start(const hal::CellInputs&, hal::CellOutputs& out) override {
    out.commands.resize(1);
    out.commands[0].tau = JointVector::Zero(m_.dof());
  }
  void step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept override {
    const JointVector& q = in.robots[0].q;
    robot::forward_kinematics(m_, q, kd_);
    out.commands[0].tau =
        robot::gravity_torques(m_, q) + robot::tool_jacobian(m_, kd_).transpose() * w_ - 5.0 * in.robots[0].dq;
    if (nan_) out.commands[0].tau[2] = std::numeric_limits<double>::quiet_NaN();
  }
  std::vector<Metric> metrics() const override { return {}; }
  bool nan_ = false;

 private:
  robot::RobotModel m_;
  Vec6 w_;
  robot::KinematicsData kd_;
};

std::vector<double> trajectory(Simulation& sim, int steps) {
  std::vector<double> out;
  for (int i = 0; i < steps && sim.step(); ++i)
    if (i % 50 == 0)
      for (int j = 0; j < 7; ++j) out.push_back(sim.inputs().robots[0].q[j]);
  return out;
}

TEST(Simulation, SameSeedSameEpisodeOtherSeedOtherNoise) {
  const std::string body = kRobot + kSensors;
  auto a = make(body), b = make(body), c = make(body, 1.0, 4);
  ASSERT_TRUE(a && b && c);
  cells::DemoCell ca(a->robot_models(), a->command_modes()), cb(b->robot_models(), b->command_modes()),
      cc(c->robot_models(), c->command_modes());
  a->attach(&ca), b->attach(&cb), c->attach(&cc);
  const auto ta = trajectory(*a, 1000), tb = trajectory(*b, 1000), tc = trajectory(*c, 1000);
  ASSERT_EQ(ta.size(), tb.size());
  for (std::size_t i = 0; i < ta.size(); ++i) ASSERT_EQ(ta[i], tb[i]) << i;  // bit for bit
  bool differs = false;
  for (std::size_t i = 0; i < ta.size(); ++i) differs |= ta[i] != tc[i];
  EXPECT_TRUE(differs);
  // The depth images are identical too.
  const hal::ImageView& ia = a->inputs().images[0];
  const hal::ImageView& ib = b->inputs().images[0];
  ASSERT_TRUE(ia.valid && ib.valid);
  EXPECT_EQ(std::memcmp(ia.data, ib.data, sizeof(float) * std::size_t(ia.width * ia.height)), 0);
}

TEST(Simulation, SensorsRunAtTheirRates) {
  auto sim = make(kRobot + kSensors);
  ASSERT_TRUE(sim);
  sim->attach(nullptr);
  sim->run();
  EXPECT_NEAR(sim->time_s(), 1.0, 1e-9);
  const auto stats = sim->sensor_stats();
  ASSERT_EQ(stats.size(), 3u);
  EXPECT_EQ(stats[0].samples, 1000 + 1);  // + the t = 0 sample taken at attach()
  EXPECT_EQ(stats[1].samples, 500 + 1);
  EXPECT_NEAR(stats[2].period_s, 0.033, 1e-12);  // 30 Hz on a 1 kHz physics: every 33 steps
  EXPECT_EQ(stats[2].samples, 31);               // t = 0, 0.033, …, 0.990
  EXPECT_NEAR(sim->inputs().images[0].stamp_s, 0.990, 1e-9);
}

TEST(Simulation, CameraLatencyDeliversLaterAndTheRenderThreadChangesNothing) {
  // Two cameras with a latency (rendered on the second thread), one without; the same episode with the render
  // thread off (the same renders inline), bit for bit: trajectories, every image at every step, stamps.
  const std::string body =
      kRobot + kSensors +
      "  - {id: grey, kind: intensity_camera, rate: 30, latency: 0.033, pose: {xyz: [0.3, 0, 1.5], rpy: [3.14159265, "
      "0, 0]}, width: 40, height: 30, fov_y: 1.0, noise: {type: gaussian, stddev: 2}}\n"
      "  - {id: late_depth, kind: depth_camera, rate: 20, latency: 0.02, pose: {xyz: [0.3, 0, 1.5], rpy: [3.14159265, "
      "0, 0]}, width: 32, height: 24, fov_y: 1.0, noise: {type: gaussian, stddev: 0.001}, "
      "invalid_pixel_fraction: 0.01}\n";
  SimulationOptions inline_opt;
  inline_opt.async_cameras = false;
  auto a = make(body), b = make(body, 1.0, 3, inline_opt);
  ASSERT_TRUE(a && b);
  cells::DemoCell ca(a->robot_models(), a->command_modes()), cb(b->robot_models(), b->command_modes());
  a->attach(&ca), b->attach(&cb);
  int compared = 0;
  double first_late = -1;
  for (int i = 0; i < 600; ++i) {
    ASSERT_EQ(a->step(), b->step());
    for (int j = 0; j < 7; ++j) ASSERT_EQ(a->inputs().robots[0].q[j], b->inputs().robots[0].q[j]) << i;
    for (std::size_t c = 0; c < a->inputs().images.size(); ++c) {
      const hal::ImageView& ia = a->inputs().images[c];
      const hal::ImageView& ib = b->inputs().images[c];
      ASSERT_EQ(ia.valid, ib.valid) << i << " " << c;
      ASSERT_EQ(ia.stamp_s, ib.stamp_s) << i << " " << c;
      if (!ia.valid) continue;
      const std::size_t bytes = std::size_t(ia.width * ia.height) * (c == 1 ? 1 : sizeof(float));
      ASSERT_EQ(std::memcmp(ia.data, ib.data, bytes), 0) << i << " " << c;
      ++compared;
      // The inputs are those of the step just taken (at time_s() − dt): a frame is at least its latency old.
      const double now = a->time_s() - a->timestep_s();
      const double latency = c == 1 ? 0.033 : c == 2 ? 0.02 : 0.0;
      EXPECT_GE(now - ia.stamp_s, latency - 1e-9) << i << " " << c;
      if (c == 2 && first_late < 0) first_late = now;
    }
  }
  EXPECT_GT(compared, 1000);
  EXPECT_NEAR(first_late, 0.02, 1e-9);  // the frame of t = 0 arrives 20 ms later
  const auto stats = a->sensor_stats();
  EXPECT_FALSE(stats[2].second_thread);
  EXPECT_TRUE(stats[3].second_thread && stats[4].second_thread);
  EXPECT_FALSE(b->sensor_stats()[3].second_thread);
}

TEST(Simulation, SyncedCamerasShareOneRenderAndGiveTheSameImages) {
  // An RGB-D sensor: grey synced with depth (every 3rd depth frame), both with a latency, so the depth camera's
  // render makes both images; the same episode with shared renders off, bit for bit, stamps included. A frame drop
  // on the depth camera makes the grey camera render its own frame meanwhile.
  const std::string cam = "pose: {xyz: [0.3, 0, 1.5], rpy: [3.14159265, 0, 0]}, width: 40, height: 30, fov_y: 1.0";
  const std::string body = kRobot +
                           "sensors:\n"
                           "  - {id: joints, kind: joint_state, robot: arm, rate: 1000}\n"
                           "  - {id: grey, kind: intensity_camera, rate: 10, latency: 0.05, synced_with: depth, " +
                           cam +
                           ", noise: {type: gaussian, stddev: 2}}\n"
                           "  - {id: depth, kind: depth_camera, rate: 30, latency: 0.02, " +
                           cam +
                           ", noise: {type: gaussian, stddev: 0.001}, invalid_pixel_fraction: 0.01}\n"
                           "faults:\n"
                           "  - {kind: frame_drop, target: depth, start: 0.25, duration: 0.1}\n";
  SimulationOptions separate;
  separate.share_camera_renders = false;
  auto a = make(body), b = make(body, 1.0, 3, separate);
  ASSERT_TRUE(a && b);
  cells::DemoCell ca(a->robot_models(), a->command_modes()), cb(b->robot_models(), b->command_modes());
  a->attach(&ca), b->attach(&cb);
  int compared = 0;
  std::vector<double> grey_stamps;
  for (int i = 0; i < 750; ++i) {  // the frame of 0.693 s is delivered at 0.743 s
    ASSERT_EQ(a->step(), b->step());
    for (std::size_t c = 0; c < 2; ++c) {
      const hal::ImageView& ia = a->inputs().images[c];
      const hal::ImageView& ib = b->inputs().images[c];
      ASSERT_EQ(ia.valid, ib.valid) << i << " " << c;
      ASSERT_EQ(ia.stamp_s, ib.stamp_s) << i << " " << c;
      if (!ia.valid) continue;
      const std::size_t bytes = std::size_t(ia.width * ia.height) * (c == 0 ? 1 : sizeof(float));
      ASSERT_EQ(std::memcmp(ia.data, ib.data, bytes), 0) << i << " " << c;
      ++compared;
      if (c == 0 && (grey_stamps.empty() || grey_stamps.back() != ia.stamp_s)) grey_stamps.push_back(ia.stamp_s);
    }
  }
  EXPECT_GT(compared, 1000);
  // Every 3rd frame of the 33-step depth clock: 99 steps (10.1 Hz), the frame of 0.297 s inside the drop included.
  ASSERT_EQ(grey_stamps.size(), 8u);
  for (std::size_t j = 0; j < grey_stamps.size(); ++j) EXPECT_NEAR(grey_stamps[j], 0.099 * double(j), 1e-9);
  const auto sa = a->sensor_stats(), sb = b->sensor_stats();
  EXPECT_NEAR(sa[1].period_s, 0.099, 1e-12);
  EXPECT_EQ(sa[1].rendered_with, "depth");
  EXPECT_EQ(sa[1].shared_frames, sa[1].samples - 1);  // all but the one inside the depth camera's drop
  EXPECT_TRUE(sb[1].rendered_with.empty());
  EXPECT_EQ(sb[1].shared_frames, 0);
  EXPECT_EQ(sa[1].samples, sb[1].samples);
}

TEST(Simulation, CalibrationErrorIsOneDrawPerMountAndSeed) {
  // Depth and grey at one pose (one RGB-D sensor) are told the same wrong pose; a camera elsewhere its own; the
  // same seed gives the same error, another seed another; the images are rendered from the true pose.
  const std::string cams =
      "  - {id: grey, kind: intensity_camera, rate: 30, pose: {xyz: [0.3, 0, 1.5], rpy: [3.14159265, 0, 0]},"
      " width: 32, height: 24, fov_y: 1.0, calibration_error: [0.003, 0.005]}\n"
      "  - {id: side, kind: depth_camera, rate: 30, pose: {xyz: [1.0, 0, 1.5], rpy: [3.14159265, 0, 0]},"
      " width: 32, height: 24, fov_y: 1.0, calibration_error: [0.003, 0.005]}\n";
  std::string sensors = kSensors;
  sensors.replace(sensors.find("noise: {type: gaussian, stddev: 0.001}}"), 39,
                  "noise: {type: gaussian, stddev: 0.001}, calibration_error: [0.003, 0.005]}");
  auto a = make(kRobot + sensors + cams), b = make(kRobot + sensors + cams), c = make(kRobot + sensors + cams, 1.0, 4);
  auto t = make(kRobot + kSensors);  // no error
  ASSERT_TRUE(a && b && c && t);
  a->attach(nullptr), b->attach(nullptr), c->attach(nullptr), t->attach(nullptr);
  for (Simulation* s : {a.get(), b.get(), c.get(), t.get()}) ASSERT_TRUE(s->step());  // the frames of t = 0
  const auto pose = [](Simulation& s, int i) { return s.inputs().images[std::size_t(i)].O_T_C; };
  const Iso3 truth = pose(*t, 0);
  const Iso3 e0 = truth.inverse() * pose(*a, 0), e1 = truth.inverse() * pose(*a, 1);
  EXPECT_GT(e0.translation().norm(), 1e-4);  // σ 3 mm per axis: 0.1 mm or less has odds ~1e-6
  EXPECT_LT(e0.translation().norm(), 0.03);
  const double angle = Eigen::AngleAxisd(e0.linear()).angle();
  EXPECT_GT(angle, 1e-4);
  EXPECT_LT(angle, 0.05);
  EXPECT_TRUE(e0.isApprox(e1, 1e-12));                    // one mount, one draw
  EXPECT_TRUE(pose(*a, 0).isApprox(pose(*b, 0), 1e-15));  // same seed, same error
  EXPECT_FALSE(pose(*a, 0).isApprox(pose(*c, 0), 1e-9));  // another seed, another
  Iso3 side_truth = truth;
  side_truth.translation().x() += 0.7;
  EXPECT_FALSE((side_truth.inverse() * pose(*a, 2)).isApprox(e0, 1e-6));  // another mount, another draw
  // The images themselves are those of the true pose.
  const hal::ImageView& ia = a->inputs().images[0];
  const hal::ImageView& it = t->inputs().images[0];
  ASSERT_TRUE(ia.valid && it.valid);
  EXPECT_EQ(std::memcmp(ia.data, it.data, sizeof(float) * std::size_t(ia.width * ia.height)), 0);
}

TEST(Simulation, WithoutACellTheRobotHolds) {
  auto sim = make(kRobot + kSensors);
  ASSERT_TRUE(sim);
  sim->attach(nullptr);
  const JointVector q0 = sim->robot_models().empty() ? JointVector() : sim->inputs().robots[0].q;
  sim->run();
  EXPECT_LT((sim->inputs().robots[0].q - q0).cwiseAbs().maxCoeff(), 0.02);  // noise 1e-3 rad, drift ≪
}

TEST(Simulation, FaultsShapeTheReadings) {
  const std::string faults =
      "faults:\n"
      "  - {kind: sensor_stale, target: joints, start: 0.1, duration: 0.05}\n"
      "  - {kind: sensor_nan, target: joints, start: 0.2, duration: 0.01, channel: 3}\n"
      "  - {kind: sensor_dropout, target: wrench, start: 0.3, duration: 0.02}\n"
      "  - {kind: wrench_spike, target: wrench, start: 0.4, duration: 0.01, magnitude: 80}\n"
      "  - {kind: latency, target: joints, start: 0.5, duration: 0.1, magnitude: 0.02}\n"
      "  - {kind: frame_drop, target: depth, start: 0.6, duration: 0.1}\n"
      "  - {kind: camera_blackout, target: depth, start: 0.8, duration: 0.1}\n";
  auto sim = make(kRobot + kSensors + faults);
  ASSERT_TRUE(sim);
  sim->attach(nullptr);
  const auto until = [&](double t) {
    while (sim->time_s() < t - 1e-9) ASSERT_TRUE(sim->step());
  };
  const hal::RobotState& st = sim->inputs().robots[0];
  until(0.13);
  EXPECT_NEAR(st.stamp_s, 0.099, 1e-9);  // frozen at the last reading before the fault
  until(0.16);
  EXPECT_NEAR(st.stamp_s, 0.159, 1e-9);
  until(0.205);
  EXPECT_TRUE(std::isnan(st.q[3]));
  EXPECT_TRUE(std::isfinite(st.q[2]));
  until(0.22);
  EXPECT_TRUE(st.q.allFinite());
  until(0.31);
  EXPECT_FALSE(st.wrench_valid);
  until(0.33);
  EXPECT_TRUE(st.wrench_valid);
  until(0.405);
  EXPECT_GT(st.O_F_ext[2], 60.0);
  until(0.55);
  EXPECT_NEAR(sim->time_s() - 0.001 - st.stamp_s, 0.02, 1e-9);  // 20 ms late
  until(0.65);
  const double frame_stamp = sim->inputs().images[0].stamp_s;
  EXPECT_LT(frame_stamp, 0.6);  // no new frame during the drop
  until(0.85);
  const hal::ImageView& img = sim->inputs().images[0];
  const float* px = static_cast<const float*>(img.data);
  double sum = 0;
  for (int i = 0; i < img.width * img.height; ++i) sum += px[i];
  EXPECT_EQ(sum, 0.0);  // blacked out: every depth pixel invalid
  sim->run();
  for (const FaultReport& f : sim->fault_reports()) EXPECT_TRUE(f.triggered) << io::to_string(f.spec.kind);
}

TEST(Simulation, NonFiniteCommandsAreRefusedAndTheArmIsBraked) {
  auto sim = make(kRobot + kSensors);
  ASSERT_TRUE(sim);
  PushCell cell(sim->robot_models()[0], Vec6::Zero());
  cell.nan_ = true;
  sim->attach(&cell);
  const JointVector q0 = sim->inputs().robots[0].q;
  sim->run();
  EXPECT_GT(sim->refused_commands(), 900);
  EXPECT_LT((sim->inputs().robots[0].q - q0).cwiseAbs().maxCoeff(), 0.02);
  ASSERT_FALSE(sim->events().empty());
  EXPECT_NE(sim->events()[0].text.find("command refused (non-finite)"), std::string::npos) << sim->events()[0].text;
}

TEST(Simulation, WrenchEstimateReadsAPushAgainstAFixture) {
  // The flange points down at the start posture; a fixed block sits just below the end effector and the cell
  // pushes down with 15 N: the environment pushes back with +15 N along z.
  auto probe = make(kRobot + kSensors);
  ASSERT_TRUE(probe);
  probe->attach(nullptr);  // samples the sensors at t = 0
  robot::KinematicsData kd;
  const robot::RobotModel& m = probe->robot_models()[0];
  robot::forward_kinematics(m, probe->inputs().robots[0].q, kd);
  const Vec3 ee = kd.world_T_tool.translation();
  const std::string fixture = "objects:\n  - {id: block, kind: fixture, size: [0.3, 0.3, 0.1], pose: {xyz: [" +
                              std::to_string(ee.x()) + ", " + std::to_string(ee.y()) + ", " +
                              std::to_string(ee.z() - 0.05 - 0.02) + "]}}\n";
  auto sim = make(kRobot + kSensors + fixture, 2.0);
  ASSERT_TRUE(sim);
  Vec6 push = Vec6::Zero();
  push[2] = -15.0;
  PushCell cell(m, push);
  sim->attach(&cell);
  sim->run();
  const Vec6 f = sim->inputs().robots[0].O_F_ext;
  EXPECT_NEAR(f[2], 15.0, 1.0) << f.transpose();
  EXPECT_NEAR(f[0], 0.0, 1.0);
  EXPECT_NEAR(f[1], 0.0, 1.0);
}

}  // namespace
}  // namespace cellmate::sim

namespace cellmate::sim {
namespace {

TEST(Simulation, NoiseBurstTorqueBiasAndHumanSpeedFaults) {
  const std::string body =
      kRobot + kSensors +
      "human:\n  start: {xyz: [2.0, 0.0, 0]}\n  script:\n"
      "    - {action: walk_to, target: [2.0, 3.0, 0], speed: 0.5}\n"
      "faults:\n"
      "  - {kind: noise_burst, target: joints, start: 0.2, duration: 0.2, magnitude: 0.05}\n"
      "  - {kind: joint_torque_bias, target: arm, start: 0.5, duration: 0.4, magnitude: 8.0,"
      " channel: 0}\n"
      "  - {kind: human_speed_override, target: human, start: 0.0, duration: 2.0, magnitude: 1.5}\n";
  auto sim = make(body, 2.0);
  ASSERT_TRUE(sim);
  PushCell cell(sim->robot_models()[0], Vec6::Zero());  // gravity compensation from the measured q
  sim->attach(&cell);
  const JointVector q0 = sim->inputs().robots[0].q;
  double quiet = 0, burst = 0;
  int nq = 0, nb = 0;
  double q0_before_bias = 0;
  while (sim->step()) {
    const double t = sim->time_s();
    const double e = sim->inputs().robots[0].q[6] - q0[6];
    if (t > 0.05 && t < 0.2) quiet += e * e, ++nq;
    if (t > 0.21 && t < 0.4) burst += e * e, ++nb;
    if (std::abs(t - 0.5) < 1e-9) q0_before_bias = sim->inputs().robots[0].q[0];
  }
  // 1e-3 rad of sensor noise, then 0.05 rad during the burst.
  EXPECT_LT(std::sqrt(quiet / nq), 0.003);
  EXPECT_GT(std::sqrt(burst / nb), 0.03);
  // 8 N·m on joint 0 for 0.4 s turns it (the cell only compensates gravity plus 5 N·m·s/rad damping).
  EXPECT_GT(std::abs(sim->inputs().robots[0].q[0] - q0_before_bias), 0.05);
  // The co-worker walks at the override's 1.5 m/s instead of the script's 0.5 m/s: after the same 2 s (a turn
  // to face +y first) it is further than without the fault.
  ASSERT_NE(sim->human(), nullptr);
  const std::string no_fault = body.substr(0, body.find("  - {kind: human_speed_override"));
  auto plain = make(no_fault, 2.0);
  ASSERT_TRUE(plain);
  PushCell cell2(plain->robot_models()[0], Vec6::Zero());
  plain->attach(&cell2);
  plain->run();
  const double y_fast = sim->human()->skeleton()[HumanJoint::kPelvis].y();
  const double y_plain = plain->human()->skeleton()[HumanJoint::kPelvis].y();
  EXPECT_GT(y_fast, y_plain + 0.3) << y_fast << " vs " << y_plain;
  for (const FaultReport& f : sim->fault_reports()) EXPECT_TRUE(f.triggered) << io::to_string(f.spec.kind);
}

}  // namespace
}  // namespace cellmate::sim

namespace cellmate::sim {
namespace {

/// Torque-mode hold of the initial posture (gravity from the model plus joint PD, as test_cell_world's hold());
/// closes the gripper at 0.3 s and lifts (shoulder, elbow) over 1.0–2.0 s, then holds there.
class GraspLiftCell final : public hal::Cell {
 public:
  explicit GraspLiftCell(robot::RobotModel m) : m_(std::move(m)) {}
  void start(const hal::CellInputs& in, hal::CellOutputs& out) override {
    q0_ = in.robots[0].q;
    out.commands[0].tau = JointVector::Zero(m_.dof());
    out.commands[0].gripper_width_m = kGripperMaxWidth;
  }
  void step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept override {
    const double t = in.time_s, s = std::clamp(t - 1.0, 0.0, 1.0);
    JointVector q = q0_;
    q[1] += 0.3 * s;
    q[3] += 0.4 * s;
    const JointVector& qm = in.robots[0].q;
    JointVector tau = robot::gravity_torques(m_, qm);
    for (int j = 0; j < m_.dof(); ++j)
      tau[j] += (j < 4 ? 600.0 : 100.0) * (q[j] - qm[j]) - (j < 4 ? 40.0 : 5.0) * in.robots[0].dq[j];
    out.commands[0].tau = tau;
    out.commands[0].gripper_width_m = t >= 0.3 ? 0.0 : kGripperMaxWidth;
  }
  std::vector<Metric> metrics() const override { return {}; }

 private:
  robot::RobotModel m_;
  JointVector q0_;
};

// grasp_slip: with the pads' friction scaled to 0 on [2.5, 3.5) s the held item falls out of the closed
// gripper (the fingers then close on nothing); without the fault it stays; the friction is restored after.
TEST(Simulation, GraspSlipLetsAHeldItemFall) {
  const std::string robot =
      "robots:\n"
      "  - {id: arm, model: panda, gripper: true,"
      " initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]}\n"
      "sensors: [{id: joints, kind: joint_state, robot: arm, rate: 1000}]\n";
  Vec3 tcp;
  {
    auto probe = make(robot);
    ASSERT_TRUE(probe);
    const CellRobot& arm = probe->world().robots()[0];
    const mjtNum* p = probe->world().world().data()->site_xpos + 3 * arm.gripper.tcp_site;
    tcp = Vec3(p[0], p[1], p[2]);
  }
  const auto num = [](double v) { return std::to_string(v); };
  const std::string objects =
      "objects:\n"
      "  - {id: stand, kind: table, pose: {xyz: [" +
      num(tcp.x()) + ", " + num(tcp.y()) + ", " + num(0.5 * (tcp.z() - 0.03)) + "]}, size: [0.15, 0.15, " +
      num(tcp.z() - 0.03) + "]}\n" +
      "  - {id: item, kind: item, shape: cylinder, radius: 0.025, height: 0.06, mass: 0.2, friction: 0.6,"
      " pose: {xyz: [" +
      num(tcp.x()) + ", " + num(tcp.y()) + ", " + num(tcp.z() + 0.0005) + "]}}\n";
  const std::string slip = "faults:\n  - {kind: grasp_slip, target: arm, start: 2.5, duration: 1.0, magnitude: 0}\n";
  struct Run {
    double z_held = 0, z_end = 0, width_held = 0, width_end = 0, friction_during = -1, friction_after = -1;
  };
  const auto run = [&](const std::string& faults) {
    Run out;
    auto sim = make(robot + objects + faults, 4.0);
    EXPECT_TRUE(sim);
    if (!sim) return out;
    GraspLiftCell cell(sim->robot_models()[0]);
    sim->attach(&cell);
    CellWorld& w = sim->world();
    const int item = w.object("item")->body_id;
    const int pad = mj_name2id(w.world().model(), mjOBJ_GEOM, "arm/pad_left");
    EXPECT_GE(pad, 0);
    while (sim->step()) {
      const double t = sim->time_s();
      if (std::abs(t - 2.4) < 1e-9)
        out.z_held = w.world().data()->xpos[3 * item + 2], out.width_held = w.gripper_width(0);
      if (std::abs(t - 3.0) < 1e-9) out.friction_during = w.world().model()->geom_friction[3 * pad];
    }
    out.z_end = w.world().data()->xpos[3 * item + 2];
    out.width_end = w.gripper_width(0);
    out.friction_after = w.world().model()->geom_friction[3 * pad];
    for (const FaultReport& f : sim->fault_reports()) EXPECT_TRUE(f.triggered) << io::to_string(f.spec.kind);
    return out;
  };
  const Run plain = run(""), slipped = run(slip);
  std::printf(
      "[ sim ] held at z %.3f m, width %.4f m; end: without the fault z %.3f width %.4f, with it z %.3f width %.4f\n",
      plain.z_held, plain.width_held, plain.z_end, plain.width_end, slipped.z_end, slipped.width_end);
  EXPECT_GT(plain.z_held, tcp.z() + 0.05);          // lifted
  EXPECT_NEAR(slipped.z_held, plain.z_held, 1e-9);  // same episode up to the fault
  EXPECT_NEAR(plain.z_end, plain.z_held, 3e-3);     // held
  EXPECT_NEAR(plain.width_end, 0.05, 2e-3);         // on the cylinder
  EXPECT_LT(slipped.z_end, slipped.z_held - 0.05);  // fell out
  EXPECT_LT(slipped.width_end, 0.01);               // the fingers closed on nothing
  EXPECT_NEAR(slipped.friction_during, 0.0, 1e-12);
  EXPECT_NEAR(slipped.friction_after, 1.2, 1e-12);  // the pads' friction (cell_world.cpp) restored
  EXPECT_NEAR(plain.friction_during, 1.2, 1e-12);
}

}  // namespace
}  // namespace cellmate::sim

namespace cellmate::sim {
namespace {

// PFL (pfl_contacts.hpp) in the runner: the Panda, its flange pointing down, raised so that its last link rests 1 mm
// above the head of a co-worker standing still under it, presses down with F. MuJoCo's contact force on the head
// is F once the arm has settled; the head is the face region (65 N quasi-static, no transient contact permissible):
// the first 0.5 s of the contact are transient (violations whatever F), then quasi-static (40 N passes, 90 N does
// not).
TEST(Simulation, PflSamplesTheForceOfALinkPressingOnTheHead) {
  const std::string human_at = "human:\n  randomize: false\n  start: {xyz: [";
  Vec3 tool0, head_offset;
  double head_radius = 0.0;
  {
    auto probe = make(kRobot + kSensors + human_at + "1.0, 0.0, 0]}\n");
    ASSERT_TRUE(probe);
    probe->attach(nullptr);
    robot::KinematicsData kd;
    robot::forward_kinematics(probe->robot_models()[0], probe->inputs().robots[0].q, kd);
    tool0 = kd.world_T_tool.translation();
    ASSERT_NE(probe->human(), nullptr);
    head_offset = probe->human()->skeleton()[HumanJoint::kHead] - Vec3(1.0, 0.0, 0.0);
    const mjModel* m = probe->world().world().model();
    head_radius = m->geom_size[3 * mj_name2id(m, mjOBJ_GEOM, "human_head_geom")];
  }
  // Link 7's capsule ends 13 mm beyond the flange (panda.cpp: z7 from −0.06 to 0.08, radius 0.04; flange at 0.107).
  const double base_z = head_offset.z() + head_radius + 0.013 + 0.001 - tool0.z();
  const Vec3 start(tool0.x() - head_offset.x(), tool0.y() - head_offset.y(), 0.0);
  const std::string robot = "robots:\n  - {id: arm, model: panda, base: {xyz: [0, 0, " + std::to_string(base_z) +
                            "]}, initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785]}\n";
  const std::string human = human_at + std::to_string(start.x()) + ", " + std::to_string(start.y()) + ", 0]}\n";
  for (const double F : {40.0, 90.0}) {
    SCOPED_TRACE(F);
    auto sim = make(robot + kSensors + human, 1.6);
    ASSERT_TRUE(sim);
    Vec6 push = Vec6::Zero();
    push[2] = -F;
    PushCell cell(sim->robot_models()[0], push);
    sim->attach(&cell);
    ASSERT_NE(sim->pfl(), nullptr);
    long seen = 0, transient = 0, quasi = 0;
    double qs_min = 1e9, qs_max = 0.0;
    while (sim->step()) {
      const PflContactSampler& p = *sim->pfl();
      if (p.counts().samples == seen) continue;
      seen = p.counts().samples;
      for (const PflSample& s : p.last()) {
        EXPECT_EQ(s.part, safety::AvatarPart::kHead);
        EXPECT_EQ(s.contact.region, safety::BodyRegion::kFace);
        EXPECT_EQ(s.robot, 0);
        if (s.contact.kind == safety::ContactKind::kTransient) {
          ++transient;
          EXPECT_LE(s.duration_s, kQuasiStaticAfter_s);
          if (s.contact.force_N > 0.0) {
            EXPECT_EQ(s.check.reason, safety::PflReason::kNotPermissible);
          }
        } else {
          ++quasi;
          EXPECT_GT(s.duration_s, kQuasiStaticAfter_s);
          EXPECT_FALSE(s.pinned);
          EXPECT_FALSE(s.robot_approaching) << s.robot_speed_mps;  // pressing at rest
          EXPECT_EQ(s.source, PflForceSource::kMuJoCo);
          qs_min = std::min(qs_min, s.contact.force_N), qs_max = std::max(qs_max, s.contact.force_N);
          EXPECT_EQ(s.check.status, F > 65.0 ? safety::PflStatus::kViolation : safety::PflStatus::kOk)
              << s.contact.force_N << " N at " << sim->time_s() << " s";
        }
      }
    }
    // Contact from the first checks on; 0.5 s transient, then quasi-static until 1.6 s, one sample per 10 ms.
    EXPECT_GE(transient, 45);
    EXPECT_GE(quasi, 90);
    EXPECT_NEAR(qs_min, F, 0.05 * F);  // measured: 39.9–40.0 N, 89.8–89.9 N
    EXPECT_NEAR(qs_max, F, 0.05 * F);
    const safety::PflReport& r = sim->pfl()->report();
    EXPECT_EQ(r.checks(), r.region(safety::BodyRegion::kFace).checks);
    EXPECT_EQ(r.checks(), transient + quasi);
    EXPECT_GE(r.violations(), F > 65.0 ? transient + quasi - 5 : 1);
    EXPECT_LE(r.violations(), F > 65.0 ? transient + quasi : transient);
  }
}

TEST(Simulation, PflWithoutAContactChecksNothingAndWithoutACoWorkerIsAbsent) {
  auto far = make(kRobot + kSensors + "human:\n  randomize: false\n  start: {xyz: [2.0, 0.0, 0]}\n", 0.5);
  ASSERT_TRUE(far);
  PushCell cell(far->robot_models()[0], Vec6::Zero());
  far->attach(&cell);
  far->run();
  ASSERT_NE(far->pfl(), nullptr);
  EXPECT_EQ(far->pfl()->report().checks(), 0);
  EXPECT_EQ(far->human_robot_contacts().episodes, 0);
  auto alone = make(kRobot + kSensors, 0.1);
  ASSERT_TRUE(alone);
  EXPECT_EQ(alone->pfl(), nullptr);
}

}  // namespace
}  // namespace cellmate::sim
