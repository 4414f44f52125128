// cellmate/planning/arc_identification.hpp — identification of the taught arc of seed 004 §5.2 (L235–261):
// sphere fit of eq. (7), plane through its centre of eq. (8), the support frame F_S, the arc of eq. (9), the way
// poses I, P, O, C and the sequence of eq. (10); plus a generator of synthetic taught points (tremor, speed
// variation, off-plane wobble) for the tests and for the rzeppa_teach scenario.
//
// Contract. identify_arc(teaching) takes the end-effector positions recorded while the operator back-drives the arm
// (eq. (6), B frame, m) and the hand-guided start P_teach; it returns an ArcIdentification whose `result` is kOk or
// says why the teaching was refused (`reason`: one line with the measured figure against its threshold). It never
// throws and never returns NaN in a kOk result. validate_input() is its first stage (count, finite, spread,
// collinearity, planarity) and can be called alone. Offline code: it allocates (Ceres, the point list); not for a
// step().
//
// Choices the seed leaves open (seed 004 lines):
//  - Solver of eq. (7) (L245–247, "lsqnonlin"): Ceres Solver (Debian libceres-dev), the field's library for
//    nonlinear least squares (bundle adjustment, SLAM, calibration): automatic derivatives, Levenberg–Marquardt
//    with a trust region, robust and tested; our own 4-parameter LM would be ~60 lines but untested against
//    anything. Initial guess: the algebraic (linear, Kåsa) sphere fit |x|² = 2 x·c + k, R² = k + |c|². Note that
//    eq. (7) as printed — residual (|x − c|² − R²) — is exactly that linear problem reparametrised, so its global
//    minimum is the linear solution (SphereCost::kAlgebraic runs eq. (7) literally in Ceres and a test checks they
//    agree). The default, SphereCost::kGeometric, minimises Σ(|x − c| − R)², the maximum-likelihood fit under
//    isotropic Gaussian noise: the algebraic residual ≈ 2R·(distance) weighs far points more and biases R low on
//    partial arcs (measured in docs/rzeppa_identification.md).
//  - Points of one arc lie on a circle, and a circle lies on infinitely many spheres (centre anywhere on its axis):
//    eq. (7) is determined only by the taught points' excursion off the plane (the operator's hand does not stay in
//    it; the joint pivots about S in every direction). We refuse (kSphereUndetermined) a teaching whose least
//    principal RMS spread (the points' own best plane) is below min_offplane_sigmas × noise_sigma_m: then only the
//    noise places the centre along the circle's axis (measured: 2067 points of the paper's arc with σ = 0.5 mm and
//    no wobble give a centre 0.115 m off and R = 0.267 m, with a Gauss–Newton centre std of only 6 mm, which
//    looks determined and is not); or whose predicted centre standard deviation σ̂·sqrt(diag((JᵀJ)⁻¹))
//    (Gauss–Newton covariance at the solution) exceeds `max_centre_std_m`.
//  - Plane of eq. (8) (L249–253): as printed, Σ(a·x − 1)² subject to a·S = 1 equals Σ d_i² / (n·S)² (d_i the
//    distances to the plane, n·S its distance from B), so it prefers planes far from B's origin and cannot
//    represent one through it. Default PlaneFit::kOrthogonal: the plane through S minimising Σ d_i² (smallest
//    eigenvector of Σ(x−S)(x−S)ᵀ); PlaneFit::kSeedAlgebraic solves eq. (8) literally (its KKT system). Both are
//    reported (plane_abc is eq. (8)'s parameters of the chosen plane).
//  - P (L253): P_teach projected on the sphere, then on the plane, then pushed back to distance R from S (the
//    plane projection leaves the sphere; P must be on the circle for eq. (9) to pass through it).
//  - F_S (L253): Z along SP towards S; X = ± the plane normal "pointing to the right of the operator":
//    `operator_right_hint` (B frame) fixes the sign (X·hint > 0); with a zero hint, the normal's largest
//    component is made positive. Y = Z × X. Q = S + R·Y.
//  - ψ_m, ψ_M (L257, "manually tuned according to the setup"): options psi_open_rad (O) and psi_close_rad
//    (C); NaN takes the taught extremes (min ψ for O, max ψ for C). 0 (P) must lie between them.
//  - Eq. (9): p(ψ) = S + (P − S) cos ψ + (Q − S) sin ψ with the vectors in B (the printed ^S X_P are components
//    of S→P in B; with F_S's components eq. (9) would not pass through P).
//  - Orientation (L261): Z_E through S, Y_E tangent (direction of increasing ψ): B_R_E(ψ) = B_R_S · Rx(ψ), so
//    E coincides with F_S's orientation at P.
//  - I (L257): P − connect_length_m · Z_S (away from S, "decreasing ^S Z"), orientation of P.
//  - Sampling of eq. (10) (L257, "a desired sampling interval on ψ"): arc_step_rad on the arcs, line_step_m on
//    the segments I–P.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "cellmate/core/types.hpp"

namespace cellmate::planning {

enum class ArcFitResult : std::uint8_t {
  kOk,
  kTooFewPoints,        ///< fewer than 4 points (eq. (7) has 4 unknowns)
  kNonFinite,           ///< a NaN or Inf coordinate
  kClustered,           ///< the points stay near one spot (RMS spread below min_spread_m)
  kCollinear,           ///< the points lie along a line (second principal spread too small)
  kSphereUndetermined,  ///< centre std of eq. (7) above max_centre_std_m (points on one plane / too little arc)
  kBadRadius,           ///< R outside [min_radius_m, max_radius_m]
  kArcTooShort,         ///< taught ψ span below min_arc_span_rad
  kResidualTooLarge,    ///< radial RMS above max_residual_sigmas × noise_sigma_m: not one sphere
  kStartOffArc,         ///< P (ψ = 0) not between O and C, or P_teach not finite
  kSolverFailed,        ///< Ceres did not converge
  kInvalidOptions,      ///< an option is NaN, negative or inconsistent
};
const char* to_string(ArcFitResult r) noexcept;

enum class SphereCost : std::uint8_t {
  kGeometric,  ///< Σ(|x − c| − R)² (default; maximum likelihood)
  kAlgebraic,  ///< Σ(|x − c|² − R²)², eq. (7) as printed
};
enum class PlaneFit : std::uint8_t {
  kOrthogonal,     ///< plane through S minimising the squared distances (default)
  kSeedAlgebraic,  ///< eq. (8) as printed
};

struct ArcFitOptions {
  double noise_sigma_m = 0.002;           ///< expected noise σ of a taught point, per axis (tremor + measurement), m
  double max_residual_sigmas = 4.0;       ///< radial RMS residual allowed, in noise_sigma_m
  double min_spread_m = 0.02;             ///< RMS distance of the points from their centroid
  double min_second_spread_sigmas = 3.0;  ///< second principal RMS spread ≥ this × noise_sigma_m (else collinear)
  double min_arc_span_rad = 0.3;          ///< taught ψ span
  double max_centre_std_m = 0.01;         ///< predicted std of each centre coordinate
  double min_offplane_sigmas = 3.0;       ///< least principal RMS spread of the points ≥ this × noise_sigma_m
  double min_radius_m = 0.02;
  double max_radius_m = 2.0;
  SphereCost sphere_cost = SphereCost::kGeometric;
  PlaneFit plane_fit = PlaneFit::kOrthogonal;
  Vec3 operator_right_hint = Vec3::Zero();                          ///< B frame; X of F_S points along it
  double psi_open_rad = std::numeric_limits<double>::quiet_NaN();   ///< O; NaN: taught minimum
  double psi_close_rad = std::numeric_limits<double>::quiet_NaN();  ///< C; NaN: taught maximum
  double connect_length_m = 0.05;                                   ///< |IP|, the connecting segment of steps 1 and 3
  double arc_step_rad = 0.01;                                       ///< ψ sampling of eq. (10)
  double line_step_m = 0.005;                                       ///< sampling of the segments I–P
  int max_solver_iterations = 100;
};

struct ArcTeaching {
  std::vector<Vec3> B_t_E;  ///< eq. (6): taught end-effector positions, B frame, m
  Vec3 B_t_P_teach;         ///< the hand-guided start pose of step 2 (L239)
  ArcFitOptions options;
};

struct ArcIdentification {
  ArcFitResult result = ArcFitResult::kInvalidOptions;
  std::string reason;  ///< empty when kOk
  // Eq. (7).
  Vec3 B_t_S = Vec3::Zero();
  double radius_m = 0.0;
  Vec3 linear_centre = Vec3::Zero();  ///< the algebraic initial guess
  double linear_radius_m = 0.0;
  Vec4 std_centre_radius = Vec4::Zero();  ///< predicted std of (c_x, c_y, c_z, R), m
  double radial_rms_m = 0.0;              ///< RMS of |x − S| − R
  int solver_iterations = 0;
  // Eq. (8).
  Vec3 plane_normal = Vec3::Zero();  ///< unit, = X axis of F_S
  Vec3 plane_abc = Vec3::Zero();     ///< a, b, c of a·x = 1 (zero when the plane passes through B's origin)
  double plane_rms_m = 0.0;          ///< RMS distance of the points to the plane
  // Frames and way points.
  Iso3 B_T_S = Iso3::Identity();
  Vec3 B_t_P = Vec3::Zero(), B_t_Q = Vec3::Zero(), B_t_I = Vec3::Zero();
  double taught_psi_min = 0.0, taught_psi_max = 0.0;
  double psi_open = 0.0, psi_close = 0.0;  ///< ψ of O and C
  double amplitude_rad() const { return psi_close - psi_open; }
  int points = 0;
};

/// Count, finiteness, spread, collinearity and planarity of the taught points and the options' ranges.
ArcFitResult validate_input(const ArcTeaching& teaching, std::string* reason = nullptr);

/// The whole identification of §5.2 (see the header comment).
ArcIdentification identify_arc(const ArcTeaching& teaching);

/// Eq. (9): the point of the identified arc at ψ (B frame).
Vec3 arc_point(const ArcIdentification& arc, double psi);
/// The end-effector pose at ψ: position of eq. (9), Z_E through S, Y_E tangent (L261).
Iso3 arc_pose(const ArcIdentification& arc, double psi);

/// Eq. (10): I … P … O … P … C … P … I, with marks[k] the index of the k-th named way pose (I, P, O, P, C, P, I).
struct WaySequence {
  std::vector<Iso3> poses;
  std::array<int, 7> marks{};
};
/// The sampled sequence for a kOk identification (empty for another result).
WaySequence make_way_sequence(const ArcIdentification& arc, const ArcFitOptions& options);

/// Synthetic teaching (for tests and the rzeppa_teach scenario): the hand moves the end effector back and forth on
/// the sphere (S, R) along the great circle of normal `plane_normal` through P = S + R·p_direction, between
/// psi_min and psi_max, with
///  - speed variation: ψ follows a raised cosine per pass (slow at the turn-arounds) whose rate is modulated by
///    1 + speed_variation·sin(2π·0.4 Hz·t + φ) (φ random);
///  - off-plane wobble: an angle β(t) off the great circle, wobble_rad·(0.6 sin(2π 0.23 t + φ1) + 0.4 sin(2π 0.61 t
///    + φ2)) — the hand does not stay in the plane (this is what determines eq. (7), see above);
///  - tremor: a sinusoid per axis at tremor_frequency_hz (physiological tremor 8–12 Hz) of amplitude
///    tremor_amplitude_m, random phases;
///  - white noise σ = noise_sigma_m per axis (measurement).
/// Same parameters and seed, same points.
struct TeachingSimulation {
  Vec3 B_t_S = Vec3(-0.432, -0.421, 0.448);  ///< seed 004 L393 (§8.1)
  double radius_m = 0.241;                   ///< seed 004 L393
  Vec3 plane_normal = Vec3::UnitX();
  Vec3 p_direction = Vec3::UnitZ();  ///< S→P unit (made orthogonal to the normal)
  double psi_min = -0.85, psi_max = 0.85;
  int passes = 3;                 ///< one pass = one traversal min → max or max → min
  double mean_speed_m_s = 0.05;   ///< along the arc
  double speed_variation = 0.3;   ///< relative
  double sample_rate_hz = 100.0;  ///< recording rate
  double wobble_rad = 0.1;
  double tremor_amplitude_m = 0.0005;
  double tremor_frequency_hz = 9.0;
  double noise_sigma_m = 0.0005;
  std::uint64_t seed = 1;
};
/// The taught points and the (noisy) P_teach; teaching.options is left at its defaults. Parameters out of range
/// (non-positive speed, rate, passes or radius, psi_max <= psi_min, |speed_variation| >= 1, NaN) give no points.
ArcTeaching simulate_teaching(const TeachingSimulation& sim);

}  // namespace cellmate::planning
