// Inverse kinematics of the Gen3 lite: the analytic all-solution IK (seed 003 §4) against KDL's numeric solvers
// (one solution from a random start) on the same 10 000 poses from FK of random joint vectors, in one run.
// Names: "<Operation>/<robot>/<implementation>" (apps/cellmate/cmd_bench.cpp); one KDL peer per row.
//   IK/gen3_lite/cellmate         analytic, all solutions      success = the generating q is among them (1e-6 rad)
//   IK/gen3_lite/KDL_LMA          ChainIkSolverPos_LMA         success = converged and FK within 1e-6 m / rad
//   IK_NR_JL/gen3_lite/KDL        ChainIkSolverPos_NR_JL       same
//   IK_cputime/gen3_lite/cellmate, IK_cputime/gen3_lite/KDL_LMA  the same two rows timed by the thread-CPU clock
//                                 instead (the clock of the earlier rounds; see below)
//   IK_multistart/gen3_lite/cellmate  solve_ik_multistart (33 starts), for reference: success = any solution
//   IK_ratio/gen3_lite/cellmate_vs_KDL_LMA  the two main rows' calls interleaved pose by pose (the order alternating),
//                                 so that both solvers see the same machine at the same moment: cellmate_us and
//                                 lma_us (medians), ratio = lma_us / cellmate_us (issue 6's target: >= 20), and
//                                 pose_ratio (median over the poses of the per-pose ratio)
//   IK_passes/gen3_lite/cellmate_vs_KDL_LMA  both solvers over all poses in each of 5 passes, per pose the least
//                                 time of each (see ik_passes): cellmate_us, lma_us, ratio, pose_ratio, cpu_ratio
//   IK_split/gen3_lite/cellmate   the analytic solve by phase (Gen3LiteIkProfile, steady_clock inside the solver):
//                                 polynomial_us, roots_us, back_us (Table 2 + Newton polish) medians; candidates
//                                 and newton_steps per call
// Every row runs exactly kPoses iterations, one per pose (Iterations(kPoses)), so all rows time the same 10 000
// poses (with Google Benchmark's min_time the slow KDL rows stopped after a few thousand of them).
// Counters: success (fraction), median_us / mean_us / p99_us (time of one call, one call per pose), solutions
// (per call, analytic), clock_us (the cost of one read pair of the clock the row uses, measured in the same run:
// included in each time, not subtracted), timed (calls timed).
// The clock: steady_clock (CLOCK_MONOTONIC, read in user space through the vDSO on kvm-clock) for the main rows,
// the same clock for every solver. The thread-CPU clock of the earlier rounds is a system call on this VM: measured
// ~1.3–1.5 µs per read pair against ~0.03 µs for steady_clock, a tenth of an analytic solve. Wall time also counts
// preemption by the other processes of the shared machine, which the median is robust to (a preempted call is
// rare and lands in the tail; mean and p99 are not robust and carry it).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <vector>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>

#include "cellmate/core/rng.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/ik/gen3_lite_ik.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kdl.hpp"
#include "cellmate/robot/kinematics.hpp"

namespace {

using namespace cellmate;

constexpr int kPoses = 10000;

double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

double steady_us() {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

enum class TimeBy { kSteady, kThreadCpu };

double now_us(TimeBy c) { return c == TimeBy::kSteady ? steady_us() : thread_cpu_us(); }

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

struct Fixture {
  Fixture() : model(*robot::builtin_robot("gen3_lite")), chain(robot::to_kdl_chain(model)), solver(model) {
    Rng rng(2022);
    for (int i = 0; i < kPoses; ++i) {
      JointVector q(6), start(6);
      for (int j = 0; j < 6; ++j) q[j] = rng.uniform(model.joint(j).limits.lower, model.joint(j).limits.upper);
      for (int j = 0; j < 6; ++j) start[j] = rng.uniform(model.joint(j).limits.lower, model.joint(j).limits.upper);
      q_true.push_back(q);
      targets.push_back(robot::tool_pose(model, q));
      kdl_targets.push_back(robot::to_kdl(targets.back()));
      kdl_starts.push_back(robot::to_kdl(start));
      starts.push_back(start);
    }
  }
  robot::RobotModel model;
  KDL::Chain chain;
  // The analytic solver prepared once for the model, as the KDL solvers below are constructed once for the chain.
  ik::Gen3LiteIk solver;
  std::vector<JointVector> q_true, starts;
  std::vector<Iso3> targets;
  std::vector<KDL::Frame> kdl_targets;
  std::vector<KDL::JntArray> kdl_starts;
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

bool reproduces(const robot::RobotModel& m, const JointVector& q, const Iso3& target, double tol) {
  const Vec6 e = pose_error(target, robot::tool_pose(m, q));
  return e.head<3>().norm() <= tol && e.tail<3>().norm() <= tol;
}

double wrapped_distance(const JointVector& a, const JointVector& b) {
  double d = 0.0;
  for (int j = 0; j < a.size(); ++j) d = std::max(d, std::abs(std::remainder(a[j] - b[j], 2.0 * M_PI)));
  return d;
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<long>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[static_cast<size_t>(k)];
}

/// Median of two back-to-back reads of clock `c`: what every timed call includes on top of its own time.
double clock_overhead_us(TimeBy c) {
  std::vector<double> d;
  d.reserve(1000);
  for (int i = 0; i < 1000; ++i) {
    const double a = now_us(c);
    d.push_back(now_us(c) - a);
  }
  return median(d);
}

void set_counters(benchmark::State& st, double ok, double calls, std::vector<double>& times, TimeBy c) {
  st.counters["success"] = calls > 0 ? ok / calls : 0.0;
  st.counters["median_us"] = median(times);
  st.counters["mean_us"] = mean(times);
  st.counters["p99_us"] = percentile(times, 0.99);
  st.counters["clock_us"] = clock_overhead_us(c);
  st.counters["timed"] = static_cast<double>(times.size());
}

void ik_analytic(benchmark::State& st, TimeBy clock) {
  Fixture& f = fixture();
  std::vector<ik::IkSolution> out;
  out.reserve(16);
  std::vector<double> times;
  times.reserve(kPoses);
  double ok = 0, calls = 0, sols = 0;
  size_t i = 0;
  for (auto _ : st) {
    const size_t k = i++ % kPoses;
    const double t0 = now_us(clock);
    f.solver.solve(f.targets[k], {}, out);
    const double t1 = now_us(clock);
    benchmark::DoNotOptimize(out.data());
    if (times.size() < kPoses) {  // first pass over the poses: record time and check success
      times.push_back(t1 - t0);
      calls += 1;
      sols += static_cast<double>(out.size());
      for (const ik::IkSolution& s : out)
        if (wrapped_distance(s.q, f.q_true[k]) <= 1e-6) {
          ok += 1;
          break;
        }
    }
  }
  set_counters(st, ok, calls, times, clock);
  st.counters["solutions"] = calls > 0 ? sols / calls : 0.0;
}

void ik_split(benchmark::State& st) {
  Fixture& f = fixture();
  std::vector<ik::IkSolution> out;
  out.reserve(16);
  std::vector<double> poly, roots, back;
  poly.reserve(kPoses), roots.reserve(kPoses), back.reserve(kPoses);
  double candidates = 0, steps = 0;
  size_t i = 0;
  for (auto _ : st) {
    const size_t k = i++ % kPoses;
    ik::Gen3LiteIkProfile p;
    f.solver.solve(f.targets[k], {}, out, &p);
    benchmark::DoNotOptimize(out.data());
    if (poly.size() < kPoses) {
      poly.push_back(p.polynomial_us), roots.push_back(p.roots_us), back.push_back(p.back_substitution_us);
      candidates += p.candidates, steps += p.newton_steps;
    }
  }
  const double n = static_cast<double>(std::max<size_t>(poly.size(), 1));
  st.counters["polynomial_us"] = median(poly);
  st.counters["roots_us"] = median(roots);
  st.counters["back_us"] = median(back);
  st.counters["back_mean_us"] = mean(back);
  st.counters["candidates"] = candidates / n;
  st.counters["newton_steps"] = steps / n;
}

template <class Solver>
void ik_kdl(benchmark::State& st, Solver& solver, TimeBy clock) {
  Fixture& f = fixture();
  KDL::JntArray q_out(6);
  std::vector<double> times;
  times.reserve(kPoses);
  double ok = 0, calls = 0;
  size_t i = 0;
  for (auto _ : st) {
    const size_t k = i++ % kPoses;
    const double t0 = now_us(clock);
    const int rc = solver.CartToJnt(f.kdl_starts[k], f.kdl_targets[k], q_out);
    const double t1 = now_us(clock);
    benchmark::DoNotOptimize(q_out.data);
    if (times.size() < kPoses) {
      times.push_back(t1 - t0);
      calls += 1;
      JointVector q(6);
      for (int j = 0; j < 6; ++j) q[j] = q_out(static_cast<unsigned>(j));
      if (rc >= 0 && reproduces(f.model, q, f.targets[k], 1e-6)) ok += 1;
    }
  }
  set_counters(st, ok, calls, times, clock);
}

KDL::ChainIkSolverPos_LMA make_lma(const KDL::Chain& chain);

void ik_kdl_lma(benchmark::State& st, TimeBy clock) {
  KDL::ChainIkSolverPos_LMA solver = make_lma(fixture().chain);
  ik_kdl(st, solver, clock);
}

KDL::ChainIkSolverPos_LMA make_lma(const KDL::Chain& chain) {
  // KDL's default weights are (1, 1, 1, 0.01, 0.01, 0.01) with eps 1e-5, which stops ~5e-4 rad off; unit weights
  // and eps 1e-10 (our residual tolerance) instead, 500 iterations as the default.
  Eigen::Matrix<double, 6, 1> weights = Eigen::Matrix<double, 6, 1>::Ones();
  return KDL::ChainIkSolverPos_LMA(chain, weights, 1e-10, 500, 1e-15);
}

// The two solvers of the ratio rows, each timed on one bench pose (steady clock).
struct RatioSolvers {
  explicit RatioSolvers(const Fixture& f) : fix(f), lma(make_lma(f.chain)) { out.reserve(16); }
  double time_us(bool analytic, size_t k) {
    const double t0 = steady_us();
    if (analytic) {
      fix.solver.solve(fix.targets[k], {}, out);
    } else {
      lma.CartToJnt(fix.kdl_starts[k], fix.kdl_targets[k], q_out);
    }
    const double t1 = steady_us();
    benchmark::DoNotOptimize(out.data());
    benchmark::DoNotOptimize(q_out.data);
    return t1 - t0;
  }
  const Fixture& fix;
  KDL::ChainIkSolverPos_LMA lma;
  KDL::JntArray q_out{6};
  std::vector<ik::IkSolution> out;
};

/// cellmate_us, lma_us (medians of the per-pose times), ratio = lma_us / cellmate_us, pose_ratio (median of the
/// per-pose ratios).
void set_ratio_counters(benchmark::State& st, const std::vector<double>& ta, const std::vector<double>& tl) {
  std::vector<double> ratio(ta.size());
  for (size_t k = 0; k < ta.size(); ++k) ratio[k] = tl[k] / ta[k];
  const double ma = median(ta), ml = median(tl);
  st.counters["cellmate_us"] = ma;
  st.counters["lma_us"] = ml;
  st.counters["ratio"] = ma > 0 ? ml / ma : 0.0;
  st.counters["pose_ratio"] = median(ratio);
}

// Both solvers on the same pose one after the other (which one first alternates with the pose), steady clock: a
// load change on the shared machine between two rows cannot move the ratio.
void ik_ratio(benchmark::State& st) {
  RatioSolvers solvers(fixture());
  std::vector<double> ta, tl;
  ta.reserve(kPoses), tl.reserve(kPoses);
  size_t i = 0;
  for (auto _ : st) {
    const size_t k = i++ % kPoses;
    double a = 0.0, l = 0.0;
    for (int w = 0; w < 2; ++w) {
      const bool analytic = (w == 0) == (k % 2 == 0);
      (analytic ? a : l) = solvers.time_us(analytic, k);
    }
    if (ta.size() < kPoses) ta.push_back(a), tl.push_back(l);
  }
  set_ratio_counters(st, ta, tl);
}

// Per pose the least of kPasses timings of each solver, both solvers over all poses in every pass (each pass runs
// the 10 000 analytic calls in a row, then the 10 000 LMA calls in a row, or the other way round, alternating): the
// rows' tight loops, but a preemption or a slow second of the shared machine now lands in one pass of one pose and
// is dropped by the minimum, where in the rows it moved the median of whichever solver ran then. Both solvers are
// deterministic (the same start per pose), so the minimum is their cost on a quiet core, caches as warm as one call
// per pose leaves them. cellmate_us, lma_us: medians over the poses of the per-pose minima; ratio = lma_us /
// cellmate_us; pose_ratio: median of the per-pose ratios of the minima; cpu_ratio: the two solvers' thread-CPU time
// per call (the clock read once per pass of 10 000 calls, so its cost is negligible), the least over the passes —
// a ratio of means, which the slowest poses weigh in.
void ik_passes(benchmark::State& st) {
  constexpr int kPasses = 5;
  RatioSolvers solvers(fixture());
  std::vector<double> ta(kPoses, 1e300), tl(kPoses, 1e300);
  double cpu_a = 1e300, cpu_l = 1e300;
  for (auto _ : st) {
    for (int pass = 0; pass < kPasses; ++pass) {
      for (int w = 0; w < 2; ++w) {
        const bool analytic = (w == 0) == (pass % 2 == 0);
        const double c0 = thread_cpu_us();
        for (size_t k = 0; k < static_cast<size_t>(kPoses); ++k) {
          double& best = analytic ? ta[k] : tl[k];
          best = std::min(best, solvers.time_us(analytic, k));
        }
        const double per_call = (thread_cpu_us() - c0) / kPoses;
        double& cpu = analytic ? cpu_a : cpu_l;
        cpu = std::min(cpu, per_call);
      }
    }
  }
  set_ratio_counters(st, ta, tl);
  st.counters["cellmate_cpu_mean_us"] = cpu_a;
  st.counters["lma_cpu_mean_us"] = cpu_l;
  st.counters["cpu_ratio"] = cpu_a > 0 ? cpu_l / cpu_a : 0.0;
}

void ik_kdl_nr_jl(benchmark::State& st) {
  Fixture& f = fixture();
  KDL::JntArray lo(6), hi(6);
  for (int j = 0; j < 6; ++j) {
    lo(static_cast<unsigned>(j)) = f.model.joint(j).limits.lower;
    hi(static_cast<unsigned>(j)) = f.model.joint(j).limits.upper;
  }
  KDL::ChainFkSolverPos_recursive fk(f.chain);
  KDL::ChainIkSolverVel_pinv vel(f.chain);
  KDL::ChainIkSolverPos_NR_JL solver(f.chain, lo, hi, fk, vel, 100, 1e-10);  // KDL's 100 iterations, eps 1e-10
  ik_kdl(st, solver, TimeBy::kSteady);
}

void ik_multistart(benchmark::State& st) {
  Fixture& f = fixture();
  std::vector<ik::IkSolution> out;
  std::vector<double> times;
  double ok = 0, calls = 0;
  const ik::NumericIkParams p;
  size_t i = 0;
  for (auto _ : st) {
    const size_t k = i++ % kPoses;
    const double t0 = steady_us();
    ik::solve_ik_multistart(f.model, f.targets[k], f.starts[k], p, out);
    const double t1 = steady_us();
    benchmark::DoNotOptimize(out.data());
    if (times.size() < kPoses) {
      times.push_back(t1 - t0);
      calls += 1;
      if (!out.empty()) ok += 1;
    }
  }
  set_counters(st, ok, calls, times, TimeBy::kSteady);
}

void ik_analytic_steady(benchmark::State& st) { ik_analytic(st, TimeBy::kSteady); }
void ik_analytic_cpu(benchmark::State& st) { ik_analytic(st, TimeBy::kThreadCpu); }
void ik_kdl_lma_steady(benchmark::State& st) { ik_kdl_lma(st, TimeBy::kSteady); }
void ik_kdl_lma_cpu(benchmark::State& st) { ik_kdl_lma(st, TimeBy::kThreadCpu); }

BENCHMARK(ik_analytic_steady)->Name("IK/gen3_lite/cellmate")->Unit(benchmark::kMicrosecond)->Iterations(kPoses);
BENCHMARK(ik_ratio)->Name("IK_ratio/gen3_lite/cellmate_vs_KDL_LMA")->Unit(benchmark::kMicrosecond)->Iterations(kPoses);
BENCHMARK(ik_passes)->Name("IK_passes/gen3_lite/cellmate_vs_KDL_LMA")->Unit(benchmark::kMicrosecond)->Iterations(1);
BENCHMARK(ik_split)->Name("IK_split/gen3_lite/cellmate")->Unit(benchmark::kMicrosecond)->Iterations(kPoses);
BENCHMARK(ik_kdl_lma_steady)->Name("IK/gen3_lite/KDL_LMA")->Unit(benchmark::kMicrosecond)->Iterations(kPoses);
BENCHMARK(ik_kdl_nr_jl)->Name("IK_NR_JL/gen3_lite/KDL")->Unit(benchmark::kMicrosecond)->Iterations(kPoses);
BENCHMARK(ik_analytic_cpu)->Name("IK_cputime/gen3_lite/cellmate")->Unit(benchmark::kMicrosecond)->Iterations(kPoses);
BENCHMARK(ik_kdl_lma_cpu)->Name("IK_cputime/gen3_lite/KDL_LMA")->Unit(benchmark::kMicrosecond)->Iterations(kPoses);
BENCHMARK(ik_multistart)->Name("IK_multistart/gen3_lite/cellmate")->Unit(benchmark::kMicrosecond);

}  // namespace
