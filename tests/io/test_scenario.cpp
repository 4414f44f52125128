// Scenario loader: the demo loads with its values; every class of error is reported at its exact
// file:line:column, all of them in one pass; defaults are what the header documents.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "cellmate/io/scenario.hpp"

namespace cellmate::io {
namespace {

const std::string kData = CELLMATE_TEST_DATA;
const std::string kScenarios = kData + "/scenarios/";
const std::string kDemo = kData + "/../../scenarios/demo.yaml";

std::vector<std::string> lines(const ScenarioResult& r) {
  std::vector<std::string> out;
  for (const Diagnostic& d : r.problems()) out.push_back(d.to_string());
  return out;
}

std::string all(const ScenarioResult& r) {
  std::string s;
  for (const std::string& l : lines(r)) s += l + "\n";
  return s;
}

/// True when some problem is at line:column and its message contains `needle`.
bool has(const ScenarioResult& r, int line, int column, const std::string& needle) {
  for (const Diagnostic& d : r.problems())
    if (d.line == line && d.column == column && d.message.find(needle) != std::string::npos) return true;
  return false;
}

const std::string kHead = "name: t\ncell: demo\nduration: 5\n";  // lines 1-3

ScenarioResult load(const std::string& body) { return load_scenario_string(kHead + body, "t.yaml", kData); }

TEST(Scenario, DemoLoadsWithItsValues) {
  const ScenarioResult r = load_scenario_file(kDemo);
  ASSERT_TRUE(r.ok()) << all(r);
  const Scenario& s = *r;
  EXPECT_EQ(s.name, "demo");
  EXPECT_EQ(s.cell, CellType::kDemo);
  EXPECT_DOUBLE_EQ(s.duration_s, 30.0);
  EXPECT_EQ(s.seed, 42u);
  EXPECT_DOUBLE_EQ(s.timestep_s, 0.001);
  ASSERT_EQ(s.robots.size(), 1u);
  EXPECT_EQ(s.robots[0].model, "panda");
  EXPECT_EQ(s.robots[0].dof, 7);
  EXPECT_EQ(s.robots[0].initial_q.size(), 7u);
  EXPECT_DOUBLE_EQ(s.robots[0].initial_q[3], -2.356);
  EXPECT_DOUBLE_EQ(s.robots[0].base.xyz.z(), 0.75);
  EXPECT_TRUE(s.robots[0].gripper);
  EXPECT_EQ(s.robots[0].control_mode, ControlMode::kTorque);
  ASSERT_EQ(s.objects.size(), 8u);
  EXPECT_EQ(s.objects[1].kind, ObjectKind::kBox);
  EXPECT_EQ(s.objects[1].parent, "table");
  EXPECT_FALSE(s.objects[1].fixed);  // boxes are free by default
  EXPECT_DOUBLE_EQ(s.objects[1].wall_thickness, 0.005);
  EXPECT_DOUBLE_EQ(s.objects[2].belt_speed, 0.03);
  EXPECT_TRUE(s.objects[2].fixed);
  EXPECT_DOUBLE_EQ(s.objects[3].temperature_C, 30.0);
  EXPECT_DOUBLE_EQ(s.objects[4].temperature_C, 22.0);  // ambient by default
  EXPECT_EQ(s.objects[7].kind, ObjectKind::kMarker);
  EXPECT_EQ(s.objects[7].dictionary, MarkerDictionary::kAruco4x4_50);
  EXPECT_EQ(s.objects[7].marker_id, 7);
  EXPECT_TRUE(s.objects[7].fixed);
  int cylinders = 0;
  for (const ObjectSpec& o : s.objects) cylinders += o.kind == ObjectKind::kItem && o.shape == ItemShape::kCylinder;
  EXPECT_EQ(cylinders, 4);
  ASSERT_EQ(s.sensors.size(), 6u);
  EXPECT_EQ(s.sensors[1].kind, SensorKind::kWrench);
  EXPECT_DOUBLE_EQ(s.sensors[1].wrench_bias[2], 1.0);
  EXPECT_EQ(s.sensors[2].kind, SensorKind::kDepthCamera);
  EXPECT_EQ(s.sensors[2].camera.width, 160);
  EXPECT_DOUBLE_EQ(s.sensors[2].camera.fx, 150.0);
  EXPECT_DOUBLE_EQ(s.sensors[2].camera.invalid_pixel_fraction, 0.01);
  EXPECT_EQ(s.sensors[2].noise.type, NoiseType::kGaussian);
  // fov_y = 0.9 rad over 240 rows: fy = 120 / tan(0.45), principal point in the centre.
  EXPECT_NEAR(s.sensors[3].camera.fy, 120.0 / std::tan(0.45), 1e-9);
  EXPECT_DOUBLE_EQ(s.sensors[3].camera.cx, 160.0);
  EXPECT_EQ(s.sensors[3].link, "panda_link7");
  ASSERT_TRUE(s.human.has_value());
  EXPECT_EQ(s.human->id, "worker");
  ASSERT_EQ(s.human->script.size(), 9u);
  EXPECT_EQ(s.human->script[0].type, ActionType::kWalkTo);
  EXPECT_DOUBLE_EQ(s.human->script[0].start_s, 1.0);
  EXPECT_DOUBLE_EQ(s.human->script[0].randomize.speed_max, 1.5);
  EXPECT_EQ(s.human->script[2].type, ActionType::kPickPlace);
  EXPECT_EQ(s.human->script[4].type, ActionType::kRemoveItem);
  EXPECT_EQ(s.human->script[4].object, "item4");
  EXPECT_EQ(s.human->script[5].type, ActionType::kPushBox);
  EXPECT_EQ(s.human->script[6].type, ActionType::kLeaveZone);
  EXPECT_LT(s.human->script[1].start_s, 0.0);  // no `at`: right after the previous action
  ASSERT_EQ(s.params.size(), 2u);              // the demo cell's declared parameters (cellmate params demo)
  EXPECT_DOUBLE_EQ(std::get<double>(s.params.at("segment_time")), 2.0);
  EXPECT_DOUBLE_EQ(std::get<double>(s.params.at("stop_distance")), 0.4);
  ASSERT_EQ(s.faults.size(), 1u);
  EXPECT_EQ(s.faults[0].kind, FaultKind::kSensorStale);
  EXPECT_EQ(s.faults[0].target, "ee_wrench");
  EXPECT_DOUBLE_EQ(s.faults[0].start_s, 6.0);
  EXPECT_DOUBLE_EQ(s.faults[0].duration_s, 0.05);
}

TEST(Scenario, MinimalFileTakesTheDocumentedDefaults) {
  const ScenarioResult r = load_scenario_file(kScenarios + "minimal.yaml");
  ASSERT_TRUE(r.ok()) << all(r);
  EXPECT_EQ(r->cell, CellType::kDemo);
  EXPECT_EQ(r->seed, 0u);
  EXPECT_DOUBLE_EQ(r->timestep_s, 0.001);  // 1 kHz physics
  EXPECT_TRUE(r->robots.empty() && r->objects.empty() && r->sensors.empty() && r->faults.empty());
  EXPECT_FALSE(r->human.has_value());
}

TEST(Scenario, OmittedKeysEqualTheStructDefaults) {
  // Load an entity of each kind with only its required keys and compare with a default-built one.
  const ScenarioResult r = load(
      "robots: [{id: a, model: lwr4}]\n"
      "objects: [{id: t, kind: table, size: [1, 1, 1]}]\n"
      "sensors: [{id: j, kind: joint_state, robot: a}, {id: c, kind: thermal_camera, width: 8, height: 6, "
      "fov_y: 1}]\n"
      "human: {script: [{action: stand, duration: 1}]}\n");
  ASSERT_TRUE(r.ok()) << all(r);
  const RobotSpec rd;
  EXPECT_DOUBLE_EQ(r->robots[0].control_rate_Hz, rd.control_rate_Hz);
  EXPECT_EQ(r->robots[0].control_mode, rd.control_mode);
  EXPECT_EQ(r->robots[0].gripper, rd.gripper);
  EXPECT_TRUE(r->robots[0].initial_q.empty());
  EXPECT_TRUE(r->robots[0].base.xyz.isZero() && r->robots[0].base.rpy.isZero());
  const ObjectSpec od;
  EXPECT_DOUBLE_EQ(r->objects[0].mass, od.mass);
  EXPECT_DOUBLE_EQ(r->objects[0].friction, od.friction);
  EXPECT_TRUE(r->objects[0].fixed);
  const SensorSpec sd;
  EXPECT_DOUBLE_EQ(r->sensors[0].rate_Hz, sd.rate_Hz);
  EXPECT_EQ(r->sensors[0].noise.type, NoiseType::kNone);
  EXPECT_DOUBLE_EQ(r->sensors[1].rate_Hz, 30.0);  // cameras default to 30 Hz
  const CameraSpec cd;
  EXPECT_DOUBLE_EQ(r->sensors[1].camera.near, cd.near);
  EXPECT_DOUBLE_EQ(r->sensors[1].camera.far, cd.far);
  const HumanSpec hd;
  EXPECT_EQ(r->human->id, hd.id);
  EXPECT_DOUBLE_EQ(r->human->avatar.height, hd.avatar.height);
  const HumanAction ad;
  EXPECT_DOUBLE_EQ(r->human->script[0].speed, ad.speed);
  EXPECT_EQ(r->human->script[0].hand, ad.hand);
}

TEST(Scenario, RoundTripThroughYaml) {
  // Loading what to_yaml() writes gives the same scenario: its YAML is a fixed point, and the values
  // (defaults included, written out explicitly) survive bit for bit.
  for (const std::string& file : {kDemo, kScenarios + "minimal.yaml", kScenarios + "urdf_robot.yaml"}) {
    const ScenarioResult a = load_scenario_file(file);
    ASSERT_TRUE(a.ok()) << all(a);
    const std::string yaml = to_yaml(*a);
    const ScenarioResult b = load_scenario_string(yaml, "round_trip.yaml");
    ASSERT_TRUE(b.ok()) << all(b) << yaml;
    EXPECT_EQ(to_yaml(*b), yaml) << file;
    EXPECT_EQ(b->timestep_s, a->timestep_s);
    EXPECT_EQ(b->seed, a->seed);
    EXPECT_EQ(b->robots.size(), a->robots.size());
    for (size_t i = 0; i < a->robots.size(); ++i) EXPECT_EQ(b->robots[i].initial_q, a->robots[i].initial_q);
    for (size_t i = 0; i < a->sensors.size(); ++i) {
      EXPECT_EQ(b->sensors[i].camera.fy, a->sensors[i].camera.fy);
      EXPECT_EQ(b->sensors[i].wrench_bias, a->sensors[i].wrench_bias);
    }
    EXPECT_EQ(b->params, a->params);
  }
  // A string parameter that looks like a number stays a string.
  Scenario s;
  s.name = "p";
  s.duration_s = 1;
  s.params["version"] = std::string("1.10");
  s.params["flag"] = std::string("true");
  const ScenarioResult r = load_scenario_string(to_yaml(s), "p.yaml");
  ASSERT_TRUE(r.ok()) << all(r);
  EXPECT_EQ(std::get<std::string>(r->params.at("version")), "1.10");
  EXPECT_EQ(std::get<std::string>(r->params.at("flag")), "true");
}

// Parameter values of every kind, bindings, and where each was written (for check_cell's messages).
TEST(Scenario, ParamsAndBindingsKeepTheirKindsAndPositions) {
  const std::string text =
      "name: p\ncell: demo\nduration: 1\nbindings:\n  arm: a1\nparams:\n  speed: 0.25\n  flag: true\n"
      "  mode: fast\n  gains: [1, 2, 3]\n";
  const ScenarioResult r = load_scenario_string(text, "p.yaml");
  ASSERT_TRUE(r.ok()) << all(r);
  EXPECT_EQ(std::get<double>(r->params.at("speed")), 0.25);
  EXPECT_TRUE(std::get<bool>(r->params.at("flag")));
  EXPECT_EQ(std::get<std::string>(r->params.at("mode")), "fast");
  EXPECT_EQ(std::get<std::vector<double>>(r->params.at("gains")).size(), 3u);
  EXPECT_EQ(r->bindings.at("arm"), "a1");
  const auto at = [&](const std::string& k) { return std::pair(r->positions.at(k).line, r->positions.at(k).column); };
  EXPECT_EQ(at("cell"), std::pair(2, 1));
  EXPECT_EQ(at("cell="), std::pair(2, 7));
  EXPECT_EQ(at("bindings.arm"), std::pair(5, 3));
  EXPECT_EQ(at("bindings.arm="), std::pair(5, 8));
  EXPECT_EQ(at("params.gains"), std::pair(10, 3));
  EXPECT_EQ(at("params.gains="), std::pair(10, 10));
  const Diagnostic d = diagnostic_at(*r, "params.speed=", "bad\nvalue");
  EXPECT_EQ(d.to_string(), "p.yaml:7:10: bad?value");
  // Round trip keeps the bindings.
  const ScenarioResult b = load_scenario_string(to_yaml(*r), "p2.yaml");
  ASSERT_TRUE(b.ok()) << all(b);
  EXPECT_EQ(b->bindings, r->bindings);
  // A binding must name an id.
  const ScenarioResult bad =
      load_scenario_string("name: p\ncell: demo\nduration: 1\nbindings:\n  arm: [1]\n", "b.yaml");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(all(bad).find("b.yaml:5:8: binding 'arm' must be the id of a robot, sensor or object"), std::string::npos)
      << all(bad);
}

TEST(Scenario, UrdfRobotIsResolvedRelativeToTheFile) {
  const ScenarioResult r = load_scenario_file(kScenarios + "urdf_robot.yaml");
  ASSERT_TRUE(r.ok()) << all(r);
  EXPECT_EQ(r->robots[0].dof, 3);
  EXPECT_NE(r->robots[0].urdf.find("rrp_arm.urdf"), std::string::npos);
}

TEST(Scenario, EveryProblemOfAFileIsReportedAtItsPosition) {
  const ScenarioResult r = load_scenario_file(kScenarios + "bad_many.yaml");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.problems().size(), 15u) << all(r);
  EXPECT_TRUE(has(r, 3, 7, "did you mean 'box_filling'")) << all(r);
  EXPECT_TRUE(has(r, 4, 11, "duration is 0, must be > 0"));
  EXPECT_TRUE(has(r, 5, 1, "unknown key 'sead'"));
  EXPECT_TRUE(has(r, 5, 1, "did you mean 'seed'"));
  EXPECT_TRUE(has(r, 5, 1, "allowed: name, cell, duration"));
  EXPECT_TRUE(has(r, 8, 12, "unknown robot model 'ur5'"));
  EXPECT_TRUE(has(r, 8, 12, "panda, gen3_lite, lwr4"));
  EXPECT_TRUE(has(r, 9, 5, "duplicate robot id 'arm'"));
  EXPECT_TRUE(has(r, 11, 16, "initial_q has 2 values, robot 'panda' has 7 joints"));
  EXPECT_TRUE(has(r, 16, 11, "mass is -2"));
  EXPECT_TRUE(has(r, 21, 13, "height must be a finite number"));
  EXPECT_TRUE(has(r, 25, 12, "width is 0"));
  EXPECT_TRUE(has(r, 30, 12, "unknown robot 'nobody'"));
  EXPECT_TRUE(has(r, 31, 11, "rate is -5"));
  EXPECT_TRUE(has(r, 36, 14, "speed is 2.5"));
  EXPECT_TRUE(has(r, 37, 7, "missing required key 'duration' for action stand"));
  EXPECT_TRUE(has(r, 40, 13, "needs a camera"));
  EXPECT_TRUE(has(r, 43, 1, "unknown key 'mesh_file'"));
  // In file order, each one line starting with the file name.
  for (size_t i = 1; i < r.problems().size(); ++i) EXPECT_LE(r.problems()[i - 1].line, r.problems()[i].line);
  for (const std::string& l : lines(r)) {
    EXPECT_EQ(l.rfind(kScenarios + "bad_many.yaml:", 0), 0u) << l;
    EXPECT_EQ(l.find('\n'), std::string::npos);
  }
}

TEST(Scenario, SyntaxErrorHasItsPosition) {
  const ScenarioResult r = load_scenario_file(kScenarios + "bad_syntax.yaml");
  ASSERT_EQ(r.problems().size(), 1u) << all(r);
  EXPECT_EQ(r.problems()[0].line, 5);
  EXPECT_EQ(r.problems()[0].column, 1);
  EXPECT_NE(r.problems()[0].message.find("end of sequence flow not found"), std::string::npos);
  const ScenarioResult tab = load_scenario_string("name: x\n\tcell: demo\n", "tab.yaml");
  ASSERT_FALSE(tab.ok());
  EXPECT_EQ(tab.problems()[0].line, 2) << all(tab);
}

TEST(Scenario, WrongTypes) {
  const ScenarioResult r = load_scenario_file(kScenarios + "bad_types.yaml");
  ASSERT_EQ(r.problems().size(), 6u) << all(r);
  EXPECT_TRUE(has(r, 4, 11, "duration must be a number, not 'ten'")) << all(r);
  EXPECT_TRUE(has(r, 5, 7, "seed must be an integer"));
  EXPECT_TRUE(has(r, 9, 11, "base must be a map"));
  EXPECT_TRUE(has(r, 10, 16, "initial_q must be a list of numbers"));
  EXPECT_TRUE(has(r, 11, 14, "gripper must be true or false"));
  EXPECT_TRUE(has(r, 12, 10, "objects must be a list"));
}

TEST(Scenario, MissingReferencedFiles) {
  const ScenarioResult r = load_scenario_file(kScenarios + "bad_files.yaml");
  ASSERT_EQ(r.problems().size(), 2u) << all(r);
  EXPECT_TRUE(has(r, 7, 11, "file 'no_such_robot.urdf' not found")) << all(r);
  EXPECT_TRUE(has(r, 12, 11, "file 'meshes/missing_tool.stl' not found"));
}

TEST(Scenario, MissingRequiredKeys) {
  const ScenarioResult top = load_scenario_string("seed: 1\n", "m.yaml");
  EXPECT_TRUE(has(top, 1, 1, "missing required key 'name'")) << all(top);
  EXPECT_TRUE(has(top, 1, 1, "missing required key 'cell'"));
  EXPECT_TRUE(has(top, 1, 1, "missing required key 'duration'"));
  const ScenarioResult r = load(
      "objects:\n  - kind: box\n    size: [1, 1, 1]\n  - id: c\n    kind: item\n    "
      "shape: cylinder\n    radius: 0.1\n");
  EXPECT_TRUE(has(r, 5, 5, "missing required key 'id' in an object")) << all(r);
  EXPECT_TRUE(has(r, 7, 5, "missing required key 'height' for a item"));
}

TEST(Scenario, OutOfRangeValues) {
  const ScenarioResult r = load(
      "timestep: 0\n"                                                                                         // 4
      "sensors:\n"                                                                                            // 5
      "  - {id: c, kind: depth_camera, width: 64, height: 0, fov_y: 4, rate: 30}\n"                           // 6
      "  - {id: d, kind: depth_camera, width: 64.5, height: 8, intrinsics: {fx: -1, fy: 1, cx: 0, cy: 0}}\n"  // 7
      "  - {id: e, kind: intensity_camera, width: 8, height: 8, fov_y: 1, invalid_pixel_fraction: 1}\n"       // 8
      "objects:\n"                                                                                            // 9
      "  - {id: t, kind: table, size: [1, 1, 1], friction: -0.1, mass: nan}\n"                                // 10
      "human:\n"                                                                                              // 11
      "  script:\n"                                                                                           // 12
      "    - {action: walk_to, target: [0, 0, 0], randomize: {speed_range: [1, 2.5]}}\n"                      // 13
      "    - {action: stand, duration: -1, at: 9}\n");                                                        // 14
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 4, 11, "timestep is 0")) << all(r);
  EXPECT_TRUE(has(r, 6, 52, "height is 0"));
  EXPECT_TRUE(has(r, 6, 62, "fov_y is 4"));
  EXPECT_TRUE(has(r, 7, 40, "whole number of pixels"));
  EXPECT_TRUE(has(r, 7, 74, "fx is -1"));
  EXPECT_TRUE(has(r, 8, 92, "invalid_pixel_fraction is 1"));
  EXPECT_TRUE(has(r, 10, 53, "friction is -0.1"));
  EXPECT_TRUE(has(r, 10, 65, "mass must be a finite number, not nan"));
  EXPECT_TRUE(has(r, 13, 69, "speed_range must be"));
  EXPECT_TRUE(has(r, 14, 33, "duration is -1"));
  EXPECT_TRUE(has(r, 14, 41, "at is 9 s, after the end of the run"));
}

TEST(Scenario, CameraLatencyIsAtMostOnePeriod) {
  const ScenarioResult r = load(
      "robots: [{id: a, model: panda}]\n"                                                          // 4
      "sensors:\n"                                                                                 // 5
      "  - {id: c, kind: depth_camera, width: 8, height: 8, fov_y: 1, rate: 30, latency: 0.05}\n"  // 6
      "  - {id: d, kind: depth_camera, width: 8, height: 8, fov_y: 1, latency: -0.01}\n"           // 7
      "  - {id: e, kind: joint_state, robot: a, latency: 0.01}\n");                                // 8
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 6, 83, "latency is 0.05")) << all(r);
  EXPECT_TRUE(has(r, 7, 73, "latency is -0.01"));
  EXPECT_TRUE(has(r, 8, 5, "key 'latency' does not apply to a joint_state sensor"));
  const ScenarioResult ok =
      load("sensors: [{id: c, kind: depth_camera, width: 8, height: 8, fov_y: 1, rate: 30, latency: 0.033}]\n");
  ASSERT_TRUE(ok.ok()) << all(ok);
  EXPECT_DOUBLE_EQ(ok->sensors[0].camera.latency_s, 0.033);
}

TEST(Scenario, CameraCalibrationErrorIsTwoStandardDeviations) {
  const ScenarioResult r = load(
      "robots: [{id: a, model: panda}]\n"                                                                    // 4
      "sensors:\n"                                                                                           // 5
      "  - {id: c, kind: depth_camera, width: 8, height: 8, fov_y: 1, calibration_error: [0.002, -0.01]}\n"  // 6
      "  - {id: d, kind: depth_camera, width: 8, height: 8, fov_y: 1, calibration_error: [0.002]}\n"         // 7
      "  - {id: e, kind: joint_state, robot: a, calibration_error: [0.01, 0.01]}\n");                        // 8
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 6, 83, "calibration_error is [translation m, rotation rad]")) << all(r);
  EXPECT_TRUE(has(r, 7, 83, "calibration_error must have 2 numbers")) << all(r);
  EXPECT_TRUE(has(r, 8, 5, "key 'calibration_error' does not apply to a joint_state sensor"));
  const ScenarioResult ok = load(
      "sensors: [{id: c, kind: depth_camera, width: 8, height: 8, fov_y: 1, calibration_error: [0.002, 0.0035]}]\n");
  ASSERT_TRUE(ok.ok()) << all(ok);
  EXPECT_DOUBLE_EQ(ok->sensors[0].camera.calibration_error_m, 0.002);
  EXPECT_DOUBLE_EQ(ok->sensors[0].camera.calibration_error_rad, 0.0035);
}

// synced_with names another camera (anywhere in the list, with a did-you-mean), not itself, not a synced one, not
// slower; a camera at the mount of a depth camera renders with it (tests/sim/test_simulation.cpp).
TEST(Scenario, CameraSyncedWithNamesAnotherCamera) {
  const std::string c = "kind: intensity_camera, width: 8, height: 8, fov_y: 1";
  const ScenarioResult r = load(
      "robots: [{id: a, model: panda}]\n"  // 4
      "sensors:\n"                         // 5
      "  - {id: g1, " +
      c +
      ", rate: 10, synced_with: depht}\n"  // 6
      "  - {id: g2, " +
      c +
      ", rate: 10, synced_with: g2}\n"  // 7
      "  - {id: g3, " +
      c +
      ", rate: 10, synced_with: j}\n"  // 8
      "  - {id: g4, " +
      c +
      ", rate: 10, synced_with: g5}\n"  // 9
      "  - {id: g5, " +
      c +
      ", rate: 10, synced_with: depth}\n"  // 10
      "  - {id: g6, " +
      c +
      ", rate: 60, synced_with: depth}\n"                                               // 11
      "  - {id: depth, kind: depth_camera, width: 8, height: 8, fov_y: 1, rate: 30}\n"  // 12
      "  - {id: j, kind: joint_state, robot: a}\n");                                    // 13
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 6, 92, "unknown sensor 'depht' (did you mean 'depth'?)")) << all(r);
  EXPECT_TRUE(has(r, 7, 92, "synced_with names the camera itself")) << all(r);
  EXPECT_TRUE(has(r, 8, 92, "synced_with names 'j', a joint_state sensor: it must be a camera")) << all(r);
  EXPECT_TRUE(has(r, 9, 92, "synced_with names 'g5', which is synced with 'depth' itself")) << all(r);
  EXPECT_TRUE(has(r, 11, 92, "rate 60 Hz is above the rate of 'depth' (30 Hz)")) << all(r);
  EXPECT_EQ(r.problems().size(), 5u) << all(r);
  const ScenarioResult ok = load("sensors:\n  - {id: g, " + c +
                                 ", rate: 10, synced_with: d}\n"
                                 "  - {id: d, kind: depth_camera, width: 8, height: 8, fov_y: 1, rate: 30}\n");
  ASSERT_TRUE(ok.ok()) << all(ok);
  EXPECT_EQ(ok->sensors[0].camera.synced_with, "d");
  const ScenarioResult back = load_scenario_string(to_yaml(*ok), "round_trip.yaml");
  ASSERT_TRUE(back.ok()) << all(back);
  EXPECT_EQ(back->sensors[0].camera.synced_with, "d");
  EXPECT_TRUE(back->sensors[1].camera.synced_with.empty());
}

// A camera's renderer: raster (the default) or ray_cast; anything else is refused at its position with a
// did-you-mean, and a non-camera sensor may not have one.
TEST(Scenario, CameraRendererIsRasterOrRayCast) {
  const ScenarioResult ok = load(
      "sensors:\n"
      "  - {id: a, kind: depth_camera, width: 8, height: 8, fov_y: 1}\n"
      "  - {id: b, kind: intensity_camera, width: 8, height: 8, fov_y: 1, renderer: ray_cast}\n");
  ASSERT_TRUE(ok.ok()) << all(ok);
  EXPECT_EQ(ok->sensors[0].camera.renderer, CameraRendering::kRaster);
  EXPECT_EQ(ok->sensors[1].camera.renderer, CameraRendering::kRayCast);
  const ScenarioResult back = load_scenario_string(to_yaml(*ok), "back.yaml");
  ASSERT_TRUE(back.ok()) << all(back);
  EXPECT_EQ(back->sensors[1].camera.renderer, CameraRendering::kRayCast);
  const ScenarioResult r = load(
      "robots: [{id: arm, model: panda}]\n"                                                  // 4
      "sensors:\n"                                                                           // 5
      "  - {id: c, kind: depth_camera, width: 8, height: 8, fov_y: 1, renderer: raycast}\n"  // 6
      "  - {id: j, kind: joint_state, robot: arm, renderer: raster}\n");                     // 7
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 6, 74, "unknown renderer 'raycast' (did you mean 'ray_cast'?)")) << all(r);
  EXPECT_TRUE(has(r, 6, 74, "one of: raster, ray_cast"));
  EXPECT_TRUE(has(r, 7, 5, "key 'renderer' does not apply to a joint_state sensor")) << all(r);
}

TEST(Scenario, RatesAndScriptTimesAreConsistent) {
  const ScenarioResult r = load(
      "timestep: 0.002\n"                                                                                // 4
      "robots: [{id: a, model: sia5f, control_rate: 1000}]\n"                                            // 5
      "sensors: [{id: j, kind: joint_state, robot: a, rate: 600}]\n"                                     // 6
      "human: {script: [{action: stand, at: 2, duration: 1}, {action: stand, at: 1, duration: 1}]}\n");  // 7
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 5, 46, "control_rate is 1000 Hz, above the physics rate 500 Hz")) << all(r);
  EXPECT_TRUE(has(r, 6, 54, "rate is 600 Hz, above the physics rate 500 Hz"));
  EXPECT_TRUE(has(r, 7, 75, "at is 1 s, before an earlier action's start (2 s)"));
  EXPECT_EQ(r.problems().size(), 3u);
}

TEST(Scenario, ImageLogRateIsPositiveAndAtMostTheCameraRate) {
  const ScenarioResult r = load(
      "sensors:\n"                                                                                // 4
      "  - {id: a, kind: depth_camera, rate: 10, log_rate: 20, width: 8, height: 6, fov_y: 1}\n"  // 5
      "  - {id: b, kind: depth_camera, rate: 10, log_rate: 0, width: 8, height: 6, fov_y: 1}\n"   // 6
      "  - {id: c, kind: joint_state, robot: x, log_rate: 1}\n");  // robot x: unknown, also reported // 7
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 5, 53, "log_rate is 20 Hz, above the camera's rate 10 Hz")) << all(r);
  EXPECT_TRUE(has(r, 6, 53, "log_rate is 0, must be > 0")) << all(r);
  EXPECT_TRUE(has(r, 7, 5, "key 'log_rate' does not apply to a joint_state sensor")) << all(r);
  const ScenarioResult ok = load(
      "sensors:\n"
      "  - {id: a, kind: depth_camera, rate: 30, width: 8, height: 6, fov_y: 1}\n"
      "  - {id: b, kind: depth_camera, rate: 1, width: 8, height: 6, fov_y: 1}\n"
      "  - {id: c, kind: depth_camera, rate: 30, log_rate: 30, width: 8, height: 6, fov_y: 1}\n");
  ASSERT_TRUE(ok.ok()) << all(ok);
  EXPECT_DOUBLE_EQ(image_log_rate_Hz(ok->sensors[0]), kDefaultImageLogRate_Hz);  // 2 Hz
  EXPECT_DOUBLE_EQ(image_log_rate_Hz(ok->sensors[1]), 1.0);                      // the rate, when lower
  EXPECT_DOUBLE_EQ(image_log_rate_Hz(ok->sensors[2]), 30.0);
}

TEST(Scenario, UnknownReferences) {
  const ScenarioResult r = load(
      "robots: [{id: arm, model: panda}]\n"                                                              // 4
      "objects: [{id: box, kind: box, size: [1, 1, 1], parent: tabel}]\n"                                // 5
      "sensors:\n"                                                                                       // 6
      "  - {id: w, kind: wrench, robot: arn}\n"                                                          // 7
      "  - {id: c, kind: depth_camera, width: 8, height: 8, fov_y: 1, robot: arm, link: panda_link8}\n"  // 8
      "human:\n"                                                                                         // 9
      "  script:\n"                                                                                      // 10
      "    - {action: remove_item, object: bx}\n"                                                        // 11
      "    - {action: enter_zone, zone: z1}\n"                                                           // 12
      "faults:\n"                                                                                        // 13
      "  - {kind: joint_torque_bias, target: arm, start: 0, duration: 1, channel: 7}\n"                  // 14
      "  - {kind: human_speed_override, target: bob, start: 0, duration: 1, magnitude: 1}\n");           // 15
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 5, 57, "unknown parent object 'tabel'")) << all(r);
  EXPECT_TRUE(has(r, 7, 34, "unknown robot 'arn' (did you mean 'arm'?)"));
  EXPECT_TRUE(has(r, 8, 82, "robot 'arm' has no link 'panda_link8'"));
  EXPECT_TRUE(has(r, 11, 37, "unknown object 'bx' (did you mean 'box'?)"));
  EXPECT_TRUE(has(r, 12, 34, "unknown zone 'z1'; none is defined"));
  EXPECT_TRUE(has(r, 14, 39, "channel 7 is not a joint of 'arm'"));
  EXPECT_TRUE(has(r, 15, 42, "unknown human 'bob'"));
}

TEST(Scenario, GraspSlipNeedsARobotWithAGripperAndAFactorAtLeastZero) {
  const ScenarioResult r = load(
      "robots: [{id: arm, model: panda}, {id: hand, model: panda, gripper: true}]\n"     // 4
      "faults:\n"                                                                        // 5
      "  - {kind: grasp_slip, target: arm, start: 0, duration: 1}\n"                     // 6
      "  - {kind: grasp_slip, target: hnd, start: 0, duration: 1}\n"                     // 7
      "  - {kind: grasp_slip, target: hand, start: 0, duration: 1, magnitude: -0.5}\n"   // 8
      "  - {kind: grasp_slip, target: hand, start: 1, duration: 2, magnitude: 0.2}\n");  // 9
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 6, 32, "fault grasp_slip needs a gripper, robot 'arm' has none")) << all(r);
  EXPECT_TRUE(has(r, 7, 32, "unknown robot 'hnd' (did you mean 'hand'?)"));
  EXPECT_TRUE(has(r, 8, 72, "grasp slip scales the pads' friction by -0.5, must be >= 0"));
  EXPECT_EQ(r.problems().size(), 3u);
  // The valid one on its own loads, with its values.
  const ScenarioResult ok = load(
      "robots: [{id: hand, model: panda, gripper: true}]\n"
      "faults: [{kind: grasp_slip, target: hand, start: 1, duration: 2, magnitude: 0.2}]\n");
  ASSERT_TRUE(ok.ok()) << all(ok);
  ASSERT_EQ(ok->faults.size(), 1u);
  EXPECT_EQ(ok->faults[0].kind, FaultKind::kGraspSlip);
  EXPECT_STREQ(to_string(ok->faults[0].kind), "grasp_slip");
  EXPECT_EQ(ok->faults[0].target, "hand");
  EXPECT_DOUBLE_EQ(ok->faults[0].magnitude, 0.2);
}

TEST(Scenario, FingerLengthNeedsAGripperAndAPlausibleLength) {
  const ScenarioResult r = load(
      "robots:\n"                                                          // 4
      "  - {id: a, model: panda, finger_length: 0.08}\n"                   // 5
      "  - {id: b, model: panda, gripper: true, finger_length: 0.5}\n"     // 6
      "  - {id: c, model: panda, gripper: true, finger_length: long}\n");  // 7
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 5, 42, "finger_length needs 'gripper: true'")) << all(r);
  EXPECT_TRUE(has(r, 6, 57, "finger_length")) << all(r);
  EXPECT_TRUE(has(r, 7, 57, "finger_length")) << all(r);
  EXPECT_EQ(r.problems().size(), 3u) << all(r);
  const ScenarioResult ok = load("robots: [{id: hand, model: panda, finger_length: 0.08, gripper: true}]\n");
  ASSERT_TRUE(ok.ok()) << all(ok);
  EXPECT_DOUBLE_EQ(ok->robots[0].finger_length, 0.08);
  const ScenarioResult dflt = load("robots: [{id: hand, model: panda, gripper: true}]\n");
  ASSERT_TRUE(dflt.ok()) << all(dflt);
  EXPECT_DOUBLE_EQ(dflt->robots[0].finger_length, 0.054);  // the Franka Hand's
}

TEST(Scenario, RelativeToIsForPickPlaceAndAKnownObject) {
  const ScenarioResult r = load(
      "objects:\n"                                                                                       // 4
      "  - {id: box, kind: box, pose: {xyz: [0.5, 0, 0.8]}, size: [0.3, 0.2, 0.1]}\n"                    // 5
      "  - {id: it, kind: item, shape: cylinder, radius: 0.03, height: 0.05, pose: {xyz: [0, 0, 1]}}\n"  // 6
      "human:\n"                                                                                         // 7
      "  script:\n"                                                                                      // 8
      "    - {action: pick_place, object: it, target: [0, 0, 0.03], relative_to: bx}\n"                  // 9
      "    - {action: reach, target: [0.5, 0, 1.0], relative_to: box}\n"                                 // 10
      "    - {action: pick_place, object: it, target: [0.05, 0, 0.03], relative_to: box}\n");            // 11
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 9, 75, "unknown object 'bx' (did you mean 'box'?)")) << all(r);
  EXPECT_TRUE(has(r, 10, 59, "relative_to applies to pick_place only, not reach")) << all(r);
  EXPECT_EQ(r.problems().size(), 2u) << all(r);
  const ScenarioResult ok = load(
      "objects:\n"
      "  - {id: box, kind: box, pose: {xyz: [0.5, 0, 0.8]}, size: [0.3, 0.2, 0.1]}\n"
      "  - {id: it, kind: item, shape: cylinder, radius: 0.03, height: 0.05, pose: {xyz: [0, 0, 1]}}\n"
      "human:\n"
      "  script:\n"
      "    - {action: pick_place, object: it, target: [0.05, 0, 0.03], relative_to: box}\n");
  ASSERT_TRUE(ok.ok()) << all(ok);
  ASSERT_TRUE(ok->human);
  EXPECT_EQ(ok->human->script[0].relative_to, "box");
}

TEST(Scenario, DuplicateIdsAndKeys) {
  const ScenarioResult r = load(
      "objects:\n"                                   // 4
      "  - {id: a, kind: table, size: [1, 1, 1]}\n"  // 5
      "  - {id: a, kind: table, size: [1, 1, 1]}\n"  // 6
      "cell: demo\n");                               // 7
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 6, 5, "duplicate object id 'a' (first defined at line 5)")) << all(r);
  EXPECT_TRUE(has(r, 7, 1, "duplicate key 'cell'"));
}

TEST(Scenario, KeysThatDoNotApplyToAKind) {
  const ScenarioResult r = load(
      "objects:\n"
      "  - {id: t, kind: table, size: [1, 1, 1], belt_speed: 1}\n"
      "sensors:\n"
      "  - {id: j, kind: joint_state, robot: x, width: 3}\n");
  EXPECT_TRUE(has(r, 5, 5, "key 'belt_speed' does not apply to a table")) << all(r);
  EXPECT_TRUE(has(r, 7, 5, "key 'width' does not apply to a joint_state sensor"));
}

TEST(Scenario, MarkerObjects) {
  const ScenarioResult ok = load(
      "objects:\n"
      "  - {id: m, kind: marker, size: [0.05, 0.05, 0.001], dictionary: apriltag_36h11, marker_id: 586}\n");
  ASSERT_TRUE(ok.ok()) << all(ok);
  EXPECT_EQ(ok->objects[0].dictionary, MarkerDictionary::kAprilTag36h11);
  EXPECT_EQ(ok->objects[0].marker_id, 586);
  const ScenarioResult r = load(
      "objects:\n"
      "  - {id: a, kind: marker, size: [0.05, 0.05, 0.001], dictionary: aruco_4x4_50, marker_id: 50}\n"
      "  - {id: b, kind: marker, size: [0.05, 0.04, 0.001], dictionary: aruco_4x4_50, marker_id: 1.5}\n"
      "  - {id: c, kind: marker, size: [0.05, 0.05, 0.001], dictionary: qr, marker_id: 1}\n"
      "  - {id: d, kind: table, size: [1, 1, 1], marker_id: 1}\n"
      "  - {id: e, kind: marker, size: [0.05, 0.05, 0.001]}\n");
  EXPECT_TRUE(has(r, 5, 91, "must be in [0, 49]")) << all(r);
  EXPECT_TRUE(has(r, 6, 5, "a marker is square")) << all(r);
  EXPECT_TRUE(has(r, 6, 91, "marker_id must be an integer")) << all(r);
  EXPECT_TRUE(has(r, 7, 66, "unknown dictionary 'qr'")) << all(r);
  EXPECT_TRUE(has(r, 8, 5, "key 'marker_id' does not apply to a table")) << all(r);
  EXPECT_TRUE(has(r, 9, 5, "missing required key 'dictionary' for a marker")) << all(r);
}

TEST(Scenario, MissingFileIsOneProblemWithoutPosition) {
  const ScenarioResult r = load_scenario_file(kScenarios + "does_not_exist.yaml");
  ASSERT_EQ(r.problems().size(), 1u);
  EXPECT_EQ(r.problems()[0].line, 0);
  EXPECT_EQ(lines(r)[0].rfind(kScenarios + "does_not_exist.yaml: ", 0), 0u) << lines(r)[0];
}

TEST(Scenario, WaitClearAction) {
  const std::string objects = "objects: [{id: box, kind: box, size: [0.3, 0.2, 0.1]}]\n";  // 4
  const ScenarioResult ok = load(objects +
                                 "human:\n"                                                                    // 5
                                 "  script:\n"                                                                 // 6
                                 "    - {action: wait_clear, object: box, distance: 0.25, timeout: 20}\n"      // 7
                                 "    - {action: wait_clear, target: [1, 0, 1], distance: 0, timeout: 5}\n");  // 8
  ASSERT_TRUE(ok.ok()) << all(ok);
  const std::vector<HumanAction>& sc = ok->human->script;
  ASSERT_EQ(sc.size(), 2u);
  EXPECT_EQ(sc[0].type, ActionType::kWaitClear);
  EXPECT_EQ(sc[0].object, "box");
  EXPECT_FALSE(sc[0].target.has_value());
  EXPECT_DOUBLE_EQ(sc[0].distance, 0.25);
  EXPECT_DOUBLE_EQ(sc[0].timeout_s, 20.0);
  EXPECT_TRUE(sc[1].object.empty());
  ASSERT_TRUE(sc[1].target.has_value());
  EXPECT_DOUBLE_EQ(sc[1].target->x(), 1.0);
  EXPECT_DOUBLE_EQ(sc[1].distance, 0.0);
  EXPECT_DOUBLE_EQ(sc[1].timeout_s, 5.0);
  // Written out and read back: the same actions.
  const ScenarioResult back = load_scenario_string(to_yaml(*ok), "w.yaml");
  ASSERT_TRUE(back.ok()) << all(back) << to_yaml(*ok);
  EXPECT_EQ(to_yaml(*back), to_yaml(*ok));
  EXPECT_DOUBLE_EQ(back->human->script[0].timeout_s, 20.0);
  EXPECT_EQ(back->human->script[0].object, "box");

  const ScenarioResult r = load(objects +
                                "human:\n"                                                                // 5
                                "  script:\n"                                                             // 6
                                "    - {action: wait_clear, object: box, distance: -0.1, timeout: 20}\n"  // 7
                                "    - {action: wait_clear, distance: 0.2, timeout: 20}\n"                // 8
                                "    - {action: wait_clear, object: bx, distance: 0.2, timeout: 20}\n"    // 9
                                "    - {action: wait_clear, object: box, target: [0, 0, 0], distance: 0.2, "
                                "timeout: 20}\n"                                                        // 10
                                "    - {action: wait_clear, object: box, distance: 0.2, timeout: 0}\n"  // 11
                                "    - {action: wait_clear, object: box}\n");                           // 12
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 7, 51, "distance is -0.1, must be >= 0")) << all(r);
  EXPECT_TRUE(has(r, 8, 7, "action wait_clear needs an object or a target to watch"));
  EXPECT_TRUE(has(r, 9, 36, "unknown object 'bx' (did you mean 'box'?)"));
  EXPECT_TRUE(has(r, 10, 7, "action wait_clear needs an object or a target to watch (one of them, not both)"));
  EXPECT_TRUE(has(r, 11, 65, "timeout is 0, must be > 0"));
  EXPECT_TRUE(has(r, 12, 7, "missing required key 'distance' for action wait_clear"));
  EXPECT_TRUE(has(r, 12, 7, "missing required key 'timeout' for action wait_clear"));
  EXPECT_EQ(r.problems().size(), 7u) << all(r);
}

// human.randomize: on with the documented ranges when absent, off with `false` or `enabled: false`; typos and
// out-of-range values at their file:line:column. pick_place `place: free_spot` needs relative_to a box.
TEST(Scenario, CoworkerRandomizationAndFreeSpotPlacing) {
  const std::string objects =
      "objects:\n"                                                                                       // 4
      "  - {id: box, kind: box, pose: {xyz: [0.5, 0, 0.8]}, size: [0.3, 0.2, 0.1]}\n"                    // 5
      "  - {id: it, kind: item, shape: cylinder, radius: 0.03, height: 0.05, pose: {xyz: [0, 0, 1]}}\n"  // 6
      "  - {id: t, kind: table, size: [1, 1, 1]}\n";                                                     // 7
  const ScenarioResult def = load(objects + "human: {script: [{action: stand, duration: 1}]}\n");
  ASSERT_TRUE(def.ok()) << all(def);
  const CoworkerRandomization d = def->human->randomize;
  EXPECT_TRUE(d.enabled);
  EXPECT_DOUBLE_EQ(d.at_jitter_s, 3.0);
  EXPECT_DOUBLE_EQ(d.duration_jitter, 0.2);
  EXPECT_DOUBLE_EQ(d.skip_probability, 0.1);
  EXPECT_TRUE(d.shuffle_items);
  EXPECT_DOUBLE_EQ(d.place_jitter_m, 0.01);
  EXPECT_EQ(d.place_choices, 2);
  EXPECT_DOUBLE_EQ(d.push_jitter, 0.3);
  EXPECT_DOUBLE_EQ(d.rotate_jitter, 0.3);
  for (const char* off : {"false", "{enabled: false}"}) {
    const ScenarioResult r =
        load(objects + "human: {randomize: " + off + ", script: [{action: stand, duration: 1}]}\n");
    ASSERT_TRUE(r.ok()) << all(r);
    EXPECT_FALSE(r->human->randomize.enabled) << off;
  }
  const ScenarioResult set = load(objects +
                                  "human:\n"
                                  "  randomize: {at_jitter: 1.5, skip_probability: 0, place_choices: 3, "
                                  "shuffle_items: false}\n"
                                  "  script:\n"
                                  "    - {action: pick_place, object: it, target: [0, 0, 0.03], relative_to: box, "
                                  "place: free_spot}\n");
  ASSERT_TRUE(set.ok()) << all(set);
  EXPECT_DOUBLE_EQ(set->human->randomize.at_jitter_s, 1.5);
  EXPECT_DOUBLE_EQ(set->human->randomize.skip_probability, 0.0);
  EXPECT_EQ(set->human->randomize.place_choices, 3);
  EXPECT_FALSE(set->human->randomize.shuffle_items);
  EXPECT_EQ(set->human->script[0].place, PlaceMode::kFreeSpot);
  // Written out and read back: the same.
  const ScenarioResult back = load_scenario_string(to_yaml(*set), "w.yaml");
  ASSERT_TRUE(back.ok()) << all(back) << to_yaml(*set);
  EXPECT_EQ(to_yaml(*back), to_yaml(*set));
  EXPECT_EQ(back->human->script[0].place, PlaceMode::kFreeSpot);
  EXPECT_EQ(back->human->randomize.place_choices, 3);

  const ScenarioResult r = load(objects +
                                "human:\n"                                                                       // 8
                                "  randomize: {at_jiter: 1, skip_probability: 1.5, place_choices: 2.5,\n"        // 9
                                "              duration_jitter: -0.1, enabled: maybe}\n"                         // 10
                                "  script:\n"                                                                    // 11
                                "    - {action: pick_place, object: it, target: [0, 0, 0], place: free_spt}\n"   // 12
                                "    - {action: pick_place, object: it, target: [0, 0, 0], place: free_spot}\n"  // 13
                                "    - {action: reach, target: [0, 0, 1], place: free_spot}\n"                   // 14
                                "    - {action: pick_place, object: it, target: [0, 0, 0], relative_to: t, "
                                "place: free_spot}\n");  // 15
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 9, 15, "unknown key 'at_jiter' in human randomize (did you mean 'at_jitter'?)")) << all(r);
  EXPECT_TRUE(has(r, 9, 46, "skip_probability is 1.5, must be in [0, 1]")) << all(r);
  EXPECT_TRUE(has(r, 9, 66, "place_choices must be an integer, not 2.5")) << all(r);
  EXPECT_TRUE(has(r, 10, 32, "duration_jitter is -0.1, must be in [0, 0.9]")) << all(r);
  EXPECT_TRUE(has(r, 10, 47, "enabled must be true or false")) << all(r);
  EXPECT_TRUE(has(r, 12, 66, "unknown place 'free_spt' (did you mean 'free_spot'?)")) << all(r);
  EXPECT_TRUE(has(r, 13, 66, "place: free_spot needs relative_to: a box")) << all(r);
  EXPECT_TRUE(has(r, 14, 49, "place applies to pick_place only, not reach")) << all(r);
  EXPECT_TRUE(has(r, 15, 82, "place: free_spot needs relative_to a box, 't' is of kind table")) << all(r);
  EXPECT_EQ(r.problems().size(), 9u) << all(r);
  const ScenarioResult word = load(objects + "human: {randomize: maybe, script: []}\n");
  ASSERT_FALSE(word.ok());
  EXPECT_TRUE(has(word, 8, 20, "human randomize must be true, false or a map of ranges, not 'maybe'")) << all(word);
}

TEST(Scenario, HostileInputsGiveProblemsNotCrashes) {
  for (const std::string& text : {std::string(), std::string("~"), std::string("[1, 2]"), std::string("\"x\""),
                                  std::string(5000, '['), std::string("a: &x [*x]"), std::string("? [a]\n: 1"),
                                  std::string("name: !!binary AAAA\ncell: demo\nduration: 1e999"),
                                  std::string("robots: [{id: a, model: panda, initial_q: [1e400]}]")}) {
    const ScenarioResult r = load_scenario_string(text, "h.yaml");
    EXPECT_FALSE(r.ok()) << text.substr(0, 40);
    for (const std::string& l : lines(r)) EXPECT_EQ(l.rfind("h.yaml:", 0), 0u) << l;
  }
}

// held_by (a load carried by a team, seed 001 P01): items only, known robots, no duplicates, not fixed.
TEST(Scenario, HeldByNamesKnownRobotsOfAFreeItem) {
  const ScenarioResult r = load(
      "robots: [{id: a, model: panda}, {id: b, model: panda}]\n"                   // 4
      "objects:\n"                                                                 // 5
      "  - {id: l, kind: item, size: [1, 1, 0.1], held_by: [a, c]}\n"              // 6
      "  - {id: m, kind: item, size: [1, 1, 0.1], held_by: [a, a]}\n"              // 7
      "  - {id: t, kind: table, size: [1, 1, 1], held_by: [a]}\n"                  // 8
      "  - {id: n, kind: item, size: [1, 1, 0.1], fixed: true, held_by: [b]}\n");  // 9
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(has(r, 6, 57, "unknown robot 'c'")) << all(r);
  EXPECT_TRUE(has(r, 7, 57, "robot 'a' is listed twice in held_by")) << all(r);
  EXPECT_NE(all(r).find("key 'held_by' does not apply to a table"), std::string::npos) << all(r);
  EXPECT_NE(all(r).find("a held item must be free"), std::string::npos) << all(r);
  const ScenarioResult ok = load(
      "robots: [{id: a, model: panda}, {id: b, model: panda}]\n"
      "objects: [{id: l, kind: item, size: [1, 1, 0.1], held_by: [a, b]}]\n");
  ASSERT_TRUE(ok.ok()) << all(ok);
  ASSERT_EQ(ok->objects[0].held_by.size(), 2u);
  EXPECT_EQ(ok->objects[0].held_by[1], "b");
}

}  // namespace
}  // namespace cellmate::io
