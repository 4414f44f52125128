#include "cellmate/core/polynomial.hpp"

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include <emmintrin.h>  // SSE2 (the x86-64 baseline): de_casteljau_registers

namespace cellmate {

size_t derivative(std::span<const double> coeffs, std::span<double> out) noexcept {
  if (coeffs.size() < 2) return 0;
  const size_t n = coeffs.size() - 1;
  assert(out.size() >= n);
  for (size_t k = 1; k <= n; ++k) out[k - 1] = static_cast<double>(k) * coeffs[k];
  return n;
}

namespace {

constexpr int kN = kMaxPolynomialDegree;
constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kInf = std::numeric_limits<double>::infinity();

// kFalling.v[k][j] = k! / (k-j)!, the factor c_k picks up in the j-th derivative (exact in double for k <= 16).
struct FallingFactorials {
  double v[kN + 1][kN + 1] = {};
};
constexpr FallingFactorials make_falling_factorials() {
  FallingFactorials f;
  for (int k = 0; k <= kN; ++k) {
    double p = 1.0;
    for (int j = 0; j <= k; ++j) {
      f.v[k][j] = p;
      p *= k - j;
    }
  }
  return f;
}
constexpr FallingFactorials kFalling = make_falling_factorials();

// A polynomial in fixed storage, c[0..degree].
struct Poly {
  std::array<double, kN + 1> c{};
  int degree = 0;
};

// q = p^(j) at x, q'(x), and Σ |coefficient of q| |x|^i (the scale of q's rounding error and sensitivity).
struct DerivativeAt {
  double value;
  double next;
  double magnitude;
  double unit_magnitude;  // Σ (falling factorial k..j) |x|^(k-j): the same with every |coefficient| = 1
};
DerivativeAt derivative_at(const Poly& p, int j, double x) {
  double v = 0.0, d = 0.0, s = 0.0, u = 0.0;
  const double ax = std::abs(x);
  for (int k = p.degree; k >= j; --k) {
    const double ck = p.c[static_cast<size_t>(k)] * kFalling.v[k][j];
    d = d * x + v;
    v = v * x + ck;
    s = s * ax + std::abs(ck);
    u = u * ax + kFalling.v[k][j];
  }
  return {v, d, s, u};
}

// kBinomial.v[n][k] = C(n, k) = (n! / (n-k)!) / k! for k <= n <= kN, exact (integers below 2^53). A table: the
// running product binom · (n − k + 1) / k that leading_negligible computed gives the same values but was a chain of
// 16 dependent divisions per call (measured: ~1% of the IK solve).
struct BinomialTable {
  double v[kN + 1][kN + 1] = {};
};
constexpr BinomialTable make_binomial_table() {
  BinomialTable t;
  for (int n = 0; n <= kN; ++n)
    for (int k = 0; k <= n; ++k) t.v[n][k] = kFalling.v[n][k] / kFalling.v[k][k];
  return t;
}
constexpr BinomialTable kBinomial = make_binomial_table();

// True when the leading coefficient c[deg] is zero or stands for a root beyond `threshold`: the largest root of a
// degree-d polynomial satisfies max|root| >= (|c[d-k]/c[d]| / C(d,k))^(1/k) for every k (|e_k| <= C(d,k) R^k).
// Written without pow: |c[d-k]| > |c[d]| C(d,k) threshold^k. An overflowing threshold^k means "never".
bool leading_negligible(const Poly& p, int deg, double threshold) {
  const double lead = std::abs(p.c[static_cast<size_t>(deg)]);
  if (lead == 0.0) return true;
  double tk = 1.0;
  for (int k = 1; k <= deg; ++k) {
    tk *= threshold;
    if (std::abs(p.c[static_cast<size_t>(deg - k)]) > lead * kBinomial.v[deg][k] * tk) return true;
  }
  return false;
}

using CompanionMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kN, kN>;

// Parlett–Reinsch balancing (as LAPACK dgebal, radix 2 so it is exact): a diagonal similarity that equalizes row
// and column norms. Companion matrices of polynomials with a wide coefficient range are badly scaled, and QR's
// error is relative to ||A||, so without this small roots lose all their digits next to large ones.
void balance(CompanionMatrix& a) {
  const Eigen::Index n = a.rows();
  constexpr double kRadix = 2.0, kRadix2 = 4.0;
  bool done = false;
  for (int sweep = 0; sweep < 64 && !done; ++sweep) {
    done = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      double c = 0.0, r = 0.0;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (j == i) continue;
        c += std::abs(a(j, i));
        r += std::abs(a(i, j));
      }
      if (c == 0.0 || r == 0.0) continue;
      const double s = c + r;
      double f = 1.0;
      while (c < r / kRadix) {
        f *= kRadix;
        c *= kRadix2;
      }
      while (c > r * kRadix) {
        f /= kRadix;
        c /= kRadix2;
      }
      if ((c + r) / f < 0.95 * s) {
        done = false;
        a.row(i) /= f;
        a.col(i) *= f;
      }
    }
  }
}

// One eigenvalue, or a conjugate pair (count 2, im > 0) — a pair is examined as a unit.
struct Atom {
  double re = 0.0;
  double im = 0.0;
  int count = 1;
  double residual = 0.0;  // backward error of the eigenvalue: |q(λ)| / Σ|c_k||λ|^k
};

struct Found {
  double x = 0.0;
  int multiplicity = 1;
  bool exact_zero = false;
};

// The filtering / grouping / polishing stage, on q = the input without zero trailing coefficients (so a root at 0
// cannot make q' vanish at nearby roots). Candidates are real eigenvalues and near-real pairs, sorted by real part.
class RootPolisher {
 public:
  RootPolisher(const Poly& q, const PolynomialRootsOptions& options) : q_(q), options_(options) {
    double cmax = 0.0;
    for (int k = 0; k <= q.degree; ++k) cmax = std::max(cmax, std::abs(q.c[static_cast<size_t>(k)]));
    absolute_noise_ = options.coefficient_noise * cmax;
  }

  // Real eigenvalues are always candidates. A conjugate pair is one if it is near the axis, or if p is numerically
  // zero at its real part (a high-multiplicity root scatters its eigenvalues on a circle far off the axis).
  void add_atom(Atom atom) {
    const bool candidate = atom.count == 1 || atom.im <= options_.imag_tolerance * std::hypot(atom.re, atom.im) ||
                           numerically_zero(atom.re);
    if (candidate) {
      atom.residual = residual_at(atom);
      candidates_[static_cast<size_t>(num_candidates_++)] = atom;
    } else {
      others_[static_cast<size_t>(num_others_++)] = atom;
    }
  }

  void run() {
    std::sort(candidates_.begin(), candidates_.begin() + num_candidates_,
              [](const Atom& a, const Atom& b) { return a.re < b.re; });
    // Neighbours whose midpoint is already a numerical root of p may be one multiple root that rounding split up:
    // they are examined together first (and separately if they turn out not to be one root).
    int begin = 0;
    for (int i = 1; i <= num_candidates_; ++i) {
      if (i < num_candidates_ &&
          indistinguishable(candidates_[static_cast<size_t>(i - 1)], candidates_[static_cast<size_t>(i)])) {
        continue;
      }
      process_group(begin, i);
      begin = i;
    }
  }

  std::array<Found, kN + 1>& found() { return found_; }
  int num_found() const { return num_found_; }

 private:
  // Bound on the rounding error of evaluating q at a point (Horner: 2d eps Σ|c_k||x|^k), times residual_tolerance:
  // below it, q(x) is indistinguishable from 0. Used to accept multiple roots, where missing one is the worse error.
  // Plus, with PolynomialRootsOptions::coefficient_noise, the effect of an absolute error of that size (relative
  // to max|c|) in every coefficient.
  double noise(const DerivativeAt& e) const {
    return options_.residual_tolerance * 2.0 * q_.degree * kEps * e.magnitude + absolute_noise_ * e.unit_magnitude;
  }
  bool numerically_zero(double x) const {
    const DerivativeAt e = derivative_at(q_, 0, x);
    return std::abs(e.value) <= noise(e);
  }
  // |q(λ)| / Σ|c_k||λ|^k at an eigenvalue (complex Horner for a pair).
  double residual_at(const Atom& a) const {
    double vr = 0.0, vi = 0.0, s = 0.0;
    const double mod = std::hypot(a.re, a.im);
    for (int k = q_.degree; k >= 0; --k) {
      const double t = vr * a.re - vi * a.im + q_.c[static_cast<size_t>(k)];
      vi = vr * a.im + vi * a.re;
      vr = t;
      s = s * mod + std::abs(q_.c[static_cast<size_t>(k)]);
    }
    return std::hypot(vr, vi) / s;
  }
  // The stricter test for merging two neighbouring candidates: |q| at the midpoint of their real parts, relative to
  // Σ|c_k||x|^k, is no larger than merge_tolerance eps, nor than at the two eigenvalues themselves. The midpoint is
  // then as good a root as either eigenvalue: they are no farther apart than a 1-ulp change of the coefficients or
  // the eigensolver's own backward error could move them, i.e. one root that rounding split up. (An m-fold root
  // comes out as a ring of m eigenvalues with about equal |q|; every midpoint of their real parts is inside it.)
  bool indistinguishable(const Atom& a, const Atom& b) const {
    if (a.re == b.re) return true;
    const DerivativeAt e = derivative_at(q_, 0, 0.5 * (a.re + b.re));
    return std::abs(e.value) <= std::max({options_.merge_tolerance * kEps, a.residual, b.residual}) * e.magnitude;
  }

  // Is x an m-fold root of q up to rounding? With the Taylor coefficients a_j = q^(j)(x)/j!, the m roots of
  // a_0 + a_1 t + ... + a_m t^m must all lie within rho = (noise/|a_m|)^(1/m) (the radius over which rounding
  // noise in q can move an m-fold root); a necessary condition, tested here, is |a_j| <= C(m,j) |a_m| rho^(m-j).
  // j = 0 is "q(x) is numerically zero"; j >= 1 rejects e.g. a simple root with a complex pair right above it.
  bool is_multiple_root(double x, int m) const {
    const DerivativeAt e0 = derivative_at(q_, 0, x);
    const double am = std::abs(derivative_at(q_, m, x).value) / kFalling.v[m][m];
    if (!(am > 0.0)) return false;
    const double rho_m = noise(e0) / am;                                                        // rho^m
    const double rho = std::max(std::pow(rho_m, 1.0 / m), std::numeric_limits<double>::min());  // 0 only if noise is
    double bound = rho_m, binom = 1.0;  // C(m,j) |a_m| rho^(m-j), from j = 0 up
    for (int j = 0; j < m; ++j) {
      const double aj = std::abs(j == 0 ? e0.value : derivative_at(q_, j, x).value) / kFalling.v[j][j];
      if (aj > binom * am * bound) return false;
      bound /= rho;
      binom = binom * (m - j) / (j + 1);
    }
    return true;
  }

  // Distance from x to the nearest eigenvalue outside candidates [begin, end): Newton may not go half of it, so a
  // polished root cannot wander onto another root (and leave its own unreported).
  double separation(double x, int begin, int end) const {
    double d2 = kInf;
    auto visit = [&](const Atom& a) { d2 = std::min(d2, (a.re - x) * (a.re - x) + a.im * a.im); };
    for (int i = 0; i < num_candidates_; ++i) {
      if (i < begin || i >= end) visit(candidates_[static_cast<size_t>(i)]);
    }
    for (int i = 0; i < num_others_; ++i) visit(others_[static_cast<size_t>(i)]);
    return std::sqrt(d2);
  }

  // Guarded Newton on q^(j) from x0: a step is kept only if it decreases |q^(j)| and stays within `radius` of x0.
  double polish(int j, double x0, double radius) const {
    double x = x0;
    DerivativeAt e = derivative_at(q_, j, x);
    for (int it = 0; it < options_.newton_iterations; ++it) {
      if (e.value == 0.0 || e.next == 0.0) break;  // converged, or a flat spot where Newton says nothing
      const double xn = x - e.value / e.next;
      if (!std::isfinite(xn) || std::abs(xn - x0) > radius) break;
      const DerivativeAt en = derivative_at(q_, j, xn);
      if (!(std::abs(en.value) < std::abs(e.value))) break;
      const double step = std::abs(xn - x);
      x = xn;
      e = en;
      if (step <= kEps * std::abs(x)) break;
    }
    return x;
  }

  void accept(double x, int multiplicity) { found_[static_cast<size_t>(num_found_++)] = Found{x, multiplicity, false}; }

  // A group of m > 1 eigenvalues that p cannot tell apart: one m-fold root at the root of p^(m-1) next to their
  // centroid. The centroid of a cluster is well conditioned even when its members are not (their ~eps^(1/m)
  // perturbations cancel), and p^(m-1) has a simple root there, so Newton converges quadratically.
  void process_group(int begin, int end) {
    if (end - begin == 1) return process_atom(begin);
    int m = 0;
    double sum = 0.0;
    for (int i = begin; i < end; ++i) {
      m += candidates_[static_cast<size_t>(i)].count;
      sum += candidates_[static_cast<size_t>(i)].count * candidates_[static_cast<size_t>(i)].re;
    }
    const double centroid = sum / m;
    const double x = polish(m - 1, centroid, 0.5 * separation(centroid, begin, end));
    if (is_multiple_root(x, m)) return accept(x, m);
    for (int i = begin; i < end; ++i) process_atom(i);  // not one root after all: judge each member on its own
  }

  void process_atom(int i) {
    const Atom& a = candidates_[static_cast<size_t>(i)];
    const double radius = 0.5 * separation(a.re, i, i + 1);
    if (a.count == 1) return accept(polish(0, a.re, radius), 1);  // a real eigenvalue is a root of a nearby p
    // A near-real conjugate pair: p has a local extremum x* between the two roots (root of p'). A double root if
    // the Taylor test says so; two close real roots (that rounding pushed off the axis) if the local quadratic
    // a0 + a1 t + a2 t^2 has two real roots within the trust radius; otherwise genuinely complex.
    const double xs = polish(1, a.re, radius);
    if (is_multiple_root(xs, 2)) return accept(xs, 2);
    const double a0 = derivative_at(q_, 0, xs).value, a1 = derivative_at(q_, 1, xs).value;
    const double a2 = 0.5 * derivative_at(q_, 2, xs).value;
    const double disc = a1 * a1 - 4.0 * a0 * a2;
    if (a2 == 0.0 || !(disc > 0.0)) return;
    const double s = -0.5 * (a1 + std::copysign(std::sqrt(disc), a1));  // stable quadratic formula
    const double t1 = s / a2, t2 = a0 / s;
    if (!(std::abs(t1) < radius && std::abs(t2) < radius)) return;
    const double half = 0.5 * std::abs(t1 - t2);
    const double x1 = polish(0, xs + t1, half), x2 = polish(0, xs + t2, half);
    // Both must polish into roots: if one of t1, t2 is just a real root next to a complex pair, the other is not.
    if (!numerically_zero(x1) || !numerically_zero(x2)) return;
    accept(x1, 1);
    accept(x2, 1);
  }

  const Poly& q_;
  const PolynomialRootsOptions& options_;
  double absolute_noise_ = 0.0;
  std::array<Atom, kN> candidates_{};
  std::array<Atom, kN> others_{};
  int num_candidates_ = 0;
  int num_others_ = 0;
  std::array<Found, kN + 1> found_{};  // + 1 for the root at 0
  int num_found_ = 0;
};

Error invalid(std::string message) { return make_error(ErrorCode::kInvalidArgument, std::move(message)); }

Status validate(std::span<const double> coeffs, const PolynomialRootsOptions& o) {
  if (coeffs.empty()) return invalid("polynomial has no coefficients");
  if (coeffs.size() > static_cast<size_t>(kN + 1)) {
    return invalid("polynomial has " + std::to_string(coeffs.size()) + " coefficients (degree " +
                   std::to_string(coeffs.size() - 1) + "); at most " + std::to_string(kN + 1) + " (degree " +
                   std::to_string(kN) + ")");
  }
  bool all_zero = true;
  for (size_t k = 0; k < coeffs.size(); ++k) {
    if (!std::isfinite(coeffs[k])) return invalid("polynomial coefficient c[" + std::to_string(k) + "] is not finite");
    all_zero = all_zero && coeffs[k] == 0.0;
  }
  if (all_zero) return invalid("polynomial is identically zero (every x is a root)");
  // Written as !(x >= 0) so that NaN options are rejected too.
  if (!(o.infinity_threshold > 0.0)) return invalid("infinity_threshold must be > 0");
  if (!(o.imag_tolerance >= 0.0)) return invalid("imag_tolerance must be >= 0");
  if (!(o.residual_tolerance >= 0.0)) return invalid("residual_tolerance must be >= 0");
  if (!(o.merge_tolerance >= 0.0)) return invalid("merge_tolerance must be >= 0");
  if (!(o.dedup_tolerance >= 0.0)) return invalid("dedup_tolerance must be >= 0");
  if (o.newton_iterations < 0) return invalid("newton_iterations must be >= 0");
  if (!(o.coefficient_noise >= 0.0)) return invalid("coefficient_noise must be >= 0");
  return {};
}

}  // namespace

namespace {
// Scaled by a power of two so max|c| is in [0.5, 1): exact, and keeps |x|^16 · c from overflowing for huge roots.
Poly scaled_to_unit(std::span<const double> coeffs) noexcept {
  double cmax = 0.0;
  for (double c : coeffs) cmax = std::max(cmax, std::abs(c));
  int exponent = 0;
  std::frexp(cmax, &exponent);
  Poly p;
  p.degree = static_cast<int>(coeffs.size()) - 1;
  // One power of two to multiply by (exact, and rounded as ldexp rounds where the result is subnormal), instead of
  // an ldexp per coefficient (measured: 1% of the IK solve); ldexp itself where 2^-exponent is not a normal double.
  if (exponent > -1000 && exponent < 1000) {
    const double scale = std::ldexp(1.0, -exponent);
    for (int k = 0; k <= p.degree; ++k) p.c[static_cast<size_t>(k)] = coeffs[static_cast<size_t>(k)] * scale;
  } else {
    for (int k = 0; k <= p.degree; ++k)
      p.c[static_cast<size_t>(k)] = std::ldexp(coeffs[static_cast<size_t>(k)], -exponent);
  }
  return p;
}

// The start all three finders share: coefficients scaled to unit size, the effective degree (leading coefficients
// that stand for roots beyond the threshold dropped: roots at infinity) and the exact zero roots (trailing zero
// coefficients: x^zeros divides p).
struct Trimmed {
  Poly p;
  int deg = 0;
  int zeros = 0;
};
Trimmed trimmed(std::span<const double> coeffs, double infinity_threshold) {
  Trimmed t;
  t.p = scaled_to_unit(coeffs);
  t.deg = static_cast<int>(coeffs.size()) - 1;
  while (t.deg > 0 && leading_negligible(t.p, t.deg, infinity_threshold)) --t.deg;  // ends on a nonzero c[deg]
  while (t.p.c[static_cast<size_t>(t.zeros)] == 0.0) ++t.zeros;
  return t;
}
}  // namespace

Result<RealRoots> find_real_roots(std::span<const double> coeffs, const PolynomialRootsOptions& options) {
  if (Status s = validate(coeffs, options); !s) return s.error();

  const int n = static_cast<int>(coeffs.size()) - 1;
  const auto [p, deg, zeros] = trimmed(coeffs, options.infinity_threshold);

  RealRoots out;
  out.degree = deg;
  out.degree_drop = n - deg;
  const int core = deg - zeros;  // degree of the part whose roots are computed numerically

  // q: p / x^zeros, keeping negligible (but nonzero) leading coefficients — polishing uses the true polynomial.
  Poly q;
  int top = n;
  while (p.c[static_cast<size_t>(top)] == 0.0) --top;
  q.degree = top - zeros;
  for (int k = 0; k <= q.degree; ++k) q.c[static_cast<size_t>(k)] = p.c[static_cast<size_t>(k + zeros)];

  RootPolisher polisher(q, options);
  if (core == 1) {
    polisher.add_atom(Atom{-q.c[0] / q.c[1], 0.0, 1});
  } else if (core >= 2) {
    // Companion matrix of the monic core polynomial, upper Hessenberg: first row -a[d-1..0], ones below the
    // diagonal. It is Hessenberg already, so the Schur form is computed directly (EigenSolver would first run a
    // pointless Householder reduction to Hessenberg form).
    CompanionMatrix a = CompanionMatrix::Zero(core, core);
    const double lead = q.c[static_cast<size_t>(core)];
    for (int j = 0; j < core; ++j) a(0, j) = -q.c[static_cast<size_t>(core - 1 - j)] / lead;
    for (int i = 1; i < core; ++i) a(i, i - 1) = 1.0;
    balance(a);
    int scale_exp = 0;
    std::frexp(a.cwiseAbs().maxCoeff(), &scale_exp);
    a *= std::ldexp(1.0, -scale_exp);  // as RealSchur::compute does, against overflow in the QR sweeps

    Eigen::RealSchur<CompanionMatrix> schur(core);
    schur.computeFromHessenberg(a, a, /*computeU=*/false);
    if (schur.info() != Eigen::Success) {
      return make_error(ErrorCode::kInternal,
                        "polynomial roots: QR iteration on the companion matrix did not converge");
    }
    const CompanionMatrix& t = schur.matrixT();
    const double unscale = std::ldexp(1.0, scale_exp);
    for (int i = 0; i < core;) {
      if (i == core - 1 || t(i + 1, i) == 0.0) {  // 1x1 block: a real eigenvalue
        polisher.add_atom(Atom{t(i, i) * unscale, 0.0, 1});
        i += 1;
        continue;
      }
      // 2x2 block [a b; c d]: eigenvalues (a+d)/2 ± sqrt(((a-d)/2)^2 + bc), as EigenSolver, scaled against overflow.
      const double hp = 0.5 * (t(i, i) - t(i + 1, i + 1));
      const double mx = std::max({std::abs(hp), std::abs(t(i + 1, i)), std::abs(t(i, i + 1))});
      const double disc = (hp / mx) * (hp / mx) + (t(i + 1, i) / mx) * (t(i, i + 1) / mx);
      const double z = mx * std::sqrt(std::abs(disc));
      const double re = t(i + 1, i + 1) + hp;
      if (disc >= 0.0) {  // RealSchur splits such blocks itself; handled for safety
        polisher.add_atom(Atom{(re - z) * unscale, 0.0, 1});
        polisher.add_atom(Atom{(re + z) * unscale, 0.0, 1});
      } else {
        polisher.add_atom(Atom{re * unscale, z * unscale, 2});
      }
      i += 2;
    }
  }
  polisher.run();

  // Collect, add the exact root at 0, sort, merge duplicates.
  std::array<Found, kN + 1>& found = polisher.found();
  int count = polisher.num_found();
  for (int i = 0; i < count; ++i) {
    if (!std::isfinite(found[static_cast<size_t>(i)].x)) {
      return make_error(ErrorCode::kInternal, "polynomial roots: a root came out non-finite");
    }
  }
  if (zeros > 0) found[static_cast<size_t>(count++)] = Found{0.0, zeros, true};
  std::sort(found.begin(), found.begin() + count, [](const Found& a, const Found& b) { return a.x < b.x; });
  int kept = 0;
  for (int i = 0; i < count; ++i) {
    const Found& f = found[static_cast<size_t>(i)];
    if (kept > 0) {
      Found& last = found[static_cast<size_t>(kept - 1)];
      if (std::abs(f.x - last.x) <= options.dedup_tolerance * std::max(std::abs(f.x), std::abs(last.x))) {
        // Keep the better of the two (the exact zero, else the smaller residual).
        const bool take_new = f.exact_zero || (!last.exact_zero && std::abs(derivative_at(q, 0, f.x).value) <
                                                                       std::abs(derivative_at(q, 0, last.x).value));
        if (take_new) {
          last.x = f.x;
          last.exact_zero = f.exact_zero;
        }
        last.multiplicity += f.multiplicity;
        continue;
      }
    }
    found[static_cast<size_t>(kept++)] = f;
  }

  out.roots.reserve(static_cast<size_t>(kept));
  for (int i = 0; i < kept; ++i) {
    const Found& f = found[static_cast<size_t>(i)];
    RealRoot r{f.x, f.multiplicity, 0.0};
    if (!f.exact_zero) {
      // Sensitivity of an m-fold root to coefficient perturbations of relative size eps.
      const int m = std::min(f.multiplicity, q.degree);
      const double mag = derivative_at(q, 0, f.x).magnitude;
      const double dm = std::abs(derivative_at(q, m, f.x).value);
      if (dm == 0.0) {
        r.error_estimate = kInf;
      } else {
        const double ratio = kFalling.v[m][m] * kEps * mag / dm;  // m! eps Σ|c_k||x|^k / |p^(m)(x)|
        r.error_estimate = m == 1 ? ratio : std::pow(ratio, 1.0 / m);
      }
    }
    out.roots.push_back(r);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------------------------
// Derivative-chain isolation (find_real_roots_isolated).
namespace {

// All derivatives of the (scaled) polynomial: D[j][k] = coefficient of x^k in p^(j), degree d - j.
struct DerivativeTable {
  double c[kN + 1][kN + 1];
  int degree;
};

// p^(j)(x) and p^(j+1)(x) in one Horner pass.
inline void eval2(const double* c, int deg, double x, double& v, double& dv) {
  v = c[deg];
  dv = 0.0;
  for (int k = deg - 1; k >= 0; --k) {
    dv = dv * x + v;
    v = v * x + c[k];
  }
}

// p^(j), p^(j+1) and p^(j+2) at x in one Horner pass (three independent chains: about the cost of one).
// The same and Σ|c_k||x|^k (the scale of the rounding error of v).
// N > 0: deg == N as a compile-time constant (unrolled loop, the same operations).
template <int N = 0>
inline void eval3(const double* c, int deg_, double x, double& v, double& dv, double& ddv, double& mag) {
  const int deg = N > 0 ? N : deg_;
  const double ax = std::abs(x);
  v = c[deg];
  dv = 0.0;
  ddv = 0.0;
  mag = std::abs(v);
  for (int k = deg - 1; k >= 0; --k) {
    ddv = ddv * x + dv;
    dv = dv * x + v;
    v = v * x + c[k];
    mag = mag * ax + std::abs(c[k]);
  }
  ddv *= 2.0;
}

inline void eval3(const double* c, int deg, double x, double& v, double& dv, double& ddv) {
  v = c[deg];
  dv = 0.0;
  ddv = 0.0;
  for (int k = deg - 1; k >= 0; --k) {
    ddv = ddv * x + dv;
    dv = dv * x + v;
    v = v * x + c[k];
  }
  ddv *= 2.0;
}

// Splits a bracket: geometrically when it spans more than a factor 8 on one side of 0 (a root bound of 1e12 next to
// roots ~1 would take 40 plain bisections), at 0 when it straddles 0 widely, else in the middle.
inline double split(double a, double b) {
  if (a > 0.0 && b > 8.0 * a) return std::sqrt(a * b);
  if (b < 0.0 && a < 8.0 * b) return -std::sqrt(a * b);
  if (a < 0.0 && b > 0.0 && (b > -8.0 * a || a < -8.0 * b)) return 0.0;
  if (a == 0.0 && b > 1e-300) return std::sqrt(b * std::max(b * 0x1p-64, 1e-300));
  if (b == 0.0 && a < -1e-300) return -std::sqrt(-a * std::max(-a * 0x1p-64, 1e-300));
  return 0.5 * (a + b);
}

// The root of c (degree deg) in (a, b), where it is monotone and c(a) = fa, c(b) have opposite signs, from x0:
// Halley, with a bisection step whenever the step would leave the bracket or not halve (rtsafe, Numerical Recipes
// §9.4, with Halley for Newton). `full`: to rounding level (else to ~1e-18 relative, for a split point). Tried and
// dropped: iterating a level's brackets together with their Horner loops interleaved (no faster, measured).
template <int N = 0>
double bracketed_root(const double* c, int deg_, double a, double b, double fa, double x0, bool full) {
  const int deg = N > 0 ? N : deg_;
  double xl = a, xh = b;  // c(xl) < 0 < c(xh)
  if (fa > 0.0) std::swap(xl, xh);
  const double lo = std::min(a, b), hi = std::max(a, b);
  double x = std::clamp(x0, lo + 1e-3 * (hi - lo), hi - 1e-3 * (hi - lo));
  double dxold = hi - lo, dx = dxold;
  double f, df, ddf, mag;
  eval3<N>(c, deg, x, f, df, ddf, mag);
  (f < 0.0 ? xl : xh) = x;
  // Done when |c(x)| is below Horner's rounding of it (x is then a root of c with coefficients perturbed by deg·eps):
  // further steps only follow rounding noise, and for the ill-conditioned close pairs of the IK polynomial they ran
  // the bisection fallback down to a 2-ulp bracket (measured: ~8 evaluations per root instead of ~4).
  const double backward = deg * kEps;
  for (int it = 0; it < 200 && f != 0.0 && !(full && std::abs(f) <= backward * mag); ++it) {
    // Halley's step (cubic convergence; f'' comes almost free from the same Horner pass), Newton's if the Halley
    // denominator is not safely positive, bisection if the step leaves the bracket or does not halve.
    const double den = 2.0 * df * df - f * ddf;
    const double step = den > df * df ? 2.0 * f * df / den : f / df;
    const double xn = x - step;
    const bool inside = (xn - xl) * (xn - xh) < 0.0;
    if (!inside || !(std::abs(step) * 2.0 < std::abs(dxold))) {
      dxold = dx;
      const double m = split(std::min(xl, xh), std::max(xl, xh));
      dx = x - m;
      x = m;
    } else {
      dxold = dx;
      dx = step;
      x = xn;
      // Cubic convergence: after a Halley step of relative size ≤ 1e-6 the error is ~K·1e-18, plenty for a split
      // point of the next level; the roots of p itself (`full`) are iterated to rounding level.
      if (!full && std::abs(dx) <= 1e-6 * std::abs(x) && den > df * df) break;
    }
    if (std::abs(dx) <= 2.0 * kEps * std::abs(x) || std::abs(xh - xl) <= 2.0 * kEps * std::abs(x)) break;
    eval3<N>(c, deg, x, f, df, ddf, mag);
    (f < 0.0 ? xl : xh) = x;
  }
  return x;
}

// The state of one bracketed_root<N>(…, full = true) iteration, stepped from outside (bracketed_roots_lockstep): the
// same steps, so the same root to the last bit.
struct HalleyState {
  double xl, xh, x, dxold, dx, f, df, ddf, mag;
  int it;
  bool active;
};
inline void halley_init(HalleyState& h, double a, double b, double fa, double x0) {
  h.xl = a, h.xh = b;
  if (fa > 0.0) std::swap(h.xl, h.xh);
  const double lo = std::min(a, b), hi = std::max(a, b);
  h.x = std::clamp(x0, lo + 1e-3 * (hi - lo), hi - 1e-3 * (hi - lo));
  h.dxold = hi - lo, h.dx = h.dxold;
  h.it = 0;
}
// After an evaluation at h.x: the bracket update and bracketed_root's loop condition (full).
inline void halley_after_eval(HalleyState& h, double backward) {
  (h.f < 0.0 ? h.xl : h.xh) = h.x;
  h.active = h.it < 200 && h.f != 0.0 && !(std::abs(h.f) <= backward * h.mag);
}
// One step of bracketed_root's loop: false when it ends there (h.x is the root), true when h.x is to be evaluated.
inline bool halley_step(HalleyState& h) {
  const double den = 2.0 * h.df * h.df - h.f * h.ddf;
  const double step = den > h.df * h.df ? 2.0 * h.f * h.df / den : h.f / h.df;
  const double xn = h.x - step;
  const bool inside = (xn - h.xl) * (xn - h.xh) < 0.0;
  if (!inside || !(std::abs(step) * 2.0 < std::abs(h.dxold))) {
    h.dxold = h.dx;
    const double m = split(std::min(h.xl, h.xh), std::max(h.xl, h.xh));
    h.dx = h.x - m;
    h.x = m;
  } else {
    h.dxold = h.dx;
    h.dx = step;
    h.x = xn;
  }
  return !(std::abs(h.dx) <= 2.0 * kEps * std::abs(h.x) || std::abs(h.xh - h.xl) <= 2.0 * kEps * std::abs(h.x));
}
// A root of c (degree deg) in (a, b) to be found as bracketed_root<N>(c, deg, a, b, fa, x0, true) would find it; the
// Bernstein isolator collects them over its four pieces and iterates them all at once (bracketed_roots_lockstep).
struct RootTask {
  const double* c;
  double a, b, fa, x0;
  int piece;
};

// eval3<N> at the points of up to four states (lane i: coefficients c[i], point h[i]->x), two SSE2 vectors of two
// lanes, their loops interleaved: four independent chains of dependent multiply-adds instead of one or two. Each
// lane's operations are eval3's (multiply, then add, in the same order; |c| by clearing the sign bit), so the values
// are bit-identical.
template <int N = 0>
inline void eval3_lanes(const double* const* c, int deg_, HalleyState* const* h) {
  const int deg = N > 0 ? N : deg_;
  const __m128d sign = _mm_set1_pd(-0.0);
  const __m128d x0 = _mm_set_pd(h[1]->x, h[0]->x), x1 = _mm_set_pd(h[3]->x, h[2]->x);
  const __m128d ax0 = _mm_andnot_pd(sign, x0), ax1 = _mm_andnot_pd(sign, x1);
  __m128d v0 = _mm_set_pd(c[1][deg], c[0][deg]), v1 = _mm_set_pd(c[3][deg], c[2][deg]);
  __m128d d0 = _mm_setzero_pd(), d1 = _mm_setzero_pd(), dd0 = _mm_setzero_pd(), dd1 = _mm_setzero_pd();
  __m128d m0 = _mm_andnot_pd(sign, v0), m1 = _mm_andnot_pd(sign, v1);
  for (int k = deg - 1; k >= 0; --k) {
    const __m128d k0 = _mm_set_pd(c[1][k], c[0][k]), k1 = _mm_set_pd(c[3][k], c[2][k]);
    dd0 = _mm_add_pd(_mm_mul_pd(dd0, x0), d0);
    dd1 = _mm_add_pd(_mm_mul_pd(dd1, x1), d1);
    d0 = _mm_add_pd(_mm_mul_pd(d0, x0), v0);
    d1 = _mm_add_pd(_mm_mul_pd(d1, x1), v1);
    v0 = _mm_add_pd(_mm_mul_pd(v0, x0), k0);
    v1 = _mm_add_pd(_mm_mul_pd(v1, x1), k1);
    m0 = _mm_add_pd(_mm_mul_pd(m0, ax0), _mm_andnot_pd(sign, k0));
    m1 = _mm_add_pd(_mm_mul_pd(m1, ax1), _mm_andnot_pd(sign, k1));
  }
  const __m128d two = _mm_set1_pd(2.0);
  dd0 = _mm_mul_pd(dd0, two), dd1 = _mm_mul_pd(dd1, two);
  alignas(16) double f[4], df[4], ddf[4], mag[4];
  _mm_store_pd(f, v0), _mm_store_pd(f + 2, v1);
  _mm_store_pd(df, d0), _mm_store_pd(df + 2, d1);
  _mm_store_pd(ddf, dd0), _mm_store_pd(ddf + 2, dd1);
  _mm_store_pd(mag, m0), _mm_store_pd(mag + 2, m1);
  for (int i = 0; i < 4; ++i) h[i]->f = f[i], h[i]->df = df[i], h[i]->ddf = ddf[i], h[i]->mag = mag[i];
}

// Horner values c_i(x_i) (v = 0, then v ← v x + c[k] from k = deg down, as BernsteinIsolator::value) of n points,
// lane i on its own coefficients c[i], two SSE2 vectors at a time: bit-identical to the scalar loop.
template <int N = 0>
inline void values_lanes(const double* const* c, int deg_, const double* x, int n, double* out) {
  const int deg = N > 0 ? N : deg_;
  for (int j = 0; j < n; j += 4) {
    int l[4];
    for (int i = 0; i < 4; ++i) l[i] = j + i < n ? j + i : j;
    const __m128d x0 = _mm_set_pd(x[l[1]], x[l[0]]), x1 = _mm_set_pd(x[l[3]], x[l[2]]);
    __m128d v0 = _mm_setzero_pd(), v1 = _mm_setzero_pd();
    for (int k = deg; k >= 0; --k) {
      v0 = _mm_add_pd(_mm_mul_pd(v0, x0), _mm_set_pd(c[l[1]][k], c[l[0]][k]));
      v1 = _mm_add_pd(_mm_mul_pd(v1, x1), _mm_set_pd(c[l[3]][k], c[l[2]][k]));
    }
    alignas(16) double r[4];
    _mm_store_pd(r, v0), _mm_store_pd(r + 2, v1);
    for (int i = 0; i < 4 && j + i < n; ++i) out[j + i] = r[i];
  }
}

// The roots of the n tasks (out[i] for tasks[i]), each exactly bracketed_root<N>(c, deg, a, b, fa, x0, true): the
// same steps (halley_step), but every round's evaluations four at a time (eval3_lanes).
template <int N = 0>
void bracketed_roots_lockstep(const RootTask* tasks, int n, int deg_, double* out) {
  const int deg = N > 0 ? N : deg_;
  const double backward = deg * kEps;
  constexpr int kMax = 4 * kN + 16;
  std::array<HalleyState, kMax> h;
  std::array<int, kMax + 4> todo;
  int num = 0;
  for (int i = 0; i < n; ++i) {
    const RootTask& t = tasks[i];
    halley_init(h[static_cast<size_t>(i)], t.a, t.b, t.fa, t.x0);
    todo[static_cast<size_t>(num++)] = i;
  }
  bool first = true;
  while (num > 0) {
    for (int j = 0; j < num; j += 4) {  // the last group padded with its first lane (evaluated twice, same values)
      const double* cs[4];
      HalleyState* hs[4];
      for (int l = 0; l < 4; ++l) {
        const int i = todo[static_cast<size_t>(j + l < num ? j + l : j)];
        cs[l] = tasks[i].c;
        hs[l] = &h[static_cast<size_t>(i)];
      }
      eval3_lanes<N>(cs, deg, hs);
    }
    int next = 0;
    for (int j = 0; j < num; ++j) {
      HalleyState& s = h[static_cast<size_t>(todo[static_cast<size_t>(j)])];
      if (!first) ++s.it;
      halley_after_eval(s, backward);
      if (s.active && halley_step(s)) todo[static_cast<size_t>(next++)] = todo[static_cast<size_t>(j)];
    }
    num = next;
    first = false;
  }
  for (int i = 0; i < n; ++i) out[i] = h[static_cast<size_t>(i)].x;
}

struct ChainRoot {
  double x;
  int multiplicity;
};

}  // namespace

Status find_real_roots_isolated(std::span<const double> coeffs, const PolynomialRootsOptions& options,
                                RealRootsFixed& out) {
  out.count = 0;
  out.degree_drop = 0;
  if (Status s = validate(coeffs, options); !s) return s;
  const int n = static_cast<int>(coeffs.size()) - 1;
  const auto [p, deg, zeros] = trimmed(coeffs, options.infinity_threshold);
  out.degree_drop = n - deg;
  const int d = deg - zeros;  // the core polynomial q = c[zeros .. deg] / x^zeros
  const double absolute_noise = options.coefficient_noise * [&] {
    double m = 0.0;
    for (int k = zeros; k <= deg; ++k) m = std::max(m, std::abs(p.c[static_cast<size_t>(k)]));
    return m;
  }();

  std::array<ChainRoot, 2 * kN + 4> roots{};
  int count = 0;
  if (d >= 1) {
    DerivativeTable D;
    D.degree = d;
    for (int k = 0; k <= d; ++k) D.c[0][k] = p.c[static_cast<size_t>(k + zeros)];
    for (int j = 1; j < d; ++j)
      for (int k = 0; k <= d - j; ++k) D.c[j][k] = (k + 1) * D.c[j - 1][k + 1];
    // Fujiwara's bound, rounded up to a power of two: |root| < 2 max_k |c_(d-k) / c_d|^(1/k) (|c_0 / c_d| taken
    // without its factor 1/2). By Gauss–Lucas every derivative's roots are inside too.
    int lead_exp = 0;
    std::frexp(D.c[0][d], &lead_exp);
    int bound_exp = -1074;
    for (int k = 1; k <= d; ++k) {
      const double ck = D.c[0][d - k];
      if (ck == 0.0) continue;
      int e = 0;
      std::frexp(ck, &e);
      const int diff = e - lead_exp + 1;  // |c_(d-k)/c_d| < 2^diff
      const int ek = diff >= 0 ? (diff + k - 1) / k : -((-diff) / k);
      bound_exp = std::max(bound_exp, ek);
    }
    const double bound = std::ldexp(1.0, std::max(bound_exp + 1, -1000));
    // The chain: level j's roots (ascending, with multiplicities) from level j + 1's.
    // Room for a level's roots before they are capped at its degree (zero points and sign changes, see below).
    std::array<ChainRoot, 2 * kN + 4> level{}, next{};
    int level_count = 0;
    {  // p^(d-1) is linear
      const double x = -D.c[d - 1][0] / D.c[d - 1][1];
      level[0] = {x, 1};
      level_count = 1;
    }
    std::array<double, kN + 2> px{}, pv{}, pdd{};  // points, p^(j) and p^(j+2) there
    std::array<int, kN + 2> pm{};
    std::array<bool, kN + 2> pz{};
    for (int j = d - 2; j >= 0; --j) {
      const double* c = D.c[j];
      const int dj = d - j;
      // Points: −bound, the roots of p^(j+1), +bound.
      int np = 0;
      px[0] = -bound;
      pm[0] = 0;
      np = 1;
      for (int i = 0; i < level_count; ++i) {
        px[static_cast<size_t>(np)] = level[static_cast<size_t>(i)].x;
        pm[static_cast<size_t>(np)] = level[static_cast<size_t>(i)].multiplicity;
        ++np;
      }
      px[static_cast<size_t>(np)] = bound;
      pm[static_cast<size_t>(np)] = 0;
      ++np;
      // ±bound is beyond every root of p^(j): only the sign there matters, and it is that of the leading term.
      pv[0] = ((dj % 2) ? -1.0 : 1.0) * (c[dj] > 0.0 ? 1.0 : -1.0);
      pv[static_cast<size_t>(np - 1)] = c[dj] > 0.0 ? 1.0 : -1.0;
      pz[0] = pz[static_cast<size_t>(np - 1)] = false;
      for (int i = 1; i + 1 < np; ++i) {
        const size_t u = static_cast<size_t>(i);
        // p^(j), p^(j+2) and the noise of p^(j) at the critical point (as RootPolisher::noise, for the j-th
        // derivative), in one Horner pass.
        const double x = px[u], ax = std::abs(x);
        double v = c[dj], dv = 0.0, ddv = 0.0, mag = std::abs(c[dj]), unit = kFalling.v[d][j];
        for (int k = dj - 1; k >= 0; --k) {
          ddv = ddv * x + dv;
          dv = dv * x + v;
          v = v * x + c[k];
          mag = mag * ax + std::abs(c[k]);
          unit = unit * ax + kFalling.v[k + j][j];
        }
        pv[u] = v;
        pdd[u] = 2.0 * ddv;
        const double noise = options.residual_tolerance * 2.0 * d * kEps * mag + absolute_noise * unit;
        pz[u] = std::abs(v) <= noise;
      }
      // A zero point with both neighbours of the opposite sign: two resolvable simple roots, not one double.
      for (int i = 1; i + 1 < np; ++i) {
        const size_t u = static_cast<size_t>(i);
        if (pz[u] && pv[u] != 0.0 && pv[u - 1] * pv[u] < 0.0 && pv[u + 1] * pv[u] < 0.0) pz[u] = false;
      }
      int nc = 0;
      for (int i = 0; i + 1 < np; ++i) {
        const size_t u = static_cast<size_t>(i);
        if (pz[u]) next[static_cast<size_t>(nc++)] = {px[u], pm[u] + 1};
        // Every computed sign change is searched, next to a zero point too: its |p^(j)| is only within noise, and a
        // distinct root may sit in the next interval (measured: 3 IK solutions in 200 000 poses were lost when a
        // zero point hid its neighbouring interval).
        if (pv[u] * pv[u + 1] < 0.0) {
          // Start at the root of the quadratic Taylor model f(c) + f''(c) t²/2 of the critical point c (an end
          // where p^(j+1) = 0) with the smaller |f|: f(c) f''(c) < 0 wherever a root is next to c. (Measured on
          // the IK's polynomials: a quarter of the evaluations of starting at the secant point and splitting
          // geometrically; as good as the closed-form root of the cubic Hermite interpolant, without asin/sin.)
          const double xa = px[u], xb = px[u + 1];
          const bool a_critical = i > 0, b_critical = i + 1 < np - 1;
          const bool from_a = a_critical && (!b_critical || std::abs(pv[u]) <= std::abs(pv[u + 1]));
          double x0;
          if (from_a && pv[u] * pdd[u] < 0.0) {
            x0 = xa + std::sqrt(-2.0 * pv[u] / pdd[u]);
          } else if (!from_a && b_critical && pv[u + 1] * pdd[u + 1] < 0.0) {
            x0 = xb - std::sqrt(-2.0 * pv[u + 1] / pdd[u + 1]);
          } else {
            x0 = split(xa, xb);
          }
          next[static_cast<size_t>(nc++)] = {bracketed_root(c, dj, xa, xb, pv[u], x0, j == 0), 1};
        }
      }
      // p^(j) has at most dj real roots. More means a cluster was counted twice (a zero point and the sign change
      // next to it, both within noise of each other): merge the closest neighbours until the count is possible
      // (found by ASan at the exactly singular postures of the IK tests; without it the arrays overflowed).
      while (nc > dj) {
        int best = 0;
        for (int i = 1; i + 1 < nc; ++i)
          if (next[static_cast<size_t>(i + 1)].x - next[static_cast<size_t>(i)].x <
              next[static_cast<size_t>(best + 1)].x - next[static_cast<size_t>(best)].x)
            best = i;
        ChainRoot& keep = next[static_cast<size_t>(best)];
        const ChainRoot& gone = next[static_cast<size_t>(best + 1)];
        if (gone.multiplicity > keep.multiplicity) keep.x = gone.x;
        keep.multiplicity = std::min(keep.multiplicity + gone.multiplicity, dj);
        for (int i = best + 1; i + 1 < nc; ++i) next[static_cast<size_t>(i)] = next[static_cast<size_t>(i + 1)];
        --nc;
      }
      level = next;
      level_count = nc;
    }
    count = level_count;
    roots = level;
    // Sorted already; add the exact root at 0 (zero trailing coefficients), merge duplicates, error estimates.
    int kept = 0;
    bool zero_done = zeros == 0;
    auto push_zero = [&] {
      out.roots[static_cast<size_t>(kept++)] = RealRoot{0.0, zeros, 0.0};
      zero_done = true;
    };
    for (int i = 0; i < count; ++i) {
      const ChainRoot& r = roots[static_cast<size_t>(i)];
      if (!zero_done && r.x > 0.0) push_zero();
      if (kept > 0) {
        RealRoot& last = out.roots[static_cast<size_t>(kept - 1)];
        if (std::abs(r.x - last.x) <= options.dedup_tolerance * std::max(std::abs(r.x), std::abs(last.x))) {
          last.multiplicity += r.multiplicity;
          continue;
        }
      }
      const int m = std::min(r.multiplicity, d);
      const double ax = std::abs(r.x);
      double mag = 0.0;
      for (int k = d; k >= 0; --k) mag = mag * ax + std::abs(D.c[0][k]);
      const double dm = std::abs(evaluate(std::span<const double>(D.c[m], static_cast<size_t>(d - m) + 1), r.x));
      double err = kInf;
      if (dm != 0.0) {
        const double ratio = kFalling.v[m][m] * kEps * mag / dm;
        err = m == 1 ? ratio : std::pow(ratio, 1.0 / m);
      }
      out.roots[static_cast<size_t>(kept++)] = RealRoot{r.x, m, err};
    }
    if (!zero_done) push_zero();
    out.count = kept;
  } else if (zeros > 0) {
    out.roots[0] = RealRoot{0.0, zeros, 0.0};
    out.count = 1;
  }
  return {};
}

// ---------------------------------------------------------------------------------------------------------------
// Bernstein subdivision (find_real_roots_bernstein).
namespace {

// kBernstein.w[d][i][k] = C(i,k) / C(d,k): the Bernstein coefficients on [0, 1] of a degree-d polynomial with power
// coefficients f are b_i = Σ_(k<=i) w[d][i][k] f_k. Every weight is in [0, 1], so they are as accurate as p's values.
struct BernsteinTable {
  double w[kN + 1][kN + 1][kN + 1] = {};
};
constexpr BernsteinTable make_bernstein_table() {
  BernsteinTable t;
  for (int d = 0; d <= kN; ++d)
    for (int i = 0; i <= d; ++i)
      for (int k = 0; k <= i; ++k) t.w[d][i][k] = kBinomial.v[i][k] / kBinomial.v[d][k];
  return t;
}
constexpr BernsteinTable kBernstein = make_bernstein_table();

constexpr int kMaxDerivativeChecked = 3;  // a zero point of up to multiplicity 4 is recognised (f', f'', f''')
constexpr double kMinRelativeWidth = 0x1p-36;
constexpr double kMinWidthAtZero = 0x1p-80;
constexpr int kNodeBudget = 4096;
constexpr int kStackSize = 128;
constexpr double kSignMargin = 16.0;  // end_sign: how far beyond the error bounds a coefficient's sign is taken

// One part of the real line as s ∈ [0, 1]: inner, T = σβs and f(s) = p(T); outer (|T| >= β), T = σβ/s and
// f(s) = v^d p(1/v) with v = 1/T = σs/β, the reversed polynomial — so T → ±∞ is s → 0, an ordinary point.
// β is a power of two: the coefficients of f are those of p times exact powers of two.
struct Piece {
  std::array<std::array<double, kN + 1>, kMaxDerivativeChecked + 1> c{};  // f, f', f'', f''' in s
  std::array<double, kN + 1> abs_c{};                                     // |f_k|
  std::array<double, kN + 1> unit{};  // the coefficients' absolute noise, per unit of `absolute_noise`
  int d = 0;
  bool outer = false;
  double sigma = 1.0, beta = 1.0;
};

struct BNode {
  std::array<double, kN + 1> b;
  double t0, t1, err;  // err: rounding of the subdivisions that made b
};

struct PieceRoot {
  double s;
  int multiplicity;
};

// An interval where f' changes sign once, as one_extremum needs it: only the signs of f(a), f(b) and f'(a) are
// used, from the node's end coefficients (end_sign) where they are certain.
struct ExtremumInterval {
  double a, b, fa, fb, ga, x0;
  int piece;
};

// The iterations the isolators of one polynomial's four pieces leave for later, to be done all at once
// (bracketed_roots_lockstep): the extrema of the one-extremum intervals (roots of f'), then the roots of f (the
// monotone intervals' and those beside the extrema). Same start points and brackets as one at a time, so the same
// roots to the last bit (measured: the Halley iterations were a third of the roots' time, latency-bound with one or
// two chains).
constexpr int kMaxDeferred = 4 * kN + 16;
struct Deferred {
  std::array<ExtremumInterval, kMaxDeferred> extrema;
  std::array<RootTask, kMaxDeferred> roots;
  int num_extrema = 0, num_roots = 0;
};

// Bits set in x < 2^16 (SWAR: no popcnt instruction in the x86-64 baseline).
inline int popcount16(unsigned x) {
  x = x - ((x >> 1) & 0x5555u);
  x = (x & 0x3333u) + ((x >> 2) & 0x3333u);
  x = (x + (x >> 4)) & 0x0F0Fu;
  return static_cast<int>((x + (x >> 8)) & 0x1Fu);
}

// The node scan of BernsteinIsolator::run for degree D in SSE2: bit i of the result is signbit(b[i]) (i ≤ D), and
// min/max |b[i]| (exact operations, so the same values as the scalar loop; no NaN here).
template <int D>
inline unsigned sign_scan(const std::array<double, kN + 1>& b, double& minabs, double& maxabs) {
  const __m128d sign = _mm_set1_pd(-0.0);
  unsigned bits = 0;
  __m128d lo = _mm_set1_pd(std::abs(b[0])), hi = lo;
  int i = 0;
  for (; i + 1 <= D; i += 2) {
    const __m128d x = _mm_loadu_pd(b.data() + i);
    bits |= static_cast<unsigned>(_mm_movemask_pd(x)) << i;
    const __m128d a = _mm_andnot_pd(sign, x);
    lo = _mm_min_pd(lo, a), hi = _mm_max_pd(hi, a);
  }
  if (i == D) {
    const __m128d x = _mm_set1_pd(b[static_cast<size_t>(D)]);
    bits |= static_cast<unsigned>(_mm_movemask_pd(x) & 1) << D;
    const __m128d a = _mm_andnot_pd(sign, x);
    lo = _mm_min_pd(lo, a), hi = _mm_max_pd(hi, a);
  }
  minabs = _mm_cvtsd_f64(_mm_min_sd(lo, _mm_unpackhi_pd(lo, lo)));
  maxabs = _mm_cvtsd_f64(_mm_max_sd(hi, _mm_unpackhi_pd(hi, hi)));
  return bits;
}

// db[i] = b[i+1] − b[i] (i < D) in SSE2; bit i of the result is signbit(db[i]).
template <int D>
inline unsigned differences(const std::array<double, kN + 1>& b, std::array<double, kN + 1>& db) {
  unsigned bits = 0;
  int i = 0;
  for (; i + 2 <= D; i += 2) {
    const __m128d x = _mm_sub_pd(_mm_loadu_pd(b.data() + i + 1), _mm_loadu_pd(b.data() + i));
    _mm_storeu_pd(db.data() + i, x);
    bits |= static_cast<unsigned>(_mm_movemask_pd(x)) << i;
  }
  if (i < D) {
    const double x = b[static_cast<size_t>(i + 1)] - b[static_cast<size_t>(i)];
    db[static_cast<size_t>(i)] = x;
    bits |= static_cast<unsigned>(std::signbit(x)) << i;
  }
  return bits;
}

// De Casteljau at τ of b[0..D] into the two halves' coefficients, the triangle held in SSE2 registers: lane pairs
// (w[2k], w[2k+1]) and their shifted neighbours (w[2k+1], w[2k+2]) by one shuffle, every level unrolled at compile
// time. Each w[i] ← w[i] + τ (w[i+1] − w[i]) is the scalar loop's operation, so the coefficients are bit-identical;
// the loop through memory stalled on its overlapping unaligned loads (measured: the split line was a third of the
// isolator's samples).
template <int D>
inline void de_casteljau_registers(const std::array<double, kN + 1>& b, double tau, std::array<double, kN + 1>& left,
                                   std::array<double, kN + 1>& right) {
  constexpr int kVectors = D / 2 + 1;  // w[0 .. 2 kVectors − 1] ⊇ w[0 .. D]
  __m128d v[kVectors + 1];
  for (int k = 0; k < kVectors; ++k)
    v[k] = _mm_set_pd(2 * k + 1 <= D ? b[static_cast<size_t>(2 * k + 1)] : 0.0, b[static_cast<size_t>(2 * k)]);
  v[kVectors] = _mm_setzero_pd();
  const __m128d t = _mm_set1_pd(tau);
  left[0] = b[0];
  right[static_cast<size_t>(D)] = b[static_cast<size_t>(D)];
  [&]<int... R>(std::integer_sequence<int, R...>) {
    (
        [&] {
          constexpr int r = R + 1, m = D - r;  // level r: w[0 .. m] are valid (the lanes above are never read)
          for (int k = 0; k <= m / 2; ++k) {
            const __m128d shifted = _mm_shuffle_pd(v[k], v[k + 1], 1);
            v[k] = _mm_add_pd(v[k], _mm_mul_pd(t, _mm_sub_pd(shifted, v[k])));
          }
          left[static_cast<size_t>(r)] = _mm_cvtsd_f64(v[0]);
          right[static_cast<size_t>(m)] =
              (m & 1) ? _mm_cvtsd_f64(_mm_unpackhi_pd(v[m / 2], v[m / 2])) : _mm_cvtsd_f64(v[m / 2]);
        }(),
        ...);
  }
  (std::make_integer_sequence<int, D>{});
}

// D > 0: the degree as a compile-time constant (the IK's degree 16), so that the loops over the coefficients
// (de Casteljau, the conversion, the sign variations, Horner) have fixed bounds and are unrolled; D = 0: any degree.
// Same operations in the same order either way (bit-identical results); measured in docs/ik_gen3_lite.md.
template <int D>
class BernsteinIsolator {
 public:
  BernsteinIsolator(const Piece& pc, double relative_noise, double absolute_noise, PieceRoot* out, int capacity,
                    Deferred* deferred, int piece)
      : pc_(pc),
        rel_(relative_noise),
        abs_(absolute_noise),
        out_(out),
        capacity_(capacity),
        deferred_(deferred),
        piece_(piece) {}

  int count() const { return count_; }

  // The roots in the parts [s0, s1] of [0, 1] listed in `parts` (num ≥ 1, in any order): the subdivision
  // of the whole piece, with every node that meets none of them dropped unexamined — so the nodes that are examined
  // are those of the search of all of [0, 1], with the same results (roots found in a node that reaches beyond a part
  // are kept).
  int run(const double (*parts)[2], int num) {
    const int d = deg();
    at_one_ = bounds_at(1.0);
    double m1 = 0.0;
    for (int k = 0; k < d; ++k) m1 += std::abs(pc_.c[1][static_cast<size_t>(k)]);
    rounding1_ = 2.0 * d * kEps * m1;
    std::array<BNode, kStackSize> stack;
    int top = 0;
    from_power(1.0, stack[0]);
    stack[0].t0 = 0.0;
    top = 1;
    const auto meets = [&](double t0, double t1) {
      for (int i = 0; i < num; ++i)
        if (parts[i][0] <= t1 && t0 <= parts[i][1]) return true;
      return false;
    };
    // An extremum exactly at s = 0 (f'(0) = 0: T = 0 or T = ∞ with a symmetric p) starts both pieces that share the
    // point as monotone, and neither would examine it: a zero point there is taken here.
    if (meets(0.0, 0.0) && d >= 2 && pc_.c[1][0] == 0.0 && std::abs(pc_.c[0][0]) <= noise(0.0) &&
        pc_.c[0][0] * pc_.c[2][0] >= 0.0)
      emit(0.0, 2);
    int budget = kNodeBudget;
    bool have = false;
    double ca = 0.0, cb = 0.0;  // pending cluster [ca, cb], merged from adjacent leaves
    while (top > 0) {
      const BNode node = stack[static_cast<size_t>(--top)];
      if (!meets(node.t0, node.t1)) continue;
      --budget;
      // Sign variations counted without branches, a zero coefficient taking its sign bit: that can only add an even
      // number to the count of Descartes' rule (which skips zeros), so every conclusion below stays valid.
      int v = 0;
      double minabs = 0.0, maxabs = 0.0;
      unsigned signs = 0;  // D > 0: bit i = signbit(b[i])
      if constexpr (D > 0) {
        signs = sign_scan<D>(node.b, minabs, maxabs);
        v = popcount16((signs ^ (signs >> 1)) & ((1u << D) - 1u));
      } else {
        minabs = std::abs(node.b[0]), maxabs = minabs;
        for (int i = 0; i < d; ++i) {
          const double x = node.b[static_cast<size_t>(i)], y = node.b[static_cast<size_t>(i + 1)];
          v += std::signbit(x) != std::signbit(y);
          minabs = std::min(minabs, std::abs(y));
          maxabs = std::max(maxabs, std::abs(y));
        }
      }
      // Descartes' rule on the Bernstein coefficients: v bounds the roots in (t0, t1), with the same parity.
      // The noise bound is evaluated only where it is used (v = 0, or a split): most nodes end at dv <= 1 below.
      // The bounds at s = 1 bound those at every s ∈ [0, 1] (nonnegative coefficients; rounding is monotone), so they
      // decide most nodes without the Horner pass at t1 (the same decisions: only where they do not, it is made).
      if (v == 0 && (minabs > at_one_.noise + node.err || minabs > noise(node.t1) + node.err))
        continue;  // p stays away from 0 (the control polygon's hull)
      // v = 1 alone is not conclusive here: it says one real root, but a zero point (a minimum of |p| within noise,
      // a double root that noise pushed off the axis) may sit beside it — tried: concluding on v = 1 (with both ends
      // clear of the noise) saved 10% of the time and lost 3 zero points in the 210 000 IK polynomials of the
      // property tests and bench_ik.
      // The control polygon of f' (differences of b): at most one sign variation means at most one extremum, so at
      // most two roots, decided by the sign of f there — rigorous, and no deep splitting of close pairs (the IK's
      // polynomial has many: measured, they made plain bisection barely faster than the derivative chain).
      std::array<double, kN + 1> db;  // db[0 .. d) written below, and only those read
      int dv = 0;
      if constexpr (D > 0) {
        const unsigned dsigns = differences<D>(node.b, db);
        dv = popcount16((dsigns ^ (dsigns >> 1)) & ((1u << (D - 1)) - 1u));
      } else {
        db = {};  // (any degree: zeroed, or GCC's -Wmaybe-uninitialized sees the loop bounds as unknown)
        for (int i = 0; i < d; ++i)
          db[static_cast<size_t>(i)] = node.b[static_cast<size_t>(i + 1)] - node.b[static_cast<size_t>(i)];
        for (int i = 0; i + 1 < d; ++i)
          dv += std::signbit(db[static_cast<size_t>(i)]) != std::signbit(db[static_cast<size_t>(i + 1)]);
      }
      if (dv == 0) {  // monotone
        if (node.b[0] * node.b[static_cast<size_t>(d)] < 0.0)
          deferred_root(node.t0, node.t1, end_sign(node, 0), crossing(node.b, d, node.t0, node.t1));
        continue;
      }
      if (dv == 1) {
        // Deferred to be searched with all the others (the extremum searches of the intervals are independent).
        const ExtremumInterval e = extremum_interval(node, db[0], crossing(db, d - 1, node.t0, node.t1));
        if (deferred_->num_extrema < kMaxDeferred) {
          deferred_->extrema[static_cast<size_t>(deferred_->num_extrema++)] = e;
        } else {
          constexpr int D1 = D > 0 ? D - 1 : 0;
          one_extremum(e, bracketed_root<D1>(pc_.c[1].data(), deg() - 1, e.a, e.b, e.ga, e.x0, true));
        }
        continue;
      }
      const bool leaf = node.t1 - node.t0 <= kMinRelativeWidth * node.t1 || node.t1 <= kMinWidthAtZero ||
                        (maxabs <= at_one_.rounding + node.err && maxabs <= bounds_at(node.t1).rounding + node.err) ||
                        top + 2 > kStackSize || budget <= 0;
      if (leaf) {
        if (have && ca <= node.t0 && node.t0 <= cb) {
          cb = std::max(cb, node.t1);
        } else {
          if (have) examine(ca, cb);
          have = true, ca = node.t0, cb = node.t1;
        }
        continue;
      }
      split(node, maxabs, stack[static_cast<size_t>(top + 1)], stack[static_cast<size_t>(top)]);
      top += 2;  // left child on top: intervals come off the stack in increasing order
    }
    if (have) examine(ca, cb);
    return count_;
  }

 private:
  int deg() const {
    if constexpr (D > 0) {
      return D;
    } else {
      return pc_.d;
    }
  }
  // The noise bound of f at s ∈ [0, 1] (f's noise grows with s).
  double noise(double s) const {
    double m = 0.0, u = 0.0;
    for (int k = deg(); k >= 0; --k) {
      m = m * s + pc_.abs_c[static_cast<size_t>(k)];
      u = u * s + pc_.unit[static_cast<size_t>(k)];
    }
    return rel_ * m + abs_ * u;
  }
  // The noise bound above and the rounding error of f's values alone (no tolerance factor, no coefficient noise),
  // in one pass: below the rounding the computed signs mean nothing, so an interval whose coefficients are all that
  // small is not split further.
  struct Bounds {
    double noise, rounding;
  };
  Bounds bounds_at(double s) const {
    double m = 0.0, u = 0.0;
    for (int k = deg(); k >= 0; --k) {
      m = m * s + pc_.abs_c[static_cast<size_t>(k)];
      u = u * s + pc_.unit[static_cast<size_t>(k)];
    }
    return {rel_ * m + abs_ * u, 2.0 * deg() * kEps * m};
  }
  double value(int j, double s) const {
    const double* c = pc_.c[static_cast<size_t>(j)].data();
    double v = 0.0;
    for (int k = deg() - j; k >= 0; --k) v = v * s + c[k];
    return v;
  }
  // Bernstein coefficients on [0, h] straight from the power form (for intervals at s = 0, where values shrink
  // like s^k and the subdivision's absolute rounding would swamp them).
  void from_power(double h, BNode& n) const {
    const int d = deg();
    std::array<double, kN + 1> f;
    double hk = 1.0;
    for (int k = 0; k <= d; ++k, hk *= h) f[static_cast<size_t>(k)] = pc_.c[0][static_cast<size_t>(k)] * hk;
    for (int i = 0; i <= d; ++i) {
      double s = 0.0;
      for (int k = 0; k <= i; ++k) s += kBernstein.w[d][i][k] * f[static_cast<size_t>(k)];
      n.b[static_cast<size_t>(i)] = s;
    }
    n.t1 = h;
    n.err = 0.0;
  }
  // The sign that value(0, t) has at the node's end t = t0 (i = 0) or t1 (i = d), as ±1 or the value itself: from
  // the end coefficient b_i = f(t) where it is clear of the node's rounding and of Horner's by a wide margin — then
  // both have the sign of the exact f(t) (measured: saves 2.6 of 4.8 Horner passes per extremum interval); else
  // evaluated. Callers use only the sign.
  double end_sign(const BNode& node, int i) const {
    const double bi = node.b[static_cast<size_t>(i)];
    if (std::abs(bi) > kSignMargin * (node.err + at_one_.rounding)) return bi;
    return value(0, i == 0 ? node.t0 : node.t1);
  }
  // Where a control polygon c[0..n] on [t0, t1] first crosses zero: the start of a bracketed iteration.
  static double crossing(const std::array<double, kN + 1>& c, int n, double t0, double t1) {
    for (int i = 0; i < n; ++i) {
      const double a = c[static_cast<size_t>(i)], b = c[static_cast<size_t>(i + 1)];
      if ((a < 0.0) != (b < 0.0) || b == 0.0) {
        const double f = (i + (b == a ? 0.5 : a / (a - b))) / n;
        return t0 + f * (t1 - t0);
      }
    }
    return 0.5 * (t0 + t1);
  }
  // De Casteljau at τ = 1/2, or off it when p is within the node's noise bound (noise(t1) + err, which covers every
  // point of it) at the split point: a near-double root there would be at the end of both halves, where Descartes' rule
  // does not see it. The split point's value is the last coefficient of the left half (no extra evaluation).
  void split(const BNode& n, double maxabs, BNode& left, BNode& right) const {
    const int d = deg();
    constexpr std::array<double, 5> kTaus = {0.5, 0.4375, 0.5625, 0.375, 0.625};
    double sm = 0.0;
    for (double tau : kTaus) {
      double w0 = 0.0;  // the split point's value
      if constexpr (D > 0) {
        de_casteljau_registers<D>(n.b, tau, left.b, right.b);
        w0 = left.b[static_cast<size_t>(D)];
      } else {
        std::array<double, kN + 1> w = n.b;
        left.b[0] = w[0];
        right.b[static_cast<size_t>(d)] = w[static_cast<size_t>(d)];
        for (int r = 1; r <= d; ++r) {
          for (int i = 0; i <= d - r; ++i)
            w[static_cast<size_t>(i)] += tau * (w[static_cast<size_t>(i + 1)] - w[static_cast<size_t>(i)]);
          left.b[static_cast<size_t>(r)] = w[0];
          right.b[static_cast<size_t>(d - r)] = w[static_cast<size_t>(d - r)];
        }
        w0 = w[0];
      }
      sm = n.t0 + tau * (n.t1 - n.t0);
      // Clear of the node's noise bound at t1 (first tested against the bound at s = 1, as in run()): else the next τ
      // (the last one is kept if all are within noise).
      if (std::abs(w0) > at_one_.noise + n.err || std::abs(w0) > noise(n.t1) + n.err) break;
    }
    const double err = n.err + 2.0 * d * kEps * maxabs;
    left.t0 = n.t0, left.t1 = sm, left.err = err;
    right.t0 = sm, right.t1 = n.t1, right.err = err;
    // Near s = 0 (T near 0 or ∞) a fresh conversion keeps the relative accuracy of small values; up to s = 1/32 the
    // subdivided coefficients are as good for every decision here (measured: the same root counts for the 10 000
    // bench_ik polynomials and the same IK solutions on 210 000 poses), and skipping the O(d²) conversion at the first
    // splits of every piece saves ~10% of the roots' time.
    if (n.t0 == 0.0 && sm <= 0x1p-5) {
      from_power(sm, left);
      left.t0 = 0.0;
    }
  }
  // The root in [a, b] (f monotone there, f(a) = fa, f(b) of the other sign): fa is passed in because the callers
  // have it (measured: 32 evaluations of f per IK polynomial outside the iterations, 10 of them repeats).
  void simple_root(double a, double b, double fa, double x0) {
    emit(bracketed_root<D>(pc_.c[0].data(), deg(), a, b, fa, x0, true), 1);
  }
  // The root in [a, b] as simple_root finds it, left for bracketed_roots_lockstep (or found now if the list is full).
  void deferred_root(double a, double b, double fa, double x0) {
    if (deferred_->num_roots < kMaxDeferred) {
      deferred_->roots[static_cast<size_t>(deferred_->num_roots++)] = RootTask{pc_.c[0].data(), a, b, fa, x0, piece_};
    } else {
      simple_root(a, b, fa, x0);
    }
  }
  ExtremumInterval extremum_interval(const BNode& node, double db0, double x0) const {
    ExtremumInterval e{node.t0, node.t1, end_sign(node, 0), end_sign(node, deg()), 0.0, x0, piece_};
    // db0 = (b_1 − b_0) = f'(a)(b − a)/d exactly; its error is at most twice the node's, and f'(a)'s own Horner
    // rounding is at most rounding1_ (relative to the scale of db0: (b − a)/d).
    e.ga = std::abs(db0) > kSignMargin * (2.0 * node.err + (e.b - e.a) / deg() * rounding1_) ? db0 : value(1, e.a);
    return e;
  }
  // [a, b] where f has exactly one extremum xs (f' changes sign once): two roots around it, or none, or — if |p| has
  // its minimum there within noise — one zero point (a double root that noise pushed off the axis).
  // Its roots are left for bracketed_roots_lockstep (deferred_root).
 public:
  void one_extremum(const ExtremumInterval& e, double xs) {
    one_extremum(e, xs, value(0, xs), deg() < 2 ? 0.0 : value(2, xs));
  }
  // The same with v = value(0, xs) and f2 = value(2, xs) (0 for degree < 2) computed by the caller.
  void one_extremum(const ExtremumInterval& e, double xs, double v, double f2) {
    const double a = e.a, b = e.b, fa = e.fa, fb = e.fb;
    const bool left = fa * v < 0.0, right = v * fb < 0.0;
    // The roots beside the extremum start from its quadratic Taylor model v + f2 t²/2 (as in the derivative chain:
    // a quarter of the evaluations of starting at the middle, measured there).
    const double t = v * f2 < 0.0 ? std::sqrt(-2.0 * v / f2) : 0.0;
    const double x_left = t > 0.0 && xs - t > a ? xs - t : 0.5 * (a + xs);
    const double x_right = t > 0.0 && xs + t < b ? xs + t : 0.5 * (xs + b);
    if (left) deferred_root(a, xs, fa, x_left);
    const bool minimum = deg() < 2 || v * f2 >= 0.0;
    if (v == 0.0 || (!(left && right) && minimum && std::abs(v) <= noise(xs))) emit(xs, 2);
    if (right) deferred_root(xs, b, v, x_right);
  }
  void emit(double s, int m) {
    if (count_ < capacity_) out_[count_++] = PieceRoot{s, m};
  }

 private:
  // A cluster [a, b] (or an interval with a dip into the noise): its sign changes, and a zero point — a critical
  // point x* where |p| has a minimum within noise — as a root of multiplicity j + 1 (x* a root of f^(j)).
  void examine(double a, double b) {
    const int d = deg();
    const double fa = value(0, a), fb = value(0, b);
    int j = 1;
    double xs = 0.0;
    bool found = false;
    for (; j <= kMaxDerivativeChecked && j < d; ++j) {
      const double ga = value(j, a), gb = value(j, b);
      if (ga * gb > 0.0) continue;
      xs = ga == 0.0   ? a
           : gb == 0.0 ? b
                       : bracketed_root(pc_.c[static_cast<size_t>(j)].data(), d - j, a, b, ga, 0.5 * (a + b), true);
      found = true;
      break;
    }
    if (!found) {
      if (fa * fb < 0.0) simple_root(a, b, fa, 0.5 * (a + b));
      return;
    }
    const double v = value(0, xs);
    bool left = fa * v < 0.0, right = v * fb < 0.0;
    // |p| has a minimum at x*, not a maximum between two roots: p and p'' of the same sign (for j = 1).
    const bool minimum = j > 1 || d < 2 || v * value(2, xs) >= 0.0;
    const bool zero_point = v == 0.0 || (!(left && right) && minimum && std::abs(v) <= noise(xs));
    // A zero point of odd multiplicity (x* a root of p'', say a triple root) is itself the sign change beside it.
    if (zero_point && j % 2 == 0 && left != right) left = right = false;
    if (left) simple_root(a, xs, fa, 0.5 * (a + xs));
    if (zero_point) emit(xs, j + 1);
    if (right) simple_root(xs, b, v, 0.5 * (xs + b));
  }

  const Piece& pc_;
  double rel_, abs_;
  Bounds at_one_{};         ///< bounds_at(1): upper bounds of the noise and rounding bounds on all of [0, 1]
  double rounding1_ = 0.0;  ///< the same rounding bound for f' at s = 1 (upper bound on [0, 1])
  PieceRoot* out_;
  int capacity_;
  int count_ = 0;
  Deferred* deferred_;
  int piece_;
};

// The parts of one piece to search, as s-intervals (num = 0: none; the whole piece is one; they may overlap).
struct PieceRanges {
  double s[kMaxRootRanges][2];
  int num = 0;
};

// The four pieces' isolators (all of degree D), then the deferred iterations of all of them at once: the extrema,
// what one_extremum makes of each (zero points now, roots deferred), the roots. np[i]: roots written to pr[i].
template <int D>
void isolate_pieces(const std::array<Piece, 4>& pcs, const std::array<PieceRanges, 4>& ranges, double relative_noise,
                    double absolute_noise, std::array<std::array<PieceRoot, 2 * kN + 4>, 4>& pr,
                    std::array<int, 4>& np) {
  Deferred deferred;
  const auto iso = [&](int i) {
    return BernsteinIsolator<D>(pcs[static_cast<size_t>(i)], relative_noise, absolute_noise,
                                pr[static_cast<size_t>(i)].data(), static_cast<int>(pr[0].size()), &deferred, i);
  };
  std::array<BernsteinIsolator<D>, 4> isolators = {iso(0), iso(1), iso(2), iso(3)};
  for (size_t i = 0; i < 4; ++i)
    if (ranges[i].num > 0) isolators[i].run(ranges[i].s, ranges[i].num);
  const int d = pcs[0].d;
  constexpr int D1 = D > 0 ? D - 1 : 0;
  std::array<RootTask, kMaxDeferred> tasks;
  std::array<double, kMaxDeferred> xs;
  const int ne = deferred.num_extrema;
  for (int i = 0; i < ne; ++i) {
    const ExtremumInterval& e = deferred.extrema[static_cast<size_t>(i)];
    tasks[static_cast<size_t>(i)] =
        RootTask{pcs[static_cast<size_t>(e.piece)].c[1].data(), e.a, e.b, e.ga, e.x0, e.piece};
  }
  bracketed_roots_lockstep<D1>(tasks.data(), ne, d - 1, xs.data());
  // f and f'' at every extremum, four at a time.
  std::array<double, kMaxDeferred> v, f2;
  std::array<const double*, kMaxDeferred> cs;
  for (int i = 0; i < ne; ++i)
    cs[static_cast<size_t>(i)] = pcs[static_cast<size_t>(deferred.extrema[static_cast<size_t>(i)].piece)].c[0].data();
  values_lanes<D>(cs.data(), d, xs.data(), ne, v.data());
  if (d >= 2) {
    constexpr int D2 = D > 1 ? D - 2 : 0;
    for (int i = 0; i < ne; ++i)
      cs[static_cast<size_t>(i)] = pcs[static_cast<size_t>(deferred.extrema[static_cast<size_t>(i)].piece)].c[2].data();
    values_lanes<D2>(cs.data(), d - 2, xs.data(), ne, f2.data());
  } else {
    f2.fill(0.0);  // one_extremum's f2 for degree < 2
  }
  for (int i = 0; i < ne; ++i) {
    const ExtremumInterval& e = deferred.extrema[static_cast<size_t>(i)];
    const size_t u = static_cast<size_t>(i);
    isolators[static_cast<size_t>(e.piece)].one_extremum(e, xs[u], v[u], f2[u]);
  }
  const int nr = deferred.num_roots;
  bracketed_roots_lockstep<D>(deferred.roots.data(), nr, d, xs.data());
  for (int i = 0; i < nr; ++i)
    isolators[static_cast<size_t>(deferred.roots[static_cast<size_t>(i)].piece)].emit(xs[static_cast<size_t>(i)], 1);
  for (int i = 0; i < 4; ++i) np[static_cast<size_t>(i)] = isolators[static_cast<size_t>(i)].count();
}

// Written in place (a returned Piece was zeroed and copied: 800 bytes each, measured in the solve's profile).
void make_piece(const Poly& q, bool outer, double sigma, double beta, Piece& pc) {
  const int d = q.degree;
  pc.d = d, pc.outer = outer, pc.sigma = sigma, pc.beta = beta;
  const double step = outer ? sigma / beta : sigma * beta;
  double f = 1.0, u = 1.0;
  for (int k = 0; k <= d; ++k) {
    const double a = q.c[static_cast<size_t>(outer ? d - k : k)];
    pc.c[0][static_cast<size_t>(k)] = a * f;
    pc.abs_c[static_cast<size_t>(k)] = std::abs(a * f);
    pc.unit[static_cast<size_t>(k)] = u;
    f *= step;
    u *= std::abs(step);
  }
  for (int j = 1; j <= kMaxDerivativeChecked && j <= d; ++j)
    for (int k = 0; k <= d - j; ++k)
      pc.c[static_cast<size_t>(j)][static_cast<size_t>(k)] =
          (k + 1) * pc.c[static_cast<size_t>(j - 1)][static_cast<size_t>(k + 1)];
}

// The s-intervals of piece (σ, outer, β) that cover its part of the T-ranges. Inner: T = σβs; outer: T = σβ/s
// (s = 0 is T = σ∞).
PieceRanges piece_ranges(std::span<const RootRange> ranges, double sigma, bool outer, double beta) {
  PieceRanges pr;
  for (const RootRange& r : ranges) {
    // The piece's part of the line in T: inner [0, β] or [−β, 0]; outer [β, ∞] or [−∞, −β].
    double lo = r.lo, hi = r.hi;
    if (sigma > 0) {
      lo = std::max(lo, outer ? beta : 0.0), hi = std::min(hi, outer ? kInf : beta);
    } else {
      lo = std::max(lo, outer ? -kInf : -beta), hi = std::min(hi, outer ? -beta : 0.0);
    }
    if (!(lo <= hi)) continue;
    // |T| of the part's ends, and s from it (s increases with |T| inside, decreases outside).
    const double a = std::abs(sigma > 0 ? lo : hi), b = std::abs(sigma > 0 ? hi : lo);  // a ≤ b
    double s0 = outer ? beta / b : a / beta, s1 = outer ? beta / a : b / beta;          // β/∞ = 0
    s0 = std::clamp(s0, 0.0, 1.0), s1 = std::clamp(s1, 0.0, 1.0);
    if (s0 < s1) {
      pr.s[pr.num][0] = s0, pr.s[pr.num][1] = s1;
      ++pr.num;
    }
  }
  return pr;
}

}  // namespace

Status find_real_roots_bernstein(std::span<const double> coeffs, const PolynomialRootsOptions& options,
                                 RealRootsFixed& out) {
  constexpr RootRange kAll{-kInf, kInf};
  return find_real_roots_bernstein_in(coeffs, options, std::span<const RootRange>(&kAll, 1), out);
}

Status find_real_roots_bernstein_in(std::span<const double> coeffs, const PolynomialRootsOptions& options,
                                    std::span<const RootRange> ranges, RealRootsFixed& out) {
  out.count = 0;
  out.degree_drop = 0;
  if (Status s = validate(coeffs, options); !s) return s;
  if (ranges.size() > static_cast<size_t>(kMaxRootRanges))
    return invalid("find_real_roots_bernstein_in: more than kMaxRootRanges ranges");
  for (const RootRange& r : ranges)
    if (std::isnan(r.lo) || std::isnan(r.hi)) return invalid("find_real_roots_bernstein_in: a range end is NaN");
  const int n = static_cast<int>(coeffs.size()) - 1;
  const auto [p, deg, zeros] = trimmed(coeffs, options.infinity_threshold);
  out.degree_drop = n - deg;
  Poly q;  // the core polynomial c[zeros .. deg] / x^zeros: q(0) != 0 and its leading coefficient != 0
  q.degree = deg - zeros;
  for (int k = 0; k <= q.degree; ++k) q.c[static_cast<size_t>(k)] = p.c[static_cast<size_t>(k + zeros)];
  const int d = q.degree;
  double cmax = 0.0;
  for (int k = 0; k <= d; ++k) cmax = std::max(cmax, std::abs(q.c[static_cast<size_t>(k)]));
  const double absolute_noise = options.coefficient_noise * cmax;
  const double relative_noise = options.residual_tolerance * 2.0 * d * kEps;

  std::array<ChainRoot, 2 * kN + 4> found;  // found[0 .. count)
  int count = 0;
  bool at_infinity = false;
  if (d >= 1) {
    // The boundary between inner and outer pieces, ±β, where p is clear of its noise (β = 1 unless a root is there).
    const auto clear_at = [&](double x) {
      const DerivativeAt v = derivative_at(q, 0, x);
      return std::abs(v.value) > relative_noise * v.magnitude + absolute_noise * v.unit_magnitude;
    };
    std::array<Piece, 4> pcs;
    std::array<PieceRanges, 4> pranges;
    for (int side = 0; side < 2; ++side) {
      const double sigma = side == 0 ? -1.0 : 1.0;
      double beta = 1.0;
      for (double b : {1.0, 2.0, 0.5, 4.0, 0.25}) {
        if (clear_at(sigma * b)) {
          beta = b;
          break;
        }
      }
      for (int o = 0; o < 2; ++o) {
        const size_t i = static_cast<size_t>(2 * side + o);
        pranges[i] = piece_ranges(ranges, sigma, o == 1, beta);
        if (pranges[i].num > 0) make_piece(q, o == 1, sigma, beta, pcs[i]);
        pcs[i].d = d;
      }
    }
    std::array<std::array<PieceRoot, 2 * kN + 4>, 4> pr;  // only the first np[i] are written and read
    std::array<int, 4> np{};
    if (d == kN) {
      isolate_pieces<kN>(pcs, pranges, relative_noise, absolute_noise, pr, np);
    } else {
      isolate_pieces<0>(pcs, pranges, relative_noise, absolute_noise, pr, np);
    }
    for (int piece = 0; piece < 4; ++piece) {
      const Piece& pc = pcs[static_cast<size_t>(piece)];
      for (int i = 0; i < np[static_cast<size_t>(piece)]; ++i) {
        const PieceRoot& r = pr[static_cast<size_t>(piece)][static_cast<size_t>(i)];
        if (pc.outer && r.s == 0.0) {
          at_infinity = true;  // a zero point at T = ∞ (θ1 = π for T1 = tan(θ1/2))
          continue;
        }
        const double x = pc.outer ? pc.sigma * pc.beta / r.s : pc.sigma * pc.beta * r.s;
        if (std::isfinite(x) && count < static_cast<int>(found.size()))
          found[static_cast<size_t>(count++)] = {x, r.multiplicity};
      }
    }
  }
  if (at_infinity && out.degree_drop == 0) out.degree_drop = 1;
  std::sort(found.begin(), found.begin() + count, [](const ChainRoot& a, const ChainRoot& b) { return a.x < b.x; });
  // Merge duplicates — the same root seen from both pieces at a shared end (a zero point at T = 0), so the larger
  // multiplicity, not the sum — then cap at the storage (never reached in exact arithmetic: at most d sign changes;
  // a zero point next to them is extra) by merging the closest neighbours.
  int kept = 0;
  for (int i = 0; i < count; ++i) {
    const ChainRoot& r = found[static_cast<size_t>(i)];
    if (kept > 0) {
      ChainRoot& last = found[static_cast<size_t>(kept - 1)];
      if (std::abs(r.x - last.x) <= options.dedup_tolerance * std::max(std::abs(r.x), std::abs(last.x))) {
        if (r.multiplicity > last.multiplicity) last = r;
        continue;
      }
    }
    found[static_cast<size_t>(kept++)] = r;
  }
  count = kept;
  const int room = kN - (zeros > 0 ? 1 : 0);
  while (count > room) {
    int best = 0;
    for (int i = 1; i + 1 < count; ++i)
      if (found[static_cast<size_t>(i + 1)].x - found[static_cast<size_t>(i)].x <
          found[static_cast<size_t>(best + 1)].x - found[static_cast<size_t>(best)].x)
        best = i;
    ChainRoot& keep = found[static_cast<size_t>(best)];
    const ChainRoot& gone = found[static_cast<size_t>(best + 1)];
    if (gone.multiplicity > keep.multiplicity) keep.x = gone.x;
    keep.multiplicity += gone.multiplicity;
    for (int i = best + 1; i + 1 < count; ++i) found[static_cast<size_t>(i)] = found[static_cast<size_t>(i + 1)];
    --count;
  }
  // One Horner pass per root gives Σ|c_k||x|^k and p'(x) (a second pass for p^(m) only when m > 1): those of
  // derivative_at(q, 0, x), four roots at a time (two SSE2 vectors, the same operations: bit-identical).
  std::array<double, 2 * kN + 4> mags, slopes;
  for (int j = 0; j < count; j += 4) {
    int l[4];
    for (int i = 0; i < 4; ++i) l[i] = j + i < count ? j + i : j;
    const auto at = [&](int i) { return found[static_cast<size_t>(l[i])].x; };
    const __m128d sign = _mm_set1_pd(-0.0);
    const __m128d x0 = _mm_set_pd(at(1), at(0)), x1 = _mm_set_pd(at(3), at(2));
    const __m128d ax0 = _mm_andnot_pd(sign, x0), ax1 = _mm_andnot_pd(sign, x1);
    __m128d v0 = _mm_setzero_pd(), v1 = v0, d0 = v0, d1 = v0, s0 = v0, s1 = v0;
    for (int k = d; k >= 0; --k) {
      const __m128d ck = _mm_set1_pd(q.c[static_cast<size_t>(k)] * kFalling.v[k][0]);
      d0 = _mm_add_pd(_mm_mul_pd(d0, x0), v0);
      d1 = _mm_add_pd(_mm_mul_pd(d1, x1), v1);
      v0 = _mm_add_pd(_mm_mul_pd(v0, x0), ck);
      v1 = _mm_add_pd(_mm_mul_pd(v1, x1), ck);
      s0 = _mm_add_pd(_mm_mul_pd(s0, ax0), _mm_andnot_pd(sign, ck));
      s1 = _mm_add_pd(_mm_mul_pd(s1, ax1), _mm_andnot_pd(sign, ck));
    }
    alignas(16) double dd[4], ss[4];
    _mm_store_pd(dd, d0), _mm_store_pd(dd + 2, d1);
    _mm_store_pd(ss, s0), _mm_store_pd(ss + 2, s1);
    for (int i = 0; i < 4 && j + i < count; ++i)
      slopes[static_cast<size_t>(j + i)] = dd[i], mags[static_cast<size_t>(j + i)] = ss[i];
  }
  int k = 0;
  bool zero_done = zeros == 0;
  for (int i = 0; i < count; ++i) {
    const ChainRoot& r = found[static_cast<size_t>(i)];
    if (!zero_done && r.x > 0.0) {
      out.roots[static_cast<size_t>(k++)] = RealRoot{0.0, zeros, 0.0};
      zero_done = true;
    }
    const int m = std::min(r.multiplicity, d);
    const double mag = mags[static_cast<size_t>(i)];
    const double dm = std::abs(m == 1 ? slopes[static_cast<size_t>(i)] : derivative_at(q, m, r.x).value);
    double err = kInf;
    if (dm != 0.0) {
      const double ratio = kFalling.v[m][m] * kEps * mag / dm;
      err = m == 1 ? ratio : std::pow(ratio, 1.0 / m);
    }
    out.roots[static_cast<size_t>(k++)] = RealRoot{r.x, r.multiplicity, err};
  }
  if (!zero_done) out.roots[static_cast<size_t>(k++)] = RealRoot{0.0, zeros, 0.0};
  out.count = k;
  return {};
}

Result<std::vector<double>> real_roots(std::span<const double> coeffs, const PolynomialRootsOptions& options) {
  Result<RealRoots> r = find_real_roots(coeffs, options);
  if (!r) return r.error();
  std::vector<double> xs;
  xs.reserve(r->roots.size());
  for (const RealRoot& root : r->roots) xs.push_back(root.x);
  return xs;
}

}  // namespace cellmate
