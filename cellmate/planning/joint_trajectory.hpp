// cellmate/planning/joint_trajectory.hpp — position-controlled joint motions: a rest-to-rest quintic per segment
// through joint waypoints, and a smooth stop from any position and velocity.
//
// JointTrajectory: segment i goes from waypoint i to i + 1 along the straight joint line, timed by the quintic
// s(u) = 10u³ − 15u⁴ + 6u⁵ (zero velocity and acceleration at both ends). It peaks at 15/8 of the mean speed, so
// a segment lasts T = max(0.3 s, 1.875 max_j |Δq_j| / (scale · v_max_j)) (each joint within scale · v_max).
// SmoothStop: from q0, q̇0 at t0 to rest along the same joint direction, v(s) = q̇0 (1 − 3s² + 2s³), s = τ/T:
// position and velocity continuous (no jump in a position reference), zero velocity and acceleration at the end,
// peak deceleration 1.5 |q̇0| / T, so T = max(min_time_s, 1.5 max_j |q̇0_j| / decel); it travels q̇0 T / 2.
// eval() of both allocates nothing (JointVector has a fixed capacity).
#pragma once

#include <vector>

#include "cellmate/core/types.hpp"

namespace cellmate::planning {

/// T of one quintic segment a → b (see the header comment), s.
double quintic_segment_time(const JointVector& a, const JointVector& b, const JointVector& v_max,
                            double scale) noexcept;

/// A rest-to-rest quintic per segment through joint waypoints; eval() allocates nothing.
struct JointTrajectory {
  std::vector<JointVector> waypoints;
  std::vector<double> t_end;  ///< end time of each segment, from t0
  double t0 = 0;
  /// Not real-time (takes the vector; reserves room for set_line()).
  void set(std::vector<JointVector> w, const JointVector& v_max, double scale, double t_start);
  /// a → b; allocation-free once set() or reserve() gave the vectors room for 2 waypoints.
  void set_line(const JointVector& a, const JointVector& b, const JointVector& v_max, double scale,
                double t_start) noexcept;
  void reserve() {
    waypoints.reserve(4);
    t_end.reserve(4);
  }
  bool active() const noexcept { return !waypoints.empty(); }
  double duration() const noexcept { return t_end.empty() ? 0.0 : t_end.back(); }
  /// q and q̇ at t; returns true once t is past the end (q = the last waypoint).
  bool eval(double t, JointVector& q, JointVector& dq) const noexcept;
};

/// A smooth stop from a position and velocity (see the header comment).
struct SmoothStop {
  JointVector q0, dq0;
  double t0 = 0, T = 0;
  /// Starts at time t from (q, q̇); decel: the peak deceleration per joint (> 0), min_time_s: the shortest stop.
  void start(double t, const JointVector& q, const JointVector& dq, double decel, double min_time_s = 0.1) noexcept;
  /// q and q̇ at t (clamped to [t0, t0 + T]).
  void eval(double t, JointVector& q, JointVector& dq) const noexcept;
  bool finished(double t) const noexcept { return t - t0 >= T; }
  /// Where it comes to rest: q0 + q̇0 T / 2.
  JointVector end() const noexcept { return q0 + dq0 * (0.5 * T); }
};

}  // namespace cellmate::planning
