// cellmate/core/rng.hpp — a seeded random number generator whose streams are the same on every
// platform and standard library (std::uniform_real_distribution and std::normal_distribution are
// implementation-defined, so they are not used: same scenario + same seed must give the same episode).
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>

namespace cellmate {

/// xoshiro256++ (Blackman & Vigna, "Scrambled linear pseudorandom number generators", 2021): a 64-bit generator
/// about 3× faster than std::mt19937_64, seeded by splitmix64. A UniformRandomBitGenerator.
class Xoshiro256 {
 public:
  using result_type = std::uint64_t;
  explicit Xoshiro256(std::uint64_t seed = 0) noexcept;
  /// The raw state (for known-answer tests; not all zero).
  static Xoshiro256 from_state(std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t d) noexcept {
    Xoshiro256 x;
    x.s_[0] = a, x.s_[1] = b, x.s_[2] = c, x.s_[3] = d;
    return x;
  }
  static constexpr result_type min() noexcept { return 0; }
  static constexpr result_type max() noexcept { return ~result_type(0); }
  result_type operator()() noexcept {
    const std::uint64_t r = rotl(s_[0] + s_[3], 23) + s_[0];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0], s_[3] ^= s_[1], s_[1] ^= s_[2], s_[0] ^= s_[3], s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) : engine_(seed), seed_(seed), fast_(seed ^ 0x6A09E667F3BCC909ull) {}

  std::uint64_t seed() const noexcept { return seed_; }
  /// The next raw 64-bit value.
  std::uint64_t next_u64() { return engine_(); }
  /// Uniform in [0, 1), 53 bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [lo, hi] (inclusive), unbiased (rejection sampling).
  std::int64_t uniform_int(std::int64_t lo, std::int64_t hi);
  /// Normal with the given mean and standard deviation (Box–Muller, both values used).
  double normal(double mean = 0.0, double stddev = 1.0);
  /// Bulk draws: a second stream, xoshiro256++ seeded from this seed, independent of the one above. fast_normal():
  /// the ziggurat of Boost.Random in double (header code, so the same on every platform, unlike
  /// std::normal_distribution), 1.2 ms per 640×480 frame of draws; image noise uses image_normals() below.
  double fast_uniform() noexcept { return static_cast<double>(fast_() >> 11) * 0x1.0p-53; }
  double fast_normal(double mean = 0.0, double stddev = 1.0);
  /// Per-pixel image noise: n standard normal deviates (float) times scale, at half fast_normal's cost: the
  /// ziggurat of Marsaglia & Tsang (2000, 128 layers) over the fast stream, two deviates per 64-bit draw (in each
  /// half, layer index and abscissa from separate bits, so they are not correlated as in the paper's RNOR); tables
  /// of 1.5 KB, which stay in L1 beside a frame's buffers. Decision: docs/cameras.md#image-noise.
  void image_normals(float* out, std::size_t n, float scale = 1.0f) noexcept;
  /// The number of pixels before the next one of probability p (a geometric draw from the fast stream, 0 when the
  /// next pixel is one; at most 2^62): dropouts over a frame in one draw per dropout instead of one per pixel.
  /// p in (0, 1).
  std::uint64_t fast_geometric(double p);
  /// The ziggurat's layers: k[i] the fast-path bound on |h|, w[i] the scale 2^-31 x_i, f[i] = exp(−x_i² / 2).
  struct Ziggurat {
    std::uint32_t k[128];
    float w[128], f[128];
  };
  static const Ziggurat kZig;
  /// An independent generator for a sub-stream (e.g. one per sensor), derived from this seed and `stream`.
  Rng fork(std::uint64_t stream) const;

 private:
  std::mt19937_64 engine_;
  std::uint64_t seed_;
  double spare_ = 0.0;
  bool has_spare_ = false;
  static float image_normal_slow(Xoshiro256& g, std::int32_t h, int i) noexcept;
  Xoshiro256 fast_;
};

}  // namespace cellmate
