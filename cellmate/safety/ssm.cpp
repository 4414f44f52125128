// cellmate/safety/ssm.cpp — see ssm.hpp.
#include "cellmate/safety/ssm.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace cellmate::safety {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Where the padding spheres sit: never the closest (their squared distance stays finite, ~3e200).
constexpr double kFar = 1e100;
/// Temperature of a point when no temperatures are given: a body point (the cautious reading).
constexpr double kBodyTemperatureC = 37.0;

bool finite_nonneg(double v) { return std::isfinite(v) && v >= 0.0; }

}  // namespace

// ---- protective distance ------------------------------------------------------------------------------------------

Status validate(const SsmParams& p) {
  const auto bad = [](const std::string& what) { return make_error(ErrorCode::kInvalidArgument, "ssm: " + what); };
  for (const double v : {p.reaction_time_s, p.stopping_time_s, p.braking_distance_m, p.intrusion_distance_m,
                         p.sensor_uncertainty_m, p.robot_uncertainty_m, p.far_distance_m})
    if (!finite_nonneg(v)) return bad("T_R, T_S, B, C, Z_S, Z_R and the far distance must be finite and >= 0");
  if (!(p.human_speed_m_per_s > 0) || !std::isfinite(p.human_speed_m_per_s) || !(p.human_speed_far_m_per_s > 0) ||
      !std::isfinite(p.human_speed_far_m_per_s))
    return bad("human speeds must be finite and > 0");
  if (p.human_speed_rule != HumanSpeedRule::kIso13855 && p.human_speed_rule != HumanSpeedRule::kConstant)
    return bad("unknown human speed rule");
  if (!(p.nu > 1.0) || !std::isfinite(p.nu)) return bad("nu must be finite and > 1 (seed 001 L2269)");
  if (p.blend != SpeedBlend::kCubic && p.blend != SpeedBlend::kQuintic) return bad("unknown blend");
  if (!(p.min_speed_factor >= 0.0 && p.min_speed_factor < 1.0)) return bad("min_speed_factor must be in [0, 1)");
  return {};
}

namespace {

ProtectiveDistance terms(const SsmParams& p, double alpha, double v_h, double v_r) noexcept {
  ProtectiveDistance s;
  s.human_speed_m_per_s = v_h;
  s.human_m = alpha * v_h * (p.reaction_time_s + p.stopping_time_s);
  s.reaction_m = alpha * v_r * p.reaction_time_s;
  s.braking_m = p.braking_distance_m;
  s.margins_m = p.intrusion_distance_m + p.sensor_uncertainty_m + p.robot_uncertainty_m;
  s.total_m = s.human_m + s.reaction_m + s.braking_m + s.margins_m;
  return s;
}

}  // namespace

ProtectiveDistance protective_distance_iso(const SsmParams& p, double robot_speed_m_per_s) noexcept {
  const double v_r = std::abs(robot_speed_m_per_s);
  ProtectiveDistance s = terms(p, 1.0, p.human_speed_m_per_s, v_r);
  if (p.human_speed_rule == HumanSpeedRule::kIso13855 && s.total_m > p.far_distance_m) {
    // ISO 13855:2010 §6.2: where S > 500 mm, S may be computed with K = 1600 mm/s, and is then at least 500 mm.
    s = terms(p, 1.0, p.human_speed_far_m_per_s, v_r);
    s.total_m = std::max(s.total_m, p.far_distance_m);
  }
  return s;
}

ProtectiveDistance protective_distance_adaptive(const SsmParams& p, double alpha, double human_speed_m_per_s,
                                                double robot_speed_m_per_s) noexcept {
  const double a = std::isnan(alpha) ? 1.0 : std::clamp(alpha, 0.0, 1.0);
  return terms(p, a, std::abs(human_speed_m_per_s), std::abs(robot_speed_m_per_s));
}

// ---- k(d) ---------------------------------------------------------------------------------------------------------

double speed_factor(double d, double S, double S_warn, SpeedBlend blend) noexcept {
  if (std::isnan(d) || std::isnan(S) || std::isnan(S_warn) || !std::isfinite(S)) return 0.0;
  if (d <= S) return 0.0;
  if (!(S_warn > S) || d >= S_warn) return 1.0;
  const double x = (d - S) / (S_warn - S);
  return blend == SpeedBlend::kQuintic ? x * x * x * (10.0 + x * (-15.0 + 6.0 * x)) : x * x * (3.0 - 2.0 * x);
}

double speed_factor_slope(double d, double S, double S_warn, SpeedBlend blend) noexcept {
  if (!std::isfinite(d) || !std::isfinite(S) || !std::isfinite(S_warn) || !(S_warn > S) || d <= S || d >= S_warn)
    return 0.0;
  const double w = S_warn - S, x = (d - S) / w;
  return blend == SpeedBlend::kQuintic ? 30.0 * x * x * (1.0 - x) * (1.0 - x) / w : 6.0 * x * (1.0 - x) / w;
}

const char* to_string(MultiRobotPolicy p) noexcept {
  switch (p) {
    case MultiRobotPolicy::kPerRobot:
      return "per robot";
    case MultiRobotPolicy::kSharedMinimum:
      return "shared: smallest k";
    case MultiRobotPolicy::kSharedClosest:
      return "shared: k of the closest robot";
  }
  return "?";
}

int apply_policy(MultiRobotPolicy policy, std::span<const double> k_in, std::span<const double> distance_m,
                 std::span<double> k_out) noexcept {
  const std::size_t n = std::min({k_in.size(), distance_m.size(), k_out.size()});
  if (n == 0) return -1;
  if (policy == MultiRobotPolicy::kPerRobot) {
    for (std::size_t r = 0; r < n; ++r) k_out[r] = k_in[r];
    return -1;
  }
  std::size_t from = 0;
  bool any_stop = false;
  for (std::size_t r = 0; r < n; ++r) {
    any_stop = any_stop || !(k_in[r] > 0.0);
    if (policy == MultiRobotPolicy::kSharedMinimum ? k_in[r] < k_in[from]
                                                   : (distance_m[r] < distance_m[from] || std::isnan(distance_m[from])))
      from = r;
  }
  // Closest: a robot that must stop (inside its own S, or bad input) stops the team (P08 L2051 holds for each).
  double k = k_in[from];
  if (policy == MultiRobotPolicy::kSharedClosest && any_stop) {
    k = 0.0;
    for (std::size_t r = 0; r < n; ++r)
      if (!(k_in[r] > 0.0)) {
        from = r;
        break;
      }
  }
  if (!(k >= 0.0)) k = 0.0;
  for (std::size_t r = 0; r < n; ++r) k_out[r] = k;
  return int(from);
}

// ---- spheres ------------------------------------------------------------------------------------------------------

Result<std::vector<RobotSphere>> build_robot_spheres(const robot::RobotModel& model, const SphereModelParams& p) {
  const auto bad = [](const std::string& what) {
    return make_error(ErrorCode::kInvalidArgument, "ssm spheres: " + what);
  };
  if (!(p.spacing_m > 0) || !std::isfinite(p.spacing_m)) return bad("spacing_m must be finite and > 0");
  if (!(p.frame_radius_m > 0) || !std::isfinite(p.frame_radius_m)) return bad("frame_radius_m must be finite and > 0");
  const int n = model.dof();
  if (n < 1) return bad("the robot has no joints");
  // Two configurations: the reference (q = 0 within the limits), where the chain is laid out, and another one, to
  // tell spheres that coincide whatever q (frames on one axis) from spheres that coincide at the reference only.
  JointVector q_ref(n), q_alt(n);
  for (int j = 0; j < n; ++j) {
    const auto& l = model.joint(j).limits;
    q_ref[j] = std::clamp(0.0, l.lower, l.upper);
    q_alt[j] = std::clamp(0.37 + 0.11 * j, l.lower, l.upper);
  }
  robot::KinematicsData kd, ka;
  robot::forward_kinematics(model, q_ref, kd);
  robot::forward_kinematics(model, q_alt, ka);

  std::vector<RobotSphere> s;
  for (int k = 1; k <= n; ++k) s.push_back({k, Vec3::Zero(), p.frame_radius_m});
  if (p.tool_frame) s.push_back({n, model.tool().translation(), p.frame_radius_m});

  const auto along = [&](int link, const Vec3& a, const Vec3& b, double r, bool ends, bool cover) {
    const double len = (b - a).norm();
    const int m = std::max(1, int(std::ceil(len / p.spacing_m - 1e-9)));
    const double h = len / m;
    const double radius = cover ? std::sqrt(r * r + 0.25 * h * h) : r;
    for (int i = ends ? 0 : 1; i <= (ends ? m : m - 1); ++i) s.push_back({link, a + (b - a) * (double(i) / m), radius});
  };
  if (p.dummies == DummyFrames::kCapsules) {
    for (int k = 1; k <= n; ++k)
      for (const robot::CollisionShape& c : model.link(k).collision) {
        if (c.kind == robot::CollisionShape::Kind::kSphere)
          s.push_back({k, c.p0, c.radius});
        else
          along(k, c.p0, c.p1, c.radius, true, true);
      }
  } else if (p.dummies == DummyFrames::kChain) {
    // Segment o_k → o_{k+1}: rigid with link k + 1 when o_k lies on joint k's axis (DH: the axis runs through the
    // frame that carries it), with link k when o_{k+1} does (URDF: the child frame sits on its joint's axis); else
    // link k + 1 at the reference layout (an approximation, stated). Prismatic joints: none (the segment's length
    // changes with q; the frame spheres at both ends remain). The base (link 0) carries none.
    for (int k = 0; k < n; ++k) {
      if (model.joint(k).type != robot::JointType::kRevolute) continue;
      const Vec3 a = kd.world_T_link[std::size_t(k)].translation(),
                 b = kd.world_T_link[std::size_t(k + 1)].translation();
      const Vec3 z = kd.axis[std::size_t(k)], o = kd.axis_point[std::size_t(k)];
      const auto on_axis = [&](const Vec3& x) { return (x - o).cross(z).norm() < 1e-9; };
      const int link = on_axis(a) ? k + 1 : on_axis(b) ? k : k + 1;
      if (link == 0) continue;
      const Iso3 inv = kd.world_T_link[std::size_t(link)].inverse();
      along(link, inv * a, inv * b, p.frame_radius_m, false, false);
    }
    if (p.tool_frame) along(n, Vec3::Zero(), model.tool().translation(), p.frame_radius_m, false, false);
  }

  if (s.size() > std::size_t(16 * kMaxRobotSpheres))
    return bad(std::to_string(s.size()) + " spheres before merging, far more than " + std::to_string(kMaxRobotSpheres) +
               " (raise spacing_m)");
  // Merge: a sphere inside another one on the same link (|c_a − c_b| + r_a ≤ r_b) never changes d (its distance is
  // never smaller); spheres on different links are merged only where they coincide at both configurations.
  const auto world = [](const robot::KinematicsData& k, const RobotSphere& x) {
    return Vec3(k.world_T_link[std::size_t(x.link)] * x.centre);
  };
  std::vector<bool> gone(s.size(), false);
  for (std::size_t a = 0; a < s.size(); ++a)
    for (std::size_t b = 0; b < s.size() && !gone[a]; ++b) {
      if (a == b || gone[b]) continue;
      const double gap = (world(kd, s[a]) - world(kd, s[b])).norm();
      const bool inside = s[a].link == s[b].link ? gap + s[a].radius_m <= s[b].radius_m + 1e-12
                                                 : gap < 1e-9 && (world(ka, s[a]) - world(ka, s[b])).norm() < 1e-9 &&
                                                       s[a].radius_m <= s[b].radius_m;
      // Of two equal spheres keep the first.
      if (inside && !(s[a].radius_m == s[b].radius_m && gap < 1e-12 && a < b)) gone[a] = true;
    }
  std::vector<RobotSphere> out;
  for (std::size_t a = 0; a < s.size(); ++a)
    if (!gone[a]) out.push_back(s[a]);
  if (int(out.size()) > kMaxRobotSpheres)
    return bad(std::to_string(out.size()) + " spheres, more than " + std::to_string(kMaxRobotSpheres) +
               " (raise spacing_m)");
  return out;
}

WorldSpheres::WorldSpheres(std::vector<RobotSphere> spheres) : spheres_(std::move(spheres)) {
  n_ = int(spheres_.size());
  const std::size_t padded = (spheres_.size() + 3) / 4 * 4;
  x_.assign(padded, kFar);
  y_.assign(padded, kFar);
  z_.assign(padded, kFar);
  r_.assign(padded, 0.0);
  for (std::size_t j = 0; j < spheres_.size(); ++j) r_[j] = spheres_[j].radius_m;
}

void WorldSpheres::update(const robot::KinematicsData& kd) noexcept {
  for (std::size_t j = 0; j < std::size_t(n_); ++j) {
    const Vec3 c = kd.world_T_link[std::size_t(spheres_[j].link)] * spheres_[j].centre;
    x_[j] = c.x(), y_[j] = c.y(), z_[j] = c.z();
  }
}

void WorldSpheres::set_world(std::span<const Vec3> centres) noexcept {
  const std::size_t m = std::min(centres.size(), std::size_t(n_));
  for (std::size_t j = 0; j < m; ++j) x_[j] = centres[j].x(), y_[j] = centres[j].y(), z_[j] = centres[j].z();
}

// ---- closest pair -------------------------------------------------------------------------------------------------

namespace {

void finish_pair(std::span<const Vec3> points, const WorldSpheres& s, int j, int i, double d, bool all_finite,
                 ClosestPair& out) noexcept {
  out.found = true;
  out.all_finite = all_finite;
  out.distance_m = d;
  out.sphere = j;
  out.point = i;
  if (i < 0 || j < 0) return;
  out.human_point = points[std::size_t(i)];
  out.sphere_centre = s.centre(j);
  const Vec3 w = out.human_point - out.sphere_centre;
  const double n = w.norm();
  // P_R: on the sphere, on the line from its centre to P_H (P03 L830); P_H at the centre: the centre.
  out.robot_point = n > 0.0 ? Vec3(out.sphere_centre + (s.r()[j] / n) * w) : out.sphere_centre;
}

}  // namespace

void closest_pair(std::span<const Vec3> points, const WorldSpheres& s, ClosestPair& out) noexcept {
  out = ClosestPair{};
  if (points.empty() || s.size() == 0) return;
  const int m = s.padded_size();
  const double* __restrict X = s.x();
  const double* __restrict Y = s.y();
  const double* __restrict Z = s.z();
  alignas(64) double best[kMaxRobotSpheres + 4];
  for (int j = 0; j < m; ++j) best[j] = kInf;
  bool bad = false;
  // Per point, the squared distance to every sphere centre and a running minimum per sphere: the inner loop runs
  // over contiguous sphere arrays (vectorised); a NaN point never lowers a minimum (the comparison is false).
  for (const Vec3& p : points) {
    const double px = p.x(), py = p.y(), pz = p.z();
    bad |= !((px - px) + (py - py) + (pz - pz) == 0.0);
    for (int j = 0; j < m; ++j) {
      const double dx = X[j] - px, dy = Y[j] - py, dz = Z[j] - pz;
      const double d2 = dx * dx + dy * dy + dz * dz;
      best[j] = d2 < best[j] ? d2 : best[j];
    }
  }
  int jb = -1;
  double db = kInf;
  for (int j = 0; j < s.size(); ++j) {
    const double d = std::sqrt(best[j]) - s.r()[j];
    if (d < db) db = d, jb = j;
  }
  if (jb < 0) {  // no finite point at all
    finish_pair(points, s, -1, -1, kNaN, false, out);
    return;
  }
  int ib = -1;
  const double target = best[jb];
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double dx = X[jb] - points[i].x(), dy = Y[jb] - points[i].y(), dz = Z[jb] - points[i].z();
    if (dx * dx + dy * dy + dz * dz == target) {
      ib = int(i);
      break;
    }
  }
  if (ib < 0) {  // not bit-identical (a build that contracts a * b + c differently in the two loops): the argmin
    double b2 = kInf;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double d2 = (points[i] - s.centre(jb)).squaredNorm();
      if (d2 < b2) b2 = d2, ib = int(i);
    }
  }
  finish_pair(points, s, jb, ib, db, !bad, out);
}

void closest_pair_reference(std::span<const Vec3> points, const WorldSpheres& s, ClosestPair& out) noexcept {
  out = ClosestPair{};
  if (points.empty() || s.size() == 0) return;
  bool all_finite = true;
  for (const Vec3& p : points) all_finite = all_finite && p.allFinite();
  int jb = -1, ib = -1;
  double db = kInf;
  for (int j = 0; j < s.size(); ++j)
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double dx = s.x()[j] - points[i].x(), dy = s.y()[j] - points[i].y(), dz = s.z()[j] - points[i].z();
      const double d = std::sqrt(dx * dx + dy * dy + dz * dz) - s.r()[j];
      if (d < db) db = d, jb = j, ib = int(i);
    }
  finish_pair(points, s, jb, ib, jb < 0 ? kNaN : db, all_finite, out);
}

Vec3 robot_point_velocity(const robot::RobotModel& model, const robot::KinematicsData& kd, int link,
                          const Vec3& point_world, const JointVector& dq) noexcept {
  const Jacobian J = robot::point_jacobian_world(model, kd, link, point_world);
  return J.topRows<3>() * dq;
}

PairSpeeds pair_speeds(const Vec3& human_position, const Vec3& human_velocity, const Vec3& robot_point,
                       const Vec3& robot_velocity) noexcept {
  PairSpeeds s;
  const Vec3 w = human_position - robot_point;
  const double n = w.norm();
  s.dot_m2_per_s2 = robot_velocity.dot(human_velocity);
  if (n > 1e-9) {
    s.direction = w / n;
    s.human_m_per_s = std::abs(human_velocity.dot(-s.direction));  // eq. (13): towards p_R
    s.robot_m_per_s = std::abs(robot_velocity.dot(s.direction));   // eq. (14): towards p̂_H
    s.ddot_m_per_s = s.direction.dot(human_velocity - robot_velocity);
  } else {
    s.human_m_per_s = human_velocity.norm();
    s.robot_m_per_s = robot_velocity.norm();
    s.ddot_m_per_s = -(s.human_m_per_s + s.robot_m_per_s);
  }
  return s;
}

// ---- the monitor --------------------------------------------------------------------------------------------------

const char* to_string(SsmStatus s) noexcept {
  switch (s) {
    case SsmStatus::kClear:
      return "clear";
    case SsmStatus::kSlowed:
      return "slowed";
    case SsmStatus::kStopped:
      return "stopped";
  }
  return "?";
}

const char* to_string(SsmReason r) noexcept {
  switch (r) {
    case SsmReason::kNone:
      return "none";
    case SsmReason::kNoHuman:
      return "no human points";
    case SsmReason::kProtectiveDistance:
      return "within the warning distance (slowed) or the protective distance (stopped)";
    case SsmReason::kSharedFactor:
      return "runs at another robot's speed factor (shared policy)";
    case SsmReason::kNonFinitePoints:
      return "non-finite human point";
    case SsmReason::kNonFiniteTemperature:
      return "non-finite temperature of the closest human point";
    case SsmReason::kStalePoints:
      return "stale human points";
    case SsmReason::kRobotInputInvalid:
      return "robot joints invalid or of the wrong size";
    case SsmReason::kNonFiniteRobot:
      return "non-finite robot joints, velocities or rated speed";
    case SsmReason::kNonFiniteEstimate:
      return "non-finite human estimate";
    case SsmReason::kBadInput:
      return "bad input (non-finite time or stamp, temperatures not one per point)";
  }
  return "?";
}

namespace {

int severity(SsmReason r) noexcept {
  switch (r) {
    case SsmReason::kNone:
      return 0;
    case SsmReason::kNoHuman:
      return 1;
    case SsmReason::kSharedFactor:
    case SsmReason::kProtectiveDistance:
      return 2;
    default:
      return 3;
  }
}

}  // namespace

Status SsmMonitor::validate(const SsmMonitorParams& p) {
  if (Status s = safety::validate(p.ssm); !s) return s;
  if (Status s = FuzzyRisk::validate(p.fuzzy); !s) return s;
  if (p.policy != MultiRobotPolicy::kPerRobot && p.policy != MultiRobotPolicy::kSharedMinimum &&
      p.policy != MultiRobotPolicy::kSharedClosest)
    return make_error(ErrorCode::kInvalidArgument, "ssm: unknown multi-robot policy");
  if (!(p.max_points_age_s > 0)) return make_error(ErrorCode::kInvalidArgument, "ssm: max_points_age_s must be > 0");
  return {};
}

Result<SsmMonitor> SsmMonitor::create(const SsmMonitorParams& p, std::vector<SsmRobot> robots) {
  if (Status s = validate(p); !s) return s.error();
  if (robots.empty() || int(robots.size()) > kSsmMaxRobots)
    return make_error(ErrorCode::kInvalidArgument, "ssm: between 1 and " + std::to_string(kSsmMaxRobots) +
                                                       " robots, got " + std::to_string(robots.size()));
  std::vector<Robot> rs;
  rs.reserve(robots.size());
  for (SsmRobot& r : robots) {
    const std::string name = r.model.name();
    if (r.spheres.empty() || int(r.spheres.size()) > kMaxRobotSpheres)
      return make_error(ErrorCode::kInvalidArgument,
                        "ssm: robot '" + name + "' needs 1 … " + std::to_string(kMaxRobotSpheres) + " spheres");
    for (const RobotSphere& s : r.spheres)
      if (s.link < 1 || s.link > r.model.dof() || !s.centre.allFinite() || !(s.radius_m >= 0) ||
          !std::isfinite(s.radius_m))
        return make_error(ErrorCode::kInvalidArgument, "ssm: robot '" + name + "' has a bad sphere");
    rs.push_back(Robot{std::move(r.model), WorldSpheres(std::move(r.spheres)), {}});
  }
  Result<FuzzyRisk> fuzzy = FuzzyRisk::create(p.fuzzy);
  if (!fuzzy) return fuzzy.error();
  return SsmMonitor(p, std::move(rs), std::move(*fuzzy));
}

SsmStatus SsmMonitor::step(const Input& in, Output& out) noexcept {
  const int nr = num_robots();
  const bool temps_read = p_.adaptive && p_.fuzzy.rule_base == FuzzyRuleBase::kP08;
  SsmReason cloud = SsmReason::kNone;
  if (!std::isfinite(in.time_s) || !std::isfinite(in.points_stamp_s) ||
      (!in.temperatures_C.empty() && in.temperatures_C.size() != in.points.size()))
    cloud = SsmReason::kBadInput;
  else if (in.time_s - in.points_stamp_s > p_.max_points_age_s)
    cloud = SsmReason::kStalePoints;

  std::array<double, kSsmMaxRobots> k_own{}, k_out{}, dist{};
  for (int r = 0; r < nr; ++r) {
    RobotOutput& ro = out.robots[std::size_t(r)];
    ro = RobotOutput{};
    const RobotInput& ri = in.robots[std::size_t(r)];
    Robot& rb = robots_[std::size_t(r)];
    const int dof = rb.model.dof();
    k_own[std::size_t(r)] = 0.0;
    dist[std::size_t(r)] = kNaN;
    ro.own_speed_factor = 0.0;
    SsmReason reason = cloud;
    if (reason == SsmReason::kNone) {
      if (!ri.valid || ri.q.size() != dof || ri.dq.size() != dof)
        reason = SsmReason::kRobotInputInvalid;
      else if (!ri.q.allFinite() || !ri.dq.allFinite() ||
               (ri.rated_speed_m_per_s && !finite_nonneg(*ri.rated_speed_m_per_s)))
        reason = SsmReason::kNonFiniteRobot;
      else if (ri.human.valid && (!ri.human.position_m.allFinite() || !ri.human.velocity_m_per_s.allFinite()))
        reason = SsmReason::kNonFiniteEstimate;
    }
    if (reason != SsmReason::kNone) {
      ro.reason = reason;
      continue;
    }
    if (in.points.empty()) {  // nobody there
      ro.reason = SsmReason::kNoHuman;
      ro.own_speed_factor = k_own[std::size_t(r)] = 1.0;
      dist[std::size_t(r)] = kInf;
      continue;
    }
    robot::forward_kinematics(rb.model, ri.q, rb.kd);
    rb.world.update(rb.kd);
    closest_pair(in.points, rb.world, ro.pair);
    if (!ro.pair.all_finite || ro.pair.point < 0) {
      ro.reason = SsmReason::kNonFinitePoints;
      continue;
    }
    ro.temperature_C = in.temperatures_C.empty() ? kBodyTemperatureC : in.temperatures_C[std::size_t(ro.pair.point)];
    if (temps_read && !std::isfinite(ro.temperature_C)) {
      ro.reason = SsmReason::kNonFiniteTemperature;
      continue;
    }
    const int link = rb.world.sphere(ro.pair.sphere).link;
    ro.robot_velocity = robot_point_velocity(rb.model, rb.kd, link, ro.pair.robot_point, ri.dq);  // eq. (12)
    const Vec3 p_h = ri.human.valid ? ri.human.position_m : ro.pair.human_point;
    const Vec3 v_h = ri.human.valid ? ri.human.velocity_m_per_s : Vec3::Zero();
    ro.speeds = pair_speeds(p_h, v_h, ro.pair.robot_point, ro.robot_velocity);  // eqs. (13)–(14)
    const double rated = ri.rated_speed_m_per_s ? *ri.rated_speed_m_per_s : ro.robot_velocity.norm();
    ro.protective_iso_m = protective_distance_iso(p_.ssm, rated).total_m;  // eq. (1)
    if (!p_.adaptive) {
      ro.alpha = 1.0;
      ro.protective = protective_distance_iso(p_.ssm, rated);
    } else if (!ri.human.valid) {
      // No tracker estimate: the standard's human speed and α = 1.
      ro.alpha = 1.0;
      ro.protective = protective_distance_adaptive(p_.ssm, 1.0, p_.ssm.human_speed_m_per_s, ro.speeds.robot_m_per_s);
    } else {
      FuzzyRisk::Output fo;
      fuzzy_.step({ro.speeds.ddot_m_per_s, ro.speeds.dot_m2_per_s2, ro.temperature_C}, fo);
      ro.alpha = fo.alpha;
      ro.protective =
          protective_distance_adaptive(p_.ssm, ro.alpha, ro.speeds.human_m_per_s, ro.speeds.robot_m_per_s);  // eq. (2)
    }
    const double S = ro.protective.total_m;
    ro.warning_distance_m = p_.ssm.nu * S;
    double k = speed_factor(ro.pair.distance_m, S, ro.warning_distance_m, p_.ssm.blend);
    if (k < p_.ssm.min_speed_factor) k = 0.0;  // no creeping
    ro.own_speed_factor = k_own[std::size_t(r)] = k;
    dist[std::size_t(r)] = ro.pair.distance_m;
    ro.reason = k < 1.0 ? SsmReason::kProtectiveDistance : SsmReason::kNone;
  }

  out.shared_from = apply_policy(p_.policy, std::span<const double>(k_own.data(), std::size_t(nr)),
                                 std::span<const double>(dist.data(), std::size_t(nr)),
                                 std::span<double>(k_out.data(), std::size_t(nr)));
  out.min_speed_factor = 1.0;
  out.reason = SsmReason::kNone;
  for (int r = 0; r < nr; ++r) {
    RobotOutput& ro = out.robots[std::size_t(r)];
    ro.speed_factor = k_out[std::size_t(r)];
    if (ro.speed_factor < ro.own_speed_factor && severity(ro.reason) < 2) ro.reason = SsmReason::kSharedFactor;
    out.min_speed_factor = std::min(out.min_speed_factor, ro.speed_factor);
    if (severity(ro.reason) > severity(out.reason)) out.reason = ro.reason;
  }
  for (int r = nr; r < kSsmMaxRobots; ++r) out.robots[std::size_t(r)] = RobotOutput{};
  out.status = out.min_speed_factor <= 0.0  ? SsmStatus::kStopped
               : out.min_speed_factor < 1.0 ? SsmStatus::kSlowed
                                            : SsmStatus::kClear;
  return out.status;
}

// ---- time scaling -------------------------------------------------------------------------------------------------

Result<QuinticPath> QuinticPath::create(std::vector<Waypoint> w) {
  const auto bad = [](const std::string& what) {
    return make_error(ErrorCode::kInvalidArgument, "quintic path: " + what);
  };
  if (w.size() < 2) return bad("at least two waypoints");
  const int n = int(w.front().q.size());
  if (n < 1) return bad("empty joint vector");
  for (Waypoint& p : w) {
    if (p.q.size() != n) return bad("waypoints of different sizes");
    if (p.dq.size() == 0) p.dq = JointVector::Zero(n);
    if (p.ddq.size() == 0) p.ddq = JointVector::Zero(n);
    if (p.dq.size() != n || p.ddq.size() != n) return bad("velocities and accelerations of the wrong size");
    if (!std::isfinite(p.t_s) || !p.q.allFinite() || !p.dq.allFinite() || !p.ddq.allFinite())
      return bad("non-finite waypoint");
  }
  for (std::size_t i = 1; i < w.size(); ++i)
    if (!(w[i].t_s > w[i - 1].t_s)) return bad("times must increase strictly");
  QuinticPath path;
  path.dof_ = n;
  for (const Waypoint& p : w) path.t_.push_back(p.t_s);
  for (std::size_t i = 0; i + 1 < w.size(); ++i) {
    const double T = w[i + 1].t_s - w[i].t_s, T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
    Coeffs c(6, n);
    for (int j = 0; j < n; ++j) {
      const double q0 = w[i].q[j], v0 = w[i].dq[j], a0 = w[i].ddq[j];
      const double q1 = w[i + 1].q[j], v1 = w[i + 1].dq[j], a1 = w[i + 1].ddq[j];
      c(0, j) = q0;
      c(1, j) = v0;
      c(2, j) = 0.5 * a0;
      c(3, j) = (20.0 * (q1 - q0) - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T2) / (2.0 * T3);
      c(4, j) = (30.0 * (q0 - q1) + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T2) / (2.0 * T4);
      c(5, j) = (12.0 * (q1 - q0) - 6.0 * (v1 + v0) * T - (a0 - a1) * T2) / (2.0 * T5);
    }
    path.c_.push_back(c);
  }
  return path;
}

void QuinticPath::eval(double t, JointVector& q, JointVector& dq, JointVector& ddq) const noexcept {
  q.resize(dof_);
  dq.resize(dof_);
  ddq.resize(dof_);
  if (!(t >= t_.front()) || t > t_.back()) {
    const bool before = !(t >= t_.front());
    const Coeffs& c = before ? c_.front() : c_.back();
    const double u = before ? 0.0 : t_.back() - t_[t_.size() - 2];
    for (int j = 0; j < dof_; ++j)
      q[j] = c(0, j) + u * (c(1, j) + u * (c(2, j) + u * (c(3, j) + u * (c(4, j) + u * c(5, j)))));
    dq.setZero();
    ddq.setZero();
    return;
  }
  const std::size_t seg =
      std::min(std::size_t(std::upper_bound(t_.begin(), t_.end(), t) - t_.begin()), t_.size() - 1) - 1;
  const Coeffs& c = c_[seg];
  const double u = t - t_[seg];
  for (int j = 0; j < dof_; ++j) {
    q[j] = c(0, j) + u * (c(1, j) + u * (c(2, j) + u * (c(3, j) + u * (c(4, j) + u * c(5, j)))));
    dq[j] = c(1, j) + u * (2.0 * c(2, j) + u * (3.0 * c(3, j) + u * (4.0 * c(4, j) + u * 5.0 * c(5, j))));
    ddq[j] = 2.0 * c(2, j) + u * (6.0 * c(3, j) + u * (12.0 * c(4, j) + u * 20.0 * c(5, j)));
  }
}

Status validate(const TimeScalingParams& p) {
  if (!(p.control_period_s > 0) || !std::isfinite(p.control_period_s))
    return make_error(ErrorCode::kInvalidArgument, "time scaling: control_period_s must be finite and > 0");
  if (!(p.max_k_rise_per_s > 0) || !(p.max_k_fall_per_s > 0))
    return make_error(ErrorCode::kInvalidArgument, "time scaling: k rates must be > 0 (+inf: no limit)");
  return {};
}

PathTimeScaler::PathTimeScaler(QuinticPath path, const TimeScalingParams& params)
    : path_(std::move(path)), p_(params), params_ok_(bool(safety::validate(params))), tau_(path_.start_s()) {}

void PathTimeScaler::reset(double tau_s, double k0) noexcept {
  tau_ = std::isfinite(tau_s) ? std::clamp(tau_s, path_.start_s(), path_.end_s()) : path_.start_s();
  k_ = std::isfinite(k0) ? std::clamp(k0, 0.0, 1.0) : 0.0;
}

void PathTimeScaler::step(double k_demand, Output& out) noexcept {
  out.reason = TimeScalingReason::kNone;
  double want = k_demand;
  if (!std::isfinite(want)) {
    want = 0.0;
    out.reason = TimeScalingReason::kNonFiniteFactor;
  }
  want = std::clamp(want, 0.0, 1.0);
  const double Tc = params_ok_ ? p_.control_period_s : 1.0;
  double k = 0.0;
  if (params_ok_) {
    k = std::clamp(want, k_ - p_.max_k_fall_per_s * Tc, k_ + p_.max_k_rise_per_s * Tc);
    k = std::clamp(k, 0.0, 1.0);
  }
  const double k_rate = (k - k_) / Tc;
  JointVector dq4, dd5;
  path_.eval(tau_, out.q, dq4, dd5);
  const bool finished = tau_ >= path_.end_s();
  if (finished) {
    out.dq.setZero(path_.dof());
    out.ddq.setZero(path_.dof());
    if (out.reason == TimeScalingReason::kNone) out.reason = TimeScalingReason::kFinished;
  } else {
    out.dq = dq4 * k;                        // eq. (20)
    out.ddq = dd5 * (k * k) + dq4 * k_rate;  // its time derivative
  }
  out.tau_s = tau_;
  out.k = k;
  tau_ = std::min(tau_ + k * Tc, path_.end_s());  // eq. (18)
  k_ = k;
}

}  // namespace cellmate::safety
