#include "cellmate/planning/point_to_point.hpp"

#include <algorithm>
#include <cmath>

#include "cellmate/core/se3.hpp"

namespace cellmate::planning {

const char* to_string(MotionOutcome o) noexcept {
  switch (o) {
    case MotionOutcome::kIdle:
      return "idle";
    case MotionOutcome::kRunning:
      return "running";
    case MotionOutcome::kReached:
      return "reached";
    case MotionOutcome::kContact:
      return "contact";
    case MotionOutcome::kNoContact:
      return "no contact";
    case MotionOutcome::kAborted:
      return "aborted";
  }
  return "?";
}

const char* to_string(MotionDetail d) noexcept {
  switch (d) {
    case MotionDetail::kNone:
      return "none";
    case MotionDetail::kTravelLimit:
      return "travel limit";
    case MotionDetail::kTimeout:
      return "timeout";
    case MotionDetail::kNonFiniteWrench:
      return "non-finite wrench";
    case MotionDetail::kNonFiniteTime:
      return "non-finite time";
    case MotionDetail::kAbortRequested:
      return "abort requested";
  }
  return "?";
}

QuinticScaling quintic_scaling(double tau) noexcept {
  // Rest-to-rest fifth-order polynomial (seed 000 §3.4): s(0) = 0, s(1) = 1, ṡ = s̈ = 0 at both ends.
  const double x = std::clamp(tau, 0.0, 1.0);
  const double x2 = x * x, x3 = x2 * x;
  QuinticScaling q;
  q.s = x3 * (10.0 - 15.0 * x + 6.0 * x2);
  q.ds = 30.0 * x2 * (1.0 - 2.0 * x + x2);        // 30 τ² (1 − τ)²
  q.dds = 60.0 * x * (1.0 - 3.0 * x + 2.0 * x2);  // 60 τ (1 − τ)(1 − 2τ)
  return q;
}

double quintic_duration(double L, double theta, const CartesianLimits& l) noexcept {
  constexpr double kPeakVel = 15.0 / 8.0;         // max ds/dτ, at τ = 1/2
  const double kPeakAcc = 10.0 / std::sqrt(3.0);  // max |d²s/dτ²|, at τ = 1/2 ∓ √3/6
  double T = l.min_duration_s;
  T = std::max(T, kPeakVel * L / l.max_linear_velocity_m_per_s);
  T = std::max(T, std::sqrt(kPeakAcc * L / l.max_linear_acceleration_m_per_s2));
  T = std::max(T, kPeakVel * theta / l.max_angular_velocity_rad_per_s);
  T = std::max(T, std::sqrt(kPeakAcc * theta / l.max_angular_acceleration_rad_per_s2));
  return T;
}

Status PointToPoint::start(const Iso3& from, const Iso3& to, double t0, const CartesianLimits& l) {
  auto pos = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (!pos(l.max_linear_velocity_m_per_s) || !pos(l.max_linear_acceleration_m_per_s2) ||
      !pos(l.max_angular_velocity_rad_per_s) || !pos(l.max_angular_acceleration_rad_per_s2) ||
      !(std::isfinite(l.min_duration_s) && l.min_duration_s >= 0.0))
    return Error{ErrorCode::kInvalidArgument, "Cartesian limits must be finite and > 0 (min duration >= 0)"};
  if (!from.matrix().allFinite() || !to.matrix().allFinite())
    return Error{ErrorCode::kInvalidArgument, "point-to-point: non-finite pose"};
  const double L = (to.translation() - from.translation()).norm();
  const double theta = so3_log(from.linear().transpose() * to.linear()).norm();
  return start_with_duration(from, to, t0, quintic_duration(L, theta, l));
}

Status PointToPoint::start_with_duration(const Iso3& from, const Iso3& to, double t0, double T) {
  if (!from.matrix().allFinite() || !to.matrix().allFinite() || !std::isfinite(t0))
    return Error{ErrorCode::kInvalidArgument, "point-to-point: non-finite pose or start time"};
  if (!(std::isfinite(T) && T >= 0.0)) return Error{ErrorCode::kInvalidArgument, "point-to-point: bad duration"};
  from_ = from;
  to_ = to;
  dp_ = to.translation() - from.translation();
  rot_ = so3_log(from.linear().transpose() * to.linear());
  t0_ = t0;
  T_ = T;
  started_ = true;
  return {};
}

void PointToPoint::step(double t, MotionReference& out) const noexcept {
  out.motion_vector.reset();
  out.detail = MotionDetail::kNone;
  if (!started_) {
    out.outcome = MotionOutcome::kIdle;
    return;
  }
  if (!std::isfinite(t)) {  // hold the start pose rather than guess
    out.pose = from_;
    out.twist.setZero();
    out.acceleration.setZero();
    out.outcome = MotionOutcome::kAborted;
    out.detail = MotionDetail::kNonFiniteTime;
    return;
  }
  if (T_ <= 0.0 || t >= t0_ + T_) {
    out.pose = to_;  // exactly the target, not an interpolation that is almost it
    out.twist.setZero();
    out.acceleration.setZero();
    out.outcome = MotionOutcome::kReached;
    return;
  }
  const QuinticScaling q = quintic_scaling((t - t0_) / T_);
  const double sd = q.ds / T_, sdd = q.dds / (T_ * T_);
  // Position by the quintic, orientation by slerp R0 exp(s r) with the same s (seed 000 §3.4).
  out.pose.linear() = from_.linear() * so3_exp(q.s * rot_);
  out.pose.translation() = from_.translation() + q.s * dp_;
  const Vec3 w = from_.linear() * rot_;  // R(s) r = R0 r: the axis is fixed in the world
  out.twist << sd * dp_, sd * w;
  out.acceleration << sdd * dp_, sdd * w;
  out.outcome = MotionOutcome::kRunning;
}

}  // namespace cellmate::planning
