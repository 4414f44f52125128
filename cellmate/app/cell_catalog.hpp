// cellmate/app/cell_catalog.hpp — the cells cellmate implements, each with its declared parameters and roles
// (cellmate/cells/cell_params.hpp), and the check of a scenario against its cell's declaration: what `cellmate check`
// runs after the loader and what app::make_cell runs before it builds a cell.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "cellmate/core/params.hpp"
#include "cellmate/io/scenario.hpp"

namespace cellmate::app {

struct CellDeclaration {
  io::CellType type = io::CellType::kDemo;
  std::string name;     ///< as a scenario's `cell:` spells it
  std::string summary;  ///< one line
  const std::vector<ParamInfo>* params = nullptr;
  const std::vector<RoleInfo>* roles = nullptr;
};

/// The implemented cells, in the order `cellmate params` lists them.
const std::vector<CellDeclaration>& implemented_cells();
/// nullptr when `type` has no implementation yet.
const CellDeclaration* find_cell(io::CellType type);

/// A path a scenario's parameter names, relative to the scenario file's directory (absolute paths unchanged).
std::string resolve_scenario_path(const io::Scenario& s, const std::string& path);

/// Every problem of `s` against its cell's declaration, each at its position in the file: a cell without an
/// implementation, an unknown parameter (with "did you mean"), a value of the wrong type or out of range, a missing
/// required parameter, an unknown role, a binding to a missing id or to an entity of the wrong kind, a required role
/// that is unbound and has none or several candidates, and the cell's own rules (e.g. box_filling's gripper).
std::vector<io::Diagnostic> check_cell(const io::Scenario& s);

/// Role → id for `s` (explicit `bindings`, else the one entity of the role's kinds not bound to another role).
/// Roles that cannot be resolved are absent; check_cell says why.
std::map<std::string, std::string> resolve_roles(const io::Scenario& s, const std::vector<RoleInfo>& roles,
                                                 std::vector<io::Diagnostic>* problems = nullptr);

}  // namespace cellmate::app
