// cellmate/cells/demo_cell.cpp — see demo_cell.hpp.
#include "cellmate/cells/demo_cell.hpp"

#include <algorithm>
#include <cmath>

#include "cellmate/robot/dynamics.hpp"

namespace cellmate::cells {
namespace {

bool finite(const JointVector& v) { return v.size() > 0 && v.allFinite(); }

/// Rest-to-rest quintic blend: position, velocity and acceleration factors of σ(τ) = 10τ³ − 15τ⁴ + 6τ⁵.
void quintic(double tau, double T, double& p, double& v, double& a) {
  tau = std::clamp(tau, 0.0, 1.0);
  const double t2 = tau * tau, t3 = t2 * tau;
  p = t3 * (10 - 15 * tau + 6 * t2);
  v = 30 * t2 * (1 - 2 * tau + t2) / T;
  a = 60 * tau * (1 - 3 * tau + 2 * t2) / (T * T);
}

double nearest_keypoint(const hal::TrackedHuman& h, const Vec3& x) {
  if (!h.valid) return 1e9;
  double d = std::min((h.head - x).norm(), (h.pelvis - x).norm());
  for (int k = 0; k < 2; ++k)
    d = std::min({d, (h.shoulder[k] - x).norm(), (h.elbow[k] - x).norm(), (h.wrist[k] - x).norm()});
  return std::isfinite(d) ? d : 0.0;  // a non-finite track is treated as "someone is right here"
}

}  // namespace

DemoCell::DemoCell(std::vector<robot::RobotModel> models, std::vector<hal::CommandMode> modes, DemoCellParams params)
    : models_(std::move(models)), modes_(std::move(modes)), p_(params) {
  modes_.resize(models_.size(), hal::CommandMode::kTorque);
}

void DemoCell::start(const hal::CellInputs& in, hal::CellOutputs& out) {
  arms_.assign(models_.size(), Arm{});
  out.commands.resize(models_.size());
  out.telemetry.robots.resize(models_.size());
  for (std::size_t r = 0; r < models_.size(); ++r) {
    const robot::RobotModel& m = models_[r];
    Arm& a = arms_[r];
    const int n = m.dof();
    JointVector q0 = JointVector::Zero(n);
    if (r < in.robots.size() && finite(in.robots[r].q) && in.robots[r].q.size() == n) q0 = in.robots[r].q;
    a.last_valid_q = q0;
    a.have_valid = true;
    // Waypoints: the start posture and three swings of the first revolute joints around it, clamped to limits.
    const double w = p_.swing_rad;
    const double pattern[4][3] = {{0, 0, 0}, {w, 0.4 * w, -0.4 * w}, {-w, -0.3 * w, 0.5 * w}, {0.5 * w, 0.3 * w, 0}};
    for (const auto& row : pattern) {
      JointVector q = q0;
      for (int j = 0, k = 0; j < n && k < 3; ++j) {
        if (m.joints()[std::size_t(j)].type != robot::JointType::kRevolute) continue;
        const auto& lim = m.joints()[std::size_t(j)].limits;
        q[j] = std::clamp(q0[j] + row[k++], lim.lower + 0.05, lim.upper - 0.05);
      }
      a.waypoints.push_back(q);
    }
    a.waypoints.push_back(q0);  // and back, so the cycle closes
    robot::forward_kinematics(m, q0, a.kin);
    robot::forward_kinematics(m, q0, a.target_kin);  // sizes its buffers here, not in step()
    a.last_ee = a.kin.world_T_tool.translation();
    hal::RobotCommand& c = out.commands[r];
    c.mode = modes_[r];
    c.tau = JointVector::Zero(n);
    c.q_d = q0;
  }
  out.task_state = "moving";
}

void DemoCell::step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept {
  const double dt = in.period_s;
  bool any_stopped = false, any_held = false;
  for (std::size_t r = 0; r < models_.size() && r < in.robots.size(); ++r) {
    const robot::RobotModel& m = models_[r];
    const hal::RobotState& st = in.robots[r];
    Arm& a = arms_[r];
    hal::RobotCommand& c = out.commands[r];
    const int n = m.dof();

    // 1. Input check.
    const bool joints_ok = st.joints_valid && st.q.size() == n && st.dq.size() == n && finite(st.q) && finite(st.dq) &&
                           in.time_s - st.stamp_s <= p_.stale_joint_s;
    if (!joints_ok) {
      if (!a.holding)
        out.emit(hal::EventKind::kFaultReaction, "robot %zu: joint state %s; holding at the last valid posture", r,
                 !st.joints_valid ? "missing" : (in.time_s - st.stamp_s > p_.stale_joint_s ? "stale" : "non-finite"));
      a.holding = true;
      a.held_time += dt;
      any_held = true;
      if (modes_[r] == hal::CommandMode::kTorque) {
        c.tau = robot::gravity_torques(m, a.last_valid_q);
      } else {
        c.q_d = a.last_valid_q;
      }
      continue;
    }
    if (a.holding) out.emit(hal::EventKind::kFaultReaction, "robot %zu: joint state valid again; resuming", r);
    a.holding = false;
    a.last_valid_q = st.q;

    const bool wrench_ok =
        st.wrench_valid && st.O_F_ext.allFinite() && in.time_s - st.wrench_stamp_s <= p_.stale_wrench_s;
    if (!wrench_ok && !a.blind)
      out.emit(hal::EventKind::kFaultReaction, "robot %zu: external wrench %s; contact guard blind, pausing", r,
               !st.wrench_valid ? "missing" : (st.O_F_ext.allFinite() ? "stale" : "non-finite"));
    if (wrench_ok && a.blind) out.emit(hal::EventKind::kFaultReaction, "robot %zu: external wrench fresh; resuming", r);
    a.blind = !wrench_ok;

    robot::forward_kinematics(m, st.q, a.kin);
    const Vec3 ee = a.kin.world_T_tool.translation();
    a.path_length += (ee - a.last_ee).norm();
    a.last_ee = ee;

    // 2. Separation.
    const double d = nearest_keypoint(in.human, ee);
    a.min_separation = std::min(a.min_separation, d);
    double scale = std::clamp((d - p_.stop_distance_m) / (p_.slow_distance_m - p_.stop_distance_m), 0.0, 1.0);
    // Hysteresis: once stopped, resume only beyond stop + resume_margin, so tracking noise around the stop
    // distance does not toggle the robot every cycle.
    const bool stop = a.stopped ? d < p_.stop_distance_m + p_.resume_margin_m : scale <= 0.0;
    if (stop) scale = 0.0;
    if (stop != a.stopped)
      out.emit(hal::EventKind::kSafety, "robot %zu: co-worker at %.2f m; %s", r, d, stop ? "stopped" : "resuming");
    a.stopped = stop;

    // 3. Contact guard.
    if (wrench_ok && st.O_F_ext.head<3>().norm() > p_.contact_force_N && in.time_s >= a.pause_until) {
      out.emit(hal::EventKind::kSafety, "robot %zu: contact force %.1f N; pausing %.1f s", r,
               st.O_F_ext.head<3>().norm(), p_.contact_pause_s);
      a.pause_until = in.time_s + p_.contact_pause_s;
      ++a.contacts;
    }
    if (in.time_s < a.pause_until || a.blind) scale = 0.0;
    if (scale <= 0.0) a.stopped_time += dt, any_stopped = true;

    // 4. Trajectory: advance path time; a segment is a quintic, so scaling path time keeps it smooth in
    //    position; the derivatives scale with it (feed-forward consistent with the slowed motion).
    a.s += scale * dt;
    if (a.s >= p_.segment_time_s) {
      a.s -= p_.segment_time_s;
      a.segment = (a.segment + 1) % int(a.waypoints.size() - 1);
      ++a.waypoints_reached;
    }
    double sp, sv, sa;
    quintic(a.s / p_.segment_time_s, p_.segment_time_s, sp, sv, sa);
    const JointVector& q_from = a.waypoints[std::size_t(a.segment)];
    const JointVector& q_to = a.waypoints[std::size_t(a.segment) + 1];
    const JointVector delta = q_to - q_from;
    const JointVector q_d = q_from + sp * delta;
    // Telemetry for the log/report: where the end effector should be, and the separation rule's state.
    hal::RobotTelemetry& tm = out.telemetry.robots[r];
    robot::forward_kinematics(m, q_d, a.target_kin);
    tm.has_target = true;
    tm.O_T_EE_d = a.target_kin.world_T_tool;
    tm.separation_m = std::isfinite(d) ? d : hal::RobotTelemetry::kNaN;
    tm.protective_distance_m = p_.stop_distance_m;
    tm.speed_scale = scale;
    if (modes_[r] == hal::CommandMode::kPosition) {
      c.q_d = q_d;
      continue;
    }
    const JointVector qd_d = (scale * sv) * delta;
    const JointVector qdd_d = (scale * scale * sa) * delta;
    JointVector tau = robot::inverse_dynamics(m, st.q, st.dq, qdd_d) + p_.kp * (q_d - st.q) + p_.kd * (qd_d - st.dq);
    const JointVector limit = m.effort_limits();
    tau = tau.cwiseMax(-limit).cwiseMin(limit);
    if (!tau.allFinite()) tau = robot::gravity_torques(m, a.last_valid_q);  // cannot happen with finite inputs
    c.tau = tau;
  }
  out.task_state = any_held ? "holding (bad input)" : any_stopped ? "paused" : "moving";
}

std::vector<hal::Cell::Metric> DemoCell::metrics() const {
  std::vector<Metric> out;
  for (std::size_t r = 0; r < arms_.size(); ++r) {
    const Arm& a = arms_[r];
    const std::string p = "robot" + std::to_string(r) + ".";
    out.push_back({p + "waypoints_reached", double(a.waypoints_reached), ""});
    out.push_back({p + "ee_path_length", a.path_length, "m"});
    out.push_back({p + "min_separation", a.min_separation >= 1e9 ? -1.0 : a.min_separation, "m"});
    out.push_back({p + "time_stopped", a.stopped_time, "s"});
    out.push_back({p + "time_held_on_bad_input", a.held_time, "s"});
    out.push_back({p + "contact_pauses", double(a.contacts), ""});
  }
  return out;
}

}  // namespace cellmate::cells
