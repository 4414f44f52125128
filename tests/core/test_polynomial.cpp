// Tests for cellmate/core/polynomial.hpp: evaluation helpers and the real-root finder used by seed 003's IK.
//
// Reference roots are the ones the test polynomials are built from (so the tests do not trust the solver to define
// the truth). Building coefficients from roots rounds them, which moves the roots of the stored polynomial by up to
// ~d·eps·κ(r); tolerances that must cover that say so.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "cellmate/core/polynomial.hpp"

namespace cellmate {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
using Complex = std::complex<double>;

// Coefficients (ascending) of lead · Π (x - real_i) · Π (x - z_j)(x - conj z_j).
std::vector<double> expand(double lead, const std::vector<double>& real, const std::vector<Complex>& pairs = {}) {
  std::vector<double> c{lead};
  auto multiply = [&c](const std::vector<double>& f) {
    std::vector<double> out(c.size() + f.size() - 1, 0.0);
    for (size_t i = 0; i < c.size(); ++i) {
      for (size_t j = 0; j < f.size(); ++j) out[i + j] += c[i] * f[j];
    }
    c = std::move(out);
  };
  for (double r : real) multiply({-r, 1.0});
  for (Complex z : pairs) multiply({std::norm(z), -2.0 * z.real(), 1.0});
  return c;
}

// Sensitivity of the simple root roots[i] of a polynomial built by `expand` to the rounding done while building it:
// |Δp(r)| <= d eps |lead| Π(|r| + |z_j|), divided by |p'(r)| = |lead| Π_{j≠i} |r - z_j|.
double build_condition(const std::vector<Complex>& roots, size_t i) {
  const double r = roots[i].real();
  double num = 1.0, den = 1.0;
  for (size_t j = 0; j < roots.size(); ++j) {
    num *= std::abs(r) + std::abs(roots[j]);
    if (j != i) den *= std::abs(Complex(r) - roots[j]);
  }
  return num / den;
}

// |p(x)| / (d eps Σ|c_k||x|^k): below ~1 means x is an exact root of p with coefficients perturbed by a relative d eps
// (Horner's own rounding bound is 2 d eps), i.e. x is as good as double precision allows.
double scaled_residual(const std::vector<double>& c, double x) {
  double v = 0.0, s = 0.0;
  for (size_t k = c.size(); k-- > 0;) {
    v = v * x + c[k];
    s = s * std::abs(x) + std::abs(c[k]);
  }
  return std::abs(v) / (static_cast<double>(c.size() - 1) * kEps * s);
}

// The two finders with fixed storage (find_real_roots_isolated, find_real_roots_bernstein) as a RealRoots, so that
// the same cases and property tests run on each (TEST_P below) and on the companion finder.
using FixedFinder = Status (*)(std::span<const double>, const PolynomialRootsOptions&, RealRootsFixed&);
Result<RealRoots> run_fixed(FixedFinder finder, const std::vector<double>& c, const PolynomialRootsOptions& o = {}) {
  RealRootsFixed f;
  if (Status s = finder(c, o, f); !s) return s.error();
  RealRoots r;
  r.roots.assign(f.roots.begin(), f.roots.begin() + f.count);
  r.degree_drop = f.degree_drop;
  r.degree = static_cast<int>(c.size()) - 1 - f.degree_drop;
  return r;
}

class FixedStorageRoots : public ::testing::TestWithParam<FixedFinder> {
 protected:
  Result<RealRoots> isolated(const std::vector<double>& c, const PolynomialRootsOptions& o = {}) const {
    return run_fixed(GetParam(), c, o);
  }
  bool is_bernstein() const { return GetParam() == &find_real_roots_bernstein; }
};
INSTANTIATE_TEST_SUITE_P(Finders, FixedStorageRoots,
                         ::testing::Values(&find_real_roots_isolated, &find_real_roots_bernstein),
                         [](const ::testing::TestParamInfo<FixedFinder>& info) {
                           return std::string(info.param == &find_real_roots_bernstein ? "Bernstein" : "Chain");
                         });

// ---------------------------------------------------------------------------------------------------------------
TEST(PolynomialHelpers, HornerValueAndDerivative) {
  const std::vector<double> p{1.0, -2.0, 3.0};  // 1 - 2x + 3x^2
  EXPECT_DOUBLE_EQ(evaluate(p, 2.0), 9.0);
  EXPECT_DOUBLE_EQ(evaluate(p, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(evaluate(std::vector<double>{}, 3.0), 0.0);
  const ValueAndDerivative vd = evaluate_with_derivative(p, 2.0);
  EXPECT_DOUBLE_EQ(vd.value, 9.0);
  EXPECT_DOUBLE_EQ(vd.derivative, 10.0);  // -2 + 6x

  std::vector<double> d(2, -1.0);
  ASSERT_EQ(derivative(p, d), 2u);
  EXPECT_EQ(d, (std::vector<double>{-2.0, 6.0}));
  std::vector<double> none(1, 42.0);
  EXPECT_EQ(derivative(std::vector<double>{5.0}, none), 0u);  // a constant has an empty derivative
  EXPECT_EQ(none[0], 42.0);
}

// ---------------------------------------------------------------------------------------------------------------
TEST(PolynomialRoots, SmallDegreeExact) {
  auto linear = real_roots(std::vector<double>{-3.0, 2.0});
  ASSERT_TRUE(linear.ok());
  ASSERT_EQ(linear->size(), 1u);
  EXPECT_NEAR((*linear)[0], 1.5, 1e-12);

  auto quadratic = real_roots(std::vector<double>{-2.0, 1.0, 1.0});  // (x - 1)(x + 2)
  ASSERT_TRUE(quadratic.ok());
  ASSERT_EQ(quadratic->size(), 2u);
  EXPECT_NEAR((*quadratic)[0], -2.0, 1e-12);
  EXPECT_NEAR((*quadratic)[1], 1.0, 1e-12);

  auto sqrt2 = real_roots(std::vector<double>{-2.0, 0.0, 1.0});
  ASSERT_TRUE(sqrt2.ok());
  ASSERT_EQ(sqrt2->size(), 2u);
  EXPECT_NEAR((*sqrt2)[0], -std::sqrt(2.0), 1e-12);
  EXPECT_NEAR((*sqrt2)[1], std::sqrt(2.0), 1e-12);

  auto cubic = real_roots(std::vector<double>{-6.0, 11.0, -6.0, 1.0});  // (x-1)(x-2)(x-3)
  ASSERT_TRUE(cubic.ok());
  ASSERT_EQ(cubic->size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR((*cubic)[static_cast<size_t>(i)], i + 1.0, 1e-12);

  // Exactly representable coefficients, roots of mixed sign and size, leading coefficient -3.
  const std::vector<double> quartic_roots{-8.0, -0.25, 0.5, 4.0};
  auto quartic = real_roots(expand(-3.0, quartic_roots));
  ASSERT_TRUE(quartic.ok());
  ASSERT_EQ(quartic->size(), 4u);
  for (size_t i = 0; i < 4; ++i) EXPECT_NEAR((*quartic)[i], quartic_roots[i], 1e-12 * std::abs(quartic_roots[i]));
}

TEST(PolynomialRoots, OverallScaleDoesNotMatter) {
  for (double scale : {1e-200, 1e-10, 1.0, 1e10, 1e200}) {
    auto r = real_roots(expand(scale, {-1.0, 2.0, 3.0}));
    ASSERT_TRUE(r.ok()) << scale;
    ASSERT_EQ(r->size(), 3u) << scale;
    EXPECT_NEAR((*r)[0], -1.0, 1e-12);
    EXPECT_NEAR((*r)[1], 2.0, 1e-12);
    EXPECT_NEAR((*r)[2], 3.0, 1e-12);
  }
}

TEST(PolynomialRoots, RootsSpanningTwelveOrdersOfMagnitude) {
  // Balancing the companion matrix is what makes the small roots come out with full relative accuracy here.
  const std::vector<double> roots{-1e6, -1e-3, 1e-6, 1.0, 1e3};
  auto r = real_roots(expand(1.0, roots));
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->size(), roots.size());
  for (size_t i = 0; i < roots.size(); ++i) EXPECT_NEAR((*r)[i], roots[i], 1e-12 * std::abs(roots[i])) << i;
}

TEST(PolynomialRoots, EigenvaluesAloneAreAccurateBecauseOfBalancing) {
  // Without Newton, the companion eigenvalues themselves give every root of this 18-orders-of-magnitude spread to
  // ~1e-15 relative; unbalanced, QR's error ~eps·||A|| leaves the 1e-9 root with no correct digit.
  const std::vector<double> roots{-1e6, -1.0, -1e-6, 1e-9, 1e-3, 1e3, 1e9};
  PolynomialRootsOptions no_newton;
  no_newton.newton_iterations = 0;
  auto r = real_roots(expand(1.0, roots), no_newton);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->size(), roots.size());
  for (size_t i = 0; i < roots.size(); ++i) EXPECT_NEAR((*r)[i], roots[i], 1e-9 * std::abs(roots[i])) << i;
}

TEST(PolynomialRoots, SixteenSeparatedRandomRootsToOnePartIn1e9) {
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> jitter(-0.1, 0.1), lead(0.5, 2.0);
  double worst = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> roots;  // one per 0.5-wide slot of [-4, 4]: separation >= 0.3
    for (int i = 0; i < 16; ++i) roots.push_back(-3.75 + 0.5 * i + jitter(rng));
    auto r = find_real_roots(expand(trial % 2 ? lead(rng) : -lead(rng), roots));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->degree, 16);
    EXPECT_EQ(r->degree_drop, 0);
    ASSERT_EQ(r->roots.size(), 16u) << "trial " << trial;
    for (size_t i = 0; i < 16; ++i) {
      const double err = std::abs(r->roots[i].x - roots[i]) / std::max(1.0, std::abs(roots[i]));
      EXPECT_LE(err, 1e-9) << "trial " << trial << " root " << roots[i];
      EXPECT_EQ(r->roots[i].multiplicity, 1);
      worst = std::max(worst, err);
    }
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
}

// ---------------------------------------------------------------------------------------------------------------
// Multiple and clustered roots. Rounding splits an m-fold root into a ring of radius ~eps^(1/m) (double: ~1e-8,
// often as a complex pair; triple: ~1e-5). Each such root is returned ONCE with its multiplicity, at the centre of
// the ring refined on p^(m-1), which has a simple root there — so an exact multiple root comes back to ~1e-12.
TEST(PolynomialRoots, DoubleRootReturnedOnceWithMultiplicityTwo) {
  auto r = find_real_roots(std::vector<double>{4.0, -4.0, 1.0});  // (x - 2)^2
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->roots.size(), 1u);
  EXPECT_NEAR(r->roots[0].x, 2.0, 1e-12);
  EXPECT_EQ(r->roots[0].multiplicity, 2);
  // The error estimate is the double root's sensitivity sqrt(2 eps Σ|c||x|^k / |p''|) ~ 1e-7, not 0.
  EXPECT_GT(r->roots[0].error_estimate, 1e-9);
  EXPECT_LT(r->roots[0].error_estimate, 1e-6);

  // Inside a larger polynomial: (x - 2)^2 (x + 1)(x - 3)(x^2 + 1).
  auto big = find_real_roots(expand(1.0, {2.0, 2.0, -1.0, 3.0}, {Complex(0.0, 1.0)}));
  ASSERT_TRUE(big.ok());
  ASSERT_EQ(big->roots.size(), 3u);
  EXPECT_NEAR(big->roots[0].x, -1.0, 1e-12);
  EXPECT_NEAR(big->roots[1].x, 2.0, 1e-12);
  EXPECT_EQ(big->roots[1].multiplicity, 2);
  EXPECT_NEAR(big->roots[2].x, 3.0, 1e-12);
}

TEST(PolynomialRoots, TripleRootInsideDegreeEight) {
  // (x - 0.5)^3 (x + 1)(x - 1.5)(x - 3)(x^2 + 2x + 5): coefficients exact in binary.
  auto r = find_real_roots(expand(2.0, {0.5, 0.5, 0.5, -1.0, 1.5, 3.0}, {Complex(-1.0, 2.0)}));
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->roots.size(), 4u);
  EXPECT_NEAR(r->roots[0].x, -1.0, 1e-12);
  EXPECT_NEAR(r->roots[1].x, 0.5, 1e-12);
  EXPECT_EQ(r->roots[1].multiplicity, 3);
  EXPECT_NEAR(r->roots[2].x, 1.5, 1e-12);
  EXPECT_NEAR(r->roots[3].x, 3.0, 1e-12);
}

TEST(PolynomialRoots, HighMultiplicityRootsExact) {
  // (x - 1/2)^m: rounding scatters the eigenvalues on a circle of radius ~0.5·eps^(1/m) (0.1 for m = 16), mostly
  // far off the axis; they are gathered because p is numerically zero at their real parts.
  for (int m = 4; m <= 16; m += 4) {
    auto r = find_real_roots(expand(1.0, std::vector<double>(static_cast<size_t>(m), 0.5)));
    ASSERT_TRUE(r.ok());
    ASSERT_EQ(r->roots.size(), 1u) << m;
    EXPECT_NEAR(r->roots[0].x, 0.5, 1e-12) << m;
    EXPECT_EQ(r->roots[0].multiplicity, m);
  }
  // Next to other roots: (x - 1/8)^9 (x - 2)(x + 3) and (x + 1/8)^12 (x - 5/4)(x + 19/4)(x + 5). The real
  // eigenvalues at the ends of such a ring have |p| several eps·Σ|c||x|^k (the eigensolver's backward error), so
  // they are gathered by comparing p at the midpoints with p at the eigenvalues, not with a fixed eps multiple.
  for (const auto& [roots, m] :
       std::vector<std::pair<std::vector<double>, int>>{{{2.0, -3.0}, 9}, {{1.25, -4.75, -5.0}, 12}}) {
    const double r0 = m == 9 ? 0.125 : -0.125;
    std::vector<double> all(static_cast<size_t>(m), r0);
    all.insert(all.end(), roots.begin(), roots.end());
    auto r = find_real_roots(expand(1.0, all));
    ASSERT_TRUE(r.ok());
    ASSERT_EQ(r->roots.size(), roots.size() + 1) << m;
    for (const RealRoot& x : r->roots) {
      if (std::abs(x.x - r0) > 0.5) continue;
      EXPECT_NEAR(x.x, r0, 1e-12) << m;
      EXPECT_EQ(x.multiplicity, m);
    }
  }
  auto two = find_real_roots(expand(1.0, {-0.75, -0.75, -0.75, -0.75, 2.0, 2.0, 2.0}));  // (x + 3/4)^4 (x - 2)^3
  ASSERT_TRUE(two.ok());
  ASSERT_EQ(two->roots.size(), 2u);
  EXPECT_NEAR(two->roots[0].x, -0.75, 1e-12);
  EXPECT_EQ(two->roots[0].multiplicity, 4);
  EXPECT_NEAR(two->roots[1].x, 2.0, 1e-12);
  EXPECT_EQ(two->roots[1].multiplicity, 3);
}

TEST(PolynomialRoots, MultipleRootsNextToOtherRootsArePolishedOnTheirDerivative) {
  // Exact (dyadic) coefficients with a triple / quadruple root among neighbours 0.125 ... 1.25 away. The centroid of
  // the eigenvalue cluster alone is off by ~3e-9 / 1e-8 here; Newton on the 2nd / 3rd derivative brings it to ~3e-11.
  const std::vector<std::pair<std::vector<double>, int>> cases{
      {{-4.0, -4.0, -4.0, -4.75, -4.625, -2.375, -3.5, -1.25}, 3},
      {{-3.875, -3.875, -3.875, -3.875, -2.0, -4.375, -4.75, -3.25}, 4}};
  for (const auto& [roots, m] : cases) {
    auto r = find_real_roots(expand(1.0, roots));
    ASSERT_TRUE(r.ok());
    ASSERT_EQ(r->roots.size(), roots.size() - static_cast<size_t>(m) + 1) << m;
    bool found = false;
    for (const RealRoot& x : r->roots) {
      if (x.multiplicity != m) continue;
      found = true;
      EXPECT_NEAR(x.x, roots[0], 1e-10) << m;
    }
    EXPECT_TRUE(found) << m;
  }
}

TEST(PolynomialRoots, UnresolvableClusterReturnedOnceAtItsCentre) {
  // Roots 1, 1 + 1e-6, 1 + 2e-6. Perturbing the coefficients by one ulp (~2e-16 · 8) moves these roots by
  // ~(2e-15)^(1/3) ≈ 1e-5, ten times their spacing: no double-precision method can separate them. The solver
  // returns one root of multiplicity 3 at the cluster's centre (1 + 1e-6, which IS well conditioned), and an
  // error estimate that honestly says the members are only known to ~1e-5.
  auto r = find_real_roots(expand(1.0, {1.0, 1.0 + 1e-6, 1.0 + 2e-6}));
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->roots.size(), 1u);
  EXPECT_NEAR(r->roots[0].x, 1.0 + 1e-6, 1e-9);
  EXPECT_EQ(r->roots[0].multiplicity, 3);
  EXPECT_GT(r->roots[0].error_estimate, 2e-6);
}

TEST(PolynomialRoots, CloseButResolvableRootsStayApart) {
  // Rounding moves these roots by ~eps·Σ|c_k|/|p'| ≈ 9e-16/gap (1e-11 ... 1e-8), less than their gap, so they are
  // told apart and polished separately rather than merged into a double root. 1e-7 is ~4x above the merge limit.
  for (double gap : {1e-4, 1e-6, 1e-7}) {
    auto r = find_real_roots(expand(1.0, {1.0, 1.0 + gap}));
    ASSERT_TRUE(r.ok());
    ASSERT_EQ(r->roots.size(), 2u) << gap;
    EXPECT_NEAR(r->roots[0].x, 1.0, 10.0 * 4.0 * kEps / gap) << gap;
    EXPECT_NEAR(r->roots[1].x, 1.0 + gap, 10.0 * 4.0 * kEps / gap) << gap;
    EXPECT_EQ(r->roots[0].multiplicity, 1);
  }
  // ... unless the caller asks for coarser deduplication: then they are one root of multiplicity 2.
  PolynomialRootsOptions coarse;
  coarse.dedup_tolerance = 1e-3;
  auto merged = find_real_roots(expand(1.0, {1.0, 1.0 + 1e-4}), coarse);
  ASSERT_TRUE(merged.ok());
  ASSERT_EQ(merged->roots.size(), 1u);
  EXPECT_EQ(merged->roots[0].multiplicity, 2);
  EXPECT_NEAR(merged->roots[0].x, 1.0, 2e-4);
}

TEST(PolynomialRoots, CloseRealPairThatTheEigensolverReturnsAsComplex) {
  // Found by random search: next to roots spanning 1e-4 ... 6e5, QR returns the two real roots 2e-6 apart near
  // 3.8065 as a complex pair whose extremum is not numerically zero. p changes sign twice there (p(x*) p''(x*) < 0),
  // so both are recovered from the local quadratic and polished, instead of being dropped as "complex".
  // (Order as found: it fixes the rounding of the expanded coefficients, and so the eigensolver's output.)
  std::vector<double> roots{3.8064768629069166,  3.8064789190964796,   -0.024070491547522471, -595477.50778581761,
                            -9.6173250507586374, -0.14177563721804748, 8.1088401714998594e-05};
  auto r = real_roots(expand(1.0, roots));
  std::sort(roots.begin(), roots.end());
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->size(), roots.size());
  for (size_t i = 0; i < roots.size(); ++i) EXPECT_NEAR((*r)[i], roots[i], 1e-8 * std::abs(roots[i])) << i;
}

TEST(PolynomialRoots, NearRealComplexPairsAreNotReal) {
  // (x - 1)^2 + 1e-6: roots 1 ± 1e-3 i, far outside rounding (which could only fake ~1e-8).
  auto pair = real_roots(std::vector<double>{1.0 + 1e-6, -2.0, 1.0});
  ASSERT_TRUE(pair.ok());
  EXPECT_TRUE(pair->empty());

  // A simple root with a complex pair right above it: (x - 1)((x - 1)^2 + b^2). p and p'' vanish at x = 1, so a
  // test on p(x) alone would call this a triple root; it is one simple root.
  for (double b : {5e-3, 0.5}) {
    auto r = find_real_roots(expand(1.0, {1.0}, {Complex(1.0, b)}));
    ASSERT_TRUE(r.ok());
    ASSERT_EQ(r->roots.size(), 1u) << b;
    EXPECT_NEAR(r->roots[0].x, 1.0, 1e-9) << b;
    EXPECT_EQ(r->roots[0].multiplicity, 1) << b;
  }
}

TEST(PolynomialRoots, CoefficientNoiseKeepsADoubleRootNearZero) {
  // A double root at x0 = 7e-4 among roots of size ~1..10 (max|c| ~ 1e6 ≫ |c0| ~ 1e-2), then the coefficients
  // perturbed by an absolute 1e-14·max|c|, as an elimination leaves them (the Gen3 lite IK): the pair turns
  // complex. With exact-coefficient noise it is lost; with coefficient_noise it is one double root.
  const double x0 = 7e-4;
  std::vector<double> c = expand(1.0, {x0, x0, 1.5, -2.0, 3.0, 4.0, -5.0, 6.0, 7.0, 8.0});
  double cmax = 0.0;
  for (double v : c) cmax = std::max(cmax, std::abs(v));
  c[0] += 1e-14 * cmax;  // pushes the double root off the axis (p(x0) > 0 at a local minimum)
  const auto near_x0 = [&](const RealRoots& r) {
    for (const RealRoot& z : r.roots)
      if (std::abs(z.x - x0) < 1e-5) return true;
    return false;
  };
  auto exact = find_real_roots(c);
  ASSERT_TRUE(exact.ok());
  EXPECT_FALSE(near_x0(*exact));
  PolynomialRootsOptions o;
  o.coefficient_noise = 1e-13;
  auto noisy = find_real_roots(c, o);
  ASSERT_TRUE(noisy.ok());
  EXPECT_TRUE(near_x0(*noisy));
  EXPECT_EQ(noisy->roots.size(), exact->roots.size() + 1);  // nothing else changes
  o.coefficient_noise = -1.0;
  EXPECT_FALSE(find_real_roots(c, o).ok());
}

// ---------------------------------------------------------------------------------------------------------------
// Seed 003 solves the IK as Σ_{i=0}^{16} E_i T1^i = 0 with T1 = tan(θ1/2) (seed 003, eq. (17)). As θ1 → π,
// T1 → ∞, so when θ1 = π is a solution the degree-16 coefficient vanishes (exactly, or up to rounding of the
// E_i): that solution is not a finite root, it shows up as degree_drop = 1 and the IK must try θ1 = π directly.
TEST(PolynomialRoots, VanishingLeadingCoefficientIsRootAtInfinity) {
  std::vector<double> finite;  // 15 roots in (-2, 2), so the tiny c16 perturbs them by < 1e-13
  for (int i = 0; i < 15; ++i) finite.push_back(-1.9 + 0.26 * i);
  std::vector<double> c = expand(0.7, finite);
  c.push_back(0.0);  // c16 = 0: a nominal degree-16 polynomial
  ASSERT_EQ(c.size(), 17u);
  double cmax = 0.0;
  for (double ci : c) cmax = std::max(cmax, std::abs(ci));

  for (double c16 : {0.0, 1e-18 * cmax, -1e-18 * cmax}) {
    c[16] = c16;
    auto r = find_real_roots(c);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->degree_drop, 1) << c16;
    EXPECT_EQ(r->degree, 15) << c16;
    ASSERT_EQ(r->roots.size(), 15u) << c16;
    for (size_t i = 0; i < 15; ++i) EXPECT_NEAR(r->roots[i].x, finite[i], 1e-9) << c16;
  }

  // c16 = 1e-6 · scale is not negligible: the 16th root is a genuine finite (if large) root, ≈ -c15/c16 - Σ finite
  // by Vieta (≈ -2.1e4). It must be a root to full precision: the Newton correction p/p' is < 1e-12 of it.
  c[16] = 1e-6 * cmax;
  auto big = find_real_roots(c);
  ASSERT_TRUE(big.ok());
  EXPECT_EQ(big->degree_drop, 0);
  ASSERT_EQ(big->roots.size(), 16u);
  double vieta = -c[15] / c[16];
  for (double r : finite) vieta -= r;
  const double x = big->roots.front().x;
  EXPECT_NEAR(x, vieta, 1e-4 * std::abs(vieta));
  const ValueAndDerivative pd = evaluate_with_derivative(c, x);
  EXPECT_LT(std::abs(pd.value / pd.derivative), 1e-12 * std::abs(x));
  EXPECT_LT(std::abs(big->roots[1].x), 2.0);
}

TEST(PolynomialRoots, FiniteRootsArePolishedOnTheFullPolynomial) {
  // c16 just small enough to count as a root at infinity (~ -2e13). The eigenvalues come from the degree-15 part,
  // but the returned roots are roots of the polynomial that was passed in, c16 included: residual at rounding
  // level (measured 0.01; the unpolished degree-15 roots leave 2.6 in these units).
  std::vector<double> finite;
  for (int i = 0; i < 15; ++i) finite.push_back(-1.9 + 0.26 * i);
  std::vector<double> c = expand(0.7, finite);
  c.push_back(-c[15] / 2e13);
  auto r = real_roots(c);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->size(), 15u);
  EXPECT_EQ(find_real_roots(c)->degree_drop, 1);
  for (double x : *r) EXPECT_LT(scaled_residual(c, x), 0.5) << x;
}

TEST(PolynomialRoots, WeierstrassThetaEqualsPi) {
  // a cos θ + b sin θ + c = 0 with cos θ = (1 - T²)/(1 + T²), sin θ = 2T/(1 + T²) becomes
  // (c - a) T² + 2b T + (a + c) = 0. With a = c, θ = π solves it (a·(-1) + c = 0) and the T² coefficient vanishes
  // — here only up to rounding, as it would coming out of the IK's E_i: a = 0.1 + 0.2 ≠ c = 0.3 by 1 ulp.
  const double a = 0.1 + 0.2, b = 0.45, cc = 0.3;
  auto r = find_real_roots(std::vector<double>{a + cc, 2.0 * b, cc - a});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->degree_drop, 1);  // θ = π
  ASSERT_EQ(r->roots.size(), 1u);
  const double theta = 2.0 * std::atan(r->roots[0].x);
  EXPECT_NEAR(a * std::cos(theta) + b * std::sin(theta) + cc, 0.0, 1e-15);
  EXPECT_NEAR(a * std::cos(std::numbers::pi) + b * std::sin(std::numbers::pi) + cc, 0.0, 1e-15);
}

TEST(PolynomialRoots, LargeRootsAreNotMistakenForInfinity) {
  // 16 roots in [3, 10.5]: c0/c16 = Π r ≈ 1e12, so "|c16| < 1e-12 · max|c|" would call c16 negligible. The
  // root-bound test (largest root >= ~7 here, far below infinity_threshold) keeps the degree.
  std::vector<double> roots;
  for (int i = 0; i < 16; ++i) roots.push_back(3.0 + 0.5 * i);
  const std::vector<double> c = expand(1.0, roots);
  double cmax = 0.0;
  for (double ci : c) cmax = std::max(cmax, std::abs(ci));
  ASSERT_LT(std::abs(c[16]), 1e-12 * cmax);
  auto r = find_real_roots(c);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->degree, 16);
  EXPECT_EQ(r->degree_drop, 0);
  int total = 0;
  for (const RealRoot& root : r->roots) total += root.multiplicity;
  EXPECT_EQ(total, 16);  // Wilkinson-like and ill-conditioned, but all 16 are accounted for as real
}

// ---------------------------------------------------------------------------------------------------------------
TEST(PolynomialRoots, NoRealRoots) {
  auto a = find_real_roots(std::vector<double>{1.0, 0.0, 1.0});  // x^2 + 1
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(a->roots.empty());
  EXPECT_EQ(a->degree, 2);

  auto b = real_roots(expand(1.0, {}, {Complex(0.0, 1.0), Complex(0.0, 2.0), Complex(-1.0, 2.0)}));
  ASSERT_TRUE(b.ok());
  EXPECT_TRUE(b->empty());

  std::vector<Complex> pairs;  // degree 16, eight pairs, some close to the axis in relative terms
  for (int i = 0; i < 8; ++i) pairs.emplace_back(-3.5 + i, 0.05 + 0.1 * i);
  auto c = real_roots(expand(1.0, {}, pairs));
  ASSERT_TRUE(c.ok());
  EXPECT_TRUE(c->empty());
}

TEST(PolynomialRoots, RootsAtZeroAreExact) {
  auto cube = find_real_roots(std::vector<double>{0.0, 0.0, 0.0, 1.0});  // x^3
  ASSERT_TRUE(cube.ok());
  ASSERT_EQ(cube->roots.size(), 1u);
  EXPECT_EQ(cube->roots[0].x, 0.0);
  EXPECT_EQ(cube->roots[0].multiplicity, 3);
  EXPECT_EQ(cube->roots[0].error_estimate, 0.0);

  auto mixed = find_real_roots(std::vector<double>{0.0, 0.0, -1.0, 1.0});  // x^2 (x - 1)
  ASSERT_TRUE(mixed.ok());
  ASSERT_EQ(mixed->roots.size(), 2u);
  EXPECT_EQ(mixed->roots[0].x, 0.0);
  EXPECT_EQ(mixed->roots[0].multiplicity, 2);
  EXPECT_NEAR(mixed->roots[1].x, 1.0, 1e-15);

  auto with_pair = real_roots(std::vector<double>{0.0, 1.0, 0.0, 1.0});  // x (x^2 + 1)
  ASSERT_TRUE(with_pair.ok());
  EXPECT_EQ(*with_pair, std::vector<double>{0.0});

  auto tiny = real_roots(std::vector<double>{0.0, 1e-300});  // 1e-300 x: still exactly the root 0
  ASSERT_TRUE(tiny.ok());
  EXPECT_EQ(*tiny, std::vector<double>{0.0});

  std::vector<double> x16(17, 0.0);
  x16[16] = 1.0;
  auto sixteen = find_real_roots(x16);
  ASSERT_TRUE(sixteen.ok());
  ASSERT_EQ(sixteen->roots.size(), 1u);
  EXPECT_EQ(sixteen->roots[0].multiplicity, 16);

  // Roots at 0 next to small nonzero roots: exact zero from the trailing coefficient, the others polished.
  auto near_zero = real_roots(expand(1.0, {0.0, 0.0, 1e-8, -1e-8}));
  ASSERT_TRUE(near_zero.ok());
  ASSERT_EQ(near_zero->size(), 3u);
  EXPECT_NEAR((*near_zero)[0], -1e-8, 1e-20);
  EXPECT_EQ((*near_zero)[1], 0.0);
  EXPECT_NEAR((*near_zero)[2], 1e-8, 1e-20);
}

TEST(PolynomialRoots, ConstantHasNoRoots) {
  auto r = find_real_roots(std::vector<double>{5.0});
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->roots.empty());
  EXPECT_EQ(r->degree, 0);
  EXPECT_EQ(r->degree_drop, 0);

  auto dropped = find_real_roots(std::vector<double>{-2.0, 0.0, 0.0});  // nominal degree 2, all leading zero
  ASSERT_TRUE(dropped.ok());
  EXPECT_TRUE(dropped->roots.empty());
  EXPECT_EQ(dropped->degree, 0);
  EXPECT_EQ(dropped->degree_drop, 2);
}

TEST(PolynomialRoots, RejectsBadInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const std::vector<std::vector<double>> bad{
      {},                           // no polynomial
      {0.0},                        // identically zero: every x is a root
      {0.0, 0.0, 0.0},              //
      {1.0, nan, 1.0},              //
      {1.0, 2.0, inf},              //
      {-inf, 1.0},                  //
      std::vector<double>(18, 1.0)  // degree 17 > kMaxPolynomialDegree
  };
  for (const auto& c : bad) {
    auto r = find_real_roots(c);
    ASSERT_FALSE(r.ok()) << c.size();
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
    EXPECT_FALSE(r.error().message.empty());
    EXPECT_FALSE(real_roots(c).ok());
  }
  EXPECT_TRUE(find_real_roots(std::vector<double>(17, 1.0)).ok());  // degree 16 is fine

  PolynomialRootsOptions o;
  o.newton_iterations = -1;
  EXPECT_FALSE(find_real_roots(std::vector<double>{1.0, 1.0}, o).ok());
  o = {};
  o.imag_tolerance = nan;
  EXPECT_FALSE(find_real_roots(std::vector<double>{1.0, 1.0}, o).ok());
  o = {};
  o.infinity_threshold = 0.0;
  EXPECT_FALSE(find_real_roots(std::vector<double>{1.0, 1.0}, o).ok());
}

// ---------------------------------------------------------------------------------------------------------------
// find_real_roots_isolated (derivative-chain isolation): the known cases above, and agreement with the companion
// finder as the oracle. Multiple roots may come back as one root with its multiplicity or as several nearby roots
// whose multiplicities add up (a zero point next to a simple root), so clusters are checked by that sum.
int multiplicity_near(const RealRoots& r, double x0, double radius) {
  int m = 0;
  for (const RealRoot& z : r.roots)
    if (std::abs(z.x - x0) <= radius) m += z.multiplicity;
  return m;
}

TEST_P(FixedStorageRoots, SimpleDoubleAndTripleRoots) {
  auto lin = isolated({-3.0, 2.0});
  ASSERT_TRUE(lin.ok());
  ASSERT_EQ(lin->roots.size(), 1u);
  EXPECT_NEAR(lin->roots[0].x, 1.5, 1e-15);
  const std::vector<double> quartic_roots{-8.0, -0.25, 0.5, 4.0};
  auto quartic = isolated(expand(-3.0, quartic_roots));
  ASSERT_TRUE(quartic.ok());
  ASSERT_EQ(quartic->roots.size(), 4u);
  for (size_t i = 0; i < 4; ++i) EXPECT_NEAR(quartic->roots[i].x, quartic_roots[i], 1e-14 * std::abs(quartic_roots[i]));
  // (x - 2)^2: the extremum of p, where p = 0 exactly, is returned once with multiplicity 2.
  auto dbl = isolated({4.0, -4.0, 1.0});
  ASSERT_TRUE(dbl.ok());
  ASSERT_EQ(dbl->roots.size(), 1u);
  EXPECT_NEAR(dbl->roots[0].x, 2.0, 1e-12);
  EXPECT_EQ(dbl->roots[0].multiplicity, 2);
  // (x - 2)^2 (x + 1)(x - 3)(x^2 + 1).
  auto big = isolated(expand(1.0, {2.0, 2.0, -1.0, 3.0}, {Complex(0.0, 1.0)}));
  ASSERT_TRUE(big.ok());
  EXPECT_EQ(multiplicity_near(*big, 2.0, 1e-6), 2);
  EXPECT_EQ(multiplicity_near(*big, -1.0, 1e-12), 1);
  EXPECT_EQ(multiplicity_near(*big, 3.0, 1e-12), 1);
  EXPECT_EQ(big->roots.size(), 3u);
  // (x - 0.5)^3 (x + 1)(x - 1.5)(x - 3)(x^2 + 2x + 5): rounding moves a triple root by ~eps^(1/3) ≈ 1e-5.
  auto triple = isolated(expand(2.0, {0.5, 0.5, 0.5, -1.0, 1.5, 3.0}, {Complex(-1.0, 2.0)}));
  ASSERT_TRUE(triple.ok());
  EXPECT_EQ(multiplicity_near(*triple, 0.5, 1e-4), 3);
  EXPECT_EQ(multiplicity_near(*triple, -1.0, 1e-12), 1);
  EXPECT_EQ(multiplicity_near(*triple, 1.5, 1e-12), 1);
  EXPECT_EQ(multiplicity_near(*triple, 3.0, 1e-12), 1);
}

TEST_P(FixedStorageRoots, ClusteredAndCloseRoots) {
  // 1, 1 + 1e-6, 1 + 2e-6: not separable in double precision (see UnresolvableClusterReturnedOnceAtItsCentre);
  // all three are accounted for within the ~1e-5 that rounding allows.
  // A cluster may be over-counted (a zero point and the sign changes beside it are each reported, see the header),
  // never under-counted, and nothing is returned away from it.
  auto cluster = isolated(expand(1.0, {1.0, 1.0 + 1e-6, 1.0 + 2e-6}));
  ASSERT_TRUE(cluster.ok());
  EXPECT_GE(multiplicity_near(*cluster, 1.0 + 1e-6, 2e-5), 3);
  EXPECT_EQ(multiplicity_near(*cluster, 1.0 + 1e-6, 2e-5), multiplicity_near(*cluster, 1.0, 1e9));
  // Resolvable: two simple roots each to within rounding / gap.
  for (double gap : {1e-3, 1e-5}) {
    auto r = isolated(expand(1.0, {1.0, 1.0 + gap, -2.0, 3.5}));
    ASSERT_TRUE(r.ok());
    ASSERT_EQ(r->roots.size(), 4u) << gap;
    EXPECT_NEAR(r->roots[1].x, 1.0, 1e-13 / gap) << gap;
    EXPECT_NEAR(r->roots[2].x, 1.0 + gap, 1e-13 / gap) << gap;
    EXPECT_EQ(r->roots[1].multiplicity, 1);
  }
  // (x - 1/2)^8 (x + 3): one cluster of eight at 1/2 (within eps^(1/8) ≈ 0.01) and the simple root.
  std::vector<double> eight(8, 0.5);
  eight.push_back(-3.0);
  auto r8 = isolated(expand(1.0, eight));
  ASSERT_TRUE(r8.ok());
  if (is_bernstein()) {
    // The Bernstein finder recognises zero points up to multiplicity 4 (roots of p', p'', p'''): an unresolvable
    // cluster of eight comes back as at least one root inside it, and nothing else appears (see the header).
    EXPECT_GE(multiplicity_near(*r8, 0.5, 0.02), 1);
    EXPECT_EQ(multiplicity_near(*r8, 0.5, 0.02) + 1, multiplicity_near(*r8, 0.0, 1e9));
  } else {
    EXPECT_EQ(multiplicity_near(*r8, 0.5, 0.02), 8);
  }
  EXPECT_EQ(multiplicity_near(*r8, -3.0, 1e-12), 1);
}

TEST_P(FixedStorageRoots, RootsNearInfinityAndDegreeDrop) {
  // T1 = tan(θ1/2) → ∞ as θ1 → π (seed 003, eq. (17)): a vanishing leading coefficient is a root at infinity.
  std::vector<double> finite;
  for (int i = 0; i < 15; ++i) finite.push_back(-1.9 + 0.26 * i);
  std::vector<double> c = expand(0.7, finite);
  c.push_back(0.0);
  double cmax = 0.0;
  for (double ci : c) cmax = std::max(cmax, std::abs(ci));
  for (double c16 : {0.0, 1e-18 * cmax, -1e-18 * cmax}) {
    c[16] = c16;
    auto r = isolated(c);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->degree_drop, 1) << c16;
    ASSERT_EQ(r->roots.size(), 15u) << c16;
    for (size_t i = 0; i < 15; ++i) EXPECT_NEAR(r->roots[i].x, finite[i], 1e-9) << c16;
  }
  // Not negligible: a genuine large root (θ1 a few 1e-6 rad from π), found to full relative precision.
  c[16] = 1e-6 * cmax;
  auto big = isolated(c);
  ASSERT_TRUE(big.ok());
  EXPECT_EQ(big->degree_drop, 0);
  ASSERT_EQ(big->roots.size(), 16u);
  const ValueAndDerivative pd = evaluate_with_derivative(c, big->roots.front().x);
  EXPECT_LT(std::abs(pd.value / pd.derivative), 1e-12 * std::abs(big->roots.front().x));
  // Roots at ±1e8 next to roots ~1 (θ1 = π ∓ 2e-8): each to 1e-12 relative.
  const std::vector<double> wide{-1e8, -0.5, 0.25, 1.0, 3.0, 1e8};
  auto w = isolated(expand(1.0, wide));
  ASSERT_TRUE(w.ok());
  ASSERT_EQ(w->roots.size(), wide.size());
  for (size_t i = 0; i < wide.size(); ++i) EXPECT_NEAR(w->roots[i].x, wide[i], 1e-12 * std::abs(wide[i])) << i;
  // The Weierstrass case of WeierstrassThetaEqualsPi: c2 = 0 up to 1 ulp.
  const double a = 0.1 + 0.2, b = 0.45, cc = 0.3;
  auto pi = isolated({a + cc, 2.0 * b, cc - a});
  ASSERT_TRUE(pi.ok());
  EXPECT_EQ(pi->degree_drop, 1);
  ASSERT_EQ(pi->roots.size(), 1u);
}

TEST_P(FixedStorageRoots, NoRealRootsRootsAtZeroAndNoise) {
  std::vector<Complex> pairs;
  for (int i = 0; i < 8; ++i) pairs.emplace_back(-3.5 + i, 0.05 + 0.1 * i);
  auto none = isolated(expand(1.0, {}, pairs));
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->roots.empty());
  auto zero = isolated({0.0, 0.0, -1.0, 1.0});  // x^2 (x - 1)
  ASSERT_TRUE(zero.ok());
  ASSERT_EQ(zero->roots.size(), 2u);
  EXPECT_EQ(zero->roots[0].x, 0.0);
  EXPECT_EQ(zero->roots[0].multiplicity, 2);
  EXPECT_NEAR(zero->roots[1].x, 1.0, 1e-15);
  // The double root near 0 that noise pushed off the axis (CoefficientNoiseKeepsADoubleRootNearZero).
  const double x0 = 7e-4;
  std::vector<double> c = expand(1.0, {x0, x0, 1.5, -2.0, 3.0, 4.0, -5.0, 6.0, 7.0, 8.0});
  double cmax = 0.0;
  for (double v : c) cmax = std::max(cmax, std::abs(v));
  c[0] += 1e-14 * cmax;
  auto exact = isolated(c);
  ASSERT_TRUE(exact.ok());
  EXPECT_EQ(multiplicity_near(*exact, x0, 1e-5), 0);
  PolynomialRootsOptions o;
  o.coefficient_noise = 1e-13;
  auto noisy = isolated(c, o);
  ASSERT_TRUE(noisy.ok());
  EXPECT_EQ(multiplicity_near(*noisy, x0, 1e-5), 2);
  EXPECT_EQ(noisy->roots.size(), exact->roots.size() + 1);
  // Bad input is refused as by find_real_roots.
  EXPECT_FALSE(isolated({}).ok());
  EXPECT_FALSE(isolated({0.0, 0.0}).ok());
  EXPECT_FALSE(isolated(std::vector<double>(18, 1.0)).ok());
}

TEST_P(FixedStorageRoots, AgreesWithTheCompanionFinder) {
  // Random degree-16 coefficients spanning orders of magnitude: the same real roots as find_real_roots (the oracle),
  // to 1e-8 relative (measured: 20 000 of 20 000 agree).
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 5000; ++trial) {
    std::vector<double> c(17);
    for (double& x : c) x = g(rng) * std::pow(10.0, g(rng));
    auto a = find_real_roots(c);
    auto b = isolated(c);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a->degree_drop, b->degree_drop) << trial;
    ASSERT_EQ(a->roots.size(), b->roots.size()) << trial;
    for (size_t i = 0; i < a->roots.size(); ++i)
      EXPECT_NEAR(a->roots[i].x, b->roots[i].x, 1e-8 * std::max(1.0, std::abs(a->roots[i].x))) << trial;
  }
}

TEST(PolynomialRootsBernstein, ClosePairsAgreeWithTheCompanionFinder) {
  // Close real pairs (1e-4 … 1e-2 apart, as in the IK polynomial of seed 003, whose pairs sit around one extremum
  // each: the two roots beside one extremum, iterated in lockstep with all the others) at degree 16 (the isolator's
  // compile-time degree) and 15 (its run-time one), the rest simple roots and complex pairs: the same real roots as the
  // oracle find_real_roots. Only where the rounding of the built coefficients leaves the roots determined (every oracle
  // root's error estimate below 1e-9; 1100 of the 2000): in the others some roots are uncertain (up to ~1e-4 where a
  // pair is next to further close roots), and there the two finders may differ on "two simple roots" against "one
  // double root" (measured: 42 of the 2000 count differently, the same 42 before and after this round's changes of the
  // isolator).
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int pairs_checked = 0, trials_checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int d = 15 + trial % 2;
    const int close = 1 + static_cast<int>(rng() % 3);
    std::vector<double> real;
    std::vector<Complex> complex;
    for (int i = 0; i < close; ++i) {
      const double r = -3.0 + 6.0 * u(rng), gap = std::pow(10.0, -4.0 + 2.0 * u(rng));
      real.push_back(r), real.push_back(r + gap);
    }
    while (static_cast<int>(real.size() + 2 * complex.size()) + 2 <= d) {
      if (u(rng) < 0.5) {
        const double re = -3.0 + 6.0 * u(rng);
        complex.emplace_back(re, 0.1 + u(rng));
      } else {
        real.push_back(-3.0 + 6.0 * u(rng));
      }
    }
    while (static_cast<int>(real.size() + 2 * complex.size()) < d) real.push_back(-3.0 + 6.0 * u(rng));
    const std::vector<double> c = expand(1.0 + u(rng), real, complex);
    ASSERT_EQ(static_cast<int>(c.size()), d + 1);
    auto a = find_real_roots(c);
    auto b = run_fixed(&find_real_roots_bernstein, c);
    ASSERT_TRUE(a.ok() && b.ok());
    double worst = 0.0;
    for (const RealRoot& x : a->roots) worst = std::max(worst, x.error_estimate);
    if (worst > 1e-9) continue;
    ++trials_checked;
    ASSERT_EQ(a->roots.size(), b->roots.size()) << trial;
    for (size_t i = 0; i < a->roots.size(); ++i) {
      EXPECT_EQ(a->roots[i].multiplicity, b->roots[i].multiplicity) << trial;
      // Both polish to a backward error of ~d eps, so they agree to ~d times the (1-ulp) error estimates.
      const double tol = 2.0 * d * (a->roots[i].error_estimate + b->roots[i].error_estimate) +
                         1e-13 * std::max(1.0, std::abs(a->roots[i].x));
      EXPECT_NEAR(a->roots[i].x, b->roots[i].x, tol) << trial;
    }
    pairs_checked += close;
  }
  EXPECT_GT(trials_checked, 1000);
  EXPECT_GT(pairs_checked, 1800);
  ::testing::Test::RecordProperty("trials_checked", trials_checked);
}

TEST(PolynomialRootsBernstein, RangesGiveExactlyTheFullSearchsRootsInside) {
  // Random polynomials of degree 1–16 (real roots, close pairs, complex pairs, roots near 0, ±1 and far out) and 0–4
  // random ranges (some reaching ±∞, some across 0 or ±1): the restricted search returns every root of the full
  // search inside the ranges, bit for bit, and nothing the full search does not return.
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double inf = std::numeric_limits<double>::infinity();
  auto point = [&] {
    const double r = u(rng);
    if (r < 0.6) return -4.0 + 8.0 * u(rng);
    if (r < 0.8) return (u(rng) < 0.5 ? -1.0 : 1.0) * (1.0 + 1e-3 * (u(rng) - 0.5));
    const double m = std::pow(10.0, -3.0 + 6.0 * u(rng));
    return u(rng) < 0.5 ? -m : m;
  };
  int inside_checked = 0, outside_skipped = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const int d = trial % 3 == 0 ? 16 : 1 + static_cast<int>(rng() % 16);
    std::vector<double> real;
    std::vector<Complex> complex;
    while (static_cast<int>(real.size() + 2 * complex.size()) < d) {
      const double kind = u(rng);
      if (kind < 0.2 && static_cast<int>(real.size() + 2 * complex.size()) + 2 <= d) {
        complex.emplace_back(point(), 0.01 + u(rng));
      } else if (kind < 0.4 && static_cast<int>(real.size() + 2 * complex.size()) + 2 <= d) {
        const double r = point();
        real.push_back(r), real.push_back(r + std::pow(10.0, -5.0 + 3.0 * u(rng)));
      } else {
        real.push_back(point());
      }
    }
    const std::vector<double> c = expand(0.5 + u(rng), real, complex);
    std::vector<RootRange> ranges(rng() % (kMaxRootRanges + 1));
    for (RootRange& r : ranges) {
      double a = point(), b = point();
      if (a > b) std::swap(a, b);
      const double k = u(rng);
      r = {k < 0.15 ? -inf : a, k > 0.85 ? inf : b};
    }
    RealRootsFixed full, part;
    ASSERT_TRUE(find_real_roots_bernstein(c, {}, full).ok());
    ASSERT_TRUE(find_real_roots_bernstein_in(c, {}, ranges, part).ok());
    EXPECT_EQ(full.degree_drop, part.degree_drop) << trial;
    const auto same = [](const RealRoot& a, const RealRoot& b) {
      return a.x == b.x && a.multiplicity == b.multiplicity && a.error_estimate == b.error_estimate;
    };
    for (int i = 0; i < part.count; ++i) {
      bool in_full = false;
      for (int j = 0; j < full.count; ++j) in_full = in_full || same(part.roots[size_t(i)], full.roots[size_t(j)]);
      EXPECT_TRUE(in_full) << "trial " << trial << ": root " << part.roots[size_t(i)].x << " not of the full search";
    }
    for (int j = 0; j < full.count; ++j) {
      const RealRoot& r = full.roots[size_t(j)];
      bool inside = false;
      for (const RootRange& g : ranges) inside = inside || (g.lo <= r.x && r.x <= g.hi);
      if (!inside) {
        ++outside_skipped;
        continue;
      }
      bool found = false;
      for (int i = 0; i < part.count; ++i) found = found || same(part.roots[size_t(i)], r);
      EXPECT_TRUE(found) << "trial " << trial << ": root " << r.x << " inside a range but not returned";
      ++inside_checked;
    }
  }
  EXPECT_GT(inside_checked, 5000);
  EXPECT_GT(outside_skipped, 5000);
  // Bad ranges: one clear error each.
  RealRootsFixed out;
  const std::vector<double> c = expand(1.0, {0.5, 2.0});
  const std::vector<RootRange> nan_range = {{std::nan(""), 1.0}};
  const auto bad = find_real_roots_bernstein_in(c, {}, nan_range, out);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("NaN"), std::string::npos);
  const std::vector<RootRange> too_many(kMaxRootRanges + 1, RootRange{0.0, 1.0});
  EXPECT_FALSE(find_real_roots_bernstein_in(c, {}, too_many, out).ok());
  // No ranges: nothing searched; all of the line: the full search.
  ASSERT_TRUE(find_real_roots_bernstein_in(c, {}, std::vector<RootRange>{}, out).ok());
  EXPECT_EQ(out.count, 0);
  ASSERT_TRUE(find_real_roots_bernstein_in(c, {}, std::vector<RootRange>{{-inf, inf}}, out).ok());
  ASSERT_EQ(out.count, 2);
  EXPECT_NEAR(out.roots[0].x, 0.5, 1e-15);
  EXPECT_NEAR(out.roots[1].x, 2.0, 1e-15);
}

TEST(PolynomialRootsBernstein, PieceBoundariesZeroPointsAndInfinity) {
  // The line is cut at 0 and ±β (β = 1 unless p is within noise there) into pieces, |x| >= β by the reversed
  // polynomial: roots on or next to the cuts must come back once, with their multiplicity.
  const auto bern = [](const std::vector<double>& c, const PolynomialRootsOptions& o = {}) {
    return run_fixed(&find_real_roots_bernstein, c, o);
  };
  auto ends = bern(expand(1.0, {-1.0, 1.0, 2.0, -3.0}, {Complex(0.0, 1.0)}));  // roots exactly at ±1
  ASSERT_TRUE(ends.ok());
  ASSERT_EQ(ends->roots.size(), 4u);
  const std::vector<double> expected{-3.0, -1.0, 1.0, 2.0};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(ends->roots[i].x, expected[i], 1e-14) << i;
    EXPECT_EQ(ends->roots[i].multiplicity, 1) << i;
  }
  auto dbl = bern(expand(1.0, {1.0, 1.0, -0.5, 3.0}));  // (x - 1)^2 at the cut
  ASSERT_TRUE(dbl.ok());
  EXPECT_EQ(multiplicity_near(*dbl, 1.0, 1e-6), 2);
  EXPECT_EQ(multiplicity_near(*dbl, 0.0, 1e9), 4);
  // A double root at 1, -1 and 1e6, moved off the axis (a complex pair) or split in two by a perturbation of c[0]:
  // with coefficient_noise above the perturbation it is kept either way (one zero point, or two simple roots).
  // (At 1e6 the constant term is far below p's scale there: the leading one, the reversed polynomial's constant
  // term, is perturbed instead.)
  PolynomialRootsOptions noisy;
  noisy.coefficient_noise = 1e-9;
  for (double r0 : {1.0, -1.0, 1e6}) {
    for (double sign : {-1.0, 1.0}) {
      std::vector<double> c = expand(1.0, {r0, r0, 0.3, -2.0, 5.0});
      double cmax = 0.0;
      for (double v : c) cmax = std::max(cmax, std::abs(v));
      if (r0 > 10.0) {
        c.back() += sign * 1e-11;
      } else {
        c[0] += sign * 1e-11 * cmax;
      }
      auto r = bern(c, noisy);
      ASSERT_TRUE(r.ok());
      EXPECT_EQ(multiplicity_near(*r, r0, 1e-4 * std::abs(r0)), 2) << r0 << " " << sign;
      EXPECT_EQ(multiplicity_near(*r, 0.0, 1e12), 5) << r0 << " " << sign;
      auto exact = bern(c);  // without noise: two simple roots or none
      ASSERT_TRUE(exact.ok());
      const int m = multiplicity_near(*exact, r0, 1e-4 * std::abs(r0));
      EXPECT_TRUE(m == 0 || m == 2) << r0 << " " << sign << " " << m;
      for (const RealRoot& z : exact->roots) EXPECT_EQ(z.multiplicity, 1);
    }
  }
  // A zero point exactly at 0 (x^2 + 1e-20 has no real root; within noise of its coefficients it is a double root),
  // seen from both sides of the cut at 0: once, multiplicity 2.
  std::vector<double> z = expand(1.0, {3.0, -2.0}, {Complex(0.0, 1e-10)});
  auto z_exact = bern(z);
  ASSERT_TRUE(z_exact.ok());
  EXPECT_EQ(multiplicity_near(*z_exact, 0.0, 1e-3), 0);
  auto z_noisy = bern(z, noisy);
  ASSERT_TRUE(z_noisy.ok());
  ASSERT_EQ(multiplicity_near(*z_noisy, 0.0, 1e-3), 2);
  EXPECT_EQ(z_noisy->roots.size(), 3u);
  // A zero point at infinity: 1e-15 x^4 + x^2 - 1 (leading coefficient within noise, not negligible by the bound:
  // its two other roots are ±3e7 i) is a degree drop only when the noise allows it.
  const std::vector<double> inf{-1.0, 0.0, 1.0, 0.0, 1e-15};
  auto inf_exact = bern(inf);
  ASSERT_TRUE(inf_exact.ok());
  EXPECT_EQ(inf_exact->degree_drop, 0);
  EXPECT_EQ(inf_exact->roots.size(), 2u);
  auto inf_noisy = bern(inf, noisy);
  ASSERT_TRUE(inf_noisy.ok());
  EXPECT_EQ(inf_noisy->degree_drop, 1);
  EXPECT_EQ(inf_noisy->roots.size(), 2u);
}

// ---------------------------------------------------------------------------------------------------------------
// 10,000 random polynomials of degree 1..16 built from random real roots and complex-conjugate pairs (|Im| at
// least 2% of max(1, |Re|)), roots mostly in [-5, 5] and 20% log-uniform in ±[1e-3, 1e3], leading coefficient
// ±10^[-3, 3]. Every true real root r must be matched by a returned root within tol(r) and every returned root must
// be within tol of a true one, where tol(r) = 4 d eps κ(r) + 1e-14 max(1, |r|) and κ(r) = Π(|r| + |z_j|) / |Π_{j≠i}
// (r - z_j)| bounds how far rounding while *building* the coefficients moves r (first order; measured worst ~0.45 of
// d eps κ). Multiplicities must add up to the number of real roots, >= 99% of roots must be within 1e-9, and each
// simple root must be backward stable: |p(x)| <= 2 d eps Σ|c_k||x|^k.
template <class Finder>
void ten_thousand_random_polynomials(Finder find_roots) {
  std::mt19937_64 rng(20240601);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto random_root = [&] {
    if (u(rng) < 0.8) return -5.0 + 10.0 * u(rng);
    const double m = std::pow(10.0, -3.0 + 6.0 * u(rng));
    return u(rng) < 0.5 ? -m : m;
  };
  int total_roots = 0, within_1e9 = 0;
  for (int trial = 0; trial < 10000; ++trial) {
    const int d = 1 + static_cast<int>(rng() % 16);
    const int pairs = static_cast<int>(rng() % static_cast<unsigned>(d / 2 + 1));
    std::vector<double> real;
    std::vector<Complex> complex, all;
    for (int i = 0; i < d - 2 * pairs; ++i) real.push_back(random_root());
    for (int i = 0; i < pairs; ++i) {
      const double re = random_root();
      complex.emplace_back(re, (0.02 + u(rng)) * std::max(1.0, std::abs(re)));
    }
    for (double r : real) all.emplace_back(r);
    for (Complex z : complex) {
      all.push_back(z);
      all.push_back(std::conj(z));
    }
    const double sign = u(rng) < 0.5 ? -1.0 : 1.0;  // (one draw per statement: argument order is unspecified)
    const double lead = sign * std::pow(10.0, -3.0 + 6.0 * u(rng));
    const std::vector<double> c = expand(lead, real, complex);
    auto r = find_roots(c);
    ASSERT_TRUE(r.ok()) << "trial " << trial;
    ASSERT_EQ(r->degree, d);
    ASSERT_EQ(r->degree_drop, 0);

    std::vector<double> tol(real.size());
    for (size_t i = 0; i < real.size(); ++i) {
      tol[i] = 4.0 * d * kEps * build_condition(all, i) + 1e-14 * std::max(1.0, std::abs(real[i]));
    }
    int multiplicity_sum = 0;
    for (size_t k = 0; k < r->roots.size(); ++k) {
      const RealRoot& x = r->roots[k];
      if (x.multiplicity == 1) {  // backward stable: worst seen ~0.3 (without Newton polishing: ~60)
        EXPECT_LE(scaled_residual(c, x.x), 2.0) << "trial " << trial;
      }
      if (k > 0) {
        ASSERT_LT(r->roots[k - 1].x, x.x) << "not sorted/distinct, trial " << trial;
      }
      bool matches = false;
      for (size_t i = 0; i < real.size(); ++i) matches = matches || std::abs(x.x - real[i]) <= tol[i];
      EXPECT_TRUE(matches) << "spurious root " << x.x << " in trial " << trial;
      multiplicity_sum += x.multiplicity;
    }
    for (size_t i = 0; i < real.size(); ++i) {
      double best = std::numeric_limits<double>::infinity();
      for (const RealRoot& x : r->roots) best = std::min(best, std::abs(x.x - real[i]));
      EXPECT_LE(best, tol[i]) << "missed root " << real[i] << " in trial " << trial << " (degree " << d << ")";
      ++total_roots;
      within_1e9 += best <= 1e-9 * std::max(1.0, std::abs(real[i]));
    }
    EXPECT_EQ(multiplicity_sum, static_cast<int>(real.size())) << "trial " << trial;
  }
  EXPECT_GE(within_1e9, 0.99 * total_roots) << within_1e9 << " of " << total_roots;
  ::testing::Test::RecordProperty("real_roots_checked", total_roots);
  ::testing::Test::RecordProperty("within_1e-9_relative", within_1e9);
}

TEST(PolynomialRootsProperty, TenThousandRandomPolynomials) {
  ten_thousand_random_polynomials([](const std::vector<double>& c) { return find_real_roots(c); });
}
TEST_P(FixedStorageRoots, PropertyTenThousandRandomPolynomials) {
  ten_thousand_random_polynomials([this](const std::vector<double>& c) { return isolated(c); });
}

// Double roots are where IK branches meet; they must never be lost, whether rounding turns them into a complex pair,
// two close real roots, or keeps them double. 2,000 random polynomials of degree 2..16 with one double root r0 in
// [-4, 4], the other roots at least 0.3 away, complex pairs with |Im| >= 0.05. Rounding the built coefficients can
// move a double root by δ2 = sqrt(d eps Π(|r0| + |z_j|) / |Π_{others} (r0 - z_j)|) (typically 1e-7 ... 1e-4). The
// nearest returned root must be within 2 δ2 (worst seen over 50,000 cases: 0.32 δ2), and the returned roots within
// max(1e-3, 10 δ2) of r0 must have multiplicities adding up to 2 (one double root, or two simple ones).
template <class Finder>
void double_roots_are_never_lost(Finder find_roots, double factor) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const int d = 2 + static_cast<int>(rng() % 15);
    const int pairs = static_cast<int>(rng() % static_cast<unsigned>((d - 2) / 2 + 1));
    const double r0 = -4.0 + 8.0 * u(rng);
    std::vector<double> real{r0, r0};
    std::vector<Complex> complex;
    for (int i = 0; i < d - 2 - 2 * pairs; ++i) {
      double r = -5.0 + 10.0 * u(rng);
      while (std::abs(r - r0) < 0.3) r = -5.0 + 10.0 * u(rng);
      real.push_back(r);
    }
    while (static_cast<int>(complex.size()) < pairs) {
      const double re = -5.0 + 10.0 * u(rng);
      const double im = 0.05 + u(rng);
      if (std::abs(Complex(re, im) - r0) >= 0.3) complex.emplace_back(re, im);
    }
    double num = 1.0, den = 1.0;
    auto account = [&](Complex z, bool other) {
      num *= std::abs(r0) + std::abs(z);
      if (other) den *= std::abs(Complex(r0) - z);
    };
    for (size_t i = 0; i < real.size(); ++i) account(real[i], i >= 2);
    for (Complex z : complex) {
      account(z, true);
      account(std::conj(z), true);
    }
    const double delta2 = std::sqrt(d * kEps * num / den);

    auto r = find_roots(expand(1.0, real, complex));
    ASSERT_TRUE(r.ok());
    int multiplicity = 0;
    double best = std::numeric_limits<double>::infinity();
    for (const RealRoot& x : r->roots) {
      if (std::abs(x.x - r0) < std::max(1e-3, 10.0 * delta2)) multiplicity += x.multiplicity;
      best = std::min(best, std::abs(x.x - r0));
    }
    EXPECT_LE(best, factor * delta2) << "trial " << trial << " r0 = " << r0;
    EXPECT_EQ(multiplicity, 2) << "trial " << trial << " r0 = " << r0;
  }
}

TEST(PolynomialRootsProperty, DoubleRootsAreNeverLost) {
  double_roots_are_never_lost([](const std::vector<double>& c) { return find_real_roots(c); }, 2.0);
}
TEST_P(FixedStorageRoots, PropertyDoubleRootsAreNeverLost) {
  // A double root that rounding split into two real roots comes back as those two (sign changes of the computed
  // p, up to ~δ2 on either side of r0), not as their midpoint polished on p' as find_real_roots does: 4 δ2.
  double_roots_are_never_lost([this](const std::vector<double>& c) { return isolated(c); }, 4.0);
}

}  // namespace
}  // namespace cellmate
