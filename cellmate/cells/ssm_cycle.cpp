// cellmate/cells/ssm_cycle.cpp — see ssm_cycle.hpp.
#include "cellmate/cells/ssm_cycle.hpp"

#include "cellmate/robot/dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace cellmate::cells {

Result<std::unique_ptr<SsmCycleCell>> SsmCycleCell::create(const robot::RobotModel& model, hal::CommandMode mode,
                                                           const SsmCycleParams& p) {
  if (p.depth_sensor.empty() && p.source == PeopleSource::kPerceived)
    return make_error(ErrorCode::kInvalidArgument, "ssm_cycle: no depth camera bound");
  if (!(p.segment_time_s > 0) || !(p.standstill_joint_speed > 0) || !(p.rated_speed_m_per_s > 0))
    return make_error(ErrorCode::kInvalidArgument, "ssm_cycle: segment_time, standstill and rated speed must be > 0");
  PeopleSafetyParams pp;
  pp.source = p.source;
  if (!p.depth_sensor.empty()) pp.depth_sensors.push_back(p.depth_sensor);
  if (!p.depth2_sensor.empty()) pp.depth_sensors.push_back(p.depth2_sensor);
  pp.thermal_sensor = p.thermal_sensor;
  pp.people.stride = p.stride;
  pp.people.cluster.min_points = p.min_cluster_points;
  pp.background_frames = p.background_frames;
  pp.max_frame_age_s = p.max_frame_age_s;
  pp.simulated_detector = p.simulated_detector;
  pp.people.person_min_C = p.person_min_C;
  pp.box_pad_px = 3.0;
  pp.ssm.adaptive = p.adaptive;
  pp.rated_speed_m_per_s = p.rated_speed_m_per_s;  // the constant S's v_R (eq. (1), L2043)
  pp.ssm.ssm.min_speed_factor = p.min_speed_factor;
  pp.ssm.ssm.sensor_uncertainty_m = p.sensor_uncertainty_m;
  pp.ssm.max_points_age_s = p.max_frame_age_s;
  auto ps = PeopleSafety::create(pp, {model});
  if (!ps) return make_error(ps.error().code, "ssm_cycle: " + ps.error().message);
  std::unique_ptr<SsmCycleCell> c(new SsmCycleCell(model, mode));
  c->p_ = p;
  c->ps_.emplace(std::move(*ps));
  return c;
}

std::pair<double, double> best_delay(const std::vector<std::array<float, 2>>& s, int ia, int ib, double period,
                                     double max_lag) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const int n = int(s.size()), h = std::max(1, int(std::lround(0.025 / period)));
  std::vector<double> da(std::size_t(n), kNaN), db(std::size_t(n), kNaN);
  for (int i = h; i + h < n; ++i) {
    const auto d = [&](int c) {
      const double v = (double(s[std::size_t(i + h)][std::size_t(c)]) - double(s[std::size_t(i - h)][std::size_t(c)])) /
                       (2 * h * period);
      return std::isfinite(v) ? v : kNaN;
    };
    da[std::size_t(i)] = d(ia), db[std::size_t(i)] = d(ib);
  }
  const int kmax = int(std::lround(max_lag / period));
  std::vector<double> c(std::size_t(kmax + 1), kNaN);
  for (int k = 0; k <= kmax; ++k) {
    double sab = 0, saa = 0, sbb = 0;
    long m = 0;
    for (int i = k; i < n; ++i) {
      const double a = da[std::size_t(i - k)], b = db[std::size_t(i)];
      if (!std::isfinite(a) || !std::isfinite(b)) continue;
      sab += a * b, saa += a * a, sbb += b * b, ++m;
    }
    if (m > 200 && saa > 0 && sbb > 0) c[std::size_t(k)] = sab / std::sqrt(saa * sbb);
  }
  int best = -1;
  for (int k = 0; k <= kmax; ++k)
    if (std::isfinite(c[std::size_t(k)]) && (best < 0 || c[std::size_t(k)] > c[std::size_t(best)])) best = k;
  if (best < 0) return {kNaN, kNaN};
  double frac = 0.0;  // parabola through the peak and its neighbours
  if (best > 0 && best < kmax && std::isfinite(c[std::size_t(best - 1)]) && std::isfinite(c[std::size_t(best + 1)])) {
    const double y0 = c[std::size_t(best - 1)], y1 = c[std::size_t(best)], y2 = c[std::size_t(best + 1)];
    const double den = y0 - 2 * y1 + y2;
    if (den < 0) frac = std::clamp(0.5 * (y0 - y2) / den, -0.5, 0.5);
  }
  return {(best + frac) * period, c[std::size_t(best)]};
}

void SsmCycleCell::start(const hal::CellInputs& in, hal::CellOutputs& out) {
  lag_.clear();
  lag_.reserve(kLagSamples);
  lag_next_t_ = in.time_s;
  out.commands.resize(1);
  out.telemetry.robots.resize(1);
  const int n = model_.dof();
  JointVector q0 = JointVector::Zero(n);
  if (!in.robots.empty() && in.robots[0].q.size() == n && in.robots[0].q.allFinite()) q0 = in.robots[0].q;
  const double w = p_.swing_rad, scale[3] = {1.0, 0.5, -0.5};
  std::vector<safety::QuinticPath::Waypoint> wps;
  for (int s = 0; s < 4; ++s) {
    const double sign = s == 1 ? 1.0 : s == 2 ? -1.0 : 0.0;
    JointVector q = q0;
    for (int j = 0, k = 0; j < n && k < 3; ++j) {
      if (model_.joints()[std::size_t(j)].type != robot::JointType::kRevolute) continue;
      const auto& lim = model_.joints()[std::size_t(j)].limits;
      q[j] = std::clamp(q0[j] + sign * scale[k++] * w, lim.lower + 0.05, lim.upper - 0.05);
    }
    wps.push_back({s * p_.segment_time_s, q, {}, {}});
  }
  auto path = safety::QuinticPath::create(std::move(wps));
  safety::TimeScalingParams tp;
  tp.control_period_s = in.period_s > 0 ? in.period_s : 0.001;
  if (path) scaler_.emplace(std::move(*path), tp);
  q_cmd_ = q0;
  have_cmd_ = true;
  so_.q = q0, so_.dq = JointVector::Zero(n), so_.ddq = JointVector::Zero(n);
  out.commands[0].mode = mode_;
  out.commands[0].q_d = q0;
  out.commands[0].tau = JointVector::Zero(n);
  cycle_start_ = in.time_s;
}

void SsmCycleCell::perceive(const hal::CellInputs& in, hal::CellOutputs&) {
  FrameTruth ft;
  bool have_truth = false;
  if (truth_) have_truth = truth_(t_) && t_.valid;
  ft.known = have_truth;
  if (have_truth) ft.thermal_box_points = std::span<const Vec3>(t_.body.data(), std::size_t(t_.body_count));
  const long before = ps_->frames();
  ps_->perceive(in, ft);
  if (ps_->frames() == before || !have_truth || p_.source != PeopleSource::kPerceived) return;
  // Per-frame detection score against the true pelvis.
  ++frames_;
  const perception::PeoplePipeline& pl = ps_->pipeline();
  const perception::PinholeCamera& cam = pl.camera(0);
  const Vec3 pc = cam.world_T_camera.inverse() * t_.pelvis;
  const double u = cam.fx * pc.x() / pc.z() + cam.cx, v = cam.fy * pc.y() / pc.z() + cam.cy;
  const bool present = pc.z() > pl.params().background.min_depth_m && pc.z() < pl.params().background.max_depth_m &&
                       u >= 0 && u < cam.width && v >= 0 && v < cam.height;
  bool hit = false;
  bool far = false, prop_hit = false, prop_unchecked = false;
  for (const perception::Person& p : ps_->people()) {
    const double e = (p.centroid.head<2>() - t_.pelvis.head<2>()).norm();
    if (!hit && e < 0.5) {
      hit = true;
      ++tp_;
    } else {
      ++fp_;
    }
    far = far || e > 1.0;
    for (int k = 0; k < t_.prop_count; ++k)
      if (e > 0.5 && (p.centroid.head<2>() - t_.props[std::size_t(k)].head<2>()).norm() < 0.25)
        (p.checked ? prop_hit : prop_unchecked) = true;
  }
  props_as_person_ += prop_hit;
  props_unchecked_ += prop_unchecked;
  far_frames_ += far;
  for (const perception::ClusterInfo& ci : pl.clusters())
    thermal_rejected_ += ci.verdict == perception::ClusterVerdict::kNotWarm;
  if (present) {
    ++present_frames_;
    detected_frames_ += hit;
  }
}

void SsmCycleCell::step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept {
  const double dt = in.period_s > 0 && std::isfinite(in.period_s) ? in.period_s : 0.0;
  ps_->step(in, pso_);
  const PeopleSafety::RobotResult& rr = pso_.robots[0];
  const hal::RobotState* rs = in.robots.empty() ? nullptr : &in.robots[0];
  const bool joints_ok = rs && rs->joints_valid && rs->q.size() == model_.dof() && rs->q.allFinite() &&
                         rs->dq.size() == model_.dof() && rs->dq.allFinite();
  double k = joints_ok ? rr.k : 0.0;
  if (!std::isfinite(k)) k = 0.0;
  if (rr.reason != PeopleSafetyReason::kNone) unsafe_input_s_ += dt;
  if (scaler_) {
    scaler_->step(k, so_);
    if (so_.q.allFinite() && so_.q.size() == model_.dof()) q_cmd_ = so_.q;
    if (so_.reason == safety::TimeScalingReason::kFinished) {
      ++cycles_;
      cycle_time_sum_ += in.time_s - cycle_start_;
      cycle_start_ = in.time_s;
      scaler_->reset(scaler_->path().start_s(), so_.k);
    }
  }
  out.commands[0].mode = mode_;
  out.commands[0].q_d = q_cmd_;
  if (mode_ == hal::CommandMode::kTorque) {
    JointVector tau = JointVector::Zero(model_.dof());
    if (joints_ok && so_.dq.size() == model_.dof() && so_.ddq.allFinite() && so_.dq.allFinite()) {
      const JointVector qdd = so_.ddq + p_.kp * (q_cmd_ - rs->q) + p_.kd * (so_.dq - rs->dq);
      tau = robot::inverse_dynamics(model_, rs->q, rs->dq, qdd);
    } else if (rs && rs->q.size() == model_.dof() && rs->q.allFinite()) {
      tau = robot::gravity_torques(model_, rs->q);  // hold: gravity compensation
    }
    const JointVector lim = model_.effort_limits();
    for (int j = 0; j < tau.size(); ++j) tau[j] = std::isfinite(tau[j]) ? std::clamp(tau[j], -lim[j], lim[j]) : 0.0;
    out.commands[0].tau = tau;
  }
  out.commands[0].gripper_width_m = -1.0;
  out.task_state = so_.k <= 0.0 ? "stopped" : so_.k < 1.0 ? "reduced" : "cycling";
  const double S = rr.ssm.protective.total_m;
  if (rr.reason == PeopleSafetyReason::kNone && std::isfinite(S) && S > 0)
    last_S_ = S, last_warn_ = rr.ssm.warning_distance_m;
  hal::RobotTelemetry& tel = out.telemetry.robots[0];
  tel.separation_m = rr.reason == PeopleSafetyReason::kNone ? rr.ssm.pair.distance_m : hal::RobotTelemetry::kNaN;
  tel.protective_distance_m = last_S_;
  tel.warning_distance_m = last_warn_ > 0 ? last_warn_ : hal::RobotTelemetry::kNaN;
  tel.speed_scale = so_.k;

  // ---- evaluation against ground truth (metrics only) ----------------------------------------------------------
  if (so_.k <= 0.0)
    stopped_s_ += dt;
  else if (so_.k < 1.0)
    reduced_s_ += dt;
  // Resumes: k back above 0 after a stop that followed a moving phase (the stop of the start, while the background
  // is learned, is not counted).
  if (so_.k > 0.0 && last_k_ <= 0.0 && ran_) ++resumes_;
  if (so_.k <= 0.0 && last_k_ > 0.0) ran_ = true;
  last_k_ = so_.k;
  // The robot's speed from the measured q over kSpeedWindow steps (not the velocity reading: a joint oscillating at
  // the sampling rate in place reads a speed without going anywhere).
  double qd_max = 0.0;
  if (joints_ok) {
    const int w = std::min(n_hist_, kSpeedWindow);
    if (w > 0 && dt > 0)
      qd_max =
          (rs->q - q_hist_[std::size_t((hist_i_ + kSpeedWindow - w) % kSpeedWindow)]).cwiseAbs().maxCoeff() / (w * dt);
    q_hist_[std::size_t(hist_i_)] = rs->q;
    hist_i_ = (hist_i_ + 1) % kSpeedWindow;
    n_hist_ = std::min(n_hist_ + 1, kSpeedWindow);
  }
  // Driven: the robot's own motion — its path runs (k > 0), or k reached 0 less than T_S ago (the stop the
  // protective distance budgets). Moving with k = 0 for longer is motion the robot does not make: pushed by the
  // co-worker or by an object the co-worker moves (the avatar is kinematic: it pushes whatever it touches), counted
  // apart (time_pushed_while_stopped) — the domain of PFL, not SSM.
  if (so_.k > 0.0)
    k0_since_ = -1.0;
  else if (k0_since_ < 0)
    k0_since_ = in.time_s;
  const bool driven = so_.k > 0.0 || in.time_s - k0_since_ < ps_->params().ssm.ssm.stopping_time_s;
  const bool moving = qd_max > p_.standstill_joint_speed && driven;
  if (moving) moving_s_ += dt;
  if (qd_max > p_.standstill_joint_speed && !driven) pushed_s_ += dt;
  const bool truth_ok = truth_ && truth_(t_) && t_.valid && std::isfinite(t_.distance_m);
  if (in.time_s + 1e-9 >= lag_next_t_ && lag_.size() < lag_.capacity()) {
    lag_next_t_ += kLagPeriod_s;
    constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
    const bool near = truth_ok && t_.distance_m < 2.5;
    const bool perc = near && rr.reason == PeopleSafetyReason::kNone && rr.ssm.pair.found;
    lag_.push_back({near ? float(t_.distance_m) : kNaNf, perc ? float(rr.ssm.pair.distance_m) : kNaNf});
  }
  if (!truth_ok) return;
  const double d = t_.distance_m;
  min_true_d_ = std::min(min_true_d_, d);
  if (moving && last_S_ > 0) {
    min_margin_ = std::min(min_margin_, d - last_S_);
    const bool v = d < last_S_;
    violation_steps_ += v;
    violations_ += v && !in_violation_;
    in_violation_ = v;
  } else {
    in_violation_ = false;
  }
  if (rr.reason == PeopleSafetyReason::kNone && rr.ssm.pair.found && d < 2.0) {
    const double e = std::abs(rr.ssm.pair.distance_m - d);
    err_sum_ += e, ++err_n_, err_max_ = std::max(err_max_, e);
    const double signed_e = std::isfinite(rr.ssm.pair.distance_m) ? rr.ssm.pair.distance_m - d : kErrHi;
    const int b = std::clamp(int(std::floor((signed_e - kErrLo) / kErrBin)), 0, int(err_hist_.size()) - 1);
    ++err_hist_[std::size_t(b)];
  }
  // Latency: the true k (same curve, d_true) leaving 1 against the perceived own k leaving 1.
  if (last_S_ > 0) {
    const double k_true = safety::speed_factor(d, last_S_, last_warn_, ps_->params().ssm.ssm.blend);
    const bool perc_low = rr.reason == PeopleSafetyReason::kNone && rr.ssm.own_speed_factor < 1.0;
    const bool true_low = k_true < 1.0;
    if (perc_low && !k_perc_low_) {
      t_perc_onset_ = in.time_s;
      if (t_true_onset_ >= 0) {
        const double l = in.time_s - t_true_onset_;
        lat_sum_ += l, ++lat_n_, lat_max_ = std::max(lat_max_, l);
        t_true_onset_ = -1.0;
      }
    }
    if (true_low && !k_true_low_) {
      if (perc_low && in.time_s - t_perc_onset_ < 2.0) {
        const double l = t_perc_onset_ - in.time_s;
        lat_sum_ += l, ++lat_n_, lat_max_ = std::max(lat_max_, l);
      } else if (!perc_low) {
        t_true_onset_ = in.time_s;
      }
    }
    if (!true_low) t_true_onset_ = -1.0;
    k_true_low_ = true_low, k_perc_low_ = perc_low;
  }
}

bool SsmCycleCell::ssm_sample(int robot, safety::SsmSample& out) const noexcept {
  if (robot != 0) return false;
  out = pso_.robots[0].sample;
  return true;
}

const char* SsmCycleCell::failure() const noexcept {
  if (!scaler_) return "ssm_cycle: the cyclic path could not be built";
  if (p_.source == PeopleSource::kPerceived && !ps_->ready() && cycles_ == 0)
    return "ssm_cycle: the people pipeline never learned its background (no depth/thermal frames?)";
  return nullptr;
}

std::vector<hal::Cell::Metric> SsmCycleCell::metrics() const {
  const auto nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<Metric> m;
  m.push_back({"cycles", double(cycles_), ""});
  m.push_back({"cycle_time", cycles_ ? cycle_time_sum_ / double(cycles_) : nan, "s"});
  m.push_back({"time_stopped", stopped_s_, "s"});
  m.push_back({"time_reduced", reduced_s_, "s"});
  m.push_back({"time_moving", moving_s_, "s"});
  m.push_back({"resumes", double(resumes_), ""});  // k back above 0 after a stop (the start's learning stop apart)
  m.push_back({"time_unsafe_input", unsafe_input_s_, "s"});
  m.push_back({"time_pushed_while_stopped", pushed_s_, "s"});
  m.push_back({"min_d_minus_S", std::isfinite(min_margin_) ? min_margin_ : nan, "m"});
  m.push_back({"min_true_distance", std::isfinite(min_true_d_) ? min_true_d_ : nan, "m"});
  m.push_back({"ssm_violation_steps", double(violation_steps_), ""});
  m.push_back({"ssm_violations", double(violations_), ""});
  m.push_back({"frames", double(frames_), ""});
  m.push_back({"detection_precision", tp_ + fp_ ? double(tp_) / double(tp_ + fp_) : nan, ""});
  m.push_back({"detection_recall", present_frames_ ? double(detected_frames_) / double(present_frames_) : nan, ""});
  m.push_back({"present_frames", double(present_frames_), ""});
  m.push_back({"far_people_frames", double(far_frames_), ""});
  m.push_back({"thermal_rejected_clusters", double(thermal_rejected_), ""});
  m.push_back({"props_taken_as_person", double(props_as_person_), ""});
  m.push_back({"props_unchecked_as_person", double(props_unchecked_), ""});
  m.push_back({"closest_error_mean", err_n_ ? err_sum_ / double(err_n_) : nan, "m"});
  m.push_back({"closest_error_max", err_n_ ? err_max_ : nan, "m"});
  // The signed error d_perceived − d_true (> 0: the cell thinks the person farther than they are), its 99th and 99.9th
  // percentiles: what the sensor uncertainty Z_S of eq. (1) must cover (bins of 1 cm, upper edge reported).
  for (const double q : {0.99, 0.999}) {
    double v = nan;
    long acc = 0;
    for (std::size_t b = 0; b < err_hist_.size() && err_n_ > 0; ++b) {
      acc += err_hist_[b];
      if (double(acc) >= q * double(err_n_)) {
        v = kErrLo + kErrBin * double(b + 1);
        break;
      }
    }
    m.push_back({q == 0.99 ? "closest_error_p99" : "closest_error_p999", v, "m"});
  }
  const auto [pd, pc] = best_delay(lag_, 0, 1, kLagPeriod_s, 0.5);
  m.push_back({"perception_delay", pd, "s"});
  m.push_back({"perception_delay_corr", pc, ""});
  m.push_back({"latency_mean", lat_n_ ? lat_sum_ / double(lat_n_) : nan, "s"});
  m.push_back({"latency_max", lat_n_ ? lat_max_ : nan, "s"});
  m.push_back({"latency_approaches", double(lat_n_), ""});
  return m;
}

}  // namespace cellmate::cells
