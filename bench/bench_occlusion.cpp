// Seed 003 §5/§7: the occlusion distance of IK postures and the planner's collision check.
// Names: "<Operation>/gen3_lite/<implementation>" (see apps/cellmate/cmd_bench.cpp).
//  - Occlusion8x3: occlusion_distance for 8 postures (seed 003 Tables 5 and 6) × 3 sight lines (§8.2's two
//    objects and the cube to pick), one iteration = all 8 postures.
//  - InCollision: one posture against a cell (table, box, two operator limbs, two sight pyramids, self-collision):
//    "checker" reuses a CollisionChecker (what the planner does), "build+check" is the in_collision() convenience.
//  - PlanToGoals: RRT-Connect + simplification around a box (one goal).
#include <benchmark/benchmark.h>

#include <vector>

#include "cellmate/planning/joint_planner.hpp"
#include "cellmate/planning/occlusion.hpp"
#include "cellmate/robot/builtin.hpp"

namespace {

using namespace cellmate;
using namespace cellmate::planning;

JointVector vec(std::initializer_list<double> v) {
  JointVector q(static_cast<int>(v.size()));
  int i = 0;
  for (double x : v) q[i++] = x;
  return q;
}

struct OcclusionFixture {
  robot::RobotModel model = *robot::builtin_robot("gen3_lite");
  std::vector<JointVector> postures = {
      // seed 003, Table 5 (example 1) solutions 4-9 and Table 6 (example 2) solutions 7-8
      vec({1.544, 0.979, 1.900, 2.425, -0.982, 2.021}),  vec({0.993, 1.001, 1.502, 0.005, 0.496, -1.499}),
      vec({-1.151, 0.665, 1.895, -2.313, 1.140, 2.383}), vec({-1.098, -0.921, -1.885, -0.891, -1.029, 1.734}),
      vec({0.160, 0.910, 1.609, -0.970, 0.010, 0.183}),  vec({-0.145, -0.735, -1.786, -1.382, -1.718, 1.049}),
      vec({0.166, -1.131, 1.021, 1.508, 0.732, 1.530}),  vec({0.166, -2.091, -1.045, 1.527, 1.837, 1.472})};
  std::vector<Segment> lines;
  PlanningScene scene;
  OcclusionFixture() {
    const Vec3 camera(0.32, 0, 1.3);
    for (const Vec3& z : {Vec3(0.25, 0.15, -0.002), Vec3(0.25, -0.15, -0.002), Vec3(0.503, 0.122, -0.002)})
      sight_lines(camera, z, {}, 0.06, lines);
    Obstacle table;
    table.kind = Obstacle::Kind::kBox;
    table.pose.translation() = Vec3(0, 0, -0.05);
    table.size = Vec3(2, 2, 0.1);
    table.name = "table";
    scene.obstacles.push_back(table);
    Obstacle box = table;
    box.pose.translation() = Vec3(0.42, 0, 0.2);
    box.size = Vec3(0.12, 0.12, 0.4);
    box.name = "box";
    scene.obstacles.push_back(box);
    scene.add_limb({0.7, 0.3, 0.4}, {0.5, 0.25, 0.25}, 0.05, "operator upper arm");
    scene.add_limb({0.5, 0.25, 0.25}, {0.35, 0.3, 0.1}, 0.04, "operator forearm");
    for (const Vec3& z : {Vec3(0.25, 0.15, 0.0), Vec3(0.25, -0.15, 0.0)}) {
      const std::vector<Vec3> outline = {z + Vec3(-0.015, -0.015, 0), z + Vec3(0.015, -0.015, 0),
                                         z + Vec3(0.015, 0.015, 0), z + Vec3(-0.015, 0.015, 0)};
      scene.add_sight_pyramid(camera, outline, "sight");
    }
  }
};

OcclusionFixture& fixture() {
  static OcclusionFixture f;
  return f;
}

void occlusion_8x3(benchmark::State& st) {
  OcclusionFixture& f = fixture();
  for (auto _ : st) {
    for (const JointVector& q : f.postures) {
      const OcclusionResult r = occlusion_distance(f.model, q, f.lines);
      benchmark::DoNotOptimize(r.min_distance);
    }
  }
}

void in_collision_checker(benchmark::State& st) {
  OcclusionFixture& f = fixture();
  const CollisionChecker checker(f.model, f.scene, 0.0);
  size_t i = 0;
  for (auto _ : st) {
    const bool hit = checker.check(f.postures[i++ & 7]);
    benchmark::DoNotOptimize(hit);
  }
}

void in_collision_build(benchmark::State& st) {
  OcclusionFixture& f = fixture();
  size_t i = 0;
  for (auto _ : st) {
    const bool hit = in_collision(f.model, f.scene, f.postures[i++ & 7], 0.0);
    benchmark::DoNotOptimize(hit);
  }
}

void plan_box(benchmark::State& st) {
  OcclusionFixture& f = fixture();
  PlanningScene scene;
  scene.obstacles = {f.scene.obstacles[0], f.scene.obstacles[1]};
  const JointVector start = vec({0.7, -0.7, 1.6, 1.57, 0.9, 1.57});
  const std::vector<JointVector> goals = {vec({-0.7, -0.7, 1.6, 1.57, 0.9, 1.57})};
  PlannerParams params;
  std::vector<PlannedPath> all;
  PlannedPath best;
  for (auto _ : st) {
    const PlanResult r = plan_to_goals(f.model, scene, start, goals, params, all, best);
    benchmark::DoNotOptimize(r);
  }
}

BENCHMARK(occlusion_8x3)->Name("Occlusion8x3/gen3_lite/cellmate");
BENCHMARK(in_collision_checker)->Name("InCollision/gen3_lite/checker");
BENCHMARK(in_collision_build)->Name("InCollision/gen3_lite/build+check");
BENCHMARK(plan_box)->Name("PlanToGoals/gen3_lite/cellmate")->Unit(benchmark::kMillisecond);

}  // namespace
