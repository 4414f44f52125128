// The CLIK of seed 004 eq. (2) with the joint-limit task of eq. (21) (cellmate/planning/clik.hpp) on the built-in
// lwr4, and the nominal trajectory of §5.3 (eqs. (11)–(14)) replayed from the arc identified on the paper's figures:
// convergence within ε, the error decay of eq. (3), the null-space task leaving the primary task unchanged, path
// tracking, the joint limits kept with the secondary task and left without it, NaN refused, no allocation per step.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/planning/arc_identification.hpp"
#include "cellmate/planning/clik.hpp"
#include "cellmate/planning/rzeppa_trajectory.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kinematics.hpp"

using namespace cellmate;
using namespace cellmate::planning;
using cellmate::test::allocation_count;

namespace {

const robot::RobotModel& lwr4() {
  static const robot::RobotModel m = *robot::builtin_robot("lwr4");
  return m;
}

JointVector q7(std::initializer_list<double> v) {
  JointVector q(7);
  int i = 0;
  for (double x : v) q[i++] = x;
  return q;
}

double limit_margin(const std::vector<JointVector>& qs, int* worst = nullptr) {
  const JointVector lo = lwr4().lower_limits(), hi = lwr4().upper_limits();
  double m = 1e9;
  for (const JointVector& q : qs)
    for (int j = 0; j < q.size(); ++j) {
      const double v = std::min(q[j] - lo[j], hi[j] - q[j]);
      if (v < m) {
        m = v;
        if (worst) *worst = j;
      }
    }
  return m;
}

// The cell of seed 004 §8.1 as we place it (L393 gives only S in B, R and the amplitude): the lwr4's base is B;
// S = [−0.432 −0.421 0.448] m; P lies on the sphere towards the robot, 60° above the horizontal through S (P above
// S, 90°, puts the arc at the edge of the LWR's reach: its wrist centre 0.757 m from the shoulder of 0.79 m, and
// the CLIK runs into singularities or out of reach on the outer half; 0° and 30° leave the limits); the arc's plane
// contains SP and the horizontal normal to the base direction (the cage tilts sideways, across the operator). P in
// the middle of the 1.70 rad arc. Teaching noise 0.5 mm, tremor 0.5 mm, wobble 0.1 rad.
struct PaperCell {
  ArcIdentification arc;
  ArcFitOptions options;
  WaySequence way;
};
PaperCell paper_cell() {
  TeachingSimulation s;
  s.B_t_S = Vec3(-0.432, -0.421, 0.448);  // seed 004 L393
  s.radius_m = 0.241;                     // seed 004 L393
  const Vec3 h = Vec3(-s.B_t_S.x(), -s.B_t_S.y(), 0).normalized();
  const Vec3 across(-h.y(), h.x(), 0);
  const double elevation = 60.0 * 3.141592653589793 / 180;
  s.p_direction = std::cos(elevation) * h + std::sin(elevation) * Vec3::UnitZ();
  s.plane_normal = s.p_direction.cross(across).normalized();
  s.psi_min = -0.85;  // amplitude 1.70 rad, seed 004 L393
  s.psi_max = 0.85;
  s.noise_sigma_m = 0.0005;
  s.seed = 3;
  ArcTeaching t = simulate_teaching(s);
  t.options.noise_sigma_m = 0.001;
  t.options.psi_open_rad = -0.85;
  t.options.psi_close_rad = 0.85;
  PaperCell c;
  c.options = t.options;
  c.arc = identify_arc(t);
  c.way = make_way_sequence(c.arc, c.options);
  return c;
}

// The CLIK of the identification: seed 004 L393 (Λ = I6, ε_t = 0.02, ε_r = 0.005), the joint-limit task of
// eq. (21) with the last joint's range narrowed by the pivot shifts (rzeppa_trajectory.hpp), k_g = 10.
ClikModel paper_clik(bool joint_limit_task) {
  ClikParams p;
  p.joint_limit_task = joint_limit_task;
  p.joint_limit_gain = 10.0;
  p.range_lower = lwr4().lower_limits();
  p.range_upper = lwr4().upper_limits();
  const Vec2 r = available_last_joint_range(p.range_lower[6], p.range_upper[6]);
  p.range_lower[6] = r[0];
  p.range_upper[6] = r[1];
  return *make_clik(lwr4(), p);
}

std::vector<JointVector> starts() {  // 48 starts within 70 % of the limits, deterministic
  std::vector<JointVector> v;
  Rng rng(7);
  for (int k = 0; k < 48; ++k) {
    JointVector q(7);
    for (int j = 0; j < 7; ++j) q[j] = 0.7 * rng.uniform(lwr4().lower_limits()[j], lwr4().upper_limits()[j]);
    v.push_back(q);
  }
  return v;
}

}  // namespace

TEST(Clik, ConvergesToReachablePosesWithinEpsilon) {
  const ClikModel m = *make_clik(lwr4(), ClikParams{});
  Rng rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    JointVector qt(7), q0(7);
    for (int j = 0; j < 7; ++j) {
      qt[j] = 0.6 * rng.uniform(lwr4().lower_limits()[j], lwr4().upper_limits()[j]);
      q0[j] = qt[j] + rng.uniform(-0.2, 0.2);
    }
    const Iso3 target = robot::tool_pose(lwr4(), qt);
    ClikData d = make_clik_data(m, q0);
    ClikStatus s = ClikStatus::kMoved;
    int it = 0;
    while (s == ClikStatus::kMoved && it < 5000) {
      s = clik_step(m, target, d);
      ++it;
    }
    ASSERT_EQ(s, ClikStatus::kReached) << "trial " << trial << " after " << it;
    const Vec6 e = pose_error(target, robot::tool_pose(lwr4(), d.q));
    EXPECT_LT(e.head<3>().norm(), 0.02);
    EXPECT_LT(std::sin(e.tail<3>().norm()), 0.005);
  }
}

TEST(Clik, ErrorDecaysAsEq3AndTheNullSpaceTaskLeavesItUnchanged) {
  // Plugging eq. (2) into (1) gives eq. (3): ė = −Λ e, so one Euler step of Δt scales a small error by 1 − Λ Δt
  // (0.98 for Λ = I6, Δt = 20 ms); the null-space term does not change J q̇ = Λ e.
  for (const bool task : {false, true}) {
    ClikParams p;
    p.joint_limit_task = task;
    p.eps_t_m = 1e-9;
    p.eps_r = 1e-9;
    const ClikModel m = *make_clik(lwr4(), p);
    const JointVector qt = q7({0.3, 0.7, -0.2, -1.2, 0.4, 0.9, 0.1});
    const Iso3 target = robot::tool_pose(lwr4(), qt);
    ClikData d = make_clik_data(m, qt + JointVector::Constant(7, 1e-3));
    ASSERT_EQ(clik_step(m, target, d), ClikStatus::kMoved);
    double prev = d.error.norm();
    for (int k = 0; k < 20; ++k) {
      ASSERT_EQ(clik_step(m, target, d), ClikStatus::kMoved);
      EXPECT_LT((d.J * d.qd - d.error).norm(), 1e-9);  // J q̇ = Λ e (with the null term)
      // the error at the new q, one step later
      const double now = d.error.norm();
      if (k > 0) {
        EXPECT_NEAR(now / prev, 0.98, 2e-3) << "task " << task << " step " << k;
      }
      prev = now;
    }
  }
}

TEST(Clik, JointLimitTaskLowersTheCostOfEq21) {
  // Same path from the same start: with the task the cost g of eq. (21) at the end is lower.
  const JointVector q0 = q7({0.3, 0.7, -0.2, -1.2, 0.4, 0.9, 0.1});
  const Iso3 start = robot::tool_pose(lwr4(), q0);
  std::vector<Iso3> path;
  for (int k = 0; k <= 100; ++k) {
    Iso3 T = start;
    T.translation() += Vec3(0.1 * std::sin(0.0628 * k), 0.1 * (1 - std::cos(0.0628 * k)), 0.0);
    path.push_back(T);
  }
  double g[2];
  for (const bool task : {false, true}) {
    ClikParams p;
    p.joint_limit_task = task;
    const ClikModel m = *make_clik(lwr4(), p);
    const TrackedPath tr = track_way_poses(m, q0, path);
    ASSERT_TRUE(tr.ok) << tr.reason;
    const JointVector grad = joint_limit_gradient(m, tr.q.back());
    g[task] = 0.5 * ((tr.q.back() - m.mid).array() * grad.array()).sum();
  }
  EXPECT_LT(g[1], g[0]);
}

TEST(Clik, TracksACartesianCircleWithinEpsilon) {
  // A 0.1 m circle at constant orientation, sampled every 5 mm: every way pose is reached within ε_t, ε_r, and
  // the error while moving never exceeds ε plus one sample.
  const ClikModel m = *make_clik(lwr4(), ClikParams{});
  const JointVector q0 = q7({0.2, -0.6, 0.1, 1.5, 0.2, -1.0, 0.0});  // tool at (0.54, 0.17, 0.37) m
  const Iso3 c = robot::tool_pose(lwr4(), q0);
  std::vector<Iso3> path;
  const int n = 126;  // 2π·0.1 / 0.005
  for (int k = 0; k <= n; ++k) {
    Iso3 T = c;
    const double a = 6.283185307179586 * k / n;
    T.translation() += Vec3(0.1 * (std::cos(a) - 1), 0.1 * std::sin(a), 0);  // towards the base
    path.push_back(T);
  }
  const TrackedPath tr = track_way_poses(m, q0, path);
  ASSERT_TRUE(tr.ok) << tr.reason;
  ASSERT_EQ(tr.q.size(), path.size());
  for (std::size_t i = 0; i < path.size(); ++i) {
    const Vec6 e = pose_error(path[i], robot::tool_pose(lwr4(), tr.q[i]));
    EXPECT_LT(e.head<3>().norm(), 0.02) << i;
    EXPECT_LT(std::sin(e.tail<3>().norm()), 0.005) << i;
  }
  EXPECT_LT(tr.max_error_t_m, 0.02 + 0.005 + 1e-9);
  std::printf("circle: %d iterations, max error while moving %.4f m, %.5f\n", tr.iterations, tr.max_error_t_m,
              tr.max_error_r);
}

TEST(Clik, ReplayOfThePaperArcStaysInsideTheJointLimitsWithTheSecondaryTask) {
  // Fig. 6 right: the identified path replayed by the CLIK, then the whole assembly of eq. (14); with the task of
  // eq. (21) every joint stays inside its limits; without it (pure CLIK from the same starts) the shifted primitives
  // of eq. (13) leave the last joint's range.
  const PaperCell cell = paper_cell();
  ASSERT_EQ(cell.arc.result, ArcFitResult::kOk) << cell.arc.reason;
  double margin[2] = {0, 0};
  int worst[2] = {-1, -1};
  for (const bool task : {true, false}) {
    const ClikModel m = paper_clik(task);
    const Result<JointVector> qI = reach_pose(m, cell.way.poses.front(), starts());
    ASSERT_TRUE(qI.ok()) << qI.error().message;
    const TrackedPath tr = track_way_poses(m, *qI, cell.way.poses, 20000);
    ASSERT_TRUE(tr.ok) << tr.reason;
    for (std::size_t i = 0; i < cell.way.poses.size(); ++i) {
      const Vec6 e = pose_error(cell.way.poses[i], robot::tool_pose(lwr4(), tr.q[i]));
      EXPECT_LT(e.head<3>().norm(), 0.02) << i;  // seed 004 L393: ε_t
      EXPECT_LT(std::sin(e.tail<3>().norm()), 0.005) << i;
    }
    const RzeppaPrimitives prim = *split_primitives(tr.q, cell.way.marks);
    const RzeppaTrajectory T = *assemble(prim);
    margin[task] = limit_margin(T.q, &worst[task]);
    std::printf(
        "%s: identified path %d iterations, margin %.3f rad (joint %d); assembly %zu points, margin %.3f rad "
        "(joint %d); max error while moving %.4f m, %.5f\n",
        task ? "CLIK + eq. (21)" : "pure CLIK", tr.iterations, tr.min_limit_margin_rad, tr.worst_joint + 1, T.q.size(),
        margin[task], worst[task] + 1, tr.max_error_t_m, tr.max_error_r);
    if (task) {
      EXPECT_GT(tr.min_limit_margin_rad, 0.1);
    }
  }
  EXPECT_GT(margin[1], 0.1);  // measured 0.149 rad (joint 7)
  EXPECT_LT(margin[0], 0.0);  // measured −1.07 rad (joint 7)
}

TEST(Clik, NonFiniteInputIsRefusedAndHeld) {
  const ClikModel m = *make_clik(lwr4(), ClikParams{});
  const JointVector q0 = q7({0.3, 0.7, -0.2, -1.2, 0.4, 0.9, 0.1});
  ClikData d = make_clik_data(m, q0);
  Iso3 bad = robot::tool_pose(lwr4(), q0);
  bad.translation().x() = std::nan("");
  EXPECT_EQ(clik_step(m, bad, d), ClikStatus::kInvalidInput);
  EXPECT_EQ(d.q, q0);
  EXPECT_TRUE(d.qd.isZero());
  d.q[3] = INFINITY;
  EXPECT_EQ(clik_step(m, robot::tool_pose(lwr4(), q0), d), ClikStatus::kInvalidInput);
  // A singular arm (straight up: joints 1, 3, 5, 7 on one line) is refused, not driven with a huge q̇.
  ClikData s = make_clik_data(m, JointVector::Zero(7));
  Iso3 t = robot::tool_pose(lwr4(), JointVector::Zero(7));
  t.translation().x() += 0.1;
  EXPECT_EQ(clik_step(m, t, s), ClikStatus::kSingular);
  EXPECT_TRUE(s.q.isZero());
}

TEST(Clik, BadParametersAreRefused) {
  ClikParams p;
  p.gain[2] = -1;
  EXPECT_FALSE(make_clik(lwr4(), p).ok());
  p = ClikParams{};
  p.dt_s = std::nan("");
  EXPECT_FALSE(make_clik(lwr4(), p).ok());
  p = ClikParams{};
  p.gain.setConstant(200.0);  // Λ Δt = 4: Euler diverges
  EXPECT_FALSE(make_clik(lwr4(), p).ok());
  p = ClikParams{};
  p.range_lower = JointVector::Zero(3);
  EXPECT_FALSE(make_clik(lwr4(), p).ok());
}

TEST(Clik, StepAllocatesNothing) {
  const ClikModel m = paper_clik(true);
  const JointVector q0 = q7({0.3, 0.7, -0.2, -1.2, 0.4, 0.9, 0.1});
  ClikData d = make_clik_data(m, q0);
  Iso3 target = robot::tool_pose(lwr4(), q0);
  const long before = allocation_count();
  int moved = 0;
  for (int k = 0; k < 2000; ++k) {
    target.translation().x() = 0.1 * std::sin(0.01 * k) + robot::tool_pose(lwr4(), q0).translation().x();
    moved += clik_step(m, target, d) == ClikStatus::kMoved;
  }
  EXPECT_EQ(allocation_count() - before, 0);
  EXPECT_GT(moved, 100);
}
