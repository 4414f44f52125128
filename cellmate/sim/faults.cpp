// cellmate/sim/faults.cpp — see faults.hpp.
#include "cellmate/sim/faults.hpp"

#include <algorithm>
#include <cmath>

namespace cellmate::sim {

using io::FaultKind;

FaultSchedule::FaultSchedule(const std::vector<io::FaultSpec>& faults, const std::vector<std::string>& sensor_ids,
                             const std::vector<std::string>& robot_ids, const std::string& human_id)
    : faults_(faults),
      by_sensor_(sensor_ids.size()),
      by_robot_(robot_ids.size()),
      slip_by_robot_(robot_ids.size()),
      triggered_(faults.size(), 0) {
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const io::FaultSpec& f = faults_[i];
    if (f.kind == FaultKind::kHumanSpeedOverride) {
      if (f.target.empty() || f.target == human_id) human_.push_back(int(i));
      continue;
    }
    if (f.kind == FaultKind::kJointTorqueBias || f.kind == FaultKind::kGraspSlip) {
      auto& per_robot = f.kind == FaultKind::kGraspSlip ? slip_by_robot_ : by_robot_;
      for (std::size_t r = 0; r < robot_ids.size(); ++r)
        if (robot_ids[r] == f.target) per_robot[r].push_back(int(i));
      continue;
    }
    for (std::size_t s = 0; s < sensor_ids.size(); ++s)
      if (sensor_ids[s] == f.target) by_sensor_[s].push_back(int(i));
  }
}

SensorFaultEffect FaultSchedule::sensor_effect(int sensor, double t) const noexcept {
  SensorFaultEffect e;
  if (sensor < 0 || std::size_t(sensor) >= by_sensor_.size()) return e;
  for (int i : by_sensor_[std::size_t(sensor)]) {
    const io::FaultSpec& f = faults_[std::size_t(i)];
    if (!active(f, t)) continue;
    triggered_[std::size_t(i)] = 1;
    switch (f.kind) {
      case FaultKind::kSensorDropout:
        e.dropout = true;
        break;
      case FaultKind::kSensorStale:
        e.stale = true;
        break;
      case FaultKind::kSensorNan:
        e.nan = true;
        e.nan_channel = f.channel;
        break;
      case FaultKind::kNoiseBurst:
        e.extra_noise = std::max(e.extra_noise, f.magnitude);
        break;
      case FaultKind::kWrenchSpike:
        e.spike += f.magnitude;
        e.spike_channel = f.channel;
        break;
      case FaultKind::kLatency:
        e.latency_s = std::max(e.latency_s, f.magnitude);
        break;
      case FaultKind::kCameraBlackout:
        e.blackout = true;
        break;
      case FaultKind::kFrameDrop:
        e.frame_drop = true;
        break;
      case FaultKind::kJointTorqueBias:
      case FaultKind::kHumanSpeedOverride:
      case FaultKind::kGraspSlip:
        break;
    }
  }
  return e;
}

double FaultSchedule::torque_bias(int robot, int joint, double t) const noexcept {
  if (robot < 0 || std::size_t(robot) >= by_robot_.size()) return 0.0;
  double bias = 0.0;
  for (int i : by_robot_[std::size_t(robot)]) {
    const io::FaultSpec& f = faults_[std::size_t(i)];
    if (!active(f, t) || (f.channel >= 0 && f.channel != joint)) continue;
    triggered_[std::size_t(i)] = 1;
    bias += f.magnitude;
  }
  return bias;
}

double FaultSchedule::grip_friction_scale(int robot, double t) const noexcept {
  if (robot < 0 || std::size_t(robot) >= slip_by_robot_.size()) return 1.0;
  double scale = 1.0;
  for (int i : slip_by_robot_[std::size_t(robot)]) {
    const io::FaultSpec& f = faults_[std::size_t(i)];
    if (!active(f, t)) continue;
    triggered_[std::size_t(i)] = 1;
    scale *= f.magnitude;
  }
  return scale;
}

double FaultSchedule::human_speed_cap(double t) const noexcept {
  double cap = -1.0;
  for (int i : human_) {
    const io::FaultSpec& f = faults_[std::size_t(i)];
    if (!active(f, t)) continue;
    triggered_[std::size_t(i)] = 1;
    cap = cap < 0 ? f.magnitude : std::min(cap, f.magnitude);
  }
  return cap;
}

}  // namespace cellmate::sim
