// `cellmate bench [FILTER] [--json] [--min-time S]`: runs the benchmarks linked into this executable
// (bench/*.cpp) and prints cellmate and its peer (KDL) side by side.
//
// Benchmarks are named "<Operation>/<robot>/<implementation>", e.g. "FK/panda/cellmate" and
// "FK/panda/KDL"; each table row is one operation on one robot, with a column per implementation. Google Benchmark
// appends the run settings a benchmark fixes ("/iterations:10000", "/real_time", …) to its name; they are not part
// of the row. A benchmark's counters (the IK rows' median_us, ratio, …: what they report beside the mean CPU time)
// follow its row, one line per implementation, and are in the JSON.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_common.hpp"

#if CELLMATE_HAVE_BENCH
#include <benchmark/benchmark.h>
#endif

namespace cellmate::cli {
namespace {

struct BenchArgs {
  std::string filter = ".";
  bool json = false;
  double min_time = 0.2;
};

#if CELLMATE_HAVE_BENCH
/// Collects the runs instead of printing them.
class CollectingReporter final : public benchmark::BenchmarkReporter {
 public:
  struct Entry {
    std::string name;
    double ns = 0.0;  // CPU time per iteration
    long long iterations = 0;
    std::vector<std::pair<std::string, double>> counters;  // the benchmark's own counters, by name
  };
  bool ReportContext(const Context&) override { return true; }
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.error_occurred || r.run_type != Run::RT_Iteration) continue;
      Entry e{r.benchmark_name(),
              r.GetAdjustedCPUTime() * 1e9 / benchmark::GetTimeUnitMultiplier(r.time_unit),
              static_cast<long long>(r.iterations),
              {}};
      for (const auto& [key, counter] : r.counters) e.counters.emplace_back(key, counter.value);
      entries.push_back(std::move(e));
    }
  }
  std::vector<Entry> entries;
};

/// The name without the run settings Google Benchmark appends ("IK/gen3_lite/cellmate/iterations:10000" →
/// "IK/gen3_lite/cellmate").
std::string without_run_settings(std::string name) {
  static const char* const kSettings[] = {"iterations:",      "repeats:",  "threads:",    "min_time:",
                                          "min_warmup_time:", "real_time", "manual_time", "process_time"};
  for (;;) {
    const auto cut = name.rfind('/');
    if (cut == std::string::npos) return name;
    const std::string last = name.substr(cut + 1);
    bool setting = false;
    for (const char* k : kSettings) setting = setting || last.rfind(k, 0) == 0;
    if (!setting) return name;
    name.erase(cut);
  }
}

/// A plain lower-case word ("sim", "fk") matches case-insensitively ("Sim/…", "FK/…"); anything else is a regex.
std::string case_insensitive(const std::string& filter) {
  for (char c : filter)
    if (!(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '_'))
      return filter;
  std::string out;
  for (char c : filter) {
    if (std::islower(static_cast<unsigned char>(c)))
      out += std::string("[") + c + char(std::toupper(static_cast<unsigned char>(c))) + "]";
    else
      out += c;
  }
  return out;
}

void run_bench(const BenchArgs& a) {
  std::vector<std::string> args{"cellmate-bench", "--benchmark_filter=" + case_insensitive(a.filter),
                                "--benchmark_min_time=" + std::to_string(a.min_time)};
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  int argc = static_cast<int>(argv.size());
  benchmark::Initialize(&argc, argv.data());
  CollectingReporter rep;
  // Google Benchmark reports a filter that matches nothing on std::cerr itself; hold that back so that
  // bad input gets our one line only.
  std::ostringstream held;
  std::streambuf* cerr_buf = std::cerr.rdbuf(held.rdbuf());
  const size_t n = benchmark::RunSpecifiedBenchmarks(&rep);
  std::cerr.rdbuf(cerr_buf);
  if (n == 0) throw BadInput{"no benchmark matches the filter '" + a.filter + "'"};

  // Group "<op>/<robot>/<impl>" into rows "<op>/<robot>".
  std::vector<std::string> rows;
  std::map<std::string, std::map<std::string, double>> table;
  std::map<std::string, std::vector<const CollectingReporter::Entry*>> row_entries;
  std::map<const CollectingReporter::Entry*, std::string> impl_of;
  for (const auto& e : rep.entries) {
    const std::string name = without_run_settings(e.name);
    const auto cut = name.rfind('/');
    const std::string row = cut == std::string::npos ? name : name.substr(0, cut);
    const std::string impl = cut == std::string::npos ? "cellmate" : name.substr(cut + 1);
    if (!table.count(row)) rows.push_back(row);
    table[row][impl] = e.ns;
    row_entries[row].push_back(&e);
    impl_of[&e] = impl;
  }
  if (a.json) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& e : rep.entries) {
      nlohmann::json counters = nlohmann::json::object();
      for (const auto& [key, value] : e.counters) counters[key] = value;
      j.push_back({{"name", e.name}, {"cpu_ns", e.ns}, {"iterations", e.iterations}, {"counters", counters}});
    }
    std::printf("%s\n", j.dump(2).c_str());
    return;
  }
  // One peer per row (KDL for kinematics and dynamics, Eigen's plain eigensolver for polynomial roots).
  std::printf("%-40s %12s %12s  %-12s %s\n", "benchmark (CPU ns per call)", "cellmate", "peer", "peer is",
              "peer/cellmate");
  for (const auto& r : rows) {
    const auto& cols = table[r];
    const auto mine = cols.find("cellmate");
    auto peer = cols.end();
    for (auto it = cols.begin(); it != cols.end(); ++it)
      if (it->first != "cellmate") peer = it;
    std::printf("%-40s", r.c_str());
    if (mine != cols.end())
      std::printf(" %12.1f", mine->second);
    else
      std::printf(" %12s", "-");
    if (peer != cols.end())
      std::printf(" %12.1f  %-12s", peer->second, peer->first.c_str());
    else
      std::printf(" %12s  %-12s", "-", "");
    if (mine != cols.end() && peer != cols.end() && mine->second > 0)
      std::printf(" %.2fx", peer->second / mine->second);
    // Simulation rows time one 1 ms physics step (sensors and control included): say the real-time factor.
    if (r.rfind("Sim/", 0) == 0 && mine != cols.end() && mine->second > 0)
      std::printf(" %.1fx real time at 1 kHz", 1e6 / mine->second);
    std::printf("\n");
    for (const CollectingReporter::Entry* e : row_entries[r]) {
      if (e->counters.empty()) continue;
      std::printf("    %s:", impl_of[e].c_str());
      for (const auto& [key, value] : e->counters) std::printf(" %s=%.4g", key.c_str(), value);
      std::printf("\n");
    }
  }
}
#else
void run_bench(const BenchArgs&) {
  throw BadInput{"this cellmate was built without benchmarks (CELLMATE_BUILD_BENCH=OFF)"};
}
#endif

}  // namespace

void add_bench_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("bench", "Run the benchmarks: cellmate and its peer (KDL) side by side");
  auto a = std::make_shared<BenchArgs>();
  cmd->add_option("filter", a->filter, "Regular expression over benchmark names, e.g. 'FK|Mass' or 'panda'");
  cmd->add_flag("--json", a->json, "Print JSON (name, cpu_ns, iterations)");
  cmd->add_option("--min-time", a->min_time, "Minimum seconds per benchmark")->check(positive());
  cmd->callback([a] { run_bench(*a); });
}

}  // namespace cellmate::cli
