// cellmate/planning/point_to_point.hpp — seed 000 §3.4's point-to-point motion: "a fifth-order polynomial,
// that given a starting and a target pose, computes the intermediate waypoints".
//
// Position: p(t) = p0 + s(τ)(p1 − p0); orientation: R(t) = R0 exp(s(τ) log(R0ᵀ R1)) (slerp), both with the same
// rest-to-rest quintic time scaling s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = t/T (s, ṡ, s̈ are 0 / 0 / 0 at τ = 0 and
// 1 / 0 / 0 at τ = 1).
//
// Duration rule: the quintic's peaks are max ṡ = 15/(8T) (at τ = 1/2) and max |s̈| = 10/(√3 T²)
// (at τ = 1/2 ∓ √3/6). With L = |p1 − p0| and θ the rotation angle, T is the smallest duration for which
// L·max ṡ ≤ v_max, L·max s̈ ≤ a_max, θ·max ṡ ≤ ω_max and θ·max s̈ ≤ α_max, and at least min_duration_s:
//   T = max(15 L/(8 v_max), √(10 L/(√3 a_max)), 15 θ/(8 ω_max), √(10 θ/(√3 α_max)), T_min).
// start() validates; sample() and step() are allocation-free and noexcept.
#pragma once

#include "cellmate/core/result.hpp"
#include "cellmate/planning/motion.hpp"

namespace cellmate::planning {

struct CartesianLimits {
  double max_linear_velocity_m_per_s = 0.25;
  double max_linear_acceleration_m_per_s2 = 1.0;
  double max_angular_velocity_rad_per_s = 1.0;
  double max_angular_acceleration_rad_per_s2 = 4.0;
  double min_duration_s = 0.05;
};

/// The rest-to-rest quintic time scaling on [0, 1]: s, ds/dτ, d²s/dτ² (clamped outside [0, 1]).
struct QuinticScaling {
  double s = 0.0, ds = 0.0, dds = 0.0;
};
QuinticScaling quintic_scaling(double tau) noexcept;

/// The duration rule above.
double quintic_duration(double distance_m, double angle_rad, const CartesianLimits& limits) noexcept;

class PointToPoint {
 public:
  /// Starts a motion at time t0 (s) from `from` to `to`. Errors: non-finite poses or time, bad limits.
  Status start(const Iso3& from, const Iso3& to, double t0, const CartesianLimits& limits = {});
  /// Same, with a given duration (≥ the one the limits allow is up to the caller).
  Status start_with_duration(const Iso3& from, const Iso3& to, double t0, double duration_s);

  /// The reference at time t (clamped to [t0, t0 + T]); outcome kReached from t ≥ t0 + T on.
  void step(double t, MotionReference& out) const noexcept;

  double duration() const noexcept { return T_; }
  double start_time() const noexcept { return t0_; }
  const Iso3& target() const noexcept { return to_; }

 private:
  Iso3 from_ = Iso3::Identity(), to_ = Iso3::Identity();
  Vec3 dp_ = Vec3::Zero();
  Vec3 rot_ = Vec3::Zero();  // log(R0ᵀ R1), in the start frame
  double t0_ = 0.0, T_ = 0.0;
  bool started_ = false;
};

}  // namespace cellmate::planning
