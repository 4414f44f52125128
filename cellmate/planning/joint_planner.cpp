// cellmate/planning/joint_planner.cpp — see joint_planner.hpp.
#include "cellmate/planning/joint_planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/Exception.h>
#include <ompl/util/RandomNumbers.h>

#include "cellmate/robot/kinematics.hpp"

namespace cellmate::planning {
namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr int kMaxConvexPoints = 64;

using GeomPtr = std::shared_ptr<fcl::CollisionGeometryd>;

bool finite(const Vec3& v) { return v.allFinite(); }
bool finite(const Iso3& t) { return t.matrix().allFinite(); }

/// A frame whose z axis runs from a to b, origin at the midpoint.
Iso3 segment_frame(const Vec3& a, const Vec3& b) {
  Iso3 t = Iso3::Identity();
  t.translation() = 0.5 * (a + b);
  const Vec3 d = b - a;
  if (d.norm() > 1e-12) t.linear() = Quat::FromTwoVectors(Vec3::UnitZ(), d.normalized()).toRotationMatrix();
  return t;
}

/// The faces of the convex hull of `pts` (all supporting triangles, O(n^4), n ≤ 64), as FCL's face list
/// [3, i, j, k, 3, …], outward. Coplanar hull facets come as overlapping triangles, which FCL only uses as the
/// vertex-adjacency graph of its extreme-vertex walk (a super-graph of the hull's edges walks correctly). Points
/// strictly inside the hull are dropped from `pts` first (the walk must not start inside). Returns the face count.
int convex_hull_faces(std::vector<Vec3>& pts, std::vector<int>& faces) {
  const double scale = [&] {
    double s = 0;
    for (const Vec3& p : pts) s = std::max(s, (p - pts[0]).norm());
    return s;
  }();
  const double eps = 1e-9 * std::max(scale, 1e-6);
  std::vector<char> on_hull(pts.size(), 0);
  std::vector<int> raw;
  const int n = static_cast<int>(pts.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      for (int k = j + 1; k < n; ++k) {
        const Vec3 nrm = (pts[j] - pts[i]).cross(pts[k] - pts[i]);
        if (nrm.norm() < eps * scale) continue;
        const Vec3 u = nrm.normalized();
        bool above = false, below = false;
        for (int l = 0; l < n && !(above && below); ++l) {
          const double h = u.dot(pts[l] - pts[i]);
          above |= h > eps;
          below |= h < -eps;
        }
        if (above && below) continue;
        on_hull[i] = on_hull[j] = on_hull[k] = 1;
        raw.insert(raw.end(), {3, i, below ? j : k, below ? k : j});  // outward: the others lie below
      }
  // Re-index to the hull points only.
  std::vector<int> map(pts.size(), -1);
  std::vector<Vec3> kept;
  for (int i = 0; i < n; ++i)
    if (on_hull[i]) {
      map[i] = static_cast<int>(kept.size());
      kept.push_back(pts[i]);
    }
  faces.clear();
  for (size_t f = 0; f < raw.size(); f += 4)
    faces.insert(faces.end(), {3, map[raw[f + 1]], map[raw[f + 2]], map[raw[f + 3]]});
  pts = std::move(kept);
  return static_cast<int>(raw.size() / 4);
}

GeomPtr shape_geometry(const robot::CollisionShape& c, double inflate, double* bound) {
  const double r = c.radius + inflate;
  const double len = (c.p1 - c.p0).norm();
  *bound = 0.5 * len + r;
  if (c.kind == robot::CollisionShape::Kind::kSphere || len < 1e-9) return std::make_shared<fcl::Sphered>(r);
  return std::make_shared<fcl::Capsuled>(r, len);
}

}  // namespace

// --- scene helpers -------------------------------------------------------------------------------------------

void PlanningScene::add_limb(const Vec3& from, const Vec3& to, double radius, std::string name) {
  Obstacle o;
  const double len = (to - from).norm();
  o.pose = segment_frame(from, to);
  o.name = std::move(name);
  if (len < 1e-9) {
    o.kind = Obstacle::Kind::kSphere;
    o.size = Vec3(radius, 0, 0);
  } else {
    o.kind = Obstacle::Kind::kCylinder;
    o.size = Vec3(radius, len, 0);
  }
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
      return "no path found within the time limit";
    case PlanResult::kInvalidInput:
      return "invalid input";
  }
  return "?";
}

double path_length(std::span<const JointVector> waypoints) noexcept {
  double len = 0.0;
  for (size_t k = 1; k < waypoints.size(); ++k) len += (waypoints[k] - waypoints[k - 1]).norm();
  return len;
}

// --- collision checker ---------------------------------------------------------------------------------------

struct CollisionChecker::Impl {
  struct RobotShape {
    GeomPtr env;   // inflated by the margin (against obstacles and other robots)
    GeomPtr self;  // as modelled (self-collision)
    Iso3 link_T_shape;
    double bound_env = 0, bound_self = 0;  // bounding-sphere radii about the shape frame's origin, m
    int link = 0;
  };
  struct StaticShape {
    GeomPtr geom;
    Iso3 pose;
    Vec3 centre;
    double bound = 0;
    std::string name;
  };
  const robot::RobotModel* model = nullptr;
  std::vector<RobotShape> shapes;
  std::vector<StaticShape> statics;
  std::vector<std::pair<int, int>> link_pairs;
  std::vector<std::pair<int, int>> shape_pairs;  // indices into shapes, from link_pairs
  mutable std::vector<Iso3> world_T_shape;
  mutable robot::KinematicsData kd;
  mutable fcl::CollisionRequestd request;
  mutable fcl::CollisionResultd result;

  bool collide(const fcl::CollisionGeometryd* a, const Iso3& ta, const fcl::CollisionGeometryd* b,
               const Iso3& tb) const {
    result.clear();
    return fcl::collide(a, ta, b, tb, request, result) > 0;
  }

  void place(const JointVector& q) const {
    robot::forward_kinematics(*model, q, kd);
    for (size_t s = 0; s < shapes.size(); ++s)
      world_T_shape[s] = kd.world_T_link[static_cast<size_t>(shapes[s].link)] * shapes[s].link_T_shape;
  }
};

CollisionChecker::CollisionChecker(const robot::RobotModel& model, const PlanningScene& scene, double margin_m,
                                   std::span<const std::string> ignore)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.model = &model;
  const double margin = std::isfinite(margin_m) && margin_m > 0 ? margin_m : 0.0;
  for (int k = 0; k < model.num_links(); ++k) {
    for (const robot::CollisionShape& c : model.link(k).collision) {
      Impl::RobotShape s;
      s.link = k;
      s.link_T_shape = segment_frame(c.p0, c.kind == robot::CollisionShape::Kind::kSphere ? c.p0 : c.p1);
      s.env = shape_geometry(c, margin, &s.bound_env);
      s.self = shape_geometry(c, 0.0, &s.bound_self);
      m.shapes.push_back(std::move(s));
    }
  }
  m.world_T_shape.resize(m.shapes.size());

  auto ignored = [&](const std::string& name) { return std::find(ignore.begin(), ignore.end(), name) != ignore.end(); };
  for (const Obstacle& o : scene.obstacles) {
    if (ignored(o.name)) continue;
    Impl::StaticShape s;
    s.name = o.name;
    s.pose = o.pose;
    switch (o.kind) {
      case Obstacle::Kind::kBox:
        s.geom = std::make_shared<fcl::Boxd>(o.size.x(), o.size.y(), o.size.z());
        s.bound = 0.5 * o.size.norm();
        break;
      case Obstacle::Kind::kCylinder:
        s.geom = std::make_shared<fcl::Cylinderd>(o.size.x(), o.size.y());
        s.bound = std::hypot(o.size.x(), 0.5 * o.size.y());
        break;
      case Obstacle::Kind::kCapsule:
        s.geom = std::make_shared<fcl::Capsuled>(o.size.x(), o.size.y());
        s.bound = o.size.x() + 0.5 * o.size.y();
        break;
      case Obstacle::Kind::kSphere:
        s.geom = std::make_shared<fcl::Sphered>(o.size.x());
        s.bound = o.size.x();
        break;
      case Obstacle::Kind::kConvex: {
        // Vertices relative to their mean (FCL's convex is then well conditioned), the pose carries the mean.
        Vec3 mean = Vec3::Zero();
        for (const Vec3& v : o.vertices) mean += v;
        mean /= static_cast<double>(std::max<size_t>(1, o.vertices.size()));
        std::vector<Vec3> pts;
        for (const Vec3& v : o.vertices) pts.push_back(v - mean);
        auto faces = std::make_shared<std::vector<int>>();
        const int nf = convex_hull_faces(pts, *faces);
        for (const Vec3& p : pts) s.bound = std::max(s.bound, p.norm());
        auto verts = std::make_shared<std::vector<fcl::Vector3d>>(pts.begin(), pts.end());
        s.geom = std::make_shared<fcl::Convexd>(verts, nf, faces);
        s.pose = Iso3::Identity();
        s.pose.translation() = mean;
        break;
      }
    }
    s.centre = s.pose.translation();
    m.statics.push_back(std::move(s));
  }
  for (const PlanningScene::OtherRobot& r : scene.robots) {
    if (r.model == nullptr || r.q.size() != r.model->dof()) continue;  // validate_input reports it
    robot::KinematicsData d;
    robot::forward_kinematics(*r.model, r.q, d);
    for (int k = 0; k < r.model->num_links(); ++k)
      for (const robot::CollisionShape& c : r.model->link(k).collision) {
        Impl::StaticShape s;
        s.name = r.model->name() + ":" + r.model->link(k).name;
        s.pose = d.world_T_link[static_cast<size_t>(k)] *
                 segment_frame(c.p0, c.kind == robot::CollisionShape::Kind::kSphere ? c.p0 : c.p1);
        s.geom = shape_geometry(c, 0.0, &s.bound);
        s.centre = s.pose.translation();
        m.statics.push_back(std::move(s));
      }
  }

  // Self-collision pairs: non-adjacent links that are apart at the zero posture (clamped into the limits).
  JointVector q0 = JointVector::Zero(model.dof());
  for (int j = 0; j < model.dof(); ++j)
    q0[j] = std::clamp(0.0, model.joint(j).limits.lower, model.joint(j).limits.upper);
  m.place(q0);
  for (int a = 0; a < model.num_links(); ++a)
    for (int b = a + 2; b < model.num_links(); ++b) {
      bool touching = false, any = false;
      for (size_t i = 0; i < m.shapes.size(); ++i)
        for (size_t j = 0; j < m.shapes.size(); ++j)
          if (m.shapes[i].link == a && m.shapes[j].link == b) {
            any = true;
            touching |=
                m.collide(m.shapes[i].self.get(), m.world_T_shape[i], m.shapes[j].self.get(), m.world_T_shape[j]);
          }
      if (!any || touching) continue;
      m.link_pairs.emplace_back(a, b);
      for (size_t i = 0; i < m.shapes.size(); ++i)
        for (size_t j = 0; j < m.shapes.size(); ++j)
          if (m.shapes[i].link == a && m.shapes[j].link == b)
            m.shape_pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
    }
}

CollisionChecker::~CollisionChecker() = default;
CollisionChecker::CollisionChecker(CollisionChecker&&) noexcept = default;
CollisionChecker& CollisionChecker::operator=(CollisionChecker&&) noexcept = default;

const std::vector<std::pair<int, int>>& CollisionChecker::self_pairs() const { return impl_->link_pairs; }

bool CollisionChecker::check(const JointVector& q, std::string* what) const {
  const Impl& m = *impl_;
  if (q.size() != m.model->dof() || !q.allFinite()) {
    if (what) *what = "invalid posture";
    return true;
  }
  m.place(q);
  for (size_t i = 0; i < m.shapes.size(); ++i) {
    if (m.shapes[i].link == 0) continue;  // the base does not move (see the header)
    const Iso3& T = m.world_T_shape[i];
    for (const Impl::StaticShape& s : m.statics) {
      // Bounding spheres first: most pairs are far apart, and FCL's GJK costs microseconds.
      if ((T.translation() - s.centre).norm() > m.shapes[i].bound_env + s.bound) continue;
      if (m.collide(m.shapes[i].env.get(), T, s.geom.get(), s.pose)) {
        if (what) *what = s.name;
        return true;
      }
    }
  }
  for (const auto& [i, j] : m.shape_pairs) {
    const Iso3& Ti = m.world_T_shape[static_cast<size_t>(i)];
    const Iso3& Tj = m.world_T_shape[static_cast<size_t>(j)];
    if ((Ti.translation() - Tj.translation()).norm() >
        m.shapes[static_cast<size_t>(i)].bound_self + m.shapes[static_cast<size_t>(j)].bound_self)
      continue;
    if (m.collide(m.shapes[static_cast<size_t>(i)].self.get(), Ti, m.shapes[static_cast<size_t>(j)].self.get(), Tj)) {
      if (what) *what = "self";
      return true;
    }
  }
  return false;
}

bool in_collision(const robot::RobotModel& model, const PlanningScene& scene, const JointVector& q, double margin_m,
                  std::string* what) {
  return CollisionChecker(model, scene, margin_m).check(q, what);
}

// --- validation ----------------------------------------------------------------------------------------------

const char* validate_input(const robot::RobotModel& model, const PlanningScene& scene, const JointVector& q_start,
                           std::span<const JointVector> goals, const PlannerParams& params) {
  if (model.dof() < 1) return "the robot has no joints";
  auto bad_q = [&](const JointVector& q) {
    return q.size() != model.dof() || !q.allFinite() || !model.within_limits(q, 1e-9);
  };
  if (q_start.size() != model.dof()) return "q_start has the wrong number of joints";
  if (bad_q(q_start)) return "q_start is not finite or outside the joint limits";
  if (goals.empty()) return "no goal posture";
  for (const JointVector& g : goals) {
    if (g.size() != model.dof()) return "a goal has the wrong number of joints";
    if (bad_q(g)) return "a goal is not finite or outside the joint limits";
  }
  if (!(params.time_limit_s > 0) || !std::isfinite(params.time_limit_s)) return "time_limit_s must be > 0 and finite";
  if (!(params.check_resolution_rad > 0) || !std::isfinite(params.check_resolution_rad))
    return "check_resolution_rad must be > 0 and finite";
  if (!(params.margin_m >= 0) || !std::isfinite(params.margin_m)) return "margin_m must be >= 0 and finite";
  for (int j = 0; j < model.dof(); ++j)
    if (!(model.joint(j).limits.upper > model.joint(j).limits.lower)) return "a joint has an empty range";
  for (const Obstacle& o : scene.obstacles) {
    if (o.kind == Obstacle::Kind::kConvex) {
      if (o.vertices.size() < 4) return "a convex obstacle needs at least 4 points";
      if (o.vertices.size() > static_cast<size_t>(kMaxConvexPoints)) return "a convex obstacle has more than 64 points";
      for (const Vec3& v : o.vertices)
        if (!finite(v)) return "a convex obstacle has a non-finite point";
      // Not all coplanar: some point off the plane of the first non-degenerate triangle.
      const Vec3& p0 = o.vertices[0];
      Vec3 nrm = Vec3::Zero();
      double extent = 0;
      for (const Vec3& v : o.vertices) extent = std::max(extent, (v - p0).norm());
      for (size_t i = 1; i < o.vertices.size() && nrm.norm() < 1e-9 * extent * extent; ++i)
        for (size_t k = i + 1; k < o.vertices.size() && nrm.norm() < 1e-9 * extent * extent; ++k)
          nrm = (o.vertices[i] - p0).cross(o.vertices[k] - p0);
      if (!(nrm.norm() >= 1e-9 * extent * extent) || extent <= 0) return "a convex obstacle's points are collinear";
      bool solid = false;
      for (const Vec3& v : o.vertices) solid |= std::abs(nrm.normalized().dot(v - p0)) > 1e-9 * extent;
      if (!solid) return "a convex obstacle's points are coplanar";
      continue;
    }
    if (!finite(o.pose) || !finite(o.size)) return "an obstacle has a non-finite pose or size";
    switch (o.kind) {
      case Obstacle::Kind::kBox:
        if (!(o.size.minCoeff() > 0)) return "a box obstacle needs three positive extents";
        break;
      case Obstacle::Kind::kCylinder:
      case Obstacle::Kind::kCapsule:
        if (!(o.size.x() > 0) || !(o.size.y() > 0))
          return "a cylinder/capsule obstacle needs radius > 0 and length > 0";
        break;
      case Obstacle::Kind::kSphere:
        if (!(o.size.x() > 0)) return "a sphere obstacle needs radius > 0";
        break;
      case Obstacle::Kind::kConvex:
        break;
    }
  }
  for (const PlanningScene::OtherRobot& r : scene.robots) {
    if (r.model == nullptr) return "another robot has no model";
    if (r.q.size() != r.model->dof() || !r.q.allFinite()) return "another robot's q is wrong-sized or not finite";
  }
  return nullptr;
}

// --- planning ------------------------------------------------------------------------------------------------

namespace {

std::mutex& ompl_mutex() {
  static std::mutex m;
  return m;
}

void silence_ompl() {
  static std::once_flag once;
  std::call_once(once, [] { ompl::msg::setLogLevel(ompl::msg::LOG_NONE); });
}

/// A 32-bit non-zero seed for goal g (splitmix64 of the user's seed and g); OMPL treats 0 as "seed from the clock".
std::uint_fast32_t goal_seed(std::uint64_t seed, int g) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(g + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  const auto s = static_cast<std::uint_fast32_t>(z & 0xffffffffULL);
  return s == 0 ? 1 : s;
}

/// OMPL's uniform sampler with its own local seed, so that sampling does not depend on how many OMPL generators
/// the process created before.
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint_fast32_t seed) : ob::RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

void to_q(const ob::State* s, int dof, JointVector& q) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  q.resize(dof);
  for (int j = 0; j < dof; ++j) q[j] = v->values[j];
}

/// Plans one start → goal problem; true with `out` filled when an exact solution was found.
bool plan_one(const robot::RobotModel& model, const CollisionChecker& checker, const JointVector& q_start,
              const JointVector& goal, const PlannerParams& params, std::uint_fast32_t seed,
              std::vector<JointVector>& out) {
  const int dof = model.dof();
  // Re-seed OMPL's global seed generator: the planner's and the simplifier's generators are created below and
  // draw their seeds from it (see the header). setSeed logs an error when seeds were drawn before; logging is off.
  ompl::RNG::setSeed(seed);
  auto space = std::make_shared<ob::RealVectorStateSpace>(dof);
  ob::RealVectorBounds bounds(static_cast<unsigned>(dof));
  for (int j = 0; j < dof; ++j) {
    const robot::JointLimits& l = model.joint(j).limits;
    const bool revolute = model.joint(j).type == robot::JointType::kRevolute;
    // Revolute joints without useful limits: one turn each way is enough to connect any two postures.
    bounds.setLow(static_cast<unsigned>(j), revolute ? std::max(l.lower, -kTwoPi) : l.lower);
    bounds.setHigh(static_cast<unsigned>(j), revolute ? std::min(l.upper, kTwoPi) : l.upper);
  }
  space->setBounds(bounds);
  space->setStateSamplerAllocator(
      [seed](const ob::StateSpace* s) -> ob::StateSamplerPtr { return std::make_shared<SeededSampler>(s, seed); });
  auto si = std::make_shared<ob::SpaceInformation>(space);
  JointVector q(dof);
  si->setStateValidityChecker([&checker, &q, dof](const ob::State* s) {
    to_q(s, dof, q);
    return !checker.check(q);
  });
  si->setStateValidityCheckingResolution(std::min(1.0, params.check_resolution_rad / space->getMaximumExtent()));
  si->setup();

  ob::ScopedState<ob::RealVectorStateSpace> start(space), target(space);
  for (int j = 0; j < dof; ++j) {
    start[static_cast<unsigned>(j)] =
        std::clamp(q_start[j], bounds.low[static_cast<size_t>(j)], bounds.high[static_cast<size_t>(j)]);
    target[static_cast<unsigned>(j)] =
        std::clamp(goal[j], bounds.low[static_cast<size_t>(j)], bounds.high[static_cast<size_t>(j)]);
  }
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(start, target);
  auto planner = std::make_shared<og::RRTConnect>(si);
  planner->setProblemDefinition(pdef);
  planner->setup();
  const ob::PlannerStatus status = planner->solve(ob::timedPlannerTerminationCondition(params.time_limit_s));
  if (status != ob::PlannerStatus::EXACT_SOLUTION || !pdef->hasExactSolution()) return false;
  og::PathGeometric path(*pdef->getSolutionPath()->as<og::PathGeometric>());
  if (params.simplify) {
    // Fixed iteration counts (OMPL's defaults: as many steps as the path has states), not a time budget, so the
    // result does not depend on the machine's speed. Rounds stop when the length no longer drops.
    og::PathSimplifier simplifier(si);
    double len = path.length();
    for (int round = 0; round < 5; ++round) {
      simplifier.reduceVertices(path);
      simplifier.shortcutPath(path);
      simplifier.collapseCloseVertices(path);
      const double now = path.length();
      if (!(now < len - 1e-9)) break;
      len = now;
    }
  }
  out.clear();
  for (std::size_t i = 0; i < path.getStateCount(); ++i) {
    to_q(path.getState(i), dof, q);
    out.push_back(q);
  }
  // The ends are the caller's exact postures (bounds clamping above only matters for angles beyond ±2π).
  out.front() = q_start;
  out.back() = goal;
  return true;
}

}  // namespace

PlanResult plan_to_goals(const robot::RobotModel& model, const PlanningScene& scene, const JointVector& q_start,
                         std::span<const JointVector> goals, const PlannerParams& params, std::vector<PlannedPath>& all,
                         PlannedPath& best) {
  all.clear();
  best = PlannedPath{};
  if (validate_input(model, scene, q_start, goals, params) != nullptr) return PlanResult::kInvalidInput;
  silence_ompl();
  const CollisionChecker checker(model, scene, params.margin_m, params.ignore);
  for (size_t g = 0; g < goals.size(); ++g) all.push_back(PlannedPath{{}, 0.0, static_cast<int>(g), {}});
  std::string what;
  if (checker.check(q_start, &what)) {
    best.blocked_by = what;
    return PlanResult::kStartInCollision;
  }
  int free_goals = 0;
  for (size_t g = 0; g < goals.size(); ++g) {
    PlannedPath& p = all[g];
    if (checker.check(goals[g], &what)) {
      p.blocked_by = what;
      continue;
    }
    ++free_goals;
    bool ok = false;
    try {
      const std::lock_guard<std::mutex> lock(ompl_mutex());
      ok =
          plan_one(model, checker, q_start, goals[g], params, goal_seed(params.seed, static_cast<int>(g)), p.waypoints);
    } catch (const ompl::Exception&) {
      ok = false;
    }
    if (!ok) {
      p.waypoints.clear();
      continue;
    }
    p.length = path_length(p.waypoints);
    if (best.goal_index < 0 || p.length < best.length) best = p;
  }
  if (free_goals == 0) return PlanResult::kGoalsInCollision;
  return best.goal_index < 0 ? PlanResult::kNoPath : PlanResult::kOk;
}

}  // namespace cellmate::planning
