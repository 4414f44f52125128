// cellmate/cells/demo_cell.hpp — the demo cell of the simulation issue: each robot moves through joint-space
// waypoints around its start posture ("among the items") while the co-worker walks in and out; it slows and
// stops when the tracked co-worker comes close, pauses on contact, and holds safely on bad input.
//
// It exists to exercise the whole simulation (sensors, faults, human, runner); the seed cells (box_filling, …)
// replace it with their own logic. What it does, per robot and control step:
//   1. Input check: joint reading missing, stale (older than `stale_joint_s`) or non-finite → hold: gravity
//      compensation at the last valid q (torque mode) or the last valid q as target (position mode), and one
//      kFaultReaction event per episode of bad input. A stale or non-finite wrench blinds the contact guard →
//      the robot pauses until the wrench is fresh again (event).
//   2. Separation: d = distance from the end effector to the nearest tracked human keypoint; the path speed is
//      scaled by clamp((d − stop_distance) / (slow_distance − stop_distance), 0, 1). This is a simplified
//      speed-and-separation monitoring, not the ISO/TS 15066 protective distance (issue of the safety module),
//      and, like every cellmate safety function, not a certified one.
//   3. Contact guard: |f_ext| > contact_force_N → pause for `contact_pause_s`.
//   4. Trajectory: quintic (rest-to-rest) joint segments of `segment_time_s`, advanced in path time by the speed
//      scale; torque τ = RNEA(q, q̇, q̈_d) + Kp (q_d − q) + Kd (q̇_d − q̇), saturated at the effort limits.
// step() allocates nothing and never outputs a non-finite command (tests/cells/test_demo_cell.cpp).
#pragma once

#include <string>
#include <vector>

#include "cellmate/hal/cell_interface.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/robot/robot_model.hpp"

namespace cellmate::cells {

struct DemoCellParams {
  double segment_time_s = 2.0;   ///< s per waypoint-to-waypoint segment at full speed
  double swing_rad = 0.5;        ///< amplitude of the waypoints around the start posture
  double slow_distance_m = 1.0;  ///< full speed beyond this separation
  double stop_distance_m = 0.4;  ///< stop below it
  double resume_margin_m = 0.1;  ///< resume only beyond stop_distance + this (hysteresis)
  double contact_force_N = 30.0;
  double contact_pause_s = 1.0;
  double stale_joint_s = 0.005;   ///< a joint reading older than this is stale
  double stale_wrench_s = 0.020;  ///< a wrench reading older than this blinds the contact guard
  double kp = 400.0;              ///< N·m/rad joint stiffness (torque mode)
  double kd = 40.0;               ///< N·m·s/rad
};

class DemoCell final : public hal::Cell {
 public:
  /// `models` carry the robots' bases (world_T_base), in the order of the CellInputs' robots.
  DemoCell(std::vector<robot::RobotModel> models, std::vector<hal::CommandMode> modes, DemoCellParams params = {});

  void start(const hal::CellInputs& in, hal::CellOutputs& out) override;
  void step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept override;
  std::vector<Metric> metrics() const override;

 private:
  struct Arm {
    robot::KinematicsData kin;
    robot::KinematicsData target_kin;  // FK of the desired posture (telemetry)
    std::vector<JointVector> waypoints;
    int segment = 0;
    double s = 0.0;  // path time within the segment, s
    JointVector last_valid_q;
    bool have_valid = false;
    bool holding = false;       // bad joint input
    bool blind = false;         // bad wrench input
    double pause_until = -1.0;  // contact pause
    bool stopped = false;       // separation stop
    // metrics
    int waypoints_reached = 0;
    double path_length = 0.0;  // m, end-effector path
    Vec3 last_ee = Vec3::Zero();
    double min_separation = 1e9;
    double stopped_time = 0.0, held_time = 0.0;
    int contacts = 0;
  };
  std::vector<robot::RobotModel> models_;
  std::vector<hal::CommandMode> modes_;
  DemoCellParams p_;
  std::vector<Arm> arms_;
  int max_nonfinite_inputs_ = 0;
};

}  // namespace cellmate::cells
