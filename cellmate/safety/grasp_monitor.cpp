// cellmate/safety/grasp_monitor.cpp — see grasp_monitor.hpp.
#include "cellmate/safety/grasp_monitor.hpp"

#include <cmath>

namespace cellmate::safety {

const char* to_string(SlipCause c) noexcept {
  switch (c) {
    case SlipCause::kNone:
      return "none";
    case SlipCause::kTooNarrow:
      return "fingers closed past the part";
    case SlipCause::kWidthChanged:
      return "opening changed since the grasp";
    case SlipCause::kLoadLost:
      return "held load lost";
    case SlipCause::kNonFiniteWidth:
      return "non-finite gripper width";
  }
  return "?";
}

const char* to_string(GraspStatus s) noexcept {
  switch (s) {
    case GraspStatus::kNotArmed:
      return "not armed";
    case GraspStatus::kHeld:
      return "held";
    case GraspStatus::kSuspect:
      return "suspect";
    case GraspStatus::kSlipped:
      return "slipped";
  }
  return "?";
}

Status GraspMonitor::validate(const GraspMonitorParams& p) {
  if (!(p.min_width_m >= 0) || !std::isfinite(p.min_width_m))
    return make_error(ErrorCode::kInvalidArgument, "grasp monitor: min_width_m must be finite and >= 0");
  if (!(p.max_width_change_m > 0))
    return make_error(ErrorCode::kInvalidArgument, "grasp monitor: max_width_change_m must be > 0 (inf: off)");
  if (!(p.min_load_N >= 0) || !std::isfinite(p.min_load_N))
    return make_error(ErrorCode::kInvalidArgument, "grasp monitor: min_load_N must be finite and >= 0");
  if (!(p.debounce_s >= 0) || !std::isfinite(p.debounce_s))
    return make_error(ErrorCode::kInvalidArgument, "grasp monitor: debounce_s must be finite and >= 0");
  return {};
}

Result<GraspMonitor> GraspMonitor::create(const GraspMonitorParams& p) {
  if (Status s = validate(p); !s) return s.error();
  return GraspMonitor(p);
}

GraspStatus GraspMonitor::step(const Input& in, Output& out) noexcept {
  out = Output{};
  if (!in.armed) {
    deb_.reset();
    return out.status = GraspStatus::kNotArmed;
  }
  const bool has_ref = std::isfinite(in.reference_width_m);
  if (has_ref && std::isfinite(in.width_m)) out.width_change_m = in.width_m - in.reference_width_m;
  if (!std::isfinite(in.width_m))
    out.cause = SlipCause::kNonFiniteWidth;
  else if (p_.min_width_m > 0 && in.width_m < p_.min_width_m)
    out.cause = SlipCause::kTooNarrow;
  else if (has_ref && std::abs(in.width_m - in.reference_width_m) > p_.max_width_change_m)
    out.cause = SlipCause::kWidthChanged;
  else if (p_.min_load_N > 0 && in.load_valid && (!std::isfinite(in.load_N) || in.load_N < p_.min_load_N))
    out.cause = SlipCause::kLoadLost;
  out.violation = out.cause != SlipCause::kNone;
  // A non-finite time cannot be debounced: a violation then counts at once.
  if (std::isfinite(in.time_s)) {
    out.slipped = deb_.update(out.violation, in.time_s, p_.debounce_s, 1);
  } else {
    deb_.reset();
    out.slipped = out.violation;
  }
  return out.status = out.slipped ? GraspStatus::kSlipped : out.violation ? GraspStatus::kSuspect : GraspStatus::kHeld;
}

}  // namespace cellmate::safety
