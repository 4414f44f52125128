// `cellmate run SCENARIO [--out DIR] [--seed N] [--realtime] [--quiet]`: runs a cell in simulation.
//
// Progress (a terminal on stderr, not --quiet): one self-overwriting line with simulated time, real-time factor
// and the cell's task state. Results: DIR/summary.json (cell, scenario, seed, simulated and wall time, the cell's
// outcome metrics, safety events, faults injected and what the cell did, sensors' actual rates and costs) and
// DIR/episode.mcap (ROS 2 messages, topics in cellmate/sim/episode_recorder.hpp; `cellmate log` reads it) and
// DIR/report.html made from that log (cellmate/io/report.hpp; `cellmate report DIR` remakes it).
// Exit codes: 0 when the run completed — a failed task is an outcome in summary.json, not an error; 2 for bad
// input (the scenario's problems as file:line:column, an unknown cell, an unwritable DIR); 1 for an internal
// error (e.g. a world MuJoCo refuses to compile).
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

#include <mujoco/mujoco.h>

#include <opencv2/aruco.hpp>

#include "cellmate/cells/box_filling.hpp"
#include "cellmate/cells/demo_cell.hpp"
#include "cellmate/io/report.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/sim/cell_world.hpp"
#include "cellmate/sim/episode_recorder.hpp"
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
  int image_every = 10;
};

// seed 000's cell: parameters from the scenario's params, the box and the conveyor marker from its objects, the
// tool (TCP, gripper mass) from the simulated world — what an integrator would read from the cell's drawings.
std::unique_ptr<hal::Cell> make_box_filling(const io::Scenario& s, const sim::Simulation& sim) {
  cells::BoxFillingParams p;
  const auto num = [&](const char* key, double& dst) {
    if (auto it = s.params.find(key); it != s.params.end())
      if (const double* v = std::get_if<double>(&it->second)) dst = *v;
  };
  const auto flag = [&](const char* key, bool& dst) {
    if (auto it = s.params.find(key); it != s.params.end())
      if (const bool* v = std::get_if<bool>(&it->second)) dst = *v;
  };
  num("item_diameter", p.item_diameter_m);
  num("item_height", p.item_height_m);
  num("contact_force_z", p.contact_force_z_N);
  num("place_force", p.place_force_N);
  num("k_high", p.impedance.k_high_N_per_m);
  num("k_low", p.impedance.k_low_N_per_m);
  num("filter_f", p.impedance.filter_f);
  flag("adaptive_impedance", p.adaptive_impedance);
  if (sim.robot_models().size() != 1) throw BadInput{s.source + ": cell box_filling needs exactly one robot"};
  const io::ObjectSpec* box = nullptr;
  const io::ObjectSpec* marker = nullptr;
  for (const io::ObjectSpec& o : s.objects) {
    if (o.kind == io::ObjectKind::kBox && !box) box = &o;
    if (o.kind == io::ObjectKind::kMarker && !marker) marker = &o;
  }
  if (!box || !marker) throw BadInput{s.source + ": cell box_filling needs a box and a conveyor marker object"};
  p.box_length_m = std::max(box->size.x(), box->size.y());
  p.box_width_m = std::min(box->size.x(), box->size.y());
  p.box_height_m = box->size.z();
  p.box_wall_m = box->wall_thickness;
  const sim::CellWorld& world = const_cast<sim::Simulation&>(sim).world();
  const auto box_object = std::find_if(world.objects().begin(), world.objects().end(),
                                       [&](const sim::CellObject& o) { return o.id == box->id; });
  if (box_object != world.objects().end()) {
    const mjData* d = world.world().data();
    p.table_z_m = d->xpos[3 * box_object->body_id + 2] - 0.5 * box->size.z();
  }
  switch (marker->dictionary) {
    case io::MarkerDictionary::kAruco4x4_50:
      p.conveyor.dictionary = cv::aruco::DICT_4X4_50;
      break;
    case io::MarkerDictionary::kAruco5x5_100:
      p.conveyor.dictionary = cv::aruco::DICT_5X5_100;
      break;
    case io::MarkerDictionary::kAruco6x6_250:
      p.conveyor.dictionary = cv::aruco::DICT_6X6_250;
      break;
    case io::MarkerDictionary::kAprilTag36h11:
      p.conveyor.dictionary = cv::aruco::DICT_APRILTAG_36h11;
      break;
  }
  p.conveyor.marker_id = marker->marker_id;
  p.conveyor.marker_side_m = marker->size.x();
  // The fixed marker-to-grasp transform (seed 000 §3.1): an offset in the marker frame, tool z pointing down.
  Vec3 offset(-0.08, 0.0, -0.0285);
  if (auto it = s.params.find("grasp_offset"); it != s.params.end())
    if (const auto* v = std::get_if<std::vector<double>>(&it->second); v && v->size() == 3)
      offset = Vec3((*v)[0], (*v)[1], (*v)[2]);
  p.conveyor.marker_T_grasp = Iso3::Identity();
  p.conveyor.marker_T_grasp.translation() = offset;
  p.conveyor.marker_T_grasp.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  const sim::CellRobot& arm = world.robots().front();
  p.flange_T_tcp = arm.flange_T_tcp;
  const sim::Payload pl = world.gripper_payload(0);
  p.payload.mass = pl.mass;
  p.payload.com = pl.com;
  p.payload.inertia = pl.inertia;
  auto cell = cells::BoxFillingCell::create(sim.robot_models().front(), p);
  if (!cell) throw BadInput{s.source + ": cell box_filling: " + cell.error().message};
  return std::move(*cell);
}

}  // namespace
// seed 003's cell (apps/cellmate/cell_occlusion_pick.cpp).
std::unique_ptr<hal::Cell> make_occlusion_pick(const io::Scenario& s, const sim::Simulation& sim);
namespace {

std::unique_ptr<hal::Cell> make_cell(const io::Scenario& s, const sim::Simulation& sim) {
  if (s.cell == io::CellType::kDemo) {
    cells::DemoCellParams p;
    const auto num = [&](const char* key, double& dst) {
      if (auto it = s.params.find(key); it != s.params.end())
        if (const double* v = std::get_if<double>(&it->second)) dst = *v;
    };
    num("segment_time", p.segment_time_s);
    num("swing", p.swing_rad);
    num("slow_distance", p.slow_distance_m);
    num("stop_distance", p.stop_distance_m);
    num("contact_force", p.contact_force_N);
    return std::make_unique<cells::DemoCell>(sim.robot_models(), sim.command_modes(), p);
  }
  if (s.cell == io::CellType::kBoxFilling) return make_box_filling(s, sim);
  if (s.cell == io::CellType::kOcclusionPick) return make_occlusion_pick(s, sim);
  throw BadInput{s.source + ": cell '" + io::to_string(s.cell) +
                 "' has no implementation yet (implemented: demo); see the issue tracker"};
}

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

// Where every item of the scenario is at the end (ground truth from the simulator), so that no item is ever
// lost silently: "in_box:<id>" (inside a box's footprint, below its rim), "on_conveyor:<id>", "held:<robot>"
// (between a gripper's pads), "on:<table id>", or "elsewhere" (e.g. on the floor) with its position.
json item_accounting(const sim::Simulation& simc) {
  sim::Simulation& sim = const_cast<sim::Simulation&>(simc);
  const io::Scenario& sc = sim.scenario();
  const mjData* d = sim.world().world().data();
  const auto body_of = [&](const std::string& id) {
    for (const sim::CellObject& o : sim.world().objects())
      if (o.id == id) return o.body_id;
    return -1;
  };
  const auto pose_of = [&](int b) {
    Iso3 T = Iso3::Identity();
    T.translation() = Vec3(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
    T.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * b);
    return T;
  };
  json counts = json::object(), items = json::array();
  for (const io::ObjectSpec& it : sc.objects) {
    if (it.kind != io::ObjectKind::kItem) continue;
    const int b = body_of(it.id);
    if (b < 0) continue;
    const Vec3 p = pose_of(b).translation();
    std::string where = "elsewhere";
    for (const sim::CellRobot& r : sim.world().robots()) {
      if (!r.has_gripper || r.gripper.tcp_site < 0) continue;
      const Vec3 tcp(d->site_xpos[3 * r.gripper.tcp_site], d->site_xpos[3 * r.gripper.tcp_site + 1],
                     d->site_xpos[3 * r.gripper.tcp_site + 2]);
      if ((p - tcp).norm() < 0.04) where = "held:" + r.id;
    }
    // Boxes first (a box stands on a table), then conveyors, then tables.
    for (const io::ObjectKind kind : {io::ObjectKind::kBox, io::ObjectKind::kConveyor, io::ObjectKind::kTable})
      for (const io::ObjectSpec& o : sc.objects) {
        if (where != "elsewhere") break;
        if (o.kind != kind) continue;
        const int ob = body_of(o.id);
        if (ob < 0) continue;
        const Vec3 local = pose_of(ob).inverse() * p;
        const Vec3 h = 0.5 * o.size;
        const bool inside_xy = std::abs(local.x()) < h.x() && std::abs(local.y()) < h.y();
        if (o.kind == io::ObjectKind::kBox && inside_xy && local.z() > -h.z() && local.z() < h.z())
          where = "in_box:" + o.id;
        else if (o.kind == io::ObjectKind::kConveyor && inside_xy && local.z() > h.z() && local.z() < h.z() + 0.2)
          where = "on_conveyor:" + o.id;
        else if (o.kind == io::ObjectKind::kTable && inside_xy && local.z() > h.z() && local.z() < h.z() + 0.2)
          where = "on:" + o.id;
      }
    counts[where] = counts.value(where, 0) + 1;
    items.push_back({{"id", it.id}, {"where", where}, {"position", {p.x(), p.y(), p.z()}}});
  }
  return {{"counts", counts}, {"items", items}};
}

json summary_json(const sim::Simulation& sim, const hal::Cell& cell, double wall, bool completed) {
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
  j["outcome"] = {{"completed", completed},
                  {"final_task_state", std::string(sim.task_state())},
                  {"metrics", metrics},
                  {"min_human_robot_distance_m", std::isfinite(dmin) ? json(dmin) : json(nullptr)},
                  {"refused_commands", sim.refused_commands()}};
  json safety = json::array(), events = json::array();
  for (const sim::RunEvent& e : sim.events()) {
    json je = {{"t", e.time_s}, {"kind", hal::to_string(e.kind)}, {"source", e.source}, {"text", e.text}};
    if (e.kind == hal::EventKind::kSafety) safety.push_back(je);
    events.push_back(std::move(je));
  }
  j["safety_events"] = safety;
  j["items"] = item_accounting(sim);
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
  for (const sim::SensorStats& x : sim.sensor_stats())
    sensors.push_back({{"id", x.id},
                       {"kind", io::to_string(x.kind)},
                       {"period_s", x.period_s},
                       {"samples", x.samples},
                       {"wall_time_s", x.cost_s}});
  j["sensors"] = sensors;
  j["events"] = events;
  j["not_a_safety_certification"] =
      "cellmate's safety functions serve design, simulation and validation; they are not certified (ISO 13849)";
  return j;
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
  fs::create_directories(out, ec);
  if (ec || !fs::is_directory(out)) throw BadInput{"cannot create output directory " + out.string()};

  auto created = sim::Simulation::create(scenario, opt);
  if (!created) {
    std::fprintf(stderr, "cellmate: cannot build the simulated cell: %s\n", created.error().message.c_str());
    throw ExitCode{kExitInternal};
  }
  sim::Simulation& sim = **created;
  std::unique_ptr<hal::Cell> cell = make_cell(scenario, sim);
  sim.attach(cell.get());
  std::unique_ptr<sim::EpisodeRecorder> log;
  if (!a.no_log) {
    sim::EpisodeRecorderOptions lo;
    lo.image_decimation = a.image_every;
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
  while (sim.step()) {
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
  json summary = summary_json(sim, *cell, w, completed);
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
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", "Run a scenario's cell in simulation; results in DIR/summary.json");
  auto a = std::make_shared<RunArgs>();
  cmd->add_option("SCENARIO", a->scenario, "Scenario YAML file")->required();
  cmd->add_option("--out", a->out, "Output directory (default runs/<scenario name>)");
  cmd->add_option("--seed", a->seed, "Seed overriding the scenario's (>= 0)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--duration", a->duration, "Simulated seconds, overriding the scenario's (> 0)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--realtime", a->realtime, "Pace the simulation to wall-clock time");
  cmd->add_flag("--quiet", a->quiet, "No progress and no final line");
  cmd->add_flag("--no-log", a->no_log, "Do not write DIR/episode.mcap (nor the report made from it)");
  cmd->add_flag("--no-report", a->no_report, "Do not write DIR/report.html");
  cmd->add_option("--image-every", a->image_every, "Log every n-th camera frame (0: none; default 10)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([a] { run(*a); });
}

}  // namespace cellmate::cli
