// Result, Rng, Clock, atan2_pair and wrap_angle.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "cellmate/core/angles.hpp"
#include "cellmate/core/atan2_pair.hpp"
#include "cellmate/core/clock.hpp"
#include "cellmate/core/result.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/core/text.hpp"

using namespace cellmate;

TEST(Result, HoldsValueOrError) {
  Result<int> ok = 3;
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(*ok, 3);
  Result<int> bad = make_error(ErrorCode::kNotFound, "no such robot");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kNotFound);
  EXPECT_EQ(bad.error().message, "no such robot");
  EXPECT_STREQ(to_string(ErrorCode::kParseError), "parse error");
  Status s;
  EXPECT_TRUE(s.ok());
  Status f = make_error(ErrorCode::kInvalidModel, "x");
  EXPECT_FALSE(f.ok());
}

// The accessors are checked: a value of an error Result (or the error of a value) throws ResultError, a
// std::runtime_error whose what() is the error's message.
TEST(Result, UncheckedAccessThrowsTheErrorsMessage) {
  Result<std::string> bad = make_error(ErrorCode::kNotFound, "no such robot");
  try {
    (void)bad.value();
    FAIL() << "value() of an error returned";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "no such robot");
    const auto* re = dynamic_cast<const ResultError*>(&e);
    ASSERT_NE(re, nullptr);
    EXPECT_EQ(re->error().code, ErrorCode::kNotFound);
  }
  EXPECT_THROW((void)*bad, ResultError);
  EXPECT_THROW((void)bad->size(), ResultError);
  EXPECT_THROW((void)*std::move(bad), ResultError);
  const Result<std::string> good = std::string("panda");
  EXPECT_EQ(*good, "panda");
  EXPECT_EQ(good->size(), 5u);
  EXPECT_THROW((void)good.error(), ResultError);
  Result<std::string> movable = std::string("gen3_lite");
  const std::string taken = *std::move(movable);
  EXPECT_EQ(taken, "gen3_lite");
  const Status fine;
  EXPECT_THROW((void)fine.error(), ResultError);
}

TEST(Rng, SameSeedSameStreamDifferentSeedDifferentStream) {
  Rng a(123), b(123), c(124);
  for (int i = 0; i < 100; ++i) {
    const double x = a.uniform();
    EXPECT_EQ(x, b.uniform());
    EXPECT_GE(x, 0.0);
    EXPECT_LT(x, 1.0);
  }
  int same = 0;
  Rng a2(123);
  for (int i = 0; i < 100; ++i) same += a2.next_u64() == c.next_u64();
  EXPECT_EQ(same, 0);
}

TEST(Rng, StreamIsPinned) {
  // The mt19937_64 stream is specified by the C++ standard (10000th value of seed 5489 is
  // 9981545732273789042); pinning our first value guards determinism across builds.
  Rng r(5489);
  std::uint64_t v = 0;
  for (int i = 0; i < 10000; ++i) v = r.next_u64();
  EXPECT_EQ(v, 9981545732273789042ull);
}

TEST(Rng, NormalAndUniformIntHaveTheRightMoments) {
  Rng r(7);
  const int n = 200000;
  double s = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.normal(2.0, 3.0);
    s += x;
    s2 += x * x;
  }
  const double mean = s / n, var = s2 / n - mean * mean;
  EXPECT_NEAR(mean, 2.0, 0.05);  // 5 σ/√n ≈ 0.034
  EXPECT_NEAR(std::sqrt(var), 3.0, 0.03);
  std::set<std::int64_t> seen;
  for (int i = 0; i < 10000; ++i) {
    const auto k = r.uniform_int(-3, 3);
    EXPECT_GE(k, -3);
    EXPECT_LE(k, 3);
    seen.insert(k);
  }
  EXPECT_EQ(seen.size(), 7u);
}

TEST(Rng, XoshiroKnownAnswer) {
  // xoshiro256++ from state {1, 2, 3, 4}: the first output is rotl(1 + 4, 23) + 1 (the reference algorithm by hand).
  Xoshiro256 x = Xoshiro256::from_state(1, 2, 3, 4);
  EXPECT_EQ(x(), (5ull << 23) + 1ull);
  // Second: the state after one step is {7, 0, 2, rotl(6, 45)}, so rotl(7 + rotl(6, 45), 23) + 7.
  const std::uint64_t s3 = (6ull << 45) | (6ull >> 19);
  const std::uint64_t a = 7ull + s3;
  EXPECT_EQ(x(), ((a << 23) | (a >> 41)) + 7ull);
}

TEST(Rng, FastNormalIsGaussianAndItsOwnStream) {
  Rng r(7), r2(7), plain(7);
  const int n = 400000;
  double s = 0, s2 = 0, s4 = 0;
  int beyond3 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.fast_normal(2.0, 3.0);
    EXPECT_EQ(x, r2.fast_normal(2.0, 3.0));  // deterministic
    const double z = (x - 2.0) / 3.0;
    s += x, s2 += x * x, s4 += z * z * z * z;
    beyond3 += std::abs(z) > 3.0;
  }
  const double mean = s / n, var = s2 / n - mean * mean;
  EXPECT_NEAR(mean, 2.0, 0.025);  // 5 σ/√n ≈ 0.024
  EXPECT_NEAR(std::sqrt(var), 3.0, 0.02);
  EXPECT_NEAR(s4 / n, 3.0, 0.08);  // the normal's kurtosis; Var(z⁴) = 105 − 9 = 96, so 5 σ = 5 √(96 / n) ≈ 0.077
  // P(|z| > 3) = 0.0026998 for a normal; binomial σ over n draws ≈ 8.2e-5 (5 σ bound).
  EXPECT_NEAR(double(beyond3) / n, 0.0026998, 4.1e-4);
  // The fast stream leaves the mt19937_64 stream as it was.
  EXPECT_EQ(r.next_u64(), plain.next_u64());
  for (int i = 0; i < 1000; ++i) {
    const double u = r.fast_uniform();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
}

TEST(Rng, ImageNormalsAreGaussianTailsIncluded) {
  // The float ziggurat (Rng::image_normals) against the normal's moments and tail probabilities.
  Rng r(11), r2(11);
  const std::size_t n = 2000000;
  std::vector<float> z(n), z2(n);
  r.image_normals(z.data(), n);
  r2.image_normals(z2.data(), n);
  EXPECT_EQ(z, z2);  // deterministic
  double s = 0, s2 = 0, s4 = 0;
  int beyond2 = 0, beyond3 = 0, beyond4 = 0, positive = 0;
  for (float x : z) {
    s += x, s2 += double(x) * x, s4 += double(x) * x * x * x;
    beyond2 += std::abs(x) > 2.0f, beyond3 += std::abs(x) > 3.0f, beyond4 += std::abs(x) > 4.0f;
    positive += x > 0;
  }
  const double dn = double(n);
  EXPECT_NEAR(s / dn, 0.0, 0.0036);  // 5 σ/√n
  EXPECT_NEAR(s2 / dn, 1.0, 0.005);  // Var(z²) = 2: 5 √(2/n)
  EXPECT_NEAR(s4 / dn, 3.0, 0.035);  // Var(z⁴) = 96: 5 √(96/n)
  EXPECT_NEAR(positive / dn, 0.5, 0.0018);
  // P(|z| > 2) = 0.0455003, P(|z| > 3) = 0.0026998, P(|z| > 4) = 6.334e-5 (5 binomial σ each): the base layer's
  // tail beyond r = 3.44 is drawn too.
  EXPECT_NEAR(beyond2 / dn, 0.0455003, 5 * std::sqrt(0.0455 / dn));
  EXPECT_NEAR(beyond3 / dn, 0.0026998, 5 * std::sqrt(0.0027 / dn));
  EXPECT_NEAR(beyond4 / dn, 6.334e-5, 5 * std::sqrt(6.334e-5 / dn));
  // Scaled, and an odd count.
  std::vector<float> w(7);
  Rng r4(3), r5(3);
  r4.image_normals(w.data(), w.size(), 2.0f);
  std::vector<float> u(7);
  r5.image_normals(u.data(), u.size());
  for (std::size_t i = 0; i < 7; ++i) EXPECT_EQ(w[i], 2.0f * u[i]);
}

TEST(Rng, GeometricGapsHaveTheirMean) {
  // Dropouts as gaps: a pixel is one with probability p, so the gap before it has mean (1 − p) / p.
  Rng r(5);
  const double p = 0.005;
  const int n = 200000;
  double s = 0;
  for (int i = 0; i < n; ++i) s += double(r.fast_geometric(p));
  const double mean = (1 - p) / p, sd = std::sqrt(1 - p) / p;
  EXPECT_NEAR(s / n, mean, 5 * sd / std::sqrt(double(n)));
}

TEST(Rng, ForksAreIndependentAndDeterministic) {
  const Rng base(99);
  Rng f1 = base.fork(1), f1b = base.fork(1), f2 = base.fork(2);
  EXPECT_EQ(f1.next_u64(), f1b.next_u64());
  EXPECT_NE(f1.next_u64(), f2.next_u64());
}

TEST(Clock, SimClockAddsExactly) {
  SimClock c;
  for (int i = 0; i < 1000; ++i) c.advance(0.001);
  EXPECT_EQ(c.now_ns(), 1'000'000'000);
  EXPECT_DOUBLE_EQ(c.now(), 1.0);
  SteadyClock s;
  const auto t0 = s.now_ns();
  EXPECT_GE(s.now_ns(), t0);
}

TEST(Text, PrintableLineKeepsMessagesOnOneLine) {
  EXPECT_EQ(printable_line("robot 'a\nb'\t\x01"), "robot 'a?b'??");
  EXPECT_EQ(printable_line("\xc3\xa9"), "??");  // non-ASCII bytes too: terminals and logs stay clean
  EXPECT_EQ(printable_line(std::string(10, 'x'), 4), "xxxx...");
  EXPECT_EQ(printable_line("plain"), "plain");
}

// detail::atan2_pair (core/atan2_pair.hpp, the angles of the Gen3 lite IK) against std::atan2: random directions of
// every octant and scale, the octant and 0.66 boundaries, the axes and signed zeros.
TEST(Atan2Pair, MatchesStdAtan2) {
  Rng rng(5);
  double worst = 0.0;
  const auto check = [&](double y0, double x0, double y1, double x1) {
    double r0 = 0.0, r1 = 0.0;
    detail::atan2_pair(y0, x0, y1, x1, r0, r1);
    const double a0 = std::atan2(y0, x0), a1 = std::atan2(y1, x1);
    const double e0 = std::abs(r0 - a0), e1 = std::abs(r1 - a1);
    worst = std::max({worst, e0, e1});
    constexpr double kEps = std::numeric_limits<double>::epsilon();
    EXPECT_LE(e0, 3.0 * kEps * std::abs(a0)) << y0 << " " << x0;
    EXPECT_LE(e1, 3.0 * kEps * std::abs(a1)) << y1 << " " << x1;
    EXPECT_EQ(std::signbit(r0), std::signbit(std::atan2(y0, x0))) << y0 << " " << x0;
  };
  for (int i = 0; i < 200000; ++i) {
    const double a = rng.uniform(-M_PI, M_PI), b = rng.uniform(-M_PI, M_PI);
    const double s = std::exp(rng.uniform(-20.0, 20.0));
    check(s * std::sin(a), s * std::cos(a), std::sin(b), std::cos(b));
    const double t = rng.uniform(-3.0, 3.0);  // y/x near 1 and 0.66 as the unit vectors of the IK give them
    check(t, 1.0, -1.0, t);
  }
  for (double r : {0.66, std::nextafter(0.66, 1.0), std::nextafter(0.66, 0.0), 1.0, std::nextafter(1.0, 0.0)})
    for (double sy : {1.0, -1.0})
      for (double sx : {1.0, -1.0}) check(sy * r, sx, sy, sx * r);
  for (double y : {0.0, -0.0, 1.0, -1.0})
    for (double x : {0.0, -0.0, 1.0, -1.0}) {
      if (y == 0.0 && x == 0.0) continue;  // (±0, ±0): 0 here, std's signed values not needed by the IK
      check(y, x, x, y);
    }
  check(0.0, -0.0, -0.0, -1.0);  // ±π from the sign bits
  double r0 = 1.0, r1 = 1.0;
  detail::atan2_pair(0.0, 0.0, 0.0, 0.0, r0, r1);
  EXPECT_EQ(r0, 0.0);
  RecordProperty("worst_error", std::to_string(worst));
}

TEST(Angles, WrapAngleToMinusPiPi) {
  constexpr double kPi = 3.14159265358979323846;
  // In range: the angle itself, bit for bit; π stays, −π becomes π (the interval is (−π, π]).
  for (const double a : {0.0, -0.0, 1.0, -3.0, kPi, std::nextafter(-kPi, 0.0)}) EXPECT_EQ(wrap_angle(a), a);
  EXPECT_EQ(wrap_angle(-kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(1.5 * kPi), -0.5 * kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-2.5 * kPi), -0.5 * kPi);
  EXPECT_NEAR(angle_difference(0.1, 2 * kPi - 0.1), 0.2, 1e-15);
  // A few turns off: exact for |a| ≤ 4π (one subtraction, Sterbenz); far off: within rounding of std::remainder.
  Rng rng(11);
  for (int i = 0; i < 10000; ++i) {
    const double a = rng.uniform(-4 * kPi, 4 * kPi);
    const double w = wrap_angle(a);
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
    EXPECT_NEAR(w, std::remainder(a, 2 * kPi), 1e-12);
    const double big = rng.uniform(-1e4, 1e4);
    EXPECT_NEAR(std::sin(wrap_angle(big)), std::sin(big), 1e-9);
    EXPECT_LE(std::abs(wrap_angle(big)), kPi);
  }
  EXPECT_TRUE(std::isnan(wrap_angle(std::nan(""))));
  EXPECT_TRUE(std::isinf(wrap_angle(std::numeric_limits<double>::infinity())));
}
