// cellmate/planning/motion.hpp — what a motion primitive of seed 000's trajectory planner (§3.4) hands to the
// controller each step, and the motion-ended acknowledgment the pick-and-place FSM (§3.5) reads.
#pragma once

#include <optional>

#include "cellmate/core/types.hpp"

namespace cellmate::planning {

/// The motion-ended acknowledgment of seed 000 §3.4/§3.5 ("receiving a motion ended acknowledgment, that
/// serves as input to move on to the next state"). kRunning until the motion ends; then one of the others,
/// which stays until the next motion starts.
enum class MotionOutcome {
  kIdle,       ///< no motion started
  kRunning,    ///< still moving
  kReached,    ///< point-to-point: the target pose was commanded at the end of the trajectory
  kContact,    ///< contact-detection: the force threshold was crossed (every moving axis, per-axis mode)
  kNoContact,  ///< contact-detection: travel limit or timeout reached without contact
  kAborted,    ///< abort() was called, or an input was bad (see MotionDetail)
};

/// Why a motion ended, beyond its outcome.
enum class MotionDetail { kNone, kTravelLimit, kTimeout, kNonFiniteWrench, kNonFiniteTime, kAbortRequested };

const char* to_string(MotionOutcome o) noexcept;
const char* to_string(MotionDetail d) noexcept;

inline bool ended(MotionOutcome o) noexcept { return o != MotionOutcome::kRunning && o != MotionOutcome::kIdle; }

/// One step's reference for the Cartesian impedance controller (cellmate/control/cartesian_impedance.hpp).
struct MotionReference {
  Iso3 pose = Iso3::Identity();      ///< X_d, world_T_tool
  Vec6 twist = Vec6::Zero();         ///< Ẋ_d = [v; ω], world frame
  Vec6 acceleration = Vec6::Zero();  ///< Ẍ_d (feed-forward, if a controller wants it)
  /// The direction the impedance should be stiff along (seed 000 eq. (8) û), when the motion has one:
  /// contact-detection motions set it to the direction still moving; none = isotropic. Whether the controller
  /// adapts to it is the FSM's call (seed 000 §3.5 activates the adaptation in "Place" only).
  std::optional<Vec3> motion_vector;
  MotionOutcome outcome = MotionOutcome::kIdle;
  MotionDetail detail = MotionDetail::kNone;
};

}  // namespace cellmate::planning
