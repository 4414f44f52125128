#include "cellmate/planning/trajectory_planner.hpp"

namespace cellmate::planning {

Status TrajectoryPlanner::point_to_point(const Iso3& from, const Iso3& to, double t0, const CartesianLimits& limits) {
  Status s = p2p_.start(from, to, t0, limits);
  if (!s.ok()) return s;
  primitive_ = Primitive::kPointToPoint;
  aborted_ = false;
  last_ = MotionReference{};
  last_.pose = from;
  last_.outcome = MotionOutcome::kRunning;
  return {};
}

Status TrajectoryPlanner::contact(const Iso3& current_pose, const Vec6& bias_wrench, double t0,
                                  const ContactMotionParams& params) {
  Status s = contact_.start(current_pose, bias_wrench, t0, params);
  if (!s.ok()) return s;
  primitive_ = Primitive::kContact;
  aborted_ = false;
  last_ = MotionReference{};
  last_.pose = current_pose;
  last_.outcome = MotionOutcome::kRunning;
  return {};
}

void TrajectoryPlanner::abort() noexcept {
  if (primitive_ == Primitive::kContact) contact_.abort();
  if (primitive_ == Primitive::kPointToPoint && !ended(last_.outcome)) aborted_ = true;
}

void TrajectoryPlanner::step(double t, const Vec6& measured_wrench, MotionReference& out) noexcept {
  switch (primitive_) {
    case Primitive::kNone:
      out = MotionReference{};
      return;
    case Primitive::kContact:
      contact_.step(t, measured_wrench, out);
      break;
    case Primitive::kPointToPoint:
      if (aborted_) {  // hold where the reference was when abort() came
        out = last_;
        out.twist.setZero();
        out.acceleration.setZero();
        out.outcome = MotionOutcome::kAborted;
        out.detail = MotionDetail::kAbortRequested;
      } else {
        p2p_.step(t, out);
      }
      break;
  }
  last_ = out;
}

}  // namespace cellmate::planning
