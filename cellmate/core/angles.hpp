// cellmate/core/angles.hpp — angle wrapping, the one definition every layer uses.
#pragma once

#include <cmath>

namespace cellmate {

/// The angle a wrapped to (−π, π] (NaN and ±Inf are returned as they are). In range: a itself, bit for bit.
/// A few turns off: whole turns of 2π subtracted in a loop (exact for |a| ≤ 4π by Sterbenz' lemma; the analytic
/// IK wraps every candidate joint, and a loop was measured 10% faster there than std::remainder); beyond 64 rad:
/// std::remainder first.
inline double wrap_angle(double a) noexcept {
  constexpr double kPi = 3.14159265358979323846;
  if (a <= kPi && a > -kPi) return a;  // the common case (NaN fails both tests)
  if (!std::isfinite(a)) return a;
  if (std::abs(a) > 64.0) a = std::remainder(a, 2.0 * kPi);
  while (a > kPi) a -= 2.0 * kPi;
  while (a <= -kPi) a += 2.0 * kPi;
  return a;
}

/// The signed difference a − b wrapped to (−π, π]: the shortest rotation from b to a.
inline double angle_difference(double a, double b) noexcept { return wrap_angle(a - b); }

}  // namespace cellmate
