// cellmate/core/polynomial.hpp — real polynomials of degree <= 16: evaluation, derivatives, real roots.
//
// Coefficients are always in ascending order: c[0] + c[1] x + ... + c[n] x^n.
//
// The root finder exists for the all-solution inverse kinematics of seed 003 (Gosselin–Liu style): the IK
// reduces to a univariate polynomial of degree <= 16 in T1 = tan(θ1/2), and every *real* root is one posture.
// Two things that matter there and that a plain `roots()` hides are reported explicitly:
//  - a vanishing leading coefficient (the degree drops): with the Weierstrass substitution, a root T1 → ∞ is
//    θ1 = π, so `degree_drop > 0` tells the IK to try θ1 = π by back substitution;
//  - multiple and clustered roots (two IK branches meeting at a singular posture) are returned once, with a
//    multiplicity and an error estimate, instead of as several nearly-equal roots or as a lost complex pair.
//
// Two methods. find_real_roots: eigenvalues of the balanced companion matrix (real Schur form by Eigen's Francis QR),
// candidates filtered and grouped by how p itself behaves near them (not by a fixed |Im λ| cut), then guarded Newton
// polishing on the original coefficients; everything up to the returned vector lives on the stack.
// find_real_roots_isolated: real roots only, by derivative-chain isolation and bracketed Newton, no allocation
// (measured ~3× faster than find_real_roots at degree 16). find_real_roots_bernstein: real roots only, by Bernstein
// subdivision, no allocation — what the IK uses (measured 1.5× / 2.4× faster than the chain in bench_polynomial's
// degree-16 rows; the IK's roots went from 12.0 to 5.8 µs per pose, bench_ik); find_real_roots is the test oracle
// of both.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "cellmate/core/result.hpp"

namespace cellmate {

/// Largest polynomial degree accepted (the 16 IK solutions of a general 6R arm); storage is fixed to it.
inline constexpr int kMaxPolynomialDegree = 16;

/// Value of the polynomial `coeffs` (ascending) at x, by Horner's rule. 0 for an empty span.
inline double evaluate(std::span<const double> coeffs, double x) noexcept {
  double v = 0.0;
  for (size_t k = coeffs.size(); k-- > 0;) v = v * x + coeffs[k];
  return v;
}

/// p(x) and p'(x) together (one Horner pass), for Newton steps.
struct ValueAndDerivative {
  double value = 0.0;
  double derivative = 0.0;
};
inline ValueAndDerivative evaluate_with_derivative(std::span<const double> coeffs, double x) noexcept {
  ValueAndDerivative r;
  for (size_t k = coeffs.size(); k-- > 0;) {
    r.derivative = r.derivative * x + r.value;
    r.value = r.value * x + coeffs[k];
  }
  return r;
}

/// Writes the coefficients of p' (ascending, coeffs.size() - 1 of them, none for a constant) to `out` and
/// returns how many were written. `out` must hold at least coeffs.size() - 1 values; it may not alias `coeffs`.
size_t derivative(std::span<const double> coeffs, std::span<double> out) noexcept;

/// Tuning of the real-root finder. The defaults suit double-precision coefficients with no further noise.
struct PolynomialRootsOptions {
  /// A root with |x| beyond about this is "at infinity": its leading coefficient is dropped and counted in
  /// `RealRoots::degree_drop` instead of the root being returned. Decided from the coefficients with the bound
  /// max|root| >= max_k (|c[n-k] / c[n]| / C(n,k))^(1/k), so a polynomial whose roots are merely large (say 16 roots
  /// near 6, c[0]/c[16] ≈ 3e12) is not mistaken for a degenerate one, as a plain |c[n]| / max|c| test would.
  /// For T1 = tan(θ1/2), |T1| > 1e12 means |θ1 - π| < 2e-12.
  double infinity_threshold = 1e12;
  /// Complex eigenvalues λ with |Im λ| <= imag_tolerance · |λ| are examined as possible real roots (so are pairs at
  /// whose real part p is numerically zero). A multiple real root comes out of the eigensolver as a ring of radius
  /// ~ eps^(1/m) (1e-8 for a double root, 6e-6 for a triple, partly complex), so this is only a coarse prefilter:
  /// whether a near-real pair is real is decided by p itself.
  double imag_tolerance = 1e-2;
  /// p is "numerically zero" at x when |p(x)| <= residual_tolerance · 2d · eps · Σ|c_k| |x|^k, i.e. within
  /// residual_tolerance times the classical bound on Horner's rounding error (d = degree). A point where p and its
  /// first m-1 derivatives are that small (see find_real_roots) is accepted as an m-fold root; generous on purpose,
  /// because losing a double root (two IK branches meeting) is worse than calling a nearly real pair real.
  double residual_tolerance = 2.0;
  /// Coefficients that are results of a computation (e.g. an elimination with cancellations) are known only to an
  /// absolute error, not to 1 ulp: coefficient_noise is that error relative to max|c_k|, added to the test above as
  /// coefficient_noise · max|c| · Σ|x|^k. It matters where Σ|c_k||x|^k is much smaller than max|c| (roots near 0, or
  /// large): a double root there that the noise split into a complex pair is otherwise lost. 0 = exact coefficients.
  double coefficient_noise = 0.0;
  /// Two neighbouring eigenvalues are examined as one (multiple) root when |p| at the midpoint of their real parts,
  /// relative to Σ|c_k| |x|^k, is below merge_tolerance · eps or below its value at the eigenvalues themselves: the
  /// midpoint is then as much a root as they are. Tighter than residual_tolerance, so that close but resolvable
  /// roots stay apart (1 and 1 + 1e-7 are two roots).
  double merge_tolerance = 1.0;
  /// Newton steps per root on the original coefficients (on p^(m-1) for an m-fold root). A step is kept only if it
  /// decreases |p^(m-1)| and stays closer to its own eigenvalue than to any other; 0 disables polishing.
  int newton_iterations = 4;
  /// Roots closer than dedup_tolerance · max(|x1|, |x2|) after polishing are reported once (multiplicities add).
  double dedup_tolerance = 1e-10;
};

/// One distinct real root.
struct RealRoot {
  double x = 0.0;
  /// How many roots of p (eigenvalues) this one stands for: 1 for a simple root, m for an m-fold root or for a
  /// cluster of m roots that cannot be separated at double precision (returned once, at the cluster's centre).
  int multiplicity = 1;
  /// Estimated absolute uncertainty of x under relative perturbations of eps in the coefficients:
  /// eps·Σ|c_k||x|^k / |p'(x)| for a simple root, (m!·eps·Σ|c_k||x|^k / |p^(m)(x)|)^(1/m) for multiplicity m.
  /// Exactly 0 for the root x = 0 that comes from zero trailing coefficients. Large means ill-conditioned.
  double error_estimate = 0.0;
};

/// All real roots of a polynomial, plus what happened to its degree.
struct RealRoots {
  /// Distinct real roots, ascending. Σ multiplicity <= degree; the rest of the `degree` roots are non-real.
  std::vector<RealRoot> roots;
  /// Degree actually solved: coeffs.size() - 1 - degree_drop (includes roots at 0 from zero trailing coefficients).
  int degree = 0;
  /// How many leading coefficients were zero or negligible (see `infinity_threshold`): the number of roots at
  /// infinity, relative to the length of the span passed in (one dropped degree is one real root at ±∞). For
  /// T1 = tan(θ1/2): the polynomial is the trigonometric equation f(θ1) = 0 multiplied by (1 + T1²)^k, whose
  /// T1^(2k) coefficient is f(π) — so degree_drop > 0 says θ1 = π is a solution, to be tried by back substitution.
  /// If you pass zero-padded coefficients on purpose, ignore it.
  int degree_drop = 0;
};

/// Real roots of c[0] + c[1] x + ... + c[n] x^n with details (multiplicity, error estimate, degree drop).
/// Errors (kInvalidArgument): empty span, more than kMaxPolynomialDegree + 1 coefficients, a NaN/Inf coefficient,
/// or all coefficients zero (every x would be a root). A nonzero constant has no roots and is not an error.
/// Zero trailing coefficients give the root 0 exactly. Allocates only the returned vector.
Result<RealRoots> find_real_roots(std::span<const double> coeffs, const PolynomialRootsOptions& options = {});

/// Real roots in fixed storage (find_real_roots_isolated): no allocation.
struct RealRootsFixed {
  std::array<RealRoot, kMaxPolynomialDegree> roots{};  ///< distinct real roots, ascending: roots[0 .. count)
  int count = 0;
  /// As RealRoots::degree_drop: leading coefficients dropped as roots at infinity (θ1 = π for T1 = tan(θ1/2)).
  int degree_drop = 0;
};

/// Real roots of c[0] + ... + c[n] x^n without eigenvalues: derivative-chain isolation. By Rolle, the real roots of
/// p^(j+1) split the real line into intervals on which p^(j) is monotone, so each has at most one root of p^(j),
/// bracketed by a sign change and found by safeguarded Newton (bisection, geometric on wide brackets); from the
/// linear p^(d-1) down to p. All roots lie within a Fujiwara bound (Gauss–Lucas: so do those of every derivative).
/// Why not find_real_roots: for the degree-16 IK polynomial of seed 003 the companion Schur form computes 16
/// complex eigenvalues to keep ~8 real ones, and was 3/4 of the solver's time (docs/ik_gen3_lite.md, measured).
/// Near-double roots: at a critical point x* of p^(j) (a root of p^(j+1)) where |p^(j)(x*)| is within the noise of
/// `options` (residual_tolerance and coefficient_noise, as for find_real_roots) and p^(j) does not change sign on
/// both sides, x* is returned as a root of multiplicity (that of x* in p^(j+1)) + 1 — so a double root that noise
/// pushed off the axis is kept, as find_real_roots keeps a near-real pair. If p^(j)(x*) has the opposite sign of
/// both neighbours, the two simple roots are returned instead. Every computed sign change is searched, beside such
/// a point too, so within a cluster the multiplicities may add up to more than its size (never less); the returned
/// roots are in ascending order, without the near-duplicates merging of find_real_roots beyond dedup_tolerance.
/// `infinity_threshold` (degree drop), `dedup_tolerance` and the error estimates mean what they mean for
/// find_real_roots; imag_tolerance, merge_tolerance and newton_iterations are not used (the bracketed Newton runs to
/// convergence). Same errors as find_real_roots (only the error path allocates).
Status find_real_roots_isolated(std::span<const double> coeffs, const PolynomialRootsOptions& options,
                                RealRootsFixed& out);

/// Real roots of c[0] + ... + c[n] x^n by Bernstein-basis subdivision (Descartes' rule of signs), no allocation.
/// The line is cut into |x| <= β and |x| >= β on either side of 0 (β = 1, or a power of two near it where p is clear
/// of its noise); each part is mapped to s ∈ [0, 1] — x = ±βs, or x = ±β/s with the reversed polynomial, so that
/// roots near ±∞ (θ1 → π for T1 = tan(θ1/2)) are roots near s = 0 — and converted to the Bernstein basis. On an
/// interval, v sign variations of the coefficients and dv of their differences (the control polygon of p'): v = 0
/// with the polygon clear of the noise, no root; dv = 0, monotone (one root if the ends differ in sign); dv = 1, one
/// extremum, located by safeguarded Halley on p', then two roots around it (Halley from its quadratic model), none,
/// or a zero point (below); otherwise the interval is split by de Casteljau. Why not find_real_roots_isolated: the
/// derivative chain brackets the ~87 real roots of the 15 derivatives of the IK polynomial to find its ~8
/// (docs/ik_gen3_lite.md, measured). Near-double roots: where p has one extremum and |p| has its minimum there within
/// p's noise (residual_tolerance and coefficient_noise, as for find_real_roots), that point is a root of multiplicity
/// 2 — so a double root that noise pushed off the axis is kept, as find_real_roots keeps a near-real pair; two close
/// real roots around a maximum of |p| are two simple roots. An interval unresolved at 2^-36 relative width, or whose
/// coefficients are all below rounding, is a cluster: its sign changes, and a critical point of multiplicity up to 4
/// (a root of p', p'' or p''') within noise. Within a cluster the multiplicities may add up to more or (for a cluster
/// of more than 4) less than its size. A zero point at infinity counts as a degree drop. The other options, the
/// ordering, the error estimates and the errors are as for find_real_roots_isolated.
Status find_real_roots_bernstein(std::span<const double> coeffs, const PolynomialRootsOptions& options,
                                 RealRootsFixed& out);

/// A closed interval [lo, hi] of the real line; lo may be −∞ and hi +∞.
struct RootRange {
  double lo = 0.0, hi = 0.0;
};

/// find_real_roots_bernstein searching only the union of `ranges` (at most kMaxRootRanges; they may overlap, and an
/// empty list searches nothing): each piece of the line is subdivided as by the full search, but an interval that
/// meets no range is dropped unexamined (and a piece that meets none is not converted). So every root that the full
/// search returns inside the ranges is returned, bit for bit the same (value, multiplicity, error estimate), and every
/// root returned is one the full search returns — the extras being roots of intervals that reach beyond a range, and
/// the exact root 0 of trailing zero coefficients. The degree drop is reported as by the full search. Why: a caller
/// that knows where the roots it can use must lie (the IK: |cos θ4| ≤ 1 in (7) confines θ1 to two arcs) saves the
/// isolation of the rest of the line (docs/ik_gen3_lite.md, measured).
inline constexpr int kMaxRootRanges = 4;
Status find_real_roots_bernstein_in(std::span<const double> coeffs, const PolynomialRootsOptions& options,
                                    std::span<const RootRange> ranges, RealRootsFixed& out);

/// Just the distinct real roots of c[0] + ... + c[n] x^n, ascending (each multiple root once); same errors as
/// find_real_roots. Use find_real_roots when you need to know about θ1 = π (degree_drop) or multiplicities.
Result<std::vector<double>> real_roots(std::span<const double> coeffs, const PolynomialRootsOptions& options = {});

}  // namespace cellmate
