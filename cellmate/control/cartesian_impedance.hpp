// cellmate/control/cartesian_impedance.hpp — the self-tuning Cartesian impedance controller of seed 000 §3.3.
//
// Shape: libfranka / Ruckig style. Construct once with a RobotModel and CartesianImpedanceParams
// (validate_params() says what is wrong); then call `step(const Input&, Output&) noexcept` once per control
// period. step() allocates nothing, throws nothing, and never outputs a non-finite torque.
//
// What step() computes (seed 000 eqs. (4)–(9)):
//   X_m, J, C(q,q̇)q̇, g(q)                     from the RobotModel at the measured q, q̇
//   e = X_d − X_m = [p_d − p_m; e_rot]          eq. (7); e_rot: see below
//   F_c = K_c e + D_c (Ẋ_d − J q̇)              eq. (7), twists [v; ω] at the tool origin, world (= base) frame
//   τ_st = (I − J†J)(k_ns (q_i − q) − d_ns q̇)  eq. (6) with a stiffness and a damping (see below)
//   τ = Jᵀ F_c + τ_st + C(q,q̇)q̇ [+ g(q)]     eqs. (4)–(5); g only when params.compensate_gravity
//   then torque-rate saturation, then effort saturation.
//
// Conventions and the choices the seed leaves open, stated:
//  - Orientation error (franka_example_controllers' cartesian_impedance_example_controller convention, error
//    expressed in the base frame): with unit quaternions q_m, q_d of R_m, R_d, put q_d in q_m's hemisphere
//    (q_m·q_d ≥ 0), then e_rot = 2 R_m vec(q_m⁻¹ q_d) = 2 sin(θ/2) n, where θ n is the rotation from X_m to X_d
//    in world axes. The factor 2 (franka uses 1) makes K_rot the true small-angle stiffness
//    (e_rot = θ n + O(θ³)); like franka's, the error stays bounded (|e_rot| ≤ 2) for large errors.
//  - The M(q)q̈ of eq. (4) is the robot's response, not a commanded term: no desired-acceleration feed-forward,
//    as in franka's example. C(q,q̇)q̇ is commanded (eq. (4)).
//  - Gravity: a Panda under FCI compensates gravity itself, cellmate's simulator does not; hence
//    `compensate_gravity`, default true (the simulator).
//  - Null space, eq. (6): printed as (I − J†J)(q_i − q_m), which is a stiffness of 1 N·m/rad and no damping;
//    here k_ns (default 1 N·m/rad, the literal eq. (6)) and d_ns (default 2√k_ns: critically damped for a
//    1 kg·m² joint, franka's rule). J† is the Moore–Penrose pseudo-inverse Jᵀ(JJᵀ)⁻¹ (not the dynamically
//    consistent one). For it J†J is symmetric, so (I − J†J) = (I − J†J)ᵀ = (I − Jᵀ J†ᵀ): the projector eq. (6)
//    literally prints is the transpose form franka's example uses, the correct projector for torques.
//    It gives J†ᵀ τ_st = 0: the null-space torque asks for no end-effector wrench, so at rest the Cartesian
//    stiffness alone balances an external wrench (tested, tests/control/test_cartesian_impedance.cpp).
//    (JJᵀ is inverted with a tiny Tikhonov term, `pinv_damping`, so that a singular J gives a bounded J†.)
//  - Eq. (8): K_t^des = U Σ_k Uᵀ, D_t^des = U Σ_d Uᵀ, U = [û, v, w] from motion_basis() (deterministic).
//    Damping per principal axis d = 2 ζ √(k m) with ζ = damping_ratio and m = effective_mass_kg (defaults 1
//    and 1 kg: d = 2√k, franka's rule). Rotation: K_rot = k_rot I₃ (default 30 N·m/rad; the seed does not give
//    one), D_rot = 2 ζ √(k_rot I_eff) I₃ with I_eff = effective_inertia_kgm2 (default 0.05 kg·m²: D_rot = 2.4
//    N·m·s/rad). Not franka's 2√k_rot (I_eff = 1): on cellmate's Panda without a hand at 1 kHz, measured on the
//    closed loop of the tests, D_rot = 11 N·m·s/rad leaves a sustained wrist oscillation (|q̇| ≈ 0.09 rad/s)
//    and 22 diverges — a damping of D per 1 ms step on a wrist link of ~5e-3 kg·m² over-corrects.
//  - Modes. kAdaptive with û: eq. (8) (k_high along û, k_low across, seed 000 §5: 1400 and 200 N/m).
//    kAdaptive without û (free-space point-to-point motions): isotropic `k_free` (default k_high, stiff tracking
//    when nothing is in contact). kStiff is §5's "impedance adaptation off" comparison (Fig. 10): isotropic
//    k_stiff (default 1400 N/m) along every axis whatever û says, so that the item stops where the estimated
//    goal is and the force threshold trips there.
//  - Eq. (9), K_c ← f K_c^des + (1 − f) K_c (and D_c): f = 0.005 at 1 kHz (seed 000 §5). For another control
//    period dt the filter uses f_eff = 1 − (1 − f)^(dt / 1 ms), so that the blend per millisecond is the same
//    at every rate. The first step after construction/reset() starts at K_c = K_c^des (no ramp from zero).
//  - Torque rate: |τ_k − τ_{k−1}| ≤ max_torque_rate · dt (default 1000 N·m/s, franka example's 1 N·m per ms),
//    applied to the whole command; the first step takes the previous command to be g(q) (what a robot that
//    holds itself applies) when compensating gravity, else 0. Then |τ_j| ≤ effort limit of the RobotModel.
//  - Bad input (valid == false, a NaN/Inf anywhere, a size mismatch, a zero motion vector, dt ≤ 0): a safe
//    hold command — g(q_last valid) (when compensating gravity) − d_hold q̇ (when q̇ is finite), through the
//    same saturation (zero torque minus damping if no valid q was ever seen) — status kHold with the reason.
//    Stale input is the caller's to judge: it sets `valid`. Invalid parameters make every step() hold.
#pragma once

#include <optional>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/robot/robot_model.hpp"

namespace cellmate::control {

struct CartesianImpedanceParams {
  double k_high_N_per_m = 1400.0;        ///< seed 000 §5, eq. (8): stiffness along the motion vector
  double k_low_N_per_m = 200.0;          ///< seed 000 §5, eq. (8): stiffness across it
  double k_free_N_per_m = 1400.0;        ///< kAdaptive without a motion vector: isotropic
  double k_stiff_N_per_m = 1400.0;       ///< kStiff ("adaptation off", §5 Fig. 10): isotropic
  double k_rot_Nm_per_rad = 30.0;        ///< rotational stiffness (seed silent)
  double damping_ratio = 1.0;            ///< ζ in d = 2 ζ √(k m)
  double effective_mass_kg = 1.0;        ///< m in d = 2 ζ √(k m), translation
  double effective_inertia_kgm2 = 0.05;  ///< I in d = 2 ζ √(k I), rotation
  double filter_f = 0.005;               ///< eq. (9) f per `filter_reference_period_s` (seed 000 §5)
  double filter_reference_period_s = 1e-3;
  double nullspace_stiffness_Nm_per_rad = 1.0;          ///< eq. (6) literally: 1
  std::optional<double> nullspace_damping_Nms_per_rad;  ///< default 2√k_ns
  bool compensate_gravity = true;                       ///< false for a robot that adds g itself (Panda FCI)
  double max_torque_rate_Nm_per_s = 1000.0;             ///< franka example: 1 N·m per 1 ms
  double hold_damping_Nms_per_rad = 2.0;                ///< joint damping of the hold command
  double pinv_damping = 1e-9;  ///< λ² in J† = Jᵀ(JJᵀ + λ²I)⁻¹ (m², tiny: only guards a singular J)
};

enum class ImpedanceMode { kAdaptive, kStiff };

enum class ControlStatus { kOk, kHold };

enum class ControlReason {
  kNone,
  kInputNotValid,     ///< Input::valid was false (stale or missing, the caller's judgement)
  kNonFiniteInput,    ///< NaN/Inf in q, q̇, pose, twist, motion vector or dt
  kSizeMismatch,      ///< q or q̇ not of the model's size
  kBadMotionVector,   ///< a motion vector of (near) zero length
  kBadPeriod,         ///< dt ≤ 0
  kNonFiniteCommand,  ///< finite input gave a non-finite torque (a bug; held instead)
  kInvalidParams,     ///< the parameters failed validate_params()
  kBadModelTerms,     ///< ModelTerms of the wrong size or non-finite (from the caller or the model)
};

const char* to_string(ControlStatus s) noexcept;
const char* to_string(ControlReason r) noexcept;

/// The model terms step() needs, at the measured q, q̇: from cellmate's dynamics (step(Input, Output)) or
/// from elsewhere — a robot's own model library (libfranka's franka::Model) or KDL (bench/bench_control.cpp).
struct ModelTerms {
  Iso3 world_T_tool = Iso3::Identity();
  Jacobian jacobian;     ///< 6 × n, rows [v; ω], tool origin, world frame
  JointVector coriolis;  ///< C(q, q̇) q̇
  JointVector gravity;   ///< g(q)
};

class CartesianImpedance {
 public:
  struct Input {
    bool valid = true;                     ///< false: stale or missing reading (the caller decides) → hold
    double dt = 1e-3;                      ///< s, the control period
    JointVector q;                         ///< measured joint positions
    JointVector dq;                        ///< measured joint velocities
    Iso3 desired_pose = Iso3::Identity();  ///< X_d = world_T_tool desired
    Vec6 desired_twist = Vec6::Zero();     ///< Ẋ_d = [v; ω], world frame
    std::optional<Vec3> motion_vector;     ///< û (world frame); none = isotropic
    ImpedanceMode mode = ImpedanceMode::kAdaptive;
    /// [f; m] at the tool, world frame, N and N·m: compensates a held load the model does not carry (what
    /// libfranka's setLoad does), e.g. (0, 0, m g) for a grasped item of mass m. Added to F_c in τ = Jᵀ(F_c + this).
    Vec6 load_wrench = Vec6::Zero();
  };
  struct Output {
    JointVector tau;                 ///< command, N·m
    Mat6 stiffness = Mat6::Zero();   ///< K_c after eq. (9)
    Mat6 damping = Mat6::Zero();     ///< D_c after eq. (9)
    Vec6 wrench = Vec6::Zero();      ///< F_c of eq. (7), [f; m], world frame
    Vec6 pose_error = Vec6::Zero();  ///< X_d − X_m as used in eq. (7)
    JointVector tau_nullspace;       ///< τ_st of eq. (6)
    ControlStatus status = ControlStatus::kOk;
    ControlReason reason = ControlReason::kNone;
    bool torque_saturated = false;  ///< some |τ_j| was clipped to its effort limit
    bool rate_limited = false;      ///< some τ_j was clipped by the torque-rate limit
  };

  /// The model is copied (a RobotModel is immutable). Check validate_params(params) first: an invalid
  /// parameter set makes every step() hold.
  CartesianImpedance(const robot::RobotModel& model, const CartesianImpedanceParams& params = {});

  static Status validate_params(const CartesianImpedanceParams& params);

  /// One control period with cellmate's own kinematics and dynamics.
  void step(const Input& in, Output& out) noexcept;
  /// The same with the model terms computed by the caller (another dynamics library, the robot's own model).
  void step(const Input& in, const ModelTerms& terms, Output& out) noexcept;

  /// Forget the filter state (eq. (9) restarts at K^des), the previous torque, and the null-space reference
  /// (the next valid q becomes q_i of eq. (6)).
  void reset() noexcept;
  /// Set q_i of eq. (6) explicitly (else: the first valid measured q).
  void set_nullspace_reference(const JointVector& q_i) noexcept;

  /// The model terms at (q, q̇) from cellmate's dynamics.
  void compute_terms(const JointVector& q, const JointVector& dq, ModelTerms& terms) noexcept;

  const CartesianImpedanceParams& params() const noexcept { return p_; }
  const robot::RobotModel& model() const noexcept { return model_; }

 private:
  void hold(const Input& in, ControlReason reason, Output& out) noexcept;
  void saturate(const JointVector& tau_prev_default, double dt, Output& out) noexcept;
  void desired_impedance(const Input& in, Mat6& K, Mat6& D) const noexcept;

  robot::RobotModel model_;
  CartesianImpedanceParams p_;
  bool params_ok_ = false;
  double d_ns_ = 0.0;
  JointVector effort_;
  robot::KinematicsData kin_;
  ModelTerms terms_;
  Mat6 K_ = Mat6::Zero(), D_ = Mat6::Zero();
  bool filter_started_ = false;
  JointVector tau_prev_;
  bool have_tau_prev_ = false;
  JointVector q_i_;
  bool have_q_i_ = false;
  JointVector q_last_valid_;
  bool have_q_last_valid_ = false;
};

/// U of eq. (8): an orthonormal, right-handed basis [û, v, w] with û = u/|u| as its first column. v is the
/// unit vector of the world axis least aligned with û, made orthogonal to û (Gram–Schmidt), w = û × v:
/// deterministic, continuous except where two components of |û| tie. Precondition: |u| > 0.
Mat3 motion_basis(const Vec3& u) noexcept;
/// U diag(high, low, low) Uᵀ with U = motion_basis(u): eq. (8) for one 3 × 3 block. Equal to
/// low·I + (high − low) û ûᵀ, whatever v and w are.
Mat3 directional_matrix(const Vec3& u, double high, double low) noexcept;
/// f_eff of eq. (9) for a period dt, given f per reference period: 1 − (1 − f)^(dt / reference).
double filter_factor(double f, double dt, double reference_period) noexcept;
/// e_rot of the orientation error (see the header comment): 2 R_m vec(q_m⁻¹ q_d), hemisphere-corrected.
Vec3 orientation_error(const Mat3& R_desired, const Mat3& R_measured) noexcept;

}  // namespace cellmate::control
