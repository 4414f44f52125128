// Speed and separation monitoring (cellmate/safety/ssm.hpp, fuzzy_risk.hpp), seed 001 P03/P08: the closest pair of
// eq. (8) for 20 000 human points against 30 robot spheres (target ≤ 2 ms, issue 21 §6) with the definition's double
// loop and a nanoflann k-d tree (built over the cloud, as every new frame needs, then one nearest-neighbour query per
// sphere) as the peers; one evaluation of the fuzzy α (target ≤ 5 µs) from the table step() uses and from the fuzzylite
// engine itself; k(d) plus one time-scaling step (eqs. (15)–(20)); and one whole SsmMonitor step (FK, spheres,
// closest pair, ṗ_R, speeds, α, S, k) for the SIA5F. Numbers: docs/safety_ssm.md.
// Names: "<Operation>/<case>/<implementation>" (apps/cellmate/cmd_bench.cpp).
#include <benchmark/benchmark.h>

#include <cmath>
#include <limits>
#include <vector>

#if __has_include(<nanoflann.hpp>)
#include <nanoflann.hpp>
#define CELLMATE_BENCH_NANOFLANN 1
#endif

#include "cellmate/core/rng.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/safety/fuzzy_risk.hpp"
#include "cellmate/safety/ssm.hpp"

namespace {

using namespace cellmate;
using namespace cellmate::safety;

// A person-sized cloud (0.5 × 0.4 × 1.8 m box, 20 000 points, shuffled: no order to exploit) 0.8 m in front of the
// robot's base, and the Panda's 29 spheres (capsule dummy frames every 0.10 m, ssm.hpp) plus one for a held tool
// on the flange: 30 spheres, at a fixed posture.
struct Scene {
  Scene() : model(*robot::builtin_robot("panda")) {
    std::vector<RobotSphere> s = *build_robot_spheres(model);
    s.push_back({model.dof(), Vec3(0, 0, 0.15), 0.06});
    spheres = WorldSpheres(s);
    JointVector q(model.dof());
    q << 0.3, -0.4, 0.1, -2.0, 0.0, 1.8, 0.7;
    robot::forward_kinematics(model, q, kd);
    spheres.update(kd);
    Rng rng(5);
    points.resize(20000);
    for (Vec3& p : points) p = Vec3(0.8 + rng.uniform(-0.25, 0.25), rng.uniform(-0.2, 0.2), rng.uniform(0.0, 1.8));
  }
  robot::RobotModel model;
  robot::KinematicsData kd;
  WorldSpheres spheres;
  std::vector<Vec3> points;
};

Scene& scene() {
  static Scene s;
  return s;
}

void closest_pair_cellmate(benchmark::State& st) {
  Scene& s = scene();
  ClosestPair cp;
  for (auto _ : st) {
    closest_pair(s.points, s.spheres, cp);
    benchmark::DoNotOptimize(cp.distance_m);
  }
  st.counters["spheres"] = s.spheres.size();
  st.counters["points"] = double(s.points.size());
}

void closest_pair_definition(benchmark::State& st) {
  Scene& s = scene();
  ClosestPair cp;
  for (auto _ : st) {
    closest_pair_reference(s.points, s.spheres, cp);
    benchmark::DoNotOptimize(cp.distance_m);
  }
}

#ifdef CELLMATE_BENCH_NANOFLANN
/// The k-d tree alternative: nanoflann (libnanoflann-dev) over the frame's points, then the nearest point to every
/// sphere centre, d = min_j (‖P − c_j‖ − r_j) as in eq. (8). The tree must be rebuilt for every new cloud.
struct CloudAdaptor {
  const std::vector<Vec3>* pts;
  std::size_t kdtree_get_point_count() const { return pts->size(); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return (*pts)[i][int(d)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

void closest_pair_kdtree(benchmark::State& st) {
  Scene& s = scene();
  const CloudAdaptor cloud{&s.points};
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, CloudAdaptor>, CloudAdaptor, 3>;
  for (auto _ : st) {
    Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));  // builds the index
    double best = std::numeric_limits<double>::infinity();
    for (int j = 0; j < s.spheres.size(); ++j) {
      const double c[3] = {s.spheres.x()[j], s.spheres.y()[j], s.spheres.z()[j]};
      std::size_t idx = 0;
      double d2 = 0;
      nanoflann::KNNResultSet<double> rs(1);
      rs.init(&idx, &d2);
      tree.findNeighbors(rs, c, nanoflann::SearchParams());
      best = std::min(best, std::sqrt(d2) - s.spheres.r()[j]);
    }
    benchmark::DoNotOptimize(best);
  }
}
#endif

/// 256 inputs over the membership functions' bands and beyond, cycled.
struct FuzzyInputs {
  FuzzyInputs() {
    Rng rng(9);
    for (auto& in : v) in = {rng.uniform(-0.1, 0.2), rng.uniform(-0.1, 0.05), rng.uniform(25.0, 38.0)};
  }
  FuzzyRisk::Input v[256];
};

FuzzyRisk& fuzzy(FuzzyRuleBase rb) {
  static FuzzyRisk p03 = *FuzzyRisk::create({.rule_base = FuzzyRuleBase::kP03});
  static FuzzyRisk p08 = *FuzzyRisk::create({.rule_base = FuzzyRuleBase::kP08});
  return rb == FuzzyRuleBase::kP03 ? p03 : p08;
}

template <FuzzyRuleBase RB>
void alpha_table(benchmark::State& st) {
  static const FuzzyInputs in;
  const FuzzyRisk& f = fuzzy(RB);
  FuzzyRisk::Output out;
  std::size_t i = 0;
  for (auto _ : st) {
    f.step(in.v[i++ & 255], out);
    benchmark::DoNotOptimize(out.alpha);
  }
}

template <FuzzyRuleBase RB>
void alpha_engine(benchmark::State& st) {
  static const FuzzyInputs in;
  FuzzyRisk& f = fuzzy(RB);
  std::size_t i = 0;
  for (auto _ : st) benchmark::DoNotOptimize(f.evaluate_engine(in.v[i++ & 255]));
  st.counters["centroid_resolution"] = f.params().centroid_resolution;
}

/// k(d) for a distance sweeping through S … νS, then one PathTimeScaler step of a 7-joint quintic task.
void speed_factor_and_scaling(benchmark::State& st) {
  std::vector<QuinticPath::Waypoint> w;
  Rng rng(13);
  for (int i = 0; i < 6; ++i) {
    JointVector q(7), dq(7), ddq(7);
    for (int j = 0; j < 7; ++j)
      q[j] = rng.uniform(-1, 1), dq[j] = i == 0 || i == 5 ? 0.0 : rng.uniform(-0.5, 0.5), ddq[j] = 0.0;
    w.push_back({1.5 * i, q, dq, ddq});
  }
  PathTimeScaler scaler(*QuinticPath::create(w));
  PathTimeScaler::Output out;
  const SsmParams p;
  int h = 0;
  for (auto _ : st) {
    const double S = protective_distance_adaptive(p, 0.8, 1.2, 0.4).total_m;
    const double d = S * (0.9 + 1.2 * ((h++ & 1023) / 1023.0));
    scaler.step(speed_factor(d, S, p.nu * S, p.blend), out);
    if (out.reason == TimeScalingReason::kFinished) scaler.reset(0.0, out.k);
    benchmark::DoNotOptimize(out.q);
  }
}

/// One SsmMonitor step for the SIA5F (16 spheres) and the 20 000-point cloud: FK, sphere update, eq. (8), eq. (12),
/// eqs. (13)–(14), α (P08 table), eq. (2), k.
void monitor_step(benchmark::State& st) {
  Scene& s = scene();
  const robot::RobotModel sia = *robot::builtin_robot("sia5f");
  std::vector<SsmRobot> robots;
  robots.push_back({sia, *build_robot_spheres(sia)});
  SsmMonitor m = *SsmMonitor::create({}, std::move(robots));
  std::vector<double> temps(s.points.size(), 35.0);
  SsmMonitor::Input in;
  in.robots[0].q = JointVector::Zero(sia.dof());
  in.robots[0].dq = JointVector::Constant(sia.dof(), 0.3);
  in.robots[0].human.valid = true;
  in.robots[0].human.position_m = Vec3(0.6, 0, 1.0);
  in.robots[0].human.velocity_m_per_s = Vec3(-0.5, 0, 0);
  in.points = s.points;
  in.temperatures_C = temps;
  SsmMonitor::Output out;
  int h = 0;
  for (auto _ : st) {
    in.robots[0].q[1] = 0.001 * (h++ & 255);
    m.step(in, out);
    benchmark::DoNotOptimize(out.min_speed_factor);
  }
  st.counters["spheres"] = m.spheres(0).size();
}

BENCHMARK(closest_pair_cellmate)->Name("ClosestPair/20000pts_30spheres/cellmate")->Unit(benchmark::kMicrosecond);
BENCHMARK(closest_pair_definition)->Name("ClosestPair/20000pts_30spheres/definition")->Unit(benchmark::kMicrosecond);
#ifdef CELLMATE_BENCH_NANOFLANN
BENCHMARK(closest_pair_kdtree)->Name("ClosestPair/20000pts_30spheres/nanoflann_kdtree")->Unit(benchmark::kMicrosecond);
#endif
BENCHMARK(alpha_table<FuzzyRuleBase::kP03>)->Name("FuzzyAlpha/p03/cellmate");
BENCHMARK(alpha_engine<FuzzyRuleBase::kP03>)->Name("FuzzyAlpha/p03/fuzzylite");
BENCHMARK(alpha_table<FuzzyRuleBase::kP08>)->Name("FuzzyAlpha/p08/cellmate");
BENCHMARK(alpha_engine<FuzzyRuleBase::kP08>)->Name("FuzzyAlpha/p08/fuzzylite");
BENCHMARK(speed_factor_and_scaling)->Name("SpeedFactorAndTimeScaling/7dof/cellmate");
BENCHMARK(monitor_step)->Name("SsmMonitorStep/sia5f_20000pts/cellmate")->Unit(benchmark::kMicrosecond);

}  // namespace
