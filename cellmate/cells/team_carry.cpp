// cellmate/cells/team_carry.cpp — see team_carry.hpp.
#include "cellmate/cells/team_carry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "cellmate/robot/dynamics.hpp"

namespace cellmate::cells {
namespace {

bool finite(const JointVector& v) { return v.size() > 0 && v.allFinite(); }

}  // namespace

TeamCarryCell::TeamCarryCell(std::vector<robot::RobotModel> models, TeamCarryCellParams params)
    : models_(std::move(models)), p_(params) {}

void TeamCarryCell::start(const hal::CellInputs& in, hal::CellOutputs& out) {
  const std::size_t N = models_.size();
  out.commands.resize(N);
  out.telemetry.robots.resize(N);
  std::vector<JointVector> q0;
  kin_.clear();
  kin_.resize(N);
  last_valid_q_.clear();
  holding_.assign(N, 0);
  for (std::size_t r = 0; r < N; ++r) {
    const int n = models_[r].dof();
    JointVector q = JointVector::Zero(n);
    if (r < in.robots.size() && in.robots[r].q.size() == n && finite(in.robots[r].q)) q = in.robots[r].q;
    q0.push_back(q);
    last_valid_q_.push_back(q);
    robot::forward_kinematics(models_[r], q, kin_[r]);
    out.commands[r].mode = hal::CommandMode::kTorque;
    out.commands[r].tau = robot::gravity_torques(models_[r], q);
    out.commands[r].q_d = q;
  }
  auto c = safety::TeamCarry::create(models_, q0, p_.carry);
  if (!c) {
    start_error_ = c.error().message;
    carry_.reset();
    out.task_state = "failed";
    return;
  }
  carry_.emplace(std::move(*c));
  t_start_ = in.time_s;
  next_panel_t_ = in.time_s;
  out.task_state = "carrying";
}

const char* TeamCarryCell::failure() const noexcept {
  if (!carry_) return start_error_.c_str();
  if (!done_) return "the load did not reach the deposit station before the end of the run";
  return nullptr;
}

void TeamCarryCell::step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept {
  if (!carry_) {
    for (std::size_t r = 0; r < models_.size() && r < out.commands.size(); ++r)
      out.commands[r].tau = robot::gravity_torques(models_[r], last_valid_q_[r]);
    out.task_state = "failed";
    return;
  }
  const double dt = in.period_s > 0 ? in.period_s : 1e-3;
  t_now_ = in.time_s;
  const std::size_t N = models_.size();

  // Joint inputs.
  bool any_bad = false;
  for (std::size_t r = 0; r < N; ++r) {
    const hal::RobotState* st = r < in.robots.size() ? &in.robots[r] : nullptr;
    const int n = models_[r].dof();
    const bool ok = st && st->joints_valid && st->q.size() == n && st->dq.size() == n && finite(st->q) &&
                    finite(st->dq) && in.time_s - st->stamp_s <= p_.stale_joint_s;
    if (!ok && !holding_[r])
      out.emit(hal::EventKind::kFaultReaction, "robot %zu: joint state bad; holding, the team's path brakes", r);
    if (ok && holding_[r]) out.emit(hal::EventKind::kFaultReaction, "robot %zu: joint state valid again", r);
    holding_[r] = ok ? 0 : 1;
    any_bad = any_bad || !ok;
    if (ok) last_valid_q_[r] = st->q;
  }

  // The human point: the chest (midpoint of the shoulders), filtered derivatives.
  safety::TeamCarry::Input ci;
  ci.time_s = in.time_s, ci.dt_s = dt, ci.hold_request = any_bad;
  const hal::TrackedHuman& h = in.human;
  if (h.valid) {
    const Vec3 p = 0.5 * (h.shoulder[0] + h.shoulder[1]);
    if (p.allFinite() && std::isfinite(h.stamp_s)) {
      if (!have_human_) {
        p_f_ = p_prev_ = p, v_f_.setZero(), a_f_.setZero();
        human_stamp_ = h.stamp_s;
        have_human_ = true;
      } else if (h.stamp_s > human_stamp_) {
        // Cascaded first-order low-passes: the position, then the differences of the filtered position (velocity),
        // then the differences of the filtered velocity (acceleration). Raw differences of the 1 cm tracker noise at
        // 1 kHz are ~14 m/s.
        const double hdt = h.stamp_s - human_stamp_;
        const auto alpha = [hdt](double tau) { return hdt / (tau + hdt); };
        p_f_ += alpha(p_.position_filter_s) * (p - p_f_);
        const Vec3 v_new = v_f_ + alpha(p_.velocity_filter_s) * ((p_f_ - p_prev_) / hdt - v_f_);
        a_f_ += alpha(p_.accel_filter_s) * ((v_new - v_f_) / hdt - a_f_);
        v_f_ = v_new;
        p_prev_ = p_f_;
        human_stamp_ = h.stamp_s;
      }
    }
    ci.human.valid = true;
    ci.human.p = p_f_, ci.human.v = v_f_, ci.human.a = a_f_;
    ci.human_stamp_s = h.stamp_s;
  }
  carry_->step(ci, co_);
  const safety::TeamCarry::Output& o = co_;

  // Inner loop: computed torque on the reference.
  for (std::size_t r = 0; r < N && r < out.commands.size(); ++r) {
    const robot::RobotModel& m = models_[r];
    hal::RobotCommand& c = out.commands[r];
    if (holding_[r]) {
      c.tau = robot::gravity_torques(m, last_valid_q_[r]);
      continue;
    }
    const hal::RobotState& st = in.robots[r];
    const JointVector a = carry_->qdd_r(int(r)) + p_.kp_per_s2 * (carry_->q_r(int(r)) - st.q) +
                          p_.kd_per_s * (carry_->qd_r(int(r)) - st.dq);
    JointVector tau = robot::inverse_dynamics(m, st.q, st.dq, a);
    const JointVector limit = m.effort_limits();
    tau = tau.cwiseMax(-limit).cwiseMin(limit);
    if (!tau.allFinite()) {
      tau = robot::gravity_torques(m, last_valid_q_[r]);
      ++nonfinite_commands_;
    }
    c.tau = tau;
    robot::forward_kinematics(m, st.q, kin_[r]);
    max_tracking_error_ = std::max(
        max_tracking_error_, (kin_[r].world_T_tool.translation() - carry_->tool_pose(int(r)).translation()).norm());
    hal::RobotTelemetry& tm = out.telemetry.robots[r];
    tm.has_target = true;
    tm.O_T_EE_d = carry_->tool_pose(int(r));
    tm.separation_m = std::isfinite(o.distance_m) ? o.distance_m : hal::RobotTelemetry::kNaN;
    tm.protective_distance_m = p_.carry.d_min_m;
    // ṡ_r / ṡ_n: the path speed factor (NaN where the nominal does not move).
    const double sd_n = o.sd_r - o.dsd;
    tm.speed_scale = std::abs(sd_n) > 1e-6 ? o.sd_r / sd_n : hal::RobotTelemetry::kNaN;
  }

  // Metrics.
  using M = safety::TeamCarryMode;
  const double step_len = (o.centroid_r - last_centroid_r_).norm();
  if (o.switched_to_impedance) {
    ++impedance_phases_;
    if (first_ts_ < 0) {
      first_ts_ = in.time_s;
      F_before_ts_ = o.F;
      sd_r_at_ts_ = last_centroid_rd_.norm();
      jump_at_ts_ = have_last_ ? step_len : 0.0;
      jump_vel_at_ts_ = have_last_ ? (o.centroid_rd - last_centroid_rd_).norm() : 0.0;
      centroid_ts_ = carry_->centroid_at_switch();
    }
    if (o.scaling_reason == safety::ScalingReason::kReverseMotion) ++switch_reverse_motion_;
    if (o.scaling_reason == safety::ScalingReason::kEndOvershoot) ++switch_end_overshoot_;
    if (o.scaling_status != safety::ScalingStatus::kAbort) ++switches_not_on_abort_;
    out.emit(hal::EventKind::kSafety, "scaling cannot keep F >= F_min (%s): impedance mode, F = %.2f",
             safety::to_string(o.scaling_reason), o.F);
  }
  if (o.restored) {
    if (first_restore_t_ < 0) {
      first_restore_t_ = in.time_s;
      restore_error_ = (o.centroid_r - centroid_ts_).norm();
    }
    out.emit(hal::EventKind::kSafety, "repulsion over, sigma_r back at sigma_r(t_s): path resumed");
  }
  if (have_last_ && !o.switched_to_impedance) max_step_ = std::max(max_step_, step_len);
  if (o.mode == M::kImpedance) {
    impedance_time_ += dt;
    if (first_restore_t_ < 0 && std::isfinite(o.F)) F_max_impedance_ = std::max(F_max_impedance_, o.F);
  }
  const bool scaling_active = o.mode == M::kScaling && (o.ds != 0.0 || o.dsd != 0.0);
  if (o.mode == M::kScaling && !o.switched_to_impedance && std::isfinite(o.F) &&
      (scaling_active || o.F <= o.F_min + p_.carry.scaling.activation_band)) {
    if (o.F < min_F_scaling_) min_F_scaling_ = o.F, min_F_margin_time_ = in.time_s;
    if (!o.stalled && !stalled_before_) min_F_moving_ = std::min(min_F_moving_, o.F);
  }
  stalled_before_ = o.stalled;
  if (scaling_active) {
    scaling_time_ += dt;
    if (first_scaling_t_ < 0) first_scaling_t_ = in.time_s;
    last_scaling_t_ = in.time_s;
  }
  if (o.ds < ds_min_) ds_min_ = o.ds, ds_min_t_ = in.time_s;
  if (o.mode == M::kHold) hold_time_ += dt;
  if (o.stalled) stall_time_ += dt;
  max_formation_error_ = std::max(max_formation_error_, o.formation_error_m);
  if (std::isfinite(o.distance_m)) min_distance_ = std::min(min_distance_, o.distance_m);
  if (o.mode != last_mode_)
    out.emit(hal::EventKind::kTaskState, "mode %s -> %s", safety::to_string(last_mode_), safety::to_string(o.mode));
  last_mode_ = o.mode;
  last_centroid_r_ = o.centroid_r, last_centroid_rd_ = o.centroid_rd;
  have_last_ = true;
  if (o.mode == M::kDone) {
    if (done_since_ < 0) done_since_ = in.time_s;
    if (in.time_s - done_since_ >= p_.settle_s) done_ = true;
  }

  // Panel: F, F_min, Δs, σ_r at 10 Hz.
  if (in.time_s >= next_panel_t_) {
    next_panel_t_ = in.time_s + 0.1;
    const int len = std::snprintf(
        panel_.data(), panel_.size(),
        "{\"id\": \"team_carry\", \"kind\": \"table\", \"title\": \"P01 team index\", \"columns\": [\"quantity\", "
        "\"value\"], \"rows\": [[\"mode\", \"%s\"], [\"F\", \"%.2f\"], [\"F_min\", \"%.2f\"], [\"delta s\", "
        "\"%.4f\"], [\"s_r\", \"%.4f\"], [\"sigma_r centroid\", \"%.3f %.3f %.3f\"], [\"|f_r|\", \"%.2f\"], [\"d "
        "(eq. 23)\", \"%.2f\"]]}",
        safety::to_string(o.mode), std::isfinite(o.F) ? o.F : -1.0, o.F_min, o.ds, o.s_r, o.centroid_r.x(),
        o.centroid_r.y(), o.centroid_r.z(), o.f_r_norm, std::isfinite(o.distance_m) ? o.distance_m : -1.0);
    if (len > 0 && len < int(panel_.size())) {
      out.telemetry.panels[0].json = std::string_view(panel_.data(), std::size_t(len));
      out.telemetry.panels[0].version = ++panel_version_;
    }
  }
  // Time series for the report's plots (panels of kind "scalars"): F and F_min, Δs and Δṡ, σ_r's centroid, 20 Hz.
  if (in.time_s >= next_series_t_) {
    next_series_t_ = in.time_s + 0.05;
    const double F = std::isfinite(o.F) ? o.F : -1.0;
    const int n1 = std::snprintf(series_[0].data(), series_[0].size(),
                                 "{\"id\": \"F\", \"kind\": \"scalars\", \"title\": \"Team safety index F vs F_min "
                                 "(P01 eq. (22); -1: nobody tracked)\", \"unit\": \"\", \"values\": {\"F\": %.4f, "
                                 "\"F_min\": %.4f, \"impedance\": %d}}",
                                 F, o.F_min, o.mode == M::kImpedance ? 1 : 0);
    const int n2 = std::snprintf(series_[1].data(), series_[1].size(),
                                 "{\"id\": \"delta_s\", \"kind\": \"scalars\", \"title\": \"Trajectory scaling: "
                                 "delta s, its rate, s_r (P01 eq. (24))\", \"unit\": \"\", \"values\": {\"delta s\": "
                                 "%.6f, \"delta s dot\": %.6f, \"s_r\": %.6f}}",
                                 o.ds, o.dsd, o.s_r);
    const int n3 = std::snprintf(series_[2].data(), series_[2].size(),
                                 "{\"id\": \"sigma_r\", \"kind\": \"scalars\", \"title\": \"Reference sigma_r: the "
                                 "team centroid (world)\", \"unit\": \"m\", \"values\": {\"x\": %.5f, \"y\": %.5f, "
                                 "\"z\": %.5f}}",
                                 o.centroid_r.x(), o.centroid_r.y(), o.centroid_r.z());
    const int lens[3] = {n1, n2, n3};
    for (int k = 0; k < 3; ++k)
      if (lens[k] > 0 && lens[k] < int(series_[std::size_t(k)].size())) {
        out.telemetry.panels[std::size_t(k) + 1].json =
            std::string_view(series_[std::size_t(k)].data(), std::size_t(lens[k]));
        out.telemetry.panels[std::size_t(k) + 1].version = ++series_version_;
      }
  }
  out.task_state = o.mode == M::kDone        ? "done"
                   : o.mode == M::kImpedance ? "impedance"
                   : o.mode == M::kHold      ? "hold"
                   : scaling_active          ? "scaling"
                                             : "carrying";
}

std::vector<hal::Cell::Metric> TeamCarryCell::metrics() const {
  std::vector<Metric> m;
  const auto add = [&](const char* name, double v, const char* unit) { m.push_back({name, v, unit}); };
  if (!carry_) return m;
  const safety::TeamCarry& c = *carry_;
  add("f_min", c.f_min(), "");
  add("min_F_scaling", min_F_scaling_ >= 1e300 ? -1.0 : min_F_scaling_, "");
  add("min_F_scaling_t", min_F_margin_time_, "s");
  add("min_F_scaling_moving", min_F_moving_ >= 1e300 ? -1.0 : min_F_moving_, "");
  add("scaling_time", scaling_time_, "s");
  add("first_scaling_t", first_scaling_t_, "s");
  add("delta_s_min", ds_min_, "");
  add("delta_s_min_t", ds_min_t_, "s");
  add("delta_s_final", co_.ds, "");
  add("delta_sd_final", co_.dsd, "1/s");
  add("impedance_phases", impedance_phases_, "");
  add("t_s", first_ts_, "s");
  add("impedance_time", impedance_time_, "s");
  add("restore_t", first_restore_t_, "s");
  add("F_at_t_s", F_before_ts_, "");
  add("F_max_impedance", F_max_impedance_ <= -1e300 ? -1.0 : F_max_impedance_, "");
  add("centroid_speed_before_t_s", sd_r_at_ts_, "m/s");
  add("switches_on_reverse_motion", switch_reverse_motion_, "");
  add("switches_on_end_overshoot", switch_end_overshoot_, "");
  add("switches_not_on_abort", switches_not_on_abort_, "");
  add("sigma_r_jump_at_t_s", jump_at_ts_, "m");
  add("sigma_r_velocity_jump_at_t_s", jump_vel_at_ts_, "m/s");
  add("sigma_r_max_step", max_step_, "m");
  add("restore_error", restore_error_, "m");
  add("formation_error_max", max_formation_error_, "m");
  add("tracking_error_max", max_tracking_error_, "m");
  add("min_distance", min_distance_ >= 1e300 ? -1.0 : min_distance_, "m");
  add("hold_time", hold_time_, "s");
  add("stall_time", stall_time_, "s");
  add("s_r_final", co_.s_r, "");
  add("centroid_goal_error", (co_.centroid - c.params().centroid_goal).norm(), "m");
  add("done", done_ ? 1.0 : 0.0, "");
  add("nonfinite_commands", nonfinite_commands_, "");
  return m;
}

}  // namespace cellmate::cells
