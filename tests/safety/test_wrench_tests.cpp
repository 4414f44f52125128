// Seed 004 §7.1 (cellmate/safety/wrench_tests.hpp): τ_1, τ_2b, τ_s on the support-frame wrench, the latched safety
// stop and its release (unblocked AND hand away), the hand stop, stale and non-finite input, and no allocation.
#include <gtest/gtest.h>

#include <limits>

#include "../support/alloc_counter.hpp"
#include "cellmate/safety/wrench_tests.hpp"

using namespace cellmate;
using namespace cellmate::safety;
using cellmate::test::allocation_count;

namespace {

constexpr double kDt = 0.02;  // seed 004 L385: Δt = 20 ms

struct Rig {
  Rig() = default;
  explicit Rig(const WrenchTestParams& p) : wt(p) {}
  WrenchTests wt;
  WrenchTests::Input in;
  WrenchTests::Output out;
  double t = 0.0;
  void step(const Vec6& h, bool hand_near = false) {
    t += kDt;
    in.time_s = t;
    in.wrench_stamp_s = t;
    in.hand_stamp_s = t;
    in.S_h_E = h;
    in.hand_near = hand_near;
    wt.step(in, out);
  }
};

Vec6 axis(int i, double v) {
  Vec6 h = Vec6::Zero();
  h[i] = v;
  return h;
}

}  // namespace

TEST(WrenchTests, ThresholdsAreTheSeeds) {
  const WrenchTestParams p;
  EXPECT_EQ(p.tau_1[2], 40.0);                                         // seed 004 L410, eq. (20)
  EXPECT_GT(p.tau_1[0], 1e100);                                        // eq. (20): +∞ elsewhere
  EXPECT_EQ(p.tau_2b, (Vec6() << 70, 40, 70, 15, 15, 15).finished());  // seed 004 L414, eq. (23)
  EXPECT_EQ(p.tau_s, (Vec6() << 70, 70, 70, 25, 25, 25).finished());   // seed 004 L420, eq. (24)
  EXPECT_TRUE(WrenchTests::validate_params(p).ok());
  WrenchTestParams bad;
  bad.release_ratio = 1.5;
  EXPECT_FALSE(WrenchTests::validate_params(bad).ok());
  bad = {};
  bad.tau_s[3] = 0.0;
  EXPECT_FALSE(WrenchTests::validate_params(bad).ok());
}

TEST(WrenchTests, Tau1OnlyWatchesFzDuringTheConnectionAndFiresOnce) {
  Rig r;
  r.wt.set_phase(WrenchPhase::kConnect);
  r.step(axis(0, 60.0));  // f_x = 60 N: not watched by τ_1 (below τ_s)
  EXPECT_EQ(r.out.event, WrenchEvent::kNone);
  r.step(axis(2, 39.0));
  EXPECT_EQ(r.out.event, WrenchEvent::kNone);
  r.step(axis(2, -41.0));  // magnitude: the contact may push either way in S
  EXPECT_EQ(r.out.event, WrenchEvent::kPReached);
  EXPECT_EQ(r.out.reason, WrenchReason::kPReached);
  EXPECT_EQ(r.out.axis, 2);
  EXPECT_FALSE(r.out.stop);
  r.step(axis(2, 45.0));  // sustained: no second event until the phase is set again
  EXPECT_EQ(r.out.event, WrenchEvent::kNone);
  // Not in another phase.
  r.wt.set_phase(WrenchPhase::kOther);
  r.step(axis(2, 45.0));
  EXPECT_EQ(r.out.event, WrenchEvent::kNone);
}

TEST(WrenchTests, Tau2bCompletesTheClosureOnFyBetween40And70) {
  Rig r;
  r.wt.set_phase(WrenchPhase::kClose);
  r.step((Vec6() << 60, 39, 60, 14, 14, 14).finished());
  EXPECT_EQ(r.out.event, WrenchEvent::kNone);
  r.step(axis(1, 45.0));  // L416: the relevant force appears along S y
  EXPECT_EQ(r.out.event, WrenchEvent::kClosureComplete);
  EXPECT_EQ(r.out.axis, 1);
  EXPECT_EQ(r.out.state, WrenchState::kRun);
  // Above τ_s on x (and τ_2b): the stop wins, no event.
  r.wt.set_phase(WrenchPhase::kClose);
  r.step(axis(0, 75.0));
  EXPECT_EQ(r.out.event, WrenchEvent::kNone);
  EXPECT_EQ(r.out.state, WrenchState::kSafetyStop);
  EXPECT_EQ(r.out.reason, WrenchReason::kOverload);
  EXPECT_EQ(r.out.axis, 0);
}

TEST(WrenchTests, SafetyStopLatchesAndResumesOnlyUnblockedWithTheHandAway) {
  Rig r;
  r.step(axis(4, 20.0));
  EXPECT_EQ(r.out.state, WrenchState::kRun);
  r.step(axis(4, -26.0));  // |m_y| > 25 N·m: jam (seed 004 L469)
  EXPECT_EQ(r.out.state, WrenchState::kSafetyStop);
  EXPECT_TRUE(r.out.transition);
  EXPECT_TRUE(r.out.stop);
  EXPECT_NEAR(r.out.overload_ratio, 26.0 / 25.0, 1e-12);
  // Below τ_s but above the release (0.8 · 25 = 20 N·m): still stopped (the seed's literal rule would resume).
  r.step(axis(4, 22.0));
  EXPECT_EQ(r.out.state, WrenchState::kSafetyStop);
  EXPECT_FALSE(r.out.transition);
  EXPECT_EQ(r.out.reason, WrenchReason::kOverload);
  // Unblocked but the hand near the tool: still stopped (L375).
  r.step(axis(4, 5.0), true);
  EXPECT_EQ(r.out.state, WrenchState::kSafetyStop);
  // Unblocked, hand report stale: still stopped.
  r.t += kDt;
  r.in.time_s = r.t, r.in.wrench_stamp_s = r.t, r.in.hand_stamp_s = r.t - 0.2, r.in.hand_near = false;
  r.in.S_h_E = axis(4, 5.0);
  r.wt.step(r.in, r.out);
  EXPECT_EQ(r.out.state, WrenchState::kSafetyStop);
  // Unblocked and hand away: resume.
  r.step(axis(4, 5.0), false);
  EXPECT_EQ(r.out.state, WrenchState::kRun);
  EXPECT_TRUE(r.out.transition);
  EXPECT_EQ(r.out.reason, WrenchReason::kUnblockedHandAway);
  // release_ratio = 1: the seed's literal rule, below τ_s resumes.
  WrenchTestParams lit;
  lit.release_ratio = 1.0;
  Rig r2(lit);
  r2.step(axis(0, 80.0));
  r2.step(axis(0, 69.0));
  EXPECT_EQ(r2.out.state, WrenchState::kRun);
}

TEST(WrenchTests, HandStopIsNotLatched) {
  Rig r;
  r.step(Vec6::Zero(), true);
  EXPECT_EQ(r.out.state, WrenchState::kHandStop);
  EXPECT_EQ(r.out.reason, WrenchReason::kHandNear);
  r.step(Vec6::Zero(), true);
  EXPECT_EQ(r.out.state, WrenchState::kHandStop);
  r.step(Vec6::Zero(), false);
  EXPECT_EQ(r.out.state, WrenchState::kRun);
  EXPECT_EQ(r.out.reason, WrenchReason::kHandAway);
  // An invalid hand report stops too.
  r.in.hand_valid = false;
  r.step(Vec6::Zero(), false);
  EXPECT_EQ(r.out.state, WrenchState::kHandStop);
  EXPECT_EQ(r.out.reason, WrenchReason::kHandNotValid);
  r.in.hand_valid = true;
  r.step(Vec6::Zero(), false);
  EXPECT_EQ(r.out.state, WrenchState::kRun);
  // A safety stop during a hand stop latches over it.
  r.step(axis(2, 90.0), true);
  EXPECT_EQ(r.out.state, WrenchState::kSafetyStop);
}

TEST(WrenchTests, StaleOrNonFiniteWrenchStops) {
  Rig r;
  r.step(Vec6::Zero());
  ASSERT_EQ(r.out.state, WrenchState::kRun);
  r.t += kDt;
  r.in.time_s = r.t;
  r.in.wrench_stamp_s = r.t - 0.06;  // > 50 ms old
  r.in.S_h_E.setZero();
  r.wt.step(r.in, r.out);
  EXPECT_EQ(r.out.state, WrenchState::kSafetyStop);
  EXPECT_EQ(r.out.reason, WrenchReason::kWrenchStale);
  r.step(Vec6::Zero());
  EXPECT_EQ(r.out.state, WrenchState::kRun);
  r.step(axis(3, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(r.out.state, WrenchState::kSafetyStop);
  EXPECT_EQ(r.out.reason, WrenchReason::kNonFiniteWrench);
  r.in.wrench_valid = false;
  r.step(Vec6::Zero());
  EXPECT_EQ(r.out.reason, WrenchReason::kWrenchNotValid);
  r.in.wrench_valid = true;
  r.step(Vec6::Zero());
  EXPECT_EQ(r.out.state, WrenchState::kRun);
  // Invalid parameters: always stopped.
  WrenchTestParams bad;
  bad.max_hand_age_s = -1.0;
  Rig r2(bad);
  r2.step(Vec6::Zero());
  EXPECT_EQ(r2.out.state, WrenchState::kSafetyStop);
  EXPECT_EQ(r2.out.reason, WrenchReason::kInvalidParams);
}

TEST(WrenchTests, StepAllocatesNothing) {
  Rig r;
  r.wt.set_phase(WrenchPhase::kClose);
  const long before = allocation_count();
  for (int k = 0; k < 1000; ++k) r.step(axis(k % 6, (k % 50) * 2.0), k % 7 == 0);
  EXPECT_EQ(allocation_count() - before, 0);
}
