// Seed 003 §7's planner: RRT-Connect + simplification (OMPL) with FCL collision checks. A Gen3 lite around a box,
// goals in collision, a walled-in start, a sight pyramid that forces a detour, determinism, the convex hull of a
// many-point pyramid against an exact inside test, margins, limbs, self-collision, invalid input.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "cellmate/core/rng.hpp"
#include "cellmate/planning/joint_planner.hpp"
#include "cellmate/planning/occlusion.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kinematics.hpp"

using namespace cellmate;
using namespace cellmate::planning;

namespace {

JointVector vec(std::initializer_list<double> v) {
  JointVector q(static_cast<int>(v.size()));
  int i = 0;
  for (double x : v) q[i++] = x;
  return q;
}

const robot::RobotModel& gen3() {
  static const robot::RobotModel m = *robot::builtin_robot("gen3_lite");
  return m;
}

Obstacle box(const Vec3& centre, const Vec3& size, std::string name) {
  Obstacle o;
  o.kind = Obstacle::Kind::kBox;
  o.pose.translation() = centre;
  o.size = size;
  o.name = std::move(name);
  return o;
}

// The table top at z = 0 (the base link, which stands on it, is not checked against obstacles).
PlanningScene table_scene() {
  PlanningScene s;
  s.obstacles.push_back(box({0, 0, -0.05}, {2, 2, 0.1}, "table"));
  return s;
}

// Gripper down near the table at y > 0 and y < 0 (TCP (0.24, 0.26, 0.06) and (0.30, -0.19, 0.06)); the straight
// joint path between them sweeps the gripper through x ≈ 0.35, y ≈ 0.
const JointVector kLeft = vec({0.7, -0.7, 1.6, 1.57, 0.9, 1.57});
const JointVector kRight = vec({-0.7, -0.7, 1.6, 1.57, 0.9, 1.57});

/// Every state along the waypoints, at most `step` rad apart (L2), is collision-free; returns the count checked.
int expect_path_free(const PlanningScene& scene, const std::vector<JointVector>& wp, double step) {
  CollisionChecker checker(gen3(), scene, 0.0);
  int n = 0;
  for (size_t k = 1; k < wp.size(); ++k) {
    const int pieces = std::max(1, static_cast<int>(std::ceil((wp[k] - wp[k - 1]).norm() / step)));
    for (int i = 0; i <= pieces; ++i) {
      const JointVector q = wp[k - 1] + (wp[k] - wp[k - 1]) * (static_cast<double>(i) / pieces);
      std::string what;
      EXPECT_FALSE(checker.check(q, &what)) << "segment " << k << " step " << i << " hits " << what;
      EXPECT_TRUE(gen3().within_limits(q, 1e-9));
      ++n;
    }
  }
  return n;
}

/// The first obstacle hit along the straight joint path a → b ("" if none).
std::string straight_path_hit(const PlanningScene& scene, const JointVector& a, const JointVector& b) {
  CollisionChecker checker(gen3(), scene, 0.0);
  for (int i = 0; i <= 400; ++i) {
    std::string what;
    if (checker.check(a + (b - a) * (i / 400.0), &what)) return what;
  }
  return "";
}

}  // namespace

TEST(JointPlanner, Gen3LiteAroundABox) {
  PlanningScene scene = table_scene();
  scene.obstacles.push_back(box({0.42, 0, 0.2}, {0.12, 0.12, 0.4}, "box"));
  ASSERT_FALSE(in_collision(gen3(), scene, kLeft, 0.0));
  ASSERT_FALSE(in_collision(gen3(), scene, kRight, 0.0));
  ASSERT_EQ(straight_path_hit(scene, kLeft, kRight), "box");  // the direct motion is blocked

  PlannerParams params;
  params.time_limit_s = 1.0;
  const std::vector<JointVector> goals = {kRight};
  std::vector<PlannedPath> all;
  PlannedPath best;
  ASSERT_EQ(plan_to_goals(gen3(), scene, kLeft, goals, params, all, best), PlanResult::kOk);
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(best.goal_index, 0);
  ASSERT_GE(best.waypoints.size(), 3u);  // a detour, not the straight line
  EXPECT_EQ(best.waypoints.front(), kLeft);
  EXPECT_EQ(best.waypoints.back(), kRight);
  EXPECT_NEAR(best.length, path_length(best.waypoints), 1e-12);
  EXPECT_GT(best.length, (kRight - kLeft).norm());
  // Much finer than the planner's own 0.02 rad checks.
  EXPECT_GT(expect_path_free(scene, best.waypoints, 0.002), 500);
}

TEST(JointPlanner, GoalInsideAnObstacle) {
  PlanningScene scene = table_scene();
  scene.obstacles.push_back(box({0.42, 0, 0.2}, {0.12, 0.12, 0.4}, "box"));
  const JointVector in_box = vec({0.0, -0.7, 1.6, 1.57, 0.9, 1.57});  // gripper at (0.35, 0.05, 0.06)
  std::string what;
  ASSERT_TRUE(in_collision(gen3(), scene, in_box, 0.0, &what));
  EXPECT_EQ(what, "box");
  PlannerParams params;
  std::vector<PlannedPath> all;
  PlannedPath best;
  const std::vector<JointVector> goals = {in_box};
  EXPECT_EQ(plan_to_goals(gen3(), scene, kLeft, goals, params, all, best), PlanResult::kGoalsInCollision);
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].blocked_by, "box");
  EXPECT_TRUE(all[0].waypoints.empty());
  // With a free goal beside it, that one is planned to and is the best.
  const std::vector<JointVector> two = {in_box, kRight};
  EXPECT_EQ(plan_to_goals(gen3(), scene, kLeft, two, params, all, best), PlanResult::kOk);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].blocked_by, "box");
  EXPECT_EQ(best.goal_index, 1);
  // Ignoring the obstacle (the target cube near the goal) makes the goal free.
  params.ignore = {"box"};
  EXPECT_EQ(plan_to_goals(gen3(), scene, kLeft, goals, params, all, best), PlanResult::kOk);
}

TEST(JointPlanner, StartInCollision) {
  PlanningScene scene = table_scene();
  scene.obstacles.push_back(box({0.24, 0.26, 0.1}, {0.1, 0.1, 0.1}, "cube"));
  PlannerParams params;
  std::vector<PlannedPath> all;
  PlannedPath best;
  const std::vector<JointVector> goals = {kRight};
  EXPECT_EQ(plan_to_goals(gen3(), scene, kLeft, goals, params, all, best), PlanResult::kStartInCollision);
  EXPECT_EQ(best.blocked_by, "cube");
}

TEST(JointPlanner, WalledInStartHasNoPath) {
  // A wall in the plane y = 0 on both sides of the robot and above it, leaving only a slot around the base column
  // (|x| < 0.11 m, z < 0.45 m). The elbow (0.28 m from the shoulder point, which is within 0.03 m of (0, 0, 0.243))
  // can only cross y = 0 inside the slot, and with its capsule's 0.055 m radius its centre would have to lie within
  // |x| < 0.055 m, 0.055 m < z < 0.395 m there — at most 0.21 m from the shoulder. So the elbow stays on its side
  // (y > 0 at the start, y < 0 at the goal): no path exists.
  PlanningScene scene = table_scene();
  scene.obstacles.push_back(box({0.81, 0, 1.0}, {1.4, 0.02, 2.2}, "wall front"));
  scene.obstacles.push_back(box({-0.81, 0, 1.0}, {1.4, 0.02, 2.2}, "wall back"));
  scene.obstacles.push_back(box({0, 0, 1.275}, {0.22, 0.02, 1.65}, "wall top"));
  const JointVector left = vec({1.5, -0.7, 1.6, 1.57, 0.9, 1.57}), right = vec({-1.5, -0.7, 1.6, 1.57, 0.9, 1.57});
  std::string what;
  ASSERT_FALSE(in_collision(gen3(), scene, left, 0.0, &what)) << what;
  ASSERT_FALSE(in_collision(gen3(), scene, right, 0.0, &what)) << what;
  PlannerParams params;
  params.time_limit_s = 0.3;
  std::vector<PlannedPath> all;
  PlannedPath best;
  const std::vector<JointVector> goals = {right};
  EXPECT_EQ(plan_to_goals(gen3(), scene, left, goals, params, all, best), PlanResult::kNoPath);
  EXPECT_EQ(best.goal_index, -1);
  ASSERT_EQ(all.size(), 1u);
  EXPECT_TRUE(all[0].waypoints.empty());
  EXPECT_TRUE(all[0].blocked_by.empty());
  // Control: without the walls the same problem is solved.
  PlanningScene open = table_scene();
  EXPECT_EQ(plan_to_goals(gen3(), open, left, goals, params, all, best), PlanResult::kOk);
}

TEST(JointPlanner, SightPyramidForcesADetour) {
  // seed 003 §7, Fig. 8: the camera's line of sight to an object on the table as a virtual obstacle.
  PlanningScene scene = table_scene();
  const Vec3 camera(0.32, 0.0, 1.3);
  const std::vector<Vec3> outline = {{0.33, -0.03, 0.0}, {0.39, -0.03, 0.0}, {0.39, 0.03, 0.0}, {0.33, 0.03, 0.0}};
  scene.add_sight_pyramid(camera, outline, "sight cube");
  ASSERT_EQ(scene.obstacles.back().kind, Obstacle::Kind::kConvex);
  EXPECT_TRUE(scene.obstacles.back().virtual_only);
  ASSERT_FALSE(in_collision(gen3(), scene, kLeft, 0.0));
  ASSERT_FALSE(in_collision(gen3(), scene, kRight, 0.0));
  ASSERT_EQ(straight_path_hit(scene, kLeft, kRight), "sight cube");

  PlannerParams params;
  std::vector<PlannedPath> all;
  PlannedPath with, without;
  const std::vector<JointVector> goals = {kRight};
  ASSERT_EQ(plan_to_goals(gen3(), scene, kLeft, goals, params, all, with), PlanResult::kOk);
  expect_path_free(scene, with.waypoints, 0.002);
  // The detour keeps the links' axes off the sight lines of the pyramid's edges... and through its inside: check
  // the centre line too (§5's distance, > 0 everywhere along the path).
  std::vector<Segment> lines;
  sight_lines(camera, {0.36, 0, 0}, {}, 0.06, lines);
  for (size_t k = 1; k < with.waypoints.size(); ++k)
    for (int i = 0; i <= 50; ++i) {
      const JointVector q = with.waypoints[k - 1] + (with.waypoints[k] - with.waypoints[k - 1]) * (i / 50.0);
      EXPECT_GT(occlusion_distance(gen3(), q, lines).min_distance, 0.0);
    }
  // Ignoring the pyramid, the planner (after simplification) goes straight.
  params.ignore = {"sight cube"};
  ASSERT_EQ(plan_to_goals(gen3(), scene, kLeft, goals, params, all, without), PlanResult::kOk);
  EXPECT_EQ(without.waypoints.size(), 2u);
  EXPECT_NEAR(without.length, (kRight - kLeft).norm(), 1e-12);
  EXPECT_GT(with.length, without.length + 0.05);
}

TEST(JointPlanner, SameSeedSamePath) {
  PlanningScene scene = table_scene();
  scene.obstacles.push_back(box({0.42, 0, 0.2}, {0.12, 0.12, 0.4}, "box"));
  const std::vector<JointVector> goals = {kRight, vec({-0.5, -0.7, 1.6, 1.57, 0.9, 1.57})};
  PlannerParams params;
  params.seed = 7;
  std::vector<PlannedPath> a, b, c;
  PlannedPath best_a, best_b, best_c;
  ASSERT_EQ(plan_to_goals(gen3(), scene, kLeft, goals, params, a, best_a), PlanResult::kOk);
  // Another call in between, with another seed: OMPL's global generators move on, our paths must not.
  params.seed = 8;
  ASSERT_EQ(plan_to_goals(gen3(), scene, kLeft, goals, params, c, best_c), PlanResult::kOk);
  params.seed = 7;
  ASSERT_EQ(plan_to_goals(gen3(), scene, kLeft, goals, params, b, best_b), PlanResult::kOk);
  ASSERT_EQ(a.size(), b.size());
  for (size_t g = 0; g < a.size(); ++g) {
    ASSERT_EQ(a[g].waypoints.size(), b[g].waypoints.size()) << "goal " << g;
    for (size_t k = 0; k < a[g].waypoints.size(); ++k) EXPECT_EQ(a[g].waypoints[k], b[g].waypoints[k]);
    EXPECT_EQ(a[g].length, b[g].length);
  }
  EXPECT_EQ(best_a.goal_index, best_b.goal_index);
  // A different seed explores differently (the paths of the two seeds differ for at least one goal).
  bool differs = false;
  for (size_t g = 0; g < a.size(); ++g) differs |= a[g].waypoints != c[g].waypoints;
  EXPECT_TRUE(differs);
}

TEST(JointPlanner, ManyPointPyramidHullAgreesWithExactInsideTest) {
  // A point robot (three prismatic joints carrying a 1 mm sphere) probes a pyramid with a 48-point circular base
  // (> 32 points: FCL walks the hull's vertex graph). Inside iff below the apex side of every side plane and above
  // the base plane; points within 3 mm of the surface are not judged.
  robot::RobotModel::Builder bld("xyz probe");
  const Vec3 axes[3] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  for (int j = 0; j < 3; ++j) {
    robot::Joint jt;
    jt.name = "p" + std::to_string(j);
    jt.type = robot::JointType::kPrismatic;
    jt.axis = axes[j];
    jt.limits = {-2, 2, 1, 1};
    robot::Link l;
    l.name = "l" + std::to_string(j + 1);
    l.inertial.mass = 0.1;
    l.inertial.inertia = Mat3::Identity() * 1e-4;
    if (j == 2) l.collision.push_back(robot::CollisionShape::sphere(Vec3::Zero(), 0.001));
    bld.add_joint(jt, l);
  }
  const auto built = bld.build();
  ASSERT_TRUE(built.ok()) << built.error().message;
  const robot::RobotModel& probe = *built;
  const Vec3 apex(0.1, 0.2, 1.0), base_centre(0.3, 0.0, 0.0);
  std::vector<Vec3> outline;
  for (int i = 0; i < 48; ++i) {
    const double a = 2 * M_PI * i / 48;
    outline.push_back(base_centre + 0.25 * Vec3(std::cos(a), std::sin(a), 0));
  }
  PlanningScene scene;
  scene.add_sight_pyramid(apex, outline, "cone");
  CollisionChecker checker(probe, scene, 0.0);
  auto signed_inside = [&](const Vec3& p) {  // > 0 inside: the smallest distance to a face plane
    double d = p.z() - base_centre.z();
    for (int i = 0; i < 48; ++i) {
      const Vec3& a = outline[static_cast<size_t>(i)];
      const Vec3& b = outline[static_cast<size_t>((i + 1) % 48)];
      Vec3 n = (b - a).cross(apex - a).normalized();
      if (n.dot(base_centre - a) < 0) n = -n;
      d = std::min(d, n.dot(p - a));
    }
    return d;
  };
  Rng rng(3);
  int inside = 0, outside = 0;
  for (int n = 0; n < 4000; ++n) {
    const Vec3 p(rng.uniform(-0.2, 0.6), rng.uniform(-0.35, 0.35), rng.uniform(-0.1, 1.05));
    const double d = signed_inside(p);
    if (std::abs(d) < 0.003) continue;
    const bool hit = checker.check(vec({p.x(), p.y(), p.z()}));
    EXPECT_EQ(hit, d > 0) << p.transpose() << " d " << d;
    (d > 0 ? inside : outside)++;
  }
  EXPECT_GT(inside, 200);
  EXPECT_GT(outside, 1000);
}

TEST(JointPlanner, MarginLimbsAndSelfCollision) {
  // A sphere 3 cm beyond the gripper capsule's surface: free without margin, hit with a 5 cm margin.
  robot::KinematicsData kd;
  robot::forward_kinematics(gen3(), kLeft, kd);
  const Vec3 tcp = kd.world_T_tool.translation();
  const Vec3 out = kd.world_T_tool.linear() * Vec3::UnitX();  // sideways from the gripper's axis
  PlanningScene scene;
  Obstacle s;
  s.kind = Obstacle::Kind::kSphere;
  s.size = Vec3(0.02, 0, 0);
  s.pose.translation() = tcp + out * (0.045 + 0.03 + 0.02) + kd.world_T_tool.linear() * Vec3(0, 0, -0.05);
  s.name = "ball";
  scene.obstacles.push_back(s);
  std::string what;
  EXPECT_FALSE(in_collision(gen3(), scene, kLeft, 0.0, &what)) << what;
  EXPECT_TRUE(in_collision(gen3(), scene, kLeft, 0.05, &what));
  EXPECT_EQ(what, "ball");

  // The operator's forearm across the gripper (seed 003 §6): a cylinder between two tracked points.
  PlanningScene op;
  op.add_limb(tcp - Vec3(0.3, 0, 0), tcp + Vec3(0.3, 0, 0), 0.04, "operator left forearm");
  ASSERT_EQ(op.obstacles.back().kind, Obstacle::Kind::kCylinder);
  EXPECT_NEAR(op.obstacles.back().size.y(), 0.6, 1e-12);
  EXPECT_TRUE(in_collision(gen3(), op, kLeft, 0.0, &what));
  EXPECT_EQ(what, "operator left forearm");
  op.obstacles.clear();
  op.add_limb(tcp + Vec3(0, 0, 0.5), tcp + Vec3(0.3, 0, 0.5), 0.04, "operator upper arm");
  EXPECT_FALSE(in_collision(gen3(), op, kLeft, 0.0));

  // The camera arm (another Gen3 lite) as capsules: standing 5 cm beside ours in the same posture, its links
  // overlap ours; standing 2 m away, they do not.
  const robot::RobotModel near_arm = gen3().with_base(Iso3(Eigen::Translation3d(0.05, 0.0, 0.0)));
  const robot::RobotModel far_arm = gen3().with_base(Iso3(Eigen::Translation3d(2.0, 2.0, 0.0)));
  PlanningScene two;
  two.robots.push_back({&near_arm, kLeft});
  what.clear();
  EXPECT_TRUE(in_collision(gen3(), two, kLeft, 0.0, &what));
  EXPECT_EQ(what.rfind("gen3_lite:", 0), 0u) << what;
  two.robots[0].model = &far_arm;
  EXPECT_FALSE(in_collision(gen3(), two, kLeft, 0.0, &what)) << what;

  // Self-collision: the gripper folded back onto the base/shoulder (elbow fully bent).
  CollisionChecker self(gen3(), PlanningScene{}, 0.0);
  EXPECT_FALSE(self.self_pairs().empty());
  for (const auto& [i, j] : self.self_pairs()) EXPECT_GE(j - i, 2);
  EXPECT_FALSE(self.check(JointVector::Zero(6)));
  bool found = false;
  for (double q3 : {2.6, -2.6})
    for (double q5 : {2.5, -2.5, 0.0})
      if (self.check(vec({0, 0, q3, 0, q5, 0}), &what)) {
        found = true;
        EXPECT_EQ(what, "self");
      }
  EXPECT_TRUE(found);
}

TEST(JointPlanner, InvalidInputIsRejectedWithAReason) {
  const PlanningScene scene = table_scene();
  const std::vector<JointVector> goals = {kRight};
  PlannerParams params;
  std::vector<PlannedPath> all;
  PlannedPath best;
  auto expect_bad = [&](const PlanningScene& s, const JointVector& q0, std::span<const JointVector> g,
                        const PlannerParams& p) {
    const char* why = validate_input(gen3(), s, q0, g, p);
    EXPECT_NE(why, nullptr);
    if (why) {
      EXPECT_EQ(std::string(why).find('\n'), std::string::npos);
    }
    EXPECT_EQ(plan_to_goals(gen3(), s, q0, g, p, all, best), PlanResult::kInvalidInput);
  };
  EXPECT_EQ(validate_input(gen3(), scene, kLeft, goals, params), nullptr);
  expect_bad(scene, JointVector::Zero(5), goals, params);
  expect_bad(scene, vec({NAN, 0, 0, 0, 0, 0}), goals, params);
  expect_bad(scene, vec({3.0, 0, 0, 0, 0, 0}), goals, params);  // beyond joint 1's ±154°
  expect_bad(scene, kLeft, {}, params);
  const std::vector<JointVector> short_goal = {JointVector::Zero(4)};
  expect_bad(scene, kLeft, short_goal, params);
  PlannerParams p = params;
  p.time_limit_s = 0;
  expect_bad(scene, kLeft, goals, p);
  p = params;
  p.check_resolution_rad = -1;
  expect_bad(scene, kLeft, goals, p);
  p = params;
  p.margin_m = NAN;
  expect_bad(scene, kLeft, goals, p);
  PlanningScene s = scene;
  s.obstacles.push_back(box({0, 0, 0}, {0.1, 0, 0.1}, "flat"));
  expect_bad(s, kLeft, goals, params);
  s = scene;
  const std::vector<Vec3> tri = {{0, 0, 0}, {1, 0, 0}};
  s.add_sight_pyramid({0, 0, 1}, tri, "too few");
  expect_bad(s, kLeft, goals, params);
  s = scene;
  const std::vector<Vec3> flat = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  s.add_sight_pyramid({0.5, 0.5, 0}, flat, "coplanar");
  expect_bad(s, kLeft, goals, params);
  s = scene;
  s.robots.push_back({nullptr, JointVector::Zero(6)});
  expect_bad(s, kLeft, goals, params);
}
