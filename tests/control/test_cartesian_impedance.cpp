// The self-tuning Cartesian impedance controller of seed 000 §3.3: eq. (8)'s stiffness shape, eq. (9)'s
// smoothing, eq. (6)'s null-space projector, the closed loop on cellmate's own Panda dynamics (convergence, and
// the Fig. 6 property: deflection F/k_high along û and F/k_low across), safe output on bad input, saturation,
// and no heap allocation in step().
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <limits>

#include "../support/alloc_counter.hpp"
#include "cellmate/control/cartesian_impedance.hpp"
#include "cellmate/control/kdl_terms.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/dynamics.hpp"
#include "cellmate/robot/kinematics.hpp"

using namespace cellmate;
using namespace cellmate::control;
using cellmate::test::allocation_count;

namespace {

const robot::RobotModel& panda() {
  static const robot::RobotModel m = *robot::builtin_robot("panda");
  return m;
}

JointVector panda_ready() {
  JointVector q(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  return q;
}

Vec3 random_unit(Rng& rng) {
  Vec3 v(rng.normal(), rng.normal(), rng.normal());
  return v.normalized();
}

/// The robot: cellmate's own forward dynamics, semi-implicit Euler at 0.1 ms, 10 substeps per 1 kHz control
/// period with the torque held (zero-order hold), an optional constant external force at the tool origin.
struct Plant {
  const robot::RobotModel& m = panda();
  JointVector q = panda_ready();
  JointVector dq = JointVector::Zero(7);
  robot::KinematicsData kin;

  void advance(const JointVector& tau, const Vec3& f_ext, double dt = 1e-3, int substeps = 10) {
    const double h = dt / substeps;
    for (int s = 0; s < substeps; ++s) {
      robot::forward_kinematics(m, q, kin);
      const Jacobian J = robot::tool_jacobian(m, kin);
      Vec6 w = Vec6::Zero();
      w.head<3>() = f_ext;
      const JointVector qdd = robot::forward_dynamics(m, q, dq, tau + J.transpose() * w);
      dq += h * qdd;
      q += h * dq;
    }
  }
  Iso3 tool() const { return robot::tool_pose(m, q); }
};

/// Runs the closed loop for `seconds` holding X_d, with f_ext at the tool; returns the last output.
CartesianImpedance::Output run(CartesianImpedance& c, Plant& plant, CartesianImpedance::Input in, const Vec3& f_ext,
                               double seconds) {
  CartesianImpedance::Output out;
  const int steps = static_cast<int>(std::lround(seconds / in.dt));
  for (int k = 0; k < steps; ++k) {
    in.q = plant.q;
    in.dq = plant.dq;
    c.step(in, out);
    EXPECT_EQ(out.status, ControlStatus::kOk) << to_string(out.reason);
    plant.advance(out.tau, f_ext, in.dt);
  }
  return out;
}

}  // namespace

TEST(CartesianImpedance, DefaultParamsAreValidAndBadOnesRejected) {
  EXPECT_TRUE(CartesianImpedance::validate_params({}).ok());
  CartesianImpedanceParams p;
  p.k_low_N_per_m = -1.0;
  EXPECT_FALSE(CartesianImpedance::validate_params(p).ok());
  p = {};
  p.filter_f = 0.0;
  EXPECT_FALSE(CartesianImpedance::validate_params(p).ok());
  p = {};
  p.max_torque_rate_Nm_per_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(CartesianImpedance::validate_params(p).ok());
  // A controller with invalid parameters holds instead of computing with them.
  CartesianImpedance c(panda(), p);
  CartesianImpedance::Input in;
  in.q = panda_ready();
  in.dq = JointVector::Zero(7);
  in.desired_pose = robot::tool_pose(panda(), in.q);
  CartesianImpedance::Output out;
  c.step(in, out);
  EXPECT_EQ(out.status, ControlStatus::kHold);
  EXPECT_EQ(out.reason, ControlReason::kInvalidParams);
}

// (a) seed 000, eq. (8): K = U Σ_k Uᵀ has û as eigenvector with eigenvalue k_high and k_low on û's orthogonal
// complement, for random û; U is orthonormal, right-handed, first column û.
TEST(CartesianImpedance, Eq8StiffnessHasMotionVectorAsStiffAxis) {
  Rng rng(5);
  for (int t = 0; t < 1000; ++t) {
    const Vec3 u = random_unit(rng);
    const double scale = rng.uniform(0.1, 10.0);  // û need not come normalised
    const Mat3 U = motion_basis(scale * u);
    EXPECT_LT((U.transpose() * U - Mat3::Identity()).norm(), 1e-12);
    EXPECT_NEAR(U.determinant(), 1.0, 1e-12);
    EXPECT_LT((U.col(0) - u).norm(), 1e-12);
    const Mat3 K = directional_matrix(scale * u, 1400.0, 200.0);  // seed 000 §5: k_high, k_low
    EXPECT_LT((K - K.transpose()).norm(), 1e-9);
    EXPECT_LT((K * u - 1400.0 * u).norm(), 1e-9);
    Vec3 v = random_unit(rng);
    v = (v - v.dot(u) * u).normalized();
    EXPECT_LT((K * v - 200.0 * v).norm(), 1e-9);
    // and the closed form low·I + (high − low) ûûᵀ
    EXPECT_LT((K - (200.0 * Mat3::Identity() + 1200.0 * u * u.transpose())).norm(), 1e-9);
  }
}

TEST(CartesianImpedance, FirstStepUsesDesiredImpedanceOfTheMode) {
  const Vec3 u = Vec3(1, 1, 0).normalized();  // seed 000 §5 iteration 1: û at 45° in the box plane
  CartesianImpedance::Input in;
  in.q = panda_ready();
  in.dq = JointVector::Zero(7);
  in.desired_pose = robot::tool_pose(panda(), in.q);
  in.motion_vector = u;
  CartesianImpedance::Output out;
  {
    CartesianImpedance c(panda());
    c.step(in, out);
    const Mat3 Kt = out.stiffness.topLeftCorner<3, 3>();
    EXPECT_LT((Kt * u - 1400.0 * u).norm(), 1e-9);
    EXPECT_LT((Kt * Vec3::UnitZ() - 200.0 * Vec3::UnitZ()).norm(), 1e-9);
    // damping d = 2ζ√(k m), ζ = 1, m = 1 kg
    const Mat3 Dt = out.damping.topLeftCorner<3, 3>();
    EXPECT_NEAR(u.dot(Dt * u), 2.0 * std::sqrt(1400.0), 1e-9);
    EXPECT_NEAR(Vec3::UnitZ().dot(Dt * Vec3::UnitZ()), 2.0 * std::sqrt(200.0), 1e-9);
    EXPECT_LT((out.stiffness.bottomRightCorner<3, 3>() - 30.0 * Mat3::Identity()).norm(), 1e-12);
    const double off_diagonal =
        out.stiffness.topRightCorner<3, 3>().norm() + out.stiffness.bottomLeftCorner<3, 3>().norm();
    EXPECT_LT(off_diagonal, 1e-15);
  }
  {
    // "impedance adaptation off" (seed 000 §5, Fig. 10): stiff along every axis whatever û is.
    CartesianImpedance c(panda());
    in.mode = ImpedanceMode::kStiff;
    c.step(in, out);
    EXPECT_LT((out.stiffness.topLeftCorner<3, 3>() - 1400.0 * Mat3::Identity()).norm(), 1e-9);
  }
}

// (b) seed 000, eq. (9): after û changes, ‖K_c − K^des‖ shrinks by exactly (1 − f) per 1 ms with f = 0.005,
// and by the same factor per millisecond at 2 kHz.
TEST(CartesianImpedance, Eq9ConvergesGeometricallyWithRateFPerMillisecond) {
  for (const double dt : {1e-3, 0.5e-3}) {
    CartesianImpedance c(panda());
    CartesianImpedance::Input in;
    in.dt = dt;
    in.q = panda_ready();
    in.dq = JointVector::Zero(7);
    in.desired_pose = robot::tool_pose(panda(), in.q);
    in.motion_vector = Vec3::UnitX();
    CartesianImpedance::Output out;
    c.step(in, out);
    in.motion_vector = Vec3::UnitY();
    const Mat3 K_des = directional_matrix(Vec3::UnitY(), 1400.0, 200.0);
    const Mat3 D_des = directional_matrix(Vec3::UnitY(), 2.0 * std::sqrt(1400.0), 2.0 * std::sqrt(200.0));
    double prev = (out.stiffness.topLeftCorner<3, 3>() - K_des).norm();
    double prev_d = (out.damping.topLeftCorner<3, 3>() - D_des).norm();
    ASSERT_GT(prev, 1000.0);
    const double per_step = std::pow(1.0 - 0.005, dt / 1e-3);
    const int steps_per_ms = static_cast<int>(std::lround(1e-3 / dt));
    const double start = prev;
    for (int k = 1; k <= 2000 * steps_per_ms; ++k) {
      c.step(in, out);
      const double e = (out.stiffness.topLeftCorner<3, 3>() - K_des).norm();
      const double ed = (out.damping.topLeftCorner<3, 3>() - D_des).norm();
      ASSERT_NEAR(e / prev, per_step, 1e-9) << "step " << k;
      ASSERT_NEAR(ed / prev_d, per_step, 1e-9) << "step " << k;
      prev = e;
      prev_d = ed;
    }
    // 2 s: (0.995)^2000 ≈ 4.4e-5 of the initial gap, at either rate.
    EXPECT_NEAR(prev / start, std::pow(0.995, 2000), 1e-9);
  }
}

TEST(CartesianImpedance, FilterFactorScalesWithPeriod) {
  EXPECT_NEAR(filter_factor(0.005, 1e-3, 1e-3), 0.005, 1e-15);
  EXPECT_NEAR(std::pow(1.0 - filter_factor(0.005, 0.25e-3, 1e-3), 4), 0.995, 1e-12);
  EXPECT_NEAR(1.0 - filter_factor(0.005, 4e-3, 1e-3), std::pow(0.995, 4), 1e-12);
}

TEST(CartesianImpedance, OrientationErrorMatchesLogForSmallAnglesAndIsBounded) {
  Rng rng(3);
  for (int t = 0; t < 200; ++t) {
    const Mat3 Rm = so3_exp(random_unit(rng) * rng.uniform(0.0, 3.0));
    const Vec3 small = random_unit(rng) * 1e-3;
    const Mat3 Rd = so3_exp(small) * Rm;  // rotation `small` (world axes) from R_m to R_d
    EXPECT_LT((orientation_error(Rd, Rm) - small).norm(), 1e-9);
    // sign: the error points the way that rotates R_m towards R_d; its size is 2 sin(θ/2) ≤ 2
    const Vec3 big = random_unit(rng) * rng.uniform(0.0, 3.14);
    const Vec3 e = orientation_error(so3_exp(big) * Rm, Rm);
    EXPECT_NEAR(e.norm(), 2.0 * std::sin(big.norm() / 2.0), 1e-9);
    EXPECT_GT(e.dot(big), 0.0);
  }
  // Quaternion double cover: q and −q are the same rotation; the error does not depend on which Eigen picks.
  const Mat3 R = so3_exp(Vec3(0, 0, 3.1));
  EXPECT_LT(orientation_error(R, R).norm(), 1e-12);
}

// seed 000, eq. (6): (I − J†J) with the Moore–Penrose J† is symmetric, so it equals (I − Jᵀ J†ᵀ), the torque
// null-space projector: J τ_st = 0, i.e. J†ᵀ τ_st = 0 — the null-space torque asks for no end-effector wrench.
TEST(CartesianImpedance, Eq6NullSpaceTorqueProducesNoTaskWrench) {
  Rng rng(11);
  const robot::RobotModel& m = panda();
  int skipped = 0;
  for (int t = 0; t < 200; ++t) {
    CartesianImpedance c(m);
    JointVector qi(7), q(7), dq(7);
    for (int j = 0; j < 7; ++j) {
      qi[j] = rng.uniform(m.joint(j).limits.lower, m.joint(j).limits.upper);
      q[j] = std::clamp(qi[j] + rng.uniform(-0.3, 0.3), m.joint(j).limits.lower, m.joint(j).limits.upper);
      dq[j] = rng.uniform(-1.0, 1.0);
    }
    c.set_nullspace_reference(qi);
    CartesianImpedance::Input in;
    in.q = q;
    in.dq = dq;
    in.desired_pose = robot::tool_pose(m, q);
    CartesianImpedance::Output out;
    c.step(in, out);
    ASSERT_EQ(out.status, ControlStatus::kOk);
    robot::KinematicsData kin;
    robot::forward_kinematics(m, q, kin);
    const MatX J = robot::tool_jacobian(m, kin);
    // Away from singularities (σ_min(J) ≥ 0.05): there the λ² = 1e-9 guard in J† changes nothing visible;
    // near one it bounds J† instead (checked below) and the projector is approximate by design.
    const double sigma_min = Eigen::JacobiSVD<MatX>(J).singularValues().minCoeff();
    if (sigma_min < 0.05) {
      ++skipped;
      continue;
    }
    // Independent pseudo-inverse (SVD), and eq. (6)'s projector as printed, with k_ns = 1, d_ns = 2.
    const MatX Jp = J.completeOrthogonalDecomposition().pseudoInverse();
    const MatX P = MatX::Identity(7, 7) - Jp * J;
    EXPECT_LT((P - P.transpose()).norm(), 1e-9);
    const VecX tau0 = 1.0 * (qi - q) - 2.0 * dq;
    const VecX expected = P * tau0;
    EXPECT_LT((VecX(out.tau_nullspace) - expected).norm(), 1e-6 * (1.0 + tau0.norm()));
    EXPECT_LT((J * VecX(out.tau_nullspace)).norm(), 1e-6 * (1.0 + tau0.norm()));
    EXPECT_LT((Jp.transpose() * VecX(out.tau_nullspace)).norm(), 1e-5 * (1.0 + tau0.norm()));
  }
  EXPECT_LT(skipped, 100);  // most random configurations are tested
  // At a singular posture (Panda stretched up: J loses rank) the command stays finite and bounded.
  CartesianImpedance c(m);
  JointVector q = JointVector::Zero(7);
  q[3] = -0.0698;  // elbow at its limit, almost straight
  c.set_nullspace_reference(JointVector::Constant(7, 0.3));
  CartesianImpedance::Input in;
  in.q = q;
  in.dq = JointVector::Constant(7, 0.1);
  in.desired_pose = robot::tool_pose(m, q);
  CartesianImpedance::Output out;
  c.step(in, out);
  EXPECT_EQ(out.status, ControlStatus::kOk);
  EXPECT_TRUE(out.tau.allFinite());
  EXPECT_LT(out.tau_nullspace.norm(), 10.0);
}

// At the desired pose, at rest and at the null-space reference, the command is exactly g(q) — or nothing
// when the robot compensates gravity itself (Panda FCI).
TEST(CartesianImpedance, GravityCompensationIsAParameter) {
  CartesianImpedance::Input in;
  in.q = panda_ready();
  in.dq = JointVector::Zero(7);
  in.desired_pose = robot::tool_pose(panda(), in.q);
  CartesianImpedance::Output out;
  CartesianImpedance with(panda());
  with.step(in, out);
  EXPECT_LT((out.tau - robot::gravity_torques(panda(), in.q)).norm(), 1e-9);
  CartesianImpedanceParams p;
  p.compensate_gravity = false;
  CartesianImpedance without(panda(), p);
  without.step(in, out);
  EXPECT_LT(out.tau.norm(), 1e-9);
  EXPECT_GT(robot::gravity_torques(panda(), in.q).norm(), 1.0);  // so the two cases differ
}

// A held load the model lacks: load_wrench = (0, 0, m g) must give the torques of a model that carries m at the
// tool point (independent check: the payload's gravity torques from our RNEA), and a NaN load wrench holds.
TEST(CartesianImpedance, LoadWrenchCompensatesAHeldMassLikeAPayload) {
  CartesianImpedance::Input in;
  in.q = panda_ready();
  in.dq = JointVector::Zero(7);
  in.desired_pose = robot::tool_pose(panda(), in.q);
  const double m = 0.15, g = 9.81;  // a motor shell of box_filling.yaml
  in.load_wrench << 0, 0, m * g, 0, 0, 0;
  CartesianImpedance c(panda());
  CartesianImpedance::Output out;
  c.step(in, out);
  ASSERT_EQ(out.status, ControlStatus::kOk);
  // The point mass at the tool point, in the last link's frame (with_payload's frame; tool() is link n → TCP).
  robot::Inertial load;
  load.mass = m;
  load.com = panda().tool().translation();
  const robot::RobotModel loaded = panda().with_payload(load);
  const JointVector g_loaded = robot::gravity_torques(loaded, in.q);
  EXPECT_LT((out.tau - g_loaded).norm(), 1e-6) << (out.tau - g_loaded).transpose();
  EXPECT_GT((g_loaded - robot::gravity_torques(panda(), in.q)).norm(), 0.1);  // so the two cases differ
  in.load_wrench[2] = std::numeric_limits<double>::quiet_NaN();
  c.step(in, out);
  EXPECT_EQ(out.status, ControlStatus::kHold);
  EXPECT_EQ(out.reason, ControlReason::kNonFiniteInput);
}

// (c) The closed loop on our own dynamics: a reachable target pose 6 cm and 0.15 rad away is reached to < 1 mm.
TEST(CartesianImpedance, ClosedLoopConvergesToReachableTarget) {
  Plant plant;
  JointVector q_target = panda_ready();
  q_target[0] += 0.15;
  q_target[1] += 0.10;
  q_target[3] += 0.10;
  q_target[5] -= 0.10;
  const Iso3 target = robot::tool_pose(panda(), q_target);
  ASSERT_GT((target.translation() - plant.tool().translation()).norm(), 0.05);
  CartesianImpedance c(panda());
  CartesianImpedance::Input in;
  in.desired_pose = target;
  const auto out = run(c, plant, in, Vec3::Zero(), 5.0);
  const Iso3 X = plant.tool();
  std::printf("  after 5 s: position error %.3g m, orientation error %.3g rad\n",
              (X.translation() - target.translation()).norm(),
              so3_log(target.linear() * X.linear().transpose()).norm());
  EXPECT_LT((X.translation() - target.translation()).norm(), 1e-3);
  EXPECT_LT(so3_log(target.linear() * X.linear().transpose()).norm(), 1e-3);
  EXPECT_LT(plant.dq.norm(), 1e-2);
  EXPECT_TRUE(out.tau.allFinite());
}

// (c) seed 000 Fig. 6: stiff along the motion vector, compliant across. A constant 10 N at the tool along û
// deflects it by F/k_high = 7.1 mm, across û by F/k_low = 50 mm. Exact at rest in statics (J†ᵀτ_st = 0, see
// above); tolerance 0.5 % of the expected deflection for what is left of the transient after 6 s.
TEST(CartesianImpedance, SteadyStateDeflectionIsForceOverStiffness) {
  const Vec3 u = Vec3(1.0, 1.0, 0.0).normalized();
  const Vec3 across = Vec3(-1.0, 1.0, 0.0).normalized();
  const double F = 10.0;
  for (const auto& [dir, k] : {std::pair{u, 1400.0}, std::pair{across, 200.0}, std::pair{Vec3(Vec3::UnitZ()), 200.0}}) {
    Plant plant;
    const Iso3 Xd = plant.tool();
    CartesianImpedance c(panda());
    CartesianImpedance::Input in;
    in.desired_pose = Xd;
    in.motion_vector = u;
    run(c, plant, in, F * dir, 6.0);
    const Vec3 delta = plant.tool().translation() - Xd.translation();
    const Vec3 expected = (F / k) * dir;
    std::printf("  10 N along (%.3f %.3f %.3f): deflection %.4f mm (F/k = %.4f mm), off-axis %.4f mm\n", dir.x(),
                dir.y(), dir.z(), 1e3 * delta.dot(dir), 1e3 * F / k, 1e3 * (delta - delta.dot(dir) * dir).norm());
    EXPECT_LT((delta - expected).norm(), 0.005 * expected.norm()) << "k = " << k << ", delta = " << delta.transpose();
  }
  // The comparison controller (adaptation off) is stiff across û too: 10 N across gives 7.1 mm, not 50.
  Plant plant;
  const Iso3 Xd = plant.tool();
  CartesianImpedance c(panda());
  CartesianImpedance::Input in;
  in.desired_pose = Xd;
  in.motion_vector = u;
  in.mode = ImpedanceMode::kStiff;
  run(c, plant, in, F * across, 6.0);
  const Vec3 delta = plant.tool().translation() - Xd.translation();
  EXPECT_LT((delta - (F / 1400.0) * across).norm(), 0.005 * F / 1400.0);
}

// (d) NaN/Inf or flagged input: a safe, finite hold command with the reason.
TEST(CartesianImpedance, BadInputGivesSafeHoldWithReason) {
  CartesianImpedance c(panda());
  CartesianImpedance::Input in;
  in.q = panda_ready();
  in.dq = JointVector::Zero(7);
  in.desired_pose = robot::tool_pose(panda(), in.q);
  CartesianImpedance::Output out;
  c.step(in, out);
  ASSERT_EQ(out.status, ControlStatus::kOk);
  const JointVector g = robot::gravity_torques(panda(), in.q);

  auto expect_hold = [&](CartesianImpedance::Input bad, ControlReason reason) {
    c.step(bad, out);
    EXPECT_EQ(out.status, ControlStatus::kHold);
    EXPECT_EQ(out.reason, reason) << to_string(out.reason);
    EXPECT_TRUE(out.tau.allFinite());
    EXPECT_EQ(out.tau.size(), 7);
    // the hold is gravity compensation at the last good q (q̇ = 0 here: no damping term)
    if (bad.dq.size() == 7 && bad.dq.allFinite()) {
      EXPECT_LT((out.tau - g + 2.0 * bad.dq).norm(), 1e-9);
    }
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  auto bad = in;
  bad.q[3] = nan;
  expect_hold(bad, ControlReason::kNonFiniteInput);
  bad = in;
  bad.dq[1] = inf;
  expect_hold(bad, ControlReason::kNonFiniteInput);
  bad = in;
  bad.desired_pose.translation().x() = nan;
  expect_hold(bad, ControlReason::kNonFiniteInput);
  bad = in;
  bad.desired_twist[4] = inf;
  expect_hold(bad, ControlReason::kNonFiniteInput);
  bad = in;
  bad.motion_vector = Vec3(nan, 0, 0);
  expect_hold(bad, ControlReason::kNonFiniteInput);
  bad = in;
  bad.motion_vector = Vec3::Zero();
  expect_hold(bad, ControlReason::kBadMotionVector);
  bad = in;
  bad.valid = false;  // stale: the caller's judgement
  expect_hold(bad, ControlReason::kInputNotValid);
  bad = in;
  bad.q = JointVector::Zero(6);
  expect_hold(bad, ControlReason::kSizeMismatch);
  bad = in;
  bad.dt = 0.0;
  expect_hold(bad, ControlReason::kBadPeriod);
  bad = in;
  bad.dq = JointVector::Constant(7, 0.1);
  bad.dq[0] = 0.1;
  bad.valid = false;
  expect_hold(bad, ControlReason::kInputNotValid);  // with joint damping −2 q̇
  // model terms from the caller of the wrong size
  ModelTerms terms;
  c.compute_terms(in.q, in.dq, terms);
  terms.gravity = JointVector::Zero(6);
  c.step(in, terms, out);
  EXPECT_EQ(out.status, ControlStatus::kHold);
  EXPECT_EQ(out.reason, ControlReason::kBadModelTerms);
  EXPECT_TRUE(out.tau.allFinite());
  // and back to normal
  c.step(in, out);
  EXPECT_EQ(out.status, ControlStatus::kOk);
}

TEST(CartesianImpedance, TorqueAndTorqueRateAreSaturated) {
  CartesianImpedance c(panda());
  CartesianImpedance::Input in;
  in.q = panda_ready();
  in.dq = JointVector::Zero(7);
  in.desired_pose = robot::tool_pose(panda(), in.q);
  CartesianImpedance::Output out;
  c.step(in, out);
  JointVector prev = out.tau;
  in.desired_pose.translation() += Vec3(0.5, -0.5, 0.3);  // 1400 N/m × 0.76 m ≈ 1 kN: far beyond the limits
  bool rate = false, sat = false;
  const JointVector limit = panda().effort_limits();
  for (int k = 0; k < 200; ++k) {
    c.step(in, out);
    EXPECT_LE((out.tau - prev).cwiseAbs().maxCoeff(), 1.0 + 1e-12);  // 1 N·m per 1 ms
    EXPECT_TRUE((out.tau.cwiseAbs().array() <= limit.array() + 1e-12).all());
    rate = rate || out.rate_limited;
    sat = sat || out.torque_saturated;
    prev = out.tau;
  }
  EXPECT_TRUE(rate);
  EXPECT_TRUE(sat);
}

// (e) No heap allocation in step(), across mode and û changes, bad input and the ModelTerms overload.
TEST(CartesianImpedance, StepDoesNotAllocate) {
  CartesianImpedance c(panda());
  CartesianImpedance::Input in;
  in.q = panda_ready();
  in.dq = JointVector::Constant(7, 0.05);
  in.desired_pose = robot::tool_pose(panda(), in.q);
  CartesianImpedance::Output out;
  ModelTerms terms;
  c.step(in, out);  // outputs sized once
  const long before = allocation_count();
  double sink = 0.0;
  for (int k = 0; k < 3000; ++k) {
    in.q[0] += 1e-5;
    in.motion_vector = (k % 500 < 250) ? std::optional<Vec3>(Vec3(1, 1, 0)) : std::nullopt;
    in.mode = (k % 1000 < 900) ? ImpedanceMode::kAdaptive : ImpedanceMode::kStiff;
    in.valid = k % 700 != 0;
    if (k == 1234) in.q[2] = std::numeric_limits<double>::quiet_NaN();
    if (k == 1235) in.q[2] = 0.0;
    if (k % 2 == 0) {
      c.step(in, out);
    } else {
      c.compute_terms(in.q, in.dq, terms);
      c.step(in, terms, out);
    }
    sink += out.tau[0];
  }
  EXPECT_EQ(allocation_count() - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

// The ModelTerms overload with KDL's terms gives the same command as cellmate's own dynamics (the peer of
// `cellmate bench control` computes the same thing).
TEST(CartesianImpedance, KdlTermsGiveTheSameCommand) {
  Rng rng(21);
  const robot::RobotModel& m = panda();
  KdlModelTerms kdl(m);
  for (int t = 0; t < 50; ++t) {
    JointVector q(7), dq(7);
    for (int j = 0; j < 7; ++j) {
      q[j] = rng.uniform(std::max(m.joint(j).limits.lower, -2.5), std::min(m.joint(j).limits.upper, 2.5));
      dq[j] = rng.uniform(-1.0, 1.0);
    }
    CartesianImpedance::Input in;
    in.q = q;
    in.dq = dq;
    in.desired_pose = robot::tool_pose(m, q) * pose_from_xyz_rpy(Vec3(0.01, -0.02, 0.01), Vec3(0.05, 0.0, -0.05));
    in.motion_vector = random_unit(rng);
    CartesianImpedance own(m), peer(m);
    CartesianImpedance::Output a, b;
    own.step(in, a);
    ModelTerms terms;
    ASSERT_TRUE(kdl.compute(q, dq, terms));
    peer.step(in, terms, b);
    ASSERT_EQ(b.status, ControlStatus::kOk);
    EXPECT_LT((a.tau - b.tau).norm(), 1e-8 * (1.0 + a.tau.norm()));
  }
}
