// cellmate/cells/occlusion_pick_fallback.cpp — see occlusion_pick_fallback.hpp (temporary).
#include "cellmate/cells/occlusion_pick_fallback.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cellmate/core/geometry.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/robot/kinematics.hpp"

namespace cellmate::cells::fallback {
namespace {

struct WorldCapsule {
  Vec3 a, b;
  double r;
  int link;
};

void capsules(const robot::RobotModel& m, const JointVector& q, std::vector<WorldCapsule>& out, int first_link) {
  robot::KinematicsData kd;
  robot::forward_kinematics(m, q, kd);
  out.clear();
  for (int k = first_link; k < m.num_links(); ++k)
    for (const robot::CollisionShape& s : m.link(k).collision)
      out.push_back({kd.world_T_link[std::size_t(k)] * s.p0, kd.world_T_link[std::size_t(k)] * s.p1, s.radius, k});
}

double point_box_distance(const Vec3& p, const Iso3& pose, const Vec3& half) {
  const Vec3 l = (pose.inverse() * p).cwiseAbs() - half;
  const Vec3 outside = l.cwiseMax(0.0);
  return outside.norm() + std::min(0.0, l.maxCoeff());
}

double capsule_box_distance(const WorldCapsule& c, const Iso3& pose, const Vec3& half) {
  const double len = (c.b - c.a).norm();
  const int n = std::max(2, int(std::ceil(len / (0.25 * c.r))) + 1);
  double d = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) d = std::min(d, point_box_distance(c.a + (c.b - c.a) * (double(i) / (n - 1)), pose, half));
  return d - c.r;
}

bool ignored(const PlannerParams* p, const std::string& name) {
  return p && std::find(p->ignore.begin(), p->ignore.end(), name) != p->ignore.end();
}

bool collides(const robot::RobotModel& model, const PlanningScene& scene, const JointVector& q, double margin,
              const PlannerParams* params, std::string* what) {
  thread_local std::vector<WorldCapsule> mine, other;
  capsules(model, q, mine, 1);
  for (const Obstacle& o : scene.obstacles) {
    if (ignored(params, o.name)) continue;
    for (const WorldCapsule& c : mine) {
      double d = 0;
      switch (o.kind) {
        case Obstacle::Kind::kBox:
          d = capsule_box_distance(c, o.pose, 0.5 * o.size);
          break;
        case Obstacle::Kind::kSphere:
          d = segment_distance(c.a, c.b, o.pose.translation(), o.pose.translation()).distance - c.r - o.size.x();
          break;
        case Obstacle::Kind::kCylinder:
        case Obstacle::Kind::kCapsule: {
          const Vec3 h = o.pose.linear().col(2) * (0.5 * o.size.z());
          d = capsule_distance(c.a, c.b, c.r, o.pose.translation() - h, o.pose.translation() + h, o.size.x());
          break;
        }
        case Obstacle::Kind::kConvex: {
          d = std::numeric_limits<double>::infinity();
          if (o.vertices.size() < 2) break;
          Vec3 centroid = Vec3::Zero();
          for (std::size_t v = 1; v < o.vertices.size(); ++v) centroid += o.vertices[v];
          centroid /= double(o.vertices.size() - 1);
          d = segment_distance(c.a, c.b, o.vertices[0], centroid).distance - c.r;
          for (std::size_t v = 1; v < o.vertices.size(); ++v)
            d = std::min(d, segment_distance(c.a, c.b, o.vertices[0], o.vertices[v]).distance - c.r);
          break;
        }
      }
      if (d < margin) {
        if (what) *what = o.name;
        return true;
      }
    }
  }
  for (const PlanningScene::OtherRobot& r : scene.robots) {
    if (!r.model) continue;
    capsules(*r.model, r.q, other, 0);
    for (const WorldCapsule& c : mine)
      for (const WorldCapsule& o : other)
        if (capsule_distance(c.a, c.b, c.r, o.a, o.b, o.r) < margin) {
          if (what) *what = r.model->name() + " link " + std::to_string(o.link);
          return true;
        }
  }
  return false;
}

bool segment_free(const robot::RobotModel& m, const PlanningScene& s, const JointVector& a, const JointVector& b,
                  const PlannerParams& p, std::string* what) {
  const double span = (b - a).cwiseAbs().maxCoeff();
  const int n = std::max(1, int(std::ceil(span / p.check_resolution_rad)));
  for (int i = 1; i <= n; ++i) {
    const JointVector q = a + (b - a) * (double(i) / n);
    if (collides(m, s, q, p.margin_m, &p, what)) return false;
  }
  return true;
}

}  // namespace

ik::IkResult solve_all(const robot::RobotModel& model, const Iso3& world_T_tool, const JointVector& q_seed,
                       AllSolutions& out) {
  out.solver = "numeric multi-start (fallback for the analytic solve_all)";
  out.solutions.clear();
  ik::NumericIkParams p;
  p.starts = 96;
  p.position_tolerance_m = 1e-9;
  p.rotation_tolerance_rad = 1e-9;
  std::vector<ik::IkSolution> sols;
  const ik::IkResult r = ik::solve_ik_multistart(model, world_T_tool, q_seed, p, sols);
  if (r == ik::IkResult::kInvalidInput) return r;
  for (const ik::IkSolution& s : sols)
    if (s.within_limits) out.solutions.push_back(s);
  return out.solutions.empty() ? ik::IkResult::kNoSolution : ik::IkResult::kOk;
}

void sight_lines(const Vec3& camera, const Vec3& centre, std::span<const Vec3> outline, double d_th,
                 std::vector<Segment>& out) {
  out.push_back({camera, centre});
  double extent = 0;
  for (const Vec3& v : outline) extent = std::max(extent, (v - centre).norm());
  if (extent <= d_th || outline.size() < 2) return;  // §8.2: a small object needs its centre line only
  for (std::size_t i = 0; i < outline.size(); ++i) {
    const Vec3& p = outline[i];
    const Vec3& q = outline[(i + 1) % outline.size()];
    const int n = std::max(1, int(std::ceil((q - p).norm() / (1.9 * d_th))));  // step < 2 d_th (§5)
    for (int k = 0; k < n; ++k) out.push_back({camera, p + (q - p) * (double(k) / n)});
  }
}

OcclusionResult occlusion_distance(const robot::RobotModel& model, const JointVector& q,
                                   std::span<const Segment> lines) {
  thread_local std::vector<WorldCapsule> caps;
  capsules(model, q, caps, 1);
  OcclusionResult r;
  r.min_distance = std::numeric_limits<double>::infinity();
  for (const WorldCapsule& c : caps)
    for (std::size_t l = 0; l < lines.size(); ++l) {
      const double d = segment_distance(c.a, c.b, lines[l].a, lines[l].b).distance;  // eqs. (18)-(22)
      if (d < r.min_distance) r = {d, c.link, int(l)};
    }
  return r;
}

std::vector<int> occlusion_free(const robot::RobotModel& model, std::span<const JointVector> postures,
                                std::span<const Segment> lines, double d_th) {
  std::vector<int> keep;
  for (std::size_t i = 0; i < postures.size(); ++i)
    if (occlusion_distance(model, postures[i], lines).min_distance > d_th) keep.push_back(int(i));
  return keep;
}

void PlanningScene::add_limb(const Vec3& from, const Vec3& to, double radius, std::string name) {
  Obstacle o;
  o.kind = Obstacle::Kind::kCapsule;
  o.pose.translation() = 0.5 * (from + to);
  const Vec3 axis = to - from;
  o.pose.linear() = axis.norm() > 1e-9 ? Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), axis).toRotationMatrix()
                                       : Mat3::Identity();
  o.size = Vec3(radius, radius, axis.norm());
  o.name = std::move(name);
  obstacles.push_back(std::move(o));
}

void PlanningScene::add_sight_pyramid(const Vec3& camera, std::span<const Vec3> outline, std::string name) {
  Obstacle o;
  o.kind = Obstacle::Kind::kConvex;
  o.vertices.push_back(camera);
  o.vertices.insert(o.vertices.end(), outline.begin(), outline.end());
  o.name = std::move(name);
  o.virtual_only = true;
  obstacles.push_back(std::move(o));
}

const char* to_string(PlanResult r) noexcept {
  switch (r) {
    case PlanResult::kOk:
      return "ok";
    case PlanResult::kStartInCollision:
      return "start in collision";
    case PlanResult::kGoalsInCollision:
      return "every goal in collision";
    case PlanResult::kNoPath:
      return "no path";
    case PlanResult::kInvalidInput:
      return "invalid input";
  }
  return "?";
}

bool in_collision(const robot::RobotModel& model, const PlanningScene& scene, const JointVector& q, double margin_m,
                  std::string* what) {
  return collides(model, scene, q, margin_m, nullptr, what);
}

PlanResult plan_to_goals(const robot::RobotModel& model, const PlanningScene& scene, const JointVector& q_start,
                         std::span<const JointVector> goals, const PlannerParams& params,
                         std::vector<PlannedPath>& all, PlannedPath& best) {
  all.clear();
  best = PlannedPath{};
  const int n = model.dof();
  if (q_start.size() != n || !q_start.allFinite() || goals.empty() || !(params.check_resolution_rad > 0))
    return PlanResult::kInvalidInput;
  for (const JointVector& g : goals)
    if (g.size() != n || !g.allFinite()) return PlanResult::kInvalidInput;
  std::string what;
  if (collides(model, scene, q_start, params.margin_m, &params, &what)) {
    best.blocked_by = what;
    return PlanResult::kStartInCollision;
  }
  Rng rng(params.seed);
  const JointVector lo = model.lower_limits(), hi = model.upper_limits();
  bool any_goal_free = false;
  for (std::size_t gi = 0; gi < goals.size(); ++gi) {
    const JointVector& goal = goals[gi];
    PlannedPath path;
    path.goal_index = int(gi);
    if (collides(model, scene, goal, params.margin_m, &params, &what)) {
      path.blocked_by = what;
      continue;
    }
    any_goal_free = true;
    if (segment_free(model, scene, q_start, goal, params, &what)) {
      path.waypoints = {q_start, goal};
      path.length = (goal - q_start).norm();
    } else {
      path.blocked_by = what;
      double best_len = std::numeric_limits<double>::infinity();
      JointVector best_via;
      int found = 0;
      for (int k = 0; k < 300 && found < 8; ++k) {
        JointVector via(n);
        for (int j = 0; j < n; ++j) {
          const double mid = 0.5 * (q_start[j] + goal[j]);
          via[j] = k % 2 == 0 ? mid + rng.normal(0.0, 0.8) : rng.uniform(lo[j], hi[j]);
          via[j] = std::clamp(via[j], lo[j], hi[j]);
        }
        const double len = (via - q_start).norm() + (goal - via).norm();
        if (len >= best_len) continue;
        if (collides(model, scene, via, params.margin_m, &params, nullptr)) continue;
        if (!segment_free(model, scene, q_start, via, params, nullptr)) continue;
        if (!segment_free(model, scene, via, goal, params, nullptr)) continue;
        best_len = len;
        best_via = via;
        ++found;
      }
      if (found == 0) continue;
      path.waypoints = {q_start, best_via, goal};
      path.length = best_len;
    }
    all.push_back(path);
    if (best.waypoints.empty() || path.length < best.length) best = path;
  }
  if (!any_goal_free) return PlanResult::kGoalsInCollision;
  return best.waypoints.empty() ? PlanResult::kNoPath : PlanResult::kOk;
}

}  // namespace cellmate::cells::fallback
