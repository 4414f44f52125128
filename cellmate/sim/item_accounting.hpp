// cellmate/sim/item_accounting.hpp — where every item of a scenario is now, from the simulator's ground truth,
// so that no item is ever lost silently (the `items` block of a run's summary.json).
#pragma once

#include <nlohmann/json.hpp>

#include "cellmate/sim/simulation.hpp"

namespace cellmate::sim {

/// {"counts": {where: n}, "items": [{"id", "where", "position"}]} with where = "in_box:<id>" (inside a box's
/// footprint, below its rim), "on_conveyor:<id>", "held:<robot>" (at a gripper's TCP), "on:<table id>", or
/// "elsewhere" (e.g. on the floor). Also "in_box_from_coworker" (items the co-worker's script carries that are in a
/// box), "in_box_other" (the rest in boxes: the robot's placements and items that started there) and
/// "fill_ratio_area" {box id: items' footprint area / the box's inner area}. An item in a box also has "box_xy" (m,
/// in the box's inner bottom corner frame, x along the box's own x: Alg. 1's grid frame when x is the length), and
/// "boxes" [{"id", "position" (centre, world), "yaw" (rad, world z)}] says where each box ended.
nlohmann::json item_accounting(const Simulation& sim);

}  // namespace cellmate::sim
