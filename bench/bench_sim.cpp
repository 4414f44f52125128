// Simulation speed: one 1 kHz physics step of a whole cell — MuJoCo, the 1 kHz joint-state and wrench sensors,
// the scripted co-worker and the demo cell's control — for the reference cell: one 7-DOF robot, a box
// and twelve items (no cameras; they are rendered at their own rate and measured in bench_camera.cpp).
// "cellmate bench sim" prints it with the real-time factor; the peer is the same cell with sleeping off
// (cellmate/sim/sleep.hpp), i.e. plain MuJoCo stepping every object.
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "cellmate/cells/demo_cell.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/sim/human.hpp"
#include "cellmate/sim/mjcf.hpp"
#include "cellmate/sim/simulation.hpp"

namespace {

std::string reference_cell(bool with_human) {
  std::string y =
      "name: bench\ncell: demo\nduration: 1000\nseed: 1\n"
      "robots:\n"
      "  - {id: arm, model: panda, base: {xyz: [0, 0, 0.75]}, initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785],"
      " gripper: true}\n"
      "objects:\n"
      "  - {id: table, kind: table, pose: {xyz: [0.4, 0, 0.375]}, size: [1.2, 0.8, 0.75]}\n"
      "  - {id: box, kind: box, pose: {xyz: [0.45, 0.25, 0.81]}, size: [0.3, 0.2, 0.12], mass: 0.4}\n";
  // Twelve items: six in the box, six on the table.
  for (int i = 0; i < 12; ++i) {
    const bool in_box = i < 6;
    const double x = in_box ? 0.36 + 0.09 * (i % 3) : 0.25 + 0.1 * (i % 6);
    const double y0 = in_box ? 0.21 + 0.08 * (i / 3) : -0.2;
    const double z = in_box ? 0.79 : 0.78;
    y += "  - {id: item" + std::to_string(i) +
         ", kind: item, shape: cylinder, radius: 0.025, height: 0.06, mass: 0.08," + " pose: {xyz: [" +
         std::to_string(x) + ", " + std::to_string(y0) + ", " + std::to_string(z) + "]}}\n";
  }
  y += "sensors:\n"
       "  - {id: joints, kind: joint_state, robot: arm, rate: 1000, noise: {type: gaussian, stddev: 1.0e-4}}\n"
       "  - {id: wrench, kind: wrench, robot: arm, rate: 1000, noise: {type: gaussian, stddev: 0.2}}\n";
  if (with_human)
    y += "human:\n  start: {xyz: [1.5, 1.0, 0]}\n  script:\n"
         "    - {action: walk_to, target: [0.8, 0.8, 0], speed: 1.0}\n    - {action: stand, duration: 1000}\n";
  return y;
}

void sim_step(benchmark::State& state, bool with_human, bool sleep = true) {
  const auto scenario = cellmate::io::load_scenario_string(reference_cell(with_human), "bench");
  if (!scenario) {
    state.SkipWithError(scenario.problems().front().to_string().c_str());
    return;
  }
  cellmate::sim::SimulationOptions options;
  options.sleep = sleep;
  auto sim = cellmate::sim::Simulation::create(*scenario, options);
  if (!sim) {
    state.SkipWithError(sim.error().message.c_str());
    return;
  }
  cellmate::cells::DemoCell cell((*sim)->robot_models(), (*sim)->command_modes());
  (*sim)->attach(&cell);
  for (int i = 0; i < 500; ++i) (*sim)->step();  // items settle
  for (auto _ : state) (*sim)->step();
}

void BM_SimStep(benchmark::State& state) { sim_step(state, false); }
void BM_SimStepHuman(benchmark::State& state) { sim_step(state, true); }
void BM_SimStepNoSleep(benchmark::State& state) { sim_step(state, false, false); }

// The scripted co-worker alone: one HumanBehaviour::update() (script, walking, two-arm reach IK, mocap writes) per
// 1 ms step, over a script of walks and reaches with randomized speed and targets. The timing a test used to
// assert (< 50 µs per call) lives here; tests/sim/test_human.cpp checks that update() allocates nothing.
void BM_HumanUpdate(benchmark::State& state) {
  std::string y = "name: bench\ncell: demo\nduration: 1000\nseed: 1\nhuman:\n  start: {xyz: [0, 0, 0]}\n  script:\n";
  for (int i = 0; i < 30; ++i)
    y += "    - {action: walk_to, target: [" + std::to_string(1.0 + 0.1 * (i % 3)) + ", " +
         std::to_string(i % 2 ? 1.0 : -1.0) +
         ", 0], speed: 1.2, randomize: {speed_range: [0.9, 1.5], start_jitter: 0.3}}\n"
         "    - {action: reach, hand: right, target: [1.4, 0.2, 1.0], duration: 0.5, randomize: {position_jitter: "
         "0.05}}\n"
         "    - {action: reach, hand: left, target: [1.2, -0.3, 1.5], duration: 0.3}\n";
  const auto sc = cellmate::io::load_scenario_string(y, "bench");
  if (!sc) {
    state.SkipWithError(sc.problems().front().to_string().c_str());
    return;
  }
  cellmate::sim::WorldMjcfOptions o;
  o.extra_bodies.push_back(cellmate::sim::human_mjcf(*sc->human));
  auto xml = cellmate::sim::world_mjcf({}, o);
  auto w = xml ? cellmate::sim::World::from_xml(*xml) : cellmate::Result<cellmate::sim::World>(xml.error());
  auto h = cellmate::sim::HumanBehaviour::create(*sc->human, *sc, 1);
  if (!w || !h || !h->bind(w->model()).ok()) {
    state.SkipWithError("could not build the co-worker world");
    return;
  }
  double t = 0;
  for (auto _ : state) {
    if (h->finished()) {
      state.PauseTiming();
      *h = std::move(*cellmate::sim::HumanBehaviour::create(*sc->human, *sc, 1));
      (void)h->bind(w->model());
      t = 0;
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(h->update(t, w->model(), w->data()));
    t += 1e-3;
  }
}

}  // namespace

BENCHMARK(BM_HumanUpdate)->Name("Sim/human_update/cellmate");
BENCHMARK(BM_SimStep)->Name("Sim/panda_box_12items/cellmate");
// The peer column: the same cell with every object simulated at every step (sleeping off).
BENCHMARK(BM_SimStepNoSleep)->Name("Sim/panda_box_12items/no_sleep");
BENCHMARK(BM_SimStepHuman)->Name("Sim/panda_box_12items_human/cellmate");
