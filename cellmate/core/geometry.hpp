// cellmate/core/geometry.hpp — closest points between segments, the primitive of every clearance check
// (human–robot separation, link–sight-line distance of seed 003 §5, capsule collision envelopes).
#pragma once

#include "cellmate/core/types.hpp"

namespace cellmate {

struct SegmentDistance {
  double distance = 0.0;  ///< m, |c1 − c2|
  double s = 0.0;         ///< parameter of c1 on the first segment, in [0, 1]
  double t = 0.0;         ///< parameter of c2 on the second segment, in [0, 1]
  Vec3 c1 = Vec3::Zero();
  Vec3 c2 = Vec3::Zero();
};

/// Shortest distance between segments [p0, p1] and [q0, q1], with the closest points. Handles degenerate
/// (point) segments and parallel segments (then one of the closest pairs is returned). Minimises
/// |p0 + s (p1 − p0) − q0 − t (q1 − q0)|² over the unit square: interior stationary point if it lies inside,
/// else the best of the clamped edges — the end-point cases spelled out in seed 003 eqs. (18)–(22).
SegmentDistance segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) noexcept;

/// Distance between two capsules (segment + radius); negative when they overlap (penetration depth).
inline double capsule_distance(const Vec3& a0, const Vec3& a1, double ra, const Vec3& b0, const Vec3& b1,
                               double rb) noexcept {
  return segment_distance(a0, a1, b0, b1).distance - ra - rb;
}

}  // namespace cellmate
