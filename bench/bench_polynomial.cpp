// Real roots of polynomials (cellmate/core/polynomial.hpp), the inner step of seed 003's all-solution IK:
// find_real_roots (companion Schur form), find_real_roots_isolated (derivative chain) and find_real_roots_bernstein
// (Bernstein subdivision, the IK's) on the same inputs. The peer is the textbook approach on the same inputs:
// Eigen::EigenSolver on the unbalanced companion matrix (eigenvalues only, no filtering or polishing), to show what
// balancing, grouping and polishing cost on top.
#include <benchmark/benchmark.h>

// GCC 12 reports a false -Wmaybe-uninitialized inside Eigen's Hessenberg reduction (used only by the peer below).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Eigenvalues>
#pragma GCC diagnostic pop
#include <random>
#include <vector>

#include "cellmate/core/polynomial.hpp"

namespace {

// Coefficients (ascending) of lead · Π (x - r_i) · Π (x^2 - 2 a_j x + a_j^2 + b_j^2).
std::vector<double> expand(double lead, const std::vector<double>& real,
                           const std::vector<std::pair<double, double>>& pairs) {
  std::vector<double> c{lead};
  auto multiply = [&c](const std::vector<double>& f) {
    std::vector<double> out(c.size() + f.size() - 1, 0.0);
    for (size_t i = 0; i < c.size(); ++i) {
      for (size_t j = 0; j < f.size(); ++j) out[i + j] += c[i] * f[j];
    }
    c = std::move(out);
  };
  for (double r : real) multiply({-r, 1.0});
  for (auto [a, b] : pairs) multiply({a * a + b * b, -2.0 * a, 1.0});
  return c;
}

// 64 polynomials of the given degree built from random roots: a random number of real roots in [-5, 5], the rest
// complex pairs — the shape of an IK polynomial, whose real roots are the postures (0 to 16 of them).
std::vector<std::vector<double>> from_random_roots(int degree, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-5.0, 5.0), im(0.05, 3.0);
  std::vector<std::vector<double>> polys;
  for (int i = 0; i < 64; ++i) {
    const int pairs = static_cast<int>(rng() % static_cast<unsigned>(degree / 2 + 1));
    std::vector<double> real;
    std::vector<std::pair<double, double>> complex;
    for (int k = 0; k < degree - 2 * pairs; ++k) real.push_back(u(rng));
    for (int k = 0; k < pairs; ++k) {
      const double re = u(rng);  // one draw per statement: argument evaluation order is unspecified
      complex.emplace_back(re, im(rng));
    }
    polys.push_back(expand(1.0 + 0.5 * u(rng), real, complex));
  }
  return polys;
}

// 64 polynomials with independent standard normal coefficients (few real roots, ~ (2/π) ln n).
std::vector<std::vector<double>> random_coefficients(int degree, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<std::vector<double>> polys(64, std::vector<double>(static_cast<size_t>(degree + 1)));
  for (auto& p : polys) {
    for (double& c : p) c = n(rng);
  }
  return polys;
}

void run_real_roots(benchmark::State& state, const std::vector<std::vector<double>>& polys) {
  size_t i = 0, roots = 0;
  for (auto _ : state) {
    auto r = cellmate::real_roots(polys[i]);
    benchmark::DoNotOptimize(r);
    roots += r.ok() ? r->size() : 0;
    i = (i + 1) % polys.size();
  }
  state.counters["real_roots_per_call"] =
      benchmark::Counter(static_cast<double>(roots) / static_cast<double>(state.iterations()));
}

// The two fixed-storage finders (no allocation; the IK's), same inputs; rows of their own ("cellmate bench" pairs
// each row with one peer, and the peer of RealRoots/ is EigenSolver).
template <auto Finder>
void run_fixed(benchmark::State& state, const std::vector<std::vector<double>>& polys) {
  size_t i = 0, roots = 0;
  cellmate::RealRootsFixed out;
  const cellmate::PolynomialRootsOptions options;
  for (auto _ : state) {
    const cellmate::Status s = Finder(polys[i], options, out);
    benchmark::DoNotOptimize(out.roots.data());
    roots += s.ok() ? static_cast<size_t>(out.count) : 0;
    i = (i + 1) % polys.size();
  }
  state.counters["real_roots_per_call"] =
      benchmark::Counter(static_cast<double>(roots) / static_cast<double>(state.iterations()));
}
void BM_ChainDegree16(benchmark::State& state) {
  run_fixed<cellmate::find_real_roots_isolated>(state, from_random_roots(16, 1));
}
BENCHMARK(BM_ChainDegree16)->Name("RealRootsChain/degree16/cellmate");
void BM_BernsteinDegree16(benchmark::State& state) {
  run_fixed<cellmate::find_real_roots_bernstein>(state, from_random_roots(16, 1));
}
BENCHMARK(BM_BernsteinDegree16)->Name("RealRootsBernstein/degree16/cellmate");
void BM_ChainDegree16Gaussian(benchmark::State& state) {
  run_fixed<cellmate::find_real_roots_isolated>(state, random_coefficients(16, 2));
}
BENCHMARK(BM_ChainDegree16Gaussian)->Name("RealRootsChain/degree16_gaussian_coeffs/cellmate");
void BM_BernsteinDegree16Gaussian(benchmark::State& state) {
  run_fixed<cellmate::find_real_roots_bernstein>(state, random_coefficients(16, 2));
}
BENCHMARK(BM_BernsteinDegree16Gaussian)->Name("RealRootsBernstein/degree16_gaussian_coeffs/cellmate");

void BM_RealRootsDegree16(benchmark::State& state) { run_real_roots(state, from_random_roots(16, 1)); }
BENCHMARK(BM_RealRootsDegree16)->Name("RealRoots/degree16/cellmate");

void BM_RealRootsDegree16RandomCoefficients(benchmark::State& state) {
  run_real_roots(state, random_coefficients(16, 2));
}
BENCHMARK(BM_RealRootsDegree16RandomCoefficients)->Name("RealRoots/degree16_gaussian_coeffs/cellmate");

void BM_RealRootsDegree6(benchmark::State& state) { run_real_roots(state, from_random_roots(6, 3)); }
BENCHMARK(BM_RealRootsDegree6)->Name("RealRoots/degree6/cellmate");

// Peer: plain EigenSolver on the companion matrix (heap-allocated MatrixXd, Hessenberg reduction, no balancing).
void BM_EigenSolverCompanionDegree16(benchmark::State& state) {
  const auto polys = from_random_roots(16, 1);
  size_t i = 0;
  for (auto _ : state) {
    const std::vector<double>& c = polys[i];
    const int n = static_cast<int>(c.size()) - 1;
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
    for (int j = 0; j < n; ++j) a(0, j) = -c[static_cast<size_t>(n - 1 - j)] / c[static_cast<size_t>(n)];
    for (int k = 1; k < n; ++k) a(k, k - 1) = 1.0;
    Eigen::EigenSolver<Eigen::MatrixXd> es(a, /*computeEigenvectors=*/false);
    benchmark::DoNotOptimize(es.eigenvalues().data());
    i = (i + 1) % polys.size();
  }
}
// Same row as RealRoots/degree16: the peer column of `cellmate bench`.
BENCHMARK(BM_EigenSolverCompanionDegree16)->Name("RealRoots/degree16/EigenSolver");

}  // namespace
