// The supervisor end to end (cellmate/app/supervised_cell.hpp): deliberately misbehaving test cells run in the
// simulator, once bare and once behind the supervisor, on the shipped demo (Panda, torque mode) and occlusion-pick
// (two Gen3 lite, position mode) worlds with the cameras and the co-worker removed (they play no part and cost time).
// Measured from the simulator's joint readings: bare, the cells drive the robots past their speed limits and
// the simulator refuses a NaN command; supervised, the speeds stay under the ceilings, a 1 rad jump is refused and the
// robot stays put until acknowledged, the NaN never reaches the simulator, every reaction is among the run's safety
// events — and step() still allocates nothing.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "cellmate/app/supervised_cell.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/robot/dynamics.hpp"
#include "cellmate/sim/simulation.hpp"
#include "counting_cell.hpp"

namespace cellmate {
namespace {

const std::string kScenarios = std::string(CELLMATE_SOURCE_DIR) + "/scenarios/";

io::Scenario load_bare(const std::string& file, double duration) {
  io::ScenarioResult loaded = io::load_scenario_file(kScenarios + file);
  EXPECT_TRUE(loaded.ok());
  io::Scenario sc = *loaded;
  sc.duration_s = duration;
  sc.human.reset();
  std::erase_if(sc.sensors, [](const io::SensorSpec& s) {
    return s.kind == io::SensorKind::kDepthCamera || s.kind == io::SensorKind::kIntensityCamera ||
           s.kind == io::SensorKind::kThermalCamera;
  });
  sc.faults.clear();
  return sc;
}

/// Torque mode: gravity compensation with a little damping; from 0.3 s a constant 40 N·m on joint 0 (the arm swings
/// about its base, unbounded); one NaN torque at 1.0 s.
class SwingingTorqueCell final : public hal::Cell {
 public:
  explicit SwingingTorqueCell(robot::RobotModel m) : model_(std::move(m)) {}
  void start(const hal::CellInputs&, hal::CellOutputs&) override {}
  void step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept override {
    const hal::RobotState& s = in.robots[0];
    hal::RobotCommand& c = out.commands[0];
    c.mode = hal::CommandMode::kTorque;
    c.tau = robot::gravity_torques(model_, s.q) - 2.0 * s.dq;
    if (in.time_s >= 0.3) c.tau[0] += 40.0;
    if (std::abs(in.time_s - 1.0) < 0.0005) c.tau[3] = std::numeric_limits<double>::quiet_NaN();
    if (in.time_s >= 0.3) max_dq0 = std::max(max_dq0, std::abs(s.dq[0]));
  }
  std::vector<Metric> metrics() const override { return {}; }
  double max_dq0 = 0.0;

 private:
  robot::RobotModel model_;
};

/// Position mode, two robots: robot 0 holds its start, then at 0.3 s jumps 1 rad on joint 0 and stays there; robot 1
/// ramps joint 0 at three times its speed limit from 0.3 s.
class JumpingPositionCell final : public hal::Cell {
 public:
  explicit JumpingPositionCell(double vmax) : vmax_(vmax) {}
  void start(const hal::CellInputs& in, hal::CellOutputs&) override {
    q0_[0] = in.robots[0].q, q0_[1] = in.robots[1].q;
  }
  void step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept override {
    for (int r = 0; r < 2; ++r) {
      hal::RobotCommand& c = out.commands[std::size_t(r)];
      c.mode = hal::CommandMode::kPosition;
      c.q_d = q0_[r];
    }
    const double t = in.time_s;
    if (t >= 0.3) out.commands[0].q_d[0] += 1.0;
    if (t >= 0.3) out.commands[1].q_d[0] += std::min(3.0 * vmax_ * (t - 0.3), 1.5);
    // Robot 1's speed as its joint moves: the finite difference over 20 ms (the simulator's Gen3 lite position servo
    // chatters at 500 Hz, ±1.3 rad/s in q̇ and ±1 mrad in q even when held still at q = 0: q̇ samples measure the
    // chatter, not the motion).
    ring_[std::size_t(k_ % ring_.size())] = in.robots[1].q[0];
    ++k_;
    if (t >= 0.3) {
      max_dev0 = std::max(max_dev0, std::abs(in.robots[0].q[0] - q0_[0][0]));
      const double old = ring_[std::size_t(k_ % ring_.size())];  // 20 samples ago
      max_speed1 = std::max(max_speed1, std::abs(in.robots[1].q[0] - old) / (0.001 * double(ring_.size() - 1)));
    }
    reached1 = std::abs(in.robots[1].q[0] - q0_[1][0] - 1.5) < 0.03;  // the servo's own error: 13 mrad
    final1 = in.robots[1].q[0] - q0_[1][0];
  }
  std::vector<Metric> metrics() const override { return {}; }
  double max_dev0 = 0.0, max_speed1 = 0.0;
  bool reached1 = false;
  double final1 = 0;

 private:
  double vmax_;
  std::array<double, 21> ring_{};
  long k_ = 0;
  JointVector q0_[2];
};

/// Around the (supervised) cell: the largest per-step change of robot 1's joint-0 command that reaches the runner.
class CommandObserver final : public hal::Cell {
 public:
  explicit CommandObserver(hal::Cell& inner) : inner_(inner) {}
  void start(const hal::CellInputs& in, hal::CellOutputs& out) override { inner_.start(in, out); }
  void step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept override {
    inner_.step(in, out);
    const double q = out.commands[1].q_d[0];
    if (have_) max_rate = std::max(max_rate, std::abs(q - last_) / in.period_s);
    last_ = q, have_ = true;
  }
  std::vector<Metric> metrics() const override { return inner_.metrics(); }
  double max_rate = 0.0;

 private:
  hal::Cell& inner_;
  double last_ = 0.0;
  bool have_ = false;
};

int count_events(const sim::Simulation& sim, const std::string& needle) {
  int n = 0;
  for (const sim::RunEvent& e : sim.events()) n += e.text.find(needle) != std::string::npos;
  return n;
}

TEST(SupervisedCell, SwingingTorqueCellIsGovernedAndItsNanNeverReachesTheRobot) {
  const io::Scenario sc = load_bare("demo.yaml", 1.6);
  double bare_dq = 0, supervised_dq = 0, vmax = 0;
  for (const bool supervised : {false, true}) {
    auto sim = sim::Simulation::create(sc, {});
    ASSERT_TRUE(sim) << sim.error().message;
    vmax = (*sim)->robot_models()[0].joint(0).limits.velocity;
    auto raw = std::make_unique<SwingingTorqueCell>((*sim)->robot_models()[0]);
    SwingingTorqueCell* cell = raw.get();
    std::unique_ptr<hal::Cell> top = std::move(raw);
    if (supervised) {
      auto s = app::supervise(std::move(top), **sim);
      ASSERT_TRUE(s) << s.error().message;
      top = std::move(*s);
    }
    test::CountingCell counting(*top);
    (*sim)->attach(&counting);
    (*sim)->run();
    EXPECT_EQ(counting.step_allocations, 0) << "first at t = " << counting.first_alloc_t;
    if (!supervised) {
      bare_dq = cell->max_dq0;
      EXPECT_GE((*sim)->refused_commands(), 1) << "the simulator itself refused the NaN";
      continue;
    }
    supervised_dq = cell->max_dq0;
    EXPECT_EQ((*sim)->refused_commands(), 0) << "the NaN never reached the simulator";
    EXPECT_EQ(count_events(**sim, "supervisor arm: running -> protective stop: command fault (non-finite)"), 1);
    EXPECT_EQ(count_events(**sim, "supervisor arm: protective stop -> resume"), 1);
    const auto& sup = static_cast<app::SupervisedCell&>(*top).supervisor(0);
    EXPECT_GT(sup.counters().braked, 10);
    EXPECT_EQ(sup.counters().stops, 1);
  }
  std::printf("[ e2e ] torque cell: max |dq0| bare %.2f rad/s, supervised %.2f rad/s (limit %.3f)\n", bare_dq,
              supervised_dq, vmax);
  EXPECT_GT(bare_dq, 1.3 * vmax) << "the test cell must misbehave without the supervisor";
  // The governor acts above 1.05 v_max + 0.01 rad/s, on a reading one step old; measured 2.39 rad/s (1.10 v_max).
  EXPECT_LE(supervised_dq, 1.15 * vmax);
}

TEST(SupervisedCell, PositionJumpIsRefusedAndARunawayRampIsChasedAtTheSpeedLimit) {
  const io::Scenario sc = load_bare("occlusion_pick_1.yaml", 2.5);
  double vmax = 0;
  for (const bool supervised : {false, true}) {
    auto sim = sim::Simulation::create(sc, {});
    ASSERT_TRUE(sim) << sim.error().message;
    vmax = (*sim)->robot_models()[1].joint(0).limits.velocity;
    auto raw = std::make_unique<JumpingPositionCell>(vmax);
    JumpingPositionCell* cell = raw.get();
    std::unique_ptr<hal::Cell> top = std::move(raw);
    safety::SupervisorParams p;
    p.ack_required_for = safety::kCauseCommandFault;  // a program that jumps stays stopped until reset
    if (supervised) {
      auto s = app::supervise(std::move(top), **sim, p);
      ASSERT_TRUE(s) << s.error().message;
      top = std::move(*s);
    }
    CommandObserver observer(*top);
    test::CountingCell counting(observer);
    (*sim)->attach(&counting);
    (*sim)->run();
    EXPECT_EQ(counting.step_allocations, 0);
    std::printf("[ e2e ] position cell (%s): robot 1 commanded at up to %.2f rad/s\n",
                supervised ? "supervised" : "bare", observer.max_rate);
    std::printf(
        "[ e2e ] position cell (%s): robot 0 moved %.3f rad after the jump, robot 1 moved at up to %.2f rad/s "
        "(20 ms windows; limit %.2f)\n",
        supervised ? "supervised" : "bare", cell->max_dev0, cell->max_speed1, vmax);
    if (!supervised) {
      EXPECT_GT(observer.max_rate, 2.9 * vmax) << "bare, the command runs at three times the limit";
      EXPECT_GT(cell->max_dev0, 0.5) << "bare, the jump is executed";
      EXPECT_GT(cell->max_speed1, 1.5 * vmax) << "bare, the ramp outruns the speed limit";
      continue;
    }
    // Held still the simulated Gen3 lite's joint 0 drifts by ~0.02–0.03 rad anyway (measured with no command change at
    // all); the jump would have been 1 rad.
    EXPECT_LT(cell->max_dev0, 0.05) << "supervised, the jump is refused and the robot held";
    EXPECT_LE(observer.max_rate, vmax * (1 + 1e-9)) << "supervised, the command moves at the speed limit at most";
    // The servo catches up its lag after the ramp's start: measured 1.80 rad/s over 20 ms (1.13 v_max; bare 4.56).
    EXPECT_LE(cell->max_speed1, 1.2 * vmax) << "supervised, the ramp is chased at the speed limit";
    EXPECT_TRUE(cell->reached1) << "… and still reached: " << cell->final1;
    EXPECT_EQ(count_events(**sim, "supervisor worker: running -> protective stop: command fault (jump"), 1);
    EXPECT_EQ(count_events(**sim, "supervisor camera_arm: running -> protective stop"), 0);
    auto& sc_cell = static_cast<app::SupervisedCell&>(*top);
    EXPECT_EQ(sc_cell.supervisor(0).mode(), safety::SupervisorMode::kProtectiveStop);
    EXPECT_GT(sc_cell.supervisor(1).counters().limited, 100);
  }
}

TEST(SupervisedCell, ACellTypeStatesItsSupervisorLimits) {
  // seed 004's requirement 4 (L114): the supervisor's running TCP ceiling for rzeppa_assembly is 0.25 m/s; others none.
  const io::ScenarioResult rz = io::load_scenario_file(kScenarios + "rzeppa.yaml");
  ASSERT_TRUE(rz.ok());
  EXPECT_DOUBLE_EQ(app::supervisor_params_for(*rz).running_tcp_speed_m_per_s, 0.25);
  const io::ScenarioResult demo = io::load_scenario_file(kScenarios + "demo.yaml");
  ASSERT_TRUE(demo.ok());
  EXPECT_TRUE(std::isinf(app::supervisor_params_for(*demo).running_tcp_speed_m_per_s));
}

}  // namespace
}  // namespace cellmate
