// The nominal joint trajectory of the Rzeppa assembly (cellmate/planning/rzeppa_trajectory.hpp): the primitives of
// eq. (12), the shifts of eqs. (5) and (13), the concatenation of eq. (14).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "cellmate/planning/rzeppa_trajectory.hpp"

using namespace cellmate;
using namespace cellmate::planning;

namespace {
constexpr double kPi = 3.141592653589793;

// A synthetic eq. (11) on the marks I, P, O, P, C, P, I = 0, 5, 12, 19, 27, 34, 39: a path value v, 1 at I, 0 at P,
// −0.5 at O, 0.6 at C, linear in between, and q_j = 0.1·j + 0.3·v·(j + 1)/7 (the same q at the three P's and the
// two I's, as tracking gives).
std::vector<JointVector> recorded(int n) {
  const int m[7] = {0, 5, 12, 19, 27, 34, 39};
  const double v_at[7] = {1, 0, -0.5, 0, 0.6, 0, 1};
  std::vector<JointVector> q;
  for (int i = 0; i < n; ++i) {
    int k = 0;
    while (k < 5 && i > m[k + 1]) ++k;
    const double f = static_cast<double>(i - m[k]) / (m[k + 1] - m[k]);
    const double v = v_at[k] + f * (v_at[k + 1] - v_at[k]);
    JointVector x(7);
    for (int j = 0; j < 7; ++j) x[j] = 0.1 * j + 0.3 * v * (j + 1) / 7;
    q.push_back(x);
  }
  return q;
}
}  // namespace

TEST(RzeppaTrajectory, ShiftsOfEq5) {
  // Seed 004 L220–222: −2π/3, −π/3, 2π/3, 2π/3, −π/3; their sum is 0 (L224: back to the initial configuration).
  double sum = 0;
  for (double d : kRzeppaPivotShifts) sum += d;
  EXPECT_NEAR(sum, 0.0, 1e-15);
  const Vec2 r = last_joint_shift_range();
  EXPECT_NEAR(r[0], -kPi, 1e-15);
  EXPECT_NEAR(r[1], kPi / 3, 1e-15);
  const Vec2 a = available_last_joint_range(-170 * kPi / 180, 170 * kPi / 180);
  EXPECT_NEAR(a[0], 10 * kPi / 180, 1e-12);
  EXPECT_NEAR(a[1], 110 * kPi / 180, 1e-12);
}

TEST(RzeppaTrajectory, PrimitivesAndConcatenationOfEqs12To14) {
  const std::vector<JointVector> q = recorded(40);
  const std::array<int, 7> marks = {0, 5, 12, 19, 27, 34, 39};
  const RzeppaPrimitives p = *split_primitives(q, marks);
  EXPECT_EQ(p.t1.size(), 6u);  // q_I … q_P
  EXPECT_EQ(p.t2a.front(), q[5]);
  EXPECT_EQ(p.t2a.back(), q[12]);  // q_P … q_O
  EXPECT_EQ(p.t2b.front(), q[12]);
  EXPECT_EQ(p.t2b.back(), q[27]);  // q_O … q_P … q_C
  EXPECT_EQ(p.t2c.back(), q[34]);  // q_C … q_P
  EXPECT_EQ(p.t3.back(), q[39]);   // q_P … q_I
  RzeppaAssemblyOptions o;
  o.pivot_samples = 10;
  const RzeppaTrajectory t = *assemble(p, o);
  ASSERT_EQ(t.segments.size(), 22u);  // T1, 5 × (2a, 2b, 2c, 2d), T3
  EXPECT_EQ(t.segments.front().step, RzeppaStep::k1);
  EXPECT_EQ(t.segments.back().step, RzeppaStep::k3);
  const double expected_shift[5] = {0, -2 * kPi / 3, -kPi, -kPi / 3, kPi / 3};
  for (int b = 0; b < 5; ++b) {
    for (int k = 0; k < 4; ++k) {
      const RzeppaSegment& s = t.segments[static_cast<std::size_t>(1 + 4 * b + k)];
      EXPECT_EQ(s.ball, b + 2);
      EXPECT_EQ(static_cast<int>(s.step), static_cast<int>(RzeppaStep::k2a) + k);
    }
    // 2a of ball b: the identified 2a (from its second sample) with q7 shifted by s_b, the other joints unchanged.
    const RzeppaSegment& a = t.segments[static_cast<std::size_t>(1 + 4 * b)];
    for (int i = a.begin; i < a.end; ++i) {
      const JointVector& ref = p.t2a[static_cast<std::size_t>(i - a.begin + 1)];
      EXPECT_NEAR(t.q[static_cast<std::size_t>(i)][6] - ref[6], expected_shift[b], 1e-12);
      EXPECT_EQ(t.q[static_cast<std::size_t>(i)].head(6), ref.head(6));
    }
    // 2d: at q_P, q7 linear from s_b to s_b + Δq^b.
    const RzeppaSegment& d = t.segments[static_cast<std::size_t>(4 + 4 * b)];
    EXPECT_EQ(d.end - d.begin, 10);
    for (int i = d.begin; i < d.end; ++i) {
      const double frac = static_cast<double>(i - d.begin + 1) / 10;
      EXPECT_NEAR(t.q[static_cast<std::size_t>(i)][6] - p.t2c.back()[6],
                  expected_shift[b] + frac * kRzeppaPivotShifts[static_cast<std::size_t>(b)], 1e-12);
      EXPECT_EQ(t.q[static_cast<std::size_t>(i)].head(6), p.t2c.back().head(6));
    }
  }
  // Contiguous, starting at q_I and ending at q_I (T3 unshifted), no jump larger than a primitive's step or a pivot
  // step.
  EXPECT_EQ(t.q.front(), q[0]);
  EXPECT_LT((t.q.back() - q[39]).norm(), 1e-12);
  for (std::size_t s = 1; s < t.segments.size(); ++s) EXPECT_EQ(t.segments[s].begin, t.segments[s - 1].end);
  EXPECT_EQ(t.segments.back().end, static_cast<int>(t.q.size()));
  for (std::size_t i = 1; i < t.q.size(); ++i)
    EXPECT_LE((t.q[i] - t.q[i - 1]).cwiseAbs().maxCoeff(), std::max(0.3 * 0.6 / 7, 2 * kPi / 3 / 10) + 1e-12) << i;
}

TEST(RzeppaTrajectory, BadInputIsRefused) {
  const std::vector<JointVector> q = recorded(40);
  EXPECT_FALSE(split_primitives(q, {0, 5, 5, 19, 27, 34, 39}).ok());   // not increasing
  EXPECT_FALSE(split_primitives(q, {0, 5, 12, 19, 27, 34, 40}).ok());  // past the end
  EXPECT_FALSE(split_primitives(q, {1, 5, 12, 19, 27, 34, 39}).ok());  // not from q_I
  RzeppaPrimitives empty;
  EXPECT_FALSE(assemble(empty).ok());
  RzeppaPrimitives p = *split_primitives(q, {0, 5, 12, 19, 27, 34, 39});
  RzeppaAssemblyOptions o;
  o.shifts[2] = std::nan("");
  EXPECT_FALSE(assemble(p, o).ok());
  o = RzeppaAssemblyOptions{};
  o.pivot_samples = 0;
  EXPECT_FALSE(assemble(p, o).ok());
}
