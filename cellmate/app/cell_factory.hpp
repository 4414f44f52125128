// cellmate/app/cell_factory.hpp — from a scenario to the cell that runs it: the top layer, which may include
// io (the scenario), sim (the world it describes) and cells (the logic). The CLI (`cellmate run`) and the tests
// build their cells here, so a test runs exactly the cell the command runs.
//
// What the factory reads: the scenario's `cell` type, its `params` (per cell; see the cell's Params struct), its
// objects (e.g. seed 000's box and conveyor marker) and, from the simulated world, what an integrator would read
// from the cell's drawings: the gripper's TCP and mass.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "cellmate/core/result.hpp"
#include "cellmate/hal/cell_interface.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/sim/simulation.hpp"

namespace cellmate::app {

/// The cell for `scenario` (as built into `sim`). Errors (kInvalidArgument, message prefixed with the scenario
/// file): a cell type without an implementation, a world the cell cannot work in (e.g. no box), bad params.
Result<std::unique_ptr<hal::Cell>> make_cell(const io::Scenario& scenario, const sim::Simulation& sim);

/// Where the first item on the conveyor that carries `marker` comes to rest, in the marker's frame (seed 000's
/// marker-to-grasp offset, from the cell's drawing): the item's centre at the belt's top plus half its `height`, in
/// the belt's middle, along the belt at the first of two stops — the hold zone (the belt halts while an item's centre
/// is within hold_zone of its downstream end) and the upstream face of a fixture under the marker (the end stop,
/// the item's rim against it). None: the marker is not on a moving conveyor, or the conveyor has neither stop.
std::optional<Vec3> pick_point_on_conveyor(const io::Scenario& s, const io::ObjectSpec& marker, double diameter,
                                           double height);

/// Internal to the factories: a bad scenario for a cell (make_cell turns it into an error).
struct FactoryError {
  std::string message;
};
/// Seed 003's cell (occlusion_pick_factory.cpp); throws FactoryError.
std::unique_ptr<hal::Cell> make_occlusion_pick(const io::Scenario& s, const sim::Simulation& sim);

}  // namespace cellmate::app
