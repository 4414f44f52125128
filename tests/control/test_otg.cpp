// The jerk-limited online trajectory generator (cellmate/control/otg.hpp; issue 22 §3, for the joint reference of
// seed 004 §4.3 L178–200): rest-to-rest durations against a closed form derived here, random campaigns (1 DOF
// and 7 DOF, seeds and ranges stated) checking the end state, the limits on every segment and the
// synchronisation, the online use (a target changed every 20 ms, stepped at 1 ms), bad input refused with a
// safe hold, and no allocation in update().
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "../support/alloc_counter.hpp"
#include "cellmate/control/otg.hpp"
#include "cellmate/core/rng.hpp"

using namespace cellmate;
using namespace cellmate::control;
using cellmate::test::allocation_count;

namespace {

/// Rest-to-rest minimum duration, derived independently of otg.cpp. A symmetric move of distance D: accelerate to
/// a peak velocity v_p, cruise, decelerate. The acceleration phase reaches a_max iff v_p ≥ a_max²/j_max; then it
/// lasts v_p/a + a/j and covers v_p (v_p/a + a/j)/2, otherwise it lasts 2√(v_p/j) and covers v_p √(v_p/j).
double closed_form_duration(double D, double V, double A, double J) {
  D = std::abs(D);
  if (D == 0.0) return 0.0;
  const double v_acc = A * A / J;  // peak velocity from which a_max is reached
  // Case 1: v_max reached (then a cruise of (D − d_acc·2)/V).
  const double t_acc_V = V >= v_acc ? V / A + A / J : 2.0 * std::sqrt(V / J);
  const double d_two_V = V * t_acc_V;  // accelerate to V and back to 0, no cruise
  if (D >= d_two_V) return D / V + t_acc_V;
  // Case 2: v_max not reached, a_max reached: D = v_p²/A + v_p A/J.
  const double vp2 = 0.5 * A * (-A / J + std::sqrt(A * A / (J * J) + 4.0 * D / A));
  if (vp2 >= v_acc) return 2.0 * (vp2 / A + A / J);
  // Case 3: neither: D = 2 v_p^{3/2} / √J, T = 4 √(v_p / J).
  const double vp3 = std::cbrt(D * D * J / 4.0);
  return 4.0 * std::sqrt(vp3 / J);
}

constexpr double kLimitTol = 1e-9;  // relative excess of a limit allowed (rounding)
constexpr double kEndTol = 1e-8;    // |integrated end state − target|, joint units

struct Check {
  double max_end_p = 0, max_end_v = 0, max_end_a = 0;           // |integrated end − target|
  double max_v_excess = 0, max_a_excess = 0, max_j_excess = 0;  // relative to the limit, after the brake
};

/// Walks the segments: from the first segment end at which the state is within the limits (see within(); an
/// initial state beyond them is braked back first), |a| at segment ends (a is linear), |v| at segment ends and at the
/// vertex where a crosses 0 inside a segment (v is quadratic): the exact extrema, not samples. |j| everywhere.
void check_profile(const OtgProfile& pr, double V, double A, double J, Check& c) {
  double p = pr.p0, v = pr.v0, a = pr.a0;
  auto excess = [](double x, double lim) { return std::max(0.0, std::abs(x) / lim - 1.0); };
  // Within the limits: |v| ≤ V, |a| ≤ A, and the velocity at which a ramp of a to 0 arrives, v + a|a|/(2J), too
  // (from a state where it is not, exceeding V is inevitable).
  auto within = [&](double vv, double aa) {
    return excess(vv, V) <= kLimitTol && excess(aa, A) <= kLimitTol &&
           excess(vv + aa * std::abs(aa) / (2 * J), V) <= kLimitTol;
  };
  bool inside = within(v, a);
  double sum = 0;
  for (int i = 0; i < pr.n; ++i) {
    const double ti = pr.t[size_t(i)], ji = pr.j[size_t(i)];
    EXPECT_GE(ti, 0.0);
    sum += ti;
    c.max_j_excess = std::max(c.max_j_excess, excess(ji, J));
    if (inside && ji != 0.0) {
      const double tz = -a / ji;  // a = 0 inside the segment: v extremum
      if (tz > 0 && tz < ti) c.max_v_excess = std::max(c.max_v_excess, excess(v + a * tz + 0.5 * ji * tz * tz, V));
    }
    p += ti * (v + ti * (0.5 * a + ti * ji / 6.0));
    v += ti * (a + 0.5 * ti * ji);
    a += ti * ji;
    if (!inside) inside = within(v, a);
    if (inside) {
      c.max_a_excess = std::max(c.max_a_excess, excess(a, A));
      c.max_v_excess = std::max(c.max_v_excess, excess(v, V));
    }
  }
  EXPECT_TRUE(inside);
  EXPECT_NEAR(sum, pr.duration, 1e-12 * (1 + pr.duration));
  c.max_end_p = std::max(c.max_end_p, std::abs(p - pr.pf));
  c.max_end_v = std::max(c.max_end_v, std::abs(v - pr.vf));
  c.max_end_a = std::max(c.max_end_a, std::abs(a));
}

struct RandomCase {
  double p0, v0, a0, pf, vf, V, A, J;
};

/// Ranges (like Ruckig's random tests, in joint units): V ∈ [0.1, 3], A ∈ [0.1, 10], J ∈ [1, 200], p0, pf ∈ [−3, 3],
/// v0 ∈ [−1.2 V, 1.2 V], a0 ∈ [−1.2 A, 1.2 A] (so some states start beyond the limits), v_f ∈ [−V, V]; a quarter
/// start at rest, a quarter end at rest.
RandomCase random_case(Rng& rng) {
  RandomCase c;
  c.V = rng.uniform(0.1, 3.0), c.A = rng.uniform(0.1, 10.0), c.J = rng.uniform(1.0, 200.0);
  c.p0 = rng.uniform(-3, 3), c.pf = rng.uniform(-3, 3);
  c.v0 = rng.uniform(-1.2, 1.2) * c.V, c.a0 = rng.uniform(-1.2, 1.2) * c.A;
  c.vf = rng.uniform(-1.0, 1.0) * c.V;
  if (rng.uniform() < 0.25) c.v0 = c.a0 = 0;
  if (rng.uniform() < 0.25) c.vf = 0;
  return c;
}

}  // namespace

TEST(Otg, RestToRestMatchesTheClosedFormInEveryCase) {
  // One case of each kind (V reached or not × A reached or not), then random ones.
  struct K {
    double D, V, A, J;
  };
  const K cases[] = {{10.0, 1.0, 2.0, 10.0},   // V and A reached
                     {10.0, 0.5, 2.0, 4.0},    // V reached, A not (V < A²/J = 1)
                     {0.8, 3.0, 1.0, 10.0},    // A reached, V not
                     {0.01, 3.0, 5.0, 10.0}};  // neither
  for (const K& k : cases) {
    OtgProfile pr;
    ASSERT_TRUE(otg_min_time_profile(0.0, 0.0, 0.0, k.D, 0.0, k.V, k.A, k.J, pr));
    const double T = closed_form_duration(k.D, k.V, k.A, k.J);
    EXPECT_NEAR(pr.duration, T, 1e-9 * T) << k.D << " " << k.V << " " << k.A << " " << k.J;
    OtgProfile back;
    ASSERT_TRUE(otg_min_time_profile(k.D, 0.0, 0.0, 0.0, 0.0, k.V, k.A, k.J, back));
    EXPECT_NEAR(back.duration, T, 1e-9 * T);
  }
  Rng rng(2201);  // issue 22 §3: rest-to-rest campaign
  double worst = 0;
  for (int i = 0; i < 20000; ++i) {
    const double V = rng.uniform(0.05, 5), A = rng.uniform(0.05, 20), J = rng.uniform(0.5, 500);
    const double p0 = rng.uniform(-5, 5), pf = rng.uniform(-5, 5);
    OtgProfile pr;
    ASSERT_TRUE(otg_min_time_profile(p0, 0.0, 0.0, pf, 0.0, V, A, J, pr));
    const double T = closed_form_duration(pf - p0, V, A, J);
    worst = std::max(worst, std::abs(pr.duration - T) / T);
    ASSERT_NEAR(pr.duration, T, 1e-9 * T) << p0 << " " << pf << " " << V << " " << A << " " << J;
  }
  std::printf("rest-to-rest: worst relative duration error %.3g over 20000 random moves\n", worst);
}

namespace {

/// The duration and displacement of the time-optimal velocity change (v0, a0) → (v1, 0) under A, J, derived here
/// apart from otg.cpp: the acceleration goes from a0 to a peak a_p (sign s of the change), possibly holds, and
/// back to 0; Δv = (2a_p² − a0²)/(2J) (in the frame of s) without a hold, plus a_p t_hold with one.
void velocity_change(double v0, double a0, double v1, double A, double J, double& T, double& disp) {
  const double s = (v1 - v0 - a0 * std::abs(a0) / (2 * J)) >= 0 ? 1.0 : -1.0;
  const double dv = s * (v1 - v0), b = s * a0;
  double ap = std::sqrt(std::max(0.0, J * dv + b * b / 2)), th = 0;
  if (ap > A) ap = A, th = std::max(0.0, (dv - (2 * A * A - b * b) / (2 * J)) / A);
  const double t1 = std::max(0.0, (ap - b) / J), t3 = ap / J;
  // Displacement phase by phase in the frame of s: ramp up (jerk +J), hold, ramp down (jerk −J).
  double x = 0, v = s * v0, a = b;
  auto step = [&](double t, double j) {
    x += v * t + a * t * t / 2 + j * t * t * t / 6, v += a * t + j * t * t / 2, a += j * t;
  };
  step(t1, J), step(th, 0), step(t3, -J);
  T = t1 + th + t3, disp = s * x;
}

}  // namespace

TEST(Otg, MinimumDurationIsTheLeastOverADensePeakVelocityScan) {
  // From states within the limits (no brake), the minimum over the profile family (two velocity changes joined
  // at a = 0 with a cruise between) by brute force on 10001 peak velocities (roots bisected): otg's ≤ 33 samples
  // (breakpoints, Chebyshev points, vertices) must not miss a shorter profile (a root of D(v_p) = Δp between two
  // of its samples). The first version, on a fixed 33-point grid, failed here (up to 7× too slow).
  Rng rng(2207);
  int n = 0;
  double worst = 0;
  while (n < 2000) {
    RandomCase k = random_case(rng);
    if (std::abs(k.v0) > k.V || std::abs(k.a0) > k.A || std::abs(k.v0 + k.a0 * std::abs(k.a0) / (2 * k.J)) > k.V)
      continue;
    ++n;
    // f(v_p) = Δp − D(v_p) and the two changes' duration.
    auto family = [&](double vp, double& T12) {
      double T1, d1, T2, d2;
      velocity_change(k.v0, k.a0, vp, k.A, k.J, T1, d1);
      velocity_change(vp, 0, k.vf, k.A, k.J, T2, d2);
      T12 = T1 + T2;
      return (k.pf - k.p0) - d1 - d2;
    };
    double best = INFINITY, prev_f = 0, prev_v = 0;
    const int N = 10001;
    for (int i = 0; i < N; ++i) {
      const double vp = k.V * (2.0 * i / (N - 1) - 1.0);
      double T12;
      const double f = family(vp, T12);
      if (vp != 0 && f / vp >= 0) best = std::min(best, T12 + f / vp);
      if (i > 0 && (f <= 0) != (prev_f <= 0)) {  // a root between: no cruise there; bisected
        double lo = prev_v, hi = vp, flo = prev_f;
        for (int it = 0; it < 80; ++it) {
          const double mid = 0.5 * (lo + hi);
          double Tm;
          const double fm = family(mid, Tm);
          if ((fm <= 0) == (flo <= 0))
            lo = mid, flo = fm;
          else
            hi = mid;
        }
        double Tr;
        family(0.5 * (lo + hi), Tr);
        best = std::min(best, Tr);
      }
      prev_f = f, prev_v = vp;
    }
    OtgProfile pr;
    ASSERT_TRUE(otg_min_time_profile(k.p0, k.v0, k.a0, k.pf, k.vf, k.V, k.A, k.J, pr));
    worst = std::max(worst, (pr.duration - best) / best);
    EXPECT_LE(pr.duration, best * (1 + 1e-9)) << "p0 " << k.p0 << " v0 " << k.v0 << " a0 " << k.a0 << " pf " << k.pf
                                              << " vf " << k.vf << " V " << k.V << " A " << k.A << " J " << k.J;
  }
  std::printf("dense scan: otg duration - brute-force minimum, worst relative %.3g over %d states\n", worst, n);
}

TEST(Otg, Random1DofProfilesReachTheTargetWithinTheLimits) {
  Rng rng(2202);
  Check c;
  int braked = 0;
  for (int i = 0; i < 100000; ++i) {
    const RandomCase k = random_case(rng);
    OtgProfile pr;
    ASSERT_TRUE(otg_min_time_profile(k.p0, k.v0, k.a0, k.pf, k.vf, k.V, k.A, k.J, pr)) << i;
    check_profile(pr, k.V, k.A, k.J, c);
    braked += pr.brake_duration > 0;
    // A longer duration (1.0–3× the minimum) where it is one the joint can take.
    double next = 0;
    OtgProfile slow;
    const double T = pr.duration * rng.uniform(1.0, 3.0);
    if (otg_profile_with_duration(k.p0, k.v0, k.a0, k.pf, k.vf, k.V, k.A, k.J, T, slow, next)) {
      EXPECT_NEAR(slow.duration, T, 1e-9 * (1 + T));
      check_profile(slow, k.V, k.A, k.J, c);
    } else {
      EXPECT_GT(next, T);
    }
    if (c.max_end_p > kEndTol || c.max_v_excess > kLimitTol || c.max_a_excess > kLimitTol) {
      ADD_FAILURE() << "case " << i << ": p0 " << k.p0 << " v0 " << k.v0 << " a0 " << k.a0 << " pf " << k.pf << " vf "
                    << k.vf << " V " << k.V << " A " << k.A << " J " << k.J << " end " << c.max_end_p << " v+ "
                    << c.max_v_excess << " a+ " << c.max_a_excess;
      break;
    }
  }
  std::printf("1 DOF x 100000 (%d braked): end |dp| %.2g |dv| %.2g |da| %.2g; excess v %.2g a %.2g j %.2g\n", braked,
              c.max_end_p, c.max_end_v, c.max_end_a, c.max_v_excess, c.max_a_excess, c.max_j_excess);
  EXPECT_LE(c.max_end_p, kEndTol);
  EXPECT_LE(c.max_end_v, kEndTol);
  EXPECT_LE(c.max_end_a, kEndTol);
  EXPECT_LE(c.max_v_excess, kLimitTol);
  EXPECT_LE(c.max_a_excess, kLimitTol);
  EXPECT_EQ(c.max_j_excess, 0.0);
}

TEST(Otg, Random7DofTrajectoriesAreSynchronizedAndWithinTheLimits) {
  Rng rng(2203);
  Otg otg(7, 1e-3);
  Check c;
  int unsynced = 0, raised = 0;
  double worst_sync = 0;
  for (int i = 0; i < 10000; ++i) {
    OtgInput in = OtgInput::make(7, 1, 1, 1);
    RandomCase ks[7];
    for (int d = 0; d < 7; ++d) {
      const RandomCase k = random_case(rng);
      ks[d] = k;
      in.current_position[d] = k.p0, in.current_velocity[d] = k.v0, in.current_acceleration[d] = k.a0;
      in.target_position[d] = k.pf, in.target_velocity[d] = k.vf;
      in.max_velocity[d] = k.V, in.max_acceleration[d] = k.A, in.max_jerk[d] = k.J;
    }
    OtgTrajectory tr;
    ASSERT_EQ(otg.calculate(in, tr), OtgError::kNone);
    double tmax = 0;
    for (int d = 0; d < 7; ++d) {
      OtgProfile own;
      ASSERT_TRUE(
          otg_min_time_profile(ks[d].p0, ks[d].v0, ks[d].a0, ks[d].pf, ks[d].vf, ks[d].V, ks[d].A, ks[d].J, own));
      tmax = std::max(tmax, own.duration);
      check_profile(tr.profiles[size_t(d)], ks[d].V, ks[d].A, ks[d].J, c);
      if (c.max_v_excess > kLimitTol || c.max_end_p > kEndTol) {
        const OtgProfile& q = tr.profiles[size_t(d)];
        ADD_FAILURE() << "case " << i << " dof " << d << ": p0 " << ks[d].p0 << " v0 " << ks[d].v0 << " a0 " << ks[d].a0
                      << " pf " << ks[d].pf << " vf " << ks[d].vf << " V " << ks[d].V << " A " << ks[d].A << " J "
                      << ks[d].J << " T " << tr.duration << " own " << own.duration << " vp " << q.peak_velocity
                      << " tc " << q.cruise_duration << " brake " << q.brake_duration;
        return;
      }
    }
    if (!tr.synchronized) {
      ++unsynced;
      EXPECT_NEAR(tr.duration, tmax, 1e-12 * (1 + tmax));
      continue;
    }
    EXPECT_GE(tr.duration, tmax - 1e-12 * (1 + tmax));
    raised += tr.duration > tmax * (1 + 1e-12);
    for (int d = 0; d < 7; ++d)
      worst_sync = std::max(worst_sync, std::abs(tr.profiles[size_t(d)].duration - tr.duration));
  }
  std::printf(
      "7 DOF x 10000: %d unsynchronised, %d with T raised past a blocked interval, worst |T_i - T| %.2g s; "
      "end |dp| %.2g |dv| %.2g; excess v %.2g a %.2g\n",
      unsynced, raised, worst_sync, c.max_end_p, c.max_end_v, c.max_v_excess, c.max_a_excess);
  EXPECT_LE(worst_sync, 1e-9);
  EXPECT_LE(unsynced, 10);  // measured 0 (see the printout); ≤ 0.1 % allowed
  EXPECT_LE(c.max_end_p, kEndTol);
  EXPECT_LE(c.max_end_v, kEndTol);
  EXPECT_LE(c.max_v_excess, kLimitTol);
  EXPECT_LE(c.max_a_excess, kLimitTol);
  EXPECT_EQ(c.max_j_excess, 0.0);
}

TEST(Otg, SynchronizationChoiceAndAJointAtItsTarget) {
  Otg otg(3, 1e-3);
  OtgInput in = OtgInput::make(3, 1.0, 2.0, 20.0);
  in.target_position << 2.0, 0.5, 0.0;  // joint 2 already at its target, at rest
  OtgTrajectory sync, free;
  ASSERT_EQ(otg.calculate(in, sync), OtgError::kNone);
  in.synchronization = OtgSynchronization::kNone;
  ASSERT_EQ(otg.calculate(in, free), OtgError::kNone);
  EXPECT_TRUE(sync.synchronized);
  EXPECT_FALSE(free.synchronized);
  const double T = closed_form_duration(2.0, 1.0, 2.0, 20.0);
  EXPECT_NEAR(sync.duration, T, 1e-9 * T);
  EXPECT_NEAR(free.profiles[1].duration, closed_form_duration(0.5, 1.0, 2.0, 20.0), 1e-9);
  EXPECT_EQ(free.profiles[2].duration, 0.0);
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(sync.profiles[size_t(d)].duration, T, 1e-9);
  // The joint at its target stays there; the slower joint 1 moves monotonically.
  double prev1 = 0;
  for (double t = 0; t <= T; t += 1e-3) {
    double p, v, a;
    sync.profiles[2].at_time(t, p, v, a);
    EXPECT_EQ(p, 0.0);
    EXPECT_EQ(v, 0.0);
    sync.profiles[1].at_time(t, p, v, a);
    EXPECT_GE(p, prev1 - 1e-15);
    prev1 = p;
  }
  EXPECT_NEAR(prev1, 0.5, 1e-6);
}

TEST(Otg, StatesBeyondTheLimitsAreBrakedBackIntoThem) {
  // a0 > a_max and a velocity that a0 would carry past v_max.
  OtgProfile pr;
  ASSERT_TRUE(otg_min_time_profile(0.0, 0.9, 3.0, 0.0, 0.0, 1.0, 2.0, 10.0, pr));
  EXPECT_GT(pr.brake_duration, 0.0);
  Check c;
  check_profile(pr, 1.0, 2.0, 10.0, c);
  EXPECT_LE(c.max_v_excess, kLimitTol);
  EXPECT_LE(c.max_a_excess, kLimitTol);
  EXPECT_LE(c.max_end_p, kEndTol);
  // v0 = 1.5 v_max: velocity back to v_max as fast as the jerk allows, then to the target.
  ASSERT_TRUE(otg_min_time_profile(0.0, 1.5, 0.0, 5.0, 0.0, 1.0, 2.0, 10.0, pr));
  EXPECT_GT(pr.brake_duration, 0.0);
  check_profile(pr, 1.0, 2.0, 10.0, c);
  EXPECT_LE(c.max_v_excess, kLimitTol);
  EXPECT_LE(c.max_end_p, kEndTol);
}

TEST(Otg, OnlineTargetEvery20msStaysWithinLimitsAndConverges) {
  // seed 004 L385: the controller (admittance + IK, §6) makes a new q* every Δt = 20 ms, smoothed by the OTG
  // (Reflexxes in the paper) before the joints; here the OTG runs at 1 ms.
  const int n = 7;
  Otg otg(n, 1e-3);
  OtgInput in = OtgInput::make(n, 1.0, 5.0, 50.0);
  for (int d = 0; d < n; ++d) in.max_velocity[d] = 0.5 + 0.2 * d;
  OtgOutput out;
  Rng rng(2204);
  JointVector base = JointVector::Zero(n);
  JointVector prev_v = JointVector::Zero(n), prev_a = JointVector::Zero(n);
  double v_ex = 0, a_ex = 0, j_ex = 0;
  int steps = 0;
  for (int k = 0; k < 6000; ++k) {  // 6 s of changing targets
    if (k % 20 == 0) {
      for (int d = 0; d < n; ++d) {
        const double step = rng.uniform(-0.05, 0.05);
        base[d] += step;  // a slowly wandering reference plus jitter
        in.target_position[d] = base[d] + rng.uniform(-0.01, 0.01);
        // The second half streams a target velocity too (the reference's rate), as a cell may.
        in.target_velocity[d] = k < 3000 ? 0.0 : std::clamp(step / 0.02, -0.5, 0.5) * in.max_velocity[d];
      }
    }
    ASSERT_NE(otg.update(in, out), OtgResult::kError);
    for (int d = 0; d < n; ++d) {
      v_ex = std::max(v_ex, std::abs(out.new_velocity[d]) / in.max_velocity[d] - 1.0);
      a_ex = std::max(a_ex, std::abs(out.new_acceleration[d]) / in.max_acceleration[d] - 1.0);
      j_ex = std::max(j_ex, std::abs(out.new_acceleration[d] - prev_a[d]) / 1e-3 / in.max_jerk[d] - 1.0);
    }
    prev_v = out.new_velocity, prev_a = out.new_acceleration;
    out.pass_to_input(in);
    ++steps;
  }
  EXPECT_LE(v_ex, kLimitTol);
  EXPECT_LE(a_ex, kLimitTol);
  EXPECT_LE(j_ex, 1e-6);  // finite difference of a over one step
  // The target then stays, at rest: the generator finishes on it.
  in.target_velocity.setZero();
  OtgResult r = OtgResult::kWorking;
  for (int k = 0; k < 10000 && r != OtgResult::kFinished; ++k) {
    r = otg.update(in, out);
    out.pass_to_input(in);
  }
  EXPECT_EQ(r, OtgResult::kFinished);
  EXPECT_LT((out.new_position - in.target_position).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(out.new_velocity.cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(out.new_acceleration.cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Otg, BadInputIsRefusedWithAReasonAndAStop) {
  OtgInput good = OtgInput::make(3, 1.0, 2.0, 20.0);
  good.target_position << 1.0, -1.0, 0.5;
  EXPECT_EQ(validate_input(good, 3), OtgError::kNone);
  EXPECT_EQ(validate_input(good, 4), OtgError::kDofMismatch);
  OtgInput b = good;
  b.target_position[1] = std::nan("");
  EXPECT_EQ(validate_input(b, 3), OtgError::kNonFinite);
  b = good, b.current_velocity[0] = INFINITY;
  EXPECT_EQ(validate_input(b, 3), OtgError::kNonFinite);
  b = good, b.max_jerk[2] = -1.0;
  EXPECT_EQ(validate_input(b, 3), OtgError::kBadLimit);
  b = good, b.max_acceleration[0] = 0.0;
  EXPECT_EQ(validate_input(b, 3), OtgError::kBadLimit);
  b = good, b.target_velocity[0] = 1.5;
  EXPECT_EQ(validate_input(b, 3), OtgError::kTargetVelocity);
  EXPECT_STRNE(to_string(OtgError::kBadLimit), to_string(OtgError::kNonFinite));

  // Never a valid input: hold the current position at rest.
  {
    Otg otg(3, 1e-3);
    OtgOutput out;
    b = good, b.current_position << 0.3, 0.2, 0.1, b.max_velocity[1] = -1.0;
    EXPECT_EQ(otg.update(b, out), OtgResult::kError);
    EXPECT_EQ(out.error, OtgError::kBadLimit);
    EXPECT_EQ(out.new_position, b.current_position);
    EXPECT_EQ(out.new_velocity.cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(out.new_acceleration.cwiseAbs().maxCoeff(), 0.0);
  }
  // Moving, then a NaN target: a jerk-limited stop with the last valid limits, velocity to 0, then a hold.
  Otg otg(3, 1e-3);
  OtgOutput out;
  OtgInput in = good;
  for (int k = 0; k < 500; ++k) {
    ASSERT_EQ(otg.update(in, out), OtgResult::kWorking);
    out.pass_to_input(in);
  }
  ASSERT_GT(out.new_velocity.cwiseAbs().maxCoeff(), 0.5);
  in.target_position[0] = std::nan("");
  JointVector prev_a = out.new_acceleration, prev_v = out.new_velocity;
  for (int k = 0; k < 2000; ++k) {
    EXPECT_EQ(otg.update(in, out), OtgResult::kError);
    EXPECT_EQ(out.error, OtgError::kNonFinite);
    ASSERT_TRUE(out.new_position.allFinite());
    for (int d = 0; d < 3; ++d) {
      EXPECT_LE(std::abs(out.new_velocity[d]), 1.0 + 1e-9);
      EXPECT_LE(std::abs(out.new_acceleration[d]), 2.0 + 1e-9);
      EXPECT_LE(std::abs(out.new_acceleration[d] - prev_a[d]), 20.0 * 1e-3 * (1 + 1e-6));
      // decelerating: |v| never grows once the stop is under way (after the acceleration has been ramped out)
      if (k > 200) {
        EXPECT_LE(std::abs(out.new_velocity[d]), std::abs(prev_v[d]) + 1e-12);
      }
    }
    prev_a = out.new_acceleration, prev_v = out.new_velocity;
    out.pass_to_input(in);
    in.target_position[0] = std::nan("");
  }
  EXPECT_LT(out.new_velocity.cwiseAbs().maxCoeff(), 1e-12);
  // A valid input again: it moves on to the target.
  in.target_position = good.target_position;
  OtgResult r = OtgResult::kWorking;
  for (int k = 0; k < 20000 && r == OtgResult::kWorking; ++k) {
    r = otg.update(in, out);
    out.pass_to_input(in);
  }
  EXPECT_EQ(r, OtgResult::kFinished);
  EXPECT_LT((out.new_position - good.target_position).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Otg, UpdateAllocatesNothing) {
  Otg otg(7, 1e-3);
  OtgInput in = OtgInput::make(7, 1.0, 3.0, 30.0);
  OtgOutput out;
  Rng rng(2205);
  otg.update(in, out);
  const long before = allocation_count();
  for (int k = 0; k < 3000; ++k) {
    if (k % 20 == 0)
      for (int d = 0; d < 7; ++d) in.target_position[d] = rng.uniform(-1, 1);
    if (k == 1500) in.max_jerk[3] = std::nan("");  // the error path too
    if (k == 1600) in.max_jerk[3] = 30.0;
    otg.update(in, out);
    out.pass_to_input(in);
  }
  EXPECT_EQ(allocation_count() - before, 0);
}
