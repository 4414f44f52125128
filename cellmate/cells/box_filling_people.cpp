// cellmate/cells/box_filling_people.cpp — box_filling's perceived people (people_source perceived, issue 21 §4): the
// people component (cells/people_safety.hpp) for the separation and for "a hand at the box". See box_filling.hpp.
#include <algorithm>
#include <cmath>

#include "cellmate/cells/box_filling.hpp"

namespace cellmate::cells {

void BoxFillingCell::people_perceive(const hal::CellInputs& in) {
  FrameTruth ft;
  const bool have_truth = truth_ && truth_(truth_buf_) && truth_buf_.valid;
  ft.known = have_truth;
  if (have_truth)
    ft.thermal_box_points = std::span<const Vec3>(truth_buf_.body.data(), std::size_t(truth_buf_.body_count));
  const long before = people_->frames();
  people_->perceive(in, ft);
  if (people_->frames() == before) return;
  // A hand at the box: as the oracle's wrist test (read_inputs), on every point of the people of this frame (and
  // the coasting tracks'): within the margin of the box's footprint, up to 40 cm above the rim. The cloud has no
  // body parts; a torso leaning that close counts as a hand (hence people_hand_approach_margin_m).
  bool in_box = false, near = false;
  const BoxFillingState::Perception& per = s_.perception;
  if (per.box_seen) {
    const Iso3 grid_T_world = per.world_T_grid.inverse();
    const double m_in = p_.hand_margin_m, m_near = std::max(p_.hand_margin_m, p_.people_hand_approach_margin_m);
    for (const Vec3& w : people_->cloud()) {
      const Vec3 l = grid_T_world * w;
      near = near || near_box_footprint(p_, l, m_near);
      in_box = in_box || near_box_footprint(p_, l, m_in);
      if (in_box) break;  // in the box is near it too
    }
  }
  people_hand_in_box_ = in_box;
  people_hand_near_box_ = near;
  if (have_truth && std::isfinite(truth_buf_.distance_m)) {
    people_min_true_m_ = std::min(people_min_true_m_, truth_buf_.distance_m);
    if (s_.fsm.ref.twist.head<3>().norm() > 1e-3) {
      people_min_true_moving_m_ = std::min(people_min_true_moving_m_, truth_buf_.distance_m);
      // Seed 001's criterion on the truth: the arm driven (k > 0, not yielding) while d_true < S as the cell used it.
      if (s_.safety.speed_scale > 0.0 && active() != Phase::kYield && s_.safety.protective_m > 0.0 &&
          truth_buf_.distance_m < s_.safety.protective_m)
        ++people_violation_frames_;
    }
  }
}

void BoxFillingCell::people_separation(const hal::CellInputs& in, hal::CellOutputs& out) noexcept {
  people_->step(in, pso_);
  const PeopleSafety::RobotResult& rr = pso_.robots[0];
  const bool ok = rr.reason == PeopleSafetyReason::kNone && cin_.valid;
  // Yielding moves the arm out of the box, away from the co-worker's hand: as the capsule monitor's `retreating`,
  // it is not slowed by the distance (stopping it there leaves it in the hand's way), but it is stopped when where
  // the people are is not known.
  double k = ok && std::isfinite(rr.k) ? std::clamp(rr.k, 0.0, 1.0) : 0.0;
  const bool found = ok && rr.ssm.pair.found && std::isfinite(rr.ssm.pair.distance_m);
  const double d = found ? rr.ssm.pair.distance_m : 1e9;
  // Hysteresis: stopped, the arm stays stopped until d ≥ S + people_resume_margin_m.
  if (s_.safety.ssm_stopped && found && d < rr.ssm.protective.total_m + p_.people_resume_margin_m) k = 0.0;
  if (ok && active() == Phase::kYield) k = 1.0;
  const bool stop = k <= 0.0;
  s_.safety.separation_m = d;
  s_.safety.protective_m = found ? rr.ssm.protective.total_m : 0.0;
  if (found) s_.metrics.min_separation = std::min(s_.metrics.min_separation, d);
  if (stop && !s_.safety.ssm_stopped) {
    ++s_.metrics.ssm_stops;
    if (ok)
      out.emit(hal::EventKind::kSafety,
               "separation %.2f m < protective distance %.2f m (perceived; person point at %.2f %.2f %.2f, %d people) "
               "in '%s': stop",
               d, s_.safety.protective_m, rr.ssm.pair.human_point.x(), rr.ssm.pair.human_point.y(),
               rr.ssm.pair.human_point.z(), pso_.people, to_string(active()));
    else
      out.emit(hal::EventKind::kSafety, "people: %s in '%s': stop",
               cin_.valid ? cells::to_string(rr.reason) : "joint reading invalid", to_string(active()));
  } else if (!stop && s_.safety.ssm_stopped) {
    if (found)
      out.emit(hal::EventKind::kSafety, "separation %.2f m: resuming '%s'", d, to_string(active()));
    else
      out.emit(hal::EventKind::kSafety, "people: nobody near; resuming '%s'", to_string(active()));
  }
  s_.safety.ssm_stopped = stop;
  s_.safety.speed_scale = k;
  if (k > 0.0 && k < 1.0) reduced_s_ += cin_.dt;
  if (stop) s_.metrics.ssm_stopped_time += cin_.dt;
  if (!ok) people_unsafe_s_ += cin_.dt;
}

bool BoxFillingCell::ssm_sample(int robot, safety::SsmSample& out) const noexcept {
  if (!people_ || robot != 0) return false;
  out = pso_.robots[0].sample;
  return true;
}

}  // namespace cellmate::cells
