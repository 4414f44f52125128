// cellmate/control/otg.hpp — a jerk-limited online trajectory generator (OTG) for N joints, Ruckig-style.
//
// Contract. Construct `Otg(dof, dt)` once (dof ≤ kMaxDof, dt > 0 the servo period, e.g. 1 ms). Each servo cycle
// call `update(input, output) noexcept`: it allocates nothing, throws nothing, and writes the next position,
// velocity and acceleration, one period dt later, of a trajectory that goes from the input's current state
// (p, v, a) to its target (p_f, v_f, a_f = 0) with |v| ≤ v_max, |a| ≤ a_max, |j| ≤ j_max per joint — from the
// moment the state is within those limits (an initial state beyond them is first braked back into them, see
// below). The trajectory is recomputed whenever the input differs from the last one (a new target every 20 ms
// of the seed's admittance + IK loop, seed 004 §4.3 L178–200, §6 L293–340, Δt = 20 ms at L385); otherwise it is
// followed. Pass the output back (`output.pass_to_input(input)`) as Ruckig's users do, or feed the measured state.
// Result: kWorking while the trajectory runs, kFinished once its duration is reached (the state then stays
// on the target, moving at v_f), kError with a reason (validate_input()) for a bad input — then the output is a
// safe hold, stated below.
//
// The paper streamed its joint reference q* through Reflexxes (seed 004 L385); neither Reflexxes nor Ruckig is in
// Debian, so this is written here, after the problem statement of Berscheid & Kröger, "Jerk-limited Real-time
// Trajectory Generation with Arbitrary Target States", RSS 2021 (Ruckig): no code of theirs is used.
//
// Algorithm, one joint (otg.cpp; docs/otg.md has the derivation):
//  1. Brake (only if the state is beyond the limits): if |a| > a_max, ramp a back to ±a_max at ∓j_max; then, if
//     the velocity at which a ramp of a to 0 would arrive, v_stop = v + a|a|/(2 j_max), is beyond ±v_max, keep a
//     jerk ∓j_max (and a hold at ∓a_max) until v_stop = ±v_max. This is a fixed rule, not part of an optimum:
//     from such a state the move is not claimed time-optimal (nor is Ruckig's, which brakes the same way).
//  2. Profiles from the braked state are parametrised by the peak velocity v_p ∈ [−v_max, v_max]: a
//     time-optimal jerk-limited velocity change (v, a) → (v_p, 0) (a trapezoid or triangle of acceleration,
//     ≤ 3 phases), a cruise at v_p for t_c ≥ 0, and a velocity change (v_p, 0) → (v_f, 0): the 7-phase profile
//     with its degenerate cases (no constant-acceleration phase: triangles; no cruise: t_c = 0; Ruckig's UDDU and
//     UDUD shapes: both velocity changes down/up or one each). With D(v_p) the displacement of the two changes,
//     t_c = (Δp − D(v_p)) / v_p must be ≥ 0.
//  3. Minimum duration: the least duration among v_p = ±v_max with t_c ≥ 0 and the roots of D(v_p) = Δp (no
//     cruise). D is one closed-form expression between its breakpoints (v_p = v_stop and v_p = v_f, where a
//     change switches direction, and the v_p beyond which a change reaches ±a_max) — a quadratic where both
//     changes hold ±a_max, so Δp − D can cross zero twice inside a piece. The roots are bracketed on the
//     breakpoints, 0, ±v_max, 2 Chebyshev points and the vertex of a parabola through three samples in each
//     piece (≤ 33 samples; exact turning point for a quadratic piece), and refined by the Illinois method to
//     machine precision. Rest-to-rest this is the closed-form time-optimal move (tested to 1e-9 s relative);
//     from a general state it is the optimum over this family, which holds every profile whose acceleration
//     passes through zero at the velocity peak, tested against a brute-force scan of 10001 peak velocities
//     with bisected roots (worst 6e-15 relative over 20000 random states). Two roots between two samples of a
//     non-quadratic piece would still be missed (not seen; not proven impossible).
//  4. Time synchronisation (default): every joint is given the slowest joint's duration T. A joint finds a
//     profile of duration T by solving T_AB(v_p) + t_c(v_p) = T for v_p: between two samples whose durations
//     straddle T, or on the slow branch v_p → 0 on the side where t_c > 0 (the duration grows without bound
//     there; bracketed from the asymptote T ≈ T_AB(0) + (Δp − D(0))/v_p). The set of durations a joint can
//     take may have gaps (Ruckig's "blocked intervals": a joint that must reverse is either quick or slow, not
//     in between): when T lies in one (no bracket found), T is raised to the least sampled duration above it
//     that the joint can take — the largest such raise over the joints — and every joint is solved again
//     (≤ 2·dof + 2 rounds). If that fails, the joints move unsynchronised, each time-optimal
//     (OtgOutput::synchronized = false; 0 in 10000 random 7-DOF inputs). Blocked intervals are thus handled,
//     but the raised T is a sampled duration, so it may exceed the true lower edge of the next interval. No
//     phase synchronisation (straight lines in joint space), no position limits, no target acceleration ≠ 0, no
//     velocity control interface, no minimum limits distinct from the maximum ones.
//
// Bad input (validate_input(): size mismatch, NaN/Inf anywhere, a limit ≤ 0, |v_f| > v_max): kError with the
// reason, and a safe hold: if a valid trajectory was running, a jerk-limited stop from the last output state
// (velocity ramped to 0 with the last valid limits, no position target) is started and followed until the
// input is valid again; if there never was a valid input, the output holds the input's current position (or
// the last output position where that is not finite) with zero velocity and acceleration.
#pragma once

#include <array>

#include "cellmate/core/types.hpp"

namespace cellmate::control {

enum class OtgSynchronization {
  kTime,  ///< every joint finishes at the slowest joint's duration (default)
  kNone,  ///< every joint time-optimal on its own
};

enum class OtgResult { kWorking, kFinished, kError };

enum class OtgError {
  kNone,
  kDofMismatch,        ///< a vector of the input is not of the Otg's dof
  kNonFinite,          ///< NaN/Inf in the current state, the target or a limit
  kBadLimit,           ///< a v_max, a_max or j_max ≤ 0
  kTargetVelocity,     ///< |v_f| > v_max (the target state must lie within the limits)
  kCalculationFailed,  ///< no profile found (a bug; the output holds)
};

const char* to_string(OtgResult r) noexcept;
const char* to_string(OtgError e) noexcept;

struct OtgInput {
  JointVector current_position, current_velocity, current_acceleration;
  JointVector target_position, target_velocity;  ///< target acceleration is 0
  JointVector max_velocity, max_acceleration, max_jerk;
  OtgSynchronization synchronization = OtgSynchronization::kTime;
  /// All vectors of size dof: zero state and target, the given limits.
  static OtgInput make(int dof, double v_max, double a_max, double j_max);
  bool operator==(const OtgInput&) const = default;
};

/// One joint's profile: piecewise-constant jerk from (p0, v0, a0), then constant velocity v_f after the end.
struct OtgProfile {
  static constexpr int kMaxSegments = 10;  ///< brake 2 + change 3 + cruise 1 + change 3, one spare
  int n = 0;
  std::array<double, kMaxSegments> t{};  ///< segment durations, s
  std::array<double, kMaxSegments> j{};  ///< segment jerks
  double p0 = 0, v0 = 0, a0 = 0;         ///< initial state
  double pf = 0, vf = 0;                 ///< target (a_f = 0)
  double duration = 0;                   ///< Σ t
  double brake_duration = 0;             ///< the first segments that bring the state within the limits
  double peak_velocity = 0;              ///< v_p
  double cruise_duration = 0;            ///< t_c
  bool velocity_limit_reached = false;   ///< |v_p| = v_max with a cruise
  /// State at time t ≥ 0 by integrating the segments; after the end p_f + v_f (t − duration), v_f, 0.
  void at_time(double t, double& p, double& v, double& a) const noexcept;
  /// The state the segments integrate to at their end (not snapped to the target: for tests).
  void integrated_end(double& p, double& v, double& a) const noexcept;
};

struct OtgTrajectory {
  int dof = 0;
  double duration = 0;        ///< the longest joint's duration
  bool synchronized = false;  ///< every joint's profile has that duration
  std::array<OtgProfile, kMaxDof> profiles{};
  void at_time(double t, JointVector& p, JointVector& v, JointVector& a) const noexcept;
};

struct OtgOutput {
  JointVector new_position, new_velocity, new_acceleration;
  double time = 0;               ///< s since the trajectory was (re)computed, at the new state
  double duration = 0;           ///< of the current trajectory
  bool new_calculation = false;  ///< this update recomputed the trajectory
  bool synchronized = false;
  OtgError error = OtgError::kNone;
  OtgTrajectory trajectory;  ///< per-joint profile information
  /// Ruckig's pass_to_input: the new state becomes the input's current state.
  void pass_to_input(OtgInput& in) const noexcept;
};

/// kNone if `in` is a valid input for `dof` joints.
OtgError validate_input(const OtgInput& in, int dof) noexcept;

/// One joint: the minimum-duration profile (step 1–3 above). false only on a numerical failure.
bool otg_min_time_profile(double p0, double v0, double a0, double pf, double vf, double v_max, double a_max,
                          double j_max, OtgProfile& out) noexcept;
/// One joint: a profile of exactly `duration` (≥ the minimum), or false and `next_duration` = the least sampled
/// duration above it this joint can take (+inf if none).
bool otg_profile_with_duration(double p0, double v0, double a0, double pf, double vf, double v_max, double a_max,
                               double j_max, double duration, OtgProfile& out, double& next_duration) noexcept;

class Otg {
 public:
  /// dof is clamped to [1, kMaxDof], a dt ≤ 0 taken as 1 ms.
  Otg(int dof, double dt);
  int dof() const noexcept { return dof_; }
  double dt() const noexcept { return dt_; }
  /// Offline: the whole trajectory for `in` (validated). Allocation-free.
  OtgError calculate(const OtgInput& in, OtgTrajectory& traj) const noexcept;
  /// Online: one servo period. Allocation-free, exception-free; a recalculation uses ~35 kB of stack (per-joint
  /// samples for kMaxDof joints), so a real-time thread needs a stack above that.
  OtgResult update(const OtgInput& in, OtgOutput& out) noexcept;
  void reset() noexcept;

 private:
  int dof_;
  double dt_;
  bool have_trajectory_ = false;
  bool stopping_ = false;
  double time_ = 0;
  OtgInput last_input_;
  OtgTrajectory traj_;
  JointVector last_p_, last_v_, last_a_;
  bool have_last_state_ = false;
};

}  // namespace cellmate::control
