// cellmate/safety/wrench_tests.hpp — seed 004 §7.1 (L345–355) and §7.2's resume rule (L375): the tests on the
// support-frame wrench ^S h_E (τ_1, τ_2b, τ_s) and the safety stop they latch, as a small state machine.
//
// NOT a certified safety function (ISO 13849 / IEC 62061): a design, simulation and validation aid beside the
// robot's own safety controller.
//
// Contract: construct with validate_params()-checked WrenchTestParams; `step(const Input&, Output&) noexcept` once
// per control cycle (20 ms, L385); no allocation, no exception. Every transition carries a reason.
//
// States:
//   kRun         motion allowed. Step tests (only in kRun, after the stop tests):
//                  phase kConnect (trajectory T_1): |^S f_E,z| > τ_1,z = 40 N → event kPReached   eq. (20), L351, L410
//                  phase kClose (T_2b): any |^S h_E,i| > τ_2b,i, τ_2b = [70 40 70 15 15 15] → kClosureComplete
//                                                                                               eq. (23), L349, L414
//   kSafetyStop  latched: entered from any state when any |^S h_E,i| > τ_s,i, τ_s = [70 70 70 25 25 25]
//                (eq. (24), L355, L420), or when the wrench is non-finite, flagged invalid or stale (older than
//                max_wrench_age_s). Left for kRun only when the wrench is fresh, finite and every |^S h_E,i| <
//                release_ratio · τ_s,i (the operator has unblocked the joint, L355, L469) AND the hand monitor says the
//                hand is away (fresh, and no hand or d_h ≥ d_m: L375). The cell must not move while stopped.
//   kHandStop    not latched (L375: "the stop is only active while d_h < d_m"): entered from kRun when the hand is
//                near, or when the hand report is invalid or stale (older than max_hand_age_s: a camera that stops
//                delivering must not leave the robot running); left for kRun as soon as the hand is away.
// Priority within a step: bad/stale wrench, then τ_s, then the hand, then the step tests — a wrench above both τ_s
// and τ_2b (f_x > 70 N) stops, it does not complete the closure.
//
// Choices the seed leaves open, stated:
//  - "greater than the corresponding one" (L349, L355) is read on magnitudes |h_i|: a blockage that pushes the
//    other way must stop the robot as well. τ_1 = [+∞ +∞ τ_1,z +∞ +∞ +∞] (eq. (20)) is stored as the full vector.
//  - Release threshold: the seed resumes when every component is below τ_s (L375). Here below release_ratio · τ_s
//    with release_ratio = 0.8 (56 N, 20 N·m): a hysteresis, so that a wrench hovering at τ_s (a hammer tapping the
//    jammed cage, L469) does not toggle stop/run every cycle; 1.0 is the literal seed.
//  - The step events fire once per entry into a phase (a sustained 40 N does not re-fire kPReached every cycle);
//    set_phase() re-arms them.
//  - Freshness: max_wrench_age_s = 0.05 (2.5 cycles of 20 ms; the FRI estimate comes every 5 ms, L385);
//    max_hand_age_s = 0.1 (three frames of the 33 ms frame grabber, L424).
#pragma once

#include <cstdint>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"

namespace cellmate::safety {

inline constexpr double kWrenchTestInf = 1e300;  ///< the +∞ of eq. (20)

struct WrenchTestParams {
  Vec6 tau_1 = (Vec6() << kWrenchTestInf, kWrenchTestInf, 40, kWrenchTestInf, kWrenchTestInf, kWrenchTestInf)
                   .finished();                                 ///< eq. (20), τ_1,z = 40 N (L410)
  Vec6 tau_2b = (Vec6() << 70, 40, 70, 15, 15, 15).finished();  ///< eq. (23), L414
  Vec6 tau_s = (Vec6() << 70, 70, 70, 25, 25, 25).finished();   ///< eq. (24), L420
  double release_ratio = 0.8;                                   ///< resume below release_ratio · τ_s (0, 1]
  double max_wrench_age_s = 0.05;
  double max_hand_age_s = 0.1;
};

enum class WrenchPhase : std::uint8_t { kOther, kConnect, kClose };
enum class WrenchState : std::uint8_t { kRun, kSafetyStop, kHandStop };
enum class WrenchEvent : std::uint8_t { kNone, kPReached, kClosureComplete };
enum class WrenchReason : std::uint8_t {
  kNone,
  kOverload,           ///< some |h_i| > τ_s,i (eq. (24))
  kWrenchNotValid,     ///< the wrench flagged invalid
  kWrenchStale,        ///< older than max_wrench_age_s
  kNonFiniteWrench,    ///< NaN/Inf
  kHandNear,           ///< d_h < d_m
  kHandNotValid,       ///< the hand report invalid or stale
  kUnblockedHandAway,  ///< safety stop released
  kHandAway,           ///< hand stop released
  kPReached,           ///< eq. (20)
  kClosureComplete,    ///< eq. (23)
  kInvalidParams,
};
const char* to_string(WrenchState s) noexcept;
const char* to_string(WrenchEvent e) noexcept;
const char* to_string(WrenchReason r) noexcept;

class WrenchTests {
 public:
  struct Input {
    double time_s = 0.0;
    bool wrench_valid = true;
    double wrench_stamp_s = 0.0;  ///< when ^S h_E was measured
    Vec6 S_h_E = Vec6::Zero();    ///< [f; m] on E, S axes, moment about S (eqs. (15)–(16))
    bool hand_valid = true;       ///< the hand monitor's report is usable
    double hand_stamp_s = 0.0;    ///< its frame time
    bool hand_near = false;       ///< d_h defined and d_h < d_m (perception::HandDetection::Output::stop)
  };
  struct Output {
    WrenchState state = WrenchState::kRun;
    bool stop = false;                          ///< motion must stop (state != kRun)
    WrenchEvent event = WrenchEvent::kNone;     ///< a step completed in this cycle
    bool transition = false;                    ///< the state changed in this cycle
    WrenchReason reason = WrenchReason::kNone;  ///< why (of the transition or event this cycle, else of the state)
    int axis = -1;                              ///< the component that tripped (0 … 5), −1 none
    double overload_ratio = 0.0;                ///< max_i |h_i| / τ_s,i
  };

  explicit WrenchTests(const WrenchTestParams& params = {});
  static Status validate_params(const WrenchTestParams& params);
  /// kNone when the wrench input is usable, else why not (not-valid, stale, non-finite).
  WrenchReason validate_input(const Input& in) const noexcept;
  void step(const Input& in, Output& out) noexcept;
  /// The trajectory now being followed (T_1 → kConnect, T_2b → kClose, else kOther); re-arms the step event.
  void set_phase(WrenchPhase phase) noexcept;
  WrenchPhase phase() const noexcept { return phase_; }
  WrenchState state() const noexcept { return state_; }
  WrenchReason stop_reason() const noexcept { return stop_reason_; }
  void reset() noexcept;
  const WrenchTestParams& params() const noexcept { return p_; }

 private:
  WrenchTestParams p_;
  bool params_ok_ = false;
  WrenchPhase phase_ = WrenchPhase::kOther;
  WrenchState state_ = WrenchState::kRun;
  WrenchReason stop_reason_ = WrenchReason::kNone;
  bool event_armed_ = true;
};

}  // namespace cellmate::safety
