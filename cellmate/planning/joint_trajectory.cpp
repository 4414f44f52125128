// cellmate/planning/joint_trajectory.cpp — see joint_trajectory.hpp.
#include "cellmate/planning/joint_trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace cellmate::planning {

double quintic_segment_time(const JointVector& a, const JointVector& b, const JointVector& v_max,
                            double scale) noexcept {
  double T = 0.3;
  for (int j = 0; j < v_max.size(); ++j) T = std::max(T, 1.875 * std::abs(b[j] - a[j]) / (scale * v_max[j]));
  return T;
}

void JointTrajectory::set(std::vector<JointVector> w, const JointVector& v_max, double scale, double t_start) {
  waypoints = std::move(w);
  reserve();  // room for a later set_line()
  t_end.clear();
  t0 = t_start;
  double t = 0;
  for (std::size_t i = 1; i < waypoints.size(); ++i) {
    t += quintic_segment_time(waypoints[i - 1], waypoints[i], v_max, scale);
    t_end.push_back(t);
  }
}

void JointTrajectory::set_line(const JointVector& a, const JointVector& b, const JointVector& v_max, double scale,
                               double t_start) noexcept {
  waypoints.resize(2);  // within the reserved capacity: no allocation
  waypoints[0] = a;     // fixed-capacity Eigen vectors: copies allocate nothing
  waypoints[1] = b;
  t_end.resize(1);
  t_end[0] = quintic_segment_time(a, b, v_max, scale);
  t0 = t_start;
}

bool JointTrajectory::eval(double t, JointVector& q, JointVector& dq) const noexcept {
  if (waypoints.empty()) return true;
  const double tau = t - t0;
  if (waypoints.size() == 1 || tau >= t_end.back()) {
    q = waypoints.back();
    dq.setZero(q.size());  // sized like q also when dq was empty (a caller's fresh vector)
    return true;
  }
  std::size_t i = 0;
  while (tau >= t_end[i]) ++i;
  const double ts = i == 0 ? 0.0 : t_end[i - 1], T = t_end[i] - ts;
  const double s = std::clamp((tau - ts) / T, 0.0, 1.0);
  const double pos = s * s * s * (10 - 15 * s + 6 * s * s);
  const double vel = 30 * s * s * (1 - s) * (1 - s) / T;
  q = waypoints[i] + (waypoints[i + 1] - waypoints[i]) * pos;
  dq = (waypoints[i + 1] - waypoints[i]) * vel;
  return false;
}

void SmoothStop::start(double t, const JointVector& q, const JointVector& dq, double decel,
                       double min_time_s) noexcept {
  q0 = q;
  dq0 = dq;
  T = min_time_s;
  for (int j = 0; j < dq0.size(); ++j) T = std::max(T, 1.5 * std::abs(dq0[j]) / decel);
  t0 = t;
}

void SmoothStop::eval(double t, JointVector& q, JointVector& dq) const noexcept {
  // x(s) = q0 + q̇0 T (s − s³ + s⁴/2), the integral of v(s) = q̇0 (1 − 3s² + 2s³).
  const double s = std::clamp((t - t0) / T, 0.0, 1.0), s2 = s * s;
  q = q0 + dq0 * (T * (s - s2 * s + 0.5 * s2 * s2));
  dq = dq0 * (1 - 3 * s2 + 2 * s2 * s);
}

}  // namespace cellmate::planning
