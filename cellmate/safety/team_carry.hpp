// cellmate/safety/team_carry.hpp — seed 001 P01 (Lippi & Marino, SYROCO 2018): N robots carrying one rigid load
// along a path while a person is near: the second-order cooperative CLIK of eq. (9), the trajectory scaling of §4.1
// (TrajectoryScaling, team_index.hpp) and the impedance mode of §4.2 (eqs. (31)–(33)) with the return to σ_r(t_s).
//
// NOT a certified safety function (ISO 13849 / IEC 62061): a design, simulation and validation aid that runs
// beside — never instead of — a certified safety controller.
//
// Contract (Lnnn: lines of ../shared/seeds/001_7320ad3c66f12ca3.txt; P01.* of ../shared/notes/seed001_P01-P05.md)
//  - The controller owns the joint REFERENCE of every robot (q_r, q̇_r: Assumption 1, L114, "an inner loop tracks the
//    joint reference"): each step it computes y_i = q̈_r,i by eq. (9) (L164)
//      y_i = J_i^† (Γ_i J_σ^{-1} (σ̈_r + k_σ σ̃̇ + λ_σ σ̃) − J̇_i q̇_i) + q̈_{n,i},   σ̃ = σ_r − σ
//    and integrates it (semi-implicit Euler over dt). The inner loop (e.g. the cell's computed torque) is not here.
//  - Task variables (L135–154, eq. (7)): x_i = [p_i; φ_i] ∈ R^6, p_i the tool origin, φ_i = log(R_i R_i0ᵀ) the tool
//    rotation since the start (so φ ≈ 0 while the load is carried level; ẋ_i = J_i q̇_i with ω for φ̇, exact at φ = 0
//    and the usual CLIK approximation elsewhere). σ = [σ_1; σ_2] = J_σ x with σ_1 = (1/N) Σ x_i (absolute) and
//    σ_2 = [x_N − x_{N−1}; …; x_2 − x_1] (relative); J_σ ∈ R^{6N×6N} is square and invertible, so J_σ^† = J_σ^{-1}.
//  - J_i^† is a weighted, damped pseudo-inverse W⁻¹J_iᵀ(J_i W⁻¹ J_iᵀ + λ²I)⁻¹ (choice: the seed's J_i^† leaves the
//    split between the holonomic base and the arm to the metric; W = platform_weight for prismatic joints, 1 for
//    revolute ones, so the bases carry the long travel). q̈_{n,i} = (I − J_i^†J_i)(k_np (q_i0 − q_i) − k_nd q̇_i) on the
//    arm joints (posture) and −k_nd q̇_i on the base joints: the seed maximises F^i in the null space (L394, after
//    Hsu 1988 / Lacevic 2013) without giving the law — NOT implemented, posture keeping instead (docs).
//  - Nominal path σ_n(s), s ∈ [0, 1]: the start σ with the centroid's position moved along the straight line to
//    `centroid_goal` (σ_2 and the orientation constant: the rigid load, L350); timing s_n(t) a rest-to-rest quintic
//    over `path_duration_s` from `path_start_s` (the seed gives no nominal law, P01.4). s_r = s_n + Δs (eq. (24)).
//  - Safety index: the team's F, μ1, μ2 (TeamSafetyIndex, eqs. (13)–(22)) over chain_segments() of each robot
//    (first link `first_chain_link`, virtual link to the centroid), with q̈ = q̈_s s̈_r + q̈_0 split as eq. (9) gives it
//    (q̈_s = J^†Γ_i J_σ^{-1} ∂σ_n/∂s). F_min: f_min_team() of the Appendix (L461) at the start pose for (k1, k2, d_min).
//  - Modes (Fig. 1, L296–373):
//      kScaling   — TrajectoryScaling::step (eqs. (24)–(30)) each cycle; Δs = 0 when nobody is near.
//      kImpedance — entered when the scaling step reports kAbort (Remark 2, L344: (25)/(26) cannot keep Ḟ ≥ 0)
//                   and F < F_min − abort_margin. A kAbort above that is a STALL: the path stops where it is
//                   (ṡ_r = 0, the nearest (25) allows to Ḟ ≥ 0) and scaling goes on: at rest at F ≈ F_min, measurement
//                   noise alone asks for Ḟ > 0, which only a reverse motion could give (docs/cells/team_carry.md).
//                   On the switch
//                   t_s, σ_r(t_s⁻), σ̇_r(t_s⁻) recorded; σ_r = σ_r(t_s⁻) + Δσ_r (31) with M Δσ̈ + D Δσ̇ + K Δσ = f_r (32),
//                   Δσ(t_s) = 0, Δσ̇(t_s) = σ̇_r(t_s⁻) (σ_r continuous in position and velocity); M, D, K diagonal
//                   (the paper's I, 6.5 I, 10 I), semi-implicit Euler. f_r = [−k_r f_r(F) ∇F/|∇F|; 0] (33) with
//                   ∇F = ∂F/∂p_o by central differences (h = 1 mm; the seed does not say how, P01.7) and
//                   f_r(F) = clamp((F_min + ΔF − F)/ΔF, 0, 1) (the seed shows a shape in Fig. 2 only: this ramp is the
//                   choice; 0 for F ≥ F_min + ΔF as (33) requires, non-increasing). Only σ_1's position moves: σ_2 and
//                   the orientation keep their t_s values (rigid load, L350).
//                   Leaves to kScaling when f_r = 0 and |Δσ| ≤ restore_position_m, |Δσ̇| ≤ restore_velocity_m_s
//                   (L371–373; the tolerances are the choice): σ_r = σ_r(t_s) again. Re-synchronisation (the seed is
//                   silent): the nominal clock is set where s_n = s_r(t_s), Δs = 0 and Δṡ = −ṡ_n, so s_r = s_r(t_s)
//                   and ṡ_r = 0 at the resume (σ_r continuous, (25) holds) and (30) only restores the nominal speed.
//                   Keeping Δs(t_s) (the time lost) makes (30) race to catch it up (docs/cells/team_carry.md).
//      kHold      — the human input is non-finite or stale (older than stale_human_s), the index is singular or
//                   the caller asks (hold_request): the path brakes,
//                   s̈_r = −hold_brake ṡ_r (formation kept, σ_r continuous); in kImpedance f_r keeps its last value.
//                   Leaves when the input is good again. A missing track (valid = false) is "nobody there" (F = +∞).
//      kDone      — s_r reached 1 (σ_n(1): the load at the goal) with ṡ_r ≈ 0: the reference holds.
//  - The human point: one point p_o (the chest in P01, L394) with ṗ_o, p̈_o supplied by the caller (the cell filters
//    the tracked skeleton).
//  - create() sizes everything; step() is noexcept and allocation-free (tested), sizes fixed (≤ kMaxTeamRobots).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/robot/robot_model.hpp"
#include "cellmate/safety/team_index.hpp"

namespace cellmate::safety {

inline constexpr int kMaxTeamTask = 6 * kMaxTeamRobots;  ///< m = N p (p = 6)
using TeamTaskVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxTeamTask, 1>;
using TeamTaskMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxTeamTask, kMaxTeamTask>;

struct TeamCarryParams {
  // CLIK (9), seed 001 L396.
  double k_sigma_per_s = 20.0;         ///< k_σ
  double lambda_sigma_per_s2 = 100.0;  ///< λ_σ
  // Scaling (30): ScalingParams (k_d = 4.5, k_p = 5, L396); its f_min is replaced by the Appendix's.
  ScalingParams scaling;
  // Impedance (32)–(33), seed 001 L396.
  double mass = 1.0;                   ///< M = mass · I (I_18 in the paper)
  double damping_per_s = 6.5;          ///< D = 6.5 I
  double stiffness_per_s2 = 10.0;      ///< K = 10 I
  double k_r = 15.0;                   ///< k_r of (33)
  double delta_F = 15.0;               ///< ΔF of (33)
  double abort_margin = 1.0;           ///< kAbort switches only once F < F_min − this (index units; choice)
  double restore_position_m = 2e-3;    ///< |Δσ_r| for the return (choice)
  double restore_velocity_m_s = 2e-3;  ///< |Δσ̇_r| for the return (choice)
  // Index (34)–(35) and the Appendix (choices: docs/safety_pfl_team.md).
  SafetyIndexParams index;
  double d_min_m = 0.5;      ///< d_min of the Appendix
  int first_chain_link = 2;  ///< the chain starts at this link's frame (2: the smart_six_base platform)
  // Path (choices: the seed gives none).
  Vec3 centroid_goal = Vec3::Zero();  ///< σ_n(1)'s centroid position, world, m
  double path_start_s = 1.0;
  double path_duration_s = 20.0;
  // Redundancy (choices).
  double platform_weight = 0.05;  ///< W of J^† for prismatic joints (revolute: 1)
  double pinv_damping = 1e-4;     ///< λ² of J^†
  double null_kp_per_s2 = 4.0;    ///< posture pull of the arm joints in the null space
  double null_kd_per_s = 4.0;     ///< joint damping in the null space
  // Inputs.
  double stale_human_s = 0.2;      ///< a human point older than this: kHold
  double hold_brake_per_s = 2.0;   ///< s̈_r = −this · ṡ_r in kHold
  double done_speed_per_s = 1e-3;  ///< ṡ_r below this at s_r = 1: kDone
};

enum class TeamCarryMode : std::uint8_t { kScaling, kImpedance, kHold, kDone };
const char* to_string(TeamCarryMode m) noexcept;

class TeamCarry {
 public:
  struct Input {
    double time_s = 0.0;
    double dt_s = 1e-3;
    HumanPoint human;           ///< valid = false: nobody tracked
    double human_stamp_s = 0;   ///< when the point was measured
    bool hold_request = false;  ///< brake the path (e.g. a robot's joint input is bad): as kHold
  };
  struct Output {
    TeamCarryMode mode = TeamCarryMode::kScaling;
    bool switched_to_impedance = false;  ///< this step entered kImpedance (t_s)
    bool restored = false;               ///< this step returned to kScaling
    bool stalled = false;                ///< kAbort within abort_margin of F_min: the path stopped
    ScalingStatus scaling_status = ScalingStatus::kNominal;
    ScalingReason scaling_reason = ScalingReason::kNone;  ///< of the step that aborted, on a switch
    IndexStatus index_status = IndexStatus::kOk;
    double F = std::numeric_limits<double>::infinity();  ///< the team's index (eq. (22)); +∞ with nobody tracked
    double F_min = 0.0;
    double distance_m = std::numeric_limits<double>::infinity();  ///< eq. (23)
    double s_n = 0.0, s_r = 0.0, sd_r = 0.0;                      ///< nominal and scaled path parameter, ṡ_r
    double ds = 0.0, dsd = 0.0;                                   ///< Δs, Δṡ
    double f_r_norm = 0.0;                                        ///< |f_r| of (33)
    Vec3 centroid_r = Vec3::Zero();   ///< σ_r's centroid position (the first three components)
    Vec3 centroid_rd = Vec3::Zero();  ///< its velocity
    Vec3 centroid = Vec3::Zero();     ///< σ's (the reference kinematics')
    double formation_error_m = 0.0;   ///< |σ_2 − σ_2(start)| (position parts), reference kinematics
    double sigma_error = 0.0;         ///< |σ̃|
  };

  /// `models` with their bases (world_T_base), q0: the start postures (the grasp). Checks sizes and params.
  static Result<TeamCarry> create(std::vector<robot::RobotModel> models, const std::vector<JointVector>& q0,
                                  const TeamCarryParams& params);
  static Status validate(const TeamCarryParams& p);

  /// One control period. noexcept, allocation-free.
  void step(const Input& in, Output& out) noexcept;

  int robots() const noexcept { return int(models_.size()); }
  const JointVector& q_r(int i) const noexcept { return q_[std::size_t(i)]; }
  const JointVector& qd_r(int i) const noexcept { return qd_[std::size_t(i)]; }
  const JointVector& qdd_r(int i) const noexcept { return qdd_[std::size_t(i)]; }
  const Iso3& tool_pose(int i) const noexcept { return kin_[std::size_t(i)].world_T_tool; }
  double f_min() const noexcept { return f_min_; }
  TeamCarryMode mode() const noexcept { return mode_; }
  double t_s() const noexcept { return t_s_; }
  /// σ_r(t_s⁻)'s centroid (NaN before the first switch).
  Vec3 centroid_at_switch() const noexcept {
    return sigma_ts_.size() >= 3 ? Vec3(sigma_ts_.head<3>()) : Vec3::Constant(kNaN);
  }
  const TeamCarryParams& params() const noexcept { return p_; }

 private:
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  TeamCarry(std::vector<robot::RobotModel> models, const TeamCarryParams& p, TeamSafetyIndex idx, TrajectoryScaling sc);
  void kinematics() noexcept;  // FK, x, J, J̇q̇, σ, σ̇ of the reference
  void nominal(double t, double& s, double& sd, double& sdd) const noexcept;
  void index_input(const TeamTaskVector& dsigma_ds, const TeamTaskVector& rest, double sd_r,
                   const HumanPoint& h) noexcept;
  void clik(const TeamTaskVector& sigma_dd_r, const TeamTaskVector& sigma_r, const TeamTaskVector& sigma_d_r,
            bool split, const TeamTaskVector& dsigma_ds) noexcept;

  std::vector<robot::RobotModel> models_;
  TeamCarryParams p_;
  TeamSafetyIndex index_;
  TrajectoryScaling scaling_;
  int m_ = 0;  // 6N
  TeamTaskMatrix Js_, Js_inv_;
  TeamTaskVector sigma0_, path_delta_;  // σ at the start; σ_n(1) − σ_n(0)
  std::vector<JointVector> q_, qd_, qdd_, q0_, qdd_s_, qdd_0_;
  std::vector<robot::KinematicsData> kin_;
  std::vector<Mat3> R0_;
  std::vector<Jacobian> J_;
  std::vector<Vec6> Jdqd_;
  TeamTaskVector x_, xd_, sigma_, sigma_d_;
  TeamSafetyIndex::Input idx_in_{};
  TeamSafetyIndex::Output idx_out_{};
  TeamCarryMode mode_ = TeamCarryMode::kScaling;
  double f_min_ = 0.0;
  double clock_offset_s_ = 0.0;  // the nominal clock runs at t − offset
  // Impedance state.
  double t_s_ = kNaN;
  TeamTaskVector sigma_ts_, dsig_, dsig_d_;
  double ds_ts_ = 0.0, s_r_ts_ = 0.0;
  double last_fr_scale_ = 0.0;
  Vec3 last_fr_dir_ = Vec3::Zero();
  TeamTaskVector last_sigma_r_, last_sigma_d_r_;
};

}  // namespace cellmate::safety
