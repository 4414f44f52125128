// tests/ik/test_numeric_ik.cpp — the numeric IK (cellmate/ik/numeric_ik.hpp) on every built-in robot.
#include <gtest/gtest.h>

#include "../support/alloc_counter.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/ik/numeric_ik.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kinematics.hpp"

namespace cellmate::ik {
namespace {

JointVector random_q(const robot::RobotModel& m, Rng& rng, double margin = 0.05) {
  JointVector q(m.dof());
  for (int j = 0; j < m.dof(); ++j) {
    const auto& l = m.joints()[std::size_t(j)].limits;
    const double lo = l.lower > -1e8 ? l.lower : -M_PI, hi = l.upper < 1e8 ? l.upper : M_PI;
    q[j] = rng.uniform(lo + margin * (hi - lo), hi - margin * (hi - lo));
  }
  return q;
}

// Over random reachable poses (FK of random joint vectors) from random starts, with restarts: the solver
// reproduces the pose to 1e-9 m / 1e-9 rad within the limits. Stated success rate: ≥ 99 % with 32 starts.
TEST(NumericIk, ReachesRandomPosesOfEveryBuiltinRobot) {
  for (const std::string_view name_view : robot::builtin_robot_names()) {
    const std::string name(name_view);
    const robot::RobotModel m = *robot::builtin_robot(name);
    Rng rng(11);
    NumericIkParams p;
    p.starts = 32;
    int ok = 0;
#if defined(__SANITIZE_ADDRESS__)
    const int trials = 50;  // sanitizers: ~20× slower; the Release build runs all 200 per robot
#else
    const int trials = 200;
#endif
    for (int i = 0; i < trials; ++i) {
      const JointVector q_true = random_q(m, rng);
      const Iso3 target = robot::tool_pose(m, q_true);
      std::vector<IkSolution> sols;
      if (solve_ik_multistart(m, target, random_q(m, rng), p, sols) != IkResult::kOk) continue;
      const IkSolution& s = sols.front();
      const Iso3 T = robot::tool_pose(m, s.q);
      ASSERT_LT((T.translation() - target.translation()).norm(), 1e-9) << name;
      ASSERT_LT(AngleAxis(T.linear().transpose() * target.linear()).angle(), 1e-9) << name;
      ASSERT_TRUE(s.within_limits) << name;
      ++ok;
    }
    EXPECT_GE(ok, trials * 99 / 100) << name << ": " << ok << " of " << trials;
  }
}

TEST(NumericIk, UnreachablePoseHasNoSolution) {
  const robot::RobotModel m = *robot::builtin_robot("panda");
  Iso3 far = Iso3::Identity();
  far.translation() = Vec3(3.0, 0, 0.5);
  IkSolution s;
  NumericIkParams p;
  EXPECT_EQ(solve_ik(m, far, JointVector::Zero(7), p, s), IkResult::kNoSolution);
  std::vector<IkSolution> sols;
  p.starts = 4;
  EXPECT_EQ(solve_ik_multistart(m, far, JointVector::Zero(7), p, sols), IkResult::kNoSolution);
  EXPECT_TRUE(sols.empty());
}

TEST(NumericIk, BadInputIsRefusedWithAReason) {
  const robot::RobotModel m = *robot::builtin_robot("panda");
  NumericIkParams p;
  Iso3 t = Iso3::Identity();
  EXPECT_NE(validate_input(m, t, JointVector::Zero(6), p), nullptr);  // wrong size
  t.translation().x() = std::nan("");
  EXPECT_NE(validate_input(m, t, JointVector::Zero(7), p), nullptr);
  IkSolution s;
  EXPECT_EQ(solve_ik(m, t, JointVector::Zero(7), p, s), IkResult::kInvalidInput);
  t = Iso3::Identity();
  t.linear() *= 2.0;  // not a rotation
  EXPECT_NE(validate_input(m, t, JointVector::Zero(7), p), nullptr);
  p.objective = NullspaceObjective::kReference;  // without a reference
  EXPECT_NE(validate_input(m, Iso3::Identity(), JointVector::Zero(7), p), nullptr);
}

// A 6R arm has several postures for one pose; multi-start finds more than one, all distinct and exact.
TEST(NumericIk, MultistartCollectsDistinctSolutions) {
  const robot::RobotModel m = *robot::builtin_robot("gen3_lite");
  Rng rng(5);
  const JointVector q_true = random_q(m, rng, 0.2);
  const Iso3 target = robot::tool_pose(m, q_true);
  NumericIkParams p;
  p.starts = 64;
  std::vector<IkSolution> sols;
  ASSERT_EQ(solve_ik_multistart(m, target, q_true, p, sols), IkResult::kOk);
  EXPECT_GE(sols.size(), 2u);
  EXPECT_LT((sols.front().q - q_true).cwiseAbs().maxCoeff(), 1e-6);  // sorted: the seed's own posture first
  for (std::size_t a = 0; a < sols.size(); ++a)
    for (std::size_t b = a + 1; b < sols.size(); ++b)
      EXPECT_GE((sols[a].q - sols[b].q).cwiseAbs().maxCoeff(), p.distinct_tolerance_rad);
}

// 7-DOF: the null-space objective moves the posture towards the reference without changing the pose.
TEST(NumericIk, NullspaceObjectiveOnTheRedundantPanda) {
  const robot::RobotModel m = *robot::builtin_robot("panda");
  JointVector q0(7);
  q0 << 0.2, -0.5, 0.1, -2.0, 0.1, 1.6, 0.6;
  const Iso3 target = robot::tool_pose(m, q0);
  JointVector ref = q0;
  ref[2] += 0.6;  // an elbow turned the other way
  ref[0] -= 0.4;
  NumericIkParams p;
  IkSolution plain, pulled;
  ASSERT_EQ(solve_ik(m, target, q0, p, plain), IkResult::kOk);
  p.objective = NullspaceObjective::kReference;
  p.q_reference = ref;
  p.max_iterations = 2000;
  ASSERT_EQ(solve_ik(m, target, q0, p, pulled), IkResult::kOk);
  EXPECT_LT((plain.q - q0).norm(), 1e-9);                            // already there: nothing to do
  EXPECT_LT((pulled.q - ref).norm(), (plain.q - ref).norm() - 0.1);  // moved towards the reference …
  const Iso3 T = robot::tool_pose(m, pulled.q);
  EXPECT_LT((T.translation() - target.translation()).norm(), 1e-9);  // … at the same pose
}

TEST(NumericIk, SolveAllocatesNothing) {
  const robot::RobotModel m = *robot::builtin_robot("panda");
  JointVector q0(7);
  q0 << 0.2, -0.5, 0.1, -2.0, 0.1, 1.6, 0.6;
  const Iso3 target = robot::tool_pose(m, q0);
  NumericIkParams p;
  IkSolution s;
  const JointVector seed = q0 + JointVector::Constant(7, 0.2);
  solve_ik(m, target, seed, p, s);  // warm-up
  const long before = test::allocation_count();
  const IkResult r = solve_ik(m, target, seed, p, s);
  EXPECT_EQ(test::allocation_count() - before, 0);
  EXPECT_EQ(r, IkResult::kOk);
}

}  // namespace
}  // namespace cellmate::ik
