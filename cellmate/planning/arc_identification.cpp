// cellmate/planning/arc_identification.cpp — see arc_identification.hpp.
#include "cellmate/planning/arc_identification.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "cellmate/core/rng.hpp"

namespace cellmate::planning {

namespace {

constexpr double kTwoPi = 6.283185307179586;

std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

ArcFitResult fail(std::string* reason, ArcFitResult r, std::string text) {
  if (reason) *reason = std::move(text);
  return r;
}

bool finite(const Vec3& v) { return v.allFinite(); }

// Residual of one point, in coordinates centred on the points' centroid (better conditioned).
struct GeometricResidual {
  Vec3 x;
  template <typename T>
  bool operator()(const T* c, const T* r, T* residual) const {
    const T dx = T(x[0]) - c[0], dy = T(x[1]) - c[1], dz = T(x[2]) - c[2];
    residual[0] = ceres::sqrt(dx * dx + dy * dy + dz * dz) - r[0];
    return true;
  }
};
struct AlgebraicResidual {  // eq. (7) as printed
  Vec3 x;
  template <typename T>
  bool operator()(const T* c, const T* r, T* residual) const {
    const T dx = T(x[0]) - c[0], dy = T(x[1]) - c[1], dz = T(x[2]) - c[2];
    residual[0] = dx * dx + dy * dy + dz * dz - r[0] * r[0];
    return true;
  }
};

}  // namespace

const char* to_string(ArcFitResult r) noexcept {
  switch (r) {
    case ArcFitResult::kOk:
      return "ok";
    case ArcFitResult::kTooFewPoints:
      return "too few points";
    case ArcFitResult::kNonFinite:
      return "non-finite point";
    case ArcFitResult::kClustered:
      return "points clustered";
    case ArcFitResult::kCollinear:
      return "points collinear";
    case ArcFitResult::kSphereUndetermined:
      return "sphere undetermined";
    case ArcFitResult::kBadRadius:
      return "radius out of range";
    case ArcFitResult::kArcTooShort:
      return "arc too short";
    case ArcFitResult::kResidualTooLarge:
      return "residual too large";
    case ArcFitResult::kStartOffArc:
      return "start off the arc";
    case ArcFitResult::kSolverFailed:
      return "solver failed";
    case ArcFitResult::kInvalidOptions:
      return "invalid options";
  }
  return "unknown";
}

ArcFitResult validate_input(const ArcTeaching& t, std::string* reason) {
  const ArcFitOptions& o = t.options;
  const auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!pos(o.noise_sigma_m) || !pos(o.max_residual_sigmas) || !pos(o.min_spread_m) || !(o.min_offplane_sigmas >= 0) ||
      !pos(o.min_second_spread_sigmas) || !(o.min_arc_span_rad >= 0.0) || !pos(o.max_centre_std_m) ||
      !pos(o.min_radius_m) || !(o.max_radius_m > o.min_radius_m) || !std::isfinite(o.max_radius_m) ||
      !(o.connect_length_m >= 0.0) || !std::isfinite(o.connect_length_m) || !pos(o.arc_step_rad) ||
      !pos(o.line_step_m) || o.max_solver_iterations < 1 || !o.operator_right_hint.allFinite() ||
      std::isinf(o.psi_open_rad) || std::isinf(o.psi_close_rad))
    return fail(reason, ArcFitResult::kInvalidOptions,
                "arc identification options: a threshold is NaN, Inf, non-positive or max_radius_m <= min_radius_m");
  const std::size_t n = t.B_t_E.size();
  if (n < 4)
    return fail(reason, ArcFitResult::kTooFewPoints,
                fmt("%.0f taught points: the sphere of eq. (7) has 4 unknowns (need >= 4)", static_cast<double>(n)));
  for (std::size_t i = 0; i < n; ++i)
    if (!finite(t.B_t_E[i]))
      return fail(reason, ArcFitResult::kNonFinite,
                  fmt("taught point %.0f is not finite (NaN or Inf)", static_cast<double>(i)));
  if (!finite(t.B_t_P_teach)) return fail(reason, ArcFitResult::kStartOffArc, "P_teach is not finite");
  Vec3 mean = Vec3::Zero();
  for (const Vec3& p : t.B_t_E) mean += p;
  mean /= static_cast<double>(n);
  Mat3 cov = Mat3::Zero();
  for (const Vec3& p : t.B_t_E) cov += (p - mean) * (p - mean).transpose();
  cov /= static_cast<double>(n);
  const double spread = std::sqrt(cov.trace());
  if (spread < o.min_spread_m)
    return fail(
        reason, ArcFitResult::kClustered,
        fmt("the taught points stay near one spot: RMS spread %.4f m < min_spread_m %.4f m", spread, o.min_spread_m));
  const Eigen::SelfAdjointEigenSolver<Mat3> eig(cov);  // ascending eigenvalues
  const double second = std::sqrt(std::max(0.0, eig.eigenvalues()[1]));
  if (second < o.min_second_spread_sigmas * o.noise_sigma_m)
    return fail(reason, ArcFitResult::kCollinear,
                fmt("the taught points lie along a line: second principal spread %.5f m < %.5f m "
                    "(min_second_spread_sigmas x noise_sigma_m)",
                    second, o.min_second_spread_sigmas * o.noise_sigma_m));
  const double least = std::sqrt(std::max(0.0, eig.eigenvalues()[0]));
  if (least < o.min_offplane_sigmas * o.noise_sigma_m)
    return fail(reason, ArcFitResult::kSphereUndetermined,
                fmt("the sphere of eq. (7) is not determined: the taught points lie on one plane (least principal "
                    "spread %.5f m < %.5f m, min_offplane_sigmas x noise_sigma_m); a circle lies on a family of "
                    "spheres",
                    least, o.min_offplane_sigmas * o.noise_sigma_m));
  if (reason) reason->clear();
  return ArcFitResult::kOk;
}

ArcIdentification identify_arc(const ArcTeaching& t) {
  ArcIdentification out;
  out.points = static_cast<int>(t.B_t_E.size());
  out.result = validate_input(t, &out.reason);
  if (out.result != ArcFitResult::kOk) return out;
  const ArcFitOptions& o = t.options;
  const std::size_t n = t.B_t_E.size();
  const double nd = static_cast<double>(n);
  const auto refuse = [&out](ArcFitResult r, std::string why) {
    out.result = r;
    out.reason = std::move(why);
    return out;
  };

  Vec3 mean = Vec3::Zero();
  for (const Vec3& p : t.B_t_E) mean += p;
  mean /= nd;

  // Initial guess: the linear (algebraic) fit |y|² = 2 y·c + k in centred coordinates y = x − mean.
  Eigen::Matrix4d AtA = Eigen::Matrix4d::Zero();
  Vec4 Atb = Vec4::Zero();
  for (const Vec3& p : t.B_t_E) {
    const Vec3 y = p - mean;
    const Vec4 row(2 * y.x(), 2 * y.y(), 2 * y.z(), 1.0);
    AtA += row * row.transpose();
    Atb += row * y.squaredNorm();
  }
  const Vec4 lin = AtA.ldlt().solve(Atb);
  const Vec3 c_lin = lin.head<3>();
  const double r2_lin = lin[3] + c_lin.squaredNorm();
  if (!lin.allFinite() || !(r2_lin > 0.0))
    return refuse(ArcFitResult::kSphereUndetermined,
                  "the sphere of eq. (7) is not determined: the linear fit is singular (points on one plane?)");
  out.linear_centre = c_lin + mean;
  out.linear_radius_m = std::sqrt(r2_lin);

  // Eq. (7) refined with Ceres.
  double c[3] = {c_lin.x(), c_lin.y(), c_lin.z()};
  double r[1] = {out.linear_radius_m};
  ceres::Problem problem;
  for (const Vec3& p : t.B_t_E) {
    if (o.sphere_cost == SphereCost::kGeometric)
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<GeometricResidual, 1, 3, 1>(new GeometricResidual{p - mean}), nullptr, c, r);
    else
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<AlgebraicResidual, 1, 3, 1>(new AlgebraicResidual{p - mean}), nullptr, c, r);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_solver_iterations;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.num_threads = 1;  // determinism
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out.solver_iterations = static_cast<int>(summary.iterations.size());
  const Vec3 cc(c[0], c[1], c[2]);
  const double R = std::abs(r[0]);
  if (!summary.IsSolutionUsable() || !cc.allFinite() || !std::isfinite(R))
    return refuse(ArcFitResult::kSolverFailed, "Ceres: " + summary.message);
  out.B_t_S = cc + mean;
  out.radius_m = R;

  // Residual and the Gauss–Newton covariance of (c, R) for the geometric residual.
  Eigen::Matrix4d JtJ = Eigen::Matrix4d::Zero();
  double ss = 0.0;
  for (const Vec3& p : t.B_t_E) {
    const Vec3 d = p - out.B_t_S;
    const double dn = d.norm();
    const double e = dn - R;
    ss += e * e;
    Vec4 g;
    g.head<3>() = dn > 0 ? Vec3(-d / dn) : Vec3::Zero();
    g[3] = -1.0;
    JtJ += g * g.transpose();
  }
  out.radial_rms_m = std::sqrt(ss / nd);
  const double sigma_hat = std::sqrt(ss / std::max(1.0, nd - 4.0));
  const Eigen::FullPivLU<Eigen::Matrix4d> lu(JtJ);
  if (!lu.isInvertible())
    return refuse(ArcFitResult::kSphereUndetermined, "the sphere of eq. (7) is not determined: JᵀJ is singular");
  const Eigen::Matrix4d cov = lu.inverse() * sigma_hat * sigma_hat;
  for (int i = 0; i < 4; ++i) out.std_centre_radius[i] = std::sqrt(std::max(0.0, cov(i, i)));

  if (R < o.min_radius_m || R > o.max_radius_m)
    return refuse(ArcFitResult::kBadRadius,
                  fmt("identified radius %.4f m outside [%.3f, %.3f] m", R, o.min_radius_m, o.max_radius_m));
  const double centre_std = out.std_centre_radius.head<3>().maxCoeff();
  if (!(centre_std <= o.max_centre_std_m))
    return refuse(ArcFitResult::kSphereUndetermined,
                  fmt("the sphere of eq. (7) is not determined by these points: centre std %.4f m > "
                      "max_centre_std_m %.4f m (points too close to one plane, or too little arc)",
                      centre_std, o.max_centre_std_m));

  // Eq. (8): the plane through S.
  Mat3 scatter = Mat3::Zero();
  for (const Vec3& p : t.B_t_E) scatter += (p - out.B_t_S) * (p - out.B_t_S).transpose();
  Vec3 normal;
  if (o.plane_fit == PlaneFit::kOrthogonal) {
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(scatter);
    normal = eig.eigenvectors().col(0);
  } else {
    // min Σ(a·x − 1)² s.t. a·S = 1: [2XᵀX S; Sᵀ 0][a; μ] = [2Xᵀ1; 1].
    Eigen::Matrix4d K = Eigen::Matrix4d::Zero();
    Vec4 rhs = Vec4::Zero();
    for (const Vec3& p : t.B_t_E) {
      K.topLeftCorner<3, 3>() += 2.0 * p * p.transpose();
      rhs.head<3>() += 2.0 * p;
    }
    K.block<3, 1>(0, 3) = out.B_t_S;
    K.block<1, 3>(3, 0) = out.B_t_S.transpose();
    rhs[3] = 1.0;
    const Vec4 sol = K.fullPivLu().solve(rhs);
    if (!sol.allFinite() || sol.head<3>().norm() < 1e-12)
      return refuse(ArcFitResult::kSphereUndetermined, "eq. (8) is singular (the plane passes through B's origin)");
    normal = sol.head<3>().normalized();
  }
  const Vec3& hint = o.operator_right_hint;
  if (hint.norm() > 0) {
    if (normal.dot(hint) < 0) normal = -normal;
  } else {
    int k = 0;
    normal.cwiseAbs().maxCoeff(&k);
    if (normal[k] < 0) normal = -normal;
  }
  out.plane_normal = normal;
  const double dS = normal.dot(out.B_t_S);
  out.plane_abc = std::abs(dS) > 1e-9 ? Vec3(normal / dS) : Vec3::Zero();
  double pss = 0.0;
  for (const Vec3& p : t.B_t_E) pss += std::pow(normal.dot(p - out.B_t_S), 2);
  out.plane_rms_m = std::sqrt(pss / nd);

  // P: P_teach on the sphere, then on the plane, then back at distance R.
  Vec3 v = t.B_t_P_teach - out.B_t_S;
  if (std::abs(v.norm() - R) > 0.5 * R)
    return refuse(ArcFitResult::kStartOffArc,
                  fmt("P_teach is %.4f m from S, not on the identified sphere of radius %.4f m", v.norm(), R));
  v = v.normalized() * R;
  v -= normal * normal.dot(v);
  if (v.norm() < 0.1 * R)
    return refuse(ArcFitResult::kStartOffArc,
                  fmt("P_teach projects within %.4f m of S on the plane: it is not on the taught arc", v.norm()));
  v = v.normalized() * R;
  out.B_t_P = out.B_t_S + v;
  const Vec3 Z = -v.normalized();
  const Vec3 X = normal;
  const Vec3 Y = Z.cross(X);
  out.B_T_S = Iso3::Identity();
  out.B_T_S.linear().col(0) = X;
  out.B_T_S.linear().col(1) = Y;
  out.B_T_S.linear().col(2) = Z;
  out.B_T_S.translation() = out.B_t_S;
  out.B_t_Q = out.B_t_S + R * Y;
  out.B_t_I = out.B_t_P - o.connect_length_m * Z;

  // Taught ψ (angle from P towards Q) and the span.
  double pmin = 1e9, pmax = -1e9;
  for (const Vec3& p : t.B_t_E) {
    const Vec3 d = p - out.B_t_S;
    const double psi = std::atan2(d.dot(Y), -d.dot(Z));
    pmin = std::min(pmin, psi);
    pmax = std::max(pmax, psi);
  }
  out.taught_psi_min = pmin;
  out.taught_psi_max = pmax;
  if (pmax - pmin < o.min_arc_span_rad)
    return refuse(ArcFitResult::kArcTooShort,
                  fmt("taught arc spans %.3f rad < min_arc_span_rad %.3f rad", pmax - pmin, o.min_arc_span_rad));
  if (out.radial_rms_m > o.max_residual_sigmas * o.noise_sigma_m)
    return refuse(ArcFitResult::kResidualTooLarge,
                  fmt("the taught points are not on one sphere: radial RMS %.4f m > %.4f m "
                      "(max_residual_sigmas x noise_sigma_m)",
                      out.radial_rms_m, o.max_residual_sigmas * o.noise_sigma_m));
  out.psi_open = std::isnan(o.psi_open_rad) ? pmin : o.psi_open_rad;
  out.psi_close = std::isnan(o.psi_close_rad) ? pmax : o.psi_close_rad;
  if (!(out.psi_open < 0.0 && out.psi_close > 0.0 && out.psi_close - out.psi_open < kTwoPi))
    return refuse(ArcFitResult::kStartOffArc,
                  fmt("P (psi = 0) must lie strictly between O (psi %.3f rad) and C (psi %.3f rad)", out.psi_open,
                      out.psi_close));
  out.result = ArcFitResult::kOk;
  out.reason.clear();
  return out;
}

Vec3 arc_point(const ArcIdentification& a, double psi) {
  return a.B_t_S + (a.B_t_P - a.B_t_S) * std::cos(psi) + (a.B_t_Q - a.B_t_S) * std::sin(psi);
}

Iso3 arc_pose(const ArcIdentification& a, double psi) {
  Iso3 T = Iso3::Identity();
  T.linear() = a.B_T_S.linear() * Eigen::AngleAxisd(psi, Vec3::UnitX()).toRotationMatrix();
  T.translation() = arc_point(a, psi);
  return T;
}

WaySequence make_way_sequence(const ArcIdentification& a, const ArcFitOptions& o) {
  WaySequence w;
  if (a.result != ArcFitResult::kOk) return w;
  const Iso3 P = arc_pose(a, 0.0);
  Iso3 I = P;
  I.translation() = a.B_t_I;
  const auto line = [&](const Iso3& from, const Iso3& to) {  // samples after `from`, ending at `to`
    const double len = (to.translation() - from.translation()).norm();
    const int m = std::max(1, static_cast<int>(std::ceil(len / o.line_step_m)));
    for (int k = 1; k <= m; ++k) {
      Iso3 T = from;
      T.translation() = from.translation() + (to.translation() - from.translation()) * (static_cast<double>(k) / m);
      w.poses.push_back(T);
    }
  };
  const auto arc = [&](double from, double to) {
    const int m = std::max(1, static_cast<int>(std::ceil(std::abs(to - from) / o.arc_step_rad)));
    for (int k = 1; k <= m; ++k) w.poses.push_back(arc_pose(a, from + (to - from) * (static_cast<double>(k) / m)));
  };
  const auto mark = [&w](int k) { w.marks[static_cast<std::size_t>(k)] = static_cast<int>(w.poses.size()) - 1; };
  w.poses.push_back(I);
  mark(0);
  line(I, P);
  mark(1);
  arc(0.0, a.psi_open);
  mark(2);
  arc(a.psi_open, 0.0);
  mark(3);
  arc(0.0, a.psi_close);
  mark(4);
  arc(a.psi_close, 0.0);
  mark(5);
  line(P, I);
  mark(6);
  return w;
}

ArcTeaching simulate_teaching(const TeachingSimulation& s) {
  ArcTeaching t;
  t.B_t_P_teach = s.B_t_S;
  if (!(s.mean_speed_m_s > 0) || !(s.sample_rate_hz > 0) || s.passes < 1 || !(s.psi_max > s.psi_min) ||
      !(s.radius_m > 0) || !(std::abs(s.speed_variation) < 1) || !s.B_t_S.allFinite() || !(s.plane_normal.norm() > 0) ||
      !std::isfinite(s.wobble_rad + s.tremor_amplitude_m + s.noise_sigma_m))
    return t;  // no points: identify_arc refuses it (kTooFewPoints)
  Rng rng(s.seed);
  const Vec3 n = s.plane_normal.normalized();
  const Vec3 u = (s.p_direction - n * n.dot(s.p_direction)).normalized();  // S→P
  const Vec3 w = n.cross(u);                                               // S→Q (Y of F_S = Z × X = −u × n)
  const double ph_speed = rng.uniform(0.0, kTwoPi), ph_w1 = rng.uniform(0.0, kTwoPi), ph_w2 = rng.uniform(0.0, kTwoPi);
  const Vec3 ph_tremor(rng.uniform(0.0, kTwoPi), rng.uniform(0.0, kTwoPi), rng.uniform(0.0, kTwoPi));
  const double dt = 1.0 / s.sample_rate_hz;
  const double pass_length = s.radius_m * (s.psi_max - s.psi_min);
  const double pass_time = pass_length / s.mean_speed_m_s;
  // Start at P (ψ = 0): the first pass runs 0 → psi_max, then back and forth; each pass follows a raised cosine in
  // its progress σ ∈ [0, 1], σ advanced at a modulated rate.
  double t_s = 0.0;
  const double prog0 = std::clamp((0.0 - s.psi_min) / (s.psi_max - s.psi_min), 0.0, 1.0);
  const double sigma0 = std::acos(1.0 - 2.0 * prog0) / 3.141592653589793;
  double sigma = sigma0;  // progress within the current pass
  int pass = 0;
  bool up = true;
  while (pass < s.passes) {
    const double prog = 0.5 * (1.0 - std::cos(3.141592653589793 * sigma));
    const double psi = up ? s.psi_min + (s.psi_max - s.psi_min) * prog : s.psi_max - (s.psi_max - s.psi_min) * prog;
    const double beta =
        s.wobble_rad * (0.6 * std::sin(kTwoPi * 0.23 * t_s + ph_w1) + 0.4 * std::sin(kTwoPi * 0.61 * t_s + ph_w2));
    const Vec3 dir = std::cos(beta) * (std::cos(psi) * u + std::sin(psi) * w) + std::sin(beta) * n;
    Vec3 p = s.B_t_S + s.radius_m * dir;
    for (int k = 0; k < 3; ++k)
      p[k] += s.tremor_amplitude_m * std::sin(kTwoPi * s.tremor_frequency_hz * t_s + ph_tremor[k]) +
              rng.normal(0.0, s.noise_sigma_m);
    t.B_t_E.push_back(p);
    t_s += dt;
    sigma += dt / pass_time * (1.0 + s.speed_variation * std::sin(kTwoPi * 0.4 * t_s + ph_speed));
    if (sigma >= 1.0) {
      sigma = 0.0;
      up = !up;
      ++pass;
    }
  }
  t.B_t_P_teach = s.B_t_S + s.radius_m * u;
  for (int k = 0; k < 3; ++k) t.B_t_P_teach[k] += rng.normal(0.0, s.noise_sigma_m + s.tremor_amplitude_m);
  return t;
}

}  // namespace cellmate::planning
