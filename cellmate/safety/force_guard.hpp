// cellmate/safety/force_guard.hpp — abort on a contact force far above any expected one, debounced.
//
// NOT a certified safety function (ISO 13849 / IEC 62061): a design, simulation and validation aid beside the
// robot's own collision detection.
//
// Shape (like control/cartesian_impedance.hpp): `create(params)` validates once; `step(const Input&, Output&)`
// once per control period, noexcept, no allocation. The guard trips (`abort`) when the force magnitude has been
// above threshold_N for debounce_s and at least min_samples samples without a break (an impact peak of a few ms
// is not an overload: the contact motion's own stop answers it); then it restarts. Disarmed (a phase without
// intended contact) or with an invalid reading it forgets the count (the caller handles a stale sensor: pause).
// A non-finite force or time while armed and valid trips at once (reason kNonFiniteInput): the safe answer.
#pragma once

#include <cstdint>

#include "cellmate/core/result.hpp"
#include "cellmate/safety/debounce.hpp"

namespace cellmate::safety {

struct ForceGuardParams {
  double threshold_N = 40.0;  ///< |F| above this counts (seed 000 cell: far above its 3 N and 10 N contacts)
  double debounce_s = 0.01;   ///< … sustained this long
  int min_samples = 1;        ///< … and for at least this many samples
};

enum class ForceGuardStatus : std::uint8_t { kOk, kAbove, kAbort };
enum class ForceGuardReason : std::uint8_t { kNone, kDisarmed, kInputNotValid, kOverload, kNonFiniteInput };
const char* to_string(ForceGuardStatus s) noexcept;
const char* to_string(ForceGuardReason r) noexcept;

class ForceGuard {
 public:
  struct Input {
    double time_s = 0.0;
    bool armed = true;     ///< the guard applies now (e.g. a contact phase, not paused)
    bool valid = true;     ///< the force reading is fresh and usable
    double force_N = 0.0;  ///< the force magnitude (bias removed), N
  };
  struct Output {
    bool abort = false;         ///< trip now
    bool above = false;         ///< |F| > threshold in this sample
    double time_above_s = 0.0;  ///< how long it has been above without a break (0 when not)
    int samples_above = 0;
    ForceGuardStatus status = ForceGuardStatus::kOk;
    ForceGuardReason reason = ForceGuardReason::kNone;
  };

  static Status validate(const ForceGuardParams& params);
  static Result<ForceGuard> create(const ForceGuardParams& params);

  ForceGuardStatus step(const Input& in, Output& out) noexcept;
  void reset() noexcept { deb_.reset(); }
  const ForceGuardParams& params() const noexcept { return p_; }

 private:
  explicit ForceGuard(const ForceGuardParams& p) : p_(p) {}
  ForceGuardParams p_;
  Debouncer deb_;
};

}  // namespace cellmate::safety
