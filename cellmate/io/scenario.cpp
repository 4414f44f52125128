#include "cellmate/io/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include "cellmate/core/text.hpp"
#include "cellmate/io/scenario_schema.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/urdf.hpp"

namespace cellmate::io {
namespace {

namespace fs = std::filesystem;

constexpr double kMaxHumanSpeed = 2.0;  // m/s, issue 3 §4: scripts may randomize speed up to 2 m/s

/// Text from the file goes into messages: keep it one printable line of reasonable length.
std::string one_line(std::string_view text) { return printable_line(text, 200); }

std::string join(const std::vector<std::string_view>& words) {
  std::string s;
  for (std::string_view w : words) s += (s.empty() ? "" : ", ") + std::string(w);
  return s;
}

/// The entries of a YAML map in file order, with their key nodes for positions.
struct Entry {
  std::string key;
  YAML::Node key_node;
  YAML::Node value;
};

/// Walks the document, fills the Scenario and collects every problem; never throws (yaml-cpp's node
/// accessors that can throw are only used on nodes whose type was checked first).
class Reader {
 public:
  Reader(std::string origin, fs::path base_dir) : origin_(std::move(origin)), base_dir_(std::move(base_dir)) {}

  std::vector<Diagnostic> problems;

  void error(const YAML::Node& at, const std::string& message) { error(at.Mark(), message); }
  void error(const YAML::Mark& m, const std::string& message) {
    const bool known = !m.is_null() && m.line >= 0;
    problems.push_back({origin_, known ? m.line + 1 : 0, known ? m.column + 1 : 0, one_line(message)});
  }

  /// The map's entries after checking every key is allowed and appears once; empty when not a map.
  std::vector<Entry> map(const YAML::Node& n, std::string_view what, const std::vector<std::string_view>& allowed) {
    std::vector<Entry> out;
    if (!n.IsMap()) {
      error(n, std::string(what) + " must be a map");
      return out;
    }
    std::set<std::string> seen;
    for (auto it = n.begin(); it != n.end(); ++it) {
      const YAML::Node k = it->first;
      if (!k.IsScalar()) {
        error(k, std::string("a key in ") + std::string(what) + " must be a plain name");
        continue;
      }
      const std::string key = k.Scalar();
      if (!seen.insert(key).second) {
        error(k, "duplicate key '" + key + "' in " + std::string(what));
        continue;
      }
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        error(k, "unknown key '" + key + "' in " + std::string(what) + did_you_mean(key, allowed) +
                     "; allowed: " + join(allowed));
        continue;
      }
      out.push_back({key, k, it->second});
    }
    return out;
  }

  /// Reports every key of `required` that `entries` lacks, at the map's position.
  void require(const YAML::Node& map_node, const std::vector<Entry>& entries, std::string_view what,
               const std::vector<std::string_view>& required) {
    if (!map_node.IsMap()) return;
    for (std::string_view r : required)
      if (std::none_of(entries.begin(), entries.end(), [&](const Entry& e) { return e.key == r; }))
        error(map_node, "missing required key '" + std::string(r) + "' in " + std::string(what));
  }

  static std::string num(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  }

  std::optional<double> number(const YAML::Node& n, std::string_view what) {
    if (!n.IsScalar()) {
      error(n, std::string(what) + " must be a number");
      return std::nullopt;
    }
    const std::string& s = n.Scalar();
    std::string lower = s;
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (lower == ".nan" || lower == ".inf" || lower == "-.inf" || lower == "+.inf") {
      error(n, std::string(what) + " must be a finite number, not " + s);
      return std::nullopt;
    }
    double v = 0.0;
    const char* first = s.data();
    const char* last = s.data() + s.size();
    if (first != last && *first == '+') ++first;  // from_chars refuses a leading '+'
    const auto [ptr, ec] = std::from_chars(first, last, v);
    if (s.empty() || ec != std::errc() || ptr != last) {
      error(n, std::string(what) + " must be a number, not '" + s + "'");
      return std::nullopt;
    }
    if (!std::isfinite(v)) {
      error(n, std::string(what) + " must be a finite number, not " + s);
      return std::nullopt;
    }
    return v;
  }

  /// A number with a range check: lo/hi bounds, `lo_open`/`hi_open` for strict inequalities.
  std::optional<double> number_in(const YAML::Node& n, std::string_view what, double lo, double hi,
                                  bool lo_open = false, bool hi_open = false) {
    const auto v = number(n, what);
    if (!v) return v;
    const bool bad = lo_open ? *v <= lo : *v < lo;
    const bool bad_hi = hi_open ? *v >= hi : *v > hi;
    if (bad || bad_hi) {
      std::ostringstream os;
      os << what << " is " << *v << ", must be ";
      if (std::isinf(hi))
        os << (lo_open ? "> " : ">= ") << lo;
      else if (std::isinf(lo))
        os << (hi_open ? "< " : "<= ") << hi;
      else
        os << "in " << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]");
      error(n, os.str());
      return std::nullopt;
    }
    return v;
  }
  void positive(const YAML::Node& n, std::string_view what, double& out) {
    if (auto v = number_in(n, what, 0.0, INFINITY, true)) out = *v;
  }
  void non_negative(const YAML::Node& n, std::string_view what, double& out) {
    if (auto v = number_in(n, what, 0.0, INFINITY)) out = *v;
  }
  void any_number(const YAML::Node& n, std::string_view what, double& out) {
    if (auto v = number(n, what)) out = *v;
  }

  std::optional<std::string> string(const YAML::Node& n, std::string_view what) {
    if (!n.IsScalar() || n.Scalar().empty()) {
      error(n, std::string(what) + " must be a non-empty string");
      return std::nullopt;
    }
    return n.Scalar();
  }
  void string_to(const YAML::Node& n, std::string_view what, std::string& out) {
    if (auto s = string(n, what)) out = *s;
  }

  void boolean(const YAML::Node& n, std::string_view what, bool& out) {
    bool v = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
      error(n, std::string(what) + " must be true or false");
      return;
    }
    out = v;
  }

  /// A list of numbers; `size` < 0 accepts any length.
  std::optional<std::vector<double>> numbers(const YAML::Node& n, std::string_view what, int size) {
    if (!n.IsSequence()) {
      error(n, std::string(what) + " must be a list of numbers");
      return std::nullopt;
    }
    if (size >= 0 && static_cast<int>(n.size()) != size) {
      error(n, std::string(what) + " must have " + std::to_string(size) + " numbers, has " + std::to_string(n.size()));
      return std::nullopt;
    }
    std::vector<double> out;
    bool ok = true;
    for (size_t i = 0; i < n.size(); ++i) {
      const auto v = number(n[i], std::string(what) + "[" + std::to_string(i) + "]");
      ok = ok && v.has_value();
      out.push_back(v.value_or(0.0));
    }
    if (!ok) return std::nullopt;
    return out;
  }
  void vec3(const YAML::Node& n, std::string_view what, Vec3& out, bool positive_entries = false) {
    const auto v = numbers(n, what, 3);
    if (!v) return;
    if (positive_entries && std::any_of(v->begin(), v->end(), [](double x) { return x <= 0; })) {
      error(n, std::string(what) + " must have every entry > 0");
      return;
    }
    out = Vec3((*v)[0], (*v)[1], (*v)[2]);
  }

  void pose(const YAML::Node& n, std::string_view what, PoseSpec& out) {
    for (const Entry& e : map(n, what, schema_section(Section::kPose).allowed)) {
      if (e.key == "xyz") vec3(e.value, std::string(what) + ".xyz", out.xyz);
      if (e.key == "rpy") vec3(e.value, std::string(what) + ".rpy", out.rpy);
    }
  }

  /// A value among `names`; the index into `names`, or nullopt after reporting.
  std::optional<size_t> choice(const YAML::Node& n, std::string_view what, const std::vector<std::string_view>& names) {
    const auto s = string(n, what);
    if (!s) return std::nullopt;
    for (size_t i = 0; i < names.size(); ++i)
      if (names[i] == *s) return i;
    error(n, "unknown " + std::string(what) + " '" + *s + "'" + did_you_mean(*s, names) + "; one of: " + join(names));
    return std::nullopt;
  }

  /// A file path from the scenario, resolved against the scenario's directory; reports a missing file.
  std::optional<std::string> file(const YAML::Node& n, std::string_view what) {
    const auto s = string(n, what);
    if (!s) return std::nullopt;
    std::error_code ec;
    fs::path p(*s);
    if (p.is_relative()) p = base_dir_ / p;
    if (!fs::is_regular_file(p, ec)) {
      error(n, std::string(what) + ": file '" + *s + "' not found (looked at " + p.string() + ")");
      return std::nullopt;
    }
    return p.lexically_normal().string();
  }

  /// A list node; reports anything else.
  bool sequence(const YAML::Node& n, std::string_view what) {
    if (n.IsSequence()) return true;
    if (!n.IsNull()) error(n, std::string(what) + " must be a list");
    return false;
  }

 private:
  std::string origin_;
  fs::path base_dir_;
};

bool is_camera(SensorKind k) {
  return k == SensorKind::kDepthCamera || k == SensorKind::kIntensityCamera || k == SensorKind::kThermalCamera;
}

/// Where an id was defined, to check references after everything is read.
struct Ref {
  std::string id;
  YAML::Node node;
};

class ScenarioReader {
 public:
  ScenarioReader(Reader& r, Scenario& s) : r_(r), s_(s) {}

  void read(const YAML::Node& root) {
    if (root.IsNull() || !root.IsDefined()) {
      r_.error(YAML::Mark(), "empty scenario: expected a map with at least 'name', 'cell' and 'duration'");
      return;
    }
    const std::vector<Entry> top = section(root, Section::kScenario);
    // Robots and objects first: sensors, the human and faults refer to them.
    for (const char* key : {"name", "cell", "duration", "seed", "timestep", "robots", "objects", "zones", "sensors",
                            "human", "params", "bindings", "faults"})
      for (const Entry& e : top)
        if (e.key == key) top_level(e);
  }

 private:
  /// A map of `sec`'s keys (allowed and required from the schema, cellmate/io/scenario_schema.cpp).
  std::vector<Entry> section(const YAML::Node& n, Section sec) {
    const SectionSpec& spec = schema_section(sec);
    std::vector<Entry> es = r_.map(n, spec.what, spec.allowed);
    r_.require(n, es, spec.what, spec.required);
    return es;
  }

  void top_level(const Entry& e) {
    const YAML::Node& v = e.value;
    if (e.key == "name") r_.string_to(v, "name", s_.name);
    if (e.key == "cell") {
      mark("cell", e.key_node), mark("cell=", v);
      if (auto c = r_.choice(v, "cell", cell_names())) s_.cell = static_cast<CellType>(*c);
    }
    if (e.key == "duration") r_.positive(v, "duration", s_.duration_s);
    if (e.key == "seed") seed(v);
    if (e.key == "timestep")
      if (auto t = r_.number_in(v, "timestep", 0.0, 0.1, true)) s_.timestep_s = *t;
    if (e.key == "robots" && r_.sequence(v, "robots"))
      for (size_t i = 0; i < v.size(); ++i) robot(v[i]);
    if (e.key == "objects" && r_.sequence(v, "objects"))
      for (size_t i = 0; i < v.size(); ++i) object(v[i]);
    if (e.key == "objects") object_parents();
    if (e.key == "zones" && r_.sequence(v, "zones"))
      for (size_t i = 0; i < v.size(); ++i) zone(v[i]);
    if (e.key == "sensors" && r_.sequence(v, "sensors")) {
      for (size_t i = 0; i < v.size(); ++i) sensor(v[i]);
      synced_cameras();
    }
    if (e.key == "human") human(v);
    if (e.key == "params") params(v);
    if (e.key == "bindings") bindings(v);
    if (e.key == "faults" && r_.sequence(v, "faults"))
      for (size_t i = 0; i < v.size(); ++i) fault(v[i]);
  }

  void seed(const YAML::Node& v) {
    const std::string s = v.IsScalar() ? v.Scalar() : std::string();
    std::uint64_t x = 0;
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
    if (s.empty() || ec != std::errc() || ptr != s.data() + s.size()) {
      r_.error(v, "seed must be an integer in [0, 2^64)");
      return;
    }
    s_.seed = x;
  }

  /// Controllers and sensors run on physics steps: a rate above 1 / timestep cannot be honoured.
  void above_physics_rate(const YAML::Node& at, std::string_view what, double rate_Hz) {
    const double physics_Hz = 1.0 / s_.timestep_s;
    if (rate_Hz > physics_Hz * (1.0 + 1e-9))
      r_.error(at, std::string(what) + " is " + Reader::num(rate_Hz) + " Hz, above the physics rate " +
                       Reader::num(physics_Hz) + " Hz (1 / timestep)");
  }

  /// Records `id` in `ids`, reporting a duplicate (ids share one namespace per list).
  bool unique(std::vector<Ref>& ids, const std::string& id, const YAML::Node& at, std::string_view what) {
    for (const Ref& other : ids)
      if (other.id == id) {
        const YAML::Mark m = other.node.Mark();
        r_.error(at, "duplicate " + std::string(what) + " id '" + id + "' (first defined at line " +
                         std::to_string(m.line + 1) + ")");
        return false;
      }
    ids.push_back({id, at});
    return true;
  }

  const RobotSpec* find_robot(const std::string& id) const {
    for (const RobotSpec& rb : s_.robots)
      if (rb.id == id) return &rb;
    return nullptr;
  }
  const ObjectSpec* find_object(const std::string& id) const {
    for (const ObjectSpec& o : s_.objects)
      if (o.id == id) return &o;
    return nullptr;
  }
  const SensorSpec* find_sensor(const std::string& id) const {
    for (const SensorSpec& x : s_.sensors)
      if (x.id == id) return &x;
    return nullptr;
  }
  static std::vector<std::string_view> ids_of(const std::vector<Ref>& refs) {
    std::vector<std::string_view> out;
    for (const Ref& x : refs) out.push_back(x.id);
    return out;
  }
  void unknown_ref(const YAML::Node& at, std::string_view what, const std::string& id, const std::vector<Ref>& known) {
    const std::vector<std::string_view> names = ids_of(known);
    r_.error(at, "unknown " + std::string(what) + " '" + id + "'" + did_you_mean(id, names) +
                     (names.empty() ? "; none is defined" : "; defined: " + join(names)));
  }

  void robot(const YAML::Node& n) {
    RobotSpec rb;
    const auto es = section(n, Section::kRobot);
    std::optional<YAML::Node> q_node, model_node, finger_node, servo_node;
    for (const Entry& e : es) {
      if (e.key == "id") r_.string_to(e.value, "robot id", rb.id);
      if (e.key == "servo") servo_node = e.value;
      if (e.key == "albedo")
        if (auto v = r_.number_in(e.value, "albedo", 0.0, 1.0)) rb.albedo = *v;
      if (e.key == "model") model_node = e.value;
      if (e.key == "urdf")
        if (auto f = r_.file(e.value, "urdf")) rb.urdf = *f;
      if (e.key == "base") r_.pose(e.value, "base", rb.base);
      if (e.key == "initial_q") q_node = e.value;
      if (e.key == "control_rate") {
        r_.positive(e.value, "control_rate", rb.control_rate_Hz);
        above_physics_rate(e.value, "control_rate", rb.control_rate_Hz);
      }
      if (e.key == "control_mode")
        if (auto c = r_.choice(e.value, "control_mode", control_mode_names())) rb.control_mode = ControlMode(*c);
      if (e.key == "gripper") r_.boolean(e.value, "gripper", rb.gripper);
      if (e.key == "finger_length") finger_node = e.value;
    }
    if (finger_node) {
      if (!rb.gripper)
        r_.error(*finger_node, "finger_length needs 'gripper: true'");
      else if (auto v = r_.number_in(*finger_node, "finger_length", 0.03, 0.15))
        rb.finger_length = *v;
    }
    const bool has_urdf_key = std::any_of(es.begin(), es.end(), [](const Entry& e) { return e.key == "urdf"; });
    bool model_known = false;
    std::vector<std::string> links;
    if (model_node) {
      if (auto m = r_.string(*model_node, "model")) {
        rb.model = *m;
        const Result<robot::RobotModel> model = robot::builtin_robot(*m);
        if (model) {
          rb.dof = model->dof();
          model_known = true;
          for (const robot::Link& l : model->links()) links.push_back(l.name);
        } else {
          std::vector<std::string_view> names = robot::builtin_robot_names();
          r_.error(*model_node,
                   "unknown robot model '" + *m + "'" + did_you_mean(*m, names) + "; built-in: " + join(names));
        }
      }
    } else if (!rb.urdf.empty()) {
      const Result<robot::RobotModel> model = robot::robot_from_urdf_file(rb.urdf);
      if (model) {
        rb.dof = model->dof();
        model_known = true;
        rb.model = model->name();
        for (const robot::Link& l : model->links()) links.push_back(l.name);
      } else {
        r_.error(n, "urdf: " + model.error().message);
      }
    } else if (n.IsMap() && !has_urdf_key) {
      r_.error(n, "missing required key 'model' (a built-in robot name) or 'urdf' in a robot");
    }
    if (servo_node) {
      if (rb.control_mode != ControlMode::kPosition)
        r_.error(*servo_node, "servo applies to a robot in control_mode position, robot '" + rb.id + "' is torque");
      else
        servo(*servo_node, rb.servo, model_known ? rb.dof : -1);
    }
    if (q_node) {
      if (auto q = r_.numbers(*q_node, "initial_q", -1)) {
        if (model_known && static_cast<int>(q->size()) != rb.dof)
          r_.error(*q_node, "initial_q has " + std::to_string(q->size()) + " values, robot '" + rb.model + "' has " +
                                std::to_string(rb.dof) + " joints");
        else
          rb.initial_q = *q;
      }
    }
    if (!rb.id.empty() && unique(robot_ids_, rb.id, n, "robot")) {
      s_.robots.push_back(rb);
      link_names_[rb.id] = std::move(links);
    }
  }

  /// A number or a list of 1 or `dof` numbers (dof < 0: unknown), each >= lo (> lo when lo_open).
  void gains(const YAML::Node& n, std::string_view what, std::vector<double>& out, double lo, bool lo_open, int dof) {
    std::vector<double> v;
    if (n.IsScalar()) {
      if (auto x = r_.number_in(n, what, lo, INFINITY, lo_open)) v.push_back(*x);
      if (v.empty()) return;
    } else if (auto xs = r_.numbers(n, what, -1)) {
      for (size_t i = 0; i < xs->size(); ++i)
        if (!r_.number_in(n[i], std::string(what) + "[" + std::to_string(i) + "]", lo, INFINITY, lo_open)) return;
      v = *xs;
    } else {
      return;
    }
    if (v.size() != 1 && dof >= 0 && static_cast<int>(v.size()) != dof) {
      r_.error(n, std::string(what) + " has " + std::to_string(v.size()) + " values, need 1 or " + std::to_string(dof) +
                      " (one per joint)");
      return;
    }
    out = v;
  }

  void servo(const YAML::Node& n, ServoSpec& sv, int dof) {
    for (const Entry& e : section(n, Section::kServo)) {
      if (e.key == "kp") gains(e.value, "servo kp", sv.kp, 0.0, true, dof);
      if (e.key == "kv") gains(e.value, "servo kv", sv.kv, 0.0, false, dof);
      if (e.key == "armature") gains(e.value, "servo armature", sv.armature, 0.0, false, dof);
      if (e.key == "gravity_compensation") r_.boolean(e.value, "gravity_compensation", sv.gravity_compensation);
    }
  }

  void rzeppa(const YAML::Node& n, RzeppaSpec& z) {
    std::optional<YAML::Node> jam_node;
    for (const Entry& e : section(n, Section::kRzeppa)) {
      const YAML::Node& v = e.value;
      if (e.key == "radius") r_.positive(v, "rzeppa radius", z.radius);
      if (e.key == "housing_radius") r_.positive(v, "housing_radius", z.housing_radius);
      if (e.key == "tool_radius") r_.positive(v, "tool_radius", z.tool_radius);
      if (e.key == "tool_length") r_.positive(v, "tool_length", z.tool_length);
      if (e.key == "stiffness") r_.positive(v, "stiffness", z.stiffness);
      if (e.key == "damping") r_.non_negative(v, "damping", z.damping);
      if (e.key == "clearance") r_.non_negative(v, "clearance", z.clearance);
      if (e.key == "insert_depth") r_.positive(v, "insert_depth", z.insert_depth);
      if (e.key == "open_stop")
        if (auto x = r_.number_in(v, "open_stop", -1.5, 0.0, false, true)) z.open_stop = *x;
      if (e.key == "close_stop")
        if (auto x = r_.number_in(v, "close_stop", 0.0, 1.5, true, false)) z.close_stop = *x;
      if (e.key == "stop_stiffness") r_.non_negative(v, "stop_stiffness", z.stop_stiffness);
      if (e.key == "balls" && r_.sequence(v, "balls"))
        for (size_t i = 0; i < v.size(); ++i)
          if (auto id = r_.string(v[i], "balls")) {
            if (std::find(z.balls.begin(), z.balls.end(), *id) != z.balls.end())
              r_.error(v[i], "ball '" + *id + "' is listed twice");
            else
              z.balls.push_back(*id), ball_nodes_.push_back(v[i]);
          }
      if (e.key == "opening") r_.vec3(v, "opening", z.opening);
      if (e.key == "capture_distance") r_.positive(v, "capture_distance", z.capture_distance);
      if (e.key == "jam_ball") jam_node = v;
      if (e.key == "jam_stiffness") r_.non_negative(v, "jam_stiffness", z.jam_stiffness);
      if (e.key == "unblock_time") r_.positive(v, "unblock_time", z.unblock_time);
      if (e.key == "unblock_distance") r_.positive(v, "unblock_distance", z.unblock_distance);
      if (e.key == "hand_stiffness") r_.non_negative(v, "hand_stiffness", z.hand_stiffness);
      if (e.key == "hand_damping") r_.non_negative(v, "hand_damping", z.hand_damping);
      if (e.key == "hand_force_limit") r_.positive(v, "hand_force_limit", z.hand_force_limit);
      if (e.key == "grip") r_.vec3(v, "grip", z.grip);
    }
    if (jam_node)
      if (auto k = r_.number_in(*jam_node, "jam_ball", 0.0, 1e6)) {
        if (*k != std::floor(*k))
          r_.error(*jam_node, "jam_ball must be an integer");
        else if (*k > static_cast<double>(z.balls.size()))
          r_.error(*jam_node,
                   "jam_ball is " + Reader::num(*k) + ", but the rig has " + std::to_string(z.balls.size()) + " balls");
        else
          z.jam_ball = static_cast<int>(*k);
      }
  }

  void object(const YAML::Node& n) {
    ObjectSpec o;
    held_by_count_ = -1;
    const auto es = section(n, Section::kObject);
    bool kind_ok = false;
    std::vector<std::string_view> given;
    for (const Entry& e : es) {
      given.push_back(e.key);
      if (e.key == "id") r_.string_to(e.value, "object id", o.id);
      if (e.key == "kind")
        if (auto k = r_.choice(e.value, "object kind", object_kind_names())) o.kind = ObjectKind(*k), kind_ok = true;
    }
    // Defaults that depend on the kind: furniture is static, boxes and items are free.
    o.fixed = !(o.kind == ObjectKind::kBox || o.kind == ObjectKind::kItem);
    for (const Entry& e : es) {
      if (e.key == "pose") r_.pose(e.value, "pose", o.pose);
      if (e.key == "parent") r_.string_to(e.value, "parent", o.parent), parent_nodes_.push_back(e.value);
      if (e.key == "size") r_.vec3(e.value, "size", o.size, true);
      if (e.key == "wall_thickness") r_.positive(e.value, "wall_thickness", o.wall_thickness);
      if (e.key == "belt_speed") r_.any_number(e.value, "belt_speed", o.belt_speed);
      if (e.key == "hold_zone") r_.non_negative(e.value, "hold_zone", o.hold_zone);
      if (e.key == "shape")
        if (auto c = r_.choice(e.value, "shape", item_shape_names())) o.shape = ItemShape(*c);
      if (e.key == "radius") r_.positive(e.value, "radius", o.radius);
      if (e.key == "height") r_.positive(e.value, "height", o.height);
      if (e.key == "jig_speed") r_.any_number(e.value, "jig_speed", o.jig_speed);
      if (e.key == "mesh")
        if (auto f = r_.file(e.value, "mesh")) o.mesh = *f;
      if (e.key == "mass") r_.positive(e.value, "mass", o.mass);
      if (e.key == "albedo")
        if (auto v = r_.number_in(e.value, "albedo", 0.0, 1.0)) o.albedo = *v;
      if (e.key == "rzeppa") rzeppa(e.value, o.rzeppa);
      if (e.key == "fixed") r_.boolean(e.value, "fixed", o.fixed);
      if (e.key == "friction") r_.non_negative(e.value, "friction", o.friction);
      if (e.key == "temperature_C")
        if (auto t = r_.number_in(e.value, "temperature_C", -273.15, 1000.0)) o.temperature_C = *t;
      if (e.key == "dictionary")
        if (auto d = r_.choice(e.value, "dictionary", dictionary_names())) o.dictionary = MarkerDictionary(*d);
      if (e.key == "held_by") held_by_count_ = e.value.IsSequence() ? static_cast<int>(e.value.size()) : -1;
      if (e.key == "held_by" && r_.sequence(e.value, "held_by"))
        for (size_t i = 0; i < e.value.size(); ++i)
          if (auto id = r_.string(e.value[i], "held_by")) {
            if (!find_robot(*id))
              unknown_ref(e.value[i], "robot", *id, robot_ids_);
            else if (std::find(o.held_by.begin(), o.held_by.end(), *id) != o.held_by.end())
              r_.error(e.value[i], "robot '" + *id + "' is listed twice in held_by");
            else
              o.held_by.push_back(*id);
          }
    }
    for (const Entry& e : es)  // after the dictionary, which bounds the id
      if (e.key == "marker_id")
        if (auto i = r_.number_in(e.value, "marker_id", 0, dictionary_size(o.dictionary) - 1)) {
          if (*i != std::floor(*i))
            r_.error(e.value, "marker_id must be an integer");
          else
            o.marker_id = int(*i);
        }
    if (kind_ok) kind_rules(n, o, given);
    if (!o.id.empty() && unique(object_ids_, o.id, n, "object")) s_.objects.push_back(o);
  }

  /// Which keys each kind needs and accepts, so that a misplaced key is not silently ignored.
  void kind_rules(const YAML::Node& n, ObjectSpec& o, const std::vector<std::string_view>& given) {
    const auto has = [&](std::string_view k) { return std::find(given.begin(), given.end(), k) != given.end(); };
    const std::string kind = to_string(o.kind);
    const auto need = [&](std::string_view k) {
      if (!has(k)) r_.error(n, "missing required key '" + std::string(k) + "' for a " + kind);
    };
    const auto refuse = [&](std::string_view k) {
      if (has(k)) r_.error(n, "key '" + std::string(k) + "' does not apply to a " + kind);
    };
    const bool cylinder = o.kind == ObjectKind::kItem && o.shape == ItemShape::kCylinder;
    const bool sphere = o.kind == ObjectKind::kItem && o.shape == ItemShape::kSphere;
    const bool rig = o.kind == ObjectKind::kRzeppaRig;
    if (cylinder) {
      need("radius"), need("height"), refuse("size");
    } else if (sphere) {
      need("radius"), refuse("size");
    } else if (rig) {
      refuse("size");
    } else {
      need("size");
    }
    if (!rig) refuse("rzeppa");
    if (rig) {
      need("held_by");
      if (held_by_count_ >= 0 && held_by_count_ != 1)
        r_.error(n, "a rzeppa_rig is held by exactly one robot, not " + std::to_string(held_by_count_));
      if (has("fixed")) r_.error(n, "key 'fixed' does not apply to a rzeppa_rig (its support is welded to the world)");
      if (has("parent")) r_.error(n, "key 'parent' does not apply to a rzeppa_rig (its pose is in the world)");
      if (rig_node_)
        r_.error(n, "a second rzeppa_rig (the first at line " + std::to_string(rig_node_->Mark().line + 1) +
                        "): at most one per scenario");
      else
        rig_node_ = n;
      o.fixed = true;
    }
    if (o.kind != ObjectKind::kBox) refuse("wall_thickness");
    if (o.kind != ObjectKind::kConveyor) refuse("belt_speed"), refuse("hold_zone");
    if (o.kind != ObjectKind::kItem) refuse("shape");
    if (o.kind != ObjectKind::kPanel && !cylinder && !sphere) refuse("radius");
    if (!cylinder) refuse("height");
    if (o.kind != ObjectKind::kPanel) refuse("jig_speed");
    if (o.kind != ObjectKind::kFixture) refuse("mesh");
    if (o.kind != ObjectKind::kItem && !rig) refuse("held_by");
    if (has("held_by") && has("fixed") && o.fixed) r_.error(n, "a held item must be free (fixed: false)");
    if (o.kind == ObjectKind::kPanel) need("radius");
    if (o.kind != ObjectKind::kMarker) refuse("dictionary"), refuse("marker_id");
    if (o.kind == ObjectKind::kMarker) {
      need("dictionary"), need("marker_id");
      if (has("size") && std::abs(o.size.x() - o.size.y()) > 1e-9)
        r_.error(n, "a marker is square: size must be [side, side, thickness]");
    }
    if (o.kind == ObjectKind::kBox && has("size") && has("wall_thickness") &&
        2 * o.wall_thickness >= std::min(o.size.x(), o.size.y()))
      r_.error(n, "wall_thickness leaves no room inside the box (2 × wall >= smaller side)");
  }

  void object_parents() {
    for (const YAML::Node& p : parent_nodes_) {
      if (!p.IsScalar()) continue;
      if (!find_object(p.Scalar())) unknown_ref(p, "parent object", p.Scalar(), object_ids_);
    }
    // A rig's balls: free sphere items defined anywhere in the list.
    for (const YAML::Node& b : ball_nodes_) {
      if (!b.IsScalar()) continue;
      const ObjectSpec* o = find_object(b.Scalar());
      if (!o)
        unknown_ref(b, "ball item", b.Scalar(), object_ids_);
      else if (o->kind != ObjectKind::kItem || o->shape != ItemShape::kSphere || o->fixed)
        r_.error(b, "ball '" + b.Scalar() + "' must be a free sphere item (kind: item, shape: sphere, not fixed)");
    }
  }

  void zone(const YAML::Node& n) {
    ZoneSpec z;
    const auto es = section(n, Section::kZone);
    for (const Entry& e : es) {
      if (e.key == "id") r_.string_to(e.value, "zone id", z.id);
      if (e.key == "center") r_.vec3(e.value, "center", z.center);
      if (e.key == "size") r_.vec3(e.value, "size", z.size, true);
    }
    if (!z.id.empty() && unique(zone_ids_, z.id, n, "zone")) s_.zones.push_back(z);
  }

  void noise(const YAML::Node& n, NoiseModel& out) {
    const auto es = section(n, Section::kNoise);
    for (const Entry& e : es) {
      if (e.key == "type")
        if (auto c = r_.choice(e.value, "noise type", noise_type_names())) out.type = NoiseType(*c);
      if (e.key == "stddev") r_.non_negative(e.value, "stddev", out.stddev);
      if (e.key == "half_width") r_.non_negative(e.value, "half_width", out.half_width);
      if (e.key == "bias") r_.any_number(e.value, "bias", out.bias);
    }
    const auto has = [&](std::string_view k) {
      return std::any_of(es.begin(), es.end(), [&](const Entry& e) { return e.key == k; });
    };
    if (out.type == NoiseType::kGaussian && !has("stddev")) r_.error(n, "gaussian noise needs 'stddev'");
    if (out.type == NoiseType::kUniform && !has("half_width")) r_.error(n, "uniform noise needs 'half_width'");
  }

  void intrinsics(const YAML::Node& n, CameraSpec& c) {
    const auto es = section(n, Section::kIntrinsics);
    for (const Entry& e : es) {
      if (e.key == "fx") r_.positive(e.value, "fx", c.fx);
      if (e.key == "fy") r_.positive(e.value, "fy", c.fy);
      if (e.key == "cx") r_.any_number(e.value, "cx", c.cx);
      if (e.key == "cy") r_.any_number(e.value, "cy", c.cy);
    }
  }

  void resolution(const YAML::Node& v, std::string_view what, int& out) {
    if (auto x = r_.number_in(v, what, 0.0, 16384.0, true)) {
      if (*x != std::floor(*x))
        r_.error(v, std::string(what) + " must be a whole number of pixels");
      else
        out = static_cast<int>(*x);
    }
  }

  void sensor(const YAML::Node& n) {
    SensorSpec x;
    const auto es = section(n, Section::kSensor);
    bool kind_ok = false;
    std::optional<YAML::Node> robot_node, link_node, fov_node, latency_node, log_rate_node, synced_node;
    std::vector<std::string_view> given;
    for (const Entry& e : es) {
      given.push_back(e.key);
      if (e.key == "id") r_.string_to(e.value, "sensor id", x.id);
      if (e.key == "kind")
        if (auto k = r_.choice(e.value, "sensor kind", sensor_kind_names())) x.kind = SensorKind(*k), kind_ok = true;
      if (e.key == "rate") {
        r_.positive(e.value, "rate", x.rate_Hz);
        above_physics_rate(e.value, "rate", x.rate_Hz);
      }
      if (e.key == "robot") robot_node = e.value;
      if (e.key == "link") link_node = e.value;
      if (e.key == "pose") r_.pose(e.value, "pose", x.pose);
      if (e.key == "noise") noise(e.value, x.noise);
      if (e.key == "bias")
        if (auto b = r_.numbers(e.value, "bias", 6)) x.wrench_bias = Eigen::Map<const Vec6>(b->data());
      if (e.key == "width") resolution(e.value, "width", x.camera.width);
      if (e.key == "height") resolution(e.value, "height", x.camera.height);
      if (e.key == "intrinsics") intrinsics(e.value, x.camera);
      if (e.key == "fov_y") fov_node = e.value;
      if (e.key == "near") r_.positive(e.value, "near", x.camera.near);
      if (e.key == "far") r_.positive(e.value, "far", x.camera.far);
      if (e.key == "log_rate") {
        r_.positive(e.value, "log_rate", x.camera.log_rate_Hz);
        log_rate_node = e.value;
      }
      if (e.key == "invalid_pixel_fraction")
        if (auto f = r_.number_in(e.value, "invalid_pixel_fraction", 0.0, 1.0, false, true))
          x.camera.invalid_pixel_fraction = *f;
      if (e.key == "latency") latency_node = e.value;
      if (e.key == "calibration_error")
        if (auto v = r_.numbers(e.value, "calibration_error", 2)) {
          if (!((*v)[0] >= 0 && (*v)[0] <= 0.1 && (*v)[1] >= 0 && (*v)[1] <= 0.2))
            r_.error(e.value,
                     "calibration_error is [translation m, rotation rad] standard deviations, each >= 0 "
                     "(at most 0.1 m and 0.2 rad)");
          else
            x.camera.calibration_error_m = (*v)[0], x.camera.calibration_error_rad = (*v)[1];
        }
      if (e.key == "renderer")
        if (auto c = r_.choice(e.value, "renderer", camera_renderer_names())) x.camera.renderer = CameraRendering(*c);
      if (e.key == "synced_with")
        if (auto id = r_.string(e.value, "synced_with")) x.camera.synced_with = *id, synced_node = e.value;
    }
    const auto has = [&](std::string_view k) { return std::find(given.begin(), given.end(), k) != given.end(); };
    if (robot_node) {
      if (auto id = r_.string(*robot_node, "robot")) {
        x.robot = *id;
        if (!find_robot(*id)) unknown_ref(*robot_node, "robot", *id, robot_ids_);
      }
    }
    if (link_node) {
      if (auto l = r_.string(*link_node, "link")) {
        x.link = *l;
        if (!robot_node)
          r_.error(*link_node, "link needs 'robot' to say whose link it is");
        else if (auto it = link_names_.find(x.robot); it != link_names_.end()) {
          std::vector<std::string_view> names(it->second.begin(), it->second.end());
          if (std::find(names.begin(), names.end(), *l) == names.end())
            r_.error(*link_node, "robot '" + x.robot + "' has no link '" + *l + "'" + did_you_mean(*l, names) +
                                     "; links: " + join(names));
        }
      }
    }
    if (kind_ok) {
      const std::string kind = to_string(x.kind);
      const bool cam = is_camera(x.kind);
      if (!cam && !has("robot")) r_.error(n, "missing required key 'robot' for a " + kind + " sensor");
      if (x.kind != SensorKind::kWrench && x.kind != SensorKind::kFtSensor && has("bias"))
        r_.error(n, "key 'bias' does not apply to a " + kind + " sensor (use noise.bias)");
      if (cam) {
        if (!has("width")) r_.error(n, "missing required key 'width' for a " + kind);
        if (!has("height")) r_.error(n, "missing required key 'height' for a " + kind);
        if (has("intrinsics") == has("fov_y"))
          r_.error(n, "a " + kind + " needs exactly one of 'intrinsics' (fx, fy, cx, cy) or 'fov_y'");
        if (fov_node)
          if (auto f = r_.number_in(*fov_node, "fov_y", 0.0, std::numbers::pi, true, true)) {
            // Square pixels, principal point in the image centre.
            x.camera.fy = 0.5 * x.camera.height / std::tan(0.5 * *f);
            x.camera.fx = x.camera.fy;
            x.camera.cx = 0.5 * x.camera.width;
            x.camera.cy = 0.5 * x.camera.height;
          }
        if (has("near") && has("far") && x.camera.far <= x.camera.near) r_.error(n, "far must be greater than near");
        if (!has("rate")) x.rate_Hz = 30.0;
        // At most one frame in flight per camera (the simulator double-buffers), so latency <= one period.
        if (latency_node)
          if (auto l = r_.number_in(*latency_node, "latency", 0.0, 1.0 / x.rate_Hz * (1.0 + 1e-9), false, false))
            x.camera.latency_s = *l;
        if (log_rate_node && x.camera.log_rate_Hz > x.rate_Hz * (1.0 + 1e-9))
          r_.error(*log_rate_node, "log_rate is " + Reader::num(x.camera.log_rate_Hz) +
                                       " Hz, above the camera's rate " + Reader::num(x.rate_Hz) + " Hz");
      } else {
        for (const KeySpec& k : schema_section(Section::kSensor).keys)  // the camera-only keys
          if (k.applies.rfind("cameras", 0) == 0 && has(k.name))
            r_.error(n, "key '" + k.name + "' does not apply to a " + kind + " sensor");
      }
    }
    if (!x.id.empty() && unique(sensor_ids_, x.id, n, "sensor")) {
      s_.sensors.push_back(x);
      if (synced_node && is_camera(x.kind)) synced_nodes_.emplace_back(x.id, *synced_node);
    }
  }

  // synced_with names another camera, defined anywhere in the list, that is not synced itself and not slower.
  void synced_cameras() {
    for (const auto& [id, node] : synced_nodes_) {
      const SensorSpec* x = find_sensor(id);
      if (x == nullptr) continue;  // its own errors are reported already
      const std::string& other = x->camera.synced_with;
      const SensorSpec* o = find_sensor(other);
      if (o == nullptr)
        unknown_ref(node, "sensor", other, sensor_ids_);
      else if (o == x)
        r_.error(node, "synced_with names the camera itself");
      else if (!is_camera(o->kind))
        r_.error(node, "synced_with names '" + other + "', a " + to_string(o->kind) + " sensor: it must be a camera");
      else if (!o->camera.synced_with.empty())
        r_.error(node, "synced_with names '" + other + "', which is synced with '" + o->camera.synced_with +
                           "' itself: name that one");
      else if (x->rate_Hz > o->rate_Hz * (1.0 + 1e-9))
        r_.error(node, "rate " + Reader::num(x->rate_Hz) + " Hz is above the rate of '" + other + "' (" +
                           Reader::num(o->rate_Hz) + " Hz) it is synced with");
    }
  }

  void human(const YAML::Node& n) {
    HumanSpec h;
    const auto es = section(n, Section::kHuman);
    for (const Entry& e : es) {
      if (e.key == "id") r_.string_to(e.value, "human id", h.id);
      if (e.key == "start") r_.pose(e.value, "start", h.start);
      if (e.key == "avatar")
        for (const Entry& a : section(e.value, Section::kAvatar)) {
          if (a.key == "height") {
            if (auto v = r_.number_in(a.value, "avatar height", 0.5, 2.5)) h.avatar.height = *v;
          }
          if (a.key == "shoulder_width") r_.positive(a.value, "shoulder_width", h.avatar.shoulder_width);
          if (a.key == "arm_length") r_.positive(a.value, "arm_length", h.avatar.arm_length);
          if (a.key == "mass") r_.positive(a.value, "avatar mass", h.avatar.mass);
          if (a.key == "glove_albedo")
            if (auto v = r_.number_in(a.value, "glove_albedo", 0.0, 1.0)) h.avatar.glove_albedo = *v;
        }
      if (e.key == "script" && r_.sequence(e.value, "script"))
        for (size_t i = 0; i < e.value.size(); ++i) action(e.value[i], h);
      if (e.key == "randomize") human_randomize(e.value, h.randomize);
      if (e.key == "place_slide") r_.boolean(e.value, "place_slide", h.place_slide);
    }
    human_id_ = h.id;
    if (n.IsMap()) s_.human = h;
  }

  void action(const YAML::Node& n, HumanSpec& h) {
    HumanAction a;
    const auto es = section(n, Section::kAction);
    bool type_ok = false;
    std::vector<std::string_view> given;
    std::optional<YAML::Node> object_node, zone_node, frame_node, place_node;
    for (const Entry& e : es) {
      given.push_back(e.key);
      if (e.key == "relative_to") frame_node = e.value;
      if (e.key == "place") place_node = e.value;
      if (e.key == "action")
        if (auto c = r_.choice(e.value, "action", action_names())) a.type = ActionType(*c), type_ok = true;
      if (e.key == "at") {
        if (auto v = r_.number_in(e.value, "at", 0.0, INFINITY)) {
          a.start_s = *v;
          if (s_.duration_s > 0 && *v >= s_.duration_s)
            r_.error(e.value, "at is " + Reader::num(*v) + " s, after the end of the run");
          // The script is a sequence: an explicit start before an earlier one is a typo, not a reordering.
          if (*v < last_at_)
            r_.error(e.value, "at is " + Reader::num(*v) + " s, before an earlier action's start (" +
                                  Reader::num(last_at_) + " s)");
          last_at_ = std::max(last_at_, *v);
        }
      }
      if (e.key == "duration") r_.positive(e.value, "duration", a.duration_s);
      if (e.key == "speed")
        if (auto v = r_.number_in(e.value, "speed", 0.0, kMaxHumanSpeed, true)) a.speed = *v;
      if (e.key == "target") {
        Vec3 t = Vec3::Zero();
        const size_t before = r_.problems.size();
        r_.vec3(e.value, "target", t);
        if (r_.problems.size() == before) a.target = t;
      }
      if (e.key == "displacement") r_.vec3(e.value, "displacement", a.displacement);
      if (e.key == "angle") r_.any_number(e.value, "angle", a.angle);
      if (e.key == "distance") r_.non_negative(e.value, "distance", a.distance);
      if (e.key == "timeout") r_.positive(e.value, "timeout", a.timeout_s);
      if (e.key == "from") r_.any_number(e.value, "from", a.from);
      if (e.key == "to") r_.any_number(e.value, "to", a.to);
      if (e.key == "passes")
        if (auto v = r_.number_in(e.value, "passes", 1.0, 20.0)) {
          if (*v != std::floor(*v))
            r_.error(e.value, "passes must be an integer");
          else
            a.passes = static_cast<int>(*v);
        }
      if (e.key == "object") object_node = e.value;
      if (e.key == "zone") zone_node = e.value;
      if (e.key == "hand")
        if (auto c = r_.choice(e.value, "hand", hand_names())) a.hand = *c == 0 ? "left" : "right";
      if (e.key == "randomize") randomize(e.value, a.randomize);
    }
    if (object_node)
      if (auto id = r_.string(*object_node, "object")) {
        a.object = *id;
        if (!find_object(*id)) unknown_ref(*object_node, "object", *id, object_ids_);
      }
    if (frame_node) {
      if (type_ok && a.type != ActionType::kPickPlace)
        r_.error(*frame_node, "relative_to applies to pick_place only, not " + std::string(to_string(a.type)));
      else if (auto id = r_.string(*frame_node, "relative_to")) {
        a.relative_to = *id;
        if (!find_object(*id)) unknown_ref(*frame_node, "object", *id, object_ids_);
      }
    }
    if (place_node) {
      if (type_ok && a.type != ActionType::kPickPlace)
        r_.error(*place_node, "place applies to pick_place only, not " + std::string(to_string(a.type)));
      else if (auto c = r_.choice(*place_node, "place", place_mode_names())) {
        a.place = PlaceMode(*c);
        // A free spot is a place in a box: the box the target is relative to.
        const ObjectSpec* frame = a.relative_to.empty() ? nullptr : find_object(a.relative_to);
        if (a.place == PlaceMode::kFreeSpot && !frame_node)
          r_.error(*place_node, "place: free_spot needs relative_to: a box (the box whose free spots are used)");
        else if (a.place == PlaceMode::kFreeSpot && frame && frame->kind != ObjectKind::kBox)
          r_.error(*place_node, "place: free_spot needs relative_to a box, '" + a.relative_to + "' is of kind " +
                                    to_string(frame->kind));
      }
    }
    if (zone_node)
      if (auto id = r_.string(*zone_node, "zone")) {
        a.zone = *id;
        if (std::none_of(s_.zones.begin(), s_.zones.end(), [&](const ZoneSpec& z) { return z.id == *id; }))
          unknown_ref(*zone_node, "zone", *id, zone_ids_);
      }
    if (type_ok) action_rules(n, a, given);
    h.script.push_back(a);
  }

  void action_rules(const YAML::Node& n, const HumanAction& a, const std::vector<std::string_view>& given) {
    const auto has = [&](std::string_view k) { return std::find(given.begin(), given.end(), k) != given.end(); };
    const std::string type = to_string(a.type);
    const auto need = [&](std::string_view k) {
      if (!has(k)) r_.error(n, "missing required key '" + std::string(k) + "' for action " + type);
    };
    for (std::string_view k : action_type_specs()[static_cast<size_t>(a.type)].needs) need(k);
    // wait_clear watches an object's box or a point, exactly one of them.
    if (a.type == ActionType::kWaitClear && has("object") == has("target"))
      r_.error(n, "action wait_clear needs an object or a target to watch (one of them, not both)");
    if (a.type != ActionType::kGuide)
      for (std::string_view k : {"from", "to", "passes"})
        if (has(k)) r_.error(n, "key '" + std::string(k) + "' applies to action guide only, not " + type);
    if (a.type == ActionType::kGuide && !(a.from < 0.0 && a.to > 0.0))
      r_.error(n, "action guide sweeps through ψ = 0: needs from < 0 < to, has from " + Reader::num(a.from) + ", to " +
                      Reader::num(a.to));
    if (a.type == ActionType::kGuide)
      if (const ObjectSpec* o = a.object.empty() ? nullptr : find_object(a.object);
          o && o->kind == ObjectKind::kRzeppaRig && (a.from < o->rzeppa.open_stop || a.to > o->rzeppa.close_stop))
        r_.error(n, "action guide sweeps [" + Reader::num(a.from) + ", " + Reader::num(a.to) +
                        "] rad beyond the rig's stops [" + Reader::num(o->rzeppa.open_stop) + ", " +
                        Reader::num(o->rzeppa.close_stop) + "]");
    // An object an action handles must be of a kind it can handle.
    if (const ObjectSpec* o = a.object.empty() ? nullptr : find_object(a.object)) {
      const bool box_action = a.type == ActionType::kPushBox || a.type == ActionType::kRotateBox;
      const bool item_action =
          a.type == ActionType::kPickPlace || a.type == ActionType::kRemoveItem || a.type == ActionType::kInsertBall;
      if (box_action && o->kind != ObjectKind::kBox)
        r_.error(n, "action " + type + " needs a box, '" + a.object + "' is of kind " + to_string(o->kind));
      if (item_action && o->kind != ObjectKind::kItem)
        r_.error(n, "action " + type + " needs an item, '" + a.object + "' is of kind " + to_string(o->kind));
      if (a.type == ActionType::kGuide && o->kind != ObjectKind::kRzeppaRig)
        r_.error(n, "action guide needs a rzeppa_rig, '" + a.object + "' is of kind " + to_string(o->kind));
    }
  }

  // `randomize: false | true` or a map of ranges (human.randomize); the ranges are checked at their values.
  void human_randomize(const YAML::Node& n, CoworkerRandomization& out) {
    if (n.IsScalar()) {
      bool on = true;
      if (!YAML::convert<bool>::decode(n, on))
        r_.error(n, "human randomize must be true, false or a map of ranges, not '" + n.Scalar() + "'");
      else
        out.enabled = on;
      return;
    }
    for (const Entry& e : section(n, Section::kHumanRandomize)) {
      const YAML::Node& v = e.value;
      if (e.key == "enabled") r_.boolean(v, "enabled", out.enabled);
      if (e.key == "at_jitter")
        if (auto x = r_.number_in(v, "at_jitter", 0.0, 60.0)) out.at_jitter_s = *x;
      if (e.key == "duration_jitter")
        if (auto x = r_.number_in(v, "duration_jitter", 0.0, 0.9)) out.duration_jitter = *x;
      if (e.key == "skip_probability")
        if (auto x = r_.number_in(v, "skip_probability", 0.0, 1.0)) out.skip_probability = *x;
      if (e.key == "shuffle_items") r_.boolean(v, "shuffle_items", out.shuffle_items);
      if (e.key == "place_jitter")
        if (auto x = r_.number_in(v, "place_jitter", 0.0, 0.1)) out.place_jitter_m = *x;
      if (e.key == "place_choices")
        if (auto x = r_.number_in(v, "place_choices", 1.0, 64.0)) {
          if (*x != std::floor(*x))
            r_.error(v, "place_choices must be an integer, not " + Reader::num(*x));
          else
            out.place_choices = static_cast<int>(*x);
        }
      if (e.key == "push_jitter")
        if (auto x = r_.number_in(v, "push_jitter", 0.0, 0.9)) out.push_jitter = *x;
      if (e.key == "rotate_jitter")
        if (auto x = r_.number_in(v, "rotate_jitter", 0.0, 0.9)) out.rotate_jitter = *x;
    }
  }

  void randomize(const YAML::Node& n, Randomization& out) {
    for (const Entry& e : section(n, Section::kRandomize)) {
      if (e.key == "start_jitter") r_.non_negative(e.value, "start_jitter", out.start_jitter_s);
      if (e.key == "position_jitter") r_.non_negative(e.value, "position_jitter", out.position_jitter_m);
      if (e.key == "speed_range")
        if (auto v = r_.numbers(e.value, "speed_range", 2)) {
          if ((*v)[0] <= 0 || (*v)[0] > (*v)[1] || (*v)[1] > kMaxHumanSpeed)
            r_.error(e.value, "speed_range must be [min, max] with 0 < min <= max <= 2 m/s");
          else
            out.speed_min = (*v)[0], out.speed_max = (*v)[1];
        }
    }
  }

  void mark(const std::string& where, const YAML::Node& n) {
    const YAML::Mark m = n.Mark();
    if (!m.is_null() && m.line >= 0) s_.positions[where] = {m.line + 1, m.column + 1};
  }

  /// role: id, each a plain name; which roles a cell has is checked against its declaration (app::check_cell).
  void bindings(const YAML::Node& n) {
    if (!n.IsMap()) {
      if (!n.IsNull()) r_.error(n, "bindings must be a map of role: id");
      return;
    }
    for (auto it = n.begin(); it != n.end(); ++it) {
      const YAML::Node k = it->first;
      const YAML::Node v = it->second;
      if (!k.IsScalar() || k.Scalar().empty()) {
        r_.error(k, "a role name must be a plain string");
        continue;
      }
      const std::string key = k.Scalar();
      if (s_.bindings.count(key)) {
        r_.error(k, "duplicate binding '" + key + "'");
        continue;
      }
      if (!v.IsScalar() || v.Scalar().empty()) {
        r_.error(v, "binding '" + key + "' must be the id of a robot, sensor or object");
        continue;
      }
      s_.bindings[key] = v.Scalar();
      mark("bindings." + key, k), mark("bindings." + key + "=", v);
    }
  }

  void params(const YAML::Node& n) {
    if (!n.IsMap()) {
      if (!n.IsNull()) r_.error(n, "params must be a map of name: value");
      return;
    }
    for (auto it = n.begin(); it != n.end(); ++it) {
      const YAML::Node k = it->first;
      const YAML::Node v = it->second;
      if (!k.IsScalar() || k.Scalar().empty()) {
        r_.error(k, "a parameter name must be a plain string");
        continue;
      }
      const std::string key = k.Scalar();
      if (s_.params.count(key)) {
        r_.error(k, "duplicate parameter '" + key + "'");
        continue;
      }
      const std::string what = "parameter '" + key + "'";
      mark("params." + key, k), mark("params." + key + "=", v);
      if (v.IsSequence()) {
        if (auto xs = r_.numbers(v, what, -1)) s_.params[key] = *xs;
      } else if (v.IsScalar()) {
        bool b = false;
        double d = 0.0;
        const std::string& s = v.Scalar();
        const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), d);
        const bool is_number = !s.empty() && ec == std::errc() && ptr == s.data() + s.size();
        if (v.Tag() == "!") {  // quoted: a string even if it looks like a number or a bool
          s_.params[key] = s;
        } else if (is_number) {
          if (auto x = r_.number(v, what)) s_.params[key] = *x;
        } else if (v.Tag() != "!" && YAML::convert<bool>::decode(v, b)) {
          s_.params[key] = b;
        } else if (s == ".nan" || s == ".inf" || s == "-.inf" || s == ".NaN" || s == ".Inf") {
          r_.error(v, what + " must be a finite number, not " + s);
        } else {
          s_.params[key] = s;
        }
      } else {
        r_.error(v, what + " must be a number, a bool, a string or a list of numbers");
      }
    }
  }

  void fault(const YAML::Node& n) {
    FaultSpec f;
    const auto es = section(n, Section::kFault);
    bool kind_ok = false;
    std::optional<YAML::Node> target_node, channel_node, magnitude_node;
    for (const Entry& e : es) {
      if (e.key == "kind")
        if (auto k = r_.choice(e.value, "fault kind", fault_kind_names())) f.kind = FaultKind(*k), kind_ok = true;
      if (e.key == "target") target_node = e.value;
      if (e.key == "start") {
        if (auto v = r_.number_in(e.value, "start", 0.0, INFINITY)) {
          f.start_s = *v;
          if (s_.duration_s > 0 && *v >= s_.duration_s)
            r_.error(e.value, "start is " + Reader::num(*v) + " s, after the end of the run");
        }
      }
      if (e.key == "duration") r_.positive(e.value, "duration", f.duration_s);
      if (e.key == "magnitude") r_.any_number(e.value, "magnitude", f.magnitude), magnitude_node = e.value;
      if (e.key == "channel") channel_node = e.value;
    }
    if (channel_node)
      if (auto c = r_.number_in(*channel_node, "channel", -1.0, 1e6)) {
        if (*c != std::floor(*c))
          r_.error(*channel_node, "channel must be a whole number");
        else
          f.channel = static_cast<int>(*c);
      }
    if (target_node)
      if (auto t = r_.string(*target_node, "target")) {
        f.target = *t;
        if (kind_ok) fault_target(*target_node, f);
      }
    if (kind_ok && f.kind == FaultKind::kHumanSpeedOverride && magnitude_node && f.magnitude > kMaxHumanSpeed)
      r_.error(*magnitude_node, "human speed override is " + Reader::num(f.magnitude) + " m/s, must be <= 2");
    if (kind_ok && f.kind == FaultKind::kHumanSpeedOverride && magnitude_node && f.magnitude <= 0)
      r_.error(*magnitude_node, "human speed override must be > 0 m/s");
    if (kind_ok && f.kind == FaultKind::kGraspSlip && magnitude_node && f.magnitude < 0)
      r_.error(*magnitude_node,
               "grasp slip scales the pads' friction by " + Reader::num(f.magnitude) + ", must be >= 0");
    s_.faults.push_back(f);
  }

  void fault_target(const YAML::Node& at, const FaultSpec& f) {
    const std::string kind = to_string(f.kind);
    if (f.kind == FaultKind::kJointTorqueBias) {
      const RobotSpec* rb = find_robot(f.target);
      if (!rb) return unknown_ref(at, "robot", f.target, robot_ids_);
      if (f.channel >= rb->dof && rb->dof > 0)
        r_.error(at, "channel " + std::to_string(f.channel) + " is not a joint of '" + f.target + "' (" +
                         std::to_string(rb->dof) + " joints)");
      return;
    }
    if (f.kind == FaultKind::kGraspSlip) {
      const RobotSpec* rb = find_robot(f.target);
      if (!rb) return unknown_ref(at, "robot", f.target, robot_ids_);
      if (!rb->gripper) r_.error(at, "fault " + kind + " needs a gripper, robot '" + f.target + "' has none");
      return;
    }
    if (f.kind == FaultKind::kHumanSpeedOverride) {
      if (!s_.human)
        r_.error(at, "fault " + kind + " needs a 'human' in the scenario");
      else if (f.target != human_id_)
        r_.error(at, "unknown human '" + f.target + "'; the human is '" + human_id_ + "'");
      return;
    }
    const SensorSpec* x = find_sensor(f.target);
    if (!x) return unknown_ref(at, "sensor", f.target, sensor_ids_);
    const bool camera_fault = f.kind == FaultKind::kCameraBlackout || f.kind == FaultKind::kFrameDrop;
    if (camera_fault && !is_camera(x->kind))
      r_.error(at, "fault " + kind + " needs a camera, '" + f.target + "' is of kind " + to_string(x->kind));
    if (f.kind == FaultKind::kWrenchSpike && x->kind != SensorKind::kWrench && x->kind != SensorKind::kFtSensor)
      r_.error(at,
               "fault " + kind + " needs a wrench or ft_sensor, '" + f.target + "' is of kind " + to_string(x->kind));
  }

  Reader& r_;
  Scenario& s_;
  std::vector<Ref> robot_ids_, object_ids_, sensor_ids_, zone_ids_;
  std::vector<YAML::Node> parent_nodes_;
  std::vector<YAML::Node> ball_nodes_;  // a rzeppa_rig's balls, checked once every object is read
  std::optional<YAML::Node> rig_node_;  // the (only) rzeppa_rig
  int held_by_count_ = -1;              // the object being read: entries of its held_by list, −1 none
  std::vector<std::pair<std::string, YAML::Node>> synced_nodes_;  // camera id, its synced_with value
  std::map<std::string, std::vector<std::string>> link_names_;
  std::string human_id_;
  double last_at_ = 0.0;
};

ScenarioResult load(const std::string& text, const std::string& origin, const fs::path& base_dir) {
  Reader r(origin, base_dir);
  Scenario s;
  s.source = origin;
  try {
    const YAML::Node root = YAML::Load(text);
    ScenarioReader(r, s).read(root);
  } catch (const YAML::Exception& e) {
    // Syntax errors carry a mark; e.msg is the message without yaml-cpp's own "yaml-cpp: error at ..." prefix.
    r.error(e.mark, e.msg.empty() ? std::string("YAML error") : e.msg);
  } catch (const std::exception& e) {
    r.error(YAML::Mark::null_mark(), std::string("internal error while reading the scenario: ") + e.what());
  } catch (...) {
    r.error(YAML::Mark::null_mark(), "internal error while reading the scenario");
  }
  if (!r.problems.empty()) {
    // In file order, as a compiler reports; the walk itself goes by dependency (robots before sensors).
    std::stable_sort(r.problems.begin(), r.problems.end(), [](const Diagnostic& a, const Diagnostic& b) {
      return a.line != b.line ? a.line < b.line : a.column < b.column;
    });
    return ScenarioResult(std::move(r.problems));
  }
  return ScenarioResult(std::move(s));
}

// --- writing ---------------------------------------------------------------------------------------
/// The shortest text that reads back to the same double (0.4, not 0.40000000000000002).
std::string shortest(double v) {
  char buf[32];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, ptr) : std::string("0");
}

void emit_vec(YAML::Emitter& out, const char* key, const double* v, int n) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < n; ++i) out << shortest(v[i]);
  out << YAML::EndSeq;
}
void emit_vec3(YAML::Emitter& out, const char* key, const Vec3& v) { emit_vec(out, key, v.data(), 3); }
void emit_pose(YAML::Emitter& out, const char* key, const PoseSpec& p) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
  emit_vec3(out, "xyz", p.xyz);
  emit_vec3(out, "rpy", p.rpy);
  out << YAML::EndMap;
}
template <typename T>
void emit(YAML::Emitter& out, const char* key, const T& v) {
  out << YAML::Key << key << YAML::Value << v;
}
void emit(YAML::Emitter& out, const char* key, double v) { out << YAML::Key << key << YAML::Value << shortest(v); }

void emit_object(YAML::Emitter& out, const ObjectSpec& o) {
  out << YAML::BeginMap;
  emit(out, "id", o.id);
  emit(out, "kind", to_string(o.kind));
  emit_pose(out, "pose", o.pose);
  if (!o.parent.empty()) emit(out, "parent", o.parent);
  const bool cylinder = o.kind == ObjectKind::kItem && o.shape == ItemShape::kCylinder;
  const bool sphere = o.kind == ObjectKind::kItem && o.shape == ItemShape::kSphere;
  const bool rig = o.kind == ObjectKind::kRzeppaRig;
  if (!cylinder && !sphere && !rig) emit_vec3(out, "size", o.size);
  if (o.kind == ObjectKind::kBox) emit(out, "wall_thickness", o.wall_thickness);
  if (o.kind == ObjectKind::kConveyor) emit(out, "belt_speed", o.belt_speed);
  if (o.kind == ObjectKind::kConveyor && o.hold_zone > 0) emit(out, "hold_zone", o.hold_zone);
  if (o.kind == ObjectKind::kItem) emit(out, "shape", item_shape_names()[static_cast<size_t>(o.shape)].data());
  if (cylinder || sphere || o.kind == ObjectKind::kPanel) emit(out, "radius", o.radius);
  if (cylinder) emit(out, "height", o.height);
  if (o.kind == ObjectKind::kPanel) emit(out, "jig_speed", o.jig_speed);
  if (o.kind == ObjectKind::kFixture && !o.mesh.empty()) emit(out, "mesh", o.mesh);
  emit(out, "mass", o.mass);
  if (!rig) emit(out, "fixed", o.fixed);
  if (o.albedo >= 0) emit(out, "albedo", o.albedo);
  emit(out, "friction", o.friction);
  emit(out, "temperature_C", o.temperature_C);
  if (!o.held_by.empty()) {
    out << YAML::Key << "held_by" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const std::string& r : o.held_by) out << r;
    out << YAML::EndSeq;
  }
  if (o.kind == ObjectKind::kMarker) {
    emit(out, "dictionary", to_string(o.dictionary));
    emit(out, "marker_id", o.marker_id);
  }
  if (rig) {
    const RzeppaSpec& z = o.rzeppa;
    out << YAML::Key << "rzeppa" << YAML::Value << YAML::BeginMap;
    emit(out, "radius", z.radius);
    emit(out, "housing_radius", z.housing_radius);
    emit(out, "tool_radius", z.tool_radius);
    emit(out, "tool_length", z.tool_length);
    emit(out, "stiffness", z.stiffness);
    emit(out, "damping", z.damping);
    emit(out, "clearance", z.clearance);
    emit(out, "insert_depth", z.insert_depth);
    emit(out, "open_stop", z.open_stop);
    emit(out, "close_stop", z.close_stop);
    emit(out, "stop_stiffness", z.stop_stiffness);
    if (!z.balls.empty()) {
      out << YAML::Key << "balls" << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (const std::string& b : z.balls) out << b;
      out << YAML::EndSeq;
    }
    emit_vec3(out, "opening", z.opening);
    emit(out, "capture_distance", z.capture_distance);
    emit(out, "jam_ball", z.jam_ball);
    emit(out, "jam_stiffness", z.jam_stiffness);
    emit(out, "unblock_time", z.unblock_time);
    emit(out, "unblock_distance", z.unblock_distance);
    emit(out, "hand_stiffness", z.hand_stiffness);
    emit(out, "hand_damping", z.hand_damping);
    emit(out, "hand_force_limit", z.hand_force_limit);
    emit_vec3(out, "grip", z.grip);
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
}

void emit_sensor(YAML::Emitter& out, const SensorSpec& x) {
  out << YAML::BeginMap;
  emit(out, "id", x.id);
  emit(out, "kind", to_string(x.kind));
  emit(out, "rate", x.rate_Hz);
  if (!x.robot.empty()) emit(out, "robot", x.robot);
  if (!x.link.empty()) emit(out, "link", x.link);
  emit_pose(out, "pose", x.pose);
  out << YAML::Key << "noise" << YAML::Value << YAML::Flow << YAML::BeginMap;
  emit(out, "type", noise_type_names()[static_cast<size_t>(x.noise.type)].data());
  emit(out, "stddev", x.noise.stddev);
  emit(out, "half_width", x.noise.half_width);
  emit(out, "bias", x.noise.bias);
  out << YAML::EndMap;
  if (x.kind == SensorKind::kWrench || x.kind == SensorKind::kFtSensor) emit_vec(out, "bias", x.wrench_bias.data(), 6);
  if (is_camera(x.kind)) {
    const CameraSpec& c = x.camera;
    emit(out, "width", c.width);
    emit(out, "height", c.height);
    out << YAML::Key << "intrinsics" << YAML::Value << YAML::Flow << YAML::BeginMap;
    emit(out, "fx", c.fx);
    emit(out, "fy", c.fy);
    emit(out, "cx", c.cx);
    emit(out, "cy", c.cy);
    out << YAML::EndMap;
    emit(out, "near", c.near);
    emit(out, "far", c.far);
    emit(out, "invalid_pixel_fraction", c.invalid_pixel_fraction);
    emit(out, "latency", c.latency_s);
    emit(out, "renderer", camera_renderer_names()[static_cast<size_t>(c.renderer)].data());
    emit(out, "log_rate", image_log_rate_Hz(x));
    if (!c.synced_with.empty()) emit(out, "synced_with", c.synced_with);
    if (c.calibration_error_m > 0 || c.calibration_error_rad > 0) {
      out << YAML::Key << "calibration_error" << YAML::Value << YAML::Flow << YAML::BeginSeq << c.calibration_error_m
          << c.calibration_error_rad << YAML::EndSeq;
    }
  }
  out << YAML::EndMap;
}

void emit_action(YAML::Emitter& out, const HumanAction& a) {
  out << YAML::BeginMap;
  emit(out, "action", to_string(a.type));
  if (a.start_s >= 0) emit(out, "at", a.start_s);
  if (a.duration_s > 0) emit(out, "duration", a.duration_s);
  emit(out, "speed", a.speed);
  if (a.target) emit_vec3(out, "target", *a.target);
  emit_vec3(out, "displacement", a.displacement);
  emit(out, "angle", a.angle);
  emit(out, "distance", a.distance);
  if (a.type == ActionType::kWaitClear || a.type == ActionType::kWaitStill) emit(out, "timeout", a.timeout_s);
  if (a.type == ActionType::kGuide) {
    emit(out, "from", a.from);
    emit(out, "to", a.to);
    emit(out, "passes", a.passes);
  }
  if (!a.object.empty()) emit(out, "object", a.object);
  if (!a.zone.empty()) emit(out, "zone", a.zone);
  emit(out, "hand", a.hand);
  if (!a.relative_to.empty()) emit(out, "relative_to", a.relative_to);
  if (a.place != PlaceMode::kTarget) emit(out, "place", place_mode_names()[static_cast<size_t>(a.place)].data());
  const Randomization& r = a.randomize;
  out << YAML::Key << "randomize" << YAML::Value << YAML::Flow << YAML::BeginMap;
  emit(out, "start_jitter", r.start_jitter_s);
  emit(out, "position_jitter", r.position_jitter_m);
  // [0, 0] means "keep speed" but is not a valid range to read back: leave it out.
  if (r.speed_max > 0) {
    const double range[2] = {r.speed_min, r.speed_max};  // NOLINT(modernize-avoid-c-arrays)
    emit_vec(out, "speed_range", range, 2);
  }
  out << YAML::EndMap << YAML::EndMap;
}

}  // namespace

std::string to_yaml(const Scenario& s) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  emit(out, "name", s.name);
  emit(out, "cell", to_string(s.cell));
  emit(out, "duration", s.duration_s);
  emit(out, "seed", s.seed);
  emit(out, "timestep", s.timestep_s);
  out << YAML::Key << "robots" << YAML::Value << YAML::BeginSeq;
  for (const RobotSpec& rb : s.robots) {
    out << YAML::BeginMap;
    emit(out, "id", rb.id);
    if (rb.urdf.empty())
      emit(out, "model", rb.model);
    else
      emit(out, "urdf", rb.urdf);
    emit_pose(out, "base", rb.base);
    if (!rb.initial_q.empty()) emit_vec(out, "initial_q", rb.initial_q.data(), static_cast<int>(rb.initial_q.size()));
    emit(out, "control_rate", rb.control_rate_Hz);
    emit(out, "control_mode", rb.control_mode == ControlMode::kTorque ? "torque" : "position");
    emit(out, "gripper", rb.gripper);
    if (rb.gripper) emit(out, "finger_length", rb.finger_length);
    if (rb.control_mode == ControlMode::kPosition) {
      out << YAML::Key << "servo" << YAML::Value << YAML::Flow << YAML::BeginMap;
      emit_vec(out, "kp", rb.servo.kp.data(), static_cast<int>(rb.servo.kp.size()));
      emit_vec(out, "kv", rb.servo.kv.data(), static_cast<int>(rb.servo.kv.size()));
      if (!rb.servo.armature.empty())
        emit_vec(out, "armature", rb.servo.armature.data(), static_cast<int>(rb.servo.armature.size()));
      emit(out, "gravity_compensation", rb.servo.gravity_compensation);
      out << YAML::EndMap;
    }
    emit(out, "albedo", rb.albedo);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "objects" << YAML::Value << YAML::BeginSeq;
  for (const ObjectSpec& o : s.objects) emit_object(out, o);
  out << YAML::EndSeq;
  out << YAML::Key << "zones" << YAML::Value << YAML::BeginSeq;
  for (const ZoneSpec& z : s.zones) {
    out << YAML::Flow << YAML::BeginMap;
    emit(out, "id", z.id);
    emit_vec3(out, "center", z.center);
    emit_vec3(out, "size", z.size);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "sensors" << YAML::Value << YAML::BeginSeq;
  for (const SensorSpec& x : s.sensors) emit_sensor(out, x);
  out << YAML::EndSeq;
  if (s.human) {
    const HumanSpec& h = *s.human;
    out << YAML::Key << "human" << YAML::Value << YAML::BeginMap;
    emit(out, "id", h.id);
    emit_pose(out, "start", h.start);
    out << YAML::Key << "avatar" << YAML::Value << YAML::Flow << YAML::BeginMap;
    emit(out, "height", h.avatar.height);
    emit(out, "shoulder_width", h.avatar.shoulder_width);
    emit(out, "arm_length", h.avatar.arm_length);
    emit(out, "mass", h.avatar.mass);
    emit(out, "glove_albedo", h.avatar.glove_albedo);
    out << YAML::EndMap;
    out << YAML::Key << "script" << YAML::Value << YAML::BeginSeq;
    for (const HumanAction& a : h.script) emit_action(out, a);
    out << YAML::EndSeq;
    const CoworkerRandomization& c = h.randomize;
    out << YAML::Key << "randomize" << YAML::Value << YAML::Flow << YAML::BeginMap;
    emit(out, "enabled", c.enabled);
    emit(out, "at_jitter", c.at_jitter_s);
    emit(out, "duration_jitter", c.duration_jitter);
    emit(out, "skip_probability", c.skip_probability);
    emit(out, "shuffle_items", c.shuffle_items);
    emit(out, "place_jitter", c.place_jitter_m);
    emit(out, "place_choices", c.place_choices);
    emit(out, "push_jitter", c.push_jitter);
    emit(out, "rotate_jitter", c.rotate_jitter);
    out << YAML::EndMap;
    emit(out, "place_slide", h.place_slide);
    out << YAML::EndMap;
  }
  out << YAML::Key << "params" << YAML::Value << YAML::BeginMap;
  for (const auto& [key, value] : s.params) {
    out << YAML::Key << key << YAML::Value;
    if (const auto* d = std::get_if<double>(&value)) out << shortest(*d);
    if (const auto* b = std::get_if<bool>(&value)) out << *b;
    // Quoted, so that a string that looks like a number or a bool stays a string.
    if (const auto* t = std::get_if<std::string>(&value)) out << YAML::DoubleQuoted << *t;
    if (const auto* v = std::get_if<std::vector<double>>(&value)) {
      out << YAML::Flow << YAML::BeginSeq;
      for (double x : *v) out << shortest(x);
      out << YAML::EndSeq;
    }
  }
  out << YAML::EndMap;
  out << YAML::Key << "bindings" << YAML::Value << YAML::BeginMap;
  for (const auto& [role, id] : s.bindings) out << YAML::Key << role << YAML::Value << YAML::DoubleQuoted << id;
  out << YAML::EndMap;
  out << YAML::Key << "faults" << YAML::Value << YAML::BeginSeq;
  for (const FaultSpec& f : s.faults) {
    out << YAML::Flow << YAML::BeginMap;
    emit(out, "kind", to_string(f.kind));
    emit(out, "target", f.target);
    emit(out, "start", f.start_s);
    emit(out, "duration", f.duration_s);
    emit(out, "magnitude", f.magnitude);
    emit(out, "channel", f.channel);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

Diagnostic diagnostic_at(const Scenario& s, const std::string& where, std::string message) {
  const auto it = s.positions.find(where);
  const SourcePos p = it == s.positions.end() ? SourcePos{} : it->second;
  // One line: control characters (from names in the file) become '?'; UTF-8 (units such as m/s², ≤) stays.
  for (char& c : message)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  if (message.size() > 400) message = message.substr(0, 400) + "...";
  return {s.source, p.line, p.column, std::move(message)};
}

std::string Diagnostic::to_string() const {
  // A problem with the file as a whole (cannot open it) has no position.
  if (line <= 0) return origin + ": " + message;
  return origin + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + message;
}

ScenarioResult load_scenario_string(const std::string& text, const std::string& origin,
                                    const std::string& base_dir) noexcept {
  try {
    return load(text, origin, base_dir.empty() ? fs::current_path() : fs::path(base_dir));
  } catch (...) {  // only std::bad_alloc can get here
    return ScenarioResult(std::vector<Diagnostic>{{origin, 0, 0, "out of memory while reading the scenario"}});
  }
}

ScenarioResult load_scenario_file(const std::string& path) noexcept {
  try {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
      return ScenarioResult(std::vector<Diagnostic>{{path, 0, 0, "cannot open scenario file: no such file"}});
    std::ifstream in(path, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in && !in.eof()) return ScenarioResult(std::vector<Diagnostic>{{path, 0, 0, "cannot read scenario file"}});
    return load(text.str(), path, fs::absolute(fs::path(path), ec).parent_path());
  } catch (...) {
    return ScenarioResult(std::vector<Diagnostic>{{path, 0, 0, "cannot read scenario file"}});
  }
}

const char* to_string(CellType c) noexcept { return cell_names()[static_cast<size_t>(c)].data(); }
const char* to_string(ObjectKind k) noexcept { return object_kind_names()[static_cast<size_t>(k)].data(); }
const char* to_string(MarkerDictionary d) noexcept { return dictionary_names()[static_cast<size_t>(d)].data(); }
int dictionary_size(MarkerDictionary d) noexcept {
  switch (d) {
    case MarkerDictionary::kAruco4x4_50:
      return 50;
    case MarkerDictionary::kAruco5x5_100:
      return 100;
    case MarkerDictionary::kAruco6x6_250:
      return 250;
    case MarkerDictionary::kAprilTag36h11:
      return 587;  // libapriltag's tag36h11 has 587 codes
  }
  return 0;
}
const char* to_string(SensorKind k) noexcept { return sensor_kind_names()[static_cast<size_t>(k)].data(); }
const char* to_string(ActionType a) noexcept { return action_names()[static_cast<size_t>(a)].data(); }
const char* to_string(FaultKind f) noexcept { return fault_kind_names()[static_cast<size_t>(f)].data(); }

}  // namespace cellmate::io
