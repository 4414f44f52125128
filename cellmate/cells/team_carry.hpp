// cellmate/cells/team_carry.hpp — seed 001 P01's cell (Lippi & Marino, SYROCO 2018): N mobile manipulators carry one
// load from the conveyors to a deposit station while an operator stands by and crosses the path; trajectory scaling
// (§4.1) and, when scaling cannot suffice, the impedance mode (§4.2) keep the team's safety index F ≥ F_min.
//
// NOT a certified safety function (ISO 13849 / IEC 62061).
//
// Contract:
//  - All the scenario's robots form the team (2 … kMaxTeamRobots, torque control); they hold the load from the
//    start (the scenario's load object is welded to them by the simulator): the start postures are the grasp.
//  - Per step: the human point p_o is the tracked skeleton's chest (the midpoint of the two shoulders; P01 uses the
//    chest, L394), from hal::CellInputs::human as every cell reads it today; p_o, ṗ_o and p̈_o are cascaded
//    first-order low-passes of it and of its differences (position_filter_s, velocity_filter_s, accel_filter_s:
//    the tracker is noisy, 1 cm per sample; the cost is a lag, 0.1 s of position at the defaults). Then
//    safety::TeamCarry::step (team_carry.hpp: CLIK (9), scaling (24)–(30), impedance (31)–(33)) advances the joint
//    references, and a computed-torque inner loop (Assumption 1, L114) tracks them:
//      τ = RNEA(q, q̇, q̈_r + kp (q_r − q) + kd (q̇_r − q̇)), saturated at the effort limits (kp, kd in 1/s², 1/s).
//  - Bad joint input of any robot (missing, stale, non-finite): that robot holds by gravity compensation at its last
//    valid q and the team's path brakes (TeamCarry hold). A non-finite or stale human point: the path brakes too.
//  - Done when TeamCarry reports kDone (the load at the deposit, s_r = 1) and `settle_s` has passed; failure() when
//    the run ends earlier ("the load did not reach the deposit station").
//  - Telemetry per robot: the desired tool pose (reference FK), separation = the team's distance d of eq. (23),
//    protective distance = d_min, speed scale = ṡ_r / ṡ_n (NaN where ṡ_n = 0). A panel (table) with F, F_min, Δs, σ_r
//    at 10 Hz, and three "scalars" panels (F and F_min; Δs, Δṡ, s_r; σ_r's centroid) at 20 Hz that the report plots.
//    Metrics: see metrics() and docs/cells/team_carry.md.
// step() allocates nothing (tests/cells/test_team_carry_cell.cpp).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "cellmate/hal/cell_interface.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/robot/robot_model.hpp"
#include "cellmate/safety/team_carry.hpp"

namespace cellmate::cells {

struct TeamCarryCellParams {
  safety::TeamCarryParams carry;  ///< gains of seed 001 L396 as defaults (cell_params.cpp lists each with its line)
  double kp_per_s2 = 400.0;       ///< inner loop (computed torque), acceleration gains
  double kd_per_s = 40.0;
  double position_filter_s = 0.1;  ///< low-pass of p_o
  double velocity_filter_s = 0.2;  ///< low-pass of ṗ_o
  double accel_filter_s = 0.3;     ///< low-pass of p̈_o
  double stale_joint_s = 0.005;
  double settle_s = 1.0;  ///< in kDone this long: done()
};

class TeamCarryCell final : public hal::Cell {
 public:
  TeamCarryCell(std::vector<robot::RobotModel> models, TeamCarryCellParams params);

  void start(const hal::CellInputs& in, hal::CellOutputs& out) override;
  void step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept override;
  std::vector<Metric> metrics() const override;
  bool done() const noexcept override { return done_; }
  const char* failure() const noexcept override;

  /// The last step's controller output (tests).
  const safety::TeamCarry::Output& last() const noexcept { return co_; }

 private:
  std::vector<robot::RobotModel> models_;
  TeamCarryCellParams p_;
  std::optional<safety::TeamCarry> carry_;
  std::string start_error_;
  safety::TeamCarry::Output co_;
  std::vector<robot::KinematicsData> kin_;
  std::vector<JointVector> last_valid_q_;
  std::vector<char> holding_;
  // Human filter.
  bool have_human_ = false;
  double human_stamp_ = -1.0;
  Vec3 p_f_ = Vec3::Zero(), p_prev_ = Vec3::Zero(), v_f_ = Vec3::Zero(), a_f_ = Vec3::Zero();
  // Panel.
  std::array<char, 600> panel_{};
  std::uint64_t panel_version_ = 0;
  double next_panel_t_ = 0.0;
  std::array<std::array<char, 320>, 3> series_{};  // panels 1..3: "scalars" (F, Δs, σ_r)
  std::uint64_t series_version_ = 0;
  double next_series_t_ = 0.0;
  // Metrics.
  bool done_ = false;
  double done_since_ = -1.0;
  double t_start_ = 0.0, t_now_ = 0.0;
  double min_F_scaling_ = 1e300, min_F_margin_time_ = -1.0, min_F_moving_ = 1e300;
  bool stalled_before_ = false;
  double scaling_time_ = 0.0, first_scaling_t_ = -1.0, last_scaling_t_ = -1.0;
  double ds_min_ = 0.0, ds_min_t_ = -1.0;
  int impedance_phases_ = 0;
  double first_ts_ = -1.0, first_restore_t_ = -1.0, impedance_time_ = 0.0;
  double F_before_ts_ = -1.0, F_max_impedance_ = -1e300, sd_r_at_ts_ = -1.0;
  int switches_not_on_abort_ = 0, switch_reverse_motion_ = 0, switch_end_overshoot_ = 0;
  double jump_at_ts_ = -1.0, jump_vel_at_ts_ = -1.0, max_step_ = 0.0;
  double restore_error_ = -1.0;
  double max_formation_error_ = 0.0, max_tracking_error_ = 0.0;
  double min_distance_ = 1e300;
  double hold_time_ = 0.0, stall_time_ = 0.0;
  int nonfinite_commands_ = 0;
  Vec3 last_centroid_r_ = Vec3::Zero(), last_centroid_rd_ = Vec3::Zero(), centroid_ts_ = Vec3::Zero();
  bool have_last_ = false;
  safety::TeamCarryMode last_mode_ = safety::TeamCarryMode::kScaling;
};

}  // namespace cellmate::cells
