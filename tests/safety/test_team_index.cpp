// Seed 001 P01's team safety index and trajectory scaling (cellmate/safety/team_index.hpp): the closed-form integrals
// against fine numeric quadrature, the Gauss–Legendre error, hand-computed values, Lemma 1's linearity (finite
// differences of F, also through a robot model's kinematics), F_min of the Appendix against brute-force sampling, the
// Δs dynamics with the paper's gains, the bounds (28)–(29), the constraints (25)–(26), bad input, no allocation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/safety/team_index.hpp"

using namespace cellmate;
using namespace cellmate::safety;
using cellmate::test::allocation_count;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Vec3 rand_vec(Rng& rng, double lo, double hi) {
  return Vec3(rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi));
}
Vec3 rand_dir(Rng& rng) {
  for (;;) {
    const Vec3 v = rand_vec(rng, -1, 1);
    if (v.norm() > 0.1 && v.norm() <= 1.0) return v.normalized();
  }
}

// Composite Simpson on [lo, hi] with n (even) intervals.
template <typename Fn>
double simpson(const Fn& f, double lo, double hi, int n) {
  const double h = (hi - lo) / n;
  double s = f(lo) + f(hi);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * f(lo + i * h);
  return s * h / 3.0;
}
// ∫_0^1 f, split at the closest point rs (the integrands' sharpest feature), 2 × n intervals.
template <typename Fn>
double fine(const Fn& f, double rs, int n = 20000) {
  if (rs <= 0.0 || rs >= 1.0) return simpson(f, 0.0, 1.0, 2 * n);
  return simpson(f, 0.0, rs, n) + simpson(f, rs, 1.0, n);
}
double closest(const Vec3& a, const Vec3& b) { return std::clamp(-a.dot(b) / b.squaredNorm(), 0.0, 1.0); }

// An independent, plain implementation of eqs. (14), (17)–(21) for one segment (no closed forms, fine Simpson).
SegmentIndex reference(const SafetyIndexParams& p, const LinkSegment& s, const HumanPoint& h) {
  const Vec3 a = s.p0 - h.p, b = s.p1 - s.p0;
  const auto point = [&](double r, Vec3& x, Vec3& v, Vec3& g1, Vec3& g2) {
    x = s.p0 + r * (s.p1 - s.p0) - h.p;
    v = s.v0 + r * (s.v1 - s.v0) - h.v;
    g1 = s.a_s0 + r * (s.a_s1 - s.a_s0);
    g2 = s.a_00 + r * (s.a_01 - s.a_00);
  };
  const double rs = closest(a, b);
  SegmentIndex out;
  out.F = fine(
      [&](double r) {
        Vec3 x, v, g1, g2;
        point(r, x, v, g1, g2);
        const double d = x.norm(), dd = x.dot(v) / d;
        return p.k1_per_m * d + p.k2 * std::tanh(dd / p.velocity_scale_m_per_s);
      },
      rs);
  const auto dalpha2 = [&](double dd) {
    const double t = std::tanh(dd / p.velocity_scale_m_per_s);
    return p.k2 * (1 - t * t) / p.velocity_scale_m_per_s;
  };
  out.mu1 = fine(
      [&](double r) {
        Vec3 x, v, g1, g2;
        point(r, x, v, g1, g2);
        const double d = x.norm();
        const Vec3 beta1 = x / d;
        return beta1.dot(g1) * dalpha2(beta1.dot(v));
      },
      rs);
  out.mu2 = fine(
      [&](double r) {
        Vec3 x, v, g1, g2;
        point(r, x, v, g1, g2);
        const double d = x.norm();
        const Vec3 beta1 = x / d;
        const double dd = beta1.dot(v);
        const double beta2 = -beta1.dot(h.a) + v.squaredNorm() / d - dd * dd / d;
        return (beta1.dot(g2) + beta2) * dalpha2(dd) + p.k1_per_m * dd;
      },
      rs);
  return out;
}

// A random segment at distance ≥ d_lo from h.p, length ≤ L_hi, speeds ≤ v_hi.
LinkSegment random_segment(Rng& rng, const HumanPoint& h, double d_lo, double L_hi, double v_hi) {
  for (;;) {
    LinkSegment s;
    s.p0 = h.p + rand_vec(rng, -1.5, 1.5);
    s.p1 = s.p0 + rng.uniform(0.01, L_hi) * rand_dir(rng);
    const Vec3 a = s.p0 - h.p, b = s.p1 - s.p0;
    if ((a + closest(a, b) * b).norm() < d_lo) continue;
    s.v0 = rng.uniform(0, v_hi) * rand_dir(rng);
    s.v1 = rng.uniform(0, v_hi) * rand_dir(rng);
    s.a_s0 = rand_vec(rng, -1, 1), s.a_s1 = rand_vec(rng, -1, 1);
    s.a_00 = rand_vec(rng, -2, 2), s.a_01 = rand_vec(rng, -2, 2);
    return s;
  }
}

HumanPoint human_at(const Vec3& p, const Vec3& v = Vec3::Zero(), const Vec3& a = Vec3::Zero()) {
  HumanPoint h;
  h.valid = true, h.p = p, h.v = v, h.a = a;
  return h;
}

TeamSafetyIndex make_index(double k1 = 1.0, double k2 = 1.0) {
  SafetyIndexParams p;
  p.k1_per_m = k1, p.k2 = k2;
  return *TeamSafetyIndex::create(p);
}

}  // namespace

// ---- closed forms ------------------------------------------------------------------------------------------------

TEST(TeamIndexIntegrals, ClosedFormsMatchHandValues) {
  // ∫_0^1 √(1 + r²) dr = (√2 + asinh 1)/2 (segment (1,0,0) → (1,1,0), human at the origin).
  EXPECT_NEAR(distance_integral({1, 0, 0}, {0, 1, 0}), (std::sqrt(2.0) + std::asinh(1.0)) / 2.0, 1e-15);
  // Collinear, pointing away: d = 1 + r, ∫ = 1.5; the line through p_o outside the segment (D = 0).
  EXPECT_NEAR(distance_integral({1, 0, 0}, {1, 0, 0}), 1.5, 1e-15);
  // Through p_o at r = 0.25: ∫ |r − 0.25| · 2 dr = 2 (0.25²/2 + 0.75²/2) = 0.625 (finite although d = 0).
  EXPECT_NEAR(distance_integral({-0.5, 0, 0}, {2, 0, 0}), 0.625, 1e-15);
  // ∫ ḋ for a segment translating radially at 0.5 m/s: ḋ = 0.5 everywhere.
  EXPECT_NEAR(distance_rate_integral({1, 0, 0}, {1, 0, 0}, {0.5, 0, 0}, {0, 0, 0}), 0.5, 1e-14);
  // ... and through p_o: undefined (NaN).
  EXPECT_TRUE(std::isnan(distance_rate_integral({-0.5, 0, 0}, {2, 0, 0}, {1, 0, 0}, {0, 0, 0})));
  // Rotating about p_o (tangential velocities): ḋ = 0.
  EXPECT_NEAR(distance_rate_integral({1, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 1, 0}), 0.0, 1e-15);
}

TEST(TeamIndexIntegrals, ClosedFormsMatchFineNumericQuadrature) {
  Rng rng(7);
  double worst_d = 0, worst_dd = 0;
  for (int k = 0; k < 400; ++k) {
    const HumanPoint h = human_at(rand_vec(rng, -1, 1));
    const LinkSegment s = random_segment(rng, h, k < 200 ? 0.02 : 0.3, 2.0, 2.0);
    const Vec3 a = s.p0 - h.p, b = s.p1 - s.p0, u = s.v0 - h.v, w = s.v1 - s.v0;
    const double rs = closest(a, b);
    const double ref_d = fine([&](double r) { return (a + r * b).norm(); }, rs);
    const double ref_dd = fine(
        [&](double r) {
          const Vec3 x = a + r * b;
          return x.dot(u + r * w) / x.norm();
        },
        rs);
    worst_d = std::max(worst_d, std::abs(distance_integral(a, b) - ref_d) / ref_d);
    worst_dd = std::max(worst_dd, std::abs(distance_rate_integral(a, b, u, w) - ref_dd));
  }
  std::printf("closed forms vs Simpson (2 x 20000 intervals): rel. error of int d %.2e, abs. error of int d' %.2e\n",
              worst_d, worst_dd);
  EXPECT_LT(worst_d, 1e-11);
  EXPECT_LT(worst_dd, 1e-9);
}

TEST(TeamIndexIntegrals, GaussLegendreErrorWithinTheStatedBound) {
  // The header's claim (measured here): |ΔF| ≤ 9e-10, |Δμ1| ≤ 9e-10, |Δμ2| ≤ 1.2e-8 per segment for d ≥ 0.1 m,
  // segments ≤ 1.5 m, relative speeds ≤ 2 m/s.
  // k1 = 1, k2 = 1 here, so the errors below are in units of k2 (F) and of k2/(1 m/s) (μ1: per unit γ1).
  const TeamSafetyIndex idx = make_index();
  Rng rng(11);
  double eF = 0, e1 = 0, e2 = 0;
#if defined(__SANITIZE_ADDRESS__)
  const int cases = 60;  // sanitizers: 300 took 14.0 s (1.1 s in Release, which runs all 300)
#else
  const int cases = 300;
#endif
  for (int k = 0; k < cases; ++k) {
    const HumanPoint h = human_at(rand_vec(rng, -1, 1), rng.uniform(0, 1) * rand_dir(rng), rand_vec(rng, -1, 1));
    const LinkSegment s = random_segment(rng, h, 0.1, 1.5, 1.0);
    const SegmentIndex got = idx.segment(s, h);
    const SegmentIndex ref = reference(idx.params(), s, h);
    eF = std::max(eF, std::abs(got.F - ref.F));
    e1 = std::max(e1, std::abs(got.mu1 - ref.mu1));
    e2 = std::max(e2, std::abs(got.mu2 - ref.mu2));
  }
  std::printf("Gauss-Legendre %d x %d per side vs Simpson: |dF| %.2e  |dmu1| %.2e  |dmu2| %.2e\n", kPanelsPerSide,
              kGaussOrder, eF, e1, e2);
  EXPECT_LT(eF, 2e-9);
  EXPECT_LT(e1, 2e-9);
  EXPECT_LT(e2, 3e-8);
}

// ---- hand-computed values --------------------------------------------------------------------------------------

TEST(TeamIndex, HandComputedSegmentRobotAndTeam) {
  // Seed 001 L381–394, P01 eqs. (14), (15), (22), (35): f = k1 d + k2 tanh(ḋ). A segment on the ray from the human,
  // d(r) = 1 + r, moving away at 0.5 m/s: F_l = k1·1.5 + k2 tanh(0.5). With k1 = 2, k2 = 3 (the seed gives none).
  const TeamSafetyIndex idx = make_index(2.0, 3.0);
  LinkSegment s;
  s.p0 = {1, 0, 0}, s.p1 = {2, 0, 0};
  s.v0 = s.v1 = {0.5, 0, 0};
  s.a_s0 = s.a_s1 = {1, 0, 0};    // γ1 along the ray
  s.a_00 = s.a_01 = {0, 0.2, 0};  // γ2 across it: e·γ2 = 0
  const HumanPoint h = human_at(Vec3::Zero());
  const SegmentIndex si = idx.segment(s, h);
  const double sech2 = 1.0 - std::tanh(0.5) * std::tanh(0.5);
  EXPECT_NEAR(si.F, 2.0 * 1.5 + 3.0 * std::tanh(0.5), 1e-13);
  // λ1 = (β1ᵀγ1) k2 sech²(ḋ) = 3 sech²(0.5); λ2 = (β1ᵀγ2 + β2) k2 sech² + k1 ḋ with β2 = 0 (no tangential motion).
  EXPECT_NEAR(si.mu1, 3.0 * sech2, 1e-13);
  EXPECT_NEAR(si.mu2, 2.0 * 0.5, 1e-13);
  EXPECT_DOUBLE_EQ(si.distance_m, 1.0);

  // Two robots: robot 0 that segment twice (eq. (15): sum), robot 1 a static segment (1,0,0)→(1,1,0) at rest.
  TeamSafetyIndex::Input in;
  in.num_robots = 2;
  in.robots[0].count = 2;
  in.robots[0].segments[0] = in.robots[0].segments[1] = s;
  in.robots[1].count = 1;
  in.robots[1].segments[0].p0 = {0, 0, 1};
  in.robots[1].segments[0].p1 = {0, 1, 1};
  in.num_humans = 1;
  in.humans[0] = h;
  TeamSafetyIndex::Output out;
  ASSERT_EQ(idx.evaluate(in, out), IndexStatus::kOk);
  const double F1 = 2.0 * (std::sqrt(2.0) + std::asinh(1.0)) / 2.0;  // k1 ∫√(1 + r²), tanh(0) = 0
  EXPECT_NEAR(out.humans[0].F_i[0], 2 * si.F, 1e-12);
  EXPECT_NEAR(out.humans[0].F_i[1], F1, 1e-12);
  EXPECT_NEAR(out.F, 2 * si.F + F1, 1e-12);  // eq. (22)
  EXPECT_NEAR(out.mu1, 2 * si.mu1, 1e-12);   // the static segment has γ = 0 and ḋ = 0
  EXPECT_NEAR(out.mu2, 2 * si.mu2, 1e-12);
  EXPECT_DOUBLE_EQ(out.distance_m, 1.0);  // eq. (23)
}

TEST(TeamIndex, SeveralHumanPointsTheMinimumIsTheTeamsF) {
  const TeamSafetyIndex idx = make_index();
  TeamSafetyIndex::Input in;
  in.num_robots = 1;
  in.robots[0].count = 1;
  in.robots[0].segments[0].p0 = {0, 0, 0};
  in.robots[0].segments[0].p1 = {1, 0, 0};
  in.num_humans = 3;
  in.humans[0] = human_at({0.5, 2.0, 0});
  in.humans[1] = human_at({0.5, 0.8, 0});  // nearest
  in.humans[2] = human_at({0.5, 0.3, 0});
  in.humans[2].valid = false;  // not there
  TeamSafetyIndex::Output out;
  ASSERT_EQ(idx.evaluate(in, out), IndexStatus::kOk);
  EXPECT_EQ(out.worst_human, 1);
  EXPECT_LT(out.humans[1].F, out.humans[0].F);
  EXPECT_EQ(out.F, out.humans[1].F);
  EXPECT_FALSE(out.humans[2].valid);
  EXPECT_NEAR(out.distance_m, 0.8, 1e-15);
}

TEST(TeamIndex, BadInputAndSingularPoints) {
  const TeamSafetyIndex idx = make_index();
  TeamSafetyIndex::Input in;
  TeamSafetyIndex::Output out;
  EXPECT_EQ(idx.evaluate(in, out), IndexStatus::kInvalidInput);
  EXPECT_EQ(out.reason, IndexReason::kBadRobotCount);
  EXPECT_TRUE(std::isnan(out.F));
  in.num_robots = 1;
  EXPECT_EQ(idx.evaluate(in, out), IndexStatus::kInvalidInput);
  EXPECT_EQ(out.reason, IndexReason::kBadSegmentCount);
  in.robots[0].count = 1;
  in.robots[0].segments[0].p1 = {1, 0, 0};
  EXPECT_EQ(idx.evaluate(in, out), IndexStatus::kInvalidInput);
  EXPECT_EQ(out.reason, IndexReason::kNoHumanPoint);
  in.num_humans = 1;
  in.humans[0] = human_at({0, 1, 0});
  EXPECT_EQ(idx.evaluate(in, out), IndexStatus::kOk);
  in.humans[0].a.x() = kNaN;
  EXPECT_EQ(idx.evaluate(in, out), IndexStatus::kInvalidInput);
  EXPECT_EQ(out.reason, IndexReason::kNonFiniteHuman);
  EXPECT_TRUE(std::isnan(out.F) && std::isnan(out.mu1));
  in.humans[0] = human_at({0, 1, 0});
  in.robots[0].segments[0].v1.y() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(idx.evaluate(in, out), IndexStatus::kInvalidInput);
  EXPECT_EQ(out.reason, IndexReason::kNonFiniteRobot);
  in.robots[0].segments[0].v1.y() = 0;
  // The human point on the segment: F finite, μ undefined.
  in.humans[0] = human_at({0.5, 0, 0});
  EXPECT_EQ(idx.evaluate(in, out), IndexStatus::kSingular);
  EXPECT_EQ(out.reason, IndexReason::kTooClose);
  EXPECT_NEAR(out.F, 0.25, 1e-12);  // k1 ∫|r − 0.5| dr
  EXPECT_TRUE(std::isnan(out.mu1) && std::isnan(out.mu2));
  // Parameters.
  SafetyIndexParams p;
  p.k2 = 0;
  EXPECT_FALSE(TeamSafetyIndex::validate(p));
  p = {};
  p.k1_per_m = kNaN;
  EXPECT_FALSE(TeamSafetyIndex::create(p));
}

// ---- Lemma 1 ---------------------------------------------------------------------------------------------------

namespace {

// The state of a segment / human after a time h of constant acceleration p̈ = a_s s̈ + a_0 (exact: quadratic motion).
LinkSegment advance(const LinkSegment& s, double sdd, double h) {
  LinkSegment o = s;
  const Vec3 A0 = s.a_s0 * sdd + s.a_00, A1 = s.a_s1 * sdd + s.a_01;
  o.p0 = s.p0 + s.v0 * h + 0.5 * A0 * h * h, o.v0 = s.v0 + A0 * h;
  o.p1 = s.p1 + s.v1 * h + 0.5 * A1 * h * h, o.v1 = s.v1 + A1 * h;
  return o;
}
HumanPoint advance(const HumanPoint& p, double h) {
  HumanPoint o = p;
  o.p = p.p + p.v * h + 0.5 * p.a * h * h, o.v = p.v + p.a * h;
  return o;
}

}  // namespace

TEST(TeamIndexLemma1, FiniteDifferenceOfFIsLinearInPathAccelerationWithSlopeMu1) {
  // P01 Lemma 1 (seed 001 L228–274), eqs. (16), (22): Ḟ = μ1 s̈_r + μ2. Ḟ by central differences of F alone (no μ)
  // for five s̈_r: the five values must lie on a line (the claim), of slope μ1 and intercept μ2 (the formulas).
  const TeamSafetyIndex idx = make_index(1.0, 2.0);
  Rng rng(3);
  const double h = 1e-5;
  double worst_line = 0, worst_mu = 0, scale = 0;
  for (int trial = 0; trial < 50; ++trial) {
    TeamSafetyIndex::Input in;
    in.num_robots = 3;
    in.num_humans = 1;
    in.humans[0] = human_at(rand_vec(rng, -0.5, 0.5), 0.8 * rand_dir(rng), rand_vec(rng, -1, 1));
    for (int i = 0; i < 3; ++i) {
      in.robots[std::size_t(i)].count = 4;
      for (int l = 0; l < 4; ++l)
        in.robots[std::size_t(i)].segments[std::size_t(l)] = random_segment(rng, in.humans[0], 0.2, 1.2, 1.5);
    }
    TeamSafetyIndex::Output out;
    ASSERT_EQ(idx.evaluate(in, out), IndexStatus::kOk);
    const double sdds[5] = {-3.0, -1.0, 0.0, 0.5, 2.5};
    double fd[5];
    for (int j = 0; j < 5; ++j) {
      TeamSafetyIndex::Input plus = in, minus = in;
      plus.humans[0] = advance(in.humans[0], h), minus.humans[0] = advance(in.humans[0], -h);
      for (int i = 0; i < 3; ++i)
        for (int l = 0; l < 4; ++l) {
          const LinkSegment& s = in.robots[std::size_t(i)].segments[std::size_t(l)];
          plus.robots[std::size_t(i)].segments[std::size_t(l)] = advance(s, sdds[j], h);
          minus.robots[std::size_t(i)].segments[std::size_t(l)] = advance(s, sdds[j], -h);
        }
      TeamSafetyIndex::Output op, om;
      idx.evaluate(plus, op), idx.evaluate(minus, om);
      fd[j] = (op.F - om.F) / (2 * h);
    }
    // Linearity from the FD values alone: the line through the first and last point predicts the others.
    const double slope = (fd[4] - fd[0]) / (sdds[4] - sdds[0]);
    for (int j = 1; j < 4; ++j)
      worst_line = std::max(worst_line, std::abs(fd[0] + slope * (sdds[j] - sdds[0]) - fd[j]));
    for (int j = 0; j < 5; ++j) worst_mu = std::max(worst_mu, std::abs(out.mu1 * sdds[j] + out.mu2 - fd[j]));
    scale = std::max(scale, std::abs(out.mu1) + std::abs(out.mu2));
  }
  std::printf("Lemma 1: FD residual from a line %.2e, |FD - (mu1 sdd + mu2)| %.2e (|mu1| + |mu2| up to %.1f)\n",
              worst_line, worst_mu, scale);
  EXPECT_LT(worst_line, 1e-6);
  EXPECT_LT(worst_mu, 1e-6);
}

namespace {

// Three smart_six_base robots (seed 001 P01: N = 3, n_i = 8, L377/L394) in a triangle, each robot's chain from its
// platform (link 2) to the tool plus the virtual link to the centroid of the three tools.
struct Team {
  robot::RobotModel model = *robot::builtin_robot("smart_six_base");
  std::array<JointVector, 3> q, qd, qdd_s, qdd_0;
};

Team random_team(Rng& rng) {
  Team t;
  const double base[3][2] = {{0.0, 0.0}, {2.2, 0.0}, {1.1, 1.9}};
  for (int i = 0; i < 3; ++i) {
    const int n = t.model.dof();
    t.q[std::size_t(i)].resize(n), t.qd[std::size_t(i)].resize(n);
    t.qdd_s[std::size_t(i)].resize(n), t.qdd_0[std::size_t(i)].resize(n);
    for (int j = 0; j < n; ++j) {
      const auto& lim = t.model.joint(j).limits;
      t.q[std::size_t(i)][j] = j < 2 ? base[i][j] : rng.uniform(std::max(lim.lower, -2.0), std::min(lim.upper, 2.0));
      if (j == 3) t.q[std::size_t(i)][j] = rng.uniform(-0.3, 0.3);  // keep the arm from folding down
      t.qd[std::size_t(i)][j] = rng.uniform(-0.4, 0.4);
      t.qdd_s[std::size_t(i)][j] = rng.uniform(-0.5, 0.5);
      t.qdd_0[std::size_t(i)][j] = rng.uniform(-1.0, 1.0);
    }
  }
  return t;
}

// Fills the index input from the team's state advanced by h (q + q̇h + q̈h²/2, q̇ + q̈h with q̈ = qdd_s s̈ + qdd_0).
void team_input(const Team& t, double sdd, double h, TeamSafetyIndex::Input& in) {
  std::array<robot::KinematicsData, 3> kd;
  std::array<JointVector, 3> q, qd;
  std::array<SegmentPoint, 3> tool;
  SegmentPoint c;
  for (int i = 0; i < 3; ++i) {
    const JointVector qdd = t.qdd_s[std::size_t(i)] * sdd + t.qdd_0[std::size_t(i)];
    q[std::size_t(i)] = t.q[std::size_t(i)] + t.qd[std::size_t(i)] * h + 0.5 * qdd * h * h;
    qd[std::size_t(i)] = t.qd[std::size_t(i)] + qdd * h;
    robot::forward_kinematics(t.model, q[std::size_t(i)], kd[std::size_t(i)]);
    tool[std::size_t(i)] = robot_point(t.model, kd[std::size_t(i)], qd[std::size_t(i)], t.qdd_s[std::size_t(i)],
                                       t.qdd_0[std::size_t(i)], t.model.dof(), t.model.tool().translation());
    c.p += tool[std::size_t(i)].p / 3, c.v += tool[std::size_t(i)].v / 3;
    c.a_s += tool[std::size_t(i)].a_s / 3, c.a_0 += tool[std::size_t(i)].a_0 / 3;
  }
  in.num_robots = 3;
  for (int i = 0; i < 3; ++i)
    ASSERT_GT(chain_segments(t.model, kd[std::size_t(i)], qd[std::size_t(i)], t.qdd_s[std::size_t(i)],
                             t.qdd_0[std::size_t(i)], 2, c, in.robots[std::size_t(i)]),
              0);
}

}  // namespace

TEST(TeamIndexLemma1, ThroughTheRobotModelsKinematics) {
  // The same check with segments built from three smart_six_base robots' frames (chain_segments): the accelerations
  // a_s = J q̈_s, a_0 = J q̈_0 + J̇q̇ (eqs. (19)–(20)) must be those of the real joint motion.
  const TeamSafetyIndex idx = make_index(1.0, 2.0);
  Rng rng(5);
  const double h = 1e-5;
  int trials = 0;
  double worst = 0, scale = 0;
  while (trials < 20) {
    const Team t = random_team(rng);
    TeamSafetyIndex::Input in;
    team_input(t, 0.0, 0.0, in);
    in.num_humans = 1;
    in.humans[0] = human_at({1.1, 0.6, 1.1}, {0.3, -0.2, 0.0}, {0.1, 0.2, 0.0});
    TeamSafetyIndex::Output out;
    if (idx.evaluate(in, out) != IndexStatus::kOk || out.distance_m < 0.2) continue;
    ++trials;
    for (double sdd : {-2.0, 0.0, 1.5}) {
      TeamSafetyIndex::Input plus = in, minus = in;
      team_input(t, sdd, h, plus), team_input(t, sdd, -h, minus);
      plus.humans[0] = advance(in.humans[0], h), minus.humans[0] = advance(in.humans[0], -h);
      TeamSafetyIndex::Output op, om;
      idx.evaluate(plus, op), idx.evaluate(minus, om);
      worst = std::max(worst, std::abs((op.F - om.F) / (2 * h) - (out.mu1 * sdd + out.mu2)));
    }
    scale = std::max(scale, std::abs(out.mu1) + std::abs(out.mu2));
  }
  std::printf("Lemma 1 through 3 x smart_six_base: |FD - (mu1 sdd + mu2)| %.2e (|mu1| + |mu2| up to %.1f)\n", worst,
              scale);
  EXPECT_LT(worst, 1e-6);
}

// ---- F_min (Appendix) ------------------------------------------------------------------------------------------

TEST(TeamIndexFmin, ClosedFormsByHand) {
  // Seed 001 L446: F_min = k1((2n_l + 1)/2 · L + n_l d_min) + k2 n_l: n_l = 2, L = 3, d_min = 0.5, k1 = k2 = 1:
  // 7.5 + 1 + 2 = 10.5.
  SafetyIndexParams p;
  EXPECT_DOUBLE_EQ(f_min_single(p, 2, 3.0, 0.5), 10.5);
  // Seed 001 L461: two robots n = 2, L¹ = 3, L² = 2 (L_max = 3):
  // (7/2)·3 + 3·3.5 + 3 = 24 and (7/2)·2 + 3·3.5 + 3 = 20.5: 44.5.
  const FminRobot team[2] = {{2, 3.0}, {2, 2.0}};
  EXPECT_DOUBLE_EQ(f_min_team(p, team, 0.5), 44.5);
  p.k1_per_m = 2.0, p.k2 = 5.0;
  EXPECT_DOUBLE_EQ(f_min_team(p, team, 0.5), 2 * (44.5 - 6) + 5 * 6);
  EXPECT_TRUE(std::isnan(f_min_team(p, {}, 0.5)));
  EXPECT_TRUE(std::isnan(f_min_single(p, 0, 1.0, 0.5)));
}

namespace {

// A connected chain of n segments from `start` (random directions, lengths 0.2 … 0.8 m).
void random_chain(Rng& rng, int n, const Vec3& start, RobotSegments& out) {
  out.count = n;
  Vec3 p = start;
  for (int l = 0; l < n; ++l) {
    LinkSegment& s = out.segments[std::size_t(l)];
    s = LinkSegment{};
    s.p0 = p;
    s.p1 = p + rng.uniform(0.2, 0.8) * rand_dir(rng);
    p = s.p1;
  }
}
// Velocities that make ḋ large and positive at the ends (the k2 term near its bound) — or random.
void velocities(Rng& rng, const Vec3& po, RobotSegments& r, bool away) {
  for (int l = 0; l < r.count; ++l) {
    LinkSegment& s = r.segments[std::size_t(l)];
    s.v0 = away ? Vec3(20.0 * (s.p0 - po).normalized()) : Vec3(rand_vec(rng, -3, 3));
    s.v1 = away ? Vec3(20.0 * (s.p1 - po).normalized()) : Vec3(rand_vec(rng, -3, 3));
  }
}
// A human point at distance ≤ d_min from a random point of the robots' structure.
Vec3 near_structure(Rng& rng, const TeamSafetyIndex::Input& in, double d_min) {
  const RobotSegments& r = in.robots[std::size_t(rng.uniform_int(0, in.num_robots - 1))];
  const LinkSegment& s = r.segments[std::size_t(rng.uniform_int(0, r.count - 1))];
  const double t = rng.uniform(0, 1);
  return s.p0 + t * (s.p1 - s.p0) + rng.uniform(0.05, 1.0) * d_min * rand_dir(rng);
}

}  // namespace

TEST(TeamIndexFmin, SingleRobotBoundHoldsAgainstBruteForce) {
  // Appendix (A.1)–(A.2), L430–446: for every p_o within d_min of the robot, F ≤ F_min. Brute force over random
  // chains, human points and velocities (half of them driving tanh towards its bound).
  const TeamSafetyIndex idx = make_index(1.0, 1.5);
  Rng rng(21);
  const double d_min = 0.4;
  double worst_ratio = 0;
  int samples = 0;
  for (int chain = 0; chain < 200; ++chain) {
    TeamSafetyIndex::Input in;
    in.num_robots = 1, in.num_humans = 1;
    const int n = rng.uniform_int(1, 7);
    random_chain(rng, n, rand_vec(rng, -1, 1), in.robots[0]);
    const FminRobot fr{n, fmin_robot(in.robots[0]).total_length_m + 0.0};  // no virtual link here: all n are links
    const double Fmin = f_min_single(idx.params(), n, fr.total_length_m, d_min);
    for (int k = 0; k < 50; ++k) {
      in.humans[0] = human_at(near_structure(rng, in, d_min));
      velocities(rng, in.humans[0].p, in.robots[0], k % 2 == 0);
      TeamSafetyIndex::Output out;
      const IndexStatus st = idx.evaluate(in, out);
      ASSERT_NE(st, IndexStatus::kInvalidInput);
      ASSERT_LE(out.distance_m, d_min + 1e-12);
      // (A.1) per sample, the tighter intermediate bound, then the closed form.
      double a1 = 0.5 * fr.total_length_m;
      for (int l = 0; l < n; ++l) a1 += (in.robots[0].segments[std::size_t(l)].p0 - in.humans[0].p).norm();
      EXPECT_LE(out.F, idx.params().k1_per_m * a1 + idx.params().k2 * n + 1e-9);
      EXPECT_LE(out.F, Fmin + 1e-9);
      worst_ratio = std::max(worst_ratio, out.F / Fmin);
      ++samples;
    }
  }
  std::printf("F_min single robot: %d samples at d <= d_min, max F / F_min = %.3f\n", samples, worst_ratio);
  EXPECT_GT(worst_ratio, 0.2);  // the samples do reach into the bound's range (the test is not vacuous)
}

TEST(TeamIndexFmin, TeamBoundHoldsAgainstBruteForce) {
  // Appendix (A.3)–(A.4), L448–461: N robots in formation, each chain's last segment the virtual link to the centroid.
  const TeamSafetyIndex idx = make_index(1.0, 1.5);
  Rng rng(23);
  const double d_min = 0.5;
  double worst_ratio = 0;
  int samples = 0;
  for (int team = 0; team < 150; ++team) {
    TeamSafetyIndex::Input in;
    in.num_robots = rng.uniform_int(2, 4), in.num_humans = 1;
    std::array<Vec3, kMaxTeamRobots> tool;
    Vec3 c = Vec3::Zero();
    for (int i = 0; i < in.num_robots; ++i) {
      const int n = rng.uniform_int(1, 6);
      random_chain(rng, n, Vec3(2.0 * i, rng.uniform(-1, 1), 0.0), in.robots[std::size_t(i)]);
      tool[std::size_t(i)] = in.robots[std::size_t(i)].segments[std::size_t(n - 1)].p1;
      c += tool[std::size_t(i)] / in.num_robots;
    }
    std::array<FminRobot, kMaxTeamRobots> fr;
    for (int i = 0; i < in.num_robots; ++i) {
      RobotSegments& r = in.robots[std::size_t(i)];
      LinkSegment& v = r.segments[std::size_t(r.count++)];  // the virtual link
      v = LinkSegment{};
      v.p0 = tool[std::size_t(i)], v.p1 = c;
      fr[std::size_t(i)] = fmin_robot(r);
    }
    const double Fmin = f_min_team(idx.params(), std::span(fr.data(), std::size_t(in.num_robots)), d_min);
    for (int k = 0; k < 40; ++k) {
      in.humans[0] = human_at(near_structure(rng, in, d_min));
      for (int i = 0; i < in.num_robots; ++i) velocities(rng, in.humans[0].p, in.robots[std::size_t(i)], k % 2 == 0);
      TeamSafetyIndex::Output out;
      ASSERT_NE(idx.evaluate(in, out), IndexStatus::kInvalidInput);
      EXPECT_LE(out.F, Fmin + 1e-9);
      worst_ratio = std::max(worst_ratio, out.F / Fmin);
      ++samples;
    }
  }
  std::printf("F_min team: %d samples at d <= d_min, max F / F_min = %.3f\n", samples, worst_ratio);
  EXPECT_GT(worst_ratio, 0.1);
}

TEST(TeamIndexFmin, TheChosenParametersForThreeSmartSixBase) {
  // docs/safety_pfl_team.md: k1 = 1 /m, k2 = 1, d_min = 0.5 m for the three smart_six_base of P01 (seed L377). F_min
  // from the Appendix (L461) with L^i of the chain (platform → tool) and the virtual link, and the index where the
  // chest point is at d_min from the team — F(d_min) < F_min is the bound's promise; the printed distance at which
  // F reaches F_min on the same ray shows how conservative the Appendix is.
  SafetyIndexParams p;
  p.k1_per_m = 1.0, p.k2 = 1.0;
  const TeamSafetyIndex idx = *TeamSafetyIndex::create(p);
  Team t;
  const double base[3][2] = {{0.0, 0.0}, {2.2, 0.0}, {1.1, 1.9}};
  for (int i = 0; i < 3; ++i) {
    const int n = t.model.dof();
    t.q[std::size_t(i)] = JointVector::Zero(n), t.qd[std::size_t(i)] = JointVector::Zero(n);
    t.qdd_s[std::size_t(i)] = JointVector::Zero(n), t.qdd_0[std::size_t(i)] = JointVector::Zero(n);
    t.q[std::size_t(i)][0] = base[i][0], t.q[std::size_t(i)][1] = base[i][1];
    t.q[std::size_t(i)][4] = -1.5708, t.q[std::size_t(i)][6] = 1.5708;  // Comau HOME-like: forearm level, tool down
  }
  TeamSafetyIndex::Input in;
  team_input(t, 0.0, 0.0, in);
  std::array<FminRobot, 3> fr;
  for (int i = 0; i < 3; ++i) fr[std::size_t(i)] = fmin_robot(in.robots[std::size_t(i)]);
  const double d_min = 0.5;
  const double Fmin = f_min_team(p, fr, d_min);
  // The chest point on a ray from the team's centre outwards, at d_min from the nearest segment, and further out.
  Vec3 centre = Vec3::Zero();
  for (int i = 0; i < 3; ++i) centre += Vec3(base[i][0], base[i][1], 0.0) / 3;
  const Vec3 dir(0.0, -1.0, 0.0);
  double F_at_dmin = kNaN, d_reach = kNaN;
  for (double s = 0.0; s < 40.0; s += 0.01) {
    in.num_humans = 1;
    in.humans[0] = human_at(centre + Vec3(0, 0, 1.3) + s * dir);
    TeamSafetyIndex::Output out;
    ASSERT_NE(idx.evaluate(in, out), IndexStatus::kInvalidInput);
    if (std::isnan(F_at_dmin) && out.distance_m >= d_min) F_at_dmin = out.F;
    if (out.F >= Fmin) {
      d_reach = out.distance_m;
      break;
    }
  }
  std::printf(
      "3 x smart_six_base: n_l = %d, %d, %d; L^i = %.3f, %.3f, %.3f m; F_min(k1 = 1, k2 = 1, d_min = 0.5) = "
      "%.2f; F at d = d_min: %.2f; F reaches F_min at d = %.2f m\n",
      fr[0].links, fr[1].links, fr[2].links, fr[0].total_length_m, fr[1].total_length_m, fr[2].total_length_m, Fmin,
      F_at_dmin, d_reach);
  EXPECT_EQ(fr[0].links, 5);  // platform → shoulder → elbow → forearm offset → wrist → flange (wrist frames merge)
  EXPECT_LT(F_at_dmin, Fmin);
  EXPECT_GT(d_reach, d_min);
}

// ---- trajectory scaling ----------------------------------------------------------------------------------------

namespace {
TrajectoryScaling make_scaling(double f_min = 10.0) {
  ScalingParams p;  // k_d = 4.5, k_p = 5: seed 001 L396
  p.f_min = f_min;
  return *TrajectoryScaling::create(p);
}
TrajectoryScaling::Input free_input(double t) {
  TrajectoryScaling::Input in;
  in.dt_s = 1e-3;
  in.s_n = 2.0 * t, in.sd_n = 2.0, in.sdd_n = 0.0, in.s_n_final = 1000.0;  // ṡ_r ≥ 0 for |Δṡ| ≤ 2
  in.F = 1e3;                                                              // far above F_min: no bound
  return in;
}
}  // namespace

TEST(TrajectoryScaling, UnconstrainedDynamicsWithThePapersGainsDecayToZero) {
  // Seed 001 L339–342, eq. (30), gains k_d = 4.5, k_p = 5 (L396): Δs̈ + 4.5 Δṡ + 5 Δs = 0, poles −2 and −2.5. From
  // Δs = 0, Δṡ = −1: Δs(t) = −2 (e^{−2t} − e^{−2.5t}) (hand-solved).
  TrajectoryScaling sc = make_scaling();
  EXPECT_EQ(sc.params().k_d_per_s, 4.5);
  EXPECT_EQ(sc.params().k_p_per_s2, 5.0);
  TrajectoryScaling::Output out;
  double worst[2] = {0, 0};
  const double dts[2] = {1e-3, 1e-4};
  for (int run = 0; run < 2; ++run) {
    const double dt = dts[run];
    sc.set_state(0.0, -1.0);
    for (int k = 0; k * dt < 10.0; ++k) {
      TrajectoryScaling::Input in = free_input(k * dt);
      in.dt_s = dt;
      ASSERT_EQ(sc.step(in, out), ScalingStatus::kScaling);
      const double t = (k + 1) * dt;
      worst[run] = std::max(worst[run], std::abs(out.ds - (-2.0 * (std::exp(-2 * t) - std::exp(-2.5 * t)))));
      EXPECT_FALSE(out.bound_active);
      EXPECT_FALSE(out.saturated);
    }
    EXPECT_LT(std::abs(sc.ds()), 1e-7);  // after 10 s: e^{−20} scale
    EXPECT_LT(std::abs(sc.dsd()), 1e-7);
  }
  // Δs̈ is held over each step from the state at its start: first order in dt.
  EXPECT_LT(worst[0], 1e-3);
  EXPECT_NEAR(worst[0] / worst[1], 10.0, 1.5);
  // At Δs = Δṡ = 0 it stays there: nominal.
  sc.reset();
  EXPECT_EQ(sc.step(free_input(0), out), ScalingStatus::kNominal);
  EXPECT_EQ(out.s_r, free_input(0).s_n + 2e-3);
}

TEST(TrajectoryScaling, BoundsKeepFDotNonNegativeAtFmin) {
  // Eqs. (27)–(29), L317–335: at F = F_min the applied Δs̈ gives Ḟ = μ1 Δs̈ + μ2 ≥ 0 (μ2 of (27) includes s̈_n Σμ1^i);
  // below F_min Ḟ ≥ recovery_rate · (F_min − F).
  Rng rng(9);
  TrajectoryScaling sc = make_scaling(50.0);
  TrajectoryScaling::Output out;
  int active_min = 0, active_max = 0;
  for (int k = 0; k < 2000; ++k) {
    sc.set_state(rng.uniform(-0.5, 0.0), rng.uniform(-0.05, 0.05));
    TrajectoryScaling::Input in = free_input(1.0);
    in.sd_n = rng.uniform(0.5, 1.0), in.sdd_n = rng.uniform(-0.2, 0.2);
    in.F = k % 3 == 0 ? 50.0 : rng.uniform(45.0, 50.0);
    in.mu1_sum = rng.uniform(-5.0, 5.0);
    in.mu2_sum = rng.uniform(-5.0, 5.0);
    ASSERT_NE(sc.step(in, out), ScalingStatus::kInvalidInput);
    if (out.status == ScalingStatus::kAbort) continue;
    ASSERT_TRUE(out.bound_active);
    EXPECT_DOUBLE_EQ(out.mu2, in.sdd_n * in.mu1_sum + in.mu2_sum);  // eq. (27)
    const double c = out.recovery_dropped ? 0.0 : sc.params().recovery_rate_per_s * (50.0 - in.F);
    if (in.F == 50.0) {
      EXPECT_GE(out.F_dot, -1e-9 * (1 + std::abs(out.mu2)));  // the seed's Ḟ ≥ 0 at F = F_min
    }
    EXPECT_GE(out.F_dot, c - 1e-9 * (1 + std::abs(out.mu2))) << in.mu1_sum << " " << in.mu2_sum;
    active_min += std::isfinite(out.dsdd_min);
    active_max += std::isfinite(out.dsdd_max);
  }
  EXPECT_GT(active_min, 100);  // μ1 > 0: eq. (29)
  EXPECT_GT(active_max, 100);  // μ1 < 0: eq. (28)
  // Within the band above F_min (1 by default): F may still fall, at most at κ (F − F_min) = 5 /s here.
  TrajectoryScaling::Input in = free_input(1.0);
  in.F = 50.5, in.mu1_sum = -3, in.mu2_sum = -10;
  sc.set_state(0, 0);
  sc.step(in, out);
  EXPECT_TRUE(out.bound_active);
  EXPECT_NEAR(out.F_dot, -5.0, 1e-9);
  // Above the band: no bound.
  in.F = 51.5;
  sc.step(in, out);
  EXPECT_FALSE(out.bound_active);
  EXPECT_TRUE(std::isinf(out.dsdd_min) && std::isinf(out.dsdd_max));
}

TEST(TrajectoryScaling, RemarkTwoAbortsWithoutAdvancingTheState) {
  // L344: Δṡ = −ṡ_n (the path already stopped) and Δs̈_max < 0 (more slowing needed): (25) would be violated.
  TrajectoryScaling sc = make_scaling(50.0);
  sc.set_state(-0.3, -0.5);
  TrajectoryScaling::Input in = free_input(2.0);
  in.sd_n = 0.5, in.sdd_n = 0.0;
  in.F = 50.0, in.mu1_sum = -2.0, in.mu2_sum = -1.0;  // Δs̈_max = −0.5
  TrajectoryScaling::Output out;
  EXPECT_EQ(sc.step(in, out), ScalingStatus::kAbort);
  EXPECT_EQ(out.reason, ScalingReason::kReverseMotion);
  EXPECT_DOUBLE_EQ(out.dsdd_max, -0.5);
  EXPECT_EQ(sc.ds(), -0.3);  // not advanced
  EXPECT_EQ(sc.dsd(), -0.5);
  EXPECT_DOUBLE_EQ(out.s_r, in.s_n - 0.3);  // σ_r(t_s⁻) for the impedance mode
  EXPECT_DOUBLE_EQ(out.sd_r, 0.0);
  // (26): a bound that needs speeding up past the end.
  sc.set_state(0.0, 0.0);
  in = free_input(0.0);
  in.s_n = 0.99995, in.sd_n = 0.1, in.s_n_final = 1.0;
  in.F = 50.0, in.mu1_sum = 1.0, in.mu2_sum = -200.0;  // Δs̈_min = 200
  EXPECT_EQ(sc.step(in, out), ScalingStatus::kAbort);
  EXPECT_EQ(out.reason, ScalingReason::kEndOvershoot);
}

TEST(TrajectoryScaling, PathInvariantsHoldOrTheStepAborts) {
  // (25) ṡ_r ≥ 0 and (26) s_r ≤ s_n(t_f) after every step that is not an abort, over random runs.
  Rng rng(13);
  long steps = 0, aborts = 0;
  for (int run = 0; run < 40; ++run) {
    TrajectoryScaling sc = make_scaling(20.0);
    const double T = 5.0, dt = 2e-3;
    for (int k = 0; k * dt < T; ++k) {
      const double t = k * dt;
      TrajectoryScaling::Input in;
      in.dt_s = dt;
      // Nominal law: s_n = (3τ² − 2τ³), τ = t / T (rest to rest on [0, 1]).
      const double tau = t / T;
      in.s_n = 3 * tau * tau - 2 * tau * tau * tau, in.sd_n = (6 * tau - 6 * tau * tau) / T;
      in.sdd_n = (6 - 12 * tau) / (T * T), in.s_n_final = 1.0;
      in.F = rng.uniform(18.0, 25.0), in.mu1_sum = rng.uniform(-3, 3), in.mu2_sum = rng.uniform(-3, 3);
      TrajectoryScaling::Output out;
      const ScalingStatus st = sc.step(in, out);
      ASSERT_NE(st, ScalingStatus::kInvalidInput);
      ++steps;
      if (st == ScalingStatus::kAbort) {
        ++aborts;
        continue;
      }
      EXPECT_GE(out.sd_r, -1e-12);
      EXPECT_LE(out.s_r, 1.0 + 1e-12);
    }
  }
  std::printf("path invariants: %ld steps, %ld aborts\n", steps, aborts);
  EXPECT_GT(steps - aborts, steps / 4);
}

TEST(TrajectoryScaling, BadInputIsRefusedAndTheStateKept) {
  TrajectoryScaling sc = make_scaling();
  sc.set_state(-0.1, 0.02);
  TrajectoryScaling::Output out;
  TrajectoryScaling::Input in = free_input(1.0);
  in.F = kNaN;
  EXPECT_EQ(sc.step(in, out), ScalingStatus::kInvalidInput);
  EXPECT_EQ(out.reason, ScalingReason::kNonFinite);
  in = free_input(1.0);
  in.dt_s = 0.0;
  EXPECT_EQ(sc.step(in, out), ScalingStatus::kInvalidInput);
  EXPECT_EQ(out.reason, ScalingReason::kBadPeriod);
  in = free_input(1.0);
  in.sd_n = -0.1;
  EXPECT_EQ(sc.step(in, out), ScalingStatus::kInvalidInput);
  EXPECT_EQ(out.reason, ScalingReason::kNegativeNominalSpeed);
  EXPECT_EQ(sc.ds(), -0.1);
  EXPECT_EQ(sc.dsd(), 0.02);
  sc.set_state(kNaN, 0.0);
  EXPECT_EQ(sc.ds(), -0.1);
  ScalingParams p;
  p.k_d_per_s = 0;
  EXPECT_FALSE(TrajectoryScaling::create(p));
}

TEST(TrajectoryScaling, ClosedLoopKeepsFAboveFminThenReturnsToTheNominal) {
  // P01's findings (i)–(ii) (L398–412) on a synthetic cell: a rigid two-segment "robot" translated along x by the
  // path (σ_n(s) = x0 + s e_x, so p̈ = e_x s̈_r: a_s = e_x, a_0 = 0), s_n = 0.2 t; a static chest point beside the
  // path; after 15 s the person walks away in y. F ≥ F_min (up to the first overshoot step) while scaling, Δs dips and
  // comes back to 0, no abort.
  const TeamSafetyIndex idx = make_index(1.0, 1.0);
  TrajectoryScaling sc = make_scaling(0.0);
  const Vec3 base0(0, 0, 1), base1(0.6, 0, 1), base2(0.6, 0.4, 1);
  const Vec3 ex = Vec3::UnitX();
  HumanPoint h = human_at({3.0, 0.9, 1.0});
  // F_min: the index with the robot where the path comes closest, scaled down: the robot must stop before that.
  TeamSafetyIndex::Input in;
  in.num_robots = 1, in.num_humans = 1;
  in.robots[0].count = 2;
  const auto place = [&](double s, double sd) {
    for (int l = 0; l < 2; ++l) {
      LinkSegment& seg = in.robots[0].segments[std::size_t(l)];
      seg.p0 = (l == 0 ? base0 : base1) + s * ex, seg.p1 = (l == 0 ? base1 : base2) + s * ex;
      seg.v0 = seg.v1 = sd * ex;
      seg.a_s0 = seg.a_s1 = ex;
      seg.a_00 = seg.a_01 = Vec3::Zero();
    }
  };
  TeamSafetyIndex::Output out;
  place(2.7, 0.0);
  in.humans[0] = h;
  idx.evaluate(in, out);
  const double F_close = out.F;
  place(0.0, 0.0);
  idx.evaluate(in, out);
  const double F_far = out.F;
  ScalingParams sp;
  sp.f_min = F_close + 0.3 * (F_far - F_close);
  sc = *TrajectoryScaling::create(sp);
  const double dt = 1e-3;
  double min_ds = 0, min_margin = 1e9, first_active = -1;
  bool aborted = false;
  TrajectoryScaling::Output so;
  for (int k = 0; k < 30000; ++k) {
    const double t = k * dt;
    if (t > 15.0) h.v = Vec3(0, 1.0, 0), h.p += h.v * dt;  // walks away
    const double s_n = 0.2 * t;
    const double s_r = s_n + sc.ds(), sd_r = 0.2 + sc.dsd();
    place(s_r, sd_r);
    in.humans[0] = h;
    ASSERT_EQ(idx.evaluate(in, out), IndexStatus::kOk);
    TrajectoryScaling::Input si;
    si.dt_s = dt, si.s_n = s_n, si.sd_n = 0.2, si.sdd_n = 0.0, si.s_n_final = 100.0;
    si.F = out.F, si.mu1_sum = out.mu1, si.mu2_sum = out.mu2;
    const ScalingStatus st = sc.step(si, so);
    aborted = aborted || st == ScalingStatus::kAbort;
    if (so.bound_active && first_active < 0) first_active = t;
    if (first_active >= 0 && t > first_active + 0.01) min_margin = std::min(min_margin, out.F - sp.f_min);
    min_ds = std::min(min_ds, sc.ds());
  }
  std::printf("closed loop: bound first active at %.2f s, min F - F_min %.2e, min ds %.3f, final ds %.2e\n",
              first_active, min_margin, min_ds, sc.ds());
  EXPECT_FALSE(aborted);
  EXPECT_GT(first_active, 0.0);
  EXPECT_GT(min_margin, -1e-6 * (F_far - F_close));  // F ≥ F_min (finding (i))
  EXPECT_LT(min_ds, -0.2);                           // Δs dipped: the team slowed down (finding (ii))
  EXPECT_LT(std::abs(sc.ds()), 1e-3);                // and came back to the nominal
}

// ---- real time -------------------------------------------------------------------------------------------------

TEST(TeamIndex, EvaluateChainSegmentsAndStepAllocateNothing) {
  const TeamSafetyIndex idx = make_index();
  Rng rng(17);
  const Team t = random_team(rng);
  TeamSafetyIndex::Input in;
  team_input(t, 0.0, 0.0, in);  // warm-up outside the count (Eigen's first use)
  in.num_humans = 2;
  in.humans[0] = human_at({1.1, 0.6, 1.2}, {0.2, 0, 0});
  in.humans[1] = human_at({3.0, 3.0, 1.2});
  TrajectoryScaling sc = make_scaling(30.0);
  TeamSafetyIndex::Output out;
  TrajectoryScaling::Output so;
  double sum = 0;
  const long before = allocation_count();
  for (int k = 0; k < 500; ++k) {
    team_input(t, 0.1 * (k % 7), 1e-3 * (k % 11), in);
    in.humans[0].p.x() = 1.0 + 1e-3 * k;
    if (k % 50 == 0) in.humans[1].p.y() = kNaN;
    if (k % 50 == 1) in.humans[1].p.y() = 3.0;
    idx.evaluate(in, out);
    TrajectoryScaling::Input si = free_input(k * 1e-3);
    si.F = std::isfinite(out.F) ? out.F : 0.0, si.mu1_sum = std::isfinite(out.mu1) ? out.mu1 : 0.0;
    sc.step(si, so);
    sum += std::isfinite(out.F) ? out.F : 0.0;
  }
  EXPECT_EQ(allocation_count() - before, 0);
  EXPECT_GT(sum, 0.0);
}
