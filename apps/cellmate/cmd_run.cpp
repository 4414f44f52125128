// `cellmate run SCENARIO [--out DIR] [--seed N] [--realtime] [--quiet] [--supervisor]`: runs a cell in simulation.
//
// Progress (a terminal on stderr, not --quiet): one self-overwriting line with simulated time, real-time factor
// and the cell's task state. Results: DIR/summary.json (cell, scenario, seed, simulated and wall time, the cell's
// outcome metrics, safety events, faults injected and what the cell did, sensors' actual rates and costs) and
// DIR/episode.mcap (ROS 2 messages, topics in cellmate/sim/episode_recorder.hpp; `cellmate log` reads it) and
// DIR/report.html made from that log (cellmate/io/report.hpp; `cellmate report DIR` remakes it).
// Exit codes: 0 when the run completed — a failed task is an outcome in summary.json, not an error; 3 when the
// cell could not do its job at all (a required input never arrived: outcome.failure says why); 2 for bad input
// (the scenario's problems as file:line:column, an unknown cell, an unwritable DIR); 1 for an internal error
// (e.g. a world MuJoCo refuses to compile).
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "cellmate/app/cell_factory.hpp"
#include "cellmate/app/supervised_cell.hpp"
#include "cellmate/io/mcap_compression.hpp"
#include "cellmate/io/report.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/sim/cell_world.hpp"
#include "cellmate/sim/episode_recorder.hpp"
#include "cellmate/sim/item_accounting.hpp"
#include "cellmate/sim/pfl_contacts.hpp"
#include "cellmate/sim/simulation.hpp"
#include "cli_common.hpp"

namespace cellmate::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct RunArgs {
  std::string scenario;
  std::string out;
  long long seed = -1;
  double duration = -1.0;
  bool realtime = false;
  bool quiet = false;
  bool no_log = false;
  bool no_report = false;
  bool supervisor = false;  // the cell behind safety::Supervisor (app/supervised_cell.hpp); off by default
  int image_every = -1;
  std::string log_compression = "zstd";  // none | zstd | lz4 (checked by CLI11)
};

void progress(const sim::Simulation& sim, double wall, bool final_line) {
  const double t = sim.time_s(), T = sim.duration_s();
  const int width = 24, filled = int(std::lround(width * std::min(1.0, t / T)));
  std::string bar(std::size_t(filled), '#');
  bar.resize(std::size_t(width), '.');
  std::fprintf(stderr, "\r[%s] %7.2f / %.2f s  %6.1fx real time  %-22.22s", bar.c_str(), t, T,
               wall > 0 ? t / wall : 0.0, std::string(sim.task_state()).c_str());
  if (final_line) std::fputc('\n', stderr);
  std::fflush(stderr);
}

json summary_json(const sim::Simulation& sim, const hal::Cell& cell, double wall, bool completed,
                  const sim::NeighbourPushMonitor& pushes, const sim::GripMonitor& grips) {
  const io::Scenario& s = sim.scenario();
  json j;
  j["cell"] = io::to_string(s.cell);
  j["scenario"] = s.name;
  j["scenario_file"] = s.source;
  j["seed"] = sim.seed();
  j["simulated_time_s"] = sim.time_s();
  j["duration_s"] = s.duration_s;
  j["wall_time_s"] = wall;
  j["real_time_factor"] = wall > 0 ? sim.time_s() / wall : 0.0;
  j["timestep_s"] = sim.timestep_s();
  json metrics = json::object();
  for (const hal::Cell::Metric& m : cell.metrics()) metrics[m.name] = {{"value", m.value}, {"unit", m.unit}};
  const double dmin = sim.min_human_robot_distance();
  const char* failure = cell.failure();
  j["outcome"] = {{"completed", completed && !failure},
                  {"failure", failure ? json(failure) : json(nullptr)},
                  {"final_task_state", std::string(sim.task_state())},
                  {"metrics", metrics},
                  {"min_human_robot_distance_m", std::isfinite(dmin) ? json(dmin) : json(nullptr)},
                  {"human_robot_contacts", sim.human_robot_contacts().episodes},
                  {"human_robot_contact_time_s", sim.human_robot_contacts().time_s},
                  {"refused_commands", sim.refused_commands()}};
  json safety = json::array(), events = json::array();
  for (const sim::RunEvent& e : sim.events()) {
    json je = {{"t", e.time_s}, {"kind", hal::to_string(e.kind)}, {"source", e.source}, {"text", e.text}};
    if (e.kind == hal::EventKind::kSafety) safety.push_back(je);
    events.push_back(std::move(je));
  }
  j["safety_events"] = safety;
  j["items"] = sim::item_accounting(sim, &pushes);
  j["held_items"] = grips.to_json(sim);  // items held by robots' tools (held_by): largest grip opening, dropped
  // ISO/TS 15066 PFL over the run's human–robot contacts (ground truth, sim/pfl_contacts.hpp); no co-worker: no block.
  if (const sim::PflContactSampler* pfl = sim.pfl()) j["pfl"] = sim::pfl_summary_json(*pfl);
  json faults = json::array();
  for (const sim::FaultReport& f : sim.fault_reports())
    faults.push_back({{"kind", io::to_string(f.spec.kind)},
                      {"target", f.spec.target},
                      {"start_s", f.spec.start_s},
                      {"duration_s", f.spec.duration_s},
                      {"magnitude", f.spec.magnitude},
                      {"channel", f.spec.channel},
                      {"triggered", f.triggered},
                      {"reactions", f.reactions}});
  j["faults"] = faults;
  json sensors = json::array();
  for (const sim::SensorStats& x : sim.sensor_stats()) {
    json e = {{"id", x.id},
              {"kind", io::to_string(x.kind)},
              {"period_s", x.period_s},
              {"samples", x.samples},
              {"wall_time_s", x.cost_s}};
    if (!x.rendered_with.empty()) {
      // An RGB-D sensor's second stream: frames made by the depth camera's render, whose wall time includes them.
      e["rendered_with"] = x.rendered_with;
      e["frames_rendered_with"] = x.shared_frames;
    }
    sensors.push_back(std::move(e));
  }
  j["sensors"] = sensors;
  j["events"] = events;
  j["not_a_safety_certification"] =
      "cellmate's safety functions serve design, simulation and validation; they are not certified (ISO 13849)";
  return j;
}

// Where the loop's wall time went, as fractions of it: physics, each sensor (cameras render here), the cell's
// perceive() and step(), the co-worker, the separation check, waiting for frames from the render thread, the episode
// recorder, and the rest (the loop itself). These add up to 1; render_thread is the second thread's busy share.
json wall_time_shares(const sim::Simulation& sim, double recorder_s, double wall) {
  if (!(wall > 0)) return json::object();
  const sim::StepCosts c = sim.step_costs();
  json sensors = json::object(), second = json::object();
  double accounted =
      c.physics_s + c.perceive_s + c.cell_step_s + c.human_s + c.separation_s + c.camera_wait_s + recorder_s;
  for (const sim::SensorStats& x : sim.sensor_stats()) {
    if (x.second_thread) {  // overlapped with the main thread's work: not a share of it
      second[x.id] = x.cost_s / wall;
      continue;
    }
    sensors[x.id] = x.cost_s / wall;
    accounted += x.cost_s;
  }
  return {{"physics", c.physics_s / wall},
          {"sensors", sensors},
          {"cell_perceive", c.perceive_s / wall},
          {"cell_step", c.cell_step_s / wall},
          {"human", c.human_s / wall},
          {"separation", c.separation_s / wall},
          {"camera_wait", c.camera_wait_s / wall},
          {"recorder", recorder_s / wall},
          {"other", std::max(0.0, wall - accounted) / wall},
          {"render_thread", second}};
}

void write_atomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw BadInput{"cannot write " + tmp.string()};
    f << text;
    if (!f.flush()) throw BadInput{"cannot write " + tmp.string()};
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw BadInput{"cannot write " + path.string() + ": " + ec.message()};
}

// The outermost directory of `dir` that does not exist yet (empty if `dir` exists): what create_directories makes.
fs::path first_missing_ancestor(const fs::path& dir) {
  std::error_code ec;
  fs::path missing;
  for (fs::path p = fs::absolute(dir, ec); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    missing = p;
    if (p == p.parent_path()) break;
  }
  return missing;
}

// On scope exit, removes `dir` and its parents up to `created_from` (the directories this run made) while they
// are empty: a run that failed before its first file does not leave an empty runs/<name>/ behind.
struct RemoveIfEmpty {
  RemoveIfEmpty(fs::path d, fs::path from) : dir(std::move(d)), created_from(std::move(from)) {}
  RemoveIfEmpty(const RemoveIfEmpty&) = delete;
  RemoveIfEmpty& operator=(const RemoveIfEmpty&) = delete;
  ~RemoveIfEmpty() {
    if (created_from.empty()) return;
    std::error_code ec;
    for (fs::path p = fs::absolute(dir, ec); !p.empty(); p = p.parent_path()) {
      if (!fs::is_empty(p, ec) || ec || !fs::remove(p, ec)) return;
      if (p == created_from || p == p.parent_path()) return;
    }
  }
  fs::path dir, created_from;
};

void run(const RunArgs& a) {
  const io::ScenarioResult r = io::load_scenario_file(a.scenario);
  if (!r) {
    for (const io::Diagnostic& d : r.problems()) std::fprintf(stderr, "%s\n", d.to_string().c_str());
    throw ExitCode{kExitBadInput};
  }
  io::Scenario scenario = *r;
  if (a.duration > 0) scenario.duration_s = a.duration;
  sim::SimulationOptions opt;
  if (a.seed >= 0) opt.seed = std::uint64_t(a.seed);
  const fs::path out = a.out.empty() ? fs::path("runs") / scenario.name : fs::path(a.out);
  std::error_code ec;
  const fs::path created_from = first_missing_ancestor(out);
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw BadInput{"cannot create output directory " + out.string()};
  const RemoveIfEmpty cleanup{out, created_from};  // a run that fails before writing anything leaves no directory

  auto created = sim::Simulation::create(scenario, opt);
  if (!created) {
    std::fprintf(stderr, "cellmate: cannot build the simulated cell: %s\n", created.error().message.c_str());
    throw ExitCode{kExitInternal};
  }
  sim::Simulation& sim = **created;
  auto made = app::make_cell(scenario, sim);
  if (!made) throw BadInput{made.error().message};
  std::unique_ptr<hal::Cell> cell = std::move(*made);
  if (a.supervisor) {
    auto supervised = app::supervise(std::move(cell), sim, app::supervisor_params_for(scenario));
    if (!supervised) throw BadInput{supervised.error().message};
    cell = std::move(*supervised);
  }
  sim.attach(cell.get());
  std::unique_ptr<sim::EpisodeRecorder> log;
  if (!a.no_log) {
    sim::EpisodeRecorderOptions lo;
    lo.image_decimation = a.image_every;  // -1 (not given): each camera's scenario log_rate
    lo.compression = io::compression_from_name(a.log_compression == "none" ? "" : a.log_compression)
                         .value_or(io::McapCompression::kZstd);
    lo.run_info_json = json{{"cell", io::to_string(scenario.cell)}, {"scenario", scenario.name},
                            {"scenario_file", a.scenario},          {"seed", sim.seed()},
                            {"duration_s", sim.duration_s()},       {"timestep_s", sim.timestep_s()}}
                           .dump();
    auto opened = sim::EpisodeRecorder::open((out / "episode.mcap").string(), sim, lo);
    if (!opened) throw BadInput{"cannot write " + (out / "episode.mcap").string() + ": " + opened.error().message};
    log = std::move(*opened);
  }
  const auto record = [&] {
    if (!log) return;
    if (const Status st = log->record(sim); !st) {
      std::fprintf(stderr, "cellmate: episode log: %s\n", st.error().message.c_str());
      throw ExitCode{kExitInternal};
    }
  };
  record();

  const bool tty = !a.quiet && isatty(STDERR_FILENO);
  const auto t0 = std::chrono::steady_clock::now();
  const auto wall = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  double next_draw = 0.0;
  sim::NeighbourPushMonitor pushes(scenario);  // summary.json items.max_neighbour_push_m, ground truth
  pushes.observe(sim);
  sim::GripMonitor grips;  // summary.json held_items, ground truth
  grips.observe(sim);
  while (sim.step()) {
    pushes.observe(sim);
    grips.observe(sim);
    record();
    if (a.realtime && (sim.time_s() - wall()) > 0.002)
      std::this_thread::sleep_for(std::chrono::duration<double>(sim.time_s() - wall()));
    if (tty && wall() >= next_draw) {
      progress(sim, wall(), false);
      next_draw = wall() + 0.2;
    }
  }
  record();  // the last step's readings
  const double w = wall();
  if (tty) progress(sim, w, true);
  const bool completed = sim.time_s() + 0.5 * sim.timestep_s() >= sim.duration_s() || cell->done();
  json summary = summary_json(sim, *cell, w, completed, pushes, grips);
  if (log)
    if (const Status st = log->close(cell->metrics(), sim.time_s(), summary.dump()); !st) {
      std::fprintf(stderr, "cellmate: episode log: %s\n", st.error().message.c_str());
      throw ExitCode{kExitInternal};
    }
  if (log)
    summary["episode_log"] = {{"file", (out / "episode.mcap").string()},
                              {"messages", log->messages()},
                              {"bytes", log->bytes()},
                              {"wall_time_s", log->wall_time_s()},
                              {"share_of_wall_time", w > 0 ? log->wall_time_s() / w : 0.0}};
  summary["wall_time_shares"] = wall_time_shares(sim, log ? log->wall_time_s() : 0.0, w);
  write_atomically(out / "summary.json", summary.dump(2) + "\n");
  // The report is made from the log alone (as `cellmate report DIR` would); a failure costs only the page.
  bool report_written = false;
  if (log && !a.no_report) {
    const Status st = io::write_report((out / "episode.mcap").string(), (out / "report.html").string());
    if (!st) std::fprintf(stderr, "cellmate: report: %s\n", st.error().message.c_str());
    report_written = bool(st);
  }
  if (!a.quiet)
    std::printf(
        "%s: %s cell, seed %llu, %.2f s simulated in %.2f s (%.1fx real time), %zu safety events, "
        "%zu faults; %s\n",
        scenario.name.c_str(), io::to_string(scenario.cell), static_cast<unsigned long long>(sim.seed()), sim.time_s(),
        w, w > 0 ? sim.time_s() / w : 0.0,
        std::size_t(std::count_if(sim.events().begin(), sim.events().end(),
                                  [](const sim::RunEvent& e) { return e.kind == hal::EventKind::kSafety; })),
        scenario.faults.size(), (out / "summary.json").string().c_str());
  if (!a.quiet && report_written) std::printf("report: %s\n", (out / "report.html").string().c_str());
  // A cell that could not do its job (a required input never arrived, …) is not a successful run.
  if (const char* why = cell->failure()) {
    std::fprintf(stderr, "cellmate: the %s cell could not do its job: %s (see %s)\n", io::to_string(scenario.cell), why,
                 (out / "summary.json").string().c_str());
    throw ExitCode{kExitCellFailed};
  }
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", "Run a scenario's cell in simulation; results in DIR/summary.json");
  auto a = std::make_shared<RunArgs>();
  cmd->add_option("SCENARIO", a->scenario, "Scenario YAML file")->required();
  cmd->add_option("--out", a->out, "Output directory (default runs/<scenario name>)");
  cmd->add_option("--seed", a->seed, "Seed overriding the scenario's (>= 0)")->check(non_negative());
  cmd->add_option("--duration", a->duration, "Simulated seconds, overriding the scenario's (> 0)")->check(positive());
  cmd->add_flag("--realtime", a->realtime, "Pace the simulation to wall-clock time");
  cmd->add_flag("--quiet", a->quiet, "No progress and no final line");
  cmd->add_flag("--no-log", a->no_log, "Do not write DIR/episode.mcap (nor the report made from it)");
  cmd->add_flag("--no-report", a->no_report, "Do not write DIR/report.html");
  cmd->add_flag("--supervisor", a->supervisor,
                "Run the cell behind the safety supervisor (per-robot command limits, watchdog, protective stop; "
                "its transitions among the safety events, its counters among the metrics)");
  cmd->add_option("--image-every", a->image_every,
                  "Log every n-th camera frame (0: none; default: each camera's scenario log_rate)")
      ->check(non_negative());
  cmd->add_option("--log-compression", a->log_compression,
                  "Compression of DIR/episode.mcap's chunks: zstd (default), lz4 or none")
      ->check(CLI::IsMember({"none", "zstd", "lz4"}));
  cmd->callback([a] { run(*a); });
}

}  // namespace cellmate::cli
