// cellmate/safety/debounce.hpp — a condition that must hold for a time and a number of samples before it counts
// (the guards' shared rule: an impact peak or one noisy sample is not an overload or a slip).
//
// Not a certified safety function (ISO 13849): a design, simulation and validation aid.
#pragma once

namespace cellmate::safety {

struct Debouncer {
  double since_s = -1.0;  ///< when the condition began to hold without a break (< 0: it does not hold)
  int samples = 0;        ///< samples it has held for

  /// One sample at time t: true when `on` has held for at least hold_s (t − since ≥ hold_s) and min_samples
  /// samples; then the debouncer restarts (the next trip needs the full hold again).
  bool update(bool on, double t, double hold_s, int min_samples) noexcept {
    if (!on) {
      reset();
      return false;
    }
    if (since_s < 0) since_s = t;
    ++samples;
    if (t - since_s >= hold_s && samples >= min_samples) {
      reset();
      return true;
    }
    return false;
  }
  void reset() noexcept { since_s = -1.0, samples = 0; }
  bool holding() const noexcept { return since_s >= 0; }
};

}  // namespace cellmate::safety
