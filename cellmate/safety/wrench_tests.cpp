// cellmate/safety/wrench_tests.cpp — see wrench_tests.hpp (seed 004 §7.1). NOT a certified safety function.
#include "cellmate/safety/wrench_tests.hpp"

#include <algorithm>
#include <cmath>

namespace cellmate::safety {

namespace {

/// The first component with |h_i| > tau_i, or −1.
int first_above(const Vec6& h, const Vec6& tau) noexcept {
  for (int i = 0; i < 6; ++i)
    if (std::abs(h[i]) > tau[i]) return i;
  return -1;
}

bool fresh(double now, double stamp, double max_age) noexcept {
  return std::isfinite(stamp) && now - stamp <= max_age && stamp <= now + max_age;
}

}  // namespace

const char* to_string(WrenchState s) noexcept {
  switch (s) {
    case WrenchState::kRun:
      return "run";
    case WrenchState::kSafetyStop:
      return "safety stop";
    case WrenchState::kHandStop:
      return "hand stop";
  }
  return "?";
}

const char* to_string(WrenchEvent e) noexcept {
  switch (e) {
    case WrenchEvent::kNone:
      return "none";
    case WrenchEvent::kPReached:
      return "P reached";
    case WrenchEvent::kClosureComplete:
      return "closure complete";
  }
  return "?";
}

const char* to_string(WrenchReason r) noexcept {
  switch (r) {
    case WrenchReason::kNone:
      return "none";
    case WrenchReason::kOverload:
      return "wrench above tau_s";
    case WrenchReason::kWrenchNotValid:
      return "wrench not valid";
    case WrenchReason::kWrenchStale:
      return "wrench stale";
    case WrenchReason::kNonFiniteWrench:
      return "non-finite wrench";
    case WrenchReason::kHandNear:
      return "hand near the tool";
    case WrenchReason::kHandNotValid:
      return "hand report not valid or stale";
    case WrenchReason::kUnblockedHandAway:
      return "unblocked and hand away";
    case WrenchReason::kHandAway:
      return "hand away";
    case WrenchReason::kPReached:
      return "P reached (tau_1)";
    case WrenchReason::kClosureComplete:
      return "closure complete (tau_2b)";
    case WrenchReason::kInvalidParams:
      return "invalid parameters";
  }
  return "?";
}

WrenchTests::WrenchTests(const WrenchTestParams& params) : p_(params), params_ok_(validate_params(params).ok()) {}

Status WrenchTests::validate_params(const WrenchTestParams& p) {
  auto positive = [](const Vec6& v) { return !v.hasNaN() && (v.array() > 0.0).all(); };
  if (!positive(p.tau_1) || !positive(p.tau_2b) || !positive(p.tau_s) || !p.tau_s.allFinite())
    return make_error(ErrorCode::kInvalidArgument, "thresholds must be > 0 (tau_s finite)");
  if (!(p.release_ratio > 0.0 && p.release_ratio <= 1.0))
    return make_error(ErrorCode::kInvalidArgument, "release_ratio must be in (0, 1]");
  if (!(p.max_wrench_age_s > 0.0) || !(p.max_hand_age_s > 0.0) || !std::isfinite(p.max_wrench_age_s) ||
      !std::isfinite(p.max_hand_age_s))
    return make_error(ErrorCode::kInvalidArgument, "max ages must be finite and > 0");
  return {};
}

WrenchReason WrenchTests::validate_input(const Input& in) const noexcept {
  if (!params_ok_) return WrenchReason::kInvalidParams;
  if (!in.wrench_valid) return WrenchReason::kWrenchNotValid;
  if (!in.S_h_E.allFinite() || !std::isfinite(in.time_s)) return WrenchReason::kNonFiniteWrench;
  if (!fresh(in.time_s, in.wrench_stamp_s, p_.max_wrench_age_s)) return WrenchReason::kWrenchStale;
  return WrenchReason::kNone;
}

void WrenchTests::set_phase(WrenchPhase phase) noexcept {
  phase_ = phase;
  event_armed_ = true;
}

void WrenchTests::reset() noexcept {
  state_ = WrenchState::kRun;
  stop_reason_ = WrenchReason::kNone;
  event_armed_ = true;
}

void WrenchTests::step(const Input& in, Output& out) noexcept {
  const WrenchState before = state_;
  out.event = WrenchEvent::kNone;
  out.axis = -1;
  out.overload_ratio = 0.0;
  WrenchReason reason = WrenchReason::kNone;

  const WrenchReason bad = validate_input(in);
  const bool hand_ok = in.hand_valid && fresh(in.time_s, in.hand_stamp_s, p_.max_hand_age_s);
  const bool hand_away = hand_ok && !in.hand_near;
  if (bad != WrenchReason::kNone) {
    // Bad, stale or non-finite wrench: latched stop, whatever the state.
    state_ = WrenchState::kSafetyStop;
    stop_reason_ = bad;
    reason = bad;
  } else {
    for (int i = 0; i < 6; ++i) out.overload_ratio = std::max(out.overload_ratio, std::abs(in.S_h_E[i]) / p_.tau_s[i]);
    const int over = first_above(in.S_h_E, p_.tau_s);
    if (over >= 0) {
      state_ = WrenchState::kSafetyStop;  // eq. (24): latched
      stop_reason_ = WrenchReason::kOverload;
      reason = WrenchReason::kOverload;
      out.axis = over;
    } else if (state_ == WrenchState::kSafetyStop) {
      const bool released = first_above(in.S_h_E, p_.release_ratio * p_.tau_s) < 0;
      if (released && hand_away) {
        state_ = WrenchState::kRun;
        stop_reason_ = WrenchReason::kNone;
        reason = WrenchReason::kUnblockedHandAway;
      } else {
        reason = stop_reason_;
      }
    } else if (state_ == WrenchState::kHandStop) {
      if (hand_away) {
        state_ = WrenchState::kRun;
        stop_reason_ = WrenchReason::kNone;
        reason = WrenchReason::kHandAway;
      } else {
        reason = stop_reason_ = hand_ok ? WrenchReason::kHandNear : WrenchReason::kHandNotValid;
      }
    } else if (!hand_away) {  // kRun, hand near or unknown
      state_ = WrenchState::kHandStop;
      reason = stop_reason_ = hand_ok ? WrenchReason::kHandNear : WrenchReason::kHandNotValid;
    }
    // Step tests, in kRun only (a stopped robot completes no step), once per phase entry.
    if (state_ == WrenchState::kRun && event_armed_) {
      int axis = -1;
      if (phase_ == WrenchPhase::kConnect && (axis = first_above(in.S_h_E, p_.tau_1)) >= 0) {
        out.event = WrenchEvent::kPReached;
        reason = WrenchReason::kPReached;
      } else if (phase_ == WrenchPhase::kClose && (axis = first_above(in.S_h_E, p_.tau_2b)) >= 0) {
        out.event = WrenchEvent::kClosureComplete;
        reason = WrenchReason::kClosureComplete;
      }
      if (out.event != WrenchEvent::kNone) {
        event_armed_ = false;
        out.axis = axis;
      }
    }
  }
  out.state = state_;
  out.stop = state_ != WrenchState::kRun;
  out.transition = state_ != before;
  out.reason = reason != WrenchReason::kNone ? reason : stop_reason_;
}

}  // namespace cellmate::safety
