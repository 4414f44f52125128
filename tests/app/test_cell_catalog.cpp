// tests/app/test_cell_catalog.cpp — every cell's declared parameters and roles, and app::check_cell: what
// `cellmate check` refuses (with the position in the file) and what the factory applies.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cellmate/app/cell_catalog.hpp"
#include "cellmate/cells/cell_params.hpp"
#include "cellmate/io/scenario.hpp"

namespace cellmate {
namespace {

const std::string kScenarios = std::string(CELLMATE_SOURCE_DIR) + "/scenarios/";

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// 1-based line of the first occurrence of `needle` in `text`.
int line_of(const std::string& text, const std::string& needle) {
  const std::size_t at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << needle;
  return 1 + int(std::count(text.begin(), text.begin() + std::ptrdiff_t(at), '\n'));
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

std::vector<io::Diagnostic> check_text(const std::string& text) {
  io::ScenarioResult r = io::load_scenario_string(text, "t.yaml", kScenarios);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.problems().front().to_string());
  if (!r.ok()) return r.problems();
  return app::check_cell(*r);
}

std::string all(const std::vector<io::Diagnostic>& ds) {
  std::string s;
  for (const io::Diagnostic& d : ds) s += d.to_string() + "\n";
  return s;
}

const io::Diagnostic* find(const std::vector<io::Diagnostic>& ds, const std::string& part) {
  for (const io::Diagnostic& d : ds)
    if (d.message.find(part) != std::string::npos) return &d;
  return nullptr;
}

TEST(CellCatalog, EveryDeclarationIsCompleteAndItsDefaultsPassItsOwnCheck) {
  ASSERT_EQ(app::implemented_cells().size(), 6u);
  for (const app::CellDeclaration& c : app::implemented_cells()) {
    std::set<std::string> names;
    EXPECT_FALSE(c.params->empty()) << c.name;
    for (const ParamInfo& p : *c.params) {
      EXPECT_TRUE(names.insert(p.name).second) << c.name << ": duplicate " << p.name;
      EXPECT_FALSE(p.doc.empty()) << c.name << "." << p.name;
      EXPECT_EQ(p.name.find_first_not_of("abcdefghijklmnopqrstuvwxyz_0123456789"), std::string::npos) << p.name;
      if (p.default_value) {
        EXPECT_EQ(check_value(p, *p.default_value), "") << c.name << "." << p.name;
      }
    }
    for (const RoleInfo& r : *c.roles) EXPECT_FALSE(r.doc.empty()) << c.name << "." << r.name;
  }
  EXPECT_NE(app::find_cell(io::CellType::kRzeppaAssembly), nullptr);
  EXPECT_EQ(app::find_cell(io::CellType::kLaborFuselage), nullptr);
}

TEST(CellCatalog, EveryShippedScenarioPassesTheCheck) {
  for (const char* f :
       {"box_filling.yaml", "box_filling_stiff.yaml", "box_filling_fig10.yaml", "box_filling_fig10_stiff.yaml",
        "box_reorganize.yaml", "demo.yaml", "occlusion_pick_1.yaml", "occlusion_pick_6.yaml",
        "occlusion_pick_operator.yaml", "occlusion_pick_slip.yaml", "team_carry.yaml"}) {
    io::ScenarioResult r = io::load_scenario_file(kScenarios + f);
    ASSERT_TRUE(r.ok()) << f;
    EXPECT_EQ(all(app::check_cell(*r)), "") << f;
  }
}

// The examples: a mistyped name and a quoted number pass no longer, each with its position.
TEST(CellCatalog, AMistypedParameterAndAWrongTypeAreRefusedWhereTheyAreWritten) {
  const std::string base = read(kScenarios + "box_filling.yaml");
  const std::string text = replace(base, "  k_high: 1400", "  k_hihg: 1400");
  const std::string text2 = replace(text, "  k_low: 200", "  k_low: \"50\"");
  const auto ds = check_text(text2);
  const io::Diagnostic* typo = find(ds, "unknown parameter 'k_hihg'");
  ASSERT_NE(typo, nullptr) << all(ds);
  EXPECT_NE(typo->message.find("did you mean 'k_high'"), std::string::npos) << typo->message;
  EXPECT_EQ(typo->line, line_of(text2, "k_hihg"));
  EXPECT_EQ(typo->column, 3);
  const io::Diagnostic* type = find(ds, "parameter 'k_low' must be a number");
  ASSERT_NE(type, nullptr) << all(ds);
  EXPECT_EQ(type->line, line_of(text2, "k_low: \"50\""));
  EXPECT_EQ(type->column, 10);  // the value
  EXPECT_EQ(type->origin, "t.yaml");
}

TEST(CellCatalog, OutOfRangeValuesSayTheRangeAndTheUnit) {
  const std::string base = read(kScenarios + "box_filling.yaml");
  const auto ds = check_text(replace(base, "  place_force: 10.0", "  place_force: -3\n  max_retries: 1.5"));
  const io::Diagnostic* force = find(ds, "parameter 'place_force'");
  ASSERT_NE(force, nullptr) << all(ds);
  EXPECT_NE(force->message.find("must be > 0, ≤ 500 N, got -3"), std::string::npos) << force->message;
  ASSERT_NE(find(ds, "parameter 'max_retries' must be a whole number, got 1.5"), nullptr) << all(ds);
}

TEST(CellCatalog, RenamedCamerasBindByKindOrAreRefusedWhenABindingDangles) {
  std::string base = read(kScenarios + "box_filling.yaml");
  base = replace(base, "synced_with: top_depth", "synced_with: cam_depth");  // the grey stream follows the rename
  // Renamed in the sensors and bound by the user: fine.
  std::string renamed = replace(base, "id: top_depth", "id: cam_depth");
  renamed = replace(renamed, "box_depth: top_depth", "box_depth: cam_depth");
  EXPECT_EQ(all(check_text(renamed)), "");
  // Renamed in the sensors only: the binding dangles, with a suggestion.
  const std::string dangling = replace(base, "id: top_depth", "id: cam_depth");
  const auto ds = check_text(dangling);
  const io::Diagnostic* d = find(ds, "role 'box_depth' is bound to 'top_depth'");
  ASSERT_NE(d, nullptr) << all(ds);
  EXPECT_NE(d->message.find("(the one candidate: cam_depth); it needs a depth_camera sensor"), std::string::npos)
      << d->message;
  EXPECT_EQ(d->line, line_of(dangling, "box_depth: top_depth"));
  // Without the box's bindings: the one depth camera no other role took is the box camera, whatever its id; the
  // factory gets that id.
  io::ScenarioResult r = io::load_scenario_string(dangling, "t.yaml", kScenarios);
  ASSERT_TRUE(r.ok());
  io::Scenario s = *r;
  for (const char* role : {"box_depth", "box_grey", "wrench"}) s.bindings.erase(role);
  EXPECT_EQ(all(app::check_cell(s)), "");
  // With none at all, the box camera and the people camera are two candidates for each role: refused, not guessed.
  io::Scenario none = s;
  none.bindings.clear();
  EXPECT_NE(all(app::check_cell(none)).find("role 'box_depth' (a depth_camera sensor) has 2 candidates"),
            std::string::npos);
  const auto bound = app::resolve_roles(s, cells::box_filling_params().roles());
  EXPECT_EQ(bound.at("box_depth"), "cam_depth");
  EXPECT_EQ(bound.at("box_grey"), "top_grey");
  EXPECT_EQ(bound.at("wrench"), "ee_wrench");
  cells::BoxFillingParams p;
  EXPECT_EQ(cells::box_filling_params().apply(p, s.params, bound), "");
  EXPECT_EQ(p.depth_sensor, "cam_depth");
}

TEST(CellCatalog, ABindingOfTheWrongKindOrAnUnknownRoleIsRefused) {
  const std::string base = read(kScenarios + "box_filling.yaml");
  const std::string text = replace(replace(base, "box_depth: top_depth", "box_depth: top_grey"), "  box: box\n",
                                   "  box: box\n  conveyer: conveyor_marker\n");
  const auto ds = check_text(text);
  ASSERT_NE(find(ds, "role 'box_depth' needs a depth_camera sensor; 'top_grey' is an intensity_camera"), nullptr)
      << all(ds);
  const io::Diagnostic* role = find(ds, "unknown role 'conveyer'");
  ASSERT_NE(role, nullptr) << all(ds);
  EXPECT_NE(role->message.find("did you mean 'conveyor'"), std::string::npos);
}

TEST(CellCatalog, ABoxFillingScenarioWithoutRobotObjectsOrSensorsIsRefused) {
  const std::string text = "name: empty\ncell: box_filling\nduration: 10\n";
  const auto ds = check_text(text);
  for (const char* role : {"'arm'", "'wrench'", "'box_depth'", "'box_grey'", "'box'"})
    EXPECT_NE(find(ds, std::string("for role ") + role), nullptr) << role << "\n" << all(ds);
  ASSERT_NE(find(ds, "it needs a marker object for role 'conveyor'"), nullptr) << all(ds);
  for (const io::Diagnostic& d : ds) EXPECT_EQ(d.line, 2) << d.to_string();  // at `cell:`
}

TEST(CellCatalog, ACellWithoutImplementationIsRefusedAtItsName) {
  const auto ds = check_text("name: r\ncell: labor_fuselage\nduration: 10\n");
  ASSERT_EQ(ds.size(), 1u) << all(ds);
  EXPECT_NE(
      ds[0].message.find("has no implementation yet; implemented: box_filling, occlusion_pick, team_carry, ssm_cycle, "
                         "rzeppa_assembly, demo"),
      std::string::npos)
      << ds[0].message;
  EXPECT_EQ(ds[0].line, 2);
  EXPECT_EQ(ds[0].column, 7);
}

TEST(CellCatalog, OcclusionPickNeedsItsViewsAndBindsTwoArmsExplicitly) {
  const std::string base = read(kScenarios + "occlusion_pick_1.yaml");
  io::ScenarioResult r = io::load_scenario_string(base, "t.yaml", kScenarios);
  ASSERT_TRUE(r.ok());
  io::Scenario s = *r;
  s.bindings.clear();
  s.params.erase("camera_views");
  const auto ds = app::check_cell(s);
  ASSERT_NE(find(ds, "needs the parameter 'camera_views'"), nullptr) << all(ds);
  const io::Diagnostic* amb = find(ds, "role 'worker' (a robot) has 2 candidates (worker, camera_arm)");
  ASSERT_NE(amb, nullptr) << all(ds);
  // One arm bound: the other role takes the robot that is left; the camera follows the camera arm.
  s.bindings["worker"] = "worker";
  s.params["camera_views"] = std::vector<double>{0.38, 0.18, 1.15, 0.38, -0.03, 0.765};
  EXPECT_EQ(all(app::check_cell(s)), "");
  const auto bound = app::resolve_roles(s, cells::occlusion_pick_params().roles());
  EXPECT_EQ(bound.at("camera_arm"), "camera_arm");
  EXPECT_EQ(bound.at("camera"), "camera");
  // The camera must ride on the camera arm.
  s.bindings["worker"] = "camera_arm";
  const auto swapped = app::check_cell(s);
  ASSERT_NE(find(swapped, "sensor 'camera' must be attached to robot 'worker'"), nullptr) << all(swapped);
}

TEST(CellCatalog, ApplySetsTheDeclaredFields) {
  cells::BoxFillingParams p;
  const std::map<std::string, ParamValue> values = {{"k_high", 900.0},
                                                    {"max_retries", 4.0},
                                                    {"set_aside", std::vector<double>{0.2, 0.4, 0.75}},
                                                    {"adaptive_impedance", false},
                                                    {"max_hold", 5.0},
                                                    {"max_linear_velocity", 0.1},
                                                    {"grasp_offset", std::vector<double>{-0.07, 0.0, -0.02}}};
  ASSERT_EQ(cells::box_filling_params().apply(p, values, {{"box_grey", "grey"}}), "");
  EXPECT_EQ(p.impedance.k_high_N_per_m, 900.0);
  EXPECT_EQ(p.max_retries, 4);
  ASSERT_TRUE(p.set_aside);
  EXPECT_EQ(p.set_aside->y(), 0.4);
  EXPECT_FALSE(p.adaptive_impedance);
  ASSERT_TRUE(p.max_hold_s);
  EXPECT_EQ(*p.max_hold_s, 5.0);
  EXPECT_EQ(p.limits.max_linear_velocity_m_per_s, 0.1);
  EXPECT_EQ(p.grasp_offset_m.x(), -0.07);
  EXPECT_EQ(p.grey_sensor, "grey");
  // The factory never falls back to a default for a key that was given: a bad value is an error, not ignored.
  EXPECT_NE(cells::box_filling_params().apply(p, {{"k_high", std::string("1400")}}, {}), "");
  EXPECT_NE(cells::box_filling_params().apply(p, {{"k_hihg", 1400.0}}, {}), "");

  cells::OcclusionPickParams o;
  ASSERT_EQ(
      cells::occlusion_pick_params().apply(o,
                                           {{"method", std::string("baseline")},
                                            {"visible_tags", std::vector<double>{2, 3}},
                                            {"camera_views", std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9, 1, 1, 2}}},
                                           {}),
      "");
  EXPECT_EQ(o.method, cells::OcclusionMethod::kBaseline);
  EXPECT_EQ(o.visible_tags, (std::vector<int>{2, 3}));
  ASSERT_EQ(o.camera_views.size(), 2u);
  EXPECT_EQ(o.camera_views[1].second.z(), 2.0);
  EXPECT_NE(cells::occlusion_pick_params().apply(o, {{"method", std::string("baselin")}}, {}), "");
  EXPECT_NE(cells::occlusion_pick_params().apply(o, {{"visible_tags", std::vector<double>{1.5}}}, {}), "");
  EXPECT_NE(cells::occlusion_pick_params().apply(o, {{"camera_views", std::vector<double>{1, 2, 3}}}, {}), "");
}

}  // namespace
}  // namespace cellmate
