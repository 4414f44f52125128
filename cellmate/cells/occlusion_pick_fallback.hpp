// cellmate/cells/occlusion_pick_fallback.hpp — TEMPORARY stand-ins for APIs other modules are adding (issue 6):
// the all-solution IK (cellmate/ik/solve_all.hpp), the occlusion distances (cellmate/planning/occlusion.hpp) and
// the joint-space planner (cellmate/planning/joint_planner.hpp). Same declarations as those headers, so that the
// occlusion_pick cell switches with one `namespace` alias each once they are on main; this file is then deleted.
//
// What each fallback is (and is not):
//  - solve_all(): NOT the seed's analytic IK (§4, degree-16 polynomial). It collects the distinct converged
//    solutions of cellmate/ik/numeric_ik.hpp's multi-start Levenberg–Marquardt (96 starts), within the joint
//    limits — usually most of the analytic set, never guaranteed to be all of it.
//  - sight_lines() / occlusion_distance() / occlusion_free(): seed 003 §5 — eqs. (18)–(22) as the segment–segment
//    distance of cellmate/core/geometry.hpp between each link's capsule axis (links 1…n; link 0 does not move) and
//    each line of sight; small objects (outline within d_th of the centre) get the centre line only (§8.2), larger
//    ones their outline discretised at < 2·d_th (§5, Fig. 5).
//  - plan_to_goals(): NOT OMPL. Straight joint-space segments checked every check_resolution_rad: the direct
//    segment, else start → via → goal through up to 300 random collision-free via postures (seeded), the shortest
//    kept. Obstacles: boxes (capsule–box by sampling the capsule axis), capsules/cylinders (capsule–capsule), other
//    robots' link capsules, and sight pyramids (kConvex: apex + outline; tested as their apex→vertex and
//    apex→centroid edges against the capsules, which is exact enough for pyramids thinner than a link).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "cellmate/core/types.hpp"
#include "cellmate/ik/numeric_ik.hpp"
#include "cellmate/robot/robot_model.hpp"

namespace cellmate::cells::fallback {

// --- cellmate/ik/solve_all.hpp --------------------------------------------------------------------------------
struct AllSolutions {
  const char* solver = "";
  std::vector<ik::IkSolution> solutions;  ///< within the joint limits
};
ik::IkResult solve_all(const robot::RobotModel& model, const Iso3& world_T_tool, const JointVector& q_seed,
                       AllSolutions& out);

// --- cellmate/planning/occlusion.hpp --------------------------------------------------------------------------
struct Segment {
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();  ///< world, m
};
void sight_lines(const Vec3& camera, const Vec3& centre, std::span<const Vec3> outline, double d_th,
                 std::vector<Segment>& out);
struct OcclusionResult {
  double min_distance = 0;  ///< m, between a link's capsule axis and a line of sight (eqs. 18-22)
  int link = -1;
  int line = -1;
};
OcclusionResult occlusion_distance(const robot::RobotModel& model, const JointVector& q,
                                   std::span<const Segment> lines);
std::vector<int> occlusion_free(const robot::RobotModel& model, std::span<const JointVector> postures,
                                std::span<const Segment> lines, double d_th);

// --- cellmate/planning/joint_planner.hpp ----------------------------------------------------------------------
struct Obstacle {
  enum class Kind { kBox, kCylinder, kCapsule, kSphere, kConvex } kind = Kind::kBox;
  Iso3 pose = Iso3::Identity();  ///< world_T_obstacle (box centre; capsule/cylinder axis along z, centred)
  Vec3 size = Vec3::Zero();      ///< box: full extents; capsule/cylinder: (radius, radius, axis length)
  std::vector<Vec3> vertices;    ///< kConvex, world frame
  std::string name;
  bool virtual_only = false;  ///< a sight pyramid: not physical, still avoided
};
struct PlanningScene {
  std::vector<Obstacle> obstacles;
  struct OtherRobot {
    const robot::RobotModel* model = nullptr;
    JointVector q;
  };
  std::vector<OtherRobot> robots;
  void add_limb(const Vec3& from, const Vec3& to, double radius, std::string name);
  void add_sight_pyramid(const Vec3& camera, std::span<const Vec3> outline, std::string name);
};
struct PlannerParams {
  double time_limit_s = 1.0;  ///< unused by the fallback (it is bounded by its via count)
  std::uint64_t seed = 1;
  double check_resolution_rad = 0.02;
  double margin_m = 0;
  bool simplify = true;
  std::vector<std::string> ignore;  ///< obstacle names not checked
};
enum class PlanResult { kOk, kStartInCollision, kGoalsInCollision, kNoPath, kInvalidInput };
const char* to_string(PlanResult r) noexcept;
struct PlannedPath {
  std::vector<JointVector> waypoints;  ///< start … goal
  double length = 0;                   ///< rad, Σ |Δq| over the segments
  int goal_index = -1;
  std::string blocked_by;
};
bool in_collision(const robot::RobotModel& model, const PlanningScene& scene, const JointVector& q, double margin_m,
                  std::string* what);
PlanResult plan_to_goals(const robot::RobotModel& model, const PlanningScene& scene, const JointVector& q_start,
                         std::span<const JointVector> goals, const PlannerParams& params,
                         std::vector<PlannedPath>& all, PlannedPath& best);

}  // namespace cellmate::cells::fallback
