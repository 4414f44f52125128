// cellmate/planning/trajectory_planner.hpp — seed 000 §3.4's trajectory planner: one object that runs the
// current motion primitive (point-to-point or contact-detection) each control step and raises the
// motion-ended acknowledgment the FSM of §3.5 waits for ("Every state communicates with the Trajectory planner,
// asking for a desired motion (point-to-point or contact-detection) and receiving a motion ended
// acknowledgment"). The FSM reads `MotionReference::outcome` (or outcome()); `ended(outcome)` is the ack.
//
// Starting a motion replaces the current one (a new request from the FSM wins). abort() ends the running
// motion with kAborted and holds the last reference. step() is allocation-free and noexcept.
#pragma once

#include "cellmate/planning/contact_motion.hpp"
#include "cellmate/planning/point_to_point.hpp"

namespace cellmate::planning {

class TrajectoryPlanner {
 public:
  enum class Primitive { kNone, kPointToPoint, kContact };

  Status point_to_point(const Iso3& from, const Iso3& to, double t0, const CartesianLimits& limits = {});
  Status contact(const Iso3& current_pose, const Vec6& bias_wrench, double t0, const ContactMotionParams& params);
  /// The reference at time t; `measured_wrench` ([f; m] on the tool, world frame) feeds the contact test.
  void step(double t, const Vec6& measured_wrench, MotionReference& out) noexcept;
  void abort() noexcept;

  Primitive primitive() const noexcept { return primitive_; }
  MotionOutcome outcome() const noexcept { return last_.outcome; }
  const ContactMotion& contact_motion() const noexcept { return contact_; }
  const PointToPoint& point_to_point_motion() const noexcept { return p2p_; }

 private:
  Primitive primitive_ = Primitive::kNone;
  PointToPoint p2p_;
  ContactMotion contact_;
  MotionReference last_;
  bool aborted_ = false;
};

}  // namespace cellmate::planning
