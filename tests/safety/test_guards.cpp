// The force guard and the grasp monitor (cellmate/safety/force_guard.hpp, grasp_monitor.hpp): debouncing by time
// and samples, disarming, non-finite input, each slip test on its own, and no allocation in step().
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "../support/alloc_counter.hpp"
#include "cellmate/safety/force_guard.hpp"
#include "cellmate/safety/grasp_monitor.hpp"

using namespace cellmate;
using namespace cellmate::safety;
using cellmate::test::allocation_count;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDt = 1e-3;
}  // namespace

TEST(ForceGuard, TripsOnlyWhenSustainedForTheDebounceTime) {
  // 40 N for 10 samples of 2⁻¹⁰ s (binary fractions: the times and their differences are exact).
  constexpr double kStep = 1.0 / 1024;
  ForceGuard g = *ForceGuard::create({40.0, 10 * kStep, 1});
  ForceGuard::Input in;
  ForceGuard::Output out;
  // A 5 ms impact peak of 120 N does not trip.
  int trips = 0;
  for (int k = 0; k < 5; ++k) {
    in.time_s = k * kDt, in.force_N = 120.0;
    trips += g.step(in, out) == ForceGuardStatus::kAbort;
    EXPECT_TRUE(out.above);
    EXPECT_EQ(out.reason, ForceGuardReason::kOverload);
  }
  in.time_s = 5 * kDt, in.force_N = 3.0;
  EXPECT_EQ(g.step(in, out), ForceGuardStatus::kOk);
  EXPECT_EQ(trips, 0);
  // Sustained: trips when t − since ≥ the debounce, i.e. at the 11th sample above; then restarts.
  int first = -1;
  for (int k = 0; k < 40; ++k) {
    in.time_s = 1.0 + k * kStep, in.force_N = 50.0;
    g.step(in, out);
    if (out.abort && first < 0) first = k;
    if (out.abort) ++trips;
  }
  EXPECT_EQ(first, 10);
  EXPECT_EQ(trips, 3);  // at k = 10, 21, 32: each needs the full hold again
  // At exactly the threshold: not above.
  in.force_N = 40.0;
  EXPECT_EQ(g.step(in, out), ForceGuardStatus::kOk);
}

TEST(ForceGuard, MinSamplesDisarmedInvalidAndNonFinite) {
  ForceGuardParams p;
  p.debounce_s = 0.0;
  p.min_samples = 3;
  ForceGuard g = *ForceGuard::create(p);
  ForceGuard::Input in;
  ForceGuard::Output out;
  in.force_N = 100.0;
  for (int k = 0; k < 2; ++k) {
    in.time_s = k * kDt;
    EXPECT_EQ(g.step(in, out), ForceGuardStatus::kAbove);
    EXPECT_EQ(out.samples_above, k + 1);
  }
  // Disarmed in between: the count is forgotten.
  in.armed = false;
  EXPECT_EQ(g.step(in, out), ForceGuardStatus::kOk);
  EXPECT_EQ(out.reason, ForceGuardReason::kDisarmed);
  in.armed = true;
  for (int k = 0; k < 2; ++k) EXPECT_EQ(g.step(in, out), ForceGuardStatus::kAbove);
  in.valid = false;
  EXPECT_EQ(g.step(in, out), ForceGuardStatus::kOk);
  EXPECT_EQ(out.reason, ForceGuardReason::kInputNotValid);
  in.valid = true;
  for (int k = 0; k < 2; ++k) EXPECT_EQ(g.step(in, out), ForceGuardStatus::kAbove);
  EXPECT_EQ(g.step(in, out), ForceGuardStatus::kAbort);
  // NaN force (or time) while armed: abort at once, with the reason.
  in.force_N = kNaN;
  EXPECT_EQ(g.step(in, out), ForceGuardStatus::kAbort);
  EXPECT_EQ(out.reason, ForceGuardReason::kNonFiniteInput);
  in.force_N = 1.0, in.time_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(g.step(in, out), ForceGuardStatus::kAbort);
  // Bad parameters are refused.
  EXPECT_FALSE(ForceGuard::create({0.0, 0.01, 1}).ok());
  EXPECT_FALSE(ForceGuard::create({40.0, -1.0, 1}).ok());
  EXPECT_FALSE(ForceGuard::create({40.0, 0.01, 0}).ok());
  EXPECT_FALSE(ForceGuard::create({kNaN, 0.01, 1}).ok());
}

TEST(GraspMonitor, TooNarrowDebounced) {
  GraspMonitorParams p;
  p.min_width_m = 0.03;
  p.debounce_s = 0.03;
  GraspMonitor g = *GraspMonitor::create(p);
  GraspMonitor::Input in;
  GraspMonitor::Output out;
  in.armed = true;
  in.width_m = 0.06;
  EXPECT_EQ(g.step(in, out), GraspStatus::kHeld);
  // Narrow for 20 ms, then back: no slip.
  for (int k = 0; k < 20; ++k) {
    in.time_s = k * kDt, in.width_m = 0.01;
    EXPECT_EQ(g.step(in, out), GraspStatus::kSuspect);
    EXPECT_EQ(out.cause, SlipCause::kTooNarrow);
  }
  in.width_m = 0.06;
  EXPECT_EQ(g.step(in, out), GraspStatus::kHeld);
  // Narrow for 30 ms: slipped at the 31st sample.
  int at = -1;
  for (int k = 0; k < 40 && at < 0; ++k) {
    in.time_s = 1.0 + k * 0.001, in.width_m = 0.005;
    if (g.step(in, out) == GraspStatus::kSlipped) at = k;
  }
  EXPECT_EQ(at, 30);
  // Not armed (nothing held): nothing is reported and the count is forgotten.
  in.armed = false;
  EXPECT_EQ(g.step(in, out), GraspStatus::kNotArmed);
  EXPECT_FALSE(out.violation);
}

TEST(GraspMonitor, WidthChangeFromTheGraspLoadAndNonFiniteWidth) {
  GraspMonitorParams p;
  p.max_width_change_m = 0.004;
  p.min_load_N = 0.2;
  GraspMonitor g = *GraspMonitor::create(p);  // debounce 0: at once
  GraspMonitor::Input in;
  GraspMonitor::Output out;
  in.armed = true;
  in.reference_width_m = 0.030;
  in.width_m = 0.033;
  EXPECT_EQ(g.step(in, out), GraspStatus::kHeld);
  EXPECT_NEAR(out.width_change_m, 0.003, 1e-15);
  in.width_m = 0.0345;  // wider by 4.5 mm: turned between the pads
  EXPECT_EQ(g.step(in, out), GraspStatus::kSlipped);
  EXPECT_EQ(out.cause, SlipCause::kWidthChanged);
  in.width_m = 0.025;  // narrower by 5 mm: slipped out
  EXPECT_EQ(g.step(in, out), GraspStatus::kSlipped);
  // Without a reference width the change test is off.
  in.reference_width_m = kNaN;
  EXPECT_EQ(g.step(in, out), GraspStatus::kHeld);
  // The wrist's load: only when valid.
  in.load_N = 0.05;
  EXPECT_EQ(g.step(in, out), GraspStatus::kHeld);
  in.load_valid = true;
  EXPECT_EQ(g.step(in, out), GraspStatus::kSlipped);
  EXPECT_EQ(out.cause, SlipCause::kLoadLost);
  in.load_N = 0.5;
  EXPECT_EQ(g.step(in, out), GraspStatus::kHeld);
  // A NaN width: not known to be held.
  in.width_m = kNaN;
  EXPECT_EQ(g.step(in, out), GraspStatus::kSlipped);
  EXPECT_EQ(out.cause, SlipCause::kNonFiniteWidth);
  EXPECT_FALSE(GraspMonitor::create({-0.01, 0.004, 0.0, 0.0}).ok());
  EXPECT_FALSE(GraspMonitor::create({0.0, 0.0, 0.0, 0.0}).ok());
  EXPECT_FALSE(GraspMonitor::create({0.0, 0.004, 0.0, kNaN}).ok());
}

TEST(Guards, StepAllocatesNothingOverManySteps) {
  ForceGuard f = *ForceGuard::create({});
  GraspMonitorParams gp;
  gp.min_width_m = 0.03, gp.max_width_change_m = 0.004, gp.debounce_s = 0.03;
  GraspMonitor g = *GraspMonitor::create(gp);
  ForceGuard::Input fi;
  ForceGuard::Output fo;
  GraspMonitor::Input gi;
  GraspMonitor::Output go;
  gi.armed = true, gi.reference_width_m = 0.06;
  int trips = 0;
  const long before = allocation_count();
  for (int k = 0; k < 100000; ++k) {
    fi.time_s = gi.time_s = k * kDt;
    fi.force_N = 30.0 + 20.0 * std::sin(k * 0.01);
    fi.armed = k % 7000 < 6000;
    gi.width_m = 0.06 + 0.04 * std::sin(k * 0.003);
    trips += f.step(fi, fo) == ForceGuardStatus::kAbort;
    trips += g.step(gi, go) == GraspStatus::kSlipped;
  }
  EXPECT_EQ(allocation_count() - before, 0);
  EXPECT_GT(trips, 0);
}
