// cellmate/safety/force_guard.cpp — see force_guard.hpp.
#include "cellmate/safety/force_guard.hpp"

#include <cmath>

namespace cellmate::safety {

const char* to_string(ForceGuardStatus s) noexcept {
  switch (s) {
    case ForceGuardStatus::kOk:
      return "ok";
    case ForceGuardStatus::kAbove:
      return "above threshold";
    case ForceGuardStatus::kAbort:
      return "abort";
  }
  return "?";
}

const char* to_string(ForceGuardReason r) noexcept {
  switch (r) {
    case ForceGuardReason::kNone:
      return "none";
    case ForceGuardReason::kDisarmed:
      return "disarmed";
    case ForceGuardReason::kInputNotValid:
      return "force reading not valid";
    case ForceGuardReason::kOverload:
      return "force above the threshold";
    case ForceGuardReason::kNonFiniteInput:
      return "non-finite force or time";
  }
  return "?";
}

Status ForceGuard::validate(const ForceGuardParams& p) {
  if (!(p.threshold_N > 0) || !std::isfinite(p.threshold_N))
    return make_error(ErrorCode::kInvalidArgument, "force guard: threshold_N must be finite and > 0");
  if (!(p.debounce_s >= 0) || !std::isfinite(p.debounce_s))
    return make_error(ErrorCode::kInvalidArgument, "force guard: debounce_s must be finite and >= 0");
  if (p.min_samples < 1) return make_error(ErrorCode::kInvalidArgument, "force guard: min_samples must be >= 1");
  return {};
}

Result<ForceGuard> ForceGuard::create(const ForceGuardParams& p) {
  if (Status s = validate(p); !s) return s.error();
  return ForceGuard(p);
}

ForceGuardStatus ForceGuard::step(const Input& in, Output& out) noexcept {
  out = Output{};
  if (!in.armed || !in.valid) {
    deb_.reset();
    out.reason = in.armed ? ForceGuardReason::kInputNotValid : ForceGuardReason::kDisarmed;
    return out.status = ForceGuardStatus::kOk;
  }
  if (!std::isfinite(in.force_N) || !std::isfinite(in.time_s)) {
    deb_.reset();
    out.abort = true;
    out.reason = ForceGuardReason::kNonFiniteInput;
    return out.status = ForceGuardStatus::kAbort;
  }
  out.above = in.force_N > p_.threshold_N;
  out.abort = deb_.update(out.above, in.time_s, p_.debounce_s, p_.min_samples);
  if (out.abort) {
    out.reason = ForceGuardReason::kOverload;
    return out.status = ForceGuardStatus::kAbort;
  }
  if (out.above) {
    out.time_above_s = in.time_s - deb_.since_s;
    out.samples_above = deb_.samples;
    out.reason = ForceGuardReason::kOverload;
    return out.status = ForceGuardStatus::kAbove;
  }
  return out.status = ForceGuardStatus::kOk;
}

}  // namespace cellmate::safety
