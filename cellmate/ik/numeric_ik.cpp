// cellmate/ik/numeric_ik.cpp — see numeric_ik.hpp.
#include "cellmate/ik/numeric_ik.hpp"

#include <algorithm>
#include <cmath>

#include "cellmate/core/rng.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/robot/kinematics.hpp"

namespace cellmate::ik {
namespace {

// Bounds for projection and random starts: unlimited (continuous) joints get one turn.
void bounds(const robot::RobotModel& m, JointVector& lo, JointVector& hi) noexcept {
  const int n = m.dof();
  lo.resize(n);
  hi.resize(n);
  for (int j = 0; j < n; ++j) {
    const auto& l = m.joints()[std::size_t(j)].limits;
    lo[j] = std::isfinite(l.lower) && l.lower > -1e8 ? l.lower : -M_PI;  // JointLimits' default is ±1e9
    hi[j] = std::isfinite(l.upper) && l.upper < 1e8 ? l.upper : M_PI;
  }
}

double max_abs_diff(const JointVector& a, const JointVector& b) noexcept { return (a - b).cwiseAbs().maxCoeff(); }

}  // namespace

const char* to_string(IkResult r) noexcept {
  switch (r) {
    case IkResult::kOk:
      return "ok";
    case IkResult::kNoSolution:
      return "no solution";
    case IkResult::kInvalidInput:
      return "invalid input";
  }
  return "?";
}

const char* validate_input(const robot::RobotModel& model, const Iso3& target, const JointVector& q_seed,
                           const NumericIkParams& p) noexcept {
  if (!target.matrix().allFinite()) return "target pose is not finite";
  const Mat3 R = target.linear();
  if ((R.transpose() * R - Mat3::Identity()).norm() > 1e-6 || R.determinant() <= 0.0)
    return "target orientation is not a rotation";
  if (q_seed.size() != model.dof()) return "seed has the wrong number of joints";
  if (!q_seed.allFinite()) return "seed is not finite";
  if (p.max_iterations <= 0) return "max_iterations must be > 0";
  if (!(p.position_tolerance_m > 0) || !(p.rotation_tolerance_rad > 0)) return "tolerances must be > 0";
  if (!(p.lambda_initial > 0) || !(p.lambda_max > p.lambda_initial)) return "need 0 < lambda_initial < lambda_max";
  if (p.starts < 0) return "starts must be >= 0";
  if (!(p.distinct_tolerance_rad > 0)) return "distinct_tolerance_rad must be > 0";
  if (!std::isfinite(p.nullspace_gain) || p.nullspace_gain < 0 || p.nullspace_gain > 1)
    return "nullspace_gain must be in [0, 1]";
  if (p.objective == NullspaceObjective::kReference &&
      (p.q_reference.size() != model.dof() || !p.q_reference.allFinite()))
    return "q_reference must be finite with one value per joint";
  return nullptr;
}

IkResult solve_ik(const robot::RobotModel& model, const Iso3& target, const JointVector& q_seed,
                  const NumericIkParams& p, IkSolution& out) noexcept {
  if (validate_input(model, target, q_seed, p)) return IkResult::kInvalidInput;
  const int n = model.dof();
  JointVector lo, hi;
  bounds(model, lo, hi);
  JointVector q = q_seed;
  if (p.respect_limits) q = q.cwiseMax(lo).cwiseMin(hi);
  robot::KinematicsData kin;
  const auto error = [&](const JointVector& x, Vec6& e) {
    robot::forward_kinematics(model, x, kin);
    const Iso3& T = kin.world_T_tool;
    e.head<3>() = target.translation() - T.translation();
    e.tail<3>() = so3_log(target.linear() * T.linear().transpose());
  };
  JointVector goal = JointVector::Zero(n);  // null-space target
  const bool redundant = n > 6 && p.objective != NullspaceObjective::kNone && p.nullspace_gain > 0;
  if (p.objective == NullspaceObjective::kJointLimitDistance) goal = 0.5 * (lo + hi);
  if (p.objective == NullspaceObjective::kReference) goal = p.q_reference;

  Vec6 e;
  error(q, e);
  double cost = e.squaredNorm();
  double lambda = p.lambda_initial;
  int it = 0;
  bool converged = false;
  for (; it < p.max_iterations; ++it) {
    const bool pose_ok = e.head<3>().norm() <= p.position_tolerance_m && e.tail<3>().norm() <= p.rotation_tolerance_rad;
    const Jacobian J = robot::tool_jacobian(model, kin);
    if (pose_ok) {
      if (!redundant) {
        converged = true;
        break;
      }
      // Null-space step: (I − J⁺J)·k·(goal − q), J⁺ = Jᵀ(JJᵀ)⁻¹ (JJᵀ is 6×6, regular away from singularities).
      const Mat6 JJt = J * J.transpose() + 1e-12 * Mat6::Identity();
      const JointVector d = p.nullspace_gain * (goal - q);
      const JointVector dn = d - J.transpose() * JJt.ldlt().solve(J * d);
      if (dn.cwiseAbs().maxCoeff() < 1e-9) {
        converged = true;
        break;
      }
      q += dn;
      if (p.respect_limits) q = q.cwiseMax(lo).cwiseMin(hi);
      error(q, e);
      cost = e.squaredNorm();
      continue;
    }
    // Bounded LM by an active set: a joint at a limit whose step points outward is frozen (its column
    // dropped) and the step recomputed, instead of letting the projection undo part of every step — which
    // stalls the solve on a limit (measured: Panda from q = 0 with q4 at its −0.07 rad limit stalled at 0.18 m).
    Jacobian Ja = J;
    JointVector dq;
    for (int pass = 0; pass < 2; ++pass) {
      const JointMatrix JtJ = Ja.transpose() * Ja;
      JointMatrix A = JtJ;
      A.diagonal() += lambda * JointVector::Ones(n);
      dq = A.ldlt().solve(Ja.transpose() * e);
      if (!p.respect_limits) break;
      bool frozen = false;
      for (int j = 0; j < n; ++j)
        if ((q[j] <= lo[j] + 1e-12 && dq[j] < 0) || (q[j] >= hi[j] - 1e-12 && dq[j] > 0)) {
          Ja.col(j).setZero();
          frozen = true;
        }
      if (!frozen) break;
    }
    JointVector q_new = q + dq;
    if (p.respect_limits) q_new = q_new.cwiseMax(lo).cwiseMin(hi);
    Vec6 e_new;
    error(q_new, e_new);
    const double c_new = e_new.squaredNorm();
    if (std::isfinite(c_new) && c_new < cost) {
      q = q_new, e = e_new, cost = c_new;
      lambda = std::max(lambda * 0.3, 1e-12);
    } else {
      lambda *= 10.0;
      error(q, e);  // restore kin for the next Jacobian
      if (lambda > p.lambda_max) break;
    }
  }
  out.q = q;
  out.position_error_m = e.head<3>().norm();
  out.rotation_error_rad = e.tail<3>().norm();
  out.iterations = it;
  out.within_limits = model.within_limits(q, 1e-9);
  return converged ? IkResult::kOk : IkResult::kNoSolution;
}

IkResult solve_ik_multistart(const robot::RobotModel& model, const Iso3& target, const JointVector& q_seed,
                             const NumericIkParams& p, std::vector<IkSolution>& out) {
  out.clear();
  if (validate_input(model, target, q_seed, p)) return IkResult::kInvalidInput;
  JointVector lo, hi;
  bounds(model, lo, hi);
  Rng rng(p.rng_seed);
  IkSolution s;
  JointVector start = q_seed;
  for (int k = 0; k <= p.starts; ++k) {
    if (k > 0)
      for (int j = 0; j < model.dof(); ++j) start[j] = rng.uniform(lo[j], hi[j]);
    if (solve_ik(model, target, start, p, s) != IkResult::kOk) continue;
    const bool known = std::any_of(
        out.begin(), out.end(), [&](const IkSolution& o) { return max_abs_diff(o.q, s.q) < p.distinct_tolerance_rad; });
    if (!known) out.push_back(s);
  }
  std::sort(out.begin(), out.end(), [&](const IkSolution& a, const IkSolution& b) {
    return max_abs_diff(a.q, q_seed) < max_abs_diff(b.q, q_seed);
  });
  return out.empty() ? IkResult::kNoSolution : IkResult::kOk;
}

}  // namespace cellmate::ik
