// cellmate/planning/rzeppa_trajectory.hpp — the joint-space nominal trajectory of the Rzeppa assembly (seed 004
// §5.1, §5.3): the five primitives of eq. (12) split from the joint values of eq. (11), the last-joint shifts of
// eqs. (5) and (13), and the concatenation of eq. (14).
//
// Contract. split_primitives() takes the joint values recorded while tracking eq. (10) (one per way pose,
// track_way_poses) and the marks of the named way poses (I, P, O, P, C, P, I; make_way_sequence) and returns
// T1 = {q_I … q_P}, T2a = {q_P … q_O}, T2b = {q_O … q_P … q_C}, T2c = {q_C … q_P}, T3 = {q_P … q_I}; a mark out of
// order or range is an error. assemble() applies eq. (13) and concatenates eq. (14):
//   T = T1 ∪ (T2a^b ∪ T2b^b ∪ T2c^b ∪ T2d^b for b = II … VI) ∪ T3,
// where T_step^b = T_step + s_b·e_j (s_II = 0, s_{b+1} = s_b + Δq_j^b, e_j the last joint's unit vector) and
// T2d^b takes the last joint linearly from s_b to s_b + Δq_j^b (pivot_samples intervals) at q_P. Segments after
// the first drop their first sample, which equals the previous segment's last (the union of eq. (14)). Offline.
//
// Choices the seed leaves open:
//  - Ball numbering: ball I is in the pre-assembled joint (L214–218: five insertions II…VI); eq. (13)'s
//    Δq^I = 0 (L285) makes ball II's primitives the identified ones. The shifts are eq. (5) (L220–222); their sum
//    is 0, so T3 is unshifted and the joint ends where it began.
//  - The pivot of step 2(d) is "the linear interpolation" of eq. (13) (L285); its number of samples is not
//    given (default 50, i.e. 1 s at 20 ms per way point: the paper's 2.5 s per ball include the controller's
//    smoothing, L455).
//  - last_joint_shift_range(): the cumulative shifts span [−π, +π/3] (−2π/3, −π, −π/3, +π/3, 0). To keep every
//    shifted primitive within the last joint's limits [l, u], the identified primitives must keep q_j within
//    [l − min s, u − max s]: that is "the available range for joint k" of eq. (21) (L389) that the CLIK of the
//    identification should use for the last joint (available_last_joint_range()).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"

namespace cellmate::planning {

struct RzeppaPrimitives {
  std::vector<JointVector> t1, t2a, t2b, t2c, t3;  ///< eq. (12)
};
Result<RzeppaPrimitives> split_primitives(const std::vector<JointVector>& q, const std::array<int, 7>& marks);

/// Eq. (5): Δq_j after balls II … VI (seed 004 L220–222).
inline constexpr std::array<double, 5> kRzeppaPivotShifts = {
    -2.0943951023931957, -1.0471975511965976, 2.0943951023931957, 2.0943951023931957, -1.0471975511965976};

enum class RzeppaStep : std::uint8_t { k1, k2a, k2b, k2c, k2d, k3 };
const char* to_string(RzeppaStep s) noexcept;

struct RzeppaSegment {
  RzeppaStep step = RzeppaStep::k1;
  int ball = 0;   ///< 2 … 6 (II … VI) for steps 2a–2d, 0 for steps 1 and 3
  int begin = 0;  ///< first index in RzeppaTrajectory::q
  int end = 0;    ///< one past the last
};
struct RzeppaTrajectory {
  std::vector<JointVector> q;  ///< eq. (4)/(14)
  std::vector<RzeppaSegment> segments;
};
struct RzeppaAssemblyOptions {
  std::array<double, 5> shifts = kRzeppaPivotShifts;
  int pivot_samples = 50;
};
Result<RzeppaTrajectory> assemble(const RzeppaPrimitives& p, const RzeppaAssemblyOptions& options = {});

/// [min, max] over b of the cumulative shift s_b (including s_II = 0 and the partial sums).
Vec2 last_joint_shift_range(const std::array<double, 5>& shifts = kRzeppaPivotShifts);
/// [lower − min s, upper − max s]: the last joint's range that keeps every shifted primitive within [lower, upper].
Vec2 available_last_joint_range(double lower, double upper, const std::array<double, 5>& shifts = kRzeppaPivotShifts);

}  // namespace cellmate::planning
