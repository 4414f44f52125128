// The team_carry cell's step against synthetic inputs (no simulator): the joint readings stay at the start posture
// (no physics: the commanded torques only have to be finite and within the limits), the tracked operator of the
// scenario (scenarios/team_carry.yaml) with 1 cm noise on every sample; finite commands within the effort limits, a
// scaling phase and an impedance phase, a joint reading gone bad holds and brakes, and step() allocates nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/cells/team_carry.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kinematics.hpp"

namespace cellmate::cells {
namespace {

using cellmate::test::allocation_count;

struct Rig {
  std::vector<robot::RobotModel> models;
  std::unique_ptr<TeamCarryCell> cell;
  hal::CellInputs in;
  hal::CellOutputs out;
  std::mt19937 rng{7};
  std::normal_distribution<double> noise{0.0, 0.01};
  Rig() {
    const double base[3][3] = {{-1.35, 0.0, 0.0}, {0.675, -1.16914, 2.0943951}, {0.675, 1.16914, -2.0943951}};
    in.period_s = 2e-3;
    for (const auto& b : base) {
      Iso3 T = Iso3::Identity();
      T.translation() = Vec3(b[0], b[1], 0.0);
      T.linear() = Eigen::AngleAxisd(b[2], Vec3::UnitZ()).toRotationMatrix();
      models.push_back(robot::builtin_robot("smart_six_base")->with_base(T));
      hal::RobotState s;
      s.q = JointVector(8);
      s.q << 0.06833, 0.0, 0.0, 0.38744, -1.94284, 0.0, 0.81130, 0.0;
      s.dq = JointVector::Zero(8), s.tau_J = JointVector::Zero(8);
      s.joints_valid = true;
      in.robots.push_back(s);
    }
    TeamCarryCellParams p;
    p.carry.centroid_goal = Vec3(8.0, 0.0, 1.05);
    p.carry.path_duration_s = 30.0;
    p.stale_joint_s = 0.01;
    cell = std::make_unique<TeamCarryCell>(models, p);
    out.commands.resize(3);
    out.telemetry.robots.resize(3);
    cell->start(in, out);
  }
  void tick() {
    in.time_s += in.period_s;
    const double t = in.time_s;
    // The operator of the scenario: BS1 for 20 s, then towards (7, -10) at 1.2 m/s.
    const Vec3 a(9.0, 3.0, 1.45), b(7.0, -10.0, 1.45);
    const double L = (b - a).norm(), s = std::clamp(1.2 * (t - 20.0), 0.0, L);
    const Vec3 chest = a + s / L * (b - a);
    hal::TrackedHuman& h = in.human;
    h.valid = true, h.stamp_s = t;
    for (int k = 0; k < 2; ++k)
      h.shoulder[k] = chest + Vec3(0, k ? 0.21 : -0.21, 0) + Vec3(noise(rng), noise(rng), noise(rng));
    h.head = chest + Vec3(0, 0, 0.3), h.pelvis = chest - Vec3(0, 0, 0.5);
    for (std::size_t r = 0; r < 3; ++r) {
      hal::RobotState& st = in.robots[r];
      st.stamp_s = t;
    }
    out.event_count = 0;
    cell->step(in, out);
  }
};

TEST(TeamCarryCell, FiniteBoundedCommandsScalingThenImpedanceAndNoAllocation) {
  Rig rig;
  const JointVector limit = rig.models[0].effort_limits();
  bool scaling = false, impedance = false;
  const long before = allocation_count();
  for (int k = 0; k < 15000; ++k) {  // 30 s
    rig.tick();
    for (std::size_t r = 0; r < 3; ++r) {
      const JointVector& tau = rig.out.commands[r].tau;
      ASSERT_TRUE(tau.allFinite());
      ASSERT_TRUE((tau.cwiseAbs().array() <= limit.array() + 1e-9).all());
    }
    const auto& o = rig.cell->last();
    if (o.mode == safety::TeamCarryMode::kScaling && o.ds < -1e-3) scaling = true;
    if (o.mode == safety::TeamCarryMode::kImpedance) impedance = true;
  }
  EXPECT_EQ(allocation_count() - before, 0);
  EXPECT_TRUE(scaling);
  EXPECT_TRUE(impedance);
}

TEST(TeamCarryCell, BadJointReadingHoldsThatRobotAndBrakesThePath) {
  Rig rig;
  for (int k = 0; k < 4000; ++k) rig.tick();  // 8 s: moving along the path
  const double sd_before = rig.cell->last().sd_r;
  ASSERT_GT(sd_before, 0.0);
  rig.in.robots[1].q[4] = std::numeric_limits<double>::quiet_NaN();
  bool event = false;
  for (int k = 0; k < 1000; ++k) {
    rig.tick();
    for (int i = 0; i < rig.out.event_count; ++i)
      if (std::string(rig.out.events[std::size_t(i)].text.data()).find("joint state bad") != std::string::npos)
        event = true;
    for (std::size_t r = 0; r < 3; ++r) ASSERT_TRUE(rig.out.commands[r].tau.allFinite());
  }
  EXPECT_TRUE(event);
  EXPECT_EQ(rig.cell->last().mode, safety::TeamCarryMode::kHold);
  EXPECT_LT(rig.cell->last().sd_r, 0.2 * sd_before);  // 2 s of s̈_r = −2 ṡ_r: e^{−4} of the speed
}

}  // namespace
}  // namespace cellmate::cells
