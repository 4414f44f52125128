// Seed 004 §6 and §4.3 (cellmate/control/admittance.hpp): the wrench from joint torques on the LWR IV, eqs. (15)–(16)
// and their dual, the deadband of eq. (17), the admittance of eq. (19) (closed form, stability alone and coupled
// to a delayed spring), the reading of eq. (22), waypoint sequencing, the 0.25 m/s TCP limit, bad input, and no heap
// allocation in any per-cycle call.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/control/admittance.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/dynamics.hpp"
#include "cellmate/robot/kinematics.hpp"

using namespace cellmate;
using namespace cellmate::control;
using cellmate::test::allocation_count;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const robot::RobotModel& lwr() {
  static const robot::RobotModel m = *robot::builtin_robot("lwr4");
  return m;
}

JointVector lwr_q() {
  JointVector q(7);
  q << 0.3, 0.6, 0.1, -1.2, 0.2, 0.8, 0.1;
  return q;
}

Iso3 pose(const Vec3& t, const Vec3& rotvec) {
  Iso3 T = Iso3::Identity();
  if (rotvec.norm() > 0) T.linear() = AngleAxis(rotvec.norm(), rotvec.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

}  // namespace

TEST(WrenchEstimator, RecoversAKnownWrenchFromJointTorques) {
  const auto& m = lwr();
  const JointVector q = lwr_q();
  JointVector dq(7);
  dq << 0.1, -0.2, 0.05, 0.1, -0.1, 0.2, 0.3;
  robot::KinematicsData kd;
  robot::forward_kinematics(m, q, kd);
  const Jacobian J = robot::tool_jacobian(m, kd);
  const Vec6 B_h = (Vec6() << 12.0, -7.0, 30.0, 1.5, -2.0, 0.7).finished();
  WrenchEstimator::Input in;
  in.q = q;
  in.dq = dq;
  in.tau_measured = robot::gravity_torques(m, q) + robot::coriolis_torques(m, q, dq) + J.transpose() * B_h;
  WrenchEstimator::Output out;
  WrenchEstimatorParams p;
  p.average_window = 1;
  p.pinv_damping = 1e-6;
  WrenchEstimator est(m, p);
  est.step(in, out);
  ASSERT_EQ(out.status, AdmittanceStatus::kOk);
  EXPECT_LT((out.B_h_E - B_h).norm(), 1e-6 * B_h.norm());
  const Mat3 Rt = kd.world_T_tool.linear().transpose();
  EXPECT_LT((out.E_h_E.head<3>() - Rt * B_h.head<3>()).norm(), 1e-6);
  EXPECT_LT((out.E_h_E.tail<3>() - Rt * B_h.tail<3>()).norm(), 1e-6);
  // The default damping (λ = 1e-3 m) biases it by less than 0.1 %.
  WrenchEstimator est2(m);
  est2.step(in, out);
  EXPECT_LT((out.B_h_E - B_h).norm(), 1e-3 * B_h.norm());
  // The caller's model torques instead of cellmate's: the same.
  in.tau_model = robot::gravity_torques(m, q) + robot::coriolis_torques(m, q, dq);
  est.step(in, out);
  EXPECT_LT((out.B_h_E - B_h).norm(), 1e-6 * B_h.norm());
}

TEST(WrenchEstimator, AveragesFourSamplesAndEmptiesTheWindowOnBadInput) {
  // seed 004 L385: the FRI wrench averaged over a window of 4 samples.
  const auto& m = lwr();
  const JointVector q = lwr_q();
  robot::KinematicsData kd;
  robot::forward_kinematics(m, q, kd);
  const Jacobian J = robot::tool_jacobian(m, kd);
  WrenchEstimatorParams p;
  p.pinv_damping = 0.0;
  WrenchEstimator est(m, p);
  WrenchEstimator::Input in;
  in.q = q;
  WrenchEstimator::Output out;
  const double fz[] = {4.0, 8.0, 12.0, 16.0, 20.0};
  const Vec3 z_E = kd.world_T_tool.linear().transpose().col(2);  // base z in E axes
  for (int k = 0; k < 5; ++k) {
    Vec6 h = Vec6::Zero();
    h[2] = fz[k];
    in.tau_measured = robot::gravity_torques(m, q) + J.transpose() * h;
    est.step(in, out);
    EXPECT_EQ(out.samples, std::min(k + 1, 4));
    EXPECT_EQ(out.reason, k < 3 ? AdmittanceReason::kWindowFilling : AdmittanceReason::kNone);
  }
  // The last four: (8 + 12 + 16 + 20) / 4 = 14 N along base z.
  EXPECT_NEAR(out.E_h_E.head<3>().dot(z_E), 14.0, 1e-6);
  in.tau_measured[3] = kNaN;
  est.step(in, out);
  EXPECT_EQ(out.status, AdmittanceStatus::kZero);
  EXPECT_EQ(out.reason, AdmittanceReason::kNonFiniteInput);
  EXPECT_EQ(out.E_h_E, Vec6::Zero());
  in.tau_measured = robot::gravity_torques(m, q);
  est.step(in, out);
  EXPECT_EQ(out.samples, 1);  // restarted
  in.q.resize(6);
  est.step(in, out);
  EXPECT_EQ(out.reason, AdmittanceReason::kSizeMismatch);
  in.q = q;
  in.valid = false;
  est.step(in, out);
  EXPECT_EQ(out.reason, AdmittanceReason::kInputNotValid);
  EXPECT_FALSE(WrenchEstimator::validate_params({0, 1e-3}).ok());
}

TEST(Admittance, WrenchTransformIsEq16AndItsDualPreservesPower) {
  // Eq. (16): the force in S axes and the moment about S of a force applied at E.
  Rng rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Iso3 S_T_E = pose(Vec3(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)),
                            Vec3(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-2, 2)));
    const Iso3 B_T_S = pose(Vec3(-0.432, -0.421, 0.448), Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), 0.3));
    Vec6 E_h;
    for (int i = 0; i < 6; ++i) E_h[i] = rng.uniform(-20, 20);
    const Vec6 S_h = wrench_transform(S_T_E) * E_h;
    const Mat3 R = S_T_E.linear();
    EXPECT_LT((S_h.head<3>() - R * E_h.head<3>()).norm(), 1e-12);
    EXPECT_LT((S_h.tail<3>() - (S_T_E.translation().cross(R * E_h.head<3>()) + R * E_h.tail<3>())).norm(), 1e-12);
    // Dual: h_S · Δp_S = h_E · Δp_E (E axes), Δp_E from the base-frame displacement the IK controller gets.
    Vec6 S_dp;
    for (int i = 0; i < 6; ++i) S_dp[i] = rng.uniform(-0.01, 0.01);
    const Vec6 B_dp = support_to_base_displacement(B_T_S, S_T_E, S_dp);
    const Mat3 B_R_E = B_T_S.linear() * R;
    Vec6 E_dp;
    E_dp.head<3>() = B_R_E.transpose() * B_dp.head<3>();
    E_dp.tail<3>() = B_R_E.transpose() * B_dp.tail<3>();
    EXPECT_NEAR(S_h.dot(S_dp), E_h.dot(E_dp), 1e-12);
    // A pure small rotation about S moves E as a rigid body turning about S.
    Vec6 rot = Vec6::Zero();
    rot.tail<3>() = Vec3(0, 0, 1e-6);
    const Vec6 B_rot = support_to_base_displacement(B_T_S, S_T_E, rot);
    const Vec3 moved = (B_T_S * pose(Vec3::Zero(), rot.tail<3>()) * S_T_E).translation();
    EXPECT_LT((B_rot.head<3>() - (moved - (B_T_S * S_T_E).translation())).norm(), 1e-11);
  }
}

TEST(Admittance, DeadbandIsEq17) {
  // seed 004 L311, L397: h_m = [8 8 8 3 3 3].
  const Vec6 hm = AdmittanceParams{}.deadband;
  EXPECT_EQ(hm, (Vec6() << 8, 8, 8, 3, 3, 3).finished());
  const Vec6 h = (Vec6() << 10, -10, 5, 4, -2.5, -3.5).finished();
  const Vec6 expected = (Vec6() << 2, -2, 0, 1, 0, -0.5).finished();
  EXPECT_LT((deadband(h, hm) - expected).norm(), 1e-15);
  EXPECT_EQ(deadband((Vec6() << 8, -8, 0, 3, -3, 0).finished(), hm), Vec6::Zero());
}

TEST(Admittance, StepResponseIsEq19InClosedForm) {
  // A constant 18 N along S x: h_adm = 10 N; Δp_k = (h/k)(1 − a^k), a = b/(Δt k + b) = 5/(0.02·250 + 5) = 0.5.
  SupportAdmittance adm(Iso3::Identity());
  SupportAdmittance::Input in;
  in.B_T_E = pose(Vec3(0.3, 0.0, 0.0), Vec3::Zero());  // on S's x axis: the x force has no moment about S
  in.E_h_E[0] = 18.0;
  SupportAdmittance::Output out;
  double prev = 0.0;
  for (int k = 1; k <= 30; ++k) {
    adm.step(in, out);
    ASSERT_EQ(out.status, AdmittanceStatus::kOk);
    const double expected = 10.0 / 250.0 * (1.0 - std::pow(0.5, k));
    EXPECT_NEAR(out.S_dp[0], expected, 1e-14) << k;
    EXPECT_GT(out.S_dp[0], prev);  // monotone: no overshoot
    prev = out.S_dp[0];
  }
  EXPECT_NEAR(out.S_dp[0], 0.04, 1e-9);  // static gain 1/k
  EXPECT_NEAR(out.h_adm[0], 10.0, 1e-12);
  // The other axes untouched; S = B here, so the base displacement of E is the same translation.
  EXPECT_NEAR(out.B_dp_E[0], 0.04, 1e-9);
  EXPECT_NEAR(out.S_dp.tail<5>().norm(), 0.0, 1e-15);
}

TEST(Admittance, Eq22ReadingGivesSection83sOrderOfMagnitude) {
  // seed 004 L399 (eq. (22)) read with the units of the two lines swapped: b/k = Δt for the forces, 17.6 ms for
  // the moments; 8 N above the deadband → 32 mm (x, y), 16 mm (z); 1 N·m above it → 5.9 mrad (L447: ~0.02 rad).
  const AdmittanceParams p;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(p.damping[i] / p.stiffness[i], 0.02, 1e-15);
  for (int i = 3; i < 6; ++i) EXPECT_NEAR(p.damping[i] / p.stiffness[i], 3.0 / 170.0, 1e-15);
  EXPECT_NEAR(8.0 / p.stiffness[0], 0.032, 1e-12);
  EXPECT_NEAR(8.0 / p.stiffness[2], 0.016, 1e-12);
  EXPECT_NEAR(1.0 / p.stiffness[3], 0.00588, 1e-5);
  // The literal units (k = 2.5e5 N/m, b = 0.005 N·s/m): 70 N (τ_s, L420) moves the tool 0.25 mm — no visible
  // correction; the pole b/(Δt k + b) ≈ 1e-6: pure spring, no "response time" to tune (L337).
  SupportAdmittance literal(
      Iso3::Identity(),
      AdmittanceParams{0.02, p.deadband, (Vec6() << 2.5e5, 2.5e5, 5e5, 1.7e5, 1.7e5, 1.7e5).finished(),
                       (Vec6() << 0.005, 0.005, 0.01, 0.003, 0.003, 0.003).finished(), 0.05, 0.2});
  EXPECT_LT(literal.poles().maxCoeff(), 1e-5);
  // … and its response to 70 N along x (62 N past the deadband): 0.25 mm.
  SupportAdmittance::Input in;
  in.B_T_E = pose(Vec3(0.3, 0.0, 0.0), Vec3::Zero());
  in.E_h_E[0] = 70.0;
  SupportAdmittance::Output out;
  for (int k = 0; k < 5; ++k) literal.step(in, out);
  EXPECT_NEAR(out.S_dp[0], 62.0 / 2.5e5, 1e-9);
}

TEST(Admittance, DiscretisationIsStableAloneAndAgainstADelayedSpringBelowItsBound) {
  // Alone: the pole a = b/(Δt k + b) ∈ [0, 1) for every k > 0, b ≥ 0, Δt > 0.
  Rng rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    AdmittanceParams p;
    p.dt_s = rng.uniform(1e-4, 0.1);
    for (int i = 0; i < 6; ++i)
      p.stiffness[i] = std::exp(rng.uniform(-3, 12)), p.damping[i] = std::exp(rng.uniform(-8, 6));
    SupportAdmittance a(Iso3::Identity(), p);
    EXPECT_GE(a.poles().minCoeff(), 0.0);
    EXPECT_LT(a.poles().maxCoeff(), 1.0);
  }
  // Defaults: a = 0.5 (forces), 3/(3.4 + 3) = 0.469 (moments); bound k + 2b/Δt = 750, 750, 1500, 470.
  SupportAdmittance def(Iso3::Identity());
  EXPECT_NEAR(def.poles()[0], 0.5, 1e-15);
  EXPECT_NEAR(def.poles()[3], 3.0 / 6.4, 1e-15);
  EXPECT_NEAR(def.max_environment_stiffness()[0], 750.0, 1e-12);
  EXPECT_NEAR(def.max_environment_stiffness()[2], 1500.0, 1e-12);
  EXPECT_NEAR(def.max_environment_stiffness()[3], 470.0, 1e-12);
  // Coupled: a spring k_e that answers the previous cycle's displacement, h_k = h0 − k_e Δp_{k−1} (no deadband,
  // wide bounds). Below the bound it settles at h0/(k + k_e); above it the loop diverges.
  auto run = [](double ratio, int axis) {
    AdmittanceParams p;
    p.deadband.setZero();
    p.max_translation_m = p.max_rotation_rad = 1e9;
    SupportAdmittance a(Iso3::Identity(), p);
    const double ke = ratio * a.max_environment_stiffness()[axis];
    SupportAdmittance::Input in;
    SupportAdmittance::Output out;
    double x = 0.0;
    for (int k = 0; k < 400; ++k) {
      in.E_h_E.setZero();
      const double h = 5.0 - ke * x;
      in.E_h_E[axis] = h;  // E at S, same axes: E's wrench is S's
      a.step(in, out);
      x = out.S_dp[axis];
    }
    return std::pair<double, double>(x, 5.0 / (p.stiffness[axis] + ke));
  };
  for (int axis : {0, 2, 3}) {
    const auto [x_ok, x_eq] = run(0.9, axis);
    EXPECT_NEAR(x_ok, x_eq, 1e-9 * std::abs(x_eq)) << axis;
    const auto [x_bad, unused] = run(1.1, axis);
    EXPECT_GT(std::abs(x_bad), 1e3) << axis;
  }
}

TEST(Admittance, BadInputDisabledAndSaturation) {
  SupportAdmittance adm(pose(Vec3(-0.432, -0.421, 0.448), Vec3(0, 0, 0.4)));
  SupportAdmittance::Input in;
  in.B_T_E = pose(Vec3(-0.3, -0.3, 0.5), Vec3(0.1, 0.2, 0.0));
  in.E_h_E << 30, -20, 15, 4, 5, -6;
  SupportAdmittance::Output out;
  adm.step(in, out);
  ASSERT_EQ(out.status, AdmittanceStatus::kOk);
  EXPECT_GT(adm.state().norm(), 0.0);
  in.E_h_E[4] = kNaN;
  adm.step(in, out);
  EXPECT_EQ(out.status, AdmittanceStatus::kZero);
  EXPECT_EQ(out.reason, AdmittanceReason::kNonFiniteInput);
  EXPECT_EQ(out.B_dp_E, Vec6::Zero());
  EXPECT_EQ(adm.state(), Vec6::Zero());
  in.E_h_E[4] = 5;
  in.B_T_E.translation()[0] = std::numeric_limits<double>::infinity();
  adm.step(in, out);
  EXPECT_EQ(out.reason, AdmittanceReason::kNonFiniteInput);
  in.B_T_E = pose(Vec3(-0.3, -0.3, 0.5), Vec3(0.1, 0.2, 0.0));
  in.valid = false;
  adm.step(in, out);
  EXPECT_EQ(out.reason, AdmittanceReason::kInputNotValid);
  in.valid = true;
  in.enabled = false;
  adm.step(in, out);
  EXPECT_EQ(out.reason, AdmittanceReason::kDisabled);
  EXPECT_EQ(out.B_dp_E, Vec6::Zero());
  EXPECT_GT(out.S_h_E.norm(), 10.0);  // still reported for the wrench tests
  // Saturation: 500 N for long → |δt| = 0.05 m, no wind-up (one cycle of zero force starts coming back at once).
  in.enabled = true;
  in.E_h_E << 500, 0, 0, 0, 0, 0;
  for (int k = 0; k < 50; ++k) adm.step(in, out);
  EXPECT_TRUE(out.saturated);
  EXPECT_EQ(out.reason, AdmittanceReason::kSaturated);
  EXPECT_NEAR(out.S_dp.head<3>().norm(), 0.05, 1e-12);
  in.E_h_E.setZero();
  adm.step(in, out);
  EXPECT_LT(out.S_dp.head<3>().norm(), 0.05 * 0.51);
  EXPECT_FALSE(adm.set_gains(Vec6::Zero(), Vec6::Ones()));
  EXPECT_TRUE(adm.set_gains(Vec6::Constant(100), Vec6::Constant(2)));
  EXPECT_FALSE(SupportAdmittance::validate_params(AdmittanceParams{0.0}).ok());
}

TEST(WaypointSequencer, AdvancesWithinDeltaOnTheCorrectedOrTheSeedMetric) {
  std::vector<JointVector> w(3, JointVector::Zero(7));
  w[1][0] = 0.1;
  w[2][0] = 0.2;
  auto seq = WaypointSequencer::create(w);
  ASSERT_TRUE(seq.ok());
  WaypointSequencer::Input in;
  WaypointSequencer::Output out;
  in.q_measured = JointVector::Zero(7);
  in.q_measured[0] = 0.005;  // within δ = 0.01 of q_0
  seq->step(in, out);
  EXPECT_EQ(out.status, SequencerStatus::kAdvanced);
  EXPECT_EQ(out.index, 1);
  seq->step(in, out);  // 0.095 from q_1
  EXPECT_EQ(out.status, SequencerStatus::kTracking);
  // With Δq = 0.02 rad on joint 2 (§8.3, L447) the robot sits at q_1 + Δq: the corrected metric advances, the
  // seed's literal ‖q_i − q̂‖ < δ (L197) stalls.
  in.dq = JointVector::Zero(7);
  in.dq[1] = 0.02;
  in.q_measured = w[1] + in.dq;
  auto literal = WaypointSequencer::create(w, {0.01, SequencingMetric::kSeed});
  literal->jump_to(1);
  literal->step(in, out);
  EXPECT_EQ(out.status, SequencerStatus::kTracking);
  EXPECT_NEAR(out.error, 0.02, 1e-15);
  seq->step(in, out);
  EXPECT_EQ(out.status, SequencerStatus::kAdvanced);
  EXPECT_NEAR(out.q_ref[1], 0.02, 1e-15);
  EXPECT_NEAR(out.q_ref[0], 0.2, 1e-15);
  in.q_measured = w[2] + in.dq;
  seq->step(in, out);
  EXPECT_TRUE(out.finished);
  EXPECT_EQ(out.status, SequencerStatus::kFinished);
  in.q_measured[3] = kNaN;
  seq->step(in, out);
  EXPECT_EQ(out.status, SequencerStatus::kInvalid);
  EXPECT_EQ(out.q_ref, w[2]);
  seq->jump_to(99);
  EXPECT_EQ(seq->index(), 2);
  EXPECT_FALSE(WaypointSequencer::create({}).ok());
  EXPECT_FALSE(WaypointSequencer::create({JointVector::Zero(7), JointVector::Zero(6)}).ok());
}

TEST(TcpSpeed, LimiterKeepsTheToolUnderQuarterMetrePerSecond) {
  // seed 004 L114, requirement 4: TCP speed ≤ 0.25 m/s.
  const auto& m = lwr();
  robot::KinematicsData kd;
  TcpSpeedLimit lim;
  const JointVector q0 = lwr_q();
  Rng rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    JointVector q1 = q0;
    for (int j = 0; j < 7; ++j) q1[j] += rng.uniform(-0.2, 0.2);
    limit_tcp_speed(m, q0, q1, 0.02, kCollaborativeTcpSpeed_m_per_s, kd, lim);
    ASSERT_TRUE(lim.valid);
    const double chord = (robot::tool_pose(m, lim.q).translation() - robot::tool_pose(m, q0).translation()).norm();
    EXPECT_LE(chord / 0.02, 0.25 + 1e-12);
    EXPECT_NEAR(chord / 0.02, lim.speed_out, 1e-9);
    if (lim.limited) {
      EXPECT_GT(lim.speed_in, 0.25);
      EXPECT_GT(lim.speed_out, 0.24);  // not over-braked
    } else {
      EXPECT_EQ(lim.q, q1);
    }
  }
  JointVector q1 = q0;
  q1[0] += 1e-3;  // a few mm per 20 ms: untouched
  limit_tcp_speed(m, q0, q1, 0.02, 0.25, kd, lim);
  EXPECT_FALSE(lim.limited);
  q1[0] = kNaN;
  limit_tcp_speed(m, q0, q1, 0.02, 0.25, kd, lim);
  EXPECT_FALSE(lim.valid);
  EXPECT_EQ(lim.q, q0);
  // tcp_speed = ‖J_v q̇‖ against a finite difference.
  JointVector dq(7);
  dq << 0.2, -0.1, 0.3, 0.1, -0.2, 0.1, 0.4;
  const double h = 1e-6;
  const double fd = (robot::tool_pose(m, JointVector(q0 + h * dq)).translation() -
                     robot::tool_pose(m, JointVector(q0 - h * dq)).translation())
                        .norm() /
                    (2 * h);
  EXPECT_NEAR(tcp_speed(m, q0, dq, kd), fd, 1e-6);
  EXPECT_TRUE(std::isnan(tcp_speed(m, q0, JointVector::Constant(7, kNaN), kd)));
}

TEST(Admittance, PerCycleCallsAllocateNothing) {
  const auto& m = lwr();
  WrenchEstimator est(m);
  SupportAdmittance adm(pose(Vec3(-0.432, -0.421, 0.448), Vec3(0, 0, 0.4)));
  std::vector<JointVector> w(50, lwr_q());
  auto seq = WaypointSequencer::create(w);
  WrenchEstimator::Input ein;
  ein.q = lwr_q();
  ein.dq = JointVector::Constant(7, 0.05);
  ein.tau_measured = robot::gravity_torques(m, ein.q) + JointVector::Constant(7, 2.0);
  WrenchEstimator::Output eout;
  SupportAdmittance::Input ain;
  SupportAdmittance::Output aout;
  WaypointSequencer::Input sin;
  sin.q_measured = lwr_q();
  sin.dq = JointVector::Zero(7);
  WaypointSequencer::Output sout;
  robot::KinematicsData kd;
  TcpSpeedLimit lim;
  JointVector q_next = lwr_q();
  q_next[0] += 0.1;
  est.step(ein, eout);  // warm-up (nothing should be lazily allocated anyway)
  const long before = allocation_count();
  for (int k = 0; k < 200; ++k) {
    ein.tau_measured[k % 7] += (k % 2 ? 1.0 : -1.0);
    if (k == 100) ein.tau_measured[2] = kNaN;
    if (k == 101) ein.tau_measured[2] = 0.0;
    est.step(ein, eout);
    ain.B_T_E = eout.B_T_E;
    ain.E_h_E = eout.E_h_E;
    adm.step(ain, aout);
    seq->step(sin, sout);
    limit_tcp_speed(m, lwr_q(), q_next, 0.02, 0.25, kd, lim);
  }
  EXPECT_EQ(allocation_count() - before, 0);
}
