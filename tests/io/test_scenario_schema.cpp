// The scenario schema (cellmate/io/scenario_schema.hpp) against the loader: a scenario that uses every key of every
// section loads; every schema key is read by the loader (a bad value at it is reported at its line); the loader's
// allowed and required lists are the schema's; the reference names every key.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <variant>
#include <vector>

#include "cellmate/io/scenario.hpp"
#include "cellmate/io/scenario_schema.hpp"

namespace cellmate::io {
namespace {

// Every key of every section, at least once (several objects and sensors for the kind-specific keys).
const char* const kSink = R"(name: sink
cell: demo
duration: 10
seed: 7
timestep: 0.001
robots:
  - id: arm
    model: panda
    base: {xyz: [0, 0, 0], rpy: [0, 0, 0.1]}
    initial_q: [0, 0, 0, -1.5, 0, 1.5, 0.7]
    control_rate: 500
    control_mode: torque
    gripper: true
    finger_length: 0.06
  - id: rrp
    urdf: rrp_arm.urdf
  - {id: lwr, model: lwr4, control_mode: position, albedo: 0.7,
     servo: {kp: 1000, kv: [1, 1, 1, 1, 1, 1, 1], armature: 0.1, gravity_compensation: true}}
objects:
  - {id: table, kind: table, pose: {xyz: [0.5, 0, 0.2]}, size: [1, 1, 0.4], mass: 20, fixed: true, friction: 0.8,
     temperature_C: 25, albedo: 0.8}
  - {id: ball, kind: item, shape: sphere, radius: 0.011}
  - id: rig
    kind: rzeppa_rig
    held_by: [lwr]
    mass: 2
    rzeppa: {radius: 0.24, housing_radius: 0.04, tool_radius: 0.01, tool_length: 0.1, stiffness: 10000, damping: 20,
             clearance: 0.001, insert_depth: 0.02, open_stop: -0.8, close_stop: 0.7, stop_stiffness: 200,
             balls: [ball], opening: [0, -0.04, 0.05], capture_distance: 0.02, jam_ball: 1, jam_stiffness: 500,
             unblock_time: 1, unblock_distance: 0.1, hand_stiffness: 1000, hand_damping: 20, hand_force_limit: 50,
             grip: [0.05, 0, -0.06]}
  - {id: box, kind: box, parent: table, size: [0.3, 0.2, 0.1], wall_thickness: 0.01}
  - {id: belt, kind: conveyor, size: [1, 0.3, 0.1], belt_speed: 0.1, hold_zone: 0.05}
  - {id: can, kind: item, shape: cylinder, radius: 0.03, height: 0.1}
  - {id: plate, kind: item, size: [0.2, 0.2, 0.02], held_by: [arm]}
  - {id: panel, kind: panel, size: [1, 1, 0.01], radius: 2, jig_speed: 0.1}
  - {id: jig, kind: fixture, size: [0.1, 0.1, 0.1], mesh: rrp_arm.urdf}
  - {id: tag, kind: marker, size: [0.05, 0.05, 0.002], dictionary: apriltag_36h11, marker_id: 3}
zones:
  - {id: bench, center: [1, 0, 0], size: [1, 1, 2]}
sensors:
  - id: ft
    kind: wrench
    rate: 500
    robot: arm
    link: panda_link7
    pose: {xyz: [0, 0, 0.1]}
    noise: {type: gaussian, stddev: 0.1, half_width: 0.2, bias: 0.01}
    bias: [0, 0, 1, 0, 0, 0]
  - id: depth
    kind: depth_camera
    width: 64
    height: 48
    intrinsics: {fx: 50, fy: 50, cx: 32, cy: 24}
    near: 0.1
    far: 3
    invalid_pixel_fraction: 0.01
    latency: 0.02
    renderer: ray_cast
    log_rate: 5
    calibration_error: [0.002, 0.0035]
  - {id: grey, kind: intensity_camera, width: 64, height: 48, fov_y: 1.0, synced_with: depth}
human:
  id: worker
  start: {xyz: [1, 0, 0]}
  avatar: {height: 1.8, shoulder_width: 0.4, arm_length: 0.7, mass: 80, glove_albedo: 0.9}
  script:
    - {action: walk_to, at: 1, speed: 1, target: [1, 0.5, 0], randomize: {start_jitter: 0.1, position_jitter: 0.05,
       speed_range: [0.5, 1.0]}}
    - {action: pick_place, object: can, target: [0, 0, 0.05], relative_to: box, place: free_spot, hand: left}
    - {action: push_box, object: box, displacement: [0.05, 0, 0]}
    - {action: rotate_box, object: box, angle: 0.2}
    - {action: hand_near, object: table, duration: 1, distance: 0.2}
    - {action: enter_zone, zone: bench}
    - {action: wait_clear, object: table, distance: 0.3, timeout: 2}
    - {action: wait_still, object: rig, distance: 0.002, duration: 0.5, timeout: 2}
    - {action: guide, object: rig, from: -0.5, to: 0.5, passes: 2, speed: 0.05}
  randomize: {enabled: true, at_jitter: 2, duration_jitter: 0.1, skip_probability: 0.2, shuffle_items: false,
              place_jitter: 0.02, place_choices: 3, push_jitter: 0.2, rotate_jitter: 0.1}
  place_slide: false
params: {k: 1}
bindings: {robot: arm}
faults:
  - {kind: joint_torque_bias, target: arm, start: 1, duration: 1, magnitude: 0.5, channel: 2}
)";

/// One map of the sink: its section and where it is (keys and indices from the root).
struct MapAt {
  Section section;
  std::vector<std::variant<std::string, std::size_t>> path;
};

YAML::Node at(YAML::Node n, const MapAt& m) {
  for (const auto& step : m.path) {
    if (const auto* k = std::get_if<std::string>(&step))
      n.reset(n[*k]);
    else
      n.reset(n[std::get<std::size_t>(step)]);
  }
  return n;
}

/// Every map of a scenario document with the section the loader reads it as.
std::vector<MapAt> maps_of(const YAML::Node& root) {
  std::vector<MapAt> out;
  std::function<void(const YAML::Node&, Section, std::vector<std::variant<std::string, std::size_t>>)> visit =
      [&](const YAML::Node& n, Section s, std::vector<std::variant<std::string, std::size_t>> path) {
        out.push_back({s, path});
        const auto sub = [&](const std::string& key, Section child) {
          if (!n[key]) return;
          auto p = path;
          p.emplace_back(key);
          visit(n[key], child, p);
        };
        const auto list = [&](const std::string& key, Section child) {
          if (!n[key]) return;
          for (std::size_t i = 0; i < n[key].size(); ++i) {
            auto p = path;
            p.emplace_back(key), p.emplace_back(i);
            visit(n[key][i], child, p);
          }
        };
        switch (s) {
          case Section::kScenario:
            list("robots", Section::kRobot), list("objects", Section::kObject), list("zones", Section::kZone);
            list("sensors", Section::kSensor), sub("human", Section::kHuman), list("faults", Section::kFault);
            break;
          case Section::kRobot:
            sub("base", Section::kPose), sub("servo", Section::kServo);
            break;
          case Section::kObject:
            sub("pose", Section::kPose), sub("rzeppa", Section::kRzeppa);
            break;
          case Section::kSensor:
            sub("pose", Section::kPose), sub("noise", Section::kNoise), sub("intrinsics", Section::kIntrinsics);
            break;
          case Section::kHuman:
            sub("start", Section::kPose), sub("avatar", Section::kAvatar), list("script", Section::kAction);
            sub("randomize", Section::kHumanRandomize);
            break;
          case Section::kAction:
            sub("randomize", Section::kRandomize);
            break;
          default:
            break;
        }
      };
  visit(root, Section::kScenario, {});
  return out;
}

ScenarioResult load(const YAML::Node& root) {
  YAML::Emitter out;
  out << root;
  return load_scenario_string(std::string(out.c_str()) + "\n", "sink.yaml", CELLMATE_TEST_DATA);
}

/// Concatenation by append (GCC 12's -Wrestrict misfires on `"literal" + std::string` chains).
std::string cat(std::initializer_list<std::string_view> parts) {
  std::string s;
  for (std::string_view p : parts) s.append(p);
  return s;
}

std::string all_problems(const ScenarioResult& r) {
  std::string s;
  for (const Diagnostic& d : r.problems()) s += d.to_string() + "\n";
  return s;
}

TEST(ScenarioSchema, EverySectionIsInTheSchemaOnce) {
  std::set<Section> seen;
  for (const SectionSpec& s : scenario_schema()) {
    EXPECT_TRUE(seen.insert(s.id).second) << s.name;
    EXPECT_EQ(&schema_section(s.id), &s);
    std::set<std::string> keys;
    for (const KeySpec& k : s.keys) {
      EXPECT_TRUE(keys.insert(k.name).second) << s.name << "." << k.name;
      EXPECT_FALSE(k.doc.empty()) << s.name << "." << k.name;
      EXPECT_FALSE(k.type.empty()) << s.name << "." << k.name;
    }
  }
  EXPECT_EQ(seen.size(), static_cast<std::size_t>(Section::kFault) + 1);
  EXPECT_EQ(action_type_specs().size(), action_names().size());
  for (std::size_t i = 0; i < action_names().size(); ++i) EXPECT_EQ(action_type_specs()[i].name, action_names()[i]);
  EXPECT_EQ(fault_kind_specs().size(), fault_kind_names().size());
  for (std::size_t i = 0; i < fault_kind_names().size(); ++i)
    EXPECT_EQ(fault_kind_specs()[i].name, fault_kind_names()[i]);
}

TEST(ScenarioSchema, SinkUsesEveryKeyAndLoads) {
  const YAML::Node root = YAML::Load(kSink);
  const ScenarioResult r = load(root);
  ASSERT_TRUE(r.ok()) << all_problems(r);
  std::map<Section, std::set<std::string>> used;
  for (const MapAt& m : maps_of(root))
    for (auto it = at(root, m).begin(); it != at(root, m).end(); ++it) used[m.section].insert(it->first.Scalar());
  for (const SectionSpec& s : scenario_schema()) {
    const std::set<std::string> schema(s.allowed.begin(), s.allowed.end());
    EXPECT_EQ(used[s.id], schema) << "section " << s.name << ": the sink must use exactly the schema's keys";
  }
}

// Each schema key is read: a value no key accepts ([{zz: 1}]) is reported on the key's own line.
TEST(ScenarioSchema, LoaderReadsEverySchemaKey) {
  const YAML::Node root = YAML::Load(kSink);
  int checked = 0;
  for (const MapAt& m : maps_of(root)) {
    std::vector<std::string> keys;
    for (auto it = at(root, m).begin(); it != at(root, m).end(); ++it) keys.push_back(it->first.Scalar());
    for (const std::string& key : keys) {
      YAML::Node copy = YAML::Clone(root);
      YAML::Node bad = YAML::Load("[{zz: 1}]");
      bad.SetStyle(YAML::EmitterStyle::Flow);
      at(copy, m)[key] = bad;
      YAML::Emitter out;
      out << copy;
      const YAML::Node reread = YAML::Load(out.c_str());
      const int line = at(reread, m)[key].Mark().line + 1;
      const ScenarioResult r = load(copy);
      ASSERT_FALSE(r.ok()) << schema_section(m.section).name << "." << key << " ignored a bad value";
      bool here = false;
      for (const Diagnostic& d : r.problems()) here = here || d.line == line;
      EXPECT_TRUE(here) << schema_section(m.section).name << "." << key << ": no problem on line " << line << "\n"
                        << all_problems(r);
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

// The "allowed:" list of an unknown-key message and each "missing required key" are the schema's.
TEST(ScenarioSchema, AllowedAndRequiredListsAreTheSchemas) {
  const YAML::Node root = YAML::Load(kSink);
  std::set<Section> done;
  for (const MapAt& m : maps_of(root)) {
    if (!done.insert(m.section).second) continue;
    const SectionSpec& s = schema_section(m.section);
    {
      YAML::Node copy = YAML::Clone(root);
      at(copy, m)["zz_unknown"] = 1;
      std::string allowed;
      for (std::string_view k : s.allowed) allowed.append(allowed.empty() ? "" : ", ").append(k);
      // A pose is named by its key (base, pose, start); messages are cut at 200 characters ("...").
      const std::string what = m.section == Section::kPose ? std::get<std::string>(m.path.back()) : s.what;
      const std::string expected = cat({"unknown key 'zz_unknown' in ", what, "; allowed: ", allowed});
      const ScenarioResult r = load(copy);
      bool found = false;
      for (const Diagnostic& d : r.problems()) {
        const bool cut = d.message.size() > 3 && d.message.ends_with("...");
        found = found || d.message == expected ||
                (cut && expected.rfind(d.message.substr(0, d.message.size() - 3), 0) == 0);
      }
      EXPECT_TRUE(found) << s.name << "\n" << all_problems(r);
    }
    for (std::string_view req : s.required) {
      YAML::Node copy = YAML::Clone(root);
      at(copy, m).remove(std::string(req));
      const ScenarioResult r = load(copy);
      bool found = false;
      for (const Diagnostic& d : r.problems())
        found = found || d.message == cat({"missing required key '", req, "' in ", s.what});
      EXPECT_TRUE(found) << s.name << "." << req << "\n" << all_problems(r);
    }
    // And no other key is required: the map with only its required keys reports no missing one.
    YAML::Node copy = YAML::Clone(root);
    YAML::Node n = at(copy, m);
    std::vector<std::string> drop;
    for (auto it = n.begin(); it != n.end(); ++it)
      if (!s.key(it->first.Scalar())->required) drop.push_back(it->first.Scalar());
    for (const std::string& k : drop) n.remove(k);
    // (A robot's one-of `model` or `urdf` is its own message; the schema says it in the robot's doc.)
    const ScenarioResult minimal = load(copy);
    for (const Diagnostic& d : minimal.problems()) {
      if (d.message.rfind("missing required key", 0) == 0 && d.message.find("or 'urdf'") == std::string::npos) {
        EXPECT_EQ(d.message.find(cat({" in ", s.what})), std::string::npos) << s.name << ": " << d.message;
      }
    }
  }
  EXPECT_EQ(done.size(), scenario_schema().size());
}

TEST(ScenarioSchema, ActionNeedsAreTheSchemas) {
  for (const ActionTypeSpec& a : action_type_specs()) {
    const std::string text =
        cat({"name: a\ncell: demo\nduration: 5\nhuman:\n  script:\n    - {action: ", a.name, "}\n"});
    const ScenarioResult r = load_scenario_string(text);
    ASSERT_FALSE(r.ok()) << a.name;
    for (const KeySpec& k : schema_section(Section::kAction).keys) {
      const std::string missing = cat({"missing required key '", k.name, "' for action ", a.name});
      bool found = false;
      for (const Diagnostic& d : r.problems()) found = found || d.message == missing;
      const bool needed = std::find(a.needs.begin(), a.needs.end(), k.name) != a.needs.end();
      EXPECT_EQ(found, needed) << missing << "\n" << all_problems(r);
    }
  }
}

TEST(ScenarioSchema, ReferenceNamesEveryKeyAndValue) {
  const std::string md = scenario_reference_markdown();
  for (const SectionSpec& s : scenario_schema()) {
    EXPECT_NE(md.find(cat({"## ", s.name, "\n"})), std::string::npos) << s.name;
    for (const KeySpec& k : s.keys) {
      EXPECT_NE(md.find(cat({"| `", k.name, "` |"})), std::string::npos) << s.name << "." << k.name;
      for (std::string_view c : k.choices) EXPECT_NE(md.find(cat({"`", c, "`"})), std::string::npos) << c;
    }
  }
  for (std::string_view f : fault_kind_names()) EXPECT_NE(md.find(cat({"| `", f, "` |"})), std::string::npos);
}

}  // namespace
}  // namespace cellmate::io
