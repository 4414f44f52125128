// The jerk-limited online trajectory generator (cellmate/control/otg.hpp, issue 22 §3): one 7-DOF update() that
// recomputes the trajectory (every input differs from the previous one) from a random state, time-synchronised.
// Ruckig publishes about 9 µs mean and 78 µs worst case for 7 DOF on a desktop i7 (Berscheid & Kröger, RSS 2021,
// as quoted in issue 22 §3); Reflexxes Type IV about 39 µs. Figures of this machine: docs/otg.md.
// Names: "<Operation>/<robot>/<implementation>" (see apps/cellmate/cmd_bench.cpp).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "cellmate/control/otg.hpp"
#include "cellmate/core/rng.hpp"

namespace {

using namespace cellmate;
using namespace cellmate::control;

/// 1024 random 7-DOF inputs, the ranges of tests/control/test_otg.cpp (V ∈ [0.1, 3], A ∈ [0.1, 10], J ∈ [1, 200],
/// p ∈ [−3, 3], v0 ∈ ±1.2 V, a0 ∈ ±1.2 A, v_f ∈ ±V), cycled through.
struct OtgFixture {
  OtgFixture() {
    Rng rng(2206);
    for (int i = 0; i < 1024; ++i) {
      OtgInput in = OtgInput::make(7, 1, 1, 1);
      for (int d = 0; d < 7; ++d) {
        const double V = rng.uniform(0.1, 3.0), A = rng.uniform(0.1, 10.0), J = rng.uniform(1.0, 200.0);
        in.max_velocity[d] = V, in.max_acceleration[d] = A, in.max_jerk[d] = J;
        in.current_position[d] = rng.uniform(-3, 3), in.target_position[d] = rng.uniform(-3, 3);
        in.current_velocity[d] = rng.uniform(-1.2, 1.2) * V;
        in.current_acceleration[d] = rng.uniform(-1.2, 1.2) * A;
        in.target_velocity[d] = rng.uniform(-1.0, 1.0) * V;
      }
      inputs.push_back(in);
    }
  }
  std::vector<OtgInput> inputs;
};

OtgFixture& fixture() {
  static OtgFixture f;
  return f;
}

void otg_update(benchmark::State& st) {
  OtgFixture& f = fixture();
  Otg otg(7, 1e-3);
  OtgOutput out;
  size_t i = 0;
  for (auto _ : st) {
    otg.update(f.inputs[i++ & 1023], out);
    benchmark::DoNotOptimize(out.new_position);
  }
}

/// Per-call wall-clock latency (steady_clock, ~20 ns overhead): counters mean_ns, median_ns, p99_ns, p999_ns, max_ns
/// (max_ns includes whatever preempted the process on a shared machine), then worst_input_ns (below).
void otg_update_latency(benchmark::State& st) {
  OtgFixture& f = fixture();
  Otg otg(7, 1e-3);
  OtgOutput out;
  std::vector<double> ns;
  ns.reserve(1 << 20);
  size_t i = 0;
  for (auto _ : st) {
    const auto t0 = std::chrono::steady_clock::now();
    otg.update(f.inputs[i++ & 1023], out);
    benchmark::DoNotOptimize(out.new_position);
    const auto t1 = std::chrono::steady_clock::now();
    if (ns.size() < ns.capacity()) ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  if (ns.empty()) return;
  double sum = 0;
  for (double x : ns) sum += x;
  std::sort(ns.begin(), ns.end());
  st.counters["mean_ns"] = sum / double(ns.size());
  st.counters["median_ns"] = ns[ns.size() / 2];
  st.counters["p99_ns"] = ns[std::min(ns.size() - 1, ns.size() * 99 / 100)];
  st.counters["max_ns"] = ns.back();
  st.counters["p999_ns"] = ns[std::min(ns.size() - 1, ns.size() * 999 / 1000)];
  // The worst input, with the machine's preemptions filtered out: for each of the 1024 inputs the least of 9
  // timed recalculations (reset() forces one), then the largest of those over the inputs.
  double worst = 0, sum_min = 0;
  for (const OtgInput& in : f.inputs) {
    double best = 1e300;
    for (int r = 0; r < 9; ++r) {
      otg.reset();
      const auto t0 = std::chrono::steady_clock::now();
      otg.update(in, out);
      benchmark::DoNotOptimize(out.new_position);
      const auto t1 = std::chrono::steady_clock::now();
      best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count());
    }
    worst = std::max(worst, best);
    sum_min += best;
  }
  st.counters["worst_input_ns"] = worst;
  st.counters["mean_of_min_ns"] = sum_min / double(f.inputs.size());
}

BENCHMARK(otg_update)->Name("OtgUpdate7Dof/random/cellmate");
BENCHMARK(otg_update_latency)->Name("OtgUpdate7DofLatency/random/cellmate");

}  // namespace
