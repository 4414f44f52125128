// cellmate/ik/numeric_ik.hpp — numeric inverse kinematics for any RobotModel: Levenberg–Marquardt with joint
// limits, a multi-start mode that collects distinct solutions, and a null-space objective for redundant arms.
//
// The analytic all-solution IK of the Gen3 lite (seed 003 §4) lives beside it; this is the general fallback
// every built-in robot has (issue 6, part 2), and the baseline of seed 003 §9 ("one numeric IK solution").
//
// Method (Ruckig style: input/params in, solution out, a result code):
//   e = [p_t − p(q); log(R_t R(q)ᵀ)] (world frame, m and rad), J = tool Jacobian (world, rows [v; ω]).
//   Step: (JᵀJ + λI) Δq = Jᵀ e, λ shrunk ×0.3 after a step that lowers |e|², grown ×10 after one that does
//   not (the step is then rejected). (Marquardt's diag(JᵀJ) scaling was tried: from the same random starts on
//   the Gen3 lite it failed 12 of 200 poses with 9 starts, plain λI 7.) Joint limits: a joint at a limit whose
//   step points outward is frozen for that step (active set) and q is projected onto [lower, upper];
//   `respect_limits = false` leaves them free. A single start ends in a local minimum often enough on arms
//   with narrow limits that solve_ik_multistart() with ~32 starts is the dependable call (0 of 200 random
//   Gen3 lite poses failed with 33 starts).
//   Redundant arms (n > 6): after each accepted step, a null-space term (I − J⁺J)·k·∇h moves towards the
//   objective h without changing the pose to first order: the middle of the joint ranges, or a reference
//   posture (e.g. a chosen elbow position) — `NullspaceObjective`.
// Converged when |e_p| ≤ position_tolerance_m and |e_r| ≤ rotation_tolerance_rad.
// solve_ik() allocates nothing (fixed-size Eigen up to kMaxDof); solve_ik_multistart() fills a vector.
#pragma once

#include <cstdint>
#include <vector>

#include "cellmate/core/types.hpp"
#include "cellmate/robot/robot_model.hpp"

namespace cellmate::ik {

enum class NullspaceObjective : std::uint8_t {
  kNone,
  kJointLimitDistance,  ///< towards the middle of every joint's range
  kReference,           ///< towards `q_reference`
};

struct NumericIkParams {
  int max_iterations = 200;
  double position_tolerance_m = 1e-10;
  double rotation_tolerance_rad = 1e-10;
  double lambda_initial = 1e-3;
  double lambda_max = 1e8;  ///< beyond it the solve gives up (a local minimum or an unreachable pose)
  bool respect_limits = true;
  NullspaceObjective objective = NullspaceObjective::kNone;
  JointVector q_reference;      ///< kReference: the posture to stay close to
  double nullspace_gain = 0.2;  ///< k of the null-space step (per iteration)
  // Multi-start.
  int starts = 32;                       ///< random starts (uniform within the limits) after the seed
  std::uint64_t rng_seed = 1;            ///< same seed, same solutions
  double distinct_tolerance_rad = 1e-3;  ///< solutions closer than this (max |Δq_j|) are one solution
};

enum class IkResult : std::uint8_t {
  kOk,            ///< converged
  kNoSolution,    ///< did not converge (unreachable, or a local minimum from this start)
  kInvalidInput,  ///< see validate_input()
};
const char* to_string(IkResult r) noexcept;

struct IkSolution {
  JointVector q;
  double position_error_m = 0.0;
  double rotation_error_rad = 0.0;
  int iterations = 0;
  bool within_limits = false;
};

/// nullptr when the inputs are usable, else a static one-line reason.
const char* validate_input(const robot::RobotModel& model, const Iso3& world_T_target, const JointVector& q_seed,
                           const NumericIkParams& params) noexcept;

/// One solution from `q_seed`. `out.q` holds the last iterate also when the result is kNoSolution.
IkResult solve_ik(const robot::RobotModel& model, const Iso3& world_T_target, const JointVector& q_seed,
                  const NumericIkParams& params, IkSolution& out) noexcept;

/// Solutions from `q_seed` and `params.starts` random starts, distinct to `distinct_tolerance_rad`, sorted by
/// distance from `q_seed` (max |Δq_j|). Empty when none converged; kInvalidInput leaves `out` empty.
IkResult solve_ik_multistart(const robot::RobotModel& model, const Iso3& world_T_target, const JointVector& q_seed,
                             const NumericIkParams& params, std::vector<IkSolution>& out);

}  // namespace cellmate::ik
