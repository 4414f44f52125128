// cellmate/planning/joint_planner.hpp — seed 003 §7: the shortest occlusion-free path to one of several goal
// postures, in joint space, around physical obstacles and the virtual sight-line pyramids.
//
// After §5 has kept the occlusion-free IK solutions (occlusion.hpp), §7 runs a trajectory planner to each of them
// with the camera's sight pyramids (apex at the camera, base the object's outline, Fig. 8) as virtual obstacles,
// plus the tracked operator's forearms and upper arms as cylinders (§6), and keeps the shortest path. The seed uses
// MoveIt!'s OMPL planners; here OMPL's RRT-Connect (Kuffner & LaValle 2000) plans, OMPL's PathSimplifier shortens
// (vertex reduction, shortcutting, collapse of close vertices) and FCL checks collisions.
//
// Geometry:
//  - the robot: its collision capsules/spheres (RobotModel), inflated by margin_m against obstacles and other
//    robots (the margin is not applied to self-collision). The base link (link 0) is not checked against
//    obstacles: it does not move, and it usually stands on the table obstacle.
//  - self-collision between links i, j with |i − j| ≥ 2 only; a pair that already collides at the zero posture
//    (q = 0 clamped into the limits) is skipped too, as MoveIt!'s setup assistant disables "always in collision"
//    pairs (on the Gen3 lite, the short wrist links' capsules overlap there).
//  - other robots (e.g. the camera arm) at fixed q, as their capsules (all links, base included).
//  - obstacles: FCL boxes, cylinders, capsules, spheres and convex hulls (the pyramids).
//
// Path length (PlannedPath::length and "shortest"): Σ_k ‖q_{k+1} − q_k‖₂ over the waypoints, joint space, rad —
// the metric OMPL's RealVectorStateSpace plans with. (Seed §8.3 quotes 2.22 m / 2.53 m; it does not say how it
// measures, and its MoveIt! setup is not reproducible here, so those numbers are not tested.)
//
// Motion checking: states along each edge at most check_resolution_rad apart (L2 norm in joint space) are checked
// (OMPL's DiscreteMotionValidator with resolution check_resolution_rad / maximum extent).
//
// Determinism: same inputs and seed → same paths. OMPL's random generators all draw their seeds from one global
// seed generator; every plan_to_goals call re-seeds it (ompl::RNG::setSeed, once per goal, seed derived from
// params.seed and the goal index) under a process-wide mutex, and the state sampler is given its own local seed.
// Simplification runs fixed iteration counts, not a time budget. Concurrent calls are therefore serialised, and a
// path can still differ if RRT-Connect runs out of time_limit_s on one run but not on the other.
// OMPL's console output is silenced (ompl::msg::setLogLevel(LOG_NONE)) on first use.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "cellmate/core/types.hpp"
#include "cellmate/robot/robot_model.hpp"

namespace cellmate::planning {

/// One obstacle, world frame.
struct Obstacle {
  enum class Kind : std::uint8_t { kBox, kCylinder, kCapsule, kSphere, kConvex };
  Kind kind = Kind::kBox;
  Iso3 pose = Iso3::Identity();  ///< world_T_obstacle (unused for kConvex, whose vertices are in world)
  /// m. Box: full extents (x, y, z). Cylinder: (radius, length, 0) along local z, centred. Capsule: (radius,
  /// length of the axis segment, 0) along local z, centred. Sphere: (radius, 0, 0).
  Vec3 size = Vec3::Zero();
  /// kConvex: points, world frame, m (e.g. a sight pyramid: camera apex + object outline); their hull is the
  /// obstacle. 4 … 64 points, not all coplanar.
  std::vector<Vec3> vertices;
  std::string name;           ///< for reports: which obstacle blocked
  bool virtual_only = false;  ///< sight-line pyramids: obstacles for the planner, not physical
};

struct PlanningScene {
  std::vector<Obstacle> obstacles;
  struct OtherRobot {
    const robot::RobotModel* model = nullptr;  ///< not owned; must outlive the planning call
    JointVector q;                             ///< its (fixed) posture, its joint convention
  };
  std::vector<OtherRobot> robots;  ///< e.g. the camera arm, as its capsules

  /// A cylinder of radius r (m) between two tracked points (operator upper arm / forearm, seed 003 §6); a sphere
  /// when the points coincide.
  void add_limb(const Vec3& from, const Vec3& to, double radius, std::string name);
  /// The sight pyramid camera → outline as a kConvex virtual obstacle (seed 003 §7, Fig. 8).
  void add_sight_pyramid(const Vec3& camera, std::span<const Vec3> outline, std::string name);
};

struct PlannerParams {
  double time_limit_s = 1.0;           ///< RRT-Connect's budget per goal, s, > 0
  std::uint64_t seed = 1;              ///< same seed → same paths
  double check_resolution_rad = 0.02;  ///< largest joint-space step (L2, rad) between checked states, > 0
  double margin_m = 0.0;               ///< clearance added to the robot's capsules against obstacles/robots, ≥ 0
  bool simplify = true;                ///< run OMPL's PathSimplifier on each path
  std::vector<std::string> ignore;     ///< obstacle names ignored (e.g. the target cube near the goal)
};

enum class PlanResult : std::uint8_t { kOk, kStartInCollision, kGoalsInCollision, kNoPath, kInvalidInput };
const char* to_string(PlanResult r) noexcept;

struct PlannedPath {
  std::vector<JointVector> waypoints;  ///< q_start … goal (empty if no path), rad
  double length = 0;                   ///< Σ ‖Δq‖₂ over waypoints, rad (joint space)
  int goal_index = -1;                 ///< index into goals
  std::string blocked_by;              ///< goal in collision: the obstacle's name (or "self"); else empty
};

/// FCL collision world of one robot in one scene, built once (shapes, transforms, the self-collision pairs) and
/// then queried per posture. Not thread-safe (it keeps scratch frames). Not for real-time loops: FCL's narrow
/// phase allocates inside fcl::collide (measured: about 40 operator-new calls per check() in a 4-obstacle cell).
class CollisionChecker {
 public:
  CollisionChecker(const robot::RobotModel& model, const PlanningScene& scene, double margin_m,
                   std::span<const std::string> ignore = {});
  ~CollisionChecker();
  CollisionChecker(CollisionChecker&&) noexcept;
  CollisionChecker& operator=(CollisionChecker&&) noexcept;

  /// True when q collides; `what` (if given) names the first obstacle hit, "self", or the other robot's name.
  bool check(const JointVector& q, std::string* what = nullptr) const;
  /// The self-collision link pairs (i < j) that are checked.
  const std::vector<std::pair<int, int>>& self_pairs() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A collision check of one posture (builds a CollisionChecker: for many postures build one and call check());
/// `what` names the first obstacle hit (or "self").
bool in_collision(const robot::RobotModel& model, const PlanningScene& scene, const JointVector& q, double margin_m,
                  std::string* what = nullptr);

/// nullptr if the input is usable, else a static one-line reason.
const char* validate_input(const robot::RobotModel& model, const PlanningScene& scene, const JointVector& q_start,
                           std::span<const JointVector> goals, const PlannerParams& params);

/// Plans from q_start to each goal (RRT-Connect, then simplification) and returns the shortest path in `best`
/// (length = Σ‖Δq‖₂ over waypoints, rad). `all` gets one entry per goal, in goal order (empty waypoints where no
/// path was found; blocked_by set where the goal collides). Results: kInvalidInput (validate_input failed),
/// kStartInCollision (best.blocked_by names what), kGoalsInCollision (every goal collides), kNoPath (no goal
/// reached within time_limit_s each), kOk.
PlanResult plan_to_goals(const robot::RobotModel& model, const PlanningScene& scene, const JointVector& q_start,
                         std::span<const JointVector> goals, const PlannerParams& params, std::vector<PlannedPath>& all,
                         PlannedPath& best);

/// Σ ‖q_{k+1} − q_k‖₂ (rad).
double path_length(std::span<const JointVector> waypoints) noexcept;

}  // namespace cellmate::planning
