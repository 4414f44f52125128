// cellmate/control/admittance.hpp — seed 004 §6 (L293–340) and §4.3 (L189–197): the external wrench estimated
// from joint torques, expressed in the support frame S, the deadband, the null-mass spring–damper admittance,
// waypoint sequencing, and the 0.25 m/s TCP speed limit of requirement 4 (L114).
//
// Four real-time pieces, each `step(const Input&, Output&) noexcept` (Ruckig shape, like cartesian_impedance.hpp),
// each with a status/reason and `validate_input()`; none allocates, throws, locks or does I/O after construction
// (tests/control/test_admittance.cpp counts allocations). Bad input never yields a non-finite command.
//
//  1. WrenchEstimator — ^E h_E from measured joint torques, "as on the LWR" (L385: the FRI wrench, derived from
//     applied and measured joint torques, averaged over a window of 4 samples of 5 ms):
//       τ_ext = τ_meas − τ_model,  τ_model = g(q) + C(q, q̇)q̇ from cellmate/robot/dynamics.hpp unless the caller
//       passes its own (a driver's model); M q̈ is left out (q̈ is not measured; the LWR in position mode moves
//       slowly, L453: TCP < 0.1 m/s);
//       ^B h_E = (Jᵀ)⁺ τ_ext = (J Jᵀ + λ² I₆)⁻¹ J τ_ext   (damped least squares, λ = pinv_damping), J the 6 × n
//       geometric tool Jacobian, rows [v; ω], world (= base) axes, at the tool origin E;
//       ^E h_E = diag(^B R_Eᵀ, ^B R_Eᵀ) ^B h_E;  then a moving average over `average_window` samples (default 4, L385).
//     NaN/Inf torque or q → status kInvalid, zero wrench, the window emptied (an estimate never mixes bad samples).
//  2. SupportAdmittance — eqs. (15)–(19) at Δt = 20 ms (L385):
//       ^S h_E = ^S W_E ^E h_E,  ^S W_E = [S_R_E 0; [S_t_E]× S_R_E  S_R_E]         eqs. (15)–(16), L301–305:
//         the force in S axes and the moment about S (S_T_E = B_T_S⁻¹ B_T_E; B_T_S from the identification, §5);
//       h_adm,i = deadband(^S h_E,i, h_m,i), h_m = [8 8 8 3 3 3] N, N·m                eq. (17), L311, L397;
//       h_adm = K ^S Δp + B ^S Δṗ, discretised with the backward difference Δṗ(t) ≈ (Δp(t) − Δp(t − Δt))/Δt:
//       ^S Δp(t) = Δt (Δt K + B)⁻¹ h_adm(t) + (Δt K + B)⁻¹ B ^S Δp(t − Δt)             eqs. (18)–(19), L317–321.
//     Stability (per axis, K, B diagonal): Δp_k = a Δp_{k−1} + (Δt/(Δt k + b)) h_k with the pole a = b/(Δt k + b),
//       0 ≤ a < 1 for every k > 0, b ≥ 0 and every Δt > 0: the implicit (backward-Euler) step is unconditionally
//       stable and never overshoots; the static gain is 1/k, the time constant b/k. Coupled to an environment of
//       stiffness k_e that answers the previous cycle's displacement (h_k = −k_e Δp_{k−1}, the least delay a
//       position-controlled arm has), the pole is (b − Δt k_e)/(Δt k + b): stable iff k_e < k + 2b/Δt. With the
//       values below: 750 N/m (x, y), 1500 N/m (z), 470 N·m/rad (rotations). Both are tested.
//     The output ^B Δp_E for the IK controller (L323, "a spatial motion transform"): the dual of eq. (16), so that
//       power is preserved (h_S · Δp_S = h_E · Δp_E): a small displacement [δt; δθ] of the frame attached to E,
//       given at S in S axes, moves E by
//       ^B Δp_E = [B_R_S (δt − [S_t_E]× δθ);  B_R_S δθ]   (translation of the point E, rotation, base axes).
//       A torque about S thus turns E about S — the pivot of the cage around the support.
//     Saturation: |translation| ≤ max_translation_m, |rotation| ≤ max_rotation_rad (a bound the seed does not state;
//       defaults 0.05 m and 0.2 rad, ten times §8.3's 0.02 rad); the state is clamped too (no wind-up).
//     NaN/Inf wrench or pose, valid == false, disabled → zero correction, the state reset, a reason (the next valid
//       step restarts from zero: continuous with the zero output).
//  3. WaypointSequencer — §4.3 L197: index i advances as soon as ‖q_i − q̂‖₂ < δ. The seed compares with the bare
//     waypoint; while the admittance shifts the reference by Δq (§8.3, L447: about 0.02 rad) a δ below that would
//     never be met, so the default metric is ‖(q_i + Δq) − q̂‖₂ (the reference actually sent, q* of L195);
//     SequencingMetric::kSeed is the literal one. δ (L197: "an arbitrary scalar threshold"): default 0.01 rad, about
//     4 mm at the LWR's 0.4 m links, half §8.3's correction. jump_to() serves the wrench tests of §7.1 (L349: "the
//     nominal reference is shifted to the start of the next trajectory").
//  4. limit_tcp_speed() — requirement 4 (L114): the TCP speed never above 0.25 m/s. Given the previous joint
//     reference and the next one, it scales the step q_prev → q_next so that the tool origin moves at most
//     v_max Δt per cycle (the chord by forward kinematics; the step scaled by regula falsi to 98–100 % of v_max Δt,
//     at most 12 passes, never above; a Jacobian would misjudge a curved chord). That bounds the mean speed over a
//     cycle; the jerk-limited generator after it shapes the motion inside the cycle, so the supervisor also checks
//     tcp_speed() = ‖J_v q̇‖, the measured speed, every cycle.
//
// K and B of eq. (22), L399: printed as k_{1,2} = 250 N/mm, k_3 = 500 N/mm, k_{4,5,6} = 170 N·m/mrad, b_{1,2} =
// 0.005 N·s/m, b_3 = 0.01 N·s/m, b_{4,5,6} = 0.003 N·m·s/rad. Taken literally they do not fit §8.3: k = 2.5·10⁵ N/m
// gives 0.25 mm at τ_s's 70 N (62 N past the deadband), 1.7·10⁵ N·m/rad 1.3·10⁻⁴ rad at 25 N·m, far below the ~0.02 rad
// joint variations of Fig. 11 (L447); hand-guiding the inner race onto the tool (L297, step 1) would be impossible; and
// b/k = 2·10⁻⁸ s is no "response time" to tune (L337). Reading the "/mm" and "/mrad" of the first line as the prefixes
// of the second (the two lines' units swapped) gives k = 250, 250, 500 N/m, 170 N·m/rad and b = 5, 5, 10 N·s/m, 3
// N·m·s/rad: then b/k = 20 ms for every force axis and 17.6 ms for the moments — one controller period Δt (L385), a
// natural "desired response time" — and 8 N above the deadband moves the tool 32 mm (x, y) or 16 mm (z), 1 N·m turns
// it 5.9 mrad: the order of Fig. 11's 0.02 rad, and compliant enough to guide by hand. Those are the defaults
// (docs/rzeppa_safety.md has the derivation).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/robot/robot_model.hpp"

namespace cellmate::control {

enum class AdmittanceStatus : std::uint8_t { kOk, kZero };
enum class AdmittanceReason : std::uint8_t {
  kNone,
  kInputNotValid,    ///< Input::valid false (stale or missing: the caller's judgement)
  kNonFiniteInput,   ///< NaN/Inf in a wrench, torque, q, pose or Δq
  kSizeMismatch,     ///< a joint vector not of the model's size
  kDisabled,         ///< admittance switched off (rzeppa_no_admittance)
  kInvalidParams,    ///< the parameters failed validate_params()
  kWindowFilling,    ///< WrenchEstimator: fewer than average_window samples yet (the average of those there is)
  kSaturated,        ///< SupportAdmittance: Δp clamped to its bounds (status stays kOk)
  kNonFiniteOutput,  ///< finite input gave a non-finite result (a bug; zeroed instead)
};
const char* to_string(AdmittanceStatus s) noexcept;
const char* to_string(AdmittanceReason r) noexcept;

// --- 1. wrench from joint torques -----------------------------------------------------------------------------

struct WrenchEstimatorParams {
  int average_window = 4;  ///< samples averaged (L385: 4 FRI samples of 5 ms per 20 ms cycle); 1 … 32
  double pinv_damping = 1e-3;  ///< λ in (J Jᵀ + λ² I)⁻¹ J (m; tiny against J Jᵀ ~ 0.1 m² of the LWR; bounds it near
                               ///< singularities)
};

class WrenchEstimator {
 public:
  static constexpr int kMaxWindow = 32;
  struct Input {
    bool valid = true;
    JointVector q;             ///< measured joint positions
    JointVector dq;            ///< measured joint velocities (for C q̇; zero if empty)
    JointVector tau_measured;  ///< measured joint torques, N·m
    JointVector tau_model;     ///< the model's torques for the motion (g + C q̇); empty: computed from the model
  };
  struct Output {
    Vec6 B_h_E = Vec6::Zero();      ///< this sample, [f; m] at E, base axes
    Vec6 E_h_E_raw = Vec6::Zero();  ///< this sample, E axes
    Vec6 E_h_E = Vec6::Zero();      ///< the moving average, E axes — what eq. (15) takes
    Iso3 B_T_E = Iso3::Identity();  ///< the tool pose at q (for eq. (16))
    JointVector tau_ext;
    int samples = 0;  ///< samples in the average
    AdmittanceStatus status = AdmittanceStatus::kOk;
    AdmittanceReason reason = AdmittanceReason::kNone;
  };

  explicit WrenchEstimator(const robot::RobotModel& model, const WrenchEstimatorParams& params = {});
  static Status validate_params(const WrenchEstimatorParams& params);
  AdmittanceReason validate_input(const Input& in) const noexcept;
  void step(const Input& in, Output& out) noexcept;
  void reset() noexcept;

 private:
  robot::RobotModel model_;
  WrenchEstimatorParams p_;
  bool params_ok_ = false;
  robot::KinematicsData kin_;
  std::array<Vec6, kMaxWindow> window_{};
  int count_ = 0, next_ = 0;
};

/// (Jᵀ)⁺ τ with the damped least-squares inverse (J Jᵀ + λ² I)⁻¹ J τ. No allocation.
Vec6 wrench_from_joint_torques(const Jacobian& J, const JointVector& tau, double damping) noexcept;

// --- 2. eqs. (15)–(19) --------------------------------------------------------------------------------------

/// The default K, B (see the header comment for the reading of eq. (22)) and h_m (L397).
struct AdmittanceParams {
  double dt_s = 0.02;                                                    ///< L385
  Vec6 deadband = (Vec6() << 8, 8, 8, 3, 3, 3).finished();               ///< h_m, N and N·m (L397)
  Vec6 stiffness = (Vec6() << 250, 250, 500, 170, 170, 170).finished();  ///< k, N/m, N·m/rad (eq. (22) read)
  Vec6 damping = (Vec6() << 5, 5, 10, 3, 3, 3).finished();               ///< b, N·s/m, N·m·s/rad (eq. (22) read)
  double max_translation_m = 0.05;                                       ///< bound on |δt| (seed silent)
  double max_rotation_rad = 0.2;                                         ///< bound on |δθ| (seed silent)
};

/// Eq. (16): ^S W_E from the pose of E in S.
Mat6 wrench_transform(const Iso3& S_T_E) noexcept;
/// Eq. (17), component-wise.
Vec6 deadband(const Vec6& h, const Vec6& h_m) noexcept;
/// The dual of eq. (16) rotated to the base: ^B Δp_E from ^S Δp (see the header comment).
Vec6 support_to_base_displacement(const Iso3& B_T_S, const Iso3& S_T_E, const Vec6& S_dp) noexcept;

class SupportAdmittance {
 public:
  struct Input {
    bool valid = true;
    bool enabled = true;            ///< false: zero correction (reason kDisabled)
    Iso3 B_T_E = Iso3::Identity();  ///< measured tool pose, base frame
    Vec6 E_h_E = Vec6::Zero();      ///< external wrench on E, E axes (WrenchEstimator::Output::E_h_E)
  };
  struct Output {
    Vec6 S_h_E = Vec6::Zero();   ///< eq. (15)
    Vec6 h_adm = Vec6::Zero();   ///< eq. (17)
    Vec6 S_dp = Vec6::Zero();    ///< eq. (19), [δt; δθ] at S, S axes
    Vec6 B_dp_E = Vec6::Zero();  ///< for the IK controller
    AdmittanceStatus status = AdmittanceStatus::kOk;
    AdmittanceReason reason = AdmittanceReason::kNone;
    bool saturated = false;
  };

  /// B_T_S: the support pose found by the identification (§5).
  explicit SupportAdmittance(const Iso3& B_T_S, const AdmittanceParams& params = {});
  static Status validate_params(const AdmittanceParams& params);
  static AdmittanceReason validate_input(const Input& in) noexcept;
  void step(const Input& in, Output& out) noexcept;
  /// New K and B (L391: "the admittance parameters must be varied online"); keeps the state. False (and nothing
  /// changed) when they are not finite, k ≤ 0 or b < 0.
  bool set_gains(const Vec6& stiffness, const Vec6& damping) noexcept;
  void set_support_pose(const Iso3& B_T_S) noexcept { B_T_S_ = B_T_S; }
  void reset() noexcept { state_.setZero(); }
  const Vec6& state() const noexcept { return state_; }
  const AdmittanceParams& params() const noexcept { return p_; }

  /// The per-axis pole a = b/(Δt k + b) of eq. (19).
  Vec6 poles() const noexcept;
  /// The largest environment stiffness per axis for which the loop with a one-cycle delay is stable: k + 2b/Δt.
  Vec6 max_environment_stiffness() const noexcept;

 private:
  void zero(AdmittanceReason reason, Output& out) noexcept;
  Iso3 B_T_S_;
  AdmittanceParams p_;
  bool params_ok_ = false;
  Vec6 state_ = Vec6::Zero();
};

// --- 3. waypoint sequencing --------------------------------------------------------------------------------

enum class SequencingMetric : std::uint8_t { kCorrected, kSeed };
enum class SequencerStatus : std::uint8_t { kTracking, kAdvanced, kFinished, kInvalid };

struct WaypointSequencerParams {
  double delta_rad = 0.01;  ///< δ of §4.3 L197 (seed: "arbitrary")
  SequencingMetric metric = SequencingMetric::kCorrected;
};

class WaypointSequencer {
 public:
  struct Input {
    bool valid = true;
    JointVector q_measured;  ///< q̂
    JointVector dq;          ///< the admittance's Δq (empty: zero)
  };
  struct Output {
    int index = 0;          ///< i after this step
    JointVector q_ref;      ///< q* = q_i + Δq (q_i when Δq is empty or invalid input)
    double error = 0.0;     ///< the compared distance, rad
    bool finished = false;  ///< the last waypoint reached
    SequencerStatus status = SequencerStatus::kTracking;
    AdmittanceReason reason = AdmittanceReason::kNone;
  };

  /// Copies the waypoints (allocation here only). Each must have the same size, 1 … kMaxDof.
  static Result<WaypointSequencer> create(std::vector<JointVector> waypoints,
                                          const WaypointSequencerParams& params = {});
  AdmittanceReason validate_input(const Input& in) const noexcept;
  /// At most one advance per step (a reference jumps one waypoint per cycle).
  void step(const Input& in, Output& out) noexcept;
  /// Move to waypoint i (clamped to the range).
  void jump_to(int i) noexcept;
  int index() const noexcept { return i_; }
  int size() const noexcept { return static_cast<int>(w_.size()); }

 private:
  WaypointSequencer(std::vector<JointVector> w, const WaypointSequencerParams& p) : w_(std::move(w)), p_(p) {}
  std::vector<JointVector> w_;
  WaypointSequencerParams p_;
  int i_ = 0;
};

// --- 4. TCP speed (requirement 4, L114) -----------------------------------------------------------------------

inline constexpr double kCollaborativeTcpSpeed_m_per_s = 0.25;  ///< seed 004 L114, L453

struct TcpSpeedLimit {
  JointVector q;           ///< the limited reference
  double speed_in = 0.0;   ///< chord / Δt of the step asked for, m/s
  double speed_out = 0.0;  ///< … of the step given
  double scale = 1.0;      ///< fraction of the step kept
  bool limited = false;
  bool valid = true;  ///< false: bad input, q = q_prev (hold)
};

/// Scales q_prev → q_next so that the tool origin moves at most v_max · dt (see the header comment). Bad input
/// (non-finite, sizes, dt ≤ 0, v_max ≤ 0) → hold q_prev (valid false); a non-finite q_prev → q = q_prev as well,
/// the caller must not send it. Uses `kin` as scratch. No allocation.
void limit_tcp_speed(const robot::RobotModel& model, const JointVector& q_prev, const JointVector& q_next, double dt,
                     double v_max, robot::KinematicsData& kin, TcpSpeedLimit& out) noexcept;
/// ‖J_v(q) q̇‖, the TCP speed for the supervisor's check. NaN for bad input. Uses `kin` as scratch.
double tcp_speed(const robot::RobotModel& model, const JointVector& q, const JointVector& dq,
                 robot::KinematicsData& kin) noexcept;

}  // namespace cellmate::control
