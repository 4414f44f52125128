// cellmate/sim/faults.hpp — the scenario's injected faults, as the simulator applies them to readings.
//
// A fault is active on [start, start + duration). Effects on a sensor reading (several may combine):
//   sensor_dropout   no reading is published (consumers see valid = false)
//   sensor_stale     the last reading is published again, with its old stamp (a frozen driver)
//   sensor_nan       the value of `channel` (all channels when −1) becomes NaN, stamp fresh
//   noise_burst      extra gaussian noise of stddev `magnitude` on every channel
//   wrench_spike     `magnitude` (N) added to `channel` (force z when −1) of a wrench or F/T reading
//   latency          readings are published `magnitude` s late
//   camera_blackout  the frame is black / all-invalid (a covered lens)
//   frame_drop       no new camera frame (the previous one stays, with its stamp)
// Not on sensors: joint_torque_bias adds `magnitude` N·m to `channel` (all when −1) of a robot's applied
// torque; human_speed_override caps the co-worker's speed at `magnitude` m/s; grasp_slip scales the friction of
// the gripper pads of robot `target` by `magnitude` (0 = frictionless, all three coefficients: sliding,
// torsional, rolling), so a held object slips out under its own weight and the arm's accelerations. The pads
// have the highest contact priority (cell_world.hpp), so their friction is the contact's. Several active
// grasp_slip faults on one robot multiply.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "cellmate/io/scenario.hpp"

namespace cellmate::sim {

struct SensorFaultEffect {
  bool dropout = false;
  bool stale = false;
  bool nan = false;
  int nan_channel = -1;
  double extra_noise = 0.0;
  double spike = 0.0;
  int spike_channel = -1;
  double latency_s = 0.0;
  bool blackout = false;
  bool frame_drop = false;
  bool any() const noexcept {
    return dropout || stale || nan || extra_noise > 0 || spike != 0 || latency_s > 0 || blackout || frame_drop;
  }
};

/// The faults of a scenario, indexed by target once so that queries per step are cheap and allocation-free.
class FaultSchedule {
 public:
  FaultSchedule() = default;
  /// `sensor_ids` and `robot_ids` give the indices the queries use.
  FaultSchedule(const std::vector<io::FaultSpec>& faults, const std::vector<std::string>& sensor_ids,
                const std::vector<std::string>& robot_ids, const std::string& human_id);

  /// Combined effect of the faults active on sensor `sensor` at time t (s).
  SensorFaultEffect sensor_effect(int sensor, double t) const noexcept;
  /// Torque bias on joint `joint` of robot `robot` at time t (N·m).
  double torque_bias(int robot, int joint, double t) const noexcept;
  /// Factor on robot `robot`'s gripper pad friction at time t: 1 when no grasp_slip is active.
  double grip_friction_scale(int robot, double t) const noexcept;
  /// Speed cap on the co-worker at time t (m/s), < 0 when none.
  double human_speed_cap(double t) const noexcept;

  const std::vector<io::FaultSpec>& faults() const noexcept { return faults_; }
  /// Whether fault i was active at some time up to now (recorded by the queries).
  bool triggered(std::size_t i) const noexcept { return triggered_[i] != 0; }

 private:
  static bool active(const io::FaultSpec& f, double t) noexcept {
    return t >= f.start_s && t < f.start_s + f.duration_s;
  }
  std::vector<io::FaultSpec> faults_;
  std::vector<std::vector<int>> by_sensor_;      // fault indices per sensor
  std::vector<std::vector<int>> by_robot_;       // joint_torque_bias
  std::vector<std::vector<int>> slip_by_robot_;  // grasp_slip
  std::vector<int> human_;
  mutable std::vector<char> triggered_;
};

}  // namespace cellmate::sim
