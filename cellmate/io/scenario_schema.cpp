#include "cellmate/io/scenario_schema.hpp"

#include <charconv>
#include <cstdlib>

#include "cellmate/io/scenario.hpp"

namespace cellmate::io {

const std::vector<std::string_view>& cell_names() {
  static const std::vector<std::string_view> v = {"box_filling", "occlusion_pick", "rzeppa_assembly", "labor_fuselage",
                                                  "demo",        "team_carry",     "ssm_cycle"};
  return v;
}
const std::vector<std::string_view>& object_kind_names() {
  static const std::vector<std::string_view> v = {"table",   "box",   "conveyor", "item",
                                                  "fixture", "panel", "marker",   "rzeppa_rig"};
  return v;
}
const std::vector<std::string_view>& dictionary_names() {
  static const std::vector<std::string_view> v = {"aruco_4x4_50", "aruco_5x5_100", "aruco_6x6_250", "apriltag_36h11"};
  return v;
}
const std::vector<std::string_view>& sensor_kind_names() {
  static const std::vector<std::string_view> v = {"joint_state",  "wrench",           "ft_sensor",
                                                  "depth_camera", "intensity_camera", "thermal_camera"};
  return v;
}
const std::vector<std::string_view>& action_names() {
  static const std::vector<std::string_view> v = {
      "walk_to",   "reach",      "pick_place", "remove_item", "push_box",   "rotate_box", "insert_ball",
      "hand_near", "enter_zone", "leave_zone", "stand",       "wait_clear", "wait_still", "guide"};
  return v;
}
const std::vector<std::string_view>& fault_kind_names() {
  static const std::vector<std::string_view> v = {
      "sensor_dropout", "sensor_nan", "sensor_stale",      "camera_blackout",      "frame_drop", "noise_burst",
      "wrench_spike",   "latency",    "joint_torque_bias", "human_speed_override", "grasp_slip"};
  return v;
}
const std::vector<std::string_view>& noise_type_names() {
  static const std::vector<std::string_view> v = {"none", "gaussian", "uniform"};
  return v;
}
const std::vector<std::string_view>& control_mode_names() {
  static const std::vector<std::string_view> v = {"torque", "position"};
  return v;
}
const std::vector<std::string_view>& item_shape_names() {
  static const std::vector<std::string_view> v = {"box", "cylinder", "sphere"};
  return v;
}
const std::vector<std::string_view>& camera_renderer_names() {
  static const std::vector<std::string_view> v = {"raster", "ray_cast"};
  return v;
}
const std::vector<std::string_view>& place_mode_names() {
  static const std::vector<std::string_view> v = {"target", "free_spot"};
  return v;
}
const std::vector<std::string_view>& hand_names() {
  static const std::vector<std::string_view> v = {"left", "right"};
  return v;
}

namespace {

/// A default as the file would write it (shortest text that reads back), taken from the spec structs' own defaults.
std::string num(double v) {
  char buf[32];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, ptr) : std::string("?");
}
// Built by append: GCC 12's -Wrestrict misfires on `"literal" + std::string` chains.
std::string vec(const Vec3& v) {
  std::string s = "[";
  s.append(num(v.x())).append(", ").append(num(v.y())).append(", ").append(num(v.z())).append("]");
  return s;
}
std::string code(std::string_view t) {
  std::string s = "`";
  s.append(t).append("`");
  return s;
}
std::string code_list(const std::vector<std::string_view>& names) {
  std::string s;
  for (std::string_view n : names) s.append(s.empty() ? "" : ", ").append(code(n));
  return s;
}
std::string boolean(bool b) { return b ? "true" : "false"; }

/// Builds a section's key list; `required` and `allowed` are derived from the keys.
SectionSpec section(Section id, std::string name, std::string what, std::string path, std::string doc,
                    std::vector<KeySpec> keys) {
  SectionSpec s{id, std::move(name), std::move(what), std::move(path), std::move(doc), std::move(keys), {}, {}};
  for (const KeySpec& k : s.keys) {
    s.allowed.push_back(k.name);
    if (k.required) s.required.push_back(k.name);
  }
  return s;
}

KeySpec key(std::string name, std::string type, std::string unit, std::string def, std::string doc) {
  return KeySpec{std::move(name), std::move(type), std::move(unit), std::move(def), {}, false, "", std::move(doc)};
}
KeySpec required(KeySpec k) {
  k.required = true;
  return k;
}
KeySpec only(std::string applies, KeySpec k) {
  k.applies = std::move(applies);
  return k;
}
KeySpec choice(std::string name, const std::vector<std::string_view>& names, std::string def, std::string doc) {
  return KeySpec{std::move(name), "choice", "", std::move(def), names, false, "", std::move(doc)};
}

std::vector<SectionSpec> build() {
  const Scenario sc{};
  const RobotSpec rb{};
  const ObjectSpec ob{};
  const SensorSpec se{};
  const ZoneSpec zo{};
  const HumanSpec hu{};
  const HumanAction ac{};
  const FaultSpec fa{};
  std::vector<SectionSpec> out;
  out.push_back(section(
      Section::kScenario, "scenario", "the scenario", "(top level)",
      "One YAML file describes a whole cell run. Units are SI (m, s, kg, Hz, N, N·m) and radians.",
      {required(key("name", "string", "", "", "the run's name (runs/<name>/)")),
       [] {
         KeySpec k = choice("cell", cell_names(), "", "the cell that runs (`cellmate params` lists the implemented)");
         k.required = true;
         return k;
       }(),
       required(key("duration", "number > 0", "s", "", "simulated time of the run")),
       key("seed", "integer in [0, 2^64)", "", std::to_string(sc.seed),
           "drives every random choice (noise, human randomization); `--seed` overrides it"),
       key("timestep", "number in (0, 0.1]", "s", num(sc.timestep_s), "physics step (1 kHz default)"),
       key("robots", "list of robot", "", "[]", "the robots, see [robot](#robot)"),
       key("objects", "list of object", "", "[]", "tables, boxes, conveyors, items, …, see [object](#object)"),
       key("sensors", "list of sensor", "", "[]", "joint state, wrench and camera streams, see [sensor](#sensor)"),
       key("zones", "list of zone", "", "[]", "floor regions the human enters and leaves, see [zone](#zone)"),
       key("human", "human", "", "none", "the co-worker and their script, see [human](#human)"),
       key("params", "map name: number, bool, string or list of numbers", "", "{}",
           "the cell's parameters, checked against its declaration (docs/params/CELL.md)"),
       key("bindings", "map role: id", "", "{}",
           "the cell's roles bound to robot, sensor or object ids (docs/params/CELL.md lists the roles)"),
       key("faults", "list of fault", "", "[]", "injected sensor and robot faults, see [fault](#fault)")}));
  out.push_back(section(Section::kPose, "pose", "pose", "robots[].base, objects[].pose, sensors[].pose, human.start",
                        "A pose in the parent frame; rpy as in cellmate/core/se3.hpp (R = Rz(yaw) Ry(pitch) Rx(roll)).",
                        {key("xyz", "[x, y, z]", "m", vec(PoseSpec{}.xyz), "position"),
                         key("rpy", "[roll, pitch, yaw]", "rad", vec(PoseSpec{}.rpy), "orientation")}));
  out.push_back(section(
      Section::kRobot, "robot", "a robot", "robots[]", "A robot arm. One of `model` or `urdf` is required.",
      {required(key("id", "string", "", "", "unique among robots; sensors and faults refer to it")),
       key("model", "string", "", "", "built-in robot name (`cellmate robots`); used before `urdf`"),
       key("urdf", "file path", "", "", "URDF file, relative to the scenario's directory; used when `model` is absent"),
       key("base", "pose", "", "identity", "world_T_base"),
       key("initial_q", "list of numbers", "rad or m", "all zeros", "joint positions, one per joint"),
       key("control_rate", "number > 0, <= 1 / timestep", "Hz", num(rb.control_rate_Hz), "controller rate"),
       choice("control_mode", control_mode_names(), "torque", "what the controller commands"),
       key("gripper", "bool", "", boolean(rb.gripper), "two-finger parallel gripper on the flange"),
       only("gripper: true", key("finger_length", "number in [0.03, 0.15]", "m", num(rb.finger_length),
                                 "the gripper's pads from the palm's face to their tips (Franka Hand: 0.054)")),
       only("control_mode: position", key("servo", "servo", "", "kp 100, kv 10, no gravity compensation",
                                          "the position servo of every joint, see [servo](#servo)")),
       key("albedo", "number in [0, 1]", "", num(rb.albedo), "the links' grey for intensity cameras")}));
  const ServoSpec sv{};
  out.push_back(section(
      Section::kServo, "servo", "servo", "robots[].servo",
      "A position-mode robot's joint servo: τ = kp (q_d − q) − kv q̇, plus with gravity_compensation the true "
      "gravity + Coriolis torques each physics step (the KUKA LWR's own drive); joint_state's tau_J is then the "
      "drive's whole torque. Refused on a torque-mode robot. Gain lists have 1 value or one per joint.",
      {key("kp", "number > 0 or list of numbers > 0", "N·m/rad", num(sv.kp[0]), "stiffness"),
       key("kv", "number >= 0 or list of numbers >= 0", "N·m·s/rad", num(sv.kv[0]), "damping"),
       key("armature", "number >= 0 or list of numbers >= 0", "kg·m²", "0",
           "reflected motor inertia per joint (MuJoCo armature): what keeps a stiff servo stable at 1 ms"),
       key("gravity_compensation", "bool", "", boolean(sv.gravity_compensation),
           "add the true gravity + Coriolis torques (qfrc_bias) to the servo's")}));
  out.push_back(section(
      Section::kObject, "object", "an object", "objects[]",
      "A body of the cell: furniture, a box, a conveyor, an item, a fixture, a curved panel or a fiducial marker.",
      {required(key("id", "string", "", "", "unique among objects")),
       [] {
         KeySpec k = choice("kind", object_kind_names(), "", "what the object is");
         k.required = true;
         return k;
       }(),
       key("pose", "pose", "", "identity", "of the bounding box's centre, in the world or in `parent`'s frame"),
       key("parent", "object id", "", "", "the object the pose is relative to"),
       only("required except for a cylinder item",
            key("size", "[x, y, z], each > 0", "m", "", "full extents (marker: [side, side, thickness])")),
       only("box", key("wall_thickness", "number > 0", "m", num(ob.wall_thickness), "open-top box walls and floor")),
       only("conveyor", key("belt_speed", "number", "m/s", num(ob.belt_speed), "along the conveyor's +x")),
       only("conveyor",
            key("hold_zone", "number >= 0", "m", num(ob.hold_zone),
                "the belt stops while an item's centre is this close to its downstream end; 0: never stops")),
       only("item", choice("shape", item_shape_names(), "box", "an item's shape (sphere: `radius`)")),
       only("item, rzeppa_rig (required, one robot)",
            key("held_by", "list of robot ids", "", "[]",
                "robots whose tools hold the item from the start: one connect constraint per robot, at the "
                "start pose (a load carried by a team); rzeppa_rig: the robot carrying the housing")),
       only("cylinder or sphere item, panel (required)",
            key("radius", "number > 0", "m", "", "cylinder or sphere item radius, or panel curvature radius")),
       only("cylinder item (required)", key("height", "number > 0", "m", "", "cylinder item height")),
       only("panel",
            key("jig_speed", "number", "rad/s", num(ob.jig_speed), "rotation of a panel's jig about its z axis")),
       only("fixture", key("mesh", "file path", "", "", "mesh file, relative to the scenario's directory")),
       key("mass", "number > 0", "kg", num(ob.mass),
           "the body's mass (rzeppa_rig: what the robot carries: gripper + housing + cage + inner race + ball I)"),
       key("albedo", "number in [0, 1]", "", "the kind's grey (rzeppa_rig: 0.1)",
           "grey of every geom of the object for intensity cameras"),
       only("rzeppa_rig", key("rzeppa", "rzeppa", "", "the defaults in [rzeppa](#rzeppa)",
                              "the rig's geometry, engagement, stops, balls and jam, see [rzeppa](#rzeppa)")),
       key("fixed", "bool", "", "false for box and item, else true", "static (welded) or free body"),
       key("friction", "number >= 0", "", num(ob.friction), "sliding friction coefficient"),
       key("temperature_C", "number in [-273.15, 1000]", "°C", num(ob.temperature_C),
           "surface temperature seen by thermal cameras"),
       only("marker (required)", choice("dictionary", dictionary_names(), "", "the fiducial's dictionary")),
       only("marker (required)",
            key("marker_id", "integer in [0, dictionary size)", "", "", "index in the dictionary"))}));
  const RzeppaSpec rz{};
  out.push_back(section(
      Section::kRzeppa, "rzeppa", "rzeppa", "objects[].rzeppa",
      "The simulated Rzeppa rig (object kind `rzeppa_rig`, docs/rzeppa_rig.md): the robot in `held_by` carries the "
      "housing at its flange; the insertion tool is fixed at the object's pose F_S (origin S the joint centre, x "
      "the cage's inclination axis, z the tool axis from the robot's side into the joint, y = z × x). Vectors are "
      "in the rig frame F_S.",
      {key("radius", "number > 0", "m", num(rz.radius), "flange origin → joint centre along the flange z (L393)"),
       key("housing_radius", "number > 0", "m", num(rz.housing_radius), "the housing's visual cylinder"),
       key("tool_radius", "number > 0", "m", num(rz.tool_radius), "the tool shaft's radius (visual)"),
       key("tool_length", "number > 0", "m", num(rz.tool_length), "the tool shaft from S along +z (visual)"),
       key("stiffness", "number > 0", "N/m", num(rz.stiffness), "engagement spring on the housing centre H − S"),
       key("damping", "number >= 0", "N·s/m", num(rz.damping), "on the velocity of H while sprung"),
       key("clearance", "number >= 0", "m", num(rz.clearance), "dead zone of the spring (backlash, L230)"),
       key("insert_depth", "number > 0", "m", num(rz.insert_depth),
           "free while (H − S)·z < −insert_depth and not latched; inserting beyond"),
       key("open_stop", "number in [-1.5, 0)", "rad", num(rz.open_stop), "the cage's end stop on ψ, open side"),
       key("close_stop", "number in (0, 1.5]", "rad", num(rz.close_stop), "the cage's end stop on ψ, closed side"),
       key("stop_stiffness", "number >= 0", "N·m/rad", num(rz.stop_stiffness), "moment about x beyond a stop"),
       key("balls", "list of item ids", "", "[]", "free sphere items the operator inserts (balls II…VI, L214)"),
       key("opening", "[x, y, z]", "m", vec(rz.opening),
           "the open cage's ball opening, rig frame (at the housing's mouth, on the tool side)"),
       key("capture_distance", "number > 0", "m", num(rz.capture_distance),
           "a released ball this close to the opening while the cage is open is captured"),
       key("jam_ball", "integer in [0, len(balls)]", "", std::to_string(rz.jam_ball),
           "the k-th captured ball jams the cage (L469); 0: none"),
       key("jam_stiffness", "number >= 0", "N·m/rad", num(rz.jam_stiffness), "the jammed cage's lock on ψ"),
       key("unblock_time", "number > 0", "s", num(rz.unblock_time),
           "a hand within unblock_distance of S this long in total frees the jam (the hammer's taps)"),
       key("unblock_distance", "number > 0", "m", num(rz.unblock_distance), "see unblock_time"),
       key("hand_stiffness", "number >= 0", "N/m", num(rz.hand_stiffness), "guide: the hand's spring to G"),
       key("hand_damping", "number >= 0", "N·s/m", num(rz.hand_damping), "guide: the hand's damping"),
       key("hand_force_limit", "number > 0", "N", num(rz.hand_force_limit), "guide: the hand's force clamp"),
       key("grip", "[x, y, z]", "m", vec(rz.grip), "guide: the grasp point G − H in the flange frame")}));
  out.push_back(section(Section::kZone, "zone", "a zone", "zones[]",
                        "An axis-aligned box region of the floor plan that the human enters and leaves.",
                        {required(key("id", "string", "", "", "unique among zones")),
                         required(key("center", "[x, y, z]", "m", "", "the region's centre")),
                         required(key("size", "[x, y, z], each > 0", "m", "", "full extents"))}));
  out.push_back(section(
      Section::kSensor, "sensor", "a sensor", "sensors[]",
      "A stream the cell reads: joint state, a wrench or F/T sensor, or a depth, intensity or thermal camera.",
      {required(key("id", "string", "", "", "unique among sensors")),
       [] {
         KeySpec k = choice("kind", sensor_kind_names(), "", "what the sensor measures");
         k.required = true;
         return k;
       }(),
       key("rate", "number > 0, <= 1 / timestep", "Hz", num(se.rate_Hz) + " (cameras: 30)", "sample rate"),
       only("required for joint_state, wrench, ft_sensor",
            key("robot", "robot id", "", "", "the robot measured, or the one a camera is attached to")),
       key("link", "link name", "", "flange or world", "link of `robot` the sensor is attached to"),
       key("pose", "pose", "", "identity", "in the world, or in `link`'s frame when attached"),
       key("noise", "noise", "", "none", "additive noise on every channel, see [noise](#noise)"),
       only("wrench, ft_sensor", key("bias", "list of 6 numbers", "N, N·m", "zeros", "[f; m] added to every reading")),
       only("cameras (required)", key("width", "integer in (0, 16384)", "px", "", "image width")),
       only("cameras (required)", key("height", "integer in (0, 16384)", "px", "", "image height")),
       only("cameras (this or fov_y)", key("intrinsics", "intrinsics", "", "", "pinhole intrinsics")),
       only("cameras (this or intrinsics)",
            key("fov_y", "number in (0, π)", "rad", "", "vertical field of view (square pixels, centred)")),
       only("cameras", key("near", "number > 0", "m", num(se.camera.near), "depth range start")),
       only("cameras", key("far", "number > near", "m", num(se.camera.far), "depth range end")),
       only("cameras", key("invalid_pixel_fraction", "number in [0, 1)", "", num(se.camera.invalid_pixel_fraction),
                           "depth pixels reported invalid (0) at random")),
       only("cameras", key("latency", "number in [0, 1 / rate]", "s", num(se.camera.latency_s),
                           "capture to delivery: the cell gets the frame of t at t + latency; > 0 also lets the "
                           "simulator render it on a second thread, overlapped with physics")),
       only("cameras", key("calibration_error", "list of 2 numbers >= 0 (≤ 0.1 m, ≤ 0.2 rad)", "m, rad", "[0, 0]",
                           "extrinsic calibration error, standard deviations per axis: the pose the cell is told is "
                           "off by a draw fixed per episode and seed (shared by cameras on one mount)")),
       only("cameras", choice("renderer", camera_renderer_names(), "raster",
                              "how images are made: z-buffer rasterizer, or the reference ray caster (same images "
                              "up to silhouette pixels, ~6x slower)")),
       only("cameras", key("synced_with", "sensor id (a camera)", "", "",
                           "the camera whose frames this one is captured with (an RGB-D sensor's image beside its "
                           "depth): every n-th, n = round(its rate / rate); rendered from one pass with it when they "
                           "share link, pose, intrinsics and renderer, it is a depth camera and both have a latency, "
                           "this one's no shorter")),
       only("cameras",
            key("log_rate", "number > 0, <= rate", "Hz", num(kDefaultImageLogRate_Hz) + " (or rate, when lower)",
                "how often the episode log keeps a frame; the cell gets every frame"))}));
  out.push_back(section(
      Section::kNoise, "noise", "noise", "sensors[].noise",
      "Additive noise on every channel: gaussian (stddev) or uniform (±half_width), plus a constant bias; in the "
      "sensor's unit (rad, N, m, grey level, K).",
      {[] {
         KeySpec k = choice("type", noise_type_names(), "", "the distribution");
         k.required = true;
         return k;
       }(),
       only("gaussian (required)",
            key("stddev", "number >= 0", "sensor's", num(se.noise.stddev), "standard deviation")),
       only("uniform (required)",
            key("half_width", "number >= 0", "sensor's", num(se.noise.half_width), "uniform noise in ±half_width")),
       key("bias", "number", "sensor's", num(se.noise.bias), "constant offset")}));
  out.push_back(section(Section::kIntrinsics, "intrinsics", "intrinsics", "sensors[].intrinsics",
                        "Pinhole intrinsics in pixels.",
                        {required(key("fx", "number > 0", "px", "", "focal length along x")),
                         required(key("fy", "number > 0", "px", "", "focal length along y")),
                         required(key("cx", "number", "px", "", "principal point x")),
                         required(key("cy", "number", "px", "", "principal point y"))}));
  out.push_back(section(Section::kHuman, "human", "human", "human",
                        "The co-worker: an avatar that follows a script of actions.",
                        {key("id", "string", "", hu.id, "the human's id (faults refer to it)"),
                         key("start", "pose", "", "identity", "initial pose on the floor"),
                         key("avatar", "avatar", "", "", "body dimensions, see [avatar](#avatar)"),
                         key("script", "list of action", "", "[]", "what the human does, see [action](#action)"),
                         key("randomize", "bool or human randomize", "", "on, the ranges below",
                             "seeded variation of the whole script, see [human randomize](#human-randomize); "
                             "`false` runs the script as written"),
                         key("place_slide", "bool", "", boolean(HumanSpec{}.place_slide),
                             "free_spot places: the item slid against its nearest neighbour or wall, then along the "
                             "other axis (seed 000 §2: put down in free space, slid to contact)")}));
  const CoworkerRandomization cr{};
  out.push_back(section(
      Section::kHumanRandomize, "human randomize", "human randomize", "human.randomize",
      "The co-worker's seeded variation over the whole script, drawn from `seed` in the co-worker's own stream "
      "(sensor noise draws do not change it): same scenario and seed, same co-worker. On when absent, with the "
      "defaults below; `randomize: false` or `enabled: false` runs the script as written (an action's own "
      "[randomize](#randomize) still applies). Every draw is uniform in the stated range.",
      {key("enabled", "bool", "", boolean(cr.enabled), "false: no variation"),
       key("at_jitter", "number in [0, 60]", "s", num(cr.at_jitter_s),
           "every explicit `at` moved by up to ±at_jitter (never below 0)"),
       key("duration_jitter", "number in [0, 0.9]", "", num(cr.duration_jitter),
           "every `duration` scaled by a factor in [1 − j, 1 + j]"),
       key("skip_probability", "number in [0, 1]", "", num(cr.skip_probability),
           "each pick_place is left out with this probability (its item stays where it is)"),
       key("shuffle_items", "bool", "", boolean(cr.shuffle_items),
           "the pick_place actions' items dealt to them in a random order (which spare they take)"),
       key("place_jitter", "number in [0, 0.1]", "m", num(cr.place_jitter_m),
           "pick_place place point moved by up to ±jitter in x and y (in free_spot mode kept clear of neighbours)"),
       key("place_choices", "integer in [1, 64]", "", std::to_string(cr.place_choices),
           "free_spot: the place is one of this many free places nearest the preferred one"),
       key("push_jitter", "number in [0, 0.9]", "", num(cr.push_jitter),
           "push_box displacement scaled by a factor in [1 − j, 1 + j]"),
       key("rotate_jitter", "number in [0, 0.9]", "", num(cr.rotate_jitter),
           "rotate_box angle scaled by a factor in [1 − j, 1 + j]")}));
  out.push_back(section(Section::kAvatar, "avatar", "avatar", "human.avatar", "The avatar's body.",
                        {key("height", "number in [0.5, 2.5]", "m", num(hu.avatar.height), "standing height"),
                         key("shoulder_width", "number > 0", "m", num(hu.avatar.shoulder_width), "shoulder width"),
                         key("arm_length", "number > 0", "m", num(hu.avatar.arm_length), "shoulder to wrist"),
                         key("mass", "number > 0", "kg", num(hu.avatar.mass), "body mass"),
                         key("glove_albedo", "number in [0, 1]", "", num(hu.avatar.glove_albedo),
                             "the hands' grey for intensity cameras (white gloves: seed 004 L363)")}));
  out.push_back(section(
      Section::kAction, "action", "an action", "human.script[]",
      "One step of the human's script; which keys each action type needs is in [action types](#action-types).",
      {[] {
         KeySpec k = choice("action", action_names(), "", "the action type");
         k.required = true;
         return k;
       }(),
       key("at", "number >= 0, < duration, not before an earlier `at`", "s", "after the previous action", "start time"),
       key("duration", "number > 0", "s", "as long as the motion takes", "how long the action lasts"),
       key("speed", "number in (0, 2]", "m/s", num(ac.speed), "hand or walking speed"),
       key("target", "[x, y, z]", "m", "",
           "world position (walk_to, reach, pick_place place point, insert_ball, "
           "wait_clear)"),
       key("displacement", "[x, y, z]", "m", vec(ac.displacement), "push_box: how far the box is pushed"),
       key("angle", "number", "rad", num(ac.angle), "rotate_box: rotation about z"),
       key("distance", "number >= 0", "m", num(ac.distance),
           "hand_near: distance kept from the object; wait_clear: the clearance every robot link must keep; "
           "wait_still: how far the object may move (its origin, and its turn at 0.1 m from it) over `duration`"),
       key("timeout", "number > 0", "s", "", "wait_clear, wait_still: give up waiting after this long"),
       only("guide", key("from", "number", "rad", num(ac.from), "one end of the sweep of the cage angle ψ")),
       only("guide", key("to", "number > from", "rad", num(ac.to), "the other end")),
       only("guide", key("passes", "integer in [1, 20]", "", std::to_string(ac.passes),
                         "traversals from → to or back; the sweep starts and ends at ψ = 0")),
       key("object", "object id", "", "",
           "the object acted on (a box for push/rotate, an item for pick/remove/insert)"),
       key("zone", "zone id", "", "", "enter_zone, leave_zone: the zone"),
       choice("hand", hand_names(), ac.hand, "the hand that acts"),
       key("randomize", "randomize", "", "none", "seeded jitter for campaigns, see [randomize](#randomize)"),
       only("pick_place", key("relative_to", "object id", "", "world",
                              "`target` is in this object's frame (e.g. a box that may have moved)")),
       only("pick_place", choice("place", place_mode_names(), "target",
                                 "`free_spot`: at the free place of the box `relative_to` nearest `target` "
                                 "(a lattice of the item's diameter; none free: not placed)"))}));
  out.push_back(section(
      Section::kRandomize, "randomize", "randomize", "human.script[].randomize",
      "Seeded randomization of one action for validation campaigns.",
      {key("start_jitter", "number >= 0", "s", num(ac.randomize.start_jitter_s), "start time uniform in ±jitter"),
       key("position_jitter", "number >= 0", "m", num(ac.randomize.position_jitter_m),
           "target uniform in a cube of ±jitter"),
       key("speed_range", "[min, max], 0 < min <= max <= 2", "m/s", "keep `speed`", "speed drawn uniformly")}));
  out.push_back(
      section(Section::kFault, "fault", "a fault", "faults[]",
              "An injected fault; what `target` and `magnitude` mean for each kind is in [fault kinds](#fault-kinds).",
              {[] {
                 KeySpec k = choice("kind", fault_kind_names(), "", "what goes wrong");
                 k.required = true;
                 return k;
               }(),
               required(key("target", "sensor, robot or human id", "", "", "what the fault acts on")),
               required(key("start", "number >= 0, < duration", "s", "", "when it starts")),
               required(key("duration", "number > 0", "s", "", "how long it lasts")),
               key("magnitude", "number", "kind's", num(fa.magnitude), "fault-specific size"),
               key("channel", "integer >= -1", "", std::to_string(fa.channel), "joint or channel index; -1 for all")}));
  return out;
}

std::string cell(std::string_view s) {
  std::string out;
  for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

}  // namespace

const KeySpec* SectionSpec::key(std::string_view n) const {
  for (const KeySpec& k : keys)
    if (k.name == n) return &k;
  return nullptr;
}

const std::vector<SectionSpec>& scenario_schema() {
  static const std::vector<SectionSpec> s = build();
  return s;
}

const SectionSpec& schema_section(Section id) {
  for (const SectionSpec& s : scenario_schema())
    if (s.id == id) return s;
  std::abort();  // every Section has its entry (tests/io/test_scenario_schema.cpp)
}

const std::vector<ActionTypeSpec>& action_type_specs() {
  static const std::vector<ActionTypeSpec> v = {
      {"walk_to", {"target"}, "walk to `target` at `speed`"},
      {"reach", {"target"}, "reach `target` with `hand`"},
      {"pick_place",
       {"object", "target"},
       "pick the item `object` and place it at `target` (in `relative_to`'s frame)"},
      {"remove_item", {"object"}, "take the item `object` out of the cell"},
      {"push_box", {"object", "displacement"}, "push the box `object` by `displacement`"},
      {"rotate_box", {"object", "angle"}, "rotate the box `object` by `angle` about z"},
      {"insert_ball", {"object", "target"}, "insert the item `object` at `target`"},
      {"hand_near", {"object", "duration"}, "hold a hand `distance` from `object` for `duration`"},
      {"enter_zone", {"zone"}, "walk into `zone`"},
      {"leave_zone", {"zone"}, "walk out of `zone`"},
      {"stand", {"duration"}, "stand still for `duration`"},
      {"wait_clear",
       {"distance", "timeout"},
       "wait until every robot link keeps `distance` from `object` or `target` (exactly one), or `timeout` passes"},
      {"wait_still",
       {"object", "distance", "timeout"},
       "arms stowed, wait until `object`'s origin moved less than `distance` and it turned less than `distance` / 0.1 "
       "m "
       "rad over the last `duration` s (default 1), or `timeout` passes"},
      {"guide",
       {"object"},
       "hand-guide the rzeppa_rig `object`'s housing along its true arc: ψ 0 → from, `passes` × between from and "
       "to, → 0, at `speed` (flange speed along the arc); hold 0.5 s, release"}};
  return v;
}

const std::vector<FaultKindSpec>& fault_kind_specs() {
  static const std::vector<FaultKindSpec> v = {
      {"sensor_dropout", "sensor", "unused"},
      {"sensor_nan", "sensor", "unused"},
      {"sensor_stale", "sensor", "unused"},
      {"camera_blackout", "camera sensor", "unused"},
      {"frame_drop", "camera sensor", "unused"},
      {"noise_burst", "sensor", "noise stddev, sensor's unit"},
      {"wrench_spike", "wrench or ft_sensor", "spike, N"},
      {"latency", "sensor", "delay, s"},
      {"joint_torque_bias", "robot (channel: a joint)", "bias, N·m"},
      {"human_speed_override", "the human's id", "speed, m/s, in (0, 2]"},
      {"grasp_slip", "robot with a gripper", "friction scale of the pads, >= 0"}};
  return v;
}

std::string scenario_reference_markdown() {
  std::string s = "# Scenario reference\n\n";
  s += "<!-- generated by `cellmate params --scenario-reference` (scripts/gen_docs.sh); do not edit -->\n\n";
  s += "Every key of a scenario file, from the loader's own schema (cellmate/io/scenario_schema.cpp): the loader "
       "accepts exactly these keys and reports an unknown, duplicate or missing one as `file:line:column: message` "
       "(`cellmate check FILE`). Units are SI (m, s, kg, Hz, N, N·m) and radians; see scenarios/demo.yaml for a "
       "full example.\n\n";
  for (const SectionSpec& sec : scenario_schema()) {
    s.append("## ").append(sec.name).append("\n\nAt ").append(code(sec.path)).append(". ").append(sec.doc);
    s.append("\n\n");
    s += "| key | type | unit | default | allowed values | required | applies to | what it is |\n";
    s += "| --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const KeySpec& k : sec.keys) {
      s.append("| ").append(code(k.name)).append(" | ").append(cell(k.type)).append(" | ").append(cell(k.unit));
      s.append(" | ").append(k.default_text.empty() ? "" : code(cell(k.default_text)));
      s.append(" | ").append(code_list(k.choices)).append(" | ").append(k.required ? "yes" : "no");
      s.append(" | ").append(cell(k.applies.empty() ? "all" : k.applies)).append(" | ").append(cell(k.doc));
      s.append(" |\n");
    }
    s += "\n";
  }
  s += "## action types\n\nThe keys each `action` needs besides `action` itself.\n\n";
  s += "| action | needs | what it does |\n| --- | --- | --- |\n";
  for (const ActionTypeSpec& a : action_type_specs()) {
    s.append("| ").append(code(a.name)).append(" | ").append(code_list(a.needs)).append(" | ").append(cell(a.doc));
    s.append(" |\n");
  }
  s += "\n## fault kinds\n\n| kind | target | magnitude |\n| --- | --- | --- |\n";
  for (const FaultKindSpec& f : fault_kind_specs())
    s.append("| ").append(code(f.name)).append(" | ").append(cell(f.target)).append(" | ").append(cell(f.magnitude));
  s.append(" |\n");
  return s;
}

}  // namespace cellmate::io
