// The self-tuning Cartesian impedance controller's step() (seed 000 §3.3) for the Panda, including its model
// terms (FK, Jacobian, C(q,q̇)q̇, g(q)), and the same controller step with KDL computing those terms (the peer,
// measured in the same run). Target for cellmate: ≤ 10 µs median (issue 5 §8; the loop has 1 ms).
// Names: "<Operation>/<robot>/<implementation>" (see apps/cellmate/cmd_bench.cpp).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "cellmate/control/cartesian_impedance.hpp"
#include "cellmate/control/kdl_terms.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kinematics.hpp"

namespace {

using namespace cellmate;
using namespace cellmate::control;

/// 64 random in-limit states with a desired pose a few cm / degrees away and a random motion vector, cycled
/// through so that no branch predictor or cache learns a single input.
struct ControlFixture {
  ControlFixture() : model(*robot::builtin_robot("panda")) {
    Rng rng(42);
    for (int i = 0; i < 64; ++i) {
      CartesianImpedance::Input in;
      in.q.resize(model.dof());
      in.dq.resize(model.dof());
      for (int j = 0; j < model.dof(); ++j) {
        const double lo = std::max(model.joint(j).limits.lower, -2.5);
        const double hi = std::min(model.joint(j).limits.upper, 2.5);
        in.q[j] = rng.uniform(lo, hi);
        in.dq[j] = rng.uniform(-0.5, 0.5);
      }
      in.desired_pose = robot::tool_pose(model, in.q) *
                        pose_from_xyz_rpy(Vec3(rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), 0.0),
                                          Vec3(0.0, 0.0, rng.uniform(-0.05, 0.05)));
      in.motion_vector = Vec3(rng.normal(), rng.normal(), rng.normal()).normalized();
      inputs.push_back(in);
    }
  }
  robot::RobotModel model;
  std::vector<CartesianImpedance::Input> inputs;
};

ControlFixture& fixture() {
  static ControlFixture f;
  return f;
}

void impedance_cellmate(benchmark::State& st) {
  ControlFixture& f = fixture();
  CartesianImpedance c(f.model);
  CartesianImpedance::Output out;
  size_t i = 0;
  for (auto _ : st) {
    c.step(f.inputs[i++ & 63], out);
    benchmark::DoNotOptimize(out.tau);
  }
}

void impedance_kdl(benchmark::State& st) {
  ControlFixture& f = fixture();
  CartesianImpedance c(f.model);
  KdlModelTerms kdl(f.model);
  CartesianImpedance::Output out;
  ModelTerms terms;
  size_t i = 0;
  for (auto _ : st) {
    const CartesianImpedance::Input& in = f.inputs[i++ & 63];
    kdl.compute(in.q, in.dq, terms);
    c.step(in, terms, out);
    benchmark::DoNotOptimize(out.tau);
  }
}

/// Per-call wall-clock latency of the cellmate step (each call timed with steady_clock, ~20 ns overhead):
/// counters median_ns, p99_ns and max_ns, since the target is stated as a median of single calls.
void impedance_cellmate_latency(benchmark::State& st) {
  ControlFixture& f = fixture();
  CartesianImpedance c(f.model);
  CartesianImpedance::Output out;
  std::vector<double> ns;
  ns.reserve(1 << 20);
  size_t i = 0;
  for (auto _ : st) {
    const auto t0 = std::chrono::steady_clock::now();
    c.step(f.inputs[i++ & 63], out);
    benchmark::DoNotOptimize(out.tau);
    const auto t1 = std::chrono::steady_clock::now();
    if (ns.size() < ns.capacity()) ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  if (ns.empty()) return;
  std::sort(ns.begin(), ns.end());
  st.counters["median_ns"] = ns[ns.size() / 2];
  st.counters["p99_ns"] = ns[std::min(ns.size() - 1, ns.size() * 99 / 100)];
  st.counters["max_ns"] = ns.back();
}

BENCHMARK(impedance_cellmate)->Name("ImpedanceControlStep/panda/cellmate");
BENCHMARK(impedance_kdl)->Name("ImpedanceControlStep/panda/KDL");
BENCHMARK(impedance_cellmate_latency)->Name("ImpedanceControlStepLatency/panda/cellmate");

}  // namespace
