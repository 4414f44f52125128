// cellmate/cells/rzeppa_assembly.hpp — seed 004's collaborative Rzeppa joint assembly (Cherubini et al. 2016,
// ../shared/seeds/004_ae3678b8182a93d6.txt): a position-controlled 7-DOF arm (KUKA LWR IV) holds the pre-assembled
// joint and opens, closes and pivots its cage about the insertion tool while the operator inserts balls II…VI.
// The cell is the controller of the seed's Fig. 4 over the library pieces, nothing more:
//
//   offline (Fig. 4 top)  taught points → planning::identify_arc (eqs. (7)–(9)) → make_way_sequence (eq. (10)) →
//                         planning::track_way_poses (CLIK of eq. (2) with eq. (21), §5.3) → split_primitives /
//                         assemble (eqs. (11)–(14)): the nominal joint trajectory T
//   online (Fig. 4 bottom, every Δt = 20 ms, L385)
//                         τ_J → control::WrenchEstimator (^E h_E, 4 samples of 5 ms) → ^S h_E (eqs. (15)–(16)) →
//                         safety::WrenchTests (τ_1, τ_2b, τ_s; eqs. (20), (23), (24)) with the hand monitor
//                         (perception::HandDetection, §7.2) → control::SupportAdmittance (eqs. (17)–(19)) → Δp →
//                         Δq by the IK controller (eq. (2), one step) → control::WaypointSequencer (δ, §4.3) →
//                         control::limit_tcp_speed (requirement 4, L114) → q*;
//   every 1 ms            control::Otg smooths q* into the joints' position reference (the paper's Reflexxes, L385).
//
// NOT a certified safety function (ISO 13849 / IEC 62061): the wrench tests and the hand monitor are a design,
// simulation and validation aid beside the robot's own safety controller.
//
// ---- Contract -------------------------------------------------------------------------------------------------
// One robot in position mode (hal::CommandMode::kPosition), its joint state with measured joint torques τ_J, and one
// 8-bit grey camera (role `camera`) looking down at the insertion tool. step() at the robot's control rate (1 kHz):
// noexcept, no allocation (tests/cells/test_rzeppa_assembly.cpp counts), never a non-finite command; a stale or
// non-finite joint reading holds the last reference and says why. perceive() (the non-real-time side, called on every
// new camera frame): the hand detection and the ball-insertion detector; and, once, the offline planning of a live
// teaching (identification and CLIK allocate: they do not run in step()).
//
// Phases (task_state): teach (live teaching: the operator back-drives the arm; the cell records ^B t_E, eq. (6)) →
// planning → approach (joint-linear from where the arm is to q_I) → connect (T1) → open (T2a, ball b) → insert (the
// robot still at O until the camera saw the hand come and go, L375) → close (T2b) → back (T2c) → pivot (T2d) → … ×5 →
// disconnect (T3) → done. Guards before the phase, in this order: bad joint reading → hold; the wrench tests' safety
// stop (τ_s, latched until unblocked and the hand away) → hold; the hand stop (d_h < d_m, not at `insert`) → hold.
// Every stop and resume is an event with its reason.
//
// ---- Choices the seed leaves open -----------------------------------------------------------------------------
//  - B is the world frame: the robot model carries its base pose, so ^B t_E are world coordinates.
//  - The joint torques: hal τ_J is the drive's torque (the simulator's position servo with the LWR's gravity
//    compensation); the external torque is τ_model − τ_J with τ_model = g(q) + C(q, q̇)q̇ of the arm plus the payload
//    it carries (`payload_mass`, `payload_com`: the LWR's load data) — the wrench the environment and the operator
//    apply to E (a push on E moves it along the push under the admittance).
//  - Teaching (live): the admittance as a pure damper (K tiny, the state reset every cycle, so Δp = Δt/b · h_adm), the
//    reference integrating Δp. S is not known yet: F_S is put at the joint centre's nominal place on the flange axis
//    (teach_pivot, the gripper drawing's flange → centre distance; the identification then measures it), moving with
//    E. About E itself the engaged housing couples every rotation to a translation (its centre is R away): the damper
//    limit-cycled 1.7–5 mm off the centre after the operator let go, and followed the hand's off-plane wobble too
//    little for eq. (7) (kinematic test world); about the nominal centre the two decouple. The teaching
//    ends when the wrench has stayed inside the deadband for teach_idle_s after at least teach_min_points points
//    (the operator let go; the paper does not say how the end is signalled). The arm is then where the operator left
//    it (at P, engaged); the CLIK of §5.3 starts from there (q_start = the measured q), so the recorded primitives are
//    in the same redundancy branch as the arm.
//  - Stored teaching (`teaching: file`): the points of an earlier live teaching (save_taught_points writes them) are
//    read at create(); the CLIK starts from the arm's initial posture.
//  - Δp → Δq (Fig. 4, "mapped by the inverse kinematics controller"): Newton steps of eq. (2) with Λ Δt = 1 (no
//    secondary task, at most 6) from the current waypoint q_i to its pose displaced by ^B Δp_E.
//  - Stops hold the OTG at its state (a jerk-limited stop); the admittance is not integrated while stopped.
//  - τ_1 / τ_2b events jump the sequencer (L349): P reached → T2a's start; closure → the waypoint of T2c nearest the
//    arm (T2c retraces T2b's second half; "the start of the next trajectory" is C, a 1.7 rad joint-linear jump when a
//    jammed cage completes the closure near O).
//  - Speed: the reference step is limited to tcp_speed (default 0.1 m/s, the 40 % of 0.25 m/s the paper ran at,
//    L451); the measured TCP speed ‖J_v q̇‖ is checked against tcp_speed_limit (0.25 m/s, L114) every cycle and an
//    excess stops the arm (reason "tcp speed").
//
// Evaluation (metrics) — against ground truth, never used for control: the factory hands a RzeppaTruthSource
// (the simulated rig's true S, R, plane, the balls it captured, the operator's work). See metrics().
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cellmate/control/admittance.hpp"
#include "cellmate/control/otg.hpp"
#include "cellmate/core/result.hpp"
#include "cellmate/hal/cell_interface.hpp"
#include "cellmate/perception/hand_detection.hpp"
#include "cellmate/planning/arc_identification.hpp"
#include "cellmate/planning/clik.hpp"
#include "cellmate/planning/rzeppa_trajectory.hpp"
#include "cellmate/robot/robot_model.hpp"
#include "cellmate/safety/wrench_tests.hpp"

namespace cellmate::cells {

enum class RzeppaTeaching : std::uint8_t { kLive, kFile };
const char* to_string(RzeppaTeaching t) noexcept;

struct RzeppaAssemblyParams {
  std::string camera_sensor;                   ///< bound role: the grey camera over the tool
  int image_width = 1024, image_height = 768;  ///< the camera's size (the factory reads it from the scenario)
  // Teaching and identification (§5.2).
  RzeppaTeaching teaching = RzeppaTeaching::kLive;
  std::string taught_points;            ///< kFile: CSV of an earlier teaching (resolved by the factory)
  std::string save_taught_points;       ///< kLive: write the taught points here once taught (empty: not written)
  double teach_noise_m = 0.002;         ///< σ of a taught point expected by the fit (ArcFitOptions::noise_sigma_m)
  std::optional<double> psi_open_opt;   ///< ψ_m (O), rad; unset: the taught extreme
  std::optional<double> psi_close_opt;  ///< ψ_M (C), rad; unset: the taught extreme
  double connect_length_m = 0.05;       ///< |IP|
  double arc_step_rad = 0.01;           ///< ψ sampling of eq. (10)
  double line_step_m = 0.005;           ///< sampling of I–P
  Vec3 operator_right = Vec3::Zero();   ///< world direction to the operator's right (X of F_S, L253)
  double teach_pivot_m = 0.24;          ///< nominal flange → joint-centre distance along the flange z (a drawing's)
  double teach_idle_s = 1.5;            ///< wrench inside the deadband this long ends the teaching
  int teach_min_points = 300;           ///< taught points before the teaching may end
  double teach_min_path_m = 0.5;        ///< and a path of E this long (a few passes along the arc)
  /// The hand-guiding deadband (N, N·m): the assembly's 3 N·m (L397) left a hand at the gripper, 0.2 m from the
  /// centre, turning the joint only above 15 N.
  Vec6 teach_deadband = (Vec6() << 3, 3, 3, 0.5, 0.5, 0.5).finished();
  double teach_max_s = 300.0;  ///< a teaching longer than this fails
  /// N·s/m, N·m·s/rad: the hand-guiding damper; the translations as `damping` (the engaged housing's 20 kN/m); the
  /// rotations 25: 30 N at the flange, 0.24 m from the centre, turn it at 0.17 rad/s (the hand's 4 cm/s).
  Vec6 teach_damping = (Vec6() << 400, 400, 400, 25, 25, 25).finished();
  // CLIK (§4.2, §8.1).
  double clik_eps_t_m = 0.02;       ///< seed 004 L393
  double clik_eps_r = 0.005;        ///< seed 004 L393
  double joint_limit_gain = 10.0;   ///< k_g of eq. (21)
  int pivot_samples = 50;           ///< the linear pivot of step 2(d)
  double approach_step_rad = 0.01;  ///< joint-linear approach to q_I: the largest joint step per waypoint
  // Admittance and sequencing (§6, §4.3).
  bool admittance = true;  ///< false: rzeppa_no_admittance (L442: blockage)
  Vec6 stiffness = control::AdmittanceParams{}.stiffness;
  /// B of eq. (18). Not eq. (22)'s 5 N·s/m (control/admittance.hpp's reading): with a one-cycle delay the loop is
  /// stable only against contacts stiffer than k + 2b/Δt = 750 N/m, and the tool in the inner race is far stiffer
  /// (the simulated rig's 20 kN/m): b = 400 N·s/m keeps it stable to 40 kN/m (b = Δt·k_e is the deadbeat gain
  /// at k_e = 20 kN/m); the rotations' 6 N·m·s/rad, stable to 770 N·m/rad, cover the cage's stops and a jam
  /// (docs/rzeppa_assembly.md).
  Vec6 damping = (Vec6() << 400, 400, 400, 40, 40, 40).finished();
  Vec6 deadband = control::AdmittanceParams{}.deadband;
  double delta_rad = 0.01;  ///< δ of the waypoint sequencing
  // Wrench tests (§7.1, §8.2).
  double tau_1z_N = 40.0;
  Vec6 tau_2b = safety::WrenchTestParams{}.tau_2b;
  Vec6 tau_s = safety::WrenchTestParams{}.tau_s;
  double release_ratio = 0.8;
  // Hand monitoring (§7.2, §8.2).
  int threshold = 128;
  int min_blob_area_px = 1500;
  double stop_distance_px = 300.0;    ///< d_m (L424)
  double annulus_min_px = 180.0;      ///< L424
  double annulus_max_px = 750.0;      ///< L424
  std::optional<Vec2> axis_point_px;  ///< A; unset: the image centre
  double max_frame_age_s = 0.15;      ///< a hand report older than this stops the arm
  // Motion.
  double tcp_speed_m_per_s = 0.1;         ///< the reference's TCP speed cap (40 % of 0.25, L451)
  double tcp_speed_limit_m_per_s = 0.25;  ///< requirement 4 (L114): the measured TCP speed never above it
  /// The generator's limits per joint (seed silent: Reflexxes's were not given). Its lag is part of the admittance's
  /// loop delay: with 3 rad/s² and 30 rad/s³ the loop against the engaged tool oscillated into τ_s in the kinematic
  /// test world; 10 rad/s² and 500 rad/s³ (a fifth of the LWR's joint acceleration) did not.
  double otg_max_velocity = 1.0;       ///< rad/s
  double otg_max_acceleration = 10.0;  ///< rad/s²
  double otg_max_jerk = 500.0;         ///< rad/s³
  double max_joint_age_s = 0.01;       ///< a joint reading older than this holds the arm
  /// The drives' rotor inertias reflected to the joints (kg·m²; the LWR's are ~0.1–1 through its 160:1 gears): the
  /// external torque is τ_model − τ_J with τ_model = g + C q̇ + (M(q) + diag(rotor)) q̈_cmd, q̈_cmd the generator's
  /// acceleration. Without the inertial term the arm's own accelerations read as a wrench (tens of N under the OTG's
  /// 10 rad/s²), which the admittance followed: the live teaching in the simulator oscillated with 30–300 N.
  std::vector<double> rotor_inertia;  ///< empty: zero
  double payload_mass_kg = 0.0;       ///< what the flange carries (gripper + joint): the LWR's load data
  Vec3 payload_com = Vec3::Zero();    ///< its centre of mass, flange frame, m
};

/// Ground truth of the simulated rig for the evaluation (cellmate/sim's RzeppaRig), never for control.
struct RzeppaTruth {
  bool valid = false;
  Vec3 B_t_S = Vec3::Zero();         ///< the true joint centre
  double radius_m = 0.0;             ///< the true flange → centre distance
  Vec3 plane_normal = Vec3::Zero();  ///< the true inclination axis (x of the rig)
  double psi = 0.0;                  ///< the true cage inclination now
  int balls_captured = 0;            ///< balls the rig holds (inserted for real)
  int balls_dropped = 0;
  bool jammed = false;
  double operator_work_J = 0.0;    ///< ∫|F|·|dx| at the operator's hand (guiding and ball carries), J
  double guide_work_J = 0.0;       ///< the part of it spent guiding the arm (a live teaching), J
  double rig_work_J = 0.0;         ///< the arm's work on the joint: against the tool and the cage, and lifting it, J
  Vec6 rig_wrench = Vec6::Zero();  ///< on the housing, rig frame, at S (N, N·m)
};
using RzeppaTruthSource = std::function<bool(RzeppaTruth&)>;

/// The offline part of Fig. 4 (allocates).
struct RzeppaPlan {
  planning::ArcIdentification arc;
  planning::WaySequence way;
  planning::TrackedPath tracked;
  planning::RzeppaTrajectory trajectory;
};
/// `keep_start`: q_start is already at I (after a live teaching): the CLIK of §5.3 starts from it; otherwise from the
/// posture reach_pose finds from q_start and 48 fixed starts.
Result<RzeppaPlan> plan_rzeppa(const robot::RobotModel& model, const planning::ArcTeaching& teaching,
                               const JointVector& q_start, const RzeppaAssemblyParams& p, bool keep_start = false);

/// Taught points as CSV: a first line "p_teach,x,y,z", then one "x,y,z" per point (m, B frame). Errors name the
/// file and line.
Result<planning::ArcTeaching> read_taught_points(const std::string& path);
Status write_taught_points(const std::string& path, const planning::ArcTeaching& t);

enum class RzeppaPhase : std::uint8_t {
  kTeach,
  kPlanning,
  kApproach,
  kConnect,
  kOpen,
  kInsert,
  kClose,
  kBack,
  kPivot,
  kDisconnect,
  kDone,
  kFailed,
};
const char* to_string(RzeppaPhase p) noexcept;

class RzeppaAssemblyCell final : public hal::Cell {
 public:
  /// `model`: the arm (its base included). kFile teaching reads the points here.
  static Result<std::unique_ptr<RzeppaAssemblyCell>> create(const robot::RobotModel& model,
                                                            const RzeppaAssemblyParams& p);
  void set_truth_source(RzeppaTruthSource t) { truth_ = std::move(t); }

  void start(const hal::CellInputs& in, hal::CellOutputs& out) override;
  void step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept override;
  void perceive(const hal::CellInputs& in, hal::CellOutputs& out) override;
  std::vector<Metric> metrics() const override;
  bool done() const noexcept override { return phase_ == RzeppaPhase::kDone; }
  const char* failure() const noexcept override;

  RzeppaPhase phase() const noexcept { return phase_; }
  const std::optional<RzeppaPlan>& plan() const noexcept { return plan_; }
  const std::vector<Vec3>& taught() const noexcept { return taught_; }
  int balls_inserted() const noexcept { return balls_; }
  /// The joint waypoints the sequencer follows (approach, then eq. (14) with the pivots' self-motions).
  const std::vector<JointVector>& waypoints() const noexcept { return waypoints_; }

 private:
  struct Segment {
    RzeppaPhase phase = RzeppaPhase::kApproach;
    int ball = 0;
    int begin = 0, end = 0;  ///< waypoint indices [begin, end)
    int mid = -1;            ///< T2b: the waypoint of P inside it
  };
  explicit RzeppaAssemblyCell(const robot::RobotModel& m, const robot::RobotModel& dyn) : model_(m), dyn_(dyn) {}
  Status build_run(const JointVector& q_start);  // plan + waypoints + sequencer (allocates)
  void make_fig6_panels();                       // seed 004 Fig. 6 as two report panels (allocates)
  void control_cycle(const hal::CellInputs& in, hal::CellOutputs& out, double t) noexcept;
  void teach_cycle(hal::CellOutputs& out, double t) noexcept;
  void run_cycle(const hal::CellInputs& in, hal::CellOutputs& out, double t) noexcept;
  void hold() noexcept;
  bool map_to(const Iso3& target) noexcept;  // Δp → Δq: map_data_.q from its value to `target`'s posture
  int segment_of(int index) const noexcept;
  void set_phase(RzeppaPhase p, hal::CellOutputs& out, double t) noexcept;
  void publish(hal::CellOutputs& out, double t) noexcept;

  RzeppaAssemblyParams p_;
  robot::RobotModel model_, dyn_;
  planning::ArcTeaching stored_;  ///< kFile
  std::optional<control::WrenchEstimator> est_;
  std::optional<control::SupportAdmittance> adm_, teach_adm_;
  std::optional<safety::WrenchTests> wt_;
  std::optional<perception::HandDetection> hd_;
  perception::BallInsertionDetector bid_;
  std::optional<control::WaypointSequencer> seq_;
  std::optional<control::Otg> otg_;
  std::optional<planning::ClikModel> map_;
  planning::ClikData map_data_;
  robot::KinematicsData kin_;
  std::optional<RzeppaPlan> plan_;
  std::optional<planning::ArcIdentification> unplanned_arc_;  // an identification whose plan failed (metrics only)
  std::vector<JointVector> waypoints_;
  std::vector<Segment> segments_;
  RzeppaTruthSource truth_;
  std::string failure_;

  // state
  RzeppaPhase phase_ = RzeppaPhase::kTeach;
  bool plan_requested_ = false, plan_ready_ = false;
  double next_cycle_ = 0.0, next_wrench_ = 0.0;
  control::WrenchEstimator::Input ein_;
  control::WrenchEstimator::Output eout_;
  control::SupportAdmittance::Output aout_;
  safety::WrenchTests::Output wout_;
  control::WaypointSequencer::Output sout_;
  control::TcpSpeedLimit tcp_;
  control::OtgInput oin_;
  control::OtgOutput oout_;
  JointVector q_ref_, q_meas_, dq_meas_, dq_corr_;
  Vec6 S_h_E_ = Vec6::Zero();
  Vec6 dp_applied_ = Vec6::Zero();  ///< the admittance's ^S Δp after the rate limit
  bool joints_ok_ = false, wrench_ok_ = false, holding_ = false;
  double wrench_stamp_ = -1.0;
  // hand (written by perceive, read by step)
  bool hand_valid_ = false, hand_near_ = false;
  double hand_stamp_ = -1.0, hand_d_px_ = std::numeric_limits<double>::quiet_NaN();
  int inserted_events_ = 0, inserted_used_ = 0;
  // teaching
  std::vector<Vec3> taught_;
  Vec3 P_teach_ = Vec3::Zero();
  double idle_since_ = -1.0, teach_start_ = 0.0, teach_path_ = 0.0;
  bool guided_ = false;
  // run bookkeeping
  int balls_ = 0, current_ball_ = 0;
  int jump_at_ = -1, jump_to_ = -1;  ///< a closure completed before P: at waypoint jump_at_, go on at jump_to_
  double tcp_over_since_ = -1.0;
  // metrics
  double assembly_start_ = -1.0, assembly_end_ = -1.0;
  Vec6 max_abs_S_h_ = Vec6::Zero();
  int safety_stops_ = 0, hand_stops_ = 0, tcp_stops_ = 0, joint_holds_ = 0, p_reached_events_ = 0, closure_events_ = 0;
  std::array<int, 6> stop_axis_{};
  double stopped_s_ = 0.0, hand_stopped_s_ = 0.0, insert_s_ = 0.0;
  double peak_tcp_ = 0.0, max_dq_corr_ = 0.0;
  RzeppaTruth truth_now_;
  // panels
  std::array<char, 512> wrench_json_{}, dq_json_{};
  std::string fig6_arc_json_, fig6_joints_json_;  // built with the plan (make_fig6_panels)
  std::uint64_t fig6_version_ = 0;
  std::uint64_t panel_version_ = 0;
  double next_panel_ = 0.0;
};

}  // namespace cellmate::cells
