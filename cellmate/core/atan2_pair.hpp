// cellmate/core/atan2_pair.hpp — two atan2 at once (SSE2, the x86-64 baseline), for the angles of the analytic IK.
#pragma once

#include <emmintrin.h>

namespace cellmate::detail {

/// atan2(y0, x0) and atan2(y1, x1) in one pass (SSE2: two lanes, no branches), for the angles of the Gen3 lite IK's
/// back substitution (glibc's atan2 was 12% of the solve, measured: five calls per candidate with unpredictable
/// branches). Cephes' atan (S. L. Moshier): the octant by |y| ≶ |x| (t = min/max ∈ [0, 1]), t > 0.66 mapped to (t −
/// 1)/(t + 1) around π/4 (one division for both), atan t' = t' + t'³ P(t'²)/Q(t'²) with Cephes' degree 4/5 rational
/// (relative error ≤ 2.2e-16 on that range), then π/2 − r, π − r and the sign of y as for std::atan2 (x with its sign
/// bit: atan2(±0, −0) = ±π). Within 3ε·|atan2| of std::atan2 (tests/core: Atan2Pair.MatchesStdAtan2; measured
/// worst 4.4e-16 rad over 2·10⁷ unit directions); every use here is an angle that the polish then corrects to 1e-10, or
/// one that is compared to 1e-9 or 1e-6. (0, 0) gives 0.
inline void atan2_pair(double y0, double x0, double y1, double x1, double& r0, double& r1) noexcept {
  constexpr double kP[5] = {-8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1,
                            -1.228866684490136173410e2, -6.485021904942025371773e1};
  constexpr double kQ[5] = {2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
                            4.853903996359136964868e2, 1.945506571482613964425e2};
  constexpr double kPi = 3.14159265358979323846, kPio2 = 1.57079632679489661923, kPio4 = 7.85398163397448309616e-1;
  constexpr double kMoreBits = 6.123233995736765886130e-17;  // π/2 − double(π/2)
  const __m128d y = _mm_set_pd(y1, y0), x = _mm_set_pd(x1, x0);
  const __m128d sign = _mm_set1_pd(-0.0);
  const __m128d ax = _mm_andnot_pd(sign, x), ay = _mm_andnot_pd(sign, y);
  const __m128d swap = _mm_cmpgt_pd(ay, ax);
  const __m128d n = _mm_min_pd(ax, ay), m = _mm_max_pd(ax, ay);
  const __m128d big = _mm_cmpgt_pd(n, _mm_mul_pd(_mm_set1_pd(0.66), m));
  const auto blend = [](__m128d mask, __m128d a, __m128d b) {
    return _mm_or_pd(_mm_and_pd(mask, a), _mm_andnot_pd(mask, b));
  };
  const __m128d num = blend(big, _mm_sub_pd(n, m), n);
  __m128d den = blend(big, _mm_add_pd(n, m), m);
  den = blend(_mm_cmpeq_pd(den, _mm_setzero_pd()), _mm_set1_pd(1.0), den);
  const __m128d t = _mm_div_pd(num, den), z = _mm_mul_pd(t, t);
  __m128d P = _mm_set1_pd(kP[0]), Q = _mm_add_pd(z, _mm_set1_pd(kQ[0]));
  for (int k = 1; k < 5; ++k) {
    P = _mm_add_pd(_mm_mul_pd(P, z), _mm_set1_pd(kP[k]));
    Q = _mm_add_pd(_mm_mul_pd(Q, z), _mm_set1_pd(kQ[k]));
  }
  const __m128d zr = _mm_div_pd(_mm_mul_pd(z, P), Q);
  __m128d r = _mm_add_pd(_mm_mul_pd(t, zr), t);
  r = _mm_add_pd(blend(big, _mm_set1_pd(kPio4), _mm_setzero_pd()),
                 _mm_add_pd(r, blend(big, _mm_set1_pd(0.5 * kMoreBits), _mm_setzero_pd())));
  r = blend(swap, _mm_add_pd(_mm_sub_pd(_mm_set1_pd(kPio2), r), _mm_set1_pd(kMoreBits)), r);
  const __m128d xneg = _mm_castsi128_pd(_mm_shuffle_epi32(_mm_srai_epi32(_mm_castpd_si128(x), 31), 0xF5));
  r = blend(xneg, _mm_add_pd(_mm_sub_pd(_mm_set1_pd(kPi), r), _mm_set1_pd(2.0 * kMoreBits)), r);
  r = _mm_or_pd(r, _mm_and_pd(sign, y));
  r0 = _mm_cvtsd_f64(r);
  r1 = _mm_cvtsd_f64(_mm_unpackhi_pd(r, r));
}

}  // namespace cellmate::detail
