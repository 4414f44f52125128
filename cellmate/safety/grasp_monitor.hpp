// cellmate/safety/grasp_monitor.hpp — is the held part still held? Slip detection from the gripper's opening and,
// where a wrist load is measured, from the weight it carries.
//
// NOT a certified safety function (ISO 13849 / IEC 62061): a design, simulation and validation aid.
//
// Shape (like control/cartesian_impedance.hpp): `create(params)` validates once; `step(const Input&, Output&)`
// once per control period while carrying, noexcept, no allocation. A sample violates the grasp when (each test on
// only when its parameter is set):
//   width < min_width_m                                   the fingers closed past the part: it fell out;
//   |width − reference_width| > max_width_change_m        the opening left the one measured at the grasp
//                                                         (narrower: slipped out; wider: turned between the pads);
//   load_N < min_load_N (load_valid)                      the wrist no longer carries the part's weight;
//   width non-finite                                      not known to be held (the safe answer: a slip).
// `slipped` when violations hold for debounce_s (0: at once) without a break; then the monitor restarts. Not
// armed (nothing held, or a phase where the opening is expected to change) it forgets the count.
#pragma once

#include <cstdint>
#include <limits>

#include "cellmate/core/result.hpp"
#include "cellmate/safety/debounce.hpp"

namespace cellmate::safety {

struct GraspMonitorParams {
  double min_width_m = 0.0;  ///< narrower than this: nothing between the fingers (0: off)
  double max_width_change_m = std::numeric_limits<double>::infinity();  ///< from the reference (inf: off)
  double min_load_N = 0.0;  ///< held weight below this: the part is gone (0: off)
  double debounce_s = 0.0;  ///< violations sustained this long
};

enum class SlipCause : std::uint8_t { kNone, kTooNarrow, kWidthChanged, kLoadLost, kNonFiniteWidth };
enum class GraspStatus : std::uint8_t { kNotArmed, kHeld, kSuspect, kSlipped };
const char* to_string(SlipCause c) noexcept;
const char* to_string(GraspStatus s) noexcept;

class GraspMonitor {
 public:
  struct Input {
    double time_s = 0.0;
    bool armed = false;    ///< a part is held and its grasp should not change now
    double width_m = 0.0;  ///< the measured finger opening
    double reference_width_m = std::numeric_limits<double>::quiet_NaN();  ///< at the grasp (NaN: no reference)
    bool load_valid = false;                                              ///< load_N is a fresh measurement
    double load_N = 0.0;  ///< the weight the wrist carries along gravity, N
  };
  struct Output {
    bool slipped = false;                ///< the grasp is lost: react now
    bool violation = false;              ///< this sample violates the grasp (debouncing)
    SlipCause cause = SlipCause::kNone;  ///< of this sample's violation (or of the slip)
    double width_change_m = 0.0;         ///< width − reference (0 without a reference)
    GraspStatus status = GraspStatus::kNotArmed;
  };

  static Status validate(const GraspMonitorParams& params);
  static Result<GraspMonitor> create(const GraspMonitorParams& params);

  GraspStatus step(const Input& in, Output& out) noexcept;
  void reset() noexcept { deb_.reset(); }
  const GraspMonitorParams& params() const noexcept { return p_; }

 private:
  explicit GraspMonitor(const GraspMonitorParams& p) : p_(p) {}
  GraspMonitorParams p_;
  Debouncer deb_;
};

}  // namespace cellmate::safety
