// cellmate/safety/team_carry.cpp — see team_carry.hpp.
#include "cellmate/safety/team_carry.hpp"

#include <algorithm>
#include <cmath>

#include "cellmate/core/se3.hpp"

namespace cellmate::safety {
namespace {

bool finite3(const Vec3& v) { return v.allFinite(); }

}  // namespace

const char* to_string(TeamCarryMode m) noexcept {
  switch (m) {
    case TeamCarryMode::kScaling:
      return "scaling";
    case TeamCarryMode::kImpedance:
      return "impedance";
    case TeamCarryMode::kHold:
      return "hold";
    case TeamCarryMode::kDone:
      return "done";
  }
  return "?";
}

Status TeamCarry::validate(const TeamCarryParams& p) {
  const auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  if (!pos(p.k_sigma_per_s) || !pos(p.lambda_sigma_per_s2))
    return make_error(ErrorCode::kInvalidArgument, "team_carry: k_sigma and lambda_sigma must be > 0");
  if (!pos(p.mass) || !pos(p.damping_per_s) || !pos(p.stiffness_per_s2))
    return make_error(ErrorCode::kInvalidArgument, "team_carry: M, D, K must be positive definite (> 0)");
  if (!pos(p.k_r) || !pos(p.delta_F))
    return make_error(ErrorCode::kInvalidArgument, "team_carry: k_r and delta_F must be > 0 (eq. (33))");
  if (!pos(p.restore_position_m) || !pos(p.restore_velocity_m_s) || !pos(p.d_min_m) || !pos(p.path_duration_s) ||
      !pos(p.platform_weight) || !(p.pinv_damping >= 0) || !(p.null_kp_per_s2 >= 0) || !(p.null_kd_per_s >= 0) ||
      !pos(p.stale_human_s) || !pos(p.hold_brake_per_s) || !pos(p.done_speed_per_s) || !std::isfinite(p.path_start_s) ||
      !p.centroid_goal.allFinite() || p.first_chain_link < 0)
    return make_error(ErrorCode::kInvalidArgument, "team_carry: a parameter is out of range or not finite");
  if (Status s = TeamSafetyIndex::validate(p.index); !s) return s;
  return TrajectoryScaling::validate(p.scaling);
}

TeamCarry::TeamCarry(std::vector<robot::RobotModel> models, const TeamCarryParams& p, TeamSafetyIndex idx,
                     TrajectoryScaling sc)
    : models_(std::move(models)), p_(p), index_(idx), scaling_(sc) {}

Result<TeamCarry> TeamCarry::create(std::vector<robot::RobotModel> models, const std::vector<JointVector>& q0,
                                    const TeamCarryParams& params) {
  if (Status s = validate(params); !s) return s.error();
  const int N = int(models.size());
  if (N < 2 || N > kMaxTeamRobots)
    return make_error(ErrorCode::kInvalidArgument,
                      "team_carry: needs 2 to " + std::to_string(kMaxTeamRobots) + " robots, got " + std::to_string(N));
  if (int(q0.size()) != N) return make_error(ErrorCode::kInvalidArgument, "team_carry: one start posture per robot");
  for (int i = 0; i < N; ++i)
    if (q0[std::size_t(i)].size() != models[std::size_t(i)].dof() || !q0[std::size_t(i)].allFinite())
      return make_error(ErrorCode::kInvalidArgument, "team_carry: start posture of robot " + std::to_string(i) +
                                                         " has the wrong size or is not finite");
  auto idx = TeamSafetyIndex::create(params.index);
  if (!idx) return idx.error();
  TeamCarryParams p = params;
  auto sc0 = TrajectoryScaling::create(p.scaling);
  if (!sc0) return sc0.error();
  TeamCarry tc(std::move(models), p, *idx, *sc0);
  const int m = 6 * N;
  tc.m_ = m;
  // J_σ of eq. (7): absolute rows (1/N) I, then x_N − x_{N−1}, …, x_2 − x_1.
  tc.Js_ = TeamTaskMatrix::Zero(m, m);
  for (int i = 0; i < N; ++i) tc.Js_.block(0, 6 * i, 6, 6) = Mat6::Identity() / double(N);
  for (int k = 0; k < N - 1; ++k) {
    const int a = N - 1 - k, b = N - 2 - k;
    tc.Js_.block(6 * (k + 1), 6 * a, 6, 6) = Mat6::Identity();
    tc.Js_.block(6 * (k + 1), 6 * b, 6, 6) = -Mat6::Identity();
  }
  tc.Js_inv_ = tc.Js_.inverse();
  const auto zero_task = TeamTaskVector::Zero(m);
  tc.x_ = tc.xd_ = tc.sigma_ = tc.sigma_d_ = tc.sigma0_ = tc.path_delta_ = zero_task;
  tc.sigma_ts_ = tc.dsig_ = tc.dsig_d_ = tc.last_sigma_r_ = tc.last_sigma_d_r_ = zero_task;
  tc.kin_.reserve(std::size_t(N));
  for (int i = 0; i < N; ++i) {
    const robot::RobotModel& md = tc.models_[std::size_t(i)];
    const int n = md.dof();
    if (p.first_chain_link > n)
      return make_error(ErrorCode::kInvalidArgument, "team_carry: first_chain_link beyond the robot's links");
    tc.q_.push_back(q0[std::size_t(i)]);
    tc.q0_.push_back(q0[std::size_t(i)]);
    tc.qd_.push_back(JointVector::Zero(n));
    tc.qdd_.push_back(JointVector::Zero(n));
    tc.qdd_s_.push_back(JointVector::Zero(n));
    tc.qdd_0_.push_back(JointVector::Zero(n));
    tc.kin_.emplace_back();
    robot::forward_kinematics(md, q0[std::size_t(i)], tc.kin_.back());
    tc.R0_.push_back(tc.kin_.back().world_T_tool.linear());
    tc.J_.push_back(Jacobian::Zero(6, n));
    tc.Jdqd_.push_back(Vec6::Zero());
  }
  tc.kinematics();
  tc.sigma0_ = tc.sigma_;
  tc.path_delta_.head<3>() = p.centroid_goal - tc.sigma0_.head<3>();
  tc.last_sigma_r_ = tc.sigma0_;
  // F_min of the Appendix (L461) at the start pose, with the chains the index uses.
  tc.index_input(zero_task, zero_task, 0.0, HumanPoint{});
  std::array<FminRobot, kMaxTeamRobots> fr{};
  for (int i = 0; i < N; ++i) {
    if (tc.idx_in_.robots[std::size_t(i)].count == 0)
      return make_error(ErrorCode::kInvalidArgument,
                        "team_carry: robot " + std::to_string(i) + "'s chain does not fit");
    fr[std::size_t(i)] = fmin_robot(tc.idx_in_.robots[std::size_t(i)]);
  }
  tc.f_min_ = f_min_team(p.index, std::span<const FminRobot>(fr.data(), std::size_t(N)), p.d_min_m);
  if (!std::isfinite(tc.f_min_)) return make_error(ErrorCode::kInvalidArgument, "team_carry: F_min not finite");
  tc.p_.scaling.f_min = tc.f_min_;
  auto sc = TrajectoryScaling::create(tc.p_.scaling);
  if (!sc) return sc.error();
  tc.scaling_ = *sc;
  return tc;
}

void TeamCarry::kinematics() noexcept {
  const int N = robots();
  for (int i = 0; i < N; ++i) {
    const robot::RobotModel& md = models_[std::size_t(i)];
    robot::KinematicsData& kd = kin_[std::size_t(i)];
    robot::forward_kinematics(md, q_[std::size_t(i)], kd);
    J_[std::size_t(i)] = robot::tool_jacobian(md, kd);
    Jdqd_[std::size_t(i)] = robot::tool_jacobian_dot_qdot(md, kd, qd_[std::size_t(i)]);
    x_.segment<3>(6 * i) = kd.world_T_tool.translation();
    x_.segment<3>(6 * i + 3) = so3_log(kd.world_T_tool.linear() * R0_[std::size_t(i)].transpose());
    xd_.segment<6>(6 * i) = J_[std::size_t(i)] * qd_[std::size_t(i)];
  }
  sigma_.noalias() = Js_ * x_;
  sigma_d_.noalias() = Js_ * xd_;
}

void TeamCarry::nominal(double t, double& s, double& sd, double& sdd) const noexcept {
  const double T = p_.path_duration_s;
  const double tau = std::clamp((t - clock_offset_s_ - p_.path_start_s) / T, 0.0, 1.0);
  const double t2 = tau * tau, t3 = t2 * tau;
  s = t3 * (10 - 15 * tau + 6 * t2);
  sd = 30 * t2 * (1 - 2 * tau + t2) / T;
  sdd = 60 * tau * (1 - 3 * tau + 2 * t2) / (T * T);
}

// q̈ split of eq. (9): q̈_s = J^† Γ_i J_σ^{-1} ∂σ_r/∂s, q̈_0 = J^†(Γ_i J_σ^{-1} rest − J̇q̇) + q̈_n.
void TeamCarry::clik(const TeamTaskVector& rest, const TeamTaskVector&, const TeamTaskVector&, bool,
                     const TeamTaskVector& dsigma_ds) noexcept {
  const int N = robots();
  TeamTaskVector u0 = Js_inv_ * rest, us = Js_inv_ * dsigma_ds;
  for (int i = 0; i < N; ++i) {
    const robot::RobotModel& md = models_[std::size_t(i)];
    const int n = md.dof();
    const Jacobian& J = J_[std::size_t(i)];
    JointVector winv(n);
    for (int j = 0; j < n; ++j)
      winv[j] = md.joints()[std::size_t(j)].type == robot::JointType::kPrismatic ? 1.0 / p_.platform_weight : 1.0;
    Mat6 A = J * winv.asDiagonal() * J.transpose();
    A.diagonal().array() += p_.pinv_damping;
    const Eigen::LDLT<Mat6> ldlt(A);
    const auto pinv = [&](const Vec6& v) -> JointVector {
      const Vec6 w = ldlt.solve(v);
      return winv.asDiagonal() * (J.transpose() * w);
    };
    const Vec6 vs = us.segment<6>(6 * i), v0 = u0.segment<6>(6 * i) - Jdqd_[std::size_t(i)];
    qdd_s_[std::size_t(i)] = pinv(vs);
    // Null space: posture of the arm joints, damping of all (choice, see the header).
    const JointVector& q = q_[std::size_t(i)];
    const JointVector& qd = qd_[std::size_t(i)];
    JointVector z(n);
    for (int j = 0; j < n; ++j) {
      const bool prism = md.joints()[std::size_t(j)].type == robot::JointType::kPrismatic;
      z[j] = (prism ? 0.0 : p_.null_kp_per_s2 * (q0_[std::size_t(i)][j] - q[j])) - p_.null_kd_per_s * qd[j];
    }
    const Vec6 Jz = J * z;
    const JointVector zn = z - pinv(Jz);
    qdd_0_[std::size_t(i)] = pinv(v0) + zn;
  }
}

void TeamCarry::index_input(const TeamTaskVector& dsigma_ds, const TeamTaskVector& rest, double sd_r,
                            const HumanPoint& h) noexcept {
  (void)dsigma_ds, (void)rest, (void)sd_r;
  const int N = robots();
  // The virtual link's far end: the team centroid (Appendix L453), with its velocity and split acceleration.
  SegmentPoint c;
  for (int i = 0; i < N; ++i) {
    const Jacobian& J = J_[std::size_t(i)];
    c.p += kin_[std::size_t(i)].world_T_tool.translation() / N;
    c.v += (J.topRows<3>() * qd_[std::size_t(i)]) / N;
    c.a_s += (J.topRows<3>() * qdd_s_[std::size_t(i)]) / N;
    c.a_0 += (J.topRows<3>() * qdd_0_[std::size_t(i)] + Jdqd_[std::size_t(i)].head<3>()) / N;
  }
  idx_in_.num_robots = N;
  for (int i = 0; i < N; ++i)
    chain_segments(models_[std::size_t(i)], kin_[std::size_t(i)], qd_[std::size_t(i)], qdd_s_[std::size_t(i)],
                   qdd_0_[std::size_t(i)], p_.first_chain_link, c, idx_in_.robots[std::size_t(i)]);
  idx_in_.num_humans = 1;
  idx_in_.humans[0] = h;
}

void TeamCarry::step(const Input& in, Output& out) noexcept {
  const double dt = in.dt_s > 0 && std::isfinite(in.dt_s) ? in.dt_s : 1e-3;
  const double t = in.time_s;
  const int N = robots();
  out.switched_to_impedance = out.restored = out.stalled = false;
  out.F_min = f_min_;
  kinematics();

  // The human input: nobody tracked → F = +∞; non-finite or stale → kHold.
  const HumanPoint& h = in.human;
  const bool nobody = !h.valid;
  const bool bad_human = h.valid && (!finite3(h.p) || !finite3(h.v) || !finite3(h.a) ||
                                     !std::isfinite(in.human_stamp_s) || t - in.human_stamp_s > p_.stale_human_s);
  const TeamCarryMode base_mode = mode_ == TeamCarryMode::kHold ? TeamCarryMode::kScaling : mode_;
  const bool impedance = base_mode == TeamCarryMode::kImpedance;

  double s_n, sd_n, sdd_n;
  nominal(t, s_n, sd_n, sdd_n);
  double ds = scaling_.ds(), dsd = scaling_.dsd();
  double s_r = s_n + ds, sd_r = sd_n + dsd;
  TeamTaskVector sigma_r = sigma0_, sigma_d_r = TeamTaskVector::Zero(m_), dsigma_ds = TeamTaskVector::Zero(m_);
  if (impedance) {
    sigma_r = sigma_ts_ + dsig_, sigma_d_r = dsig_d_;
  } else if (base_mode == TeamCarryMode::kDone) {
    sigma_r = sigma0_ + path_delta_;
  } else {
    sigma_r = sigma0_ + s_r * path_delta_, sigma_d_r = sd_r * path_delta_, dsigma_ds = path_delta_;
  }
  const TeamTaskVector feedback =
      p_.k_sigma_per_s * (sigma_d_r - sigma_d_) + p_.lambda_sigma_per_s2 * (sigma_r - sigma_);

  // Impedance acceleration (32), with the state before the step (needs F first: computed below).
  clik(feedback, sigma_r, sigma_d_r, !impedance, dsigma_ds);  // q̈ split for the index (s̈_r, or Δσ̈ = 0 for now)
  index_input(dsigma_ds, feedback, sd_r, h);
  double F = std::numeric_limits<double>::infinity(), mu1 = 0.0, mu2 = 0.0;
  out.index_status = IndexStatus::kOk;
  out.distance_m = std::numeric_limits<double>::infinity();
  if (!nobody && !bad_human) {
    out.index_status = index_.evaluate(idx_in_, idx_out_);
    if (out.index_status != IndexStatus::kInvalidInput) F = idx_out_.F, mu1 = idx_out_.mu1, mu2 = idx_out_.mu2;
    out.distance_m = idx_out_.distance_m;
  }
  const bool hold = bad_human || in.hold_request || out.index_status != IndexStatus::kOk;

  TeamCarryMode next = base_mode;
  double sdd_r = 0.0;
  if (base_mode == TeamCarryMode::kScaling && hold) {
    // Brake along the path: s̈_r = −b ṡ_r (formation kept).
    sdd_r = -p_.hold_brake_per_s * sd_r;
    const double dsdd = sdd_r - sdd_n;
    scaling_.set_state(ds + dsd * dt + 0.5 * dsdd * dt * dt, dsd + dsdd * dt);
    next = TeamCarryMode::kHold;
    out.scaling_status = ScalingStatus::kScaling;
  } else if (base_mode == TeamCarryMode::kScaling) {
    TrajectoryScaling::Input si;
    si.dt_s = dt, si.s_n = s_n, si.sd_n = sd_n, si.sdd_n = sdd_n, si.s_n_final = 1.0;
    si.F = std::isfinite(F) ? F : 1e12;
    si.mu1_sum = std::isfinite(F) ? mu1 : 0.0;
    si.mu2_sum = std::isfinite(F) ? mu2 : 0.0;
    TrajectoryScaling::Output so;
    out.scaling_status = scaling_.step(si, so);
    if (out.scaling_status == ScalingStatus::kAbort && F >= f_min_ - p_.abort_margin) {
      // Stall: stop the path where it is (ṡ_r = 0 at the end of the step), no switch.
      double s1, sd1, sdd1;
      nominal(t + dt, s1, sd1, sdd1);
      scaling_.set_state(s_r - s1, -sd1);
      sdd_r = -sd_r / dt;
      out.stalled = true;
      next = TeamCarryMode::kScaling;
    } else if (out.scaling_status == ScalingStatus::kAbort) {
      // Remark 2: scaling cannot keep F ≥ F_min within (25)/(26). t_s, σ_r(t_s⁻), σ̇_r(t_s⁻) (eq. (31)–(32)).
      out.scaling_reason = so.reason;
      t_s_ = t, ds_ts_ = ds, s_r_ts_ = s_r;
      sigma_ts_ = sigma_r, dsig_.setZero(), dsig_d_ = sigma_d_r;
      next = TeamCarryMode::kImpedance;
      out.switched_to_impedance = true;
    } else if (out.scaling_status == ScalingStatus::kInvalidInput) {
      sdd_r = -p_.hold_brake_per_s * sd_r;  // cannot happen with the checks above; brake
      const double dsdd = sdd_r - sdd_n;
      scaling_.set_state(ds + dsd * dt + 0.5 * dsdd * dt * dt, dsd + dsdd * dt);
    } else {
      sdd_r = sdd_n + so.dsdd;
      next = TeamCarryMode::kScaling;
      if (so.s_r >= 1.0 - 1e-9 && std::abs(so.sd_r) <= p_.done_speed_per_s) next = TeamCarryMode::kDone;
    }
  }

  double fr_scale = 0.0;
  if (next == TeamCarryMode::kImpedance) {
    // (33): f_r = −k_r f_r(F) ∇F/|∇F| on the centroid's position; ∇F = ∂F/∂p_o by central differences.
    if (hold) {
      fr_scale = last_fr_scale_;
    } else if (std::isfinite(F)) {
      fr_scale = std::clamp((f_min_ + p_.delta_F - F) / p_.delta_F, 0.0, 1.0);
      Vec3 grad = Vec3::Zero();
      if (fr_scale > 0.0) {
        constexpr double kH = 1e-3;
        for (int k = 0; k < 3; ++k) {
          double Fk[2];
          for (int sgn = 0; sgn < 2; ++sgn) {
            idx_in_.humans[0].p = h.p + (sgn == 0 ? kH : -kH) * Vec3::Unit(k);
            TeamSafetyIndex::Output o;
            index_.evaluate(idx_in_, o);
            Fk[sgn] = o.F;
          }
          grad[k] = (Fk[0] - Fk[1]) / (2 * kH);
        }
        idx_in_.humans[0].p = h.p;
      }
      last_fr_dir_ = grad.norm() > 1e-12 && grad.allFinite() ? Vec3(grad / grad.norm()) : Vec3::Zero();
    }
    last_fr_scale_ = fr_scale;
    TeamTaskVector fr = TeamTaskVector::Zero(m_);
    fr.head<3>() = -p_.k_r * fr_scale * last_fr_dir_;
    out.f_r_norm = fr.head<3>().norm();
    const TeamTaskVector dsig_dd = (fr - p_.damping_per_s * dsig_d_ - p_.stiffness_per_s2 * dsig_) / p_.mass;
    sigma_r = sigma_ts_ + dsig_, sigma_d_r = dsig_d_;
    const TeamTaskVector rest =
        dsig_dd + p_.k_sigma_per_s * (sigma_d_r - sigma_d_) + p_.lambda_sigma_per_s2 * (sigma_r - sigma_);
    clik(rest, sigma_r, sigma_d_r, false, TeamTaskVector::Zero(m_));
    for (int i = 0; i < N; ++i) qdd_[std::size_t(i)] = qdd_0_[std::size_t(i)];
    dsig_d_ += dsig_dd * dt;
    dsig_ += dsig_d_ * dt;
    // Return (L371–373): no repulsion and Δσ, Δσ̇ back at 0 → σ_r = σ_r(t_s), the path resumes there.
    if (!hold && fr_scale == 0.0 && dsig_.norm() <= p_.restore_position_m &&
        dsig_d_.norm() <= p_.restore_velocity_m_s) {
      // Re-synchronise: the nominal clock where s_n = s_r(t_s) (bisection on the monotone quintic), Δs = 0,
      // Δṡ = −ṡ_n (ṡ_r = 0: σ_r continuous in position and velocity).
      double lo = 0.0, hi = 1.0;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi), m2 = mid * mid;
        (m2 * mid * (10 - 15 * mid + 6 * m2) < s_r_ts_ ? lo : hi) = mid;
      }
      clock_offset_s_ = t - p_.path_start_s - lo * p_.path_duration_s;
      double sn2, sdn2, sddn2;
      nominal(t, sn2, sdn2, sddn2);
      scaling_.set_state(s_r_ts_ - sn2, -sdn2);
      next = TeamCarryMode::kScaling;
      out.restored = true;
    } else if (hold) {
      next = TeamCarryMode::kImpedance;  // stays; mode_ reports kImpedance (f_r frozen)
    }
  } else {
    out.f_r_norm = 0.0;
    for (int i = 0; i < N; ++i) qdd_[std::size_t(i)] = qdd_s_[std::size_t(i)] * sdd_r + qdd_0_[std::size_t(i)];
  }

  // Integrate the reference (semi-implicit Euler).
  for (int i = 0; i < N; ++i) {
    qd_[std::size_t(i)] += qdd_[std::size_t(i)] * dt;
    q_[std::size_t(i)] += qd_[std::size_t(i)] * dt;
  }
  mode_ = next;

  out.mode = mode_;
  out.F = F;
  out.s_n = s_n;
  out.ds = scaling_.ds(), out.dsd = scaling_.dsd();
  double s_n1, sd_n1, sdd_n1;
  nominal(t + dt, s_n1, sd_n1, sdd_n1);
  out.s_r = mode_ == TeamCarryMode::kImpedance ? s_r_ts_ : s_n1 + out.ds;
  out.sd_r = mode_ == TeamCarryMode::kImpedance ? 0.0 : sd_n1 + out.dsd;
  out.centroid_r = sigma_r.head<3>();
  out.centroid_rd = sigma_d_r.head<3>();
  out.centroid = sigma_.head<3>();
  out.formation_error_m = 0.0;
  for (int k = 1; k < N; ++k)
    out.formation_error_m =
        std::max(out.formation_error_m, (sigma_.segment<3>(6 * k) - sigma0_.segment<3>(6 * k)).norm());
  out.sigma_error = (sigma_r - sigma_).norm();
  last_sigma_r_ = sigma_r, last_sigma_d_r_ = sigma_d_r;
}

}  // namespace cellmate::safety
