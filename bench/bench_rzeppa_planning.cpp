// The offline planning of seed 004 (§5.2–5.3): the taught-arc identification (cellmate/planning/arc_identification.hpp)
// on the paper's arc, and one CLIK step of eq. (2) with the joint-limit task of eq. (21) on the lwr4
// (cellmate/planning/clik.hpp), with KDL's velocity solvers as the peer of the step.
// Names: "<Operation>/<robot or data>/<implementation>" (apps/cellmate/cmd_bench.cpp).
//   ArcFit/paper/ceres_geometric   identify_arc, default options (Ceres, geometric residual): 2039 taught
//                                          points (3 passes at 100 Hz, 0.5 mm noise, 0.5 mm tremor, 0.1 rad wobble)
//   ArcFit/paper/ceres_eq7         the same with eq. (7) as printed (SphereCost::kAlgebraic)
//   ClikStep/lwr4/cellmate                 clik_step: FK, Jacobian, J⁺ via LDLT of JJᵀ, the null-space term
//   ClikStep/lwr4/KDL_pinv                 KDL FK (ChainFkSolverPos_recursive) + ChainIkSolverVel_pinv (SVD), no
//                                          secondary task: the same pose error, q̇, Euler step
//   ClikStep/lwr4/KDL_pinv_nso             KDL FK + ChainIkSolverVel_pinv_nso (null space towards the range middles,
//                                          KDL's form of eq. (21))
// 64 states cycled (random in-limit q, a target a few cm / degrees away).
#include <benchmark/benchmark.h>

#include <vector>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>
#include <kdl/chainiksolvervel_pinv_nso.hpp>

#include "cellmate/core/rng.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/planning/arc_identification.hpp"
#include "cellmate/planning/clik.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kdl.hpp"
#include "cellmate/robot/kinematics.hpp"

namespace {

using namespace cellmate;
using namespace cellmate::planning;

planning::ArcTeaching paper_teaching(SphereCost cost) {
  TeachingSimulation s;  // defaults: seed 004 L393's S and R; ±0.85 rad
  s.plane_normal = Vec3(0.3, -0.2, 0.93).normalized();
  s.p_direction = Vec3(0.5, 0.5, 0.2);
  ArcTeaching t = simulate_teaching(s);
  t.options.noise_sigma_m = 0.001;
  t.options.sphere_cost = cost;
  return t;
}

void arc_fit(benchmark::State& st, SphereCost cost) {
  const ArcTeaching t = paper_teaching(cost);
  for (auto _ : st) {
    ArcIdentification a = identify_arc(t);
    benchmark::DoNotOptimize(a.radius_m);
  }
  st.counters["points"] = static_cast<double>(t.B_t_E.size());
}

struct ClikFixture {
  ClikFixture() : model(*robot::builtin_robot("lwr4")), chain(robot::to_kdl_chain(model)) {
    Rng rng(4);
    for (int i = 0; i < 64; ++i) {
      JointVector q(7);
      for (int j = 0; j < 7; ++j) q[j] = 0.8 * rng.uniform(model.joint(j).limits.lower, model.joint(j).limits.upper);
      qs.push_back(q);
      targets.push_back(robot::tool_pose(model, q) *
                        pose_from_xyz_rpy(Vec3(rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), 0.0),
                                          Vec3(0.0, 0.0, rng.uniform(-0.05, 0.05))));
    }
  }
  robot::RobotModel model;
  KDL::Chain chain;
  std::vector<JointVector> qs;
  std::vector<Iso3> targets;
};
ClikFixture& fixture() {
  static ClikFixture f;
  return f;
}

void clik_cellmate(benchmark::State& st) {
  ClikFixture& f = fixture();
  const ClikModel m = *make_clik(f.model, ClikParams{});
  ClikData d = make_clik_data(m, f.qs[0]);
  std::size_t i = 0;
  for (auto _ : st) {
    const std::size_t k = i++ & 63;
    d.q = f.qs[k];
    benchmark::DoNotOptimize(clik_step(m, f.targets[k], d));
    benchmark::DoNotOptimize(d.q);
  }
}

void clik_kdl(benchmark::State& st, bool nso) {
  ClikFixture& f = fixture();
  KDL::ChainFkSolverPos_recursive fk(f.chain);
  KDL::ChainIkSolverVel_pinv pinv(f.chain);
  KDL::JntArray opt(7), weights(7);
  for (int j = 0; j < 7; ++j) {
    opt(j) = 0.5 * (f.model.joint(j).limits.lower + f.model.joint(j).limits.upper);
    weights(j) = 1.0;
  }
  KDL::ChainIkSolverVel_pinv_nso pinv_nso(f.chain, opt, weights);
  KDL::JntArray q(7), qd(7);
  KDL::Frame pose;
  std::size_t i = 0;
  for (auto _ : st) {
    const std::size_t k = i++ & 63;
    for (int j = 0; j < 7; ++j) q(j) = f.qs[k][j];
    fk.JntToCart(q, pose);
    const Iso3& T = f.targets[k];
    const KDL::Frame target(
        KDL::Rotation(T(0, 0), T(0, 1), T(0, 2), T(1, 0), T(1, 1), T(1, 2), T(2, 0), T(2, 1), T(2, 2)),
        KDL::Vector(T(0, 3), T(1, 3), T(2, 3)));
    const KDL::Twist e = KDL::diff(pose, target);  // [t* − t; rotation vector] in the base frame
    if (nso)
      pinv_nso.CartToJnt(q, e, qd);
    else
      pinv.CartToJnt(q, e, qd);
    for (int j = 0; j < 7; ++j) q(j) += 0.02 * qd(j);
    benchmark::DoNotOptimize(q.data);
  }
}

BENCHMARK_CAPTURE(arc_fit, geometric, SphereCost::kGeometric)
    ->Name("ArcFit/paper/ceres_geometric")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(arc_fit, eq7, SphereCost::kAlgebraic)->Name("ArcFit/paper/ceres_eq7")->Unit(benchmark::kMillisecond);
BENCHMARK(clik_cellmate)->Name("ClikStep/lwr4/cellmate");
BENCHMARK_CAPTURE(clik_kdl, pinv, false)->Name("ClikStep/lwr4/KDL_pinv");
BENCHMARK_CAPTURE(clik_kdl, pinv_nso, true)->Name("ClikStep/lwr4/KDL_pinv_nso");

}  // namespace
