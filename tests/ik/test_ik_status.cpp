// tests/ik/test_ik_status.cpp — what an IK answer says it is (cellmate/ik/ik_status.hpp, issue 20 §3): the degenerate
// pose of the Gen3 lite (axis 6 on axis 1), near-degenerate poses, the statuses of random campaigns, and a Gen3 lite
// read from Kinova's URDF recognised by its geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cellmate/core/rng.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/ik/gen3_lite_geometry.hpp"
#include "cellmate/ik/gen3_lite_ik.hpp"
#include "cellmate/ik/solve_all.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/robot/urdf.hpp"

namespace cellmate::ik {
namespace {

robot::RobotModel gen3() { return *robot::builtin_robot("gen3_lite"); }

JointVector vec(std::initializer_list<double> v) {
  JointVector q(static_cast<int>(v.size()));
  int i = 0;
  for (double x : v) q[i++] = x;
  return q;
}

double residual(const robot::RobotModel& m, const JointVector& q, const Iso3& target) {
  const Vec6 e = pose_error(target, robot::tool_pose(m, q));
  return std::max(e.head<3>().norm(), e.tail<3>().norm());
}

double wrapped_distance(const JointVector& a, const JointVector& b) {
  double d = 0.0;
  for (int j = 0; j < a.size(); ++j) d = std::max(d, std::abs(std::remainder(a[j] - b[j], 2.0 * M_PI)));
  return d;
}

double closest(const std::vector<IkSolution>& sols, const JointVector& q) {
  double best = 1e9;
  for (const IkSolution& s : sols) best = std::min(best, wrapped_distance(s.q, q));
  return best;
}

// Issue 20: `cellmate ik --robot gen3_lite --xyz 0 0 0.99731915710 --rpy 0 0 0.17635125661948434` gave 0 solutions.
// The wrist point r of (3) lies on axis 1 and the tool axis is vertical: axis 6 on axis 1.
const Iso3 kDegeneratePose = pose_from_xyz_rpy({0, 0, 0.99731915710}, {0, 0, 0.17635125661948434});

/// Every sample reproduces the pose, q1 lies on the grid k · spacing, each q1 has `branches` samples, and along each
/// branch q6 − follow_sign · q1 is constant (q6 follows q1).
void expect_family(const robot::RobotModel& m, const std::vector<IkSolution>& sols, const IkFamily& f,
                   const Iso3& target, double q1_tolerance) {
  EXPECT_EQ(f.free_joint, 0);
  EXPECT_EQ(f.follower_joint, 5);
  EXPECT_NEAR(f.spacing_rad, 2 * M_PI / 36, 1e-15);
  ASSERT_EQ(sols.size(), size_t(36 * f.branches));
  for (size_t i = 0; i < sols.size(); ++i) {
    const IkSolution& s = sols[i];
    EXPECT_LE(residual(m, s.q, target), 1e-6) << i;
    EXPECT_EQ(s.within_limits, m.within_limits(s.q)) << i;
    const double k = s.q[0] / f.spacing_rad;
    EXPECT_NEAR(k, std::round(k), q1_tolerance / f.spacing_rad) << i;
  }
  // Samples are sorted by q1: the b-th of every group of `branches` is branch b (the other joints fixed along it).
  for (int b = 0; b < f.branches; ++b) {
    const IkSolution& first = sols[size_t(b)];
    for (size_t i = size_t(b); i < sols.size(); i += size_t(f.branches)) {
      const IkSolution& s = sols[i];
      for (int j = 1; j < 5; ++j) EXPECT_NEAR(std::remainder(s.q[j] - first.q[j], 2 * M_PI), 0.0, 1e-6) << i;
      const double c =
          std::remainder((s.q[5] - f.follow_sign * s.q[0]) - (first.q[5] - f.follow_sign * first.q[0]), 2 * M_PI);
      EXPECT_NEAR(c, 0.0, 1e-6) << i;
    }
  }
}

TEST(IkStatus, TheDegeneratePoseOfIssue20ReturnsSamplesOfItsFamily) {
  const robot::RobotModel m = gen3();
  std::vector<IkSolution> sols;
  IkOutcome o;
  ASSERT_EQ(solve_gen3_lite(m, kDegeneratePose, {}, sols, nullptr, &o), IkResult::kOk);
  EXPECT_EQ(o.status, IkStatus::kDegenerate);
  EXPECT_NE(std::string(o.reason).find("q1 and q6 trade off"), std::string::npos);
  EXPECT_EQ(o.family.branches, 2);  // (12) forces θ3 = θ2 (s4 ≠ 0 as c4 = (b3 − b2)/b5), (15a) both signs of s4
  EXPECT_EQ(o.family.follow_sign, -1);  // tool axis up: Δq6 = −Δq1
  expect_family(m, sols, o.family, kDegeneratePose, 1e-12);
  // The issue's generating posture (rounded to 4 digits) is next to the q1 = 0 sample of one branch.
  EXPECT_LE(closest(sols, vec({0, 0.2018, 0.2018, 0.1764, 0, 0})), 1e-4);
  // The same through solve_all and the prepared solver.
  AllSolutions all;
  ASSERT_EQ(solve_all(m, kDegeneratePose, JointVector::Zero(6), all), IkResult::kOk);
  EXPECT_EQ(all.status, IkStatus::kDegenerate);
  EXPECT_EQ(all.solutions.size(), sols.size());
  EXPECT_EQ(all.family.branches, 2);
  const Gen3LiteIk solver(m);
  IkOutcome o2;
  ASSERT_EQ(solver.solve(kDegeneratePose, {}, sols, nullptr, &o2), IkResult::kOk);
  EXPECT_EQ(o2.status, IkStatus::kDegenerate);
  // Another spacing: 5°, 72 samples per branch.
  Gen3LiteIkParams p;
  p.degenerate_spacing_rad = M_PI / 36;
  ASSERT_EQ(solve_gen3_lite(m, kDegeneratePose, p, sols, nullptr, &o), IkResult::kOk);
  EXPECT_EQ(sols.size(), 144u);
  p.degenerate_spacing_rad = 0;
  EXPECT_EQ(solve_gen3_lite(m, kDegeneratePose, p, sols, nullptr, &o), IkResult::kInvalidInput);
  EXPECT_EQ(o.status, IkStatus::kInvalidInput);
}

TEST(IkStatus, AxisSixOnAxisOneOutOfReachIsUnreachable) {
  // Axis 6 on axis 1 but at a height no posture reaches ((8) then needs |c32| ≠ 1): unreachable, not degenerate.
  const robot::RobotModel m = gen3();
  std::vector<IkSolution> sols;
  IkOutcome o;
  for (double z : {0.5, 0.9, 0.9975, 1.2}) {
    EXPECT_EQ(solve_gen3_lite(m, pose_from_xyz_rpy({0, 0, z}, {0, 0, 0.3}), {}, sols, nullptr, &o),
              IkResult::kNoSolution);
    EXPECT_EQ(o.status, IkStatus::kUnreachable) << z;
    EXPECT_TRUE(sols.empty());
  }
}

TEST(IkStatus, NearDegeneratePosesGiveTheNormalCompleteSet) {
  // The degenerate pose moved off axis 1 (x, y) or tilted (about the tool's x, the world's y) by ε: a finite set of 4
  // postures (the same count for every ε, 1e-2 … 1e-5), each reproducing the pose; a 64-start numeric search (limits
  // off) finds nothing else: each of its solutions is within the conditioning bound of an analytic one (measured
  // distance ≈ 5e-10 / ε: a residual of 1e-10 allows that much along the broken family). Below the tolerance
  // (degenerate_tolerance 1e-9), ε = 1e-10: degenerate, samples to max(residual_tolerance, 10 · tolerance).
  const robot::RobotModel m = gen3();
  NumericIkParams np;
  np.respect_limits = false;
  np.starts = 64;
  const JointVector q0 = vec({0, 0.2018, 0.2018, 0.1764, 0, 0});
  for (double eps : {1e-2, 1e-3, 1e-4, 1e-5, 1e-10}) {
    for (int dir = 0; dir < 4; ++dir) {
      Iso3 T = kDegeneratePose;
      if (dir == 0) T.translation().x() += eps;
      if (dir == 1) T.translation().y() += eps;
      if (dir == 2) T.linear() = T.linear() * AngleAxis(eps, Vec3::UnitX()).toRotationMatrix();
      if (dir == 3) T.linear() = AngleAxis(eps, Vec3::UnitY()).toRotationMatrix() * T.linear();
      std::vector<IkSolution> sols, num;
      IkOutcome o;
      ASSERT_EQ(solve_gen3_lite(m, T, {}, sols, nullptr, &o), IkResult::kOk);
      if (eps < 1e-9) {
        EXPECT_EQ(o.status, IkStatus::kDegenerate) << dir;
        expect_family(m, sols, o.family, T, 1e-6);
        for (const IkSolution& s : sols) EXPECT_LE(residual(m, s.q, T), 1e-10 + 1e-8);
        continue;
      }
      EXPECT_EQ(o.status, IkStatus::kComplete) << eps << " " << dir;
      EXPECT_EQ(sols.size(), 4u) << eps << " " << dir;
      for (const IkSolution& s : sols) EXPECT_LE(residual(m, s.q, T), 1e-10);
      solve_ik_multistart(m, T, q0, np, num);
      EXPECT_FALSE(num.empty());
      for (const IkSolution& s : num) EXPECT_LE(closest(sols, s.q), 1e-7 + 2e-9 / eps) << eps << " " << dir;
    }
  }
}

TEST(IkStatus, RandomUnreachablePosesAreUnreachable) {
  // Random poses in a 2 m cube around the base, random orientations: where the analytic solver says unreachable, a
  // 32-start numeric search without limits (the dependable call of numeric_ik.hpp) finds nothing either; where it
  // says complete, the list is not empty. Both kinds occur.
  const robot::RobotModel m = gen3();
  Rng rng(20);
  NumericIkParams np;
  np.respect_limits = false;
  int unreachable = 0, complete = 0;
  std::vector<IkSolution> sols, num;
#if defined(__SANITIZE_ADDRESS__)
  const int trials = 100;  // sanitizers: 300 took 11.8 s (0.6 s in Release, which runs all 300)
#else
  const int trials = 300;
#endif
  for (int i = 0; i < trials; ++i) {
    const Vec3 p(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.5, 1.5));
    const Iso3 T = pose_from_xyz_rpy(p, {rng.uniform(-M_PI, M_PI), rng.uniform(-1.5, 1.5), rng.uniform(-M_PI, M_PI)});
    IkOutcome o;
    const IkResult r = solve_gen3_lite(m, T, {}, sols, nullptr, &o);
    if (o.status == IkStatus::kUnreachable) {
      ++unreachable;
      EXPECT_EQ(r, IkResult::kNoSolution);
      EXPECT_EQ(solve_ik_multistart(m, T, JointVector::Zero(6), np, num), IkResult::kNoSolution) << i;
    } else {
      ASSERT_EQ(o.status, IkStatus::kComplete) << i;
      EXPECT_FALSE(sols.empty());
      ++complete;
    }
  }
  EXPECT_GT(unreachable, trials / 3);
  EXPECT_GT(complete, trials / 15);
}

// --- A Gen3 lite from a URDF (tests/data): recognised by its geometry.

std::string data_file(const char* name) {
  std::string path = CELLMATE_TEST_DATA;
  path += '/';
  path += name;
  return path;
}

robot::RobotModel urdf(const char* file) { return *robot::robot_from_urdf_file(data_file(file)); }

TEST(IkStatus, KinovasUrdfIsRecognisedAndSolvedAnalytically) {
  const robot::RobotModel chain = urdf("gen3_lite_kinova.urdf");
  const Gen3LiteMatch match = match_gen3_lite(chain);
  ASSERT_EQ(match.error, nullptr) << match.error;
  // 1.5708 for π/2 in Kinova's file: 3.7e-6 rad; the axes that should intersect do.
  EXPECT_NEAR(match.deviation_rad, 3.7e-6, 1e-6);
  EXPECT_LE(match.deviation_m, 1e-9);
  EXPECT_LE(match.fk_difference, 1e-5);
  EXPECT_EQ(match.sign[2], 1.0);  // joint 3's URDF axis already points the DH way (rpy −π about x)
  Rng rng(21);
  AllSolutions all;
  int total = 0;
  for (int i = 0; i < 200; ++i) {
    JointVector q(6);
    for (int j = 0; j < 6; ++j) q[j] = rng.uniform(chain.joint(j).limits.lower, chain.joint(j).limits.upper);
    const Iso3 T = robot::tool_pose(chain, q);
    ASSERT_EQ(solve_all(chain, T, JointVector::Zero(6), all), IkResult::kOk) << i;
    EXPECT_STREQ(all.solver, "gen3_lite_analytic");
    EXPECT_EQ(all.status, IkStatus::kComplete);
    ASSERT_NE(all.analytic_note, nullptr);
    EXPECT_LE(closest(all.solutions, q), 1e-6) << i;
    for (const IkSolution& s : all.solutions) {
      EXPECT_LE(residual(chain, s.q, T), 1e-9) << i;
      EXPECT_EQ(s.within_limits, chain.within_limits(s.q));
    }
    // None lost in the polish on the chain: as many as the DH form has.
    std::vector<IkSolution> dh;
    solve_gen3_lite(*match.dh, T, {}, dh);
    EXPECT_EQ(all.solutions.size(), dh.size()) << i;
    total += int(all.solutions.size());
  }
  EXPECT_GT(total, 6 * 200);
}

TEST(IkStatus, AnExactUrdfOfTheBuiltinHasTheDegeneratePoseToo) {
  const robot::RobotModel chain = urdf("gen3_lite_exact.urdf");
  AllSolutions all;
  ASSERT_EQ(solve_all(chain, kDegeneratePose, JointVector::Zero(6), all), IkResult::kOk);
  EXPECT_EQ(all.status, IkStatus::kDegenerate);
  EXPECT_EQ(all.family.follow_sign, -1);
  expect_family(chain, all.solutions, all.family, kDegeneratePose, 1e-6);
  // And the example of seed 003 Table 4 ex. 2 as the built-in solves it (8 solutions, 4 within the limits of Table 3;
  // the URDF carries Kinova's wider limits).
  const Iso3 ex2 = pose_from_xyz_rpy({0.503, 0.122, -0.002}, {3.077, -0.254, 0.256});
  ASSERT_EQ(solve_all(chain, ex2, JointVector::Zero(6), all), IkResult::kOk);
  EXPECT_EQ(all.status, IkStatus::kComplete);
  EXPECT_EQ(all.solutions.size(), 8u);
}

TEST(IkStatus, OtherChainsFallBackToTheNumericSolverAndSaySo) {
  // Kinova's chain with joint 5's origin moved 5 mm sideways: axes 4 and 5 no longer intersect (a4 = 5 mm).
  const std::string path = data_file("gen3_lite_kinova.urdf");
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::string xml = text.str();
  const char* from = "xyz=\"0.0285 0 0.105\"";
  const size_t at = xml.find(from);
  ASSERT_NE(at, std::string::npos);
  xml = xml.substr(0, at) + "xyz=\"0.0285 0.005 0.105\"" + xml.substr(at + std::strlen(from));
  const robot::RobotModel chain = *robot::robot_from_urdf_string(xml);
  EXPECT_NE(match_gen3_lite(chain).error, nullptr);
  const JointVector q = vec({0.3, 0.5, 1.0, -0.4, 0.8, 0.2});
  const Iso3 T = robot::tool_pose(chain, q);
  AllSolutions all;
  ASSERT_EQ(solve_all(chain, T, q, all), IkResult::kOk);
  EXPECT_STREQ(all.solver, "numeric_multistart");
  EXPECT_EQ(all.status, IkStatus::kIncomplete);
  EXPECT_STREQ(all.reason, "numeric multistart: no closed form for this chain");
  EXPECT_STREQ(all.analytic_note, "not a Gen3 lite: axes that should intersect do not");
  EXPECT_LE(closest(all.solutions, q), 1e-6);
  // The panda: numeric too; a wrong seed size is refused.
  const robot::RobotModel panda = *robot::builtin_robot("panda");
  EXPECT_EQ(solve_all(panda, T, JointVector::Zero(3), all), IkResult::kInvalidInput);
  EXPECT_EQ(all.status, IkStatus::kInvalidInput);
}

}  // namespace
}  // namespace cellmate::ik
