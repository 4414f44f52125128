// cellmate/planning/rzeppa_trajectory.cpp — see rzeppa_trajectory.hpp.
#include "cellmate/planning/rzeppa_trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace cellmate::planning {

const char* to_string(RzeppaStep s) noexcept {
  switch (s) {
    case RzeppaStep::k1:
      return "1";
    case RzeppaStep::k2a:
      return "2a";
    case RzeppaStep::k2b:
      return "2b";
    case RzeppaStep::k2c:
      return "2c";
    case RzeppaStep::k2d:
      return "2d";
    case RzeppaStep::k3:
      return "3";
  }
  return "?";
}

Result<RzeppaPrimitives> split_primitives(const std::vector<JointVector>& q, const std::array<int, 7>& m) {
  const int n = static_cast<int>(q.size());
  if (m[0] != 0 || m[6] != n - 1)
    return Error{ErrorCode::kInvalidArgument, "split_primitives: the marks must start at 0 and end at the last sample"};
  for (int k = 1; k < 7; ++k)
    if (m[static_cast<std::size_t>(k)] <= m[static_cast<std::size_t>(k - 1)])
      return Error{ErrorCode::kInvalidArgument, "split_primitives: the marks I, P, O, P, C, P, I must increase"};
  if (n > 0 && q.front().size() < 1) return Error{ErrorCode::kInvalidArgument, "split_primitives: empty joint vector"};
  const auto range = [&q](int a, int b) {  // inclusive
    return std::vector<JointVector>(q.begin() + a, q.begin() + b + 1);
  };
  RzeppaPrimitives p;
  p.t1 = range(m[0], m[1]);
  p.t2a = range(m[1], m[2]);
  p.t2b = range(m[2], m[4]);
  p.t2c = range(m[4], m[5]);
  p.t3 = range(m[5], m[6]);
  return p;
}

Vec2 last_joint_shift_range(const std::array<double, 5>& shifts) {
  double s = 0.0, lo = 0.0, hi = 0.0;
  for (double d : shifts) {
    s += d;
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  return {lo, hi};
}

Vec2 available_last_joint_range(double lower, double upper, const std::array<double, 5>& shifts) {
  const Vec2 r = last_joint_shift_range(shifts);
  return {lower - r[0], upper - r[1]};
}

Result<RzeppaTrajectory> assemble(const RzeppaPrimitives& p, const RzeppaAssemblyOptions& o) {
  if (p.t1.empty() || p.t2a.empty() || p.t2b.empty() || p.t2c.empty() || p.t3.empty())
    return Error{ErrorCode::kInvalidArgument, "assemble: a primitive of eq. (12) is empty"};
  if (o.pivot_samples < 1) return Error{ErrorCode::kInvalidArgument, "assemble: pivot_samples must be >= 1"};
  for (double d : o.shifts)
    if (!std::isfinite(d)) return Error{ErrorCode::kInvalidArgument, "assemble: a shift of eq. (5) is not finite"};
  const int j = static_cast<int>(p.t1.front().size()) - 1;
  RzeppaTrajectory t;
  const auto add = [&t, j](const std::vector<JointVector>& seg, RzeppaStep step, int ball, double shift) {
    RzeppaSegment s{step, ball, static_cast<int>(t.q.size()), 0};
    for (std::size_t k = t.q.empty() ? 0 : 1; k < seg.size(); ++k) {
      JointVector q = seg[k];
      q[j] += shift;
      t.q.push_back(q);
    }
    s.end = static_cast<int>(t.q.size());
    t.segments.push_back(s);
  };
  add(p.t1, RzeppaStep::k1, 0, 0.0);
  double s = 0.0;
  for (int b = 0; b < 5; ++b) {
    const int ball = b + 2;
    add(p.t2a, RzeppaStep::k2a, ball, s);
    add(p.t2b, RzeppaStep::k2b, ball, s);
    add(p.t2c, RzeppaStep::k2c, ball, s);
    std::vector<JointVector> pivot;
    const JointVector qP = p.t2c.back();
    for (int k = 0; k <= o.pivot_samples; ++k) {
      JointVector q = qP;
      q[j] += o.shifts[static_cast<std::size_t>(b)] * (static_cast<double>(k) / o.pivot_samples);
      pivot.push_back(q);
    }
    add(pivot, RzeppaStep::k2d, ball, s);
    s += o.shifts[static_cast<std::size_t>(b)];
  }
  add(p.t3, RzeppaStep::k3, 0, s);
  return t;
}

}  // namespace cellmate::planning
