// The taught-arc identification of seed 004 §5.2 (cellmate/planning/arc_identification.hpp): the paper's arc
// recovered from synthetic teaching at several noise levels, a campaign of random arcs, degenerate teachings refused
// with a reason, eq. (7) as printed equal to the linear fit, and the way poses of eqs. (9)–(10).
//
// Tolerances. For isotropic Gaussian noise σ per axis, the geometric residual r_i = |x_i − c| − R has std σ and the
// Gauss–Newton (Cramér–Rao) covariance of θ = (c, R) is σ² (JᵀJ)⁻¹ with J's rows g_i = (−(x_i − c)ᵀ/|x_i − c|, −1)
// at the true θ: JᵀJ grows like N, so each std is σ/√N times a factor of the arc's shape (≈1 on a full circle,
// larger on a partial arc and along the normal, which only the off-plane wobble determines). The bound of a
// coordinate is 5 of those std (a Gaussian exceeds 5σ with probability 6e-7) plus 2σ²/R for the estimator's
// second-order bias. For the plane normal (through the fitted S): each in-plane tilt component has std
// σ/sqrt(Σ(ρ_i·e)²), ρ_i = x_i − S, e the in-plane principal directions; the bound is 5·√2 times the larger of the
// two plus the tilt the noise-free teaching already has (the hand's wobble is not symmetric about the plane; that
// tilt is measured on the noise-free points and itself required below 0.02 rad).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include <Eigen/Eigenvalues>

#include "cellmate/core/rng.hpp"
#include "cellmate/planning/arc_identification.hpp"

using namespace cellmate;
using namespace cellmate::planning;

namespace {

// Seed 004 L393 (§8.1): R = 0.241 m, B_t_S = [−0.432 −0.421 0.448] m, amplitude ψ_M − ψ_m = 1.70 rad.
constexpr double kPaperRadius = 0.241;
const Vec3 kPaperCentre(-0.432, -0.421, 0.448);
constexpr double kPaperAmplitude = 1.70;

TeachingSimulation paper_teaching(double sigma, std::uint64_t seed) {
  TeachingSimulation s;
  s.B_t_S = kPaperCentre;
  s.radius_m = kPaperRadius;
  s.psi_min = -kPaperAmplitude / 2;  // P in the middle of the arc: our assumption (the seed gives the span only)
  s.psi_max = kPaperAmplitude / 2;
  s.plane_normal = Vec3(0.3, -0.2, 0.93).normalized();
  s.p_direction = Vec3(0.5, 0.5, 0.2);
  s.noise_sigma_m = sigma;
  s.tremor_amplitude_m = 0.0;
  s.wobble_rad = 0.15;  // the hand's excursion off the plane (what determines eq. (7)); RMS ≈ 18 mm at R = 0.241 m
  s.seed = seed;
  return s;
}

struct Bounds {
  Vec4 std_c_r;            // σ·sqrt(diag((JᵀJ)⁻¹)) at the truth
  double normal_std = 0;   // the larger in-plane tilt std
  double normal_bias = 0;  // tilt of the noise-free fit's plane
};

// The bounds for teaching `s` with per-axis noise sigma: from its noise-free points (same seed: same motion).
Bounds bounds_for(TeachingSimulation s, double sigma) {
  s.noise_sigma_m = 0.0;
  s.tremor_amplitude_m = 0.0;
  const ArcTeaching clean = simulate_teaching(s);
  Eigen::Matrix4d JtJ = Eigen::Matrix4d::Zero();
  Mat3 scatter = Mat3::Zero();
  for (const Vec3& x : clean.B_t_E) {
    const Vec3 d = x - s.B_t_S;
    Vec4 g;
    g.head<3>() = -d / d.norm();
    g[3] = -1;
    JtJ += g * g.transpose();
    scatter += d * d.transpose();
  }
  Bounds b;
  const Eigen::Matrix4d cov = JtJ.inverse();
  for (int i = 0; i < 4; ++i) b.std_c_r[i] = sigma * std::sqrt(cov(i, i));
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(scatter);  // ascending: [normal, in-plane small, in-plane large]
  b.normal_std = sigma / std::sqrt(eig.eigenvalues()[1]);
  ArcTeaching t = clean;
  t.options.noise_sigma_m = 1e-4;
  const ArcIdentification a = identify_arc(t);
  EXPECT_EQ(a.result, ArcFitResult::kOk) << a.reason;
  b.normal_bias = std::acos(std::min(1.0, std::abs(a.plane_normal.dot(s.plane_normal.normalized()))));
  return b;
}

double angle(const Vec3& a, const Vec3& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized()))));
}

}  // namespace

TEST(ArcIdentification, RecoversThePaperArcAtSeveralNoiseLevels) {
  for (const double sigma : {0.0002, 0.0005, 0.001, 0.002, 0.005}) {
    const TeachingSimulation s = paper_teaching(sigma, 11);
    ArcTeaching t = simulate_teaching(s);
    t.options.noise_sigma_m = sigma;
    const ArcIdentification a = identify_arc(t);
    ASSERT_EQ(a.result, ArcFitResult::kOk) << "sigma " << sigma << ": " << a.reason;
    const Bounds b = bounds_for(s, sigma);
    const double bias = 2 * sigma * sigma / kPaperRadius;
    for (int k = 0; k < 3; ++k)
      EXPECT_LE(std::abs(a.B_t_S[k] - kPaperCentre[k]), 5 * b.std_c_r[k] + bias) << "sigma " << sigma << " axis " << k;
    EXPECT_LE(std::abs(a.radius_m - kPaperRadius), 5 * b.std_c_r[3] + bias) << "sigma " << sigma;
    EXPECT_LT(b.normal_bias, 0.02);
    EXPECT_LE(angle(a.plane_normal, s.plane_normal), b.normal_bias + 5 * std::sqrt(2.0) * b.normal_std)
        << "sigma " << sigma;
    // The amplitude from the taught extremes: the extreme of the noisy samples near a turn-around is a few σ/R out.
    EXPECT_NEAR(a.amplitude_rad(), kPaperAmplitude, 0.005 + 8 * sigma / kPaperRadius) << "sigma " << sigma;
    // The fit's own predicted std agrees with the bound from the truth within a factor 2.
    EXPECT_LT(a.std_centre_radius[3], 2 * b.std_c_r[3]);
    EXPECT_GT(a.std_centre_radius[3], 0.5 * b.std_c_r[3]);
    EXPECT_NEAR(a.radial_rms_m, sigma, 0.1 * sigma);
  }
}

TEST(ArcIdentification, TremorAndSpeedVariationStayWithinTheirEffectiveNoiseBound) {
  // Tremor: a 9 Hz sinusoid of amplitude A per axis (variance A²/2), sampled at 100 Hz: counted as noise of
  // σ_eff² = σ² + A²/2 (its samples are nearly uncorrelated at this ratio); speed variation 50 %.
  TeachingSimulation s = paper_teaching(0.0005, 5);
  s.tremor_amplitude_m = 0.001;
  s.speed_variation = 0.5;
  ArcTeaching t = simulate_teaching(s);
  const double sigma_eff = std::sqrt(0.0005 * 0.0005 + 0.001 * 0.001 / 2);
  t.options.noise_sigma_m = sigma_eff;
  const ArcIdentification a = identify_arc(t);
  ASSERT_EQ(a.result, ArcFitResult::kOk) << a.reason;
  const Bounds b = bounds_for(s, sigma_eff);
  for (int k = 0; k < 3; ++k)
    EXPECT_LE(std::abs(a.B_t_S[k] - kPaperCentre[k]), 5 * b.std_c_r[k] + 2 * sigma_eff * sigma_eff / 0.241);
  EXPECT_LE(std::abs(a.radius_m - kPaperRadius), 5 * b.std_c_r[3] + 2 * sigma_eff * sigma_eff / 0.241);
}

TEST(ArcIdentification, RandomArcCampaign) {
  // 1000 random arcs (200 under the sanitizers): centre in a 1 m box, R in [0.15, 0.5] m, any plane, span in [1.0, 2.5]
  // rad, wobble in [0.05, 0.15] rad, speed variation in [0, 0.5], 50 Hz; white noise σ uniform in [0.2 mm, σ_max] with
  // σ_max the least of 3 mm, R·wobble/20 (the off-plane spread stays above 3σ, else the teaching is refused as planar)
  // and the half-arc's sagitta / 10 (else it is refused as collinear). Tolerance as above (5 std + 2σ²/R) on the centre
  // and R; the largest ratio error / std is printed.
  Rng rng(2026);
#if defined(__SANITIZE_ADDRESS__)
  const int trials = 200;  // sanitizers: 1000 took 17.7 s (2.1 s in Release, which runs all 1000)
#else
  const int trials = 1000;
#endif
  int ok = 0;
  double worst = 0.0;
  for (int trial = 0; trial < trials; ++trial) {
    TeachingSimulation s;
    s.B_t_S = Vec3(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(0.0, 1.0));
    s.radius_m = rng.uniform(0.15, 0.5);
    s.plane_normal = Vec3(rng.normal(), rng.normal(), rng.normal()).normalized();
    s.p_direction = Vec3(rng.normal(), rng.normal(), rng.normal());
    const double span = rng.uniform(1.0, 2.5), before = rng.uniform(0.2, 0.8);
    s.psi_min = -before * span;
    s.psi_max = (1 - before) * span;
    s.wobble_rad = rng.uniform(0.05, 0.15);
    const double sagitta = s.radius_m * (1 - std::cos(span / 2));
    const double sigma_max = std::min({0.003, s.radius_m * s.wobble_rad / 20, sagitta / 10});
    s.noise_sigma_m = rng.uniform(0.0002, std::max(0.0002, sigma_max));
    s.tremor_amplitude_m = 0.0;
    s.speed_variation = rng.uniform(0.0, 0.5);
    s.sample_rate_hz = 50;
    s.passes = 3;
    s.seed = 1000 + static_cast<std::uint64_t>(trial);
    ArcTeaching t = simulate_teaching(s);
    t.options.noise_sigma_m = s.noise_sigma_m;
    const ArcIdentification a = identify_arc(t);
    ASSERT_EQ(a.result, ArcFitResult::kOk) << "trial " << trial << ": " << a.reason;
    const Bounds b = bounds_for(s, s.noise_sigma_m);
    const double bias = 2 * s.noise_sigma_m * s.noise_sigma_m / s.radius_m;
    bool good = true;
    for (int k = 0; k < 4; ++k) {
      const double err = k < 3 ? std::abs(a.B_t_S[k] - s.B_t_S[k]) : std::abs(a.radius_m - s.radius_m);
      worst = std::max(worst, std::max(0.0, err - bias) / b.std_c_r[k]);
      good = good && err <= 5 * b.std_c_r[k] + bias;
    }
    EXPECT_TRUE(good) << "trial " << trial;
    ok += good;
  }
  std::printf("random arcs: %d of %d within 5 std + 2 sigma^2/R; largest (error - bias) / std %.2f\n", ok, trials,
              worst);
}

TEST(ArcIdentification, Eq7AsPrintedIsTheLinearFit) {
  TeachingSimulation s = paper_teaching(0.002, 3);
  ArcTeaching t = simulate_teaching(s);
  t.options.noise_sigma_m = 0.002;
  t.options.sphere_cost = SphereCost::kAlgebraic;
  const ArcIdentification a = identify_arc(t);
  ASSERT_EQ(a.result, ArcFitResult::kOk) << a.reason;
  EXPECT_LT((a.B_t_S - a.linear_centre).norm(), 1e-7);
  EXPECT_NEAR(a.radius_m, a.linear_radius_m, 1e-7);
}

TEST(ArcIdentification, GeometricFitHasLessRadiusBiasThanEq7AsPrinted) {
  // Over 20 teachings at σ = 5 mm the algebraic fit's mean radius error is a bias (≈ −σ²·const/R on a partial
  // arc), the geometric one's is not: measured figures in docs/rzeppa_identification.md.
  double alg = 0, geo = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    ArcTeaching t = simulate_teaching(paper_teaching(0.005, seed));
    t.options.noise_sigma_m = 0.005;
    const ArcIdentification g = identify_arc(t);
    ASSERT_EQ(g.result, ArcFitResult::kOk) << g.reason;
    alg += (g.linear_radius_m - kPaperRadius) / 20;
    geo += (g.radius_m - kPaperRadius) / 20;
  }
  std::printf("sigma 5 mm, 20 teachings: mean radius error algebraic %.5f m, geometric %.5f m\n", alg, geo);
  EXPECT_LT(alg, 0.0);
  EXPECT_LT(std::abs(geo), std::abs(alg) / 3);
}

TEST(ArcIdentification, Eq8AsPrintedIsCloseToTheOrthogonalPlane) {
  TeachingSimulation s = paper_teaching(0.001, 4);
  ArcTeaching t = simulate_teaching(s);
  t.options.noise_sigma_m = 0.001;
  const ArcIdentification o = identify_arc(t);
  t.options.plane_fit = PlaneFit::kSeedAlgebraic;
  const ArcIdentification e = identify_arc(t);
  ASSERT_EQ(o.result, ArcFitResult::kOk);
  ASSERT_EQ(e.result, ArcFitResult::kOk);
  // Eq. (8) weighs the same distances by 1 / (n·S)²: the two planes differ by the tilt the weighting gives the
  // hand's wobble (measured 0.02 rad here), both close to the true normal.
  std::printf("normal error: orthogonal %.4f rad, eq. (8) %.4f rad; between them %.4f rad\n",
              angle(o.plane_normal, s.plane_normal), angle(e.plane_normal, s.plane_normal),
              angle(o.plane_normal, e.plane_normal));
  EXPECT_LT(angle(o.plane_normal, s.plane_normal), 0.03);
  EXPECT_LT(angle(e.plane_normal, s.plane_normal), 0.03);
  EXPECT_NEAR(e.plane_abc.dot(e.B_t_S), 1.0, 1e-9);  // the constraint of eq. (8)
}

TEST(ArcIdentification, DegenerateTeachingIsRefusedWithAReason) {
  const auto expect = [](const ArcTeaching& t, ArcFitResult code, const char* what) {
    const ArcIdentification a = identify_arc(t);
    EXPECT_EQ(a.result, code) << what << ": " << to_string(a.result) << " — " << a.reason;
    EXPECT_FALSE(a.reason.empty()) << what;
    std::printf("%s: %s — %s\n", what, to_string(a.result), a.reason.c_str());
  };
  ArcTeaching t = simulate_teaching(paper_teaching(0.0005, 1));
  t.options.noise_sigma_m = 0.0005;
  {
    ArcTeaching few = t;
    few.B_t_E.resize(3);
    expect(few, ArcFitResult::kTooFewPoints, "3 points");
  }
  {
    ArcTeaching nan = t;
    nan.B_t_E[17].y() = std::nan("");
    expect(nan, ArcFitResult::kNonFinite, "a NaN point");
    nan.B_t_E[17].y() = INFINITY;
    expect(nan, ArcFitResult::kNonFinite, "an Inf point");
  }
  {
    ArcTeaching spot = t;
    Rng rng(5);
    for (Vec3& p : spot.B_t_E) p = Vec3(0.1, 0.2, 0.3) + 0.005 * Vec3(rng.normal(), rng.normal(), rng.normal());
    expect(spot, ArcFitResult::kClustered, "all points near one spot");
  }
  {
    ArcTeaching line = t;
    Rng rng(6);
    for (std::size_t i = 0; i < line.B_t_E.size(); ++i)
      line.B_t_E[i] = Vec3(0.3, 0.1, 0.2) * (static_cast<double>(i) / line.B_t_E.size()) +
                      0.0005 * Vec3(rng.normal(), rng.normal(), rng.normal());
    expect(line, ArcFitResult::kCollinear, "collinear points");
  }
  {
    TeachingSimulation s = paper_teaching(0.0005, 2);
    s.radius_m = 0.8;  // 0.2 rad of a 0.8 m radius: 0.16 m of arc, spread enough, arc too short
    s.psi_min = -0.1;
    s.psi_max = 0.1;
    ArcTeaching shortarc = simulate_teaching(s);
    shortarc.options.noise_sigma_m = 0.0005;
    const ArcIdentification a = identify_arc(shortarc);
    EXPECT_TRUE(a.result == ArcFitResult::kArcTooShort || a.result == ArcFitResult::kSphereUndetermined)
        << to_string(a.result) << " " << a.reason;
    EXPECT_FALSE(a.reason.empty());
    std::printf("0.2 rad arc: %s — %s\n", to_string(a.result), a.reason.c_str());
  }
  {
    TeachingSimulation s = paper_teaching(0.0005, 2);
    s.wobble_rad = 0.0;  // the hand stays in the plane: a circle lies on a family of spheres
    ArcTeaching planar = simulate_teaching(s);
    planar.options.noise_sigma_m = 0.0005;
    expect(planar, ArcFitResult::kSphereUndetermined, "points on one plane");
  }
  {
    ArcTeaching box = t;
    Rng rng(7);
    for (Vec3& p : box.B_t_E) p = Vec3(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2));
    box.B_t_P_teach = Vec3(0.2, 0, 0);
    expect(box, ArcFitResult::kResidualTooLarge, "points filling a box");
  }
  {
    ArcTeaching off = t;
    off.B_t_P_teach = kPaperCentre;
    expect(off, ArcFitResult::kStartOffArc, "P_teach at the centre");
  }
  {
    ArcTeaching bad = t;
    bad.options.noise_sigma_m = -1;
    expect(bad, ArcFitResult::kInvalidOptions, "negative noise sigma");
  }
}

TEST(ArcIdentification, WayPosesFollowEq9And10) {
  ArcTeaching t = simulate_teaching(paper_teaching(0.0005, 9));
  t.options.noise_sigma_m = 0.0005;
  t.options.psi_open_rad = -0.8;
  t.options.psi_close_rad = 0.9;
  t.options.connect_length_m = 0.06;
  t.options.operator_right_hint = Vec3(0.3, -0.2, 0.93);
  const ArcIdentification a = identify_arc(t);
  ASSERT_EQ(a.result, ArcFitResult::kOk) << a.reason;
  EXPECT_GT(a.plane_normal.dot(t.options.operator_right_hint), 0);  // X of F_S to the operator's right
  EXPECT_NEAR(a.amplitude_rad(), 1.7, 1e-12);
  const WaySequence w = make_way_sequence(a, t.options);
  ASSERT_FALSE(w.poses.empty());
  for (int k = 1; k < 7; ++k) EXPECT_GT(w.marks[k], w.marks[k - 1]);
  EXPECT_EQ(w.marks[6], static_cast<int>(w.poses.size()) - 1);
  const Vec3 S = a.B_t_S;
  const auto at = [&w](int mark) { return w.poses[static_cast<std::size_t>(w.marks[static_cast<std::size_t>(mark)])]; };
  EXPECT_LT((at(0).translation() - a.B_t_I).norm(), 1e-12);
  EXPECT_NEAR((at(1).translation() - at(0).translation()).norm(), 0.06, 1e-12);
  EXPECT_LT((at(1).translation() - a.B_t_P).norm(), 1e-12);
  EXPECT_LT((at(2).translation() - arc_point(a, -0.8)).norm(), 1e-12);
  EXPECT_LT((at(4).translation() - arc_point(a, 0.9)).norm(), 1e-12);
  EXPECT_LT((at(3).translation() - a.B_t_P).norm(), 1e-12);
  EXPECT_LT((at(5).translation() - a.B_t_P).norm(), 1e-12);
  EXPECT_LT((at(6).translation() - a.B_t_I).norm(), 1e-12);
  for (std::size_t i = 0; i < w.poses.size(); ++i) {
    const Iso3& T = w.poses[i];
    const Vec3 Z = T.linear().col(2), Y = T.linear().col(1);
    const Vec3 toS = S - T.translation();
    EXPECT_LT(toS.normalized().cross(Z).norm(), 1e-9) << i;  // Z_E through S
    EXPECT_GT(toS.dot(Z), 0) << i;
    EXPECT_LT(std::abs(Y.dot(a.plane_normal)), 1e-9) << i;  // Y_E in the plane ...
    EXPECT_LT(std::abs(Y.dot(toS)), 1e-9) << i;             // ... and orthogonal to the radius: tangent
    if (i > 0) {
      EXPECT_LE((T.translation() - w.poses[i - 1].translation()).norm(), std::max(0.005, a.radius_m * 0.01) + 1e-9)
          << i;
    }
  }
  // At P the end effector has F_S's orientation.
  EXPECT_LT((at(1).linear() - a.B_T_S.linear()).norm(), 1e-12);
  // Eq. (9) stays on the sphere and in the plane.
  for (double psi = -0.8; psi <= 0.9; psi += 0.1) {
    EXPECT_NEAR((arc_point(a, psi) - S).norm(), a.radius_m, 1e-12);
    EXPECT_NEAR((arc_point(a, psi) - S).dot(a.plane_normal), 0.0, 1e-12);
  }
}

TEST(ArcIdentification, SyntheticTeachingIsDeterministicAndRefusesBadParameters) {
  const TeachingSimulation s = paper_teaching(0.001, 8);
  const ArcTeaching a = simulate_teaching(s), b = simulate_teaching(s);
  ASSERT_EQ(a.B_t_E.size(), b.B_t_E.size());
  for (std::size_t i = 0; i < a.B_t_E.size(); ++i) EXPECT_EQ(a.B_t_E[i], b.B_t_E[i]);
  TeachingSimulation c = s;
  c.seed = 9;
  EXPECT_NE(simulate_teaching(c).B_t_E[10], a.B_t_E[10]);
  for (int k = 0; k < 4; ++k) {
    TeachingSimulation bad = s;
    if (k == 0) bad.mean_speed_m_s = 0;
    if (k == 1) bad.psi_max = bad.psi_min;
    if (k == 2) bad.speed_variation = 1.5;
    if (k == 3) bad.noise_sigma_m = std::nan("");
    EXPECT_TRUE(simulate_teaching(bad).B_t_E.empty()) << k;
  }
}
