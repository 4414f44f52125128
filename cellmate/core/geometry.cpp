// cellmate/core/geometry.cpp — see geometry.hpp.
#include "cellmate/core/geometry.hpp"

#include <algorithm>
#include <cmath>

namespace cellmate {
namespace {

double clamp01(double x) noexcept { return std::clamp(x, 0.0, 1.0); }

}  // namespace

SegmentDistance segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) noexcept {
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double kTiny = 1e-18;
  double s = 0.0, t = 0.0;
  if (a <= kTiny && e <= kTiny) {
    s = t = 0.0;
  } else if (a <= kTiny) {
    t = clamp01(f / e);
  } else {
    const double c = d1.dot(r);
    if (e <= kTiny) {
      s = clamp01(-c / a);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;  // >= 0; 0 when parallel
      s = denom > kTiny * a * e ? clamp01((b * f - c * e) / denom) : 0.0;
      t = (b * s + f) / e;
      // t outside [0, 1]: clamp it and recompute s for that end (an end-point case).
      if (t < 0.0) {
        t = 0.0;
        s = clamp01(-c / a);
      } else if (t > 1.0) {
        t = 1.0;
        s = clamp01((b - c) / a);
      }
    }
  }
  SegmentDistance out;
  out.s = s;
  out.t = t;
  out.c1 = p0 + s * d1;
  out.c2 = q0 + t * d2;
  out.distance = (out.c1 - out.c2).norm();
  return out;
}

}  // namespace cellmate
