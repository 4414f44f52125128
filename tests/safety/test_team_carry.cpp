// tests/safety/test_team_carry.cpp — seed 001 P01's team carry (cellmate/safety/team_carry.hpp): the cooperative
// CLIK (9) along the nominal path, the switch to the impedance mode (31)–(33) when scaling cannot keep F ≥ F_min,
// continuity at t_s and the return to σ_r(t_s), bad human input, and no allocation per step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/safety/team_carry.hpp"

namespace cellmate::safety {
namespace {

using cellmate::test::allocation_count;

// The scenario's team (scenarios/team_carry.yaml): three smart_six_base 120° apart around the load, the start
// posture one IK solution of the tool 1.0 m in front of the base, 1.05 m high, pointing down.
struct Rig {
  std::vector<robot::RobotModel> models;
  std::vector<JointVector> q0;
};
Rig rig() {
  Rig r;
  const double base[3][3] = {{-1.35, 0.0, 0.0}, {0.675, -1.16914, 2.0943951}, {0.675, 1.16914, -2.0943951}};
  for (const auto& b : base) {
    Iso3 T = Iso3::Identity();
    T.translation() = Vec3(b[0], b[1], 0.0);
    T.linear() = Eigen::AngleAxisd(b[2], Vec3::UnitZ()).toRotationMatrix();
    r.models.push_back(robot::builtin_robot("smart_six_base")->with_base(T));
    JointVector q(8);
    q << 0.06833, 0.0, 0.0, 0.38744, -1.94284, 0.0, 0.81130, 0.0;
    r.q0.push_back(q);
  }
  return r;
}

TeamCarryParams params(double duration = 10.0) {
  TeamCarryParams p;  // gains: seed 001 L396 (k_σ 20, λ_σ 100, k_d 4.5, k_p 5, M I, D 6.5 I, K 10 I, k_r 15, ΔF 15)
  p.centroid_goal = Vec3(8.0, 0.0, 1.05);
  p.path_start_s = 0.5;
  p.path_duration_s = duration;
  return p;
}

TeamCarry::Input human_at(double t, double dt, const Vec3& p, const Vec3& v) {
  TeamCarry::Input in;
  in.time_s = t, in.dt_s = dt;
  in.human.valid = true, in.human.p = p, in.human.v = v, in.human.a = Vec3::Zero();
  in.human_stamp_s = t;
  return in;
}

// The scenario's operator (scenarios/team_carry.yaml): stands at BS1 (9, 3) for 20 s, walks at 1.2 m/s to (7, −10)
// across the path, then away along −y; the chest 1.3 m high.
void operator_at(double t, Vec3& p, Vec3& v) {
  const Vec3 a(9.0, 3.0, 1.3), b(7.0, -10.0, 1.3);
  const double L = (b - a).norm(), s = std::clamp(1.2 * (t - 20.0), 0.0, L);
  p = a + s / L * (b - a), v = s > 0 && s < L ? Vec3(1.2 * (b - a) / L) : Vec3::Zero();
  if (s >= L) p = b + Vec3(0, -1.2 * (t - 20.0 - L / 1.2), 0), v = Vec3(0, -1.2, 0);
}

TEST(TeamCarry, NobodyThereTheCentroidFollowsThePathAndTheFormationHolds) {
  Rig r = rig();
  auto tc = TeamCarry::create(r.models, r.q0, params());
  ASSERT_TRUE(tc) << tc.error().message;
  const double dt = 2e-3;
  TeamCarry::Output o;
  double max_err = 0, max_form = 0;
  int steps = 0;
  for (double t = 0; t < 12.0; t += dt, ++steps) {
    TeamCarry::Input in;
    in.time_s = t, in.dt_s = dt;
    tc->step(in, o);
    ASSERT_EQ(o.ds, 0.0);  // nobody tracked: F = +inf, no scaling
    max_err = std::max(max_err, o.sigma_error), max_form = std::max(max_form, o.formation_error_m);
  }
  std::printf("nobody there: %d steps, max |sigma~| = %.2e, max formation error %.2e m, mode %s\n", steps, max_err,
              max_form, to_string(o.mode));
  EXPECT_EQ(o.mode, TeamCarryMode::kDone);
  EXPECT_LT((o.centroid - Vec3(8.0, 0.0, 1.05)).norm(), 1e-4);
  EXPECT_LT(max_form, 1e-3);  // σ_2 constant: the rigid load (L350)
  EXPECT_LT(max_err, 5e-3);
  // F_min of the Appendix (L461) for k1 = 1, k2 = 1, d_min = 0.5 at this grasp (docs/cells/team_carry.md: 131.02).
  EXPECT_NEAR(tc->f_min(), 131.02, 0.01);
}

// An operator who stands by the path, then walks across it ahead of the team and leaves (exact p_o, ṗ_o: no tracker
// noise). Scaling stops the team in front of the standing operator; the approach makes it switch to the impedance
// mode (Remark 2); σ_r is continuous at t_s and returns to σ_r(t_s); the path resumes and ends at the goal.
TEST(TeamCarry, ScalingThenImpedanceThenReturnToSigmaAtTs) {
  Rig r = rig();
  auto tc = TeamCarry::create(r.models, r.q0, params(30.0));
  ASSERT_TRUE(tc);
  const double dt = 2e-3, Fmin = tc->f_min();
  TeamCarry::Output o;
  double min_F_moving = 1e9, t_s = -1, t_restore = -1, max_step = 0, jump = -1, vjump = -1;
  Vec3 last = Vec3::Zero(), last_v = Vec3::Zero(), c_ts = Vec3::Zero(), c_restore = Vec3::Zero();
  bool have = false, seen_neg_ds = false;
  for (double t = 0; t < 60.0; t += dt) {
    Vec3 p, v;
    operator_at(t, p, v);
    tc->step(human_at(t, dt, p, v), o);
    if (o.ds < -1e-3) seen_neg_ds = true;
    const double step = (o.centroid_r - last).norm();
    if (o.switched_to_impedance && t_s < 0) {
      t_s = t, jump = step, vjump = (o.centroid_rd - last_v).norm(), c_ts = tc->centroid_at_switch();
      EXPECT_EQ(o.scaling_reason, ScalingReason::kReverseMotion);
      EXPECT_LT(last_v.norm(), 1e-3);  // the path had stopped: scaling had no authority left
    } else if (have) {
      max_step = std::max(max_step, step);
    }
    if (o.restored && t_restore < 0) t_restore = t, c_restore = o.centroid_r;
    if (o.mode == TeamCarryMode::kScaling && t_s < 0 && !o.stalled && o.sd_r > 1e-3)
      min_F_moving = std::min(min_F_moving, o.F);
    last = o.centroid_r, last_v = o.centroid_rd, have = true;
  }
  std::printf(
      "operator: F_min %.2f, min F while the path moves %.3f, t_s %.2f s (jump %.2e m, %.2e m/s; max step %.2e m), "
      "restore %.2f s (|sigma_r - sigma_r(t_s)| = %.2e m), final mode %s\n",
      Fmin, min_F_moving, t_s, jump, vjump, max_step, t_restore, (c_restore - c_ts).norm(), to_string(o.mode));
  EXPECT_TRUE(seen_neg_ds);              // Δs dipped below 0 (finding (ii))
  EXPECT_GE(min_F_moving, Fmin - 1e-6);  // finding (i) while the path moves (exact human data)
  ASSERT_GT(t_s, 20.0);                  // the switch comes with the approach, not while standing
  EXPECT_LE(jump, max_step + 1e-9);      // σ_r continuous at t_s (finding (iv))
  EXPECT_LT(vjump, 1e-6);                // and its velocity (Δσ̇(t_s) = σ̇_r(t_s⁻))
  ASSERT_GT(t_restore, t_s);
  EXPECT_LT((c_restore - c_ts).norm(), 3e-3);  // back at σ_r(t_s) (finding (v)), restore tolerances 2 mm
  EXPECT_EQ(o.mode, TeamCarryMode::kDone);
  EXPECT_LT((o.centroid - Vec3(8.0, 0.0, 1.05)).norm(), 1e-3);
}

TEST(TeamCarry, BadHumanInputBrakesThePathAndStepAllocatesNothing) {
  Rig r = rig();
  auto tc = TeamCarry::create(r.models, r.q0, params(30.0));
  ASSERT_TRUE(tc);
  const double dt = 2e-3;
  TeamCarry::Output o;
  const long before = allocation_count();
  double sd_at_bad = -1;
  int modes_seen = 0;
  for (double t = 0; t < 40.0; t += dt) {
    Vec3 p, v;
    operator_at(t, p, v);
    TeamCarry::Input in = human_at(t, dt, p, v);
    if (t > 5.0 && t < 7.0) in.human.p.x() = std::numeric_limits<double>::quiet_NaN();
    if (t > 7.0 && t < 8.0) in.human_stamp_s = t - 1.0;  // stale
    tc->step(in, o);
    if (t > 5.0 && t < 8.0) {
      EXPECT_EQ(o.mode, TeamCarryMode::kHold);
      if (sd_at_bad < 0) sd_at_bad = o.sd_r;
    }
    if (o.mode == TeamCarryMode::kImpedance) modes_seen |= 1;
    for (int i = 0; i < tc->robots(); ++i) ASSERT_TRUE(tc->qdd_r(i).allFinite());
  }
  EXPECT_EQ(allocation_count() - before, 0);
  EXPECT_EQ(modes_seen, 1);  // the allocation count covered the impedance mode too
  EXPECT_GT(sd_at_bad, 0.0);
  EXPECT_LT(o.formation_error_m, 1e-3);
}

TEST(TeamCarry, CreateRefusesBadInput) {
  Rig r = rig();
  TeamCarryParams p = params();
  p.damping_per_s = 0.0;
  EXPECT_FALSE(TeamCarry::create(r.models, r.q0, p));
  std::vector<robot::RobotModel> one(r.models.begin(), r.models.begin() + 1);
  EXPECT_FALSE(TeamCarry::create(one, {r.q0[0]}, params()));
  std::vector<JointVector> bad = r.q0;
  bad[1][3] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(TeamCarry::create(r.models, bad, params()));
}

}  // namespace
}  // namespace cellmate::safety
