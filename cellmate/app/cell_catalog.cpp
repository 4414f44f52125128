// cellmate/app/cell_catalog.cpp — see cell_catalog.hpp.
#include "cellmate/app/cell_catalog.hpp"

#include <filesystem>
#include <fstream>

#include <algorithm>

#include "cellmate/cells/cell_params.hpp"
#include "cellmate/core/text.hpp"

namespace cellmate::app {
namespace {

/// One robot, sensor or object of the scenario as a role sees it.
struct Entity {
  std::string id;
  RoleKind kind;
  std::string type;   ///< sensor or object kind as the scenario spells it; "" for robots
  std::string robot;  ///< sensors: the robot it is attached to
};

std::vector<Entity> entities(const io::Scenario& s) {
  std::vector<Entity> out;
  for (const io::RobotSpec& r : s.robots) out.push_back({r.id, RoleKind::kRobot, "", ""});
  for (const io::SensorSpec& x : s.sensors) out.push_back({x.id, RoleKind::kSensor, io::to_string(x.kind), x.robot});
  for (const io::ObjectSpec& o : s.objects) out.push_back({o.id, RoleKind::kObject, io::to_string(o.kind), ""});
  return out;
}

bool accepts(const RoleInfo& r, const Entity& e) {
  if (e.kind != r.kind) return false;
  return r.types.empty() || std::find(r.types.begin(), r.types.end(), e.type) != r.types.end();
}

/// "a box", "an intensity_camera".
std::string a(const std::string& word) {
  return (!word.empty() && std::string("aeiou").find(word[0]) != std::string::npos ? "an " : "a ") + word;
}

std::string kinds_text(const RoleInfo& r) {
  if (r.types.empty()) return a(to_string(r.kind));
  std::string s;
  for (std::size_t i = 0; i < r.types.size(); ++i) s += (i ? " or " : "") + r.types[i];
  return a(s + " " + to_string(r.kind));
}

std::string names_text(const std::vector<std::string>& ids) {
  std::string s;
  for (std::size_t i = 0; i < ids.size(); ++i) s += (i ? ", " : "") + ids[i];
  return s;
}

// The cells' own rules beyond types and ranges.
void box_filling_rules(const io::Scenario& s, const std::map<std::string, std::string>& bound,
                       std::vector<io::Diagnostic>& out) {
  const auto p = s.params.find("reorganize");
  const bool reorganize = p != s.params.end() && std::holds_alternative<bool>(p->second) && std::get<bool>(p->second);
  if (!reorganize && !bound.count("conveyor") && !s.bindings.count("conveyor"))
    out.push_back(io::diagnostic_at(s, "cell",
                                    "cell box_filling fills from a conveyor: it needs a marker object for "
                                    "role 'conveyor' (or params: reorganize: true)"));
  // People through seed 001's pipeline (the default) need its cameras; the oracle is chosen explicitly.
  const auto ps = s.params.find("people_source");
  const bool oracle = ps != s.params.end() && std::holds_alternative<std::string>(ps->second) &&
                      std::get<std::string>(ps->second) == "oracle";
  if (!oracle)
    for (const char* role : {"people_depth", "people_thermal"})
      if (!bound.count(role) && !s.bindings.count(role))
        out.push_back(io::diagnostic_at(
            s, "cell",
            std::string("cell box_filling sees the co-worker through seed 001's people pipeline (people_source: "
                        "perceived, the default): it needs a ") +
                (std::string(role) == "people_depth" ? "depth" : "thermal") + " camera for role '" + role +
                "' (or params: people_source: oracle, the tracked skeleton)"));
  if (const auto a = bound.find("arm"); a != bound.end())
    for (const io::RobotSpec& r : s.robots)
      if (r.id == a->second) {
        const std::string at = s.bindings.count("arm") ? "bindings.arm=" : "cell";
        if (!r.gripper) out.push_back(io::diagnostic_at(s, at, "box_filling's arm '" + r.id + "' needs gripper: true"));
        if (r.control_mode != io::ControlMode::kTorque)
          out.push_back(io::diagnostic_at(s, at,
                                          "box_filling's arm '" + r.id +
                                              "' needs control_mode: torque "
                                              "(the impedance controller commands torques)"));
      }
}

void occlusion_pick_rules(const io::Scenario& s, const std::map<std::string, std::string>& bound,
                          std::vector<io::Diagnostic>& out) {
  const auto w = bound.find("worker"), c = bound.find("camera_arm");
  if (w != bound.end() && c != bound.end() && w->second == c->second)
    out.push_back(io::diagnostic_at(s, s.bindings.count("camera_arm") ? "bindings.camera_arm=" : "cell",
                                    "occlusion_pick's worker and camera_arm must be two robots"));
  for (const char* role : {"worker", "camera_arm"})
    if (const auto b = bound.find(role); b != bound.end())
      for (const io::RobotSpec& r : s.robots)
        if (r.id == b->second) {
          const std::string at = s.bindings.count(role) ? "bindings." + std::string(role) + "=" : "cell";
          if (r.control_mode != io::ControlMode::kPosition)
            out.push_back(io::diagnostic_at(
                s, at, "occlusion_pick's " + std::string(role) + " '" + r.id + "' needs control_mode: position"));
          if (std::string(role) == "worker" && !r.gripper)
            out.push_back(io::diagnostic_at(s, at, "occlusion_pick's worker '" + r.id + "' needs gripper: true"));
        }
}

// seed 001 P01: every robot is in the team, 2 to 4 of them, torque-controlled (the computed-torque inner loop).
void team_carry_rules(const io::Scenario& s, const std::map<std::string, std::string>&,
                      std::vector<io::Diagnostic>& out) {
  if (s.robots.size() < 2 || s.robots.size() > 4)
    out.push_back(io::diagnostic_at(
        s, "cell",
        "cell team_carry needs 2 to 4 robots (the team); the scenario has " + std::to_string(s.robots.size())));
  for (const io::RobotSpec& r : s.robots)
    if (r.control_mode != io::ControlMode::kTorque)
      out.push_back(io::diagnostic_at(s, "cell",
                                      "team_carry's robot '" + r.id +
                                          "' needs control_mode: torque "
                                          "(the computed-torque inner loop)"));
}

// seed 004: one position-controlled arm; a stored teaching names a file that exists.
void rzeppa_rules(const io::Scenario& s, const std::map<std::string, std::string>& bound,
                  std::vector<io::Diagnostic>& out) {
  if (s.robots.size() != 1)
    out.push_back(io::diagnostic_at(s, "cell",
                                    "cell rzeppa_assembly needs exactly one robot (the arm holding the "
                                    "joint); the scenario has " +
                                        std::to_string(s.robots.size())));
  if (const auto a = bound.find("arm"); a != bound.end())
    for (const io::RobotSpec& r : s.robots)
      if (r.id == a->second && r.control_mode != io::ControlMode::kPosition)
        out.push_back(io::diagnostic_at(s, s.bindings.count("arm") ? "bindings.arm=" : "cell",
                                        "rzeppa_assembly's arm '" + r.id +
                                            "' needs control_mode: position (seed 004: a position-controlled robot)"));
  const auto tm = s.params.find("teaching");
  const bool file = tm != s.params.end() && std::holds_alternative<std::string>(tm->second) &&
                    std::get<std::string>(tm->second) == "file";
  const auto tp = s.params.find("taught_points");
  if (file && tp == s.params.end())
    out.push_back(io::diagnostic_at(s, "params.teaching=", "teaching: file needs params: taught_points (a CSV)"));
  if (file && tp != s.params.end() && std::holds_alternative<std::string>(tp->second)) {
    const std::string path = resolve_scenario_path(s, std::get<std::string>(tp->second));
    if (!std::ifstream(path))
      out.push_back(io::diagnostic_at(s, "params.taught_points=", "taught points file '" + path + "' not found"));
  }
}

using Rules = void (*)(const io::Scenario&, const std::map<std::string, std::string>&, std::vector<io::Diagnostic>&);
Rules rules_of(io::CellType t) {
  if (t == io::CellType::kBoxFilling) return box_filling_rules;
  if (t == io::CellType::kOcclusionPick) return occlusion_pick_rules;
  if (t == io::CellType::kTeamCarry) return team_carry_rules;
  if (t == io::CellType::kRzeppaAssembly) return rzeppa_rules;
  return nullptr;
}

}  // namespace

const std::vector<CellDeclaration>& implemented_cells() {
  static const std::vector<CellDeclaration> cells = {
      {io::CellType::kBoxFilling, "box_filling",
       "seed 000: a Panda fills a box from a conveyor beside a co-worker (Alg. 1-2, adaptive impedance)",
       &cells::box_filling_params().params(), &cells::box_filling_params().roles()},
      {io::CellType::kOcclusionPick, "occlusion_pick",
       "seed 003: a Gen3 lite picks a tagged cube while a second arm's camera keeps the tags in sight",
       &cells::occlusion_pick_params().params(), &cells::occlusion_pick_params().roles()},
      {io::CellType::kTeamCarry, "team_carry",
       "seed 001 P01: mobile manipulators carry one load; trajectory scaling, then impedance, keep F >= F_min",
       &cells::team_carry_params().params(), &cells::team_carry_params().roles()},
      {io::CellType::kSsmCycle, "ssm_cycle",
       "seed 001: a robot on a cyclic path slowed and stopped by the people it perceives (P08 SSM, eqs. (1)-(2))",
       &cells::ssm_cycle_params().params(), &cells::ssm_cycle_params().roles()},
      {io::CellType::kRzeppaAssembly, "rzeppa_assembly",
       "seed 004: a position-controlled LWR opens, closes and pivots a Rzeppa joint's cage while the operator "
       "inserts the balls (taught arc, CLIK, admittance, wrench and vision stops)",
       &cells::rzeppa_assembly_params().params(), &cells::rzeppa_assembly_params().roles()},
      {io::CellType::kDemo, "demo", "every robot swings through waypoints, slowing and stopping for the co-worker",
       &cells::demo_params().params(), &cells::demo_params().roles()},
  };
  return cells;
}

std::string resolve_scenario_path(const io::Scenario& s, const std::string& path) {
  const std::filesystem::path p(path);
  if (p.is_absolute() || s.source.empty()) return path;
  return (std::filesystem::path(s.source).parent_path() / p).lexically_normal().string();
}

const CellDeclaration* find_cell(io::CellType type) {
  for (const CellDeclaration& c : implemented_cells())
    if (c.type == type) return &c;
  return nullptr;
}

std::map<std::string, std::string> resolve_roles(const io::Scenario& s, const std::vector<RoleInfo>& roles,
                                                 std::vector<io::Diagnostic>* problems) {
  const std::vector<Entity> all = entities(s);
  std::map<std::string, std::string> bound;
  const auto report = [&](const std::string& where, const std::string& msg) {
    if (problems) problems->push_back(io::diagnostic_at(s, where, msg));
  };
  // Explicit bindings first, so that an unbound role's candidates leave out what other roles took.
  for (const RoleInfo& r : roles) {
    const auto b = s.bindings.find(r.name);
    if (b == s.bindings.end()) continue;
    const auto e = std::find_if(all.begin(), all.end(), [&](const Entity& x) { return x.id == b->second; });
    const std::string at = "bindings." + r.name + "=";
    if (e == all.end()) {
      std::vector<std::string_view> ids;  // what it could be: of its kind, and not bound to another role
      for (const Entity& x : all)
        if (accepts(r, x) && std::none_of(s.bindings.begin(), s.bindings.end(),
                                          [&](const auto& kv) { return kv.first != r.name && kv.second == x.id; }))
          ids.push_back(x.id);
      std::string hint = did_you_mean(b->second, ids);
      if (hint.empty() && !ids.empty())
        hint = " (" + std::string(ids.size() == 1 ? "the one" : "the") + " candidate" + (ids.size() == 1 ? "" : "s") +
               ": " + names_text(std::vector<std::string>(ids.begin(), ids.end())) + ")";
      report(at, "role '" + r.name + "' is bound to '" + b->second + "', which the scenario does not have" + hint +
                     "; it needs " + kinds_text(r));
      continue;
    }
    if (!accepts(r, *e)) {
      report(at, "role '" + r.name + "' needs " + kinds_text(r) + "; '" + e->id + "' is " +
                     a(e->type.empty() ? std::string(to_string(e->kind)) : e->type));
      continue;
    }
    bound[r.name] = e->id;
  }
  for (const RoleInfo& r : roles) {
    if (s.bindings.count(r.name)) continue;
    std::vector<std::string> ids;
    for (const Entity& x : all) {
      if (!accepts(r, x)) continue;
      const bool taken = std::any_of(bound.begin(), bound.end(), [&](const auto& kv) { return kv.second == x.id; });
      if (!taken) ids.push_back(x.id);
    }
    if (ids.size() == 1) {
      bound[r.name] = ids[0];
    } else if (r.required && ids.empty()) {
      report("cell", "cell " + std::string(io::to_string(s.cell)) + " needs " + kinds_text(r) + " for role '" + r.name +
                         "' (" + r.doc + "); the scenario has none");
    } else if (!ids.empty()) {
      report("cell", "role '" + r.name + "' (" + kinds_text(r) + ") has " + std::to_string(ids.size()) +
                         " candidates (" + names_text(ids) + "): bind one, e.g. bindings: {" + r.name + ": " + ids[0] +
                         "}");
    }
  }
  // A sensor that must ride on another role's robot.
  for (const RoleInfo& r : roles) {
    if (r.on_robot_role.empty()) continue;
    const auto b = bound.find(r.name), robot = bound.find(r.on_robot_role);
    if (b == bound.end() || robot == bound.end()) continue;
    const auto e = std::find_if(all.begin(), all.end(), [&](const Entity& x) { return x.id == b->second; });
    if (e != all.end() && e->robot != robot->second) {
      report(s.bindings.count(r.name) ? "bindings." + r.name + "=" : "cell",
             "role '" + r.name + "': sensor '" + e->id + "' must be attached to robot '" + robot->second + "' (role '" +
                 r.on_robot_role + "')" + (e->robot.empty() ? "" : ", not '" + e->robot + "'"));
      bound.erase(b);
    }
  }
  return bound;
}

std::vector<io::Diagnostic> check_cell(const io::Scenario& s) {
  std::vector<io::Diagnostic> out;
  const CellDeclaration* c = find_cell(s.cell);
  if (!c) {
    std::string names;
    for (const CellDeclaration& d : implemented_cells()) names += (names.empty() ? "" : ", ") + d.name;
    out.push_back(io::diagnostic_at(
        s,
        "cell=", "cell '" + std::string(io::to_string(s.cell)) + "' has no implementation yet; implemented: " + names));
    return out;
  }
  std::vector<std::string_view> names;
  for (const ParamInfo& p : *c->params) names.push_back(p.name);
  for (const auto& [key, value] : s.params) {
    const auto p =
        std::find_if(c->params->begin(), c->params->end(), [&](const ParamInfo& x) { return x.name == key; });
    if (p == c->params->end()) {
      out.push_back(io::diagnostic_at(s, "params." + key,
                                      "unknown parameter '" + key + "' for cell " + c->name + did_you_mean(key, names) +
                                          " (cellmate params " + c->name + " lists them)"));
      continue;
    }
    if (std::string why = check_value(*p, value); !why.empty())
      out.push_back(io::diagnostic_at(s, "params." + key + "=", "parameter '" + key + "' " + why));
  }
  for (const ParamInfo& p : *c->params)
    if (p.required && !s.params.count(p.name))
      out.push_back(io::diagnostic_at(
          s, "cell",
          "cell " + c->name + " needs the parameter '" + p.name + "' (" + type_text(p) + ": " + p.doc + ")"));
  std::vector<std::string_view> roles;
  for (const RoleInfo& r : *c->roles) roles.push_back(r.name);
  for (const auto& [role, id] : s.bindings)
    if (std::find(roles.begin(), roles.end(), role) == roles.end())
      out.push_back(io::diagnostic_at(
          s, "bindings." + role,
          "unknown role '" + role + "' for cell " + c->name + did_you_mean(role, roles) +
              (roles.empty() ? "; it has no roles"
                             : "; roles: " + names_text(std::vector<std::string>(roles.begin(), roles.end())))));
  const auto bound = resolve_roles(s, *c->roles, &out);
  if (Rules rules = rules_of(s.cell)) rules(s, bound, out);
  std::stable_sort(out.begin(), out.end(), [](const io::Diagnostic& a, const io::Diagnostic& b) {
    return a.line != b.line ? a.line < b.line : a.column < b.column;
  });
  return out;
}

}  // namespace cellmate::app
