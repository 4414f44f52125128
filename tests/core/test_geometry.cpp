// Segment–segment distance against a brute-force minimisation over a fine grid plus golden-section refinement,
// over many random (incl. parallel and degenerate) pairs; the documented end-point cases by construction.
#include <gtest/gtest.h>

#include <cmath>

#include "cellmate/core/geometry.hpp"
#include "cellmate/core/rng.hpp"

namespace cellmate {
namespace {

Vec3 rand_vec(Rng& r) { return Vec3(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1)); }

// min over s of (min over t of |P(s) − Q(t)|): the inner minimum is exact (projection, clamped), the outer one
// is convex in s, so ternary search converges to the global minimum.
double reference(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  const auto inner = [&](double s) {
    const Vec3 p = p0 + s * (p1 - p0), d = q1 - q0;
    const double e = d.squaredNorm();
    const double t = e > 0 ? std::clamp((p - q0).dot(d) / e, 0.0, 1.0) : 0.0;
    return (p - q0 - t * d).norm();
  };
  double lo = 0, hi = 1;
  for (int i = 0; i < 200; ++i) {
    const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
    if (inner(m1) < inner(m2))
      hi = m2;
    else
      lo = m1;
  }
  return std::min({inner(0.5 * (lo + hi)), inner(0.0), inner(1.0)});
}

TEST(Geometry, SegmentDistanceMatchesReferenceOnRandomPairs) {
  Rng rng(7);
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    Vec3 p0 = rand_vec(rng), p1 = rand_vec(rng), q0 = rand_vec(rng), q1 = rand_vec(rng);
    const int kind = i % 5;
    if (kind == 1) q1 = q0 + (p1 - p0) * rng.uniform(-2, 2);  // parallel
    if (kind == 2) p1 = p0;                                   // point vs segment
    if (kind == 3) p1 = p0, q1 = q0;                          // point vs point
    const SegmentDistance d = segment_distance(p0, p1, q0, q1);
    const double ref = reference(p0, p1, q0, q1);
    worst = std::max(worst, std::abs(d.distance - ref));
    ASSERT_NEAR(d.distance, ref, 1e-9) << "case " << i;
    ASSERT_NEAR((d.c1 - (p0 + d.s * (p1 - p0))).norm(), 0.0, 1e-12);
    ASSERT_NEAR((d.c2 - (q0 + d.t * (q1 - q0))).norm(), 0.0, 1e-12);
    ASSERT_GE(d.s, 0.0);
    ASSERT_LE(d.s, 1.0);
    ASSERT_GE(d.t, 0.0);
    ASSERT_LE(d.t, 1.0);
  }
  RecordProperty("worst_error", std::to_string(worst));
}

TEST(Geometry, EndPointAndInteriorCases) {
  // Crossing perpendicular segments 1 m apart in z: interior closest points.
  auto d = segment_distance({-1, 0, 0}, {1, 0, 0}, {0, -1, 1}, {0, 1, 1});
  EXPECT_NEAR(d.distance, 1.0, 1e-15);
  EXPECT_NEAR(d.s, 0.5, 1e-15);
  EXPECT_NEAR(d.t, 0.5, 1e-15);
  // The second segment beyond the first's end: end point of the first to the interior of the second.
  d = segment_distance({0, 0, 0}, {1, 0, 0}, {3, -1, 0}, {3, 1, 0});
  EXPECT_NEAR(d.distance, 2.0, 1e-15);
  EXPECT_EQ(d.s, 1.0);
  // Collinear, disjoint: end to end.
  d = segment_distance({0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0});
  EXPECT_NEAR(d.distance, 1.0, 1e-15);
  // Capsules overlapping by 0.1 m.
  EXPECT_NEAR(capsule_distance({0, 0, 0}, {1, 0, 0}, 0.1, {0, 0, 0.1}, {1, 0, 0.1}, 0.1), -0.1, 1e-15);
}

}  // namespace
}  // namespace cellmate
