// cellmate/cells/cell_params.hpp — each cell's parameters and roles, declared once (cellmate/core/params.hpp).
//
// A table names every field of the cell's params struct that a user may set from a scenario's `params`, with its
// unit, default (the struct's), range and one line of documentation, and the roles the scenario binds (`bindings`).
// Fields the factory reads from the world (box size, TCP, payload, marker id) are not parameters.
// `cellmate params CELL` prints these tables; docs/params/CELL.md is generated from them.
#pragma once

#include "cellmate/cells/box_filling.hpp"
#include "cellmate/cells/demo_cell.hpp"
#include "cellmate/cells/occlusion_pick.hpp"
#include "cellmate/cells/rzeppa_assembly.hpp"
#include "cellmate/cells/ssm_cycle.hpp"
#include "cellmate/cells/team_carry.hpp"
#include "cellmate/core/params.hpp"

namespace cellmate::cells {

/// seed 000's box_filling (roles: arm, wrench, box_depth, box_grey, box, conveyor).
const ParamTable<BoxFillingParams>& box_filling_params();
/// seed 003's occlusion_pick (roles: worker, camera_arm, camera, table).
const ParamTable<OcclusionPickParams>& occlusion_pick_params();
/// seed 001 P01's team_carry (roles: none; every robot of the scenario is in the team).
const ParamTable<TeamCarryCellParams>& team_carry_params();
/// The demo cell (roles: none; it drives every robot of the scenario).
const ParamTable<DemoCellParams>& demo_params();
/// Seed 001's SSM cycle (roles: arm, depth, depth2, thermal).
const ParamTable<SsmCycleParams>& ssm_cycle_params();
/// Seed 004's Rzeppa joint assembly (roles: arm, camera).
const ParamTable<RzeppaAssemblyParams>& rzeppa_assembly_params();

}  // namespace cellmate::cells
