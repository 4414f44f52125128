// cellmate/safety/separation_monitor.cpp — see separation_monitor.hpp.
#include "cellmate/safety/separation_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "cellmate/core/geometry.hpp"
#include "cellmate/robot/kinematics.hpp"

namespace cellmate::safety {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Capsule {
  Vec3 a, b;
  double r;
};

// The tracked keypoints as capsules (HumanBodyModel), in HumanPart order; returns how many (the last ones may be
// left out: torso, head).
int body_capsules(const HumanBodyModel& m, const hal::TrackedHuman& h, std::array<Capsule, kHumanParts>& c,
                  std::array<HumanPart, kHumanParts>& part) noexcept {
  int n = 0;
  for (int s = 0; s < 2; ++s) {
    const Vec3 fore = h.wrist[s] - h.elbow[s];
    const Vec3 hand = fore.norm() > 1e-6 ? Vec3(h.wrist[s] + m.hand_length_m * fore.normalized()) : h.wrist[s];
    part[std::size_t(n)] = s == 0 ? HumanPart::kLeftUpperArm : HumanPart::kRightUpperArm;
    c[std::size_t(n++)] = {h.shoulder[s], h.elbow[s], m.upper_arm_radius_m};
    part[std::size_t(n)] = s == 0 ? HumanPart::kLeftForearm : HumanPart::kRightForearm;
    c[std::size_t(n++)] = {h.elbow[s], hand, m.forearm_radius_m};
  }
  if (m.torso) {
    part[std::size_t(n)] = HumanPart::kTorso;
    c[std::size_t(n++)] = {h.pelvis, 0.5 * (h.shoulder[0] + h.shoulder[1]), m.torso_radius_m};
  }
  if (m.head) {
    part[std::size_t(n)] = HumanPart::kHead;
    c[std::size_t(n++)] = {h.head, h.head, m.head_radius_m};
  }
  return n;
}

// Severity of a pair for the "worst pair" of an output: a bad input, then a stop, then a slow-down.
int severity(const PairSeparation& p) noexcept {
  if (p.reason != SeparationReason::kNone && p.reason != SeparationReason::kProtectiveDistance &&
      p.reason != SeparationReason::kNoHumanTracked)
    return 3;
  if (p.stop) return 2;
  return p.speed_scale < 1.0 ? 1 : 0;
}

}  // namespace

const char* to_string(HumanPart p) noexcept {
  switch (p) {
    case HumanPart::kLeftUpperArm:
      return "left upper arm";
    case HumanPart::kLeftForearm:
      return "left forearm";
    case HumanPart::kRightUpperArm:
      return "right upper arm";
    case HumanPart::kRightForearm:
      return "right forearm";
    case HumanPart::kTorso:
      return "torso";
    case HumanPart::kHead:
      return "head";
    case HumanPart::kNone:
      return "none";
  }
  return "?";
}

const char* to_string(SeparationStatus s) noexcept {
  switch (s) {
    case SeparationStatus::kClear:
      return "clear";
    case SeparationStatus::kSlowed:
      return "slowed";
    case SeparationStatus::kStopped:
      return "stopped";
  }
  return "?";
}

const char* to_string(SeparationReason r) noexcept {
  switch (r) {
    case SeparationReason::kNone:
      return "none";
    case SeparationReason::kNoHumanTracked:
      return "no human tracked";
    case SeparationReason::kProtectiveDistance:
      return "within the protective distance";
    case SeparationReason::kNonFiniteHuman:
      return "non-finite human track";
    case SeparationReason::kStaleHuman:
      return "stale human track";
    case SeparationReason::kRobotInputInvalid:
      return "robot joints invalid or of the wrong size";
    case SeparationReason::kNonFiniteRobot:
      return "non-finite robot joints or speed";
    case SeparationReason::kBadInput:
      return "bad input (too many humans or a non-finite time)";
  }
  return "?";
}

bool finite(const hal::TrackedHuman& h) noexcept {
  bool ok = std::isfinite(h.stamp_s) && h.head.allFinite() && h.pelvis.allFinite();
  for (int s = 0; s < 2; ++s) ok = ok && h.shoulder[s].allFinite() && h.elbow[s].allFinite() && h.wrist[s].allFinite();
  return ok;
}

Status SeparationMonitor::validate(const SeparationParams& p) {
  const auto bad = [](const std::string& what) {
    return make_error(ErrorCode::kInvalidArgument, "separation: " + what);
  };
  if (p.max_humans < 1 || p.max_humans > kMaxHumans)
    return bad("max_humans must be in 1 … " + std::to_string(kMaxHumans));
  const HumanBodyModel& b = p.body;
  if (!(b.upper_arm_radius_m >= 0) || !(b.forearm_radius_m >= 0) || !(b.hand_length_m >= 0) ||
      !(b.torso_radius_m >= 0) || !(b.head_radius_m >= 0))
    return bad("body radii and hand length must be finite and >= 0");
  if (!(p.human_speed_floor_m_per_s >= 0) || !(p.human_speed_cap_m_per_s >= p.human_speed_floor_m_per_s) ||
      !std::isfinite(p.human_speed_cap_m_per_s))
    return bad("human speeds: 0 <= floor <= cap < inf");
  if (p.speed_window < 1 || p.speed_window > 15) return bad("speed_window must be in 1 … 15");
  for (const double v : {p.reaction_time_s, p.stopping_time_s, p.tracking_error_m, p.robot_error_m, p.resume_margin_m})
    if (!(v >= 0) || !std::isfinite(v)) return bad("times, errors and the resume margin must be finite and >= 0");
  if (!(p.slow_band_m > 0) || !std::isfinite(p.slow_band_m)) return bad("slow_band_m must be > 0");
  if (!(p.max_track_age_s > 0)) return bad("max_track_age_s must be > 0");
  return {};
}

Result<SeparationMonitor> SeparationMonitor::create(const SeparationParams& params,
                                                    std::vector<MonitoredRobot> robots) {
  if (Status s = validate(params); !s) return s.error();
  if (robots.empty() || int(robots.size()) > kMaxRobots)
    return make_error(ErrorCode::kInvalidArgument, "separation: between 1 and " + std::to_string(kMaxRobots) +
                                                       " robots, got " + std::to_string(robots.size()));
  std::vector<Robot> rs;
  rs.reserve(robots.size());
  for (MonitoredRobot& mr : robots) {
    Robot r{std::move(mr.model), {}};
    for (int k = 1; k < r.model.num_links(); ++k) {
      const auto& col = r.model.link(k).collision;
      for (std::size_t i = 0; i < col.size(); ++i) r.shapes.push_back({k, int(i), col[i].p0, col[i].p1, col[i].radius});
    }
    for (std::size_t i = 0; i < mr.tool_shapes.size(); ++i) {
      const robot::CollisionShape& c = mr.tool_shapes[i];
      r.shapes.push_back({-1, int(i), c.p0, c.kind == robot::CollisionShape::Kind::kSphere ? c.p0 : c.p1, c.radius});
    }
    for (const Shape& s : r.shapes)
      if (!s.p0.allFinite() || !s.p1.allFinite() || !(s.radius >= 0) || !std::isfinite(s.radius))
        return make_error(ErrorCode::kInvalidArgument, "separation: robot '" + r.model.name() + "' has a bad shape");
    if (r.shapes.empty())
      return make_error(ErrorCode::kInvalidArgument,
                        "separation: robot '" + r.model.name() + "' has no collision shapes to keep apart");
    rs.push_back(std::move(r));
  }
  return SeparationMonitor(params, std::move(rs));
}

namespace {

// The closest pair between one robot's shapes (at kd) and one human's capsules; robot first in every call (the
// same operands, the same rounding, wherever the distance is taken).
template <typename ShapeT>
void closest_pair(const std::vector<ShapeT>& shapes, const robot::KinematicsData& kd, const HumanBodyModel& body,
                  const hal::TrackedHuman& h, PairSeparation& out) noexcept {
  std::array<Capsule, kHumanParts> caps;
  std::array<HumanPart, kHumanParts> part;
  const int n = body_capsules(body, h, caps, part);
  double best = kInf;
  for (const ShapeT& s : shapes) {
    const Iso3& T = s.link >= 0 ? kd.world_T_link[std::size_t(s.link)] : kd.world_T_tool;
    const Vec3 a = T * s.p0, b = T * s.p1;
    for (int i = 0; i < n; ++i) {
      const Capsule& c = caps[std::size_t(i)];
      const double d = capsule_distance(a, b, s.radius, c.a, c.b, c.r);
      if (d < best) {
        best = d;
        out.robot_link = s.link;
        out.robot_shape = s.index;
        out.human_part = part[std::size_t(i)];
      }
    }
  }
  out.distance_m = best;
}

}  // namespace

PairSeparation SeparationMonitor::distance(int robot, const JointVector& q,
                                           const hal::TrackedHuman& human) const noexcept {
  PairSeparation out;
  if (robot < 0 || robot >= num_robots()) {
    out.reason = SeparationReason::kBadInput;
    out.distance_m = kNaN;
    return out;
  }
  if (!human.valid) {
    out.reason = SeparationReason::kNoHumanTracked;
    return out;
  }
  const Robot& r = robots_[std::size_t(robot)];
  if (q.size() != r.model.dof()) {
    out.reason = SeparationReason::kRobotInputInvalid;
    out.distance_m = kNaN;
    return out;
  }
  if (!q.allFinite() || !finite(human)) {
    out.reason = q.allFinite() ? SeparationReason::kNonFiniteHuman : SeparationReason::kNonFiniteRobot;
    out.distance_m = kNaN;
    return out;
  }
  robot::KinematicsData kd;
  robot::forward_kinematics(r.model, q, kd);
  out.present = true;
  closest_pair(r.shapes, kd, p_.body, human, out);
  return out;
}

void SeparationMonitor::update_speed(int h, const hal::TrackedHuman& human) noexcept {
  // A new tracker frame when the stamp changes; v_h = the fastest of head, wrists and elbows over speed_window
  // frames (10 frames at 30 Hz: 1 cm point noise gives ~0.05 m/s), capped.
  HumanTrack& tr = tracks_[std::size_t(h)];
  const int size = int(tr.ring.size());
  if (tr.count > 0 && human.stamp_s == tr.ring[std::size_t((tr.count - 1) % size)].t) return;
  TrackSample& ts = tr.ring[std::size_t(tr.count % size)];
  ts.t = human.stamp_s;
  ts.p = {human.head, human.wrist[0], human.wrist[1], human.elbow[0], human.elbow[1]};
  ++tr.count;
  const int w = std::clamp(p_.speed_window, 1, size - 1);
  if (tr.count > w) {
    const TrackSample& old = tr.ring[std::size_t((tr.count - 1 - w) % size)];
    double v = 0;
    if (ts.t > old.t)
      for (std::size_t i = 0; i < ts.p.size(); ++i) v = std::max(v, (ts.p[i] - old.p[i]).norm() / (ts.t - old.t));
    tr.speed = std::min(v, p_.human_speed_cap_m_per_s);
  }
}

void SeparationMonitor::clear_stops() noexcept {
  for (auto& row : latched_) row.fill(false);
}

void SeparationMonitor::reset() noexcept {
  clear_stops();
  tracks_.fill(HumanTrack{});
}

SeparationStatus SeparationMonitor::step(const Input& in, Output& out) noexcept {
  const int nr = num_robots();
  const int nh = int(in.humans.size());
  const bool input_ok = nh <= p_.max_humans && std::isfinite(in.time_s);
  out.min_distance_m = kInf;
  out.closest_robot = out.closest_human = -1;
  out.protective_distance_m = 0.0;
  out.speed_scale = 1.0;
  out.stop = false;
  out.status = SeparationStatus::kClear;
  out.reason = SeparationReason::kNone;

  // Per human: usable (tracked, finite, fresh) or why not; v_h from the usable frames.
  std::array<SeparationReason, kMaxHumans> human_reason{};
  std::array<bool, kMaxHumans> tracked{};
  bool any_tracked = false;
  for (int h = 0; h < p_.max_humans; ++h) {
    out.human_speed_m_per_s[std::size_t(h)] = 0.0;
    if (!input_ok || h >= nh || !in.humans[std::size_t(h)].valid) continue;
    const hal::TrackedHuman& hu = in.humans[std::size_t(h)];
    tracked[std::size_t(h)] = any_tracked = true;
    if (!finite(hu)) {
      human_reason[std::size_t(h)] = SeparationReason::kNonFiniteHuman;
    } else if (in.time_s - hu.stamp_s > p_.max_track_age_s) {
      human_reason[std::size_t(h)] = SeparationReason::kStaleHuman;
    } else {
      update_speed(h, hu);
      out.human_speed_m_per_s[std::size_t(h)] = std::max(tracks_[std::size_t(h)].speed, p_.human_speed_floor_m_per_s);
    }
  }

  int worst = -1;
  for (int r = 0; r < nr; ++r) {
    const RobotInput& ri = in.robots[std::size_t(r)];
    const Robot& rb = robots_[std::size_t(r)];
    RobotOutput& ro = out.robots[std::size_t(r)];
    ro = RobotOutput{};
    SeparationReason robot_reason = SeparationReason::kNone;
    if (!input_ok)
      robot_reason = SeparationReason::kBadInput;
    else if (!ri.valid || ri.q.size() != rb.model.dof())
      robot_reason = SeparationReason::kRobotInputInvalid;
    else if (!ri.q.allFinite() || !std::isfinite(ri.speed_m_per_s))
      robot_reason = SeparationReason::kNonFiniteRobot;
    robot::KinematicsData kd;
    const bool fk = robot_reason == SeparationReason::kNone && any_tracked;
    if (fk) robot::forward_kinematics(rb.model, ri.q, kd);
    int worst_h = -1;
    for (int h = 0; h < kMaxHumans; ++h) {
      PairSeparation& ps = out.pairs[std::size_t(r)][std::size_t(h)];
      ps = PairSeparation{};
      bool& latch = latched_[std::size_t(r)][std::size_t(h)];
      if (h >= p_.max_humans) continue;
      if (robot_reason != SeparationReason::kNone) {
        // No usable robot input: stopped (whoever is there), latched until a good reading shows the distance.
        ps.distance_m = kNaN, ps.stop = true, ps.speed_scale = 0.0, ps.reason = robot_reason;
        latch = true;
      } else if (!tracked[std::size_t(h)]) {
        latch = false;  // nobody there
        ps.reason = SeparationReason::kNoHumanTracked;
        continue;
      } else if (human_reason[std::size_t(h)] != SeparationReason::kNone) {
        // Where the human is is not known: stop, also a retreating robot (it cannot know it moves away).
        ps.distance_m = kNaN, ps.stop = true, ps.speed_scale = 0.0, ps.reason = human_reason[std::size_t(h)];
        latch = true;
      } else {
        ps.present = true;
        closest_pair(rb.shapes, kd, p_.body, in.humans[std::size_t(h)], ps);
        const double d = ps.distance_m, v_h = out.human_speed_m_per_s[std::size_t(h)], v_r = ri.speed_m_per_s;
        ps.protective_distance_m = v_h * (p_.reaction_time_s + p_.stopping_time_s) + v_r * p_.reaction_time_s +
                                   0.5 * v_r * p_.stopping_time_s + p_.tracking_error_m + p_.robot_error_m;
        const double sp = ps.protective_distance_m;
        const bool stop = latch ? d < sp + p_.resume_margin_m : d < sp;
        latch = stop && !ri.retreating;
        ps.stop = latch;
        ps.speed_scale = latch ? 0.0 : ri.retreating ? 1.0 : std::clamp((d - sp) / p_.slow_band_m, 0.0, 1.0);
        if (ps.stop || ps.speed_scale < 1.0) ps.reason = SeparationReason::kProtectiveDistance;
        if (d < ro.min_distance_m) ro.min_distance_m = d, ro.closest_human = h;
        if (d < out.min_distance_m) {
          out.min_distance_m = d, out.closest_robot = r, out.closest_human = h;
          out.protective_distance_m = sp;
        }
      }
      ro.speed_scale = std::min(ro.speed_scale, ps.speed_scale);
      ro.stop = ro.stop || ps.stop;
      if (worst_h < 0 || severity(ps) > severity(out.pairs[std::size_t(r)][std::size_t(worst_h)])) worst_h = h;
    }
    if (worst_h >= 0) ro.reason = out.pairs[std::size_t(r)][std::size_t(worst_h)].reason;
    if (ro.reason == SeparationReason::kNone && !any_tracked) ro.reason = SeparationReason::kNoHumanTracked;
    out.speed_scale = std::min(out.speed_scale, ro.speed_scale);
    out.stop = out.stop || ro.stop;
    if (worst_h >= 0) {
      const PairSeparation& cand = out.pairs[std::size_t(r)][std::size_t(worst_h)];
      if (worst < 0 ||
          severity(cand) > severity(out.pairs[std::size_t(worst / kMaxHumans)][std::size_t(worst % kMaxHumans)]))
        worst = r * kMaxHumans + worst_h;
    }
  }
  for (int r = nr; r < kMaxRobots; ++r) out.robots[std::size_t(r)] = RobotOutput{};
  if (worst >= 0) out.reason = out.pairs[std::size_t(worst / kMaxHumans)][std::size_t(worst % kMaxHumans)].reason;
  if (out.reason == SeparationReason::kNone && !any_tracked) out.reason = SeparationReason::kNoHumanTracked;
  out.status = out.stop                ? SeparationStatus::kStopped
               : out.speed_scale < 1.0 ? SeparationStatus::kSlowed
                                       : SeparationStatus::kClear;
  return out.status;
}

}  // namespace cellmate::safety
