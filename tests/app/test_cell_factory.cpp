// tests/app/test_cell_factory.cpp — cells built from the shipped scenarios by app::make_cell (what `cellmate run`
// does), run in the simulator: step() makes no heap allocation over a real run (perceive() may), every item stays
// accounted for, and bad scenarios get an error instead of a cell.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "cellmate/app/cell_catalog.hpp"
#include "cellmate/app/cell_factory.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/sim/item_accounting.hpp"
#include "cellmate/sim/simulation.hpp"
#include "counting_cell.hpp"

namespace cellmate {
namespace {

const std::string kScenarios = std::string(CELLMATE_SOURCE_DIR) + "/scenarios/";

#if defined(__SANITIZE_ADDRESS__)
constexpr double kBoxFillingSeconds = 6.0;  // sanitizers: ~20× slower; the first pick's approach and descent
#else
constexpr double kBoxFillingSeconds = 26.0;  // a whole first cycle: pick, lift, Alg. 1, place, release
#endif

using test::CountingCell;

TEST(CellFactory, BoxFillingStepAllocatesNothingOverARun) {
  io::ScenarioResult loaded = io::load_scenario_file(kScenarios + "box_filling.yaml");
  ASSERT_TRUE(loaded.ok()) << loaded.problems().front().message;
  io::Scenario sc = *loaded;
  sc.duration_s = kBoxFillingSeconds;
  // The whole first cycle at full speed: the oracle skeleton (the perceived co-worker slows the arm beside them, and
  // the first place takes ~43 s; BoxFillingPerceivedPeopleStepAllocatesNothing covers that path).
  sc.params["people_source"] = std::string("oracle");
  sim::SimulationOptions opt;
  auto sim = sim::Simulation::create(sc, opt);
  ASSERT_TRUE(sim) << sim.error().message;
  auto cell = app::make_cell(sc, **sim);
  ASSERT_TRUE(cell) << cell.error().message;
  CountingCell counting(**cell);
  (*sim)->attach(&counting);
  (*sim)->run();
  EXPECT_GT(counting.steps, long(kBoxFillingSeconds * 900));
  EXPECT_GT(counting.perceives, long(kBoxFillingSeconds * 25));  // 30 Hz depth + 10 Hz grey frames
  EXPECT_EQ(counting.step_allocations, 0) << "first allocating step at t = " << counting.first_alloc_t << " s";
  // The cell got past locating the conveyor (perceive() fed it), so the test covered the motion phases.
  EXPECT_NE((*sim)->task_state(), "paused");
#if !defined(__SANITIZE_ADDRESS__)
  // One shell placed (seed 000 §5's 1 cm grid): it covers ~8% of the cells. The strip the walls hide from the camera
  // is unknown (OP still 0.5) and reported apart; counted as occupied it read 0.18 here (0.105 for an empty box).
  double fill = -1, unknown = -1;
  for (const hal::Cell::Metric& m : (*cell)->metrics()) {
    if (m.name == "fill_ratio_grid") fill = m.value;
    if (m.name == "grid_unknown_share") unknown = m.value;
  }
  EXPECT_GT(fill, 0.04);
  EXPECT_LT(fill, 0.12);
  EXPECT_GT(unknown, 0.0);
  EXPECT_LT(unknown, 0.2);
#endif
  const nlohmann::json items = sim::item_accounting(**sim);
  EXPECT_EQ(items["counts"].value("elsewhere", 0), 0) << items.dump();
}

// The main job as shipped: the co-worker through seed 001's people pipeline (background learning, the first stop
// and resume, reduced speed near the co-worker) — step() allocates nothing.
TEST(CellFactory, BoxFillingPerceivedPeopleStepAllocatesNothing) {
  io::ScenarioResult loaded = io::load_scenario_file(kScenarios + "box_filling.yaml");
  ASSERT_TRUE(loaded.ok()) << loaded.problems().front().message;
  io::Scenario sc = *loaded;
#if defined(__SANITIZE_ADDRESS__)
  sc.duration_s = 2.0;
#else
  sc.duration_s = 12.0;                      // the co-worker walks in at 2 s and stands at the bench from 3.5 s
#endif
  auto sim = sim::Simulation::create(sc, sim::SimulationOptions{});
  ASSERT_TRUE(sim) << sim.error().message;
  auto cell = app::make_cell(sc, **sim);
  ASSERT_TRUE(cell) << cell.error().message;
  CountingCell counting(**cell);
  (*sim)->attach(&counting);
  (*sim)->run();
  EXPECT_EQ(counting.step_allocations, 0) << "first allocating step at t = " << counting.first_alloc_t << " s";
  double perceived = -1, frames = -1, unknown = -1;
  for (const hal::Cell::Metric& m : (*cell)->metrics()) {
    if (m.name == "people_perceived") perceived = m.value;
    if (m.name == "people_frames") frames = m.value;
    if (m.name == "time_people_unknown") unknown = m.value;
  }
  EXPECT_EQ(perceived, 1.0);
  EXPECT_GT(frames, sc.duration_s * 20);  // 30 Hz, one frame of latency
  EXPECT_LT(unknown, 0.5);                // the 10 background frames only
#if !defined(__SANITIZE_ADDRESS__)
  EXPECT_EQ((*cell)->failure(), nullptr) << (*cell)->failure();  // (2 s is too short to measure the box)
#endif
}

TEST(CellFactory, RefusesACellWithoutImplementationOrWorld) {
  io::ScenarioResult loaded = io::load_scenario_file(kScenarios + "demo.yaml");
  ASSERT_TRUE(loaded.ok());
  io::Scenario sc = *loaded;
  sc.duration_s = 0.1;
  auto sim = sim::Simulation::create(sc, sim::SimulationOptions{});
  ASSERT_TRUE(sim);
  sc.cell = io::CellType::kLaborFuselage;
  auto none = app::make_cell(sc, **sim);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("no implementation"), std::string::npos) << none.error().message;
  sc.cell = io::CellType::kBoxFilling;  // without a box object the factory says what is missing
  std::erase_if(sc.objects, [](const io::ObjectSpec& o) { return o.kind == io::ObjectKind::kBox; });
  auto nobox = app::make_cell(sc, **sim);
  ASSERT_FALSE(nobox);
  bool box_named = false;  // check_cell lists every problem; make_cell reports the first
  for (const io::Diagnostic& d : app::check_cell(sc))
    box_named = box_named || d.message.find("box object for role 'box'") != std::string::npos;
  EXPECT_TRUE(box_named) << nobox.error().message;
}

TEST(CellFactory, EveryShippedScenarioLoadsAndMakesItsCell) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(kScenarios)) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    io::ScenarioResult loaded = io::load_scenario_file(e.path().string());
    ASSERT_TRUE(loaded.ok()) << e.path() << ": " << loaded.problems().front().message;
    io::Scenario sc = *loaded;
    sc.duration_s = 0.01;
    auto sim = sim::Simulation::create(sc, sim::SimulationOptions{});
    ASSERT_TRUE(sim) << e.path() << ": " << sim.error().message;
    auto cell = app::make_cell(sc, **sim);
    EXPECT_TRUE(cell) << e.path() << ": " << cell.error().message;
  }
  EXPECT_GE(n,
            14);  // box_filling{,_stiff,_fig10,_fig10_stiff}, box_reorganize, demo, occlusion_pick_{1..6,operator,slip}
}

TEST(CellFactory, BoxFillingRefusesABadPlaceErrorAbortForceSetAsideOrRetries) {
  io::ScenarioResult loaded = io::load_scenario_file(kScenarios + "box_filling_fig10.yaml");
  ASSERT_TRUE(loaded.ok()) << loaded.problems().front().message;
  io::Scenario sc = *loaded;
  sc.duration_s = 0.1;
  auto sim = sim::Simulation::create(sc, sim::SimulationOptions{});
  ASSERT_TRUE(sim) << sim.error().message;
  sc.params["place_error"] = std::vector<double>{0.015, 0.0};
  auto ok = app::make_cell(sc, **sim);
  EXPECT_TRUE(ok) << ok.error().message;
  for (const io::ParamValue& bad :
       {io::ParamValue(0.01), io::ParamValue(std::vector<double>{0.01}),
        io::ParamValue(std::vector<double>{0.01, 0.0, 0.0}), io::ParamValue(std::vector<double>{0.06, 0.0}),
        io::ParamValue(std::vector<double>{0.0, std::nan("")})}) {
    sc.params["place_error"] = bad;
    auto cell = app::make_cell(sc, **sim);
    ASSERT_FALSE(cell);
    EXPECT_NE(cell.error().message.find("parameter 'place_error'"), std::string::npos) << cell.error().message;
  }
  sc.params.erase("place_error");
  for (const double bad : {0.0, -5.0, std::nan("")}) {
    sc.params["abort_force"] = bad;
    auto cell = app::make_cell(sc, **sim);
    ASSERT_FALSE(cell) << bad;
    EXPECT_NE(cell.error().message.find("parameter 'abort_force'"), std::string::npos) << cell.error().message;
  }
  sc.params.erase("abort_force");
  sc.params["set_aside"] = std::vector<double>{0.2, 0.45, 0.75};
  sc.params["max_retries"] = 1.0;
  auto aside = app::make_cell(sc, **sim);
  EXPECT_TRUE(aside) << aside.error().message;
  for (const io::ParamValue& bad : {io::ParamValue(0.2), io::ParamValue(std::vector<double>{0.2, 0.45}),
                                    io::ParamValue(std::vector<double>{0.2, std::nan(""), 0.75})}) {
    sc.params["set_aside"] = bad;
    auto cell = app::make_cell(sc, **sim);
    ASSERT_FALSE(cell);
    EXPECT_NE(cell.error().message.find("parameter 'set_aside'"), std::string::npos) << cell.error().message;
  }
  sc.params.erase("set_aside");
  for (const double bad : {-1.0, 1.5, 21.0, std::nan("")}) {
    sc.params["max_retries"] = bad;
    auto cell = app::make_cell(sc, **sim);
    ASSERT_FALSE(cell) << bad;
    EXPECT_NE(cell.error().message.find("parameter 'max_retries'"), std::string::npos) << cell.error().message;
  }
}

// The pick point from the conveyor's drawing (issue 20 §1: other item sizes without another number). The shipped
// conveyor: belt 1.2 m long moving +x, hold zone 0.133 m, end stop 0.10 m long centred at x = 0.55 under the marker
// (x = 0.55, 0.0535 m above the belt's top). Measured in the simulator (session 21): every shell's centre stops at
// x = 0.4672 in the conveyor's frame, 6 cm or 5 cm across.
TEST(CellFactory, PickPointOnConveyorIsWhereTheFirstItemStops) {
  io::ScenarioResult loaded = io::load_scenario_file(kScenarios + "box_filling.yaml");
  ASSERT_TRUE(loaded.ok()) << loaded.problems().front().message;
  io::Scenario sc = *loaded;
  const auto object = [&](const std::string& id) -> io::ObjectSpec& {
    for (io::ObjectSpec& o : sc.objects)
      if (o.id == id) return o;
    throw std::runtime_error("no object " + id);
  };
  const io::ObjectSpec& marker = object("conveyor_marker");
  // The hold zone stops the centre at 0.6 − 0.133 = 0.467, before a 6 cm shell's rim meets the stop's face (0.47).
  std::optional<Vec3> g = app::pick_point_on_conveyor(sc, marker, 0.06, 0.05);
  ASSERT_TRUE(g);
  EXPECT_NEAR(g->x(), -0.083, 1e-9);
  EXPECT_NEAR(g->y(), 0.0, 1e-9);
  EXPECT_NEAR(g->z(), 0.40 + 0.025 - 0.4535, 1e-9);  // the item's mid-height below the marker
  // The same for a 5 cm shell: the hold zone, not the radius, sets where it stops.
  g = app::pick_point_on_conveyor(sc, marker, 0.05, 0.04);
  ASSERT_TRUE(g);
  EXPECT_NEAR(g->x(), -0.083, 1e-9);
  EXPECT_NEAR(g->z(), 0.40 + 0.02 - 0.4535, 1e-9);
  // A 7 cm shell meets the stop's face first: 0.50 − 0.035.
  g = app::pick_point_on_conveyor(sc, marker, 0.07, 0.05);
  ASSERT_TRUE(g);
  EXPECT_NEAR(g->x(), 0.465 - 0.55, 1e-9);
  // No hold zone: against the face.
  object("conveyor").hold_zone = 0.0;
  g = app::pick_point_on_conveyor(sc, marker, 0.06, 0.05);
  ASSERT_TRUE(g);
  EXPECT_NEAR(g->x(), 0.47 - 0.55, 1e-9);
  // A turned marker: the offset is in its frame.
  object("conveyor_marker").pose.rpy = Vec3(0, 0, M_PI / 2);
  g = app::pick_point_on_conveyor(sc, object("conveyor_marker"), 0.06, 0.05);
  ASSERT_TRUE(g);
  EXPECT_NEAR(g->x(), 0.0, 1e-9);
  EXPECT_NEAR(g->y(), 0.08, 1e-9);
  // A stopped belt, or a marker not on a conveyor: no answer (the cell keeps its grasp_offset).
  object("conveyor").belt_speed = 0.0;
  EXPECT_FALSE(app::pick_point_on_conveyor(sc, marker, 0.06, 0.05));
  io::ObjectSpec loose = marker;
  loose.parent.clear();
  EXPECT_FALSE(app::pick_point_on_conveyor(sc, loose, 0.06, 0.05));
}

}  // namespace
}  // namespace cellmate
