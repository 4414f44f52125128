// cellmate/control/admittance.cpp — see admittance.hpp (seed 004 §4.3, §6).
#include "cellmate/control/admittance.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "cellmate/robot/dynamics.hpp"

namespace cellmate::control {

namespace {

template <typename V>
bool finite(const V& v) noexcept {
  return v.allFinite();
}

bool finite_pose(const Iso3& T) noexcept { return T.matrix().allFinite(); }

Mat3 skew(const Vec3& v) noexcept {
  Mat3 S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace

const char* to_string(AdmittanceStatus s) noexcept {
  switch (s) {
    case AdmittanceStatus::kOk:
      return "ok";
    case AdmittanceStatus::kZero:
      return "zero";
  }
  return "?";
}

const char* to_string(AdmittanceReason r) noexcept {
  switch (r) {
    case AdmittanceReason::kNone:
      return "none";
    case AdmittanceReason::kInputNotValid:
      return "input not valid";
    case AdmittanceReason::kNonFiniteInput:
      return "non-finite input";
    case AdmittanceReason::kSizeMismatch:
      return "size mismatch";
    case AdmittanceReason::kDisabled:
      return "disabled";
    case AdmittanceReason::kInvalidParams:
      return "invalid parameters";
    case AdmittanceReason::kWindowFilling:
      return "averaging window filling";
    case AdmittanceReason::kSaturated:
      return "saturated";
    case AdmittanceReason::kNonFiniteOutput:
      return "non-finite output";
  }
  return "?";
}

// --- 1 ---------------------------------------------------------------------------------------------------------

Vec6 wrench_from_joint_torques(const Jacobian& J, const JointVector& tau, double damping) noexcept {
  Mat6 A = J * J.transpose();
  A.diagonal().array() += damping * damping;
  const Vec6 b = J * tau;
  return A.ldlt().solve(b);
}

WrenchEstimator::WrenchEstimator(const robot::RobotModel& model, const WrenchEstimatorParams& params)
    : model_(model), p_(params), params_ok_(validate_params(params).ok()) {}

Status WrenchEstimator::validate_params(const WrenchEstimatorParams& p) {
  if (p.average_window < 1 || p.average_window > kMaxWindow)
    return make_error(ErrorCode::kInvalidArgument, "average_window must be in 1 … " + std::to_string(kMaxWindow) +
                                                       ", got " + std::to_string(p.average_window));
  if (!std::isfinite(p.pinv_damping) || p.pinv_damping < 0.0)
    return make_error(ErrorCode::kInvalidArgument, "pinv_damping must be finite and ≥ 0");
  return {};
}

AdmittanceReason WrenchEstimator::validate_input(const Input& in) const noexcept {
  if (!params_ok_) return AdmittanceReason::kInvalidParams;
  if (!in.valid) return AdmittanceReason::kInputNotValid;
  const int n = model_.dof();
  if (in.q.size() != n || in.tau_measured.size() != n || (in.dq.size() != 0 && in.dq.size() != n) ||
      (in.tau_model.size() != 0 && in.tau_model.size() != n))
    return AdmittanceReason::kSizeMismatch;
  if (!finite(in.q) || !finite(in.dq) || !finite(in.tau_measured) || !finite(in.tau_model))
    return AdmittanceReason::kNonFiniteInput;
  return AdmittanceReason::kNone;
}

void WrenchEstimator::reset() noexcept {
  count_ = 0;
  next_ = 0;
}

void WrenchEstimator::step(const Input& in, Output& out) noexcept {
  const AdmittanceReason bad = validate_input(in);
  if (bad != AdmittanceReason::kNone) {
    reset();
    out.B_h_E.setZero();
    out.E_h_E_raw.setZero();
    out.E_h_E.setZero();
    out.tau_ext.setZero(model_.dof());
    out.samples = 0;
    out.status = AdmittanceStatus::kZero;
    out.reason = bad;
    return;
  }
  robot::forward_kinematics(model_, in.q, kin_);
  out.B_T_E = kin_.world_T_tool;
  if (in.tau_model.size() != 0) {
    out.tau_ext = in.tau_measured - in.tau_model;
  } else {
    JointVector tm = robot::gravity_torques(model_, in.q);
    if (in.dq.size() != 0) tm += robot::coriolis_torques(model_, in.q, in.dq);
    out.tau_ext = in.tau_measured - tm;
  }
  const Jacobian J = robot::tool_jacobian(model_, kin_);
  out.B_h_E = wrench_from_joint_torques(J, out.tau_ext, p_.pinv_damping);
  const Mat3 Rt = out.B_T_E.linear().transpose();
  out.E_h_E_raw.head<3>() = Rt * out.B_h_E.head<3>();
  out.E_h_E_raw.tail<3>() = Rt * out.B_h_E.tail<3>();
  if (!finite(out.E_h_E_raw)) {
    reset();
    out.E_h_E_raw.setZero();
    out.B_h_E.setZero();
    out.E_h_E.setZero();
    out.samples = 0;
    out.status = AdmittanceStatus::kZero;
    out.reason = AdmittanceReason::kNonFiniteOutput;
    return;
  }
  window_[static_cast<std::size_t>(next_)] = out.E_h_E_raw;
  next_ = (next_ + 1) % p_.average_window;
  count_ = std::min(count_ + 1, p_.average_window);
  Vec6 sum = Vec6::Zero();
  for (int k = 0; k < count_; ++k) sum += window_[static_cast<std::size_t>(k)];
  out.E_h_E = sum / count_;
  out.samples = count_;
  out.status = AdmittanceStatus::kOk;
  out.reason = count_ < p_.average_window ? AdmittanceReason::kWindowFilling : AdmittanceReason::kNone;
}

// --- 2 ---------------------------------------------------------------------------------------------------------

Mat6 wrench_transform(const Iso3& S_T_E) noexcept {
  const Mat3 R = S_T_E.linear();
  Mat6 W = Mat6::Zero();
  W.topLeftCorner<3, 3>() = R;
  W.bottomLeftCorner<3, 3>() = skew(S_T_E.translation()) * R;
  W.bottomRightCorner<3, 3>() = R;
  return W;
}

Vec6 deadband(const Vec6& h, const Vec6& h_m) noexcept {
  Vec6 out;
  for (int i = 0; i < 6; ++i) {
    if (h[i] > h_m[i])
      out[i] = h[i] - h_m[i];
    else if (h[i] < -h_m[i])
      out[i] = h[i] + h_m[i];
    else
      out[i] = 0.0;  // |h| ≤ h_m: eq. (17) leaves |h| = h_m open; 0 keeps the map continuous
  }
  return out;
}

Vec6 support_to_base_displacement(const Iso3& B_T_S, const Iso3& S_T_E, const Vec6& S_dp) noexcept {
  const Mat3 R = B_T_S.linear();
  const Vec3 dtheta = S_dp.tail<3>();
  Vec6 out;
  out.head<3>() = R * (S_dp.head<3>() - S_T_E.translation().cross(dtheta));
  out.tail<3>() = R * dtheta;
  return out;
}

SupportAdmittance::SupportAdmittance(const Iso3& B_T_S, const AdmittanceParams& params)
    : B_T_S_(B_T_S), p_(params), params_ok_(validate_params(params).ok()) {}

Status SupportAdmittance::validate_params(const AdmittanceParams& p) {
  if (!std::isfinite(p.dt_s) || p.dt_s <= 0.0) return make_error(ErrorCode::kInvalidArgument, "dt_s must be > 0");
  if (!p.deadband.allFinite() || (p.deadband.array() < 0.0).any())
    return make_error(ErrorCode::kInvalidArgument, "deadband h_m must be finite and ≥ 0");
  if (!p.stiffness.allFinite() || (p.stiffness.array() <= 0.0).any())
    return make_error(ErrorCode::kInvalidArgument, "stiffness k must be finite and > 0 (eq. (18): positive definite)");
  if (!p.damping.allFinite() || (p.damping.array() < 0.0).any())
    return make_error(ErrorCode::kInvalidArgument, "damping b must be finite and ≥ 0");
  if (!std::isfinite(p.max_translation_m) || p.max_translation_m <= 0.0 || !std::isfinite(p.max_rotation_rad) ||
      p.max_rotation_rad <= 0.0)
    return make_error(ErrorCode::kInvalidArgument, "max_translation_m and max_rotation_rad must be > 0");
  return {};
}

AdmittanceReason SupportAdmittance::validate_input(const Input& in) noexcept {
  if (!in.valid) return AdmittanceReason::kInputNotValid;
  if (!finite(in.E_h_E) || !finite_pose(in.B_T_E)) return AdmittanceReason::kNonFiniteInput;
  if (!in.enabled) return AdmittanceReason::kDisabled;
  return AdmittanceReason::kNone;
}

void SupportAdmittance::zero(AdmittanceReason reason, Output& out) noexcept {
  state_.setZero();
  out.h_adm.setZero();
  out.S_dp.setZero();
  out.B_dp_E.setZero();
  out.saturated = false;
  out.status = AdmittanceStatus::kZero;
  out.reason = reason;
}

void SupportAdmittance::step(const Input& in, Output& out) noexcept {
  if (!params_ok_) {
    out.S_h_E.setZero();
    zero(AdmittanceReason::kInvalidParams, out);
    return;
  }
  const AdmittanceReason bad = validate_input(in);
  if (bad == AdmittanceReason::kInputNotValid || bad == AdmittanceReason::kNonFiniteInput || !finite_pose(B_T_S_)) {
    out.S_h_E.setZero();
    zero(bad == AdmittanceReason::kNone ? AdmittanceReason::kNonFiniteInput : bad, out);
    return;
  }
  const Iso3 S_T_E = B_T_S_.inverse() * in.B_T_E;
  out.S_h_E = wrench_transform(S_T_E) * in.E_h_E;  // eqs. (15)–(16)
  if (bad == AdmittanceReason::kDisabled) {
    zero(bad, out);  // S_h_E still reported: the wrench tests need it with the admittance off
    return;
  }
  out.h_adm = deadband(out.S_h_E, p_.deadband);  // eq. (17)
  // Eq. (19), diagonal K and B.
  const double dt = p_.dt_s;
  for (int i = 0; i < 6; ++i) {
    const double den = dt * p_.stiffness[i] + p_.damping[i];
    state_[i] = (dt * out.h_adm[i] + p_.damping[i] * state_[i]) / den;
  }
  out.saturated = false;
  const double nt = state_.head<3>().norm(), nr = state_.tail<3>().norm();
  if (nt > p_.max_translation_m) {
    state_.head<3>() *= p_.max_translation_m / nt;
    out.saturated = true;
  }
  if (nr > p_.max_rotation_rad) {
    state_.tail<3>() *= p_.max_rotation_rad / nr;
    out.saturated = true;
  }
  out.S_dp = state_;
  out.B_dp_E = support_to_base_displacement(B_T_S_, S_T_E, state_);
  if (!finite(out.B_dp_E) || !finite(out.S_dp)) {
    zero(AdmittanceReason::kNonFiniteOutput, out);
    return;
  }
  out.status = AdmittanceStatus::kOk;
  out.reason = out.saturated ? AdmittanceReason::kSaturated : AdmittanceReason::kNone;
}

bool SupportAdmittance::set_gains(const Vec6& stiffness, const Vec6& damping) noexcept {
  if (!stiffness.allFinite() || !damping.allFinite() || (stiffness.array() <= 0.0).any() ||
      (damping.array() < 0.0).any())
    return false;
  p_.stiffness = stiffness;
  p_.damping = damping;
  return true;
}

Vec6 SupportAdmittance::poles() const noexcept {
  return (p_.damping.array() / (p_.dt_s * p_.stiffness.array() + p_.damping.array())).matrix();
}

Vec6 SupportAdmittance::max_environment_stiffness() const noexcept {
  return (p_.stiffness.array() + 2.0 * p_.damping.array() / p_.dt_s).matrix();
}

// --- 3 ---------------------------------------------------------------------------------------------------------

Result<WaypointSequencer> WaypointSequencer::create(std::vector<JointVector> waypoints,
                                                    const WaypointSequencerParams& params) {
  if (!std::isfinite(params.delta_rad) || params.delta_rad <= 0.0)
    return make_error(ErrorCode::kInvalidArgument, "delta_rad must be > 0");
  if (waypoints.empty()) return make_error(ErrorCode::kInvalidArgument, "no waypoints");
  const auto n = waypoints.front().size();
  for (std::size_t k = 0; k < waypoints.size(); ++k) {
    if (waypoints[k].size() != n || n == 0)
      return make_error(ErrorCode::kInvalidArgument, "waypoint " + std::to_string(k) + " has another size");
    if (!waypoints[k].allFinite())
      return make_error(ErrorCode::kInvalidArgument, "waypoint " + std::to_string(k) + " is not finite");
  }
  return WaypointSequencer(std::move(waypoints), params);
}

AdmittanceReason WaypointSequencer::validate_input(const Input& in) const noexcept {
  if (!in.valid) return AdmittanceReason::kInputNotValid;
  const auto n = w_.front().size();
  if (in.q_measured.size() != n || (in.dq.size() != 0 && in.dq.size() != n)) return AdmittanceReason::kSizeMismatch;
  if (!finite(in.q_measured) || !finite(in.dq)) return AdmittanceReason::kNonFiniteInput;
  return AdmittanceReason::kNone;
}

void WaypointSequencer::step(const Input& in, Output& out) noexcept {
  const AdmittanceReason bad = validate_input(in);
  const JointVector& qi = w_[static_cast<std::size_t>(i_)];
  const bool last = i_ + 1 >= size();
  if (bad != AdmittanceReason::kNone) {
    out.index = i_;
    out.q_ref = qi;  // the bare waypoint: no correction from a bad Δq
    out.error = 0.0;
    out.finished = false;
    out.status = SequencerStatus::kInvalid;
    out.reason = bad;
    return;
  }
  const bool use_dq = in.dq.size() != 0;
  const double e = (p_.metric == SequencingMetric::kCorrected && use_dq) ? (qi + in.dq - in.q_measured).norm()
                                                                         : (qi - in.q_measured).norm();
  out.error = e;
  out.reason = AdmittanceReason::kNone;
  out.finished = false;
  out.status = SequencerStatus::kTracking;
  if (e < p_.delta_rad) {
    if (last) {
      out.finished = true;
      out.status = SequencerStatus::kFinished;
    } else {
      ++i_;
      out.status = SequencerStatus::kAdvanced;
    }
  }
  out.index = i_;
  out.q_ref = w_[static_cast<std::size_t>(i_)];
  if (use_dq) out.q_ref += in.dq;
}

void WaypointSequencer::jump_to(int i) noexcept { i_ = std::clamp(i, 0, size() - 1); }

// --- 4 ---------------------------------------------------------------------------------------------------------

void limit_tcp_speed(const robot::RobotModel& model, const JointVector& q_prev, const JointVector& q_next, double dt,
                     double v_max, robot::KinematicsData& kin, TcpSpeedLimit& out) noexcept {
  const int n = model.dof();
  out.q = q_prev;
  out.scale = 0.0;
  out.limited = false;
  out.speed_in = out.speed_out = 0.0;
  if (q_prev.size() != n || q_next.size() != n || !finite(q_prev) || !finite(q_next) || !std::isfinite(dt) ||
      dt <= 0.0 || !std::isfinite(v_max) || v_max <= 0.0) {
    out.valid = false;
    return;
  }
  out.valid = true;
  robot::forward_kinematics(model, q_prev, kin);
  const Vec3 p0 = kin.world_T_tool.translation();
  const JointVector step = q_next - q_prev;
  robot::forward_kinematics(model, q_next, kin);
  double chord = (kin.world_T_tool.translation() - p0).norm();
  out.speed_in = chord / dt;
  const double max_chord = v_max * dt;
  double s = 1.0;
  if (chord > max_chord) {
    // Regula falsi on chord(s) = 0.995 max_chord over [lo, hi], keeping lo feasible (chord(lo) ≤ max_chord): the
    // chord is close to linear in s for a 20 ms step, so this settles in 2–3 passes; at most 12.
    double lo = 0.0, c_lo = 0.0, hi = 1.0, c_hi = chord;
    const double target = 0.995 * max_chord;
    for (int pass = 0; pass < 12 && c_lo < 0.98 * max_chord; ++pass) {
      const double t = lo + (hi - lo) * (target - c_lo) / (c_hi - c_lo);
      robot::forward_kinematics(model, JointVector(q_prev + t * step), kin);
      const double c = (kin.world_T_tool.translation() - p0).norm();
      if (c <= max_chord) {
        lo = t, c_lo = c;
      } else {
        hi = t, c_hi = c;
      }
    }
    s = lo;
    chord = c_lo;
  }
  out.scale = s;
  out.limited = s < 1.0;
  out.q = q_prev + s * step;
  out.speed_out = chord / dt;
}

double tcp_speed(const robot::RobotModel& model, const JointVector& q, const JointVector& dq,
                 robot::KinematicsData& kin) noexcept {
  const int n = model.dof();
  if (q.size() != n || dq.size() != n || !finite(q) || !finite(dq)) return std::nan("");
  robot::forward_kinematics(model, q, kin);
  const Jacobian J = robot::tool_jacobian(model, kin);
  return (J.topRows<3>() * dq).norm();
}

}  // namespace cellmate::control
