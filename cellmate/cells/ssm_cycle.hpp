// cellmate/cells/ssm_cycle.hpp — seed 001's speed and separation monitoring in a closed loop (issue 21 §5): one
// robot repeats a pre-programmed joint path through the path-preserving time scaler (safety/ssm.hpp PathTimeScaler,
// P08 eqs. (15)–(20), L2261–2288) while its speed factor k comes from the people it perceives (PeopleSafety,
// cells/people_safety.hpp: depth + thermal cameras → P08's pipeline → tracker → SsmMonitor, adaptive S(t) of eq. (2)
// or the constant S of eq. (1) by the `adaptive` parameter).
//
// NOT a certified safety function (ISO 13849 / IEC 62061): a design, simulation and validation aid.
//
// ---- Contract ---------------------------------------------------------------------------------------------------
// step(): PeopleSafety::step → k → PathTimeScaler::step(k) → q_d (position mode), or in torque mode the computed
// torque τ = ID(q, q̇, q̈_d + kp (q_d − q) + kd (q̇_d − q̇)) clamped to the effort limits (gains through the mass
// matrix: the demo cell's joint-space kd = 40 N·m·s/rad made the Panda's light wrist joints without a hand oscillate
// at the 1 kHz Nyquist rate — kd·T/I > 2 for joint 7 — which the joint readings showed as ~1.5 rad/s; the
// simulator's position servo, kp 100 N·m/rad, lags the Panda's path by several cm and kept it moving for ~0.5 s after
// k = 0 — far beyond the T_S = 0.08 s the protective distance budgets, so the campaign runs in torque mode). noexcept,
// no allocation (tested: tests/cells/test_ssm_cycle.cpp), never a non-finite command: a bad joint reading holds the
// last command and demands k = 0. perceive(): PeopleSafety::perceive on the new frame, and the per-frame detection
// score. The path: the start posture q0 → q0 + a → q0 − a → q0 (a: swing_rad on the first three revolute joints, scaled
// 1, 0.5, −0.5), one quintic segment of segment_time_s each (zero velocity at the waypoints); a cycle ends when τ
// reaches the path's end, and the next begins at once with the k the scaler had (q0 at rest: continuous).
//
// Evaluation (metrics) — against GROUND TRUTH, never used for control: the factory (app/cell_factory.cpp) hands the
// cell a TruthSource from the simulator (the true avatar–robot capsule distance, the avatar's skeleton). Metrics:
//   cycles, cycle_time (mean, s), time_stopped (k applied = 0), time_reduced (0 < k < 1), time_moving, resumes
//     (k back above 0 after a stop; the start's stop while the background is learned apart);
//   min_d_minus_S: min over the steps where the robot moves of d_true − S (S as the cell used it); moving: the
//     largest joint speed over the last 50 ms of measured q above standstill_joint_speed while the robot is driven
//     (k > 0, or k = 0 for less than T_S: its stop); ssm_violation_steps / ssm_violations: steps / episodes with
//     d_true < S while moving; time_pushed_while_stopped: above the standstill speed with k = 0 for longer than T_S
//     (pushed by the co-worker or what they carry: PFL's domain, not SSM's);
//   detection_precision, detection_recall: per frame, a perceived person is right when its centroid is within
//     0.5 m (floor plane) of the true pelvis; recall over the frames in which the true pelvis projects into the
//     fused depth camera's image in its range; thermal_rejected_clusters: clusters the thermal check refused
//     (cold mannequin, warm notepad); far_people_frames: frames with a person > 1 m from the true pelvis;
//     props_taken_as_person: frames with a person whose centroid lies within 0.25 m (floor plane) of a prop's true
//     position (SsmTruth::props: the scenario's free items — the mannequin, the warm case) and 0.5 m from the pelvis,
//     validated by the checks (Person::checked); props_unchecked_as_person: the same for a prop taken as a person
//     without evidence — mostly outside the thermal camera's view (PeopleParams::unseen_is_person, the safe side);
//   closest_error_mean / closest_error_max: |d_perceived − d_true| over the steps with the person within 2 m
//     (d_perceived: eq. (8), surface points to the covering spheres; d_true: avatar capsules to link capsules — the
//     two bodies are modelled differently, so this is the error of the distance as the cell sees it);
//   perception_delay / perception_delay_corr: the delay τ that best aligns ḋ_perceived(t) with ḋ_true(t − τ) (peak of
//     their normalised cross-correlation over τ ∈ [0, 0.5] s, 5 ms samples refined by a parabola; ḋ by central
//     differences over ±25 ms; only samples within 2.5 m): the time from a person's move to its effect on the distance
//     the cell acts on, free of the distance's bias (which `latency_mean` below includes); k(d) follows d in the same
//     step.
//   latency_mean / latency_max: per approach, the time from the true k (the same k(d) curve on d_true, S, νS)
//     leaving 1 to the perceived k leaving 1 (negative: the perceived one first — the covering spheres are larger
//     than the link capsules).
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cellmate/cells/people_safety.hpp"
#include "cellmate/hal/cell_interface.hpp"
#include "cellmate/robot/robot_model.hpp"
#include "cellmate/safety/ssm.hpp"

namespace cellmate::cells {

struct SsmCycleParams {
  bool adaptive = true;                            ///< eq. (2) with the fuzzy α; false: the constant S of eq. (1)
  PeopleSource source = PeopleSource::kPerceived;  ///< oracle: the TrackedHuman skeleton (tests)
  double swing_rad = 0.6;                          ///< path amplitude on the first revolute joints
  double segment_time_s = 1.5;                     ///< per path segment at k = 1
  double standstill_joint_speed = 0.05;            ///< rad/s: below this on every joint the robot stands still
  double rated_speed_m_per_s = 1.0;                ///< v_R of eq. (1) for the constant S (the robot's maximum, L2043)
  int stride = 1;                                  ///< the pipeline's pixel stride
  int min_cluster_points = 60;                     ///< the clustering's minimum size (points at the stride)
  int background_frames = 10;
  double max_frame_age_s = 0.15;
  bool simulated_detector = true;
  double sensor_uncertainty_m = 0.1067;  ///< Z_S of eq. (1) — seed 001 L1011 (P03 Table 3)
  double person_min_C = 30.0;            ///< the thermal check's lower bound — seed 001 L2134 (P08: 30–40 °C)
  double min_speed_factor = 0.0;         ///< a k below this is 0 (safety/ssm.hpp SsmParams; 0: off)
  double kp = 900.0;  ///< 1/s², torque mode: τ = ID(q, q̇, q̈_d + kp (q_d − q) + kd (q̇_d − q̇)) (ω_n = 30 rad/s)
  double kd = 60.0;                                         ///< 1/s (critically damped with kp)
  std::string depth_sensor, depth2_sensor, thermal_sensor;  ///< bound roles
};

using SsmTruth = PeopleTruth;  ///< cells/people_safety.hpp
using TruthSource = PeopleTruthSource;

/// The delay τ ∈ [0, max_lag] (s) that maximises the normalised cross-correlation of ḃ(t) with ȧ(t − τ), a = s[i][ia],
/// b = s[i][ib] sampled every `period` s (NaN: unknown), derivatives by central differences over ±25 ms, refined by a
/// parabola through the peak; with the peak's correlation. {NaN, NaN} when fewer than 200 sample pairs overlap.
/// (SsmCycleCell's perception_delay; tested on series with a known delay.)
std::pair<double, double> best_delay(const std::vector<std::array<float, 2>>& s, int ia, int ib, double period,
                                     double max_lag);

class SsmCycleCell final : public hal::Cell, public SsmSampleSource {
 public:
  /// `mode`: the robot's command mode (position: q_d = the scaled path; torque: the computed torque below).
  static Result<std::unique_ptr<SsmCycleCell>> create(const robot::RobotModel& model, hal::CommandMode mode,
                                                      const SsmCycleParams& p);
  /// Evaluation only (metrics; the simulated detector's true box): never read by the control.
  void set_truth_source(TruthSource t) { truth_ = std::move(t); }

  void start(const hal::CellInputs& in, hal::CellOutputs& out) override;
  void step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept override;
  void perceive(const hal::CellInputs& in, hal::CellOutputs& out) override;
  std::vector<Metric> metrics() const override;
  const char* failure() const noexcept override;
  bool ssm_sample(int robot, safety::SsmSample& out) const noexcept override;

  const PeopleSafety& people_safety() const noexcept { return *ps_; }
  const PeopleSafety::Output& last() const noexcept { return pso_; }

 private:
  explicit SsmCycleCell(const robot::RobotModel& m, hal::CommandMode mode) : model_(m), mode_(mode) {}
  SsmCycleParams p_;
  robot::RobotModel model_;
  hal::CommandMode mode_;
  std::optional<PeopleSafety> ps_;
  std::optional<safety::PathTimeScaler> scaler_;
  PeopleSafety::Output pso_;
  safety::PathTimeScaler::Output so_;
  TruthSource truth_;
  SsmTruth t_;
  JointVector q_cmd_;
  bool have_cmd_ = false;
  double cycle_start_ = 0.0, last_S_ = 0.0, last_warn_ = 0.0;
  bool started_ = false;
  // metrics
  long cycles_ = 0, resumes_ = 0;
  double last_k_ = 0.0;
  bool ran_ = false;  ///< k was above 0 and fell to 0 once (resumes count after that)
  double cycle_time_sum_ = 0.0;
  double stopped_s_ = 0.0, reduced_s_ = 0.0, moving_s_ = 0.0, unsafe_input_s_ = 0.0;
  double min_margin_ = std::numeric_limits<double>::infinity();
  long violation_steps_ = 0, violations_ = 0;
  bool in_violation_ = false;
  long frames_ = 0, present_frames_ = 0, detected_frames_ = 0, tp_ = 0, fp_ = 0, far_frames_ = 0;
  long thermal_rejected_ = 0, props_as_person_ = 0, props_unchecked_ = 0;
  double err_sum_ = 0.0, err_max_ = 0.0;
  static constexpr double kErrLo = -0.5, kErrHi = 1.0, kErrBin = 0.01;  ///< signed error histogram, m
  std::array<long, 150> err_hist_{};
  long err_n_ = 0;
  bool k_true_low_ = false, k_perc_low_ = false;
  double t_true_onset_ = -1.0, t_perc_onset_ = -1e9;
  double lat_sum_ = 0.0, lat_max_ = -1e9;
  long lat_n_ = 0;
  double min_true_d_ = std::numeric_limits<double>::infinity();
  // Every kLagPeriod_s: d_true, d_perceived (NaN where unknown); reserved in start() for kLagSamples (no allocation in
  // step()), for the delay estimate of metrics().
  static constexpr double kLagPeriod_s = 0.005;
  static constexpr std::size_t kLagSamples = 240000;  // 20 min
  std::vector<std::array<float, 2>> lag_;
  double lag_next_t_ = 0.0;
  double k0_since_ = -1.0, pushed_s_ = 0.0;
  static constexpr int kSpeedWindow = 50;  ///< steps (50 ms at 1 kHz) over which the robot's speed is measured
  std::array<JointVector, kSpeedWindow> q_hist_{};
  int hist_i_ = 0, n_hist_ = 0;
};

}  // namespace cellmate::cells
