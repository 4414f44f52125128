#include "cellmate/core/rng.hpp"

#include <boost/random/normal_distribution.hpp>
#include <cmath>
#include <numbers>

namespace cellmate {

Xoshiro256::Xoshiro256(std::uint64_t seed) noexcept {
  for (std::uint64_t& w : s_) {  // splitmix64, as the authors recommend for seeding
    std::uint64_t z = (seed += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    w = z ^ (z >> 31);
  }
}

std::int64_t Rng::uniform_int(std::int64_t lo, std::int64_t hi) {
  if (hi <= lo) return lo;
  const std::uint64_t range = static_cast<std::uint64_t>(hi) - static_cast<std::uint64_t>(lo) + 1u;
  if (range == 0) return static_cast<std::int64_t>(engine_());  // the full 64-bit range
  const std::uint64_t limit = UINT64_MAX - UINT64_MAX % range;
  std::uint64_t x;
  do {
    x = engine_();
  } while (x >= limit);
  return lo + static_cast<std::int64_t>(x % range);
}

double Rng::normal(double mean, double stddev) {
  if (has_spare_) {
    has_spare_ = false;
    return mean + stddev * spare_;
  }
  double u1;
  do {
    u1 = uniform();
  } while (u1 <= 0.0);
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double a = 2.0 * std::numbers::pi * u2;
  spare_ = r * std::sin(a);
  has_spare_ = true;
  return mean + stddev * r * std::cos(a);
}

double Rng::fast_normal(double mean, double stddev) {
  // Boost's normal_distribution is the ziggurat (Marsaglia & Tsang 2000) and keeps no state between draws.
  return boost::random::normal_distribution<double>(mean, stddev)(fast_);
}

namespace {
// Marsaglia & Tsang (2000), "The Ziggurat Method for Generating Random Variables", J. Stat. Software 5(8):
// 128 layers of equal area v under exp(−x²/2), the base layer reaching r (its tail beyond r drawn exactly).
constexpr double kZigR = 3.442619855899, kZigV = 9.91256303526217e-3;

Rng::Ziggurat make_ziggurat() {
  Rng::Ziggurat z{};
  const double m = 2147483648.0;  // 2^31
  double d = kZigR, t = kZigR;
  const double q = kZigV / std::exp(-0.5 * d * d);
  z.k[0] = std::uint32_t((d / q) * m);
  z.k[1] = 0;
  z.w[0] = float(q / m), z.w[127] = float(d / m);
  z.f[0] = 1.0f, z.f[127] = float(std::exp(-0.5 * d * d));
  for (int i = 126; i >= 1; --i) {
    d = std::sqrt(-2.0 * std::log(kZigV / d + std::exp(-0.5 * d * d)));
    z.k[i + 1] = std::uint32_t((d / t) * m);
    t = d;
    z.f[i] = float(std::exp(-0.5 * d * d));
    z.w[i] = float(d / m);
  }
  return z;
}
}  // namespace

const Rng::Ziggurat Rng::kZig = make_ziggurat();

namespace {
// The fast path: |h| inside layer i's rectangle, wholly under the curve.
bool zig_fast(std::int32_t h, int i) noexcept { return std::uint32_t(h < 0 ? -std::int64_t(h) : h) < Rng::kZig.k[i]; }
}  // namespace

void Rng::image_normals(float* out, std::size_t n, float scale) noexcept {
  // Two deviates per 64-bit draw: in each 32-bit half, bits 0–6 pick the layer and bits 7–31 (sign and 24 bits,
  // a float's precision) are the abscissa, so the two never share a bit.
  Xoshiro256 g = fast_;
  auto one = [&g](std::uint32_t half) {
    const int i = int(half & 127u);
    const std::int32_t h = std::int32_t(half & ~127u);
    return zig_fast(h, i) ? float(h) * kZig.w[i] : image_normal_slow(g, h, i);
  };
  std::size_t j = 0;
  for (; j + 1 < n; j += 2) {
    const std::uint64_t r = g();
    out[j] = scale * one(std::uint32_t(r));
    out[j + 1] = scale * one(std::uint32_t(r >> 32));
  }
  if (j < n) out[j] = scale * one(std::uint32_t(g()));
  fast_ = g;
}

float Rng::image_normal_slow(Xoshiro256& g, std::int32_t h, int i) noexcept {
  auto uniform = [&g] { return static_cast<double>(g() >> 11) * 0x1.0p-53; };
  for (;;) {
    const float x = float(h) * kZig.w[i];
    if (i == 0) {  // the tail beyond r, by Marsaglia's exponential method
      double xt, y;
      do {
        xt = -std::log(1.0 - uniform()) / kZigR;
        y = -std::log(1.0 - uniform());
      } while (y + y < xt * xt);
      return float(h > 0 ? kZigR + xt : -kZigR - xt);
    }
    // The wedge between layers i and i − 1: accept under the curve.
    if (kZig.f[i] + float(uniform()) * (kZig.f[i - 1] - kZig.f[i]) < std::exp(-0.5f * x * x)) return x;
    const std::uint64_t r = g();
    i = int(r & 127u);
    h = std::int32_t(std::uint32_t(r >> 32));
    if (zig_fast(h, i)) return float(h) * kZig.w[i];
  }
}

std::uint64_t Rng::fast_geometric(double p) {
  // Inversion: floor(ln U / ln(1 − p)) with U in (0, 1].
  const double u = 1.0 - fast_uniform();
  const double k = std::floor(std::log(u) / std::log1p(-p));
  return k < 0x1.0p62 ? std::uint64_t(k) : (std::uint64_t(1) << 62);  // no wrap when added to an index
}

Rng Rng::fork(std::uint64_t stream) const {
  // splitmix64 of (seed, stream): well-separated seeds for sub-streams.
  std::uint64_t z = seed_ + 0x9E3779B97F4A7C15ull * (stream + 1u);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return Rng(z);
}

}  // namespace cellmate
