// cellmate/planning/clik.cpp — see clik.hpp.
#include "cellmate/planning/clik.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Cholesky>

#include "cellmate/core/se3.hpp"

namespace cellmate::planning {

const char* to_string(ClikStatus s) noexcept {
  switch (s) {
    case ClikStatus::kMoved:
      return "moved";
    case ClikStatus::kReached:
      return "reached";
    case ClikStatus::kSingular:
      return "singular";
    case ClikStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

Result<ClikModel> make_clik(const robot::RobotModel& model, const ClikParams& p) {
  const auto bad = [](const std::string& m) { return Error{ErrorCode::kInvalidArgument, "clik: " + m}; };
  const int n = model.dof();
  if (n < 6) return bad("the robot needs at least 6 joints for a 6-D pose task");
  if (!p.gain.allFinite() || (p.gain.array() <= 0).any()) return bad("every gain of Λ must be finite and > 0");
  const auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  if (!pos(p.dt_s) || !pos(p.eps_t_m) || !pos(p.eps_r) || !pos(p.singular_threshold) || !pos(p.max_joint_step_rad))
    return bad("dt_s, eps_t_m, eps_r, singular_threshold and max_joint_step_rad must be finite and > 0");
  if (!(p.joint_limit_gain >= 0) || !std::isfinite(p.joint_limit_gain) || !(p.pinv_damping >= 0) ||
      !std::isfinite(p.pinv_damping))
    return bad("joint_limit_gain and pinv_damping must be finite and >= 0");
  if (p.gain.maxCoeff() * p.dt_s >= 2.0) return bad("Λ·dt >= 2: the Euler integration of eq. (3) diverges");
  ClikModel m;
  m.robot = &model;
  m.params = p;
  JointVector lo = p.range_lower.size() ? p.range_lower : model.lower_limits();
  JointVector hi = p.range_upper.size() ? p.range_upper : model.upper_limits();
  if (lo.size() != n || hi.size() != n) return bad("range_lower/range_upper must have one entry per joint");
  if (!lo.allFinite() || !hi.allFinite() || ((hi - lo).array() <= 0).any())
    return bad("the ranges of eq. (21) must be finite with upper > lower (a joint without limits needs one set)");
  m.mid = 0.5 * (lo + hi);
  m.inv_range2 = (hi - lo).array().square().inverse().matrix();
  return m;
}

ClikData make_clik_data(const ClikModel& model, const JointVector& q0) {
  ClikData d;
  d.q = q0;
  d.qd = JointVector::Zero(model.robot->dof());
  d.J = Jacobian::Zero(6, model.robot->dof());
  return d;
}

JointVector joint_limit_gradient(const ClikModel& model, const JointVector& q) {
  return ((q - model.mid).array() * model.inv_range2.array()).matrix();
}

ClikStatus clik_step(const ClikModel& model, const Iso3& B_T_target, ClikData& d) {
  const robot::RobotModel& robot = *model.robot;
  const int n = robot.dof();
  if (d.q.size() != n || !d.q.allFinite() || !B_T_target.matrix().allFinite()) {
    d.qd.setZero();
    return ClikStatus::kInvalidInput;
  }
  robot::forward_kinematics(robot, d.q, d.kin);
  d.error = pose_error(B_T_target, d.kin.world_T_tool);
  d.error_t_m = d.error.head<3>().norm();
  d.error_r = std::sin(std::min(d.error.tail<3>().norm(), 1.5707963267948966));
  if (d.error.tail<3>().norm() > 1.5707963267948966) d.error_r = 1.0;  // θ > π/2: far, whatever sin says
  if (d.error_t_m < model.params.eps_t_m && d.error_r < model.params.eps_r) {
    d.qd.setZero();
    return ClikStatus::kReached;
  }
  d.J = robot::tool_jacobian(robot, d.kin);
  Mat6 JJt = d.J * d.J.transpose();
  JJt.diagonal().array() += model.params.pinv_damping * model.params.pinv_damping;
  const Eigen::LDLT<Mat6> ldlt(JJt);
  if (ldlt.info() != Eigen::Success || ldlt.vectorD().minCoeff() < model.params.singular_threshold) {
    d.qd.setZero();
    return ClikStatus::kSingular;
  }
  const Vec6 task = model.params.gain.cwiseProduct(d.error);
  d.qd.noalias() = d.J.transpose() * ldlt.solve(task);
  if (model.params.joint_limit_task && model.params.joint_limit_gain > 0) {
    JointVector z = -model.params.joint_limit_gain * joint_limit_gradient(model, d.q);
    const Vec6 Jz = d.J * z;
    z.noalias() -= d.J.transpose() * ldlt.solve(Jz);
    d.qd += z;
  }
  double step = d.qd.cwiseAbs().maxCoeff() * model.params.dt_s;
  const double scale = step > model.params.max_joint_step_rad ? model.params.max_joint_step_rad / step : 1.0;
  d.q += (model.params.dt_s * scale) * d.qd;
  return ClikStatus::kMoved;
}

TrackedPath track_way_poses(const ClikModel& model, const JointVector& q_start, const std::vector<Iso3>& poses,
                            int max_iterations_per_pose) {
  TrackedPath out;
  const robot::RobotModel& robot = *model.robot;
  const JointVector lo = robot.lower_limits(), hi = robot.upper_limits();
  ClikData d = make_clik_data(model, q_start);
  out.q.reserve(poses.size());
  out.min_limit_margin_rad = 1e9;
  const auto margin = [&](const JointVector& q) {
    for (int j = 0; j < q.size(); ++j) {
      const double m = std::min(q[j] - lo[j], hi[j] - q[j]);
      if (m < out.min_limit_margin_rad) {
        out.min_limit_margin_rad = m;
        out.worst_joint = j;
      }
    }
  };
  for (std::size_t i = 0; i < poses.size(); ++i) {
    int it = 0;
    for (;;) {
      const ClikStatus s = clik_step(model, poses[i], d);
      if (i > 0) {
        out.max_error_t_m = std::max(out.max_error_t_m, d.error_t_m);
        out.max_error_r = std::max(out.max_error_r, d.error_r);
      }
      if (s == ClikStatus::kReached) break;
      if (s != ClikStatus::kMoved) {
        out.reason = "way pose " + std::to_string(i) + ": " + to_string(s);
        return out;
      }
      ++out.iterations;
      if (i > 0) margin(d.q);
      if (++it > max_iterations_per_pose) {
        out.reason = "way pose " + std::to_string(i) + " not reached in " + std::to_string(max_iterations_per_pose) +
                     " iterations (error " + std::to_string(d.error_t_m) + " m, " + std::to_string(d.error_r) + ")";
        return out;
      }
    }
    out.q.push_back(d.q);
    if (i == 0) margin(d.q);
  }
  out.ok = true;
  return out;
}

Result<JointVector> reach_pose(const ClikModel& model, const Iso3& target, const std::vector<JointVector>& starts,
                               int max_iterations) {
  const robot::RobotModel& robot = *model.robot;
  const JointVector lo = robot.lower_limits(), hi = robot.upper_limits();
  double best = -1.0;
  JointVector best_q;
  for (const JointVector& q0 : starts) {
    if (q0.size() != robot.dof()) continue;
    ClikData d = make_clik_data(model, q0);
    double margin = std::min((d.q - lo).minCoeff(), (hi - d.q).minCoeff());
    ClikStatus s = ClikStatus::kMoved;
    for (int it = 0; it < max_iterations && margin >= 0; ++it) {
      s = clik_step(model, target, d);
      if (s != ClikStatus::kMoved) break;
      margin = std::min(margin, std::min((d.q - lo).minCoeff(), (hi - d.q).minCoeff()));
    }
    if (s != ClikStatus::kReached || margin < 0) continue;
    const double m_end = std::min((d.q - lo).minCoeff(), (hi - d.q).minCoeff());
    if (m_end > best) {
      best = m_end;
      best_q = d.q;
    }
  }
  if (best < 0) return Error{ErrorCode::kNoSolution, "reach_pose: no start reached the pose within the limits"};
  return best_q;
}

}  // namespace cellmate::planning
