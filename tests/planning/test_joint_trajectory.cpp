// The joint trajectory and the smooth stop (cellmate/planning/joint_trajectory.hpp), moved from the occlusion pick
// cell: waypoints reached at the segment ends with zero velocity, the quintic duration rule, velocity the
// derivative of position, each joint within scale · v_max, the stop's continuity, duration and end point, and no
// allocation in eval() and set_line().
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/planning/joint_trajectory.hpp"

using namespace cellmate;
using namespace cellmate::planning;
using cellmate::test::allocation_count;

namespace {
JointVector vec(std::initializer_list<double> v) {
  JointVector q(int(v.size()));
  int i = 0;
  for (double x : v) q[i++] = x;
  return q;
}
}  // namespace

TEST(JointTrajectory, QuinticSegmentsThroughTheWaypoints) {
  const JointVector v_max = vec({1.0, 2.0, 0.5});
  const std::vector<JointVector> w = {vec({0, 0, 0}), vec({1.0, -1.0, 0.1}), vec({1.0, -1.0, 0.1}),
                                      vec({0.2, 0.5, -0.1})};
  JointTrajectory tr;
  tr.set(w, v_max, 0.5, 2.0);
  ASSERT_EQ(tr.t_end.size(), 3u);
  // T = max(0.3, 1.875 |Δq_j| / (scale v_max_j)): joint 0 leads the first segment (3.75 s), the repeated waypoint
  // takes the 0.3 s minimum, joint 0 leads the last (1.875 · 0.8 / 0.5 = 3 s; joint 1: 1.5 · 1.875 / 1 = 2.8125).
  EXPECT_DOUBLE_EQ(tr.t_end[0], 3.75);
  EXPECT_DOUBLE_EQ(tr.t_end[1], 3.75 + 0.3);
  EXPECT_DOUBLE_EQ(tr.t_end[2], 3.75 + 0.3 + 3.0);
  EXPECT_DOUBLE_EQ(quintic_segment_time(w[0], w[1], v_max, 0.5), 3.75);
  JointVector q, dq;
  EXPECT_FALSE(tr.eval(2.0, q, dq));
  EXPECT_TRUE(q.isApprox(w[0]));
  EXPECT_LT(dq.norm(), 1e-12);
  EXPECT_FALSE(tr.eval(2.0 + 3.75, q, dq));
  EXPECT_LT((q - w[1]).norm(), 1e-12);
  EXPECT_LT(dq.norm(), 1e-12);
  EXPECT_TRUE(tr.eval(2.0 + tr.duration() + 0.1, q, dq));
  EXPECT_EQ(q, w[3]);
  EXPECT_EQ(dq.norm(), 0.0);
  // The velocity is the derivative of the position, and within scale · v_max (15/8 of the mean at the middle).
  JointVector qa, qb, dqa;
  double peak0 = 0;
  for (double t = 2.0; t < 2.0 + tr.duration(); t += 0.01) {
    tr.eval(t, qa, dqa);
    tr.eval(t + 1e-6, qb, dq);
    EXPECT_LT(((qb - qa) / 1e-6 - dqa).cwiseAbs().maxCoeff(), 1e-4) << t;
    for (int j = 0; j < 3; ++j) EXPECT_LE(std::abs(dqa[j]), 0.5 * v_max[j] + 1e-9) << t;
    if (t < 2.0 + 3.75) peak0 = std::max(peak0, std::abs(dqa[0]));
  }
  EXPECT_NEAR(peak0, 0.5, 1e-3);
}

TEST(JointTrajectory, SetLineAndEvalAllocateNothing) {
  JointTrajectory tr;
  tr.reserve();
  const JointVector v_max = JointVector::Constant(6, 1.5);
  JointVector a = JointVector::Zero(6), b = JointVector::Constant(6, 0.7), q, dq;
  Rng rng(3);
  double sum = 0;
  const long before = allocation_count();
  for (int k = 0; k < 2000; ++k) {
    if (k % 100 == 0) {
      for (int j = 0; j < 6; ++j) b[j] = rng.uniform(-2, 2);
      tr.set_line(a, b, v_max, 0.5, k * 1e-3);
      a = b;
    }
    tr.eval(k * 1e-3, q, dq);
    sum += q.sum() + dq.sum();
  }
  EXPECT_EQ(allocation_count() - before, 0);
  EXPECT_TRUE(std::isfinite(sum));
  JointTrajectory empty;
  EXPECT_FALSE(empty.active());
  EXPECT_TRUE(empty.eval(0.0, q, dq));
}

TEST(SmoothStop, ContinuousToRestWithTheStatedDurationAndEnd) {
  const JointVector q0 = vec({0.3, -0.2, 1.0}), dq0 = vec({0.6, -1.2, 0.0});
  SmoothStop st;
  st.start(5.0, q0, dq0, 3.0);
  // T = max(0.1, 1.5 · 1.2 / 3) = 0.6 s; it travels q̇0 T / 2.
  EXPECT_DOUBLE_EQ(st.T, 0.6);
  EXPECT_TRUE((st.end() - (q0 + dq0 * 0.3)).norm() < 1e-15);
  JointVector q, dq, qb, dqb;
  st.eval(5.0, q, dq);
  EXPECT_EQ(q, q0);
  EXPECT_TRUE((dq - dq0).norm() < 1e-15);
  double peak_decel = 0;
  for (double t = 5.0; t < 5.6; t += 0.005) {
    st.eval(t, q, dq);
    st.eval(t + 1e-6, qb, dqb);
    EXPECT_LT(((qb - q) / 1e-6 - dq).cwiseAbs().maxCoeff(), 1e-4);
    peak_decel = std::max(peak_decel, ((dqb - dq) / 1e-6).cwiseAbs().maxCoeff());
    EXPECT_FALSE(st.finished(t));
  }
  EXPECT_NEAR(peak_decel, 3.0, 1e-3);  // the peak deceleration asked for, on the fastest joint
  st.eval(5.6, q, dq);
  EXPECT_LT((q - st.end()).norm(), 1e-12);
  EXPECT_LT(dq.norm(), 1e-12);
  EXPECT_TRUE(st.finished(5.6 + 1e-12));  // 5.6 − 5.0 rounds below 0.6
  st.eval(9.0, q, dq);                    // clamped after the end
  EXPECT_LT((q - st.end()).norm(), 1e-12);
  // A slow arm: the 0.1 s minimum.
  st.start(0.0, q0, dq0 * 0.01, 3.0);
  EXPECT_DOUBLE_EQ(st.T, 0.1);
  // eval() allocates nothing.
  const long before = allocation_count();
  for (int k = 0; k < 1000; ++k) st.eval(k * 1e-4, q, dq);
  EXPECT_EQ(allocation_count() - before, 0);
}
