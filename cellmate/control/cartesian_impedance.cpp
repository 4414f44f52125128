#include "cellmate/control/cartesian_impedance.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <string>

#include "cellmate/robot/dynamics.hpp"

namespace cellmate::control {

const char* to_string(ControlStatus s) noexcept {
  switch (s) {
    case ControlStatus::kOk:
      return "ok";
    case ControlStatus::kHold:
      return "hold";
  }
  return "?";
}

const char* to_string(ControlReason r) noexcept {
  switch (r) {
    case ControlReason::kNone:
      return "none";
    case ControlReason::kInputNotValid:
      return "input not valid (stale or missing)";
    case ControlReason::kNonFiniteInput:
      return "non-finite input";
    case ControlReason::kSizeMismatch:
      return "joint vector size mismatch";
    case ControlReason::kBadMotionVector:
      return "motion vector of zero length";
    case ControlReason::kBadPeriod:
      return "control period not positive";
    case ControlReason::kNonFiniteCommand:
      return "non-finite command";
    case ControlReason::kInvalidParams:
      return "invalid parameters";
    case ControlReason::kBadModelTerms:
      return "bad model terms";
  }
  return "?";
}

Mat3 motion_basis(const Vec3& u) noexcept {
  const Vec3 a = u.normalized();
  // The world axis least aligned with û gives the best-conditioned Gram–Schmidt step; ties go to the lower index.
  int i = 0;
  const Vec3 m = a.cwiseAbs();
  if (m[1] < m[i]) i = 1;
  if (m[2] < m[i]) i = 2;
  const Vec3 e = Vec3::Unit(i);
  const Vec3 v = (e - e.dot(a) * a).normalized();
  Mat3 U;
  U.col(0) = a;
  U.col(1) = v;
  U.col(2) = a.cross(v);
  return U;
}

Mat3 directional_matrix(const Vec3& u, double high, double low) noexcept {
  // seed 000, eq. (8): U Σ Uᵀ with Σ = diag(high, low, low).
  const Mat3 U = motion_basis(u);
  return U * Vec3(high, low, low).asDiagonal() * U.transpose();
}

double filter_factor(double f, double dt, double reference_period) noexcept {
  // seed 000, eq. (9) is a first-order blend per control step; (1 − f) per reference period means
  // (1 − f)^(dt/T_ref) per step of dt, so the time constant does not depend on the loop rate.
  return 1.0 - std::pow(1.0 - f, dt / reference_period);
}

Vec3 orientation_error(const Mat3& R_desired, const Mat3& R_measured) noexcept {
  Quat qm(R_measured);
  Quat qd(R_desired);
  if (qm.coeffs().dot(qd.coeffs()) < 0.0) qd.coeffs() = -qd.coeffs();  // same hemisphere: the short way round
  const Quat qe = qm.inverse() * qd;                                   // rotation from X_m to X_d, in the tool frame
  return 2.0 * (R_measured * qe.vec());  // ... expressed in the base frame (franka example convention)
}

CartesianImpedance::CartesianImpedance(const robot::RobotModel& model, const CartesianImpedanceParams& params)
    : model_(model), p_(params) {
  params_ok_ = validate_params(params).ok();
  d_ns_ = p_.nullspace_damping_Nms_per_rad ? *p_.nullspace_damping_Nms_per_rad
                                           : 2.0 * std::sqrt(std::max(0.0, p_.nullspace_stiffness_Nm_per_rad));
  effort_ = model_.effort_limits();
  const int n = model_.dof();
  terms_.jacobian.setZero(6, n);
  terms_.coriolis.setZero(n);
  terms_.gravity.setZero(n);
  tau_prev_.setZero(n);
  q_i_.setZero(n);
  q_last_valid_.setZero(n);
}

Status CartesianImpedance::validate_params(const CartesianImpedanceParams& p) {
  auto bad = [](const std::string& what) { return Status(Error{ErrorCode::kInvalidArgument, what}); };
  auto pos = [](double x) { return std::isfinite(x) && x > 0.0; };
  auto nonneg = [](double x) { return std::isfinite(x) && x >= 0.0; };
  if (!nonneg(p.k_high_N_per_m) || !nonneg(p.k_low_N_per_m) || !nonneg(p.k_free_N_per_m) ||
      !nonneg(p.k_stiff_N_per_m) || !nonneg(p.k_rot_Nm_per_rad))
    return bad("stiffnesses must be finite and >= 0");
  if (!nonneg(p.damping_ratio) || !pos(p.effective_mass_kg) || !pos(p.effective_inertia_kgm2))
    return bad("damping ratio must be >= 0, effective mass and inertia > 0");
  if (!(std::isfinite(p.filter_f) && p.filter_f > 0.0 && p.filter_f <= 1.0)) return bad("filter_f must be in (0, 1]");
  if (!pos(p.filter_reference_period_s)) return bad("filter_reference_period_s must be > 0");
  if (!nonneg(p.nullspace_stiffness_Nm_per_rad)) return bad("nullspace stiffness must be >= 0");
  if (p.nullspace_damping_Nms_per_rad && !nonneg(*p.nullspace_damping_Nms_per_rad))
    return bad("nullspace damping must be >= 0");
  if (!pos(p.max_torque_rate_Nm_per_s)) return bad("max_torque_rate_Nm_per_s must be > 0");
  if (!nonneg(p.hold_damping_Nms_per_rad)) return bad("hold damping must be >= 0");
  if (!nonneg(p.pinv_damping)) return bad("pinv_damping must be >= 0");
  return {};
}

void CartesianImpedance::reset() noexcept {
  filter_started_ = false;
  have_tau_prev_ = false;
  have_q_i_ = false;
}

void CartesianImpedance::set_nullspace_reference(const JointVector& q_i) noexcept {
  if (q_i.size() != model_.dof() || !q_i.allFinite()) return;
  q_i_ = q_i;
  have_q_i_ = true;
}

void CartesianImpedance::compute_terms(const JointVector& q, const JointVector& dq, ModelTerms& t) noexcept {
  robot::forward_kinematics(model_, q, kin_);
  t.world_T_tool = kin_.world_T_tool;
  t.jacobian = robot::tool_jacobian(model_, kin_);
  t.coriolis = robot::coriolis_torques(model_, q, dq);
  t.gravity = robot::gravity_torques(model_, q);
}

void CartesianImpedance::desired_impedance(const Input& in, Mat6& K, Mat6& D) const noexcept {
  const double z = p_.damping_ratio;
  auto d_of = [z](double k, double m) { return 2.0 * z * std::sqrt(k * m); };
  K.setZero();
  D.setZero();
  const double m = p_.effective_mass_kg;
  if (in.mode == ImpedanceMode::kAdaptive && in.motion_vector) {
    // seed 000, eq. (8): stiff along û, compliant across; Σ_d from Σ_k by the same damping rule.
    const Vec3& u = *in.motion_vector;
    K.topLeftCorner<3, 3>() = directional_matrix(u, p_.k_high_N_per_m, p_.k_low_N_per_m);
    D.topLeftCorner<3, 3>() = directional_matrix(u, d_of(p_.k_high_N_per_m, m), d_of(p_.k_low_N_per_m, m));
  } else {
    const double k = in.mode == ImpedanceMode::kStiff ? p_.k_stiff_N_per_m : p_.k_free_N_per_m;
    K.topLeftCorner<3, 3>() = k * Mat3::Identity();
    D.topLeftCorner<3, 3>() = d_of(k, m) * Mat3::Identity();
  }
  K.bottomRightCorner<3, 3>() = p_.k_rot_Nm_per_rad * Mat3::Identity();
  D.bottomRightCorner<3, 3>() = d_of(p_.k_rot_Nm_per_rad, p_.effective_inertia_kgm2) * Mat3::Identity();
}

void CartesianImpedance::step(const Input& in, Output& out) noexcept {
  // Check what the dynamics would read before computing anything with it.
  if (in.q.size() == model_.dof() && in.dq.size() == model_.dof() && in.q.allFinite() && in.dq.allFinite()) {
    compute_terms(in.q, in.dq, terms_);
  }
  step(in, terms_, out);
}

void CartesianImpedance::step(const Input& in, const ModelTerms& t, Output& out) noexcept {
  const int n = model_.dof();
  out.torque_saturated = false;
  out.rate_limited = false;
  if (!params_ok_) return hold(in, ControlReason::kInvalidParams, out);
  if (!in.valid) return hold(in, ControlReason::kInputNotValid, out);
  if (in.q.size() != n || in.dq.size() != n) return hold(in, ControlReason::kSizeMismatch, out);
  if (!std::isfinite(in.dt)) return hold(in, ControlReason::kNonFiniteInput, out);
  if (!(in.dt > 0.0)) return hold(in, ControlReason::kBadPeriod, out);
  if (!in.q.allFinite() || !in.dq.allFinite() || !in.desired_pose.matrix().allFinite() ||
      !in.desired_twist.allFinite() || (in.motion_vector && !in.motion_vector->allFinite()) ||
      !in.load_wrench.allFinite())
    return hold(in, ControlReason::kNonFiniteInput, out);
  if (in.motion_vector && in.motion_vector->norm() < 1e-9) return hold(in, ControlReason::kBadMotionVector, out);
  if (!t.world_T_tool.matrix().allFinite() || !t.jacobian.allFinite() || !t.coriolis.allFinite() ||
      !t.gravity.allFinite() || t.jacobian.cols() != n || t.coriolis.size() != n || t.gravity.size() != n)
    return hold(in, ControlReason::kBadModelTerms, out);

  q_last_valid_ = in.q;
  have_q_last_valid_ = true;
  if (!have_q_i_) {
    q_i_ = in.q;  // seed 000 §3.3: "keep a configuration as similar as the initial one"
    have_q_i_ = true;
  }

  // seed 000, eqs. (8)–(9): the desired impedance, then the smooth change towards it.
  Mat6 K_des, D_des;
  desired_impedance(in, K_des, D_des);
  if (!filter_started_) {
    K_ = K_des;
    D_ = D_des;
    filter_started_ = true;
  } else {
    const double f = filter_factor(p_.filter_f, in.dt, p_.filter_reference_period_s);
    K_ = f * K_des + (1.0 - f) * K_;  // seed 000, eq. (9)
    D_ = f * D_des + (1.0 - f) * D_;
  }

  // seed 000, eq. (7): F_c = K_c (X_d − X_m) + D_c (Ẋ_d − Ẋ_m), Ẋ_m = J q̇.
  const Jacobian& J = t.jacobian;
  Vec6 e;
  e.head<3>() = in.desired_pose.translation() - t.world_T_tool.translation();
  e.tail<3>() = orientation_error(in.desired_pose.linear(), t.world_T_tool.linear());
  const Vec6 xd_m = J * in.dq;
  const Vec6 F = K_ * e + D_ * (in.desired_twist - xd_m);

  // seed 000, eq. (6): τ_st = (I − J†J)(k_ns (q_i − q) − d_ns q̇), J† = Jᵀ(JJᵀ + λ²I)⁻¹ (Moore–Penrose for λ = 0).
  Mat6 JJt = J * J.transpose();
  JJt.diagonal().array() += p_.pinv_damping;
  const Eigen::LDLT<Mat6> ldlt(JJt);
  const JointVector tau0 = p_.nullspace_stiffness_Nm_per_rad * (q_i_ - in.q) - d_ns_ * in.dq;
  // (I − J†J) τ0 = τ0 − Jᵀ (JJᵀ)⁻¹ J τ0, without forming the n × n matrix.
  const Vec6 Jt0 = J * tau0;
  const Vec6 y = ldlt.solve(Jt0);
  out.tau_nullspace = tau0 - J.transpose() * y;

  // seed 000, eqs. (4)–(5): τ = Jᵀ F_c + τ_st + C(q,q̇)q̇ (+ g(q)); M q̈ is the robot's response.
  out.tau = J.transpose() * (F + in.load_wrench) + out.tau_nullspace + t.coriolis;
  if (p_.compensate_gravity) out.tau += t.gravity;
  out.stiffness = K_;
  out.damping = D_;
  out.wrench = F;
  out.pose_error = e;
  if (!out.tau.allFinite()) return hold(in, ControlReason::kNonFiniteCommand, out);

  out.status = ControlStatus::kOk;
  out.reason = ControlReason::kNone;
  if (p_.compensate_gravity)
    saturate(t.gravity, in.dt, out);
  else
    saturate(JointVector::Zero(n), in.dt, out);
}

void CartesianImpedance::saturate(const JointVector& tau_prev_default, double dt, Output& out) noexcept {
  if (!have_tau_prev_) {
    tau_prev_ = tau_prev_default;
    have_tau_prev_ = true;
  }
  const double dmax = p_.max_torque_rate_Nm_per_s * dt;
  for (int j = 0; j < out.tau.size(); ++j) {
    const double lo = tau_prev_[j] - dmax, hi = tau_prev_[j] + dmax;
    if (out.tau[j] < lo || out.tau[j] > hi) {
      out.tau[j] = std::clamp(out.tau[j], lo, hi);
      out.rate_limited = true;
    }
    if (std::abs(out.tau[j]) > effort_[j]) {
      out.tau[j] = std::clamp(out.tau[j], -effort_[j], effort_[j]);
      out.torque_saturated = true;
    }
  }
  tau_prev_ = out.tau;
}

void CartesianImpedance::hold(const Input& in, ControlReason reason, Output& out) noexcept {
  const int n = model_.dof();
  out.status = ControlStatus::kHold;
  out.reason = reason;
  out.wrench.setZero();
  out.pose_error.setZero();
  out.stiffness = K_;
  out.damping = D_;
  out.tau_nullspace.setZero(n);
  out.tau.setZero(n);
  // Gravity compensation at the last q known to be good (a non-finite q cannot be used), plus joint damping
  // when the velocity reading is usable: the robot stays where it is and slows down.
  JointVector g = JointVector::Zero(n);
  if (p_.compensate_gravity && have_q_last_valid_) {
    g = robot::gravity_torques(model_, q_last_valid_);
    out.tau = g;
  }
  if (in.dq.size() == n && in.dq.allFinite()) out.tau -= p_.hold_damping_Nms_per_rad * in.dq;
  if (!out.tau.allFinite()) out.tau.setZero(n);
  const double dt = (std::isfinite(in.dt) && in.dt > 0.0) ? in.dt : p_.filter_reference_period_s;
  saturate(g, dt, out);
}

}  // namespace cellmate::control
