// The camera arm's move to a new view (seed 003 §6, block 2 of Fig. 2) planned like occlusion_pick's cell plans
// it (OcclusionPickCell::plan_camera_move): the camera arm (a Gen3 lite beside the worker, bases as in
// scenarios/occlusion_pick_*.yaml) among the table, the worker arm held at its posture and the operator's arm
// cylinders. A goal whose straight joint move sweeps through the worker gets a detour that is collision-free at
// a resolution 10× finer than the planner's; a goal with the operator's forearm on it is refused with its name
// (the cell then tries the next view).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "cellmate/planning/joint_planner.hpp"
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

struct Cell {
  robot::RobotModel worker, camera;
  PlanningScene scene;
};

// Worker at the origin of the table top, camera arm at (0.4, 0.4) (scenarios/occlusion_pick_5.yaml), the worker
// leaning towards the camera arm's side (its forearm over y ≈ 0.2–0.3).
Cell make_cell(const JointVector& q_worker) {
  Cell c{robot::builtin_robot("gen3_lite")->with_base(Iso3(Eigen::Translation3d(0.0, 0.0, 0.75))),
         robot::builtin_robot("gen3_lite")->with_base(Iso3(Eigen::Translation3d(0.4, 0.4, 0.75))),
         {}};
  Obstacle table;
  table.kind = Obstacle::Kind::kBox;
  table.pose.translation() = Vec3(0.4, 0.0, 0.375);
  table.size = Vec3(1.2, 1.1, 0.75);
  table.name = "table";
  c.scene.obstacles.push_back(table);
  c.scene.robots.push_back({&c.worker, q_worker});
  return c;
}

const char* straight_hit(const Cell& c, const JointVector& a, const JointVector& b, std::string& what) {
  CollisionChecker checker(c.camera, c.scene, 0.0);
  for (int i = 0; i <= 400; ++i)
    if (checker.check(a + (b - a) * (i / 400.0), &what)) return what.c_str();
  return nullptr;
}

}  // namespace

TEST(CameraMove, DetourAroundTheHeldWorkerArmAndRefusedWhereTheOperatorIs) {
  const JointVector q_worker = vec({1.0, 0.6, 1.9, 0.0, 0.7, 0.0});
  Cell c = make_cell(q_worker);
  const JointVector q_cam = JointVector::Zero(6);  // upright, the scenarios' initial posture
  // A candidate view posture whose straight move from upright passes through the worker: searched among camera
  // postures leaning over the table towards the worker (a fixed, deterministic list).
  JointVector goal;
  std::string what;
  bool found = false;
  for (double q1 = -2.6; q1 <= 2.61 && !found; q1 += 0.4)
    for (double q2 : {-1.2, -0.6, 0.6, 1.2})
      for (double q3 : {-1.8, -1.0, 1.0, 1.8}) {
        if (found) break;
        const JointVector g = vec({q1, q2, q3, 0.0, 0.8, 0.0});
        if (in_collision(c.camera, c.scene, g, 0.01)) continue;
        std::string hit;
        if (straight_hit(c, q_cam, g, hit) && hit.rfind("gen3_lite:", 0) == 0) goal = g, what = hit, found = true;
      }
  ASSERT_TRUE(found) << "no candidate goal whose straight move hits the worker arm";

  PlannerParams pp;
  pp.margin_m = 0.01;  // the cell's planning_margin_m
  std::vector<PlannedPath> all;
  PlannedPath best;
  const std::vector<JointVector> goals = {goal};
  ASSERT_EQ(plan_to_goals(c.camera, c.scene, q_cam, goals, pp, all, best), PlanResult::kOk) << best.blocked_by;
  ASSERT_GE(best.waypoints.size(), 3u);  // not the straight line
  EXPECT_EQ(best.waypoints.front(), q_cam);
  EXPECT_EQ(best.waypoints.back(), goal);
  CollisionChecker checker(c.camera, c.scene, 0.0);
  int checked = 0;
  for (std::size_t k = 1; k < best.waypoints.size(); ++k) {
    const JointVector& a = best.waypoints[k - 1];
    const JointVector& b = best.waypoints[k];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.002)));
    for (int i = 0; i <= n; ++i, ++checked) {
      std::string hit;
      EXPECT_FALSE(checker.check(a + (b - a) * (double(i) / n), &hit)) << "segment " << k << " hits " << hit;
    }
  }
  EXPECT_GT(checked, 200);

  // The operator's forearm (seed 003 §6's cylinder, the cell's 6 cm radius) through the goal's wrist: the goal is
  // refused and named, so the cell moves on to its next candidate view instead of driving the camera into it.
  robot::KinematicsData kd;
  robot::forward_kinematics(c.camera, goal, kd);
  const Vec3 wrist = kd.world_T_link[5].translation();
  c.scene.add_limb(wrist - Vec3(0.25, 0, 0), wrist + Vec3(0.25, 0, 0), 0.06, "operator_forearm_left");
  all.clear();
  EXPECT_EQ(plan_to_goals(c.camera, c.scene, q_cam, goals, pp, all, best), PlanResult::kGoalsInCollision);
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].blocked_by, "operator_forearm_left");
}
