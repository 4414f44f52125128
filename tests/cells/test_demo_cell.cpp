// The demo cell's control step against synthetic inputs (no simulator): it tracks its waypoints, stops for a
// close co-worker, holds on missing/stale/NaN joint input and pauses on a blind contact guard — never a
// non-finite command, never an allocation in step().
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "../support/alloc_counter.hpp"
#include "cellmate/cells/demo_cell.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/dynamics.hpp"
#include "cellmate/robot/kinematics.hpp"

namespace cellmate::cells {
namespace {

struct Rig {
  robot::RobotModel model = *robot::builtin_robot("panda");
  DemoCell cell{{model}, {hal::CommandMode::kTorque}};
  hal::CellInputs in;
  hal::CellOutputs out;
  Rig() {
    in.period_s = 1e-3;
    in.robots.resize(1);
    hal::RobotState& s = in.robots[0];
    s.q = JointVector::Zero(7);
    s.q << 0, -0.785, 0, -2.356, 0, 1.571, 0.785;
    s.dq = JointVector::Zero(7);
    s.tau_J = JointVector::Zero(7);
    s.joints_valid = s.wrench_valid = true;
    s.stamp_s = s.wrench_stamp_s = 0;
    cell.start(in, out);
  }
  // Advances time and stamps fresh readings; integrates the commanded motion crudely (the test is about
  // the cell's logic, not physics): q follows q_d of a perfect servo is not available in torque mode, so
  // readings stay where they are unless the test moves them.
  void tick() {
    in.time_s += in.period_s;
    hal::RobotState& s = in.robots[0];
    s.stamp_s = s.wrench_stamp_s = in.time_s;
    out.event_count = 0;
    cell.step(in, out);
  }
  bool event_contains(const char* text) const {
    for (int i = 0; i < out.event_count; ++i)
      if (std::strstr(out.events[std::size_t(i)].text.data(), text)) return true;
    return false;
  }
};

TEST(DemoCell, CommandsAreFiniteAndWithinEffortLimits) {
  Rig rig;
  const JointVector limit = rig.model.effort_limits();
  for (int k = 0; k < 3000; ++k) {
    rig.tick();
    const JointVector& tau = rig.out.commands[0].tau;
    ASSERT_TRUE(tau.allFinite());
    ASSERT_TRUE((tau.cwiseAbs().array() <= limit.array() + 1e-12).all());
  }
  EXPECT_STREQ(std::string(rig.out.task_state).c_str(), "moving");
}

TEST(DemoCell, AtRestOnItsPathItCommandsGravityPlusFeedForward) {
  Rig rig;
  // 1 ms into the first (rest-to-rest quintic) segment q_d − q ~ 1e-10 rad, q̇_d ~ 2e-6 rad/s and
  // q̈_d ~ 4e-3 rad/s²: τ is g(q) plus less than 0.01 N·m of feedback and feed-forward.
  rig.tick();
  const JointVector g = robot::gravity_torques(rig.model, rig.in.robots[0].q);
  EXPECT_LT((rig.out.commands[0].tau - g).norm(), 1e-2);
  EXPECT_GT((rig.out.commands[0].tau - g).norm(), 1e-6);  // but it does start moving
}

TEST(DemoCell, NanOrStaleJointsHoldWithGravityCompensationAndSayWhy) {
  Rig rig;
  for (int k = 0; k < 10; ++k) rig.tick();
  const JointVector q_valid = rig.in.robots[0].q;
  rig.in.robots[0].q[3] = std::numeric_limits<double>::quiet_NaN();
  rig.tick();
  EXPECT_TRUE(rig.event_contains("non-finite")) << rig.out.events[0].text.data();
  EXPECT_TRUE(rig.out.commands[0].tau.allFinite());
  EXPECT_LT((rig.out.commands[0].tau - robot::gravity_torques(rig.model, q_valid)).norm(), 1e-12);
  EXPECT_EQ(std::string(rig.out.task_state), "holding (bad input)");
  rig.tick();
  EXPECT_EQ(rig.out.event_count, 0);  // one event per episode, not per step
  rig.in.robots[0].q = q_valid;
  rig.tick();
  EXPECT_TRUE(rig.event_contains("valid again"));
  // Stale: the stamp stops advancing.
  rig.in.time_s += 0.01;
  rig.out.event_count = 0;
  rig.cell.step(rig.in, rig.out);
  EXPECT_TRUE(rig.event_contains("stale"));
  EXPECT_TRUE(rig.out.commands[0].tau.allFinite());
  // Missing.
  rig.tick();
  rig.in.robots[0].joints_valid = false;
  rig.tick();
  EXPECT_TRUE(rig.event_contains("missing"));
}

TEST(DemoCell, StopsForACloseCoWorkerAndResumes) {
  Rig rig;
  hal::TrackedHuman& h = rig.in.human;
  h.valid = true;
  robot::KinematicsData kd;
  robot::forward_kinematics(rig.model, rig.in.robots[0].q, kd);
  const Vec3 ee = kd.world_T_tool.translation();
  const auto place = [&](double d) {
    const Vec3 p = ee + Vec3(d, 0, 0);
    h.head = h.pelvis = p;
    for (int k = 0; k < 2; ++k) h.shoulder[k] = h.elbow[k] = h.wrist[k] = p;
  };
  place(3.0);
  rig.tick();
  place(0.2);
  rig.tick();
  EXPECT_TRUE(rig.event_contains("stopped"));
  EXPECT_EQ(std::string(rig.out.task_state), "paused");
  place(0.45);  // beyond the stop distance but inside the hysteresis band: stays stopped
  rig.tick();
  EXPECT_EQ(rig.out.event_count, 0);
  EXPECT_EQ(std::string(rig.out.task_state), "paused");
  place(0.55);
  rig.tick();
  EXPECT_TRUE(rig.event_contains("resuming"));
}

TEST(DemoCell, BlindContactGuardPausesUntilTheWrenchIsFresh) {
  Rig rig;
  rig.tick();
  rig.in.time_s += 0.05;  // wrench 50 ms old, joints fresh
  rig.in.robots[0].stamp_s = rig.in.time_s;
  rig.out.event_count = 0;
  rig.cell.step(rig.in, rig.out);
  EXPECT_TRUE(rig.event_contains("contact guard blind"));
  EXPECT_EQ(std::string(rig.out.task_state), "paused");
  rig.tick();
  EXPECT_TRUE(rig.event_contains("fresh"));
  rig.in.robots[0].O_F_ext << 0, 0, 50, 0, 0, 0;
  rig.tick();
  EXPECT_TRUE(rig.event_contains("contact force 50.0 N"));
}

TEST(DemoCell, StepDoesNotAllocate) {
  Rig rig;
  rig.in.human.valid = true;
  rig.tick();
  const long before = cellmate::test::allocation_count();
  for (int k = 0; k < 5000; ++k) {
    if (k == 100) rig.in.robots[0].q[2] = std::numeric_limits<double>::infinity();
    if (k == 200) rig.in.robots[0].q[2] = 0.0;
    rig.tick();
  }
  EXPECT_EQ(cellmate::test::allocation_count() - before, 0);
}

TEST(DemoCell, MetricsCountWaypoints) {
  Rig rig;
  for (int k = 0; k < 4500; ++k) rig.tick();  // 4.5 s at 2 s per segment
  const auto m = rig.cell.metrics();
  ASSERT_FALSE(m.empty());
  EXPECT_EQ(m[0].name, "robot0.waypoints_reached");
  EXPECT_EQ(m[0].value, 2.0);
}

}  // namespace
}  // namespace cellmate::cells
