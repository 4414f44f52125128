// cellmate/app/occlusion_pick_factory.cpp — the factory (app::make_cell) for seed 003's occlusion_pick cell: its
// parameters from the scenario's params, the table, the tags and the camera mounting from its objects and sensors, the
// worker's gripper (pad centre, mass) from the simulated world. Scenario params (all optional except camera_views):
//   method: all_solutions | baseline          camera_views: [eye x y z, look-at x y z, ...] (6 numbers per view)
//   worker_robot / camera_robot: robot ids     camera_sensor: the grey camera on the camera arm's last link
//   target_tag: id   visible_tags: [ids]       d_th, cube_size, drop_point [x y z], speed_scale, approach_height,
//   operator_arm_radius, servo_kp, servo_kv (must match the simulator's position servo: 100, 10),
//   max_camera_views (block 2: views tried per episode, the first included), release_ramp (s, the gripper's
//   opening ramp at the drop point), drop_release_height (m), max_repicks (after a drop while carrying)
#include <algorithm>
#include <memory>
#include <optional>
#include <string>

#include "cellmate/app/cell_factory.hpp"
#include "cellmate/cells/occlusion_pick.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/sim/cell_world.hpp"
#include "cellmate/sim/simulation.hpp"

namespace cellmate::app {

std::unique_ptr<hal::Cell> make_occlusion_pick(const io::Scenario& s,
                                               const sim::Simulation& sim) {  // throws FactoryError
  const std::string where = s.source + ": cell occlusion_pick: ";
  cells::OcclusionPickParams p;
  const auto find = [&](const char* key) -> const io::ParamValue* {
    auto it = s.params.find(key);
    return it == s.params.end() ? nullptr : &it->second;
  };
  const auto num = [&](const char* key, double& dst) {
    if (const io::ParamValue* v = find(key)) {
      const double* d = std::get_if<double>(v);
      if (!d) throw FactoryError{where + "param '" + key + "' must be a number"};
      dst = *d;
    }
  };
  const auto list = [&](const char* key) -> std::vector<double> {
    const io::ParamValue* v = find(key);
    if (!v) return {};
    if (const double* d = std::get_if<double>(v)) return {*d};
    const auto* l = std::get_if<std::vector<double>>(v);
    if (!l) throw FactoryError{where + "param '" + key + "' must be a list of numbers"};
    return *l;
  };
  const auto text = [&](const char* key, const std::string& dflt) {
    const io::ParamValue* v = find(key);
    if (!v) return dflt;
    const std::string* t = std::get_if<std::string>(v);
    if (!t) throw FactoryError{where + "param '" + key + "' must be a string"};
    return *t;
  };
  const std::string method = text("method", "all_solutions");
  if (method == "all_solutions")
    p.method = cells::OcclusionMethod::kAllSolutions;
  else if (method == "baseline")
    p.method = cells::OcclusionMethod::kBaseline;
  else
    throw FactoryError{where + "method must be all_solutions or baseline, not '" + method + "'"};
  if (s.robots.size() < 2) throw FactoryError{where + "needs two robots (worker and camera arm)"};
  const auto robot_index = [&](const std::string& id) {
    for (std::size_t i = 0; i < s.robots.size(); ++i)
      if (s.robots[i].id == id) return int(i);
    throw FactoryError{where + "no robot '" + id + "'"};
  };
  p.worker = robot_index(text("worker_robot", s.robots[0].id));
  p.camera_arm = robot_index(text("camera_robot", s.robots[1].id));
  if (p.worker == p.camera_arm) throw FactoryError{where + "worker_robot and camera_robot must differ"};
  for (int r : {p.worker, p.camera_arm})
    if (s.robots[std::size_t(r)].control_mode != io::ControlMode::kPosition)
      throw FactoryError{where + "robot '" + s.robots[std::size_t(r)].id + "' must use control_mode: position"};
  p.camera_sensor = text("camera_sensor", "camera");
  const io::SensorSpec* cam = nullptr;
  for (const io::SensorSpec& x : s.sensors)
    if (x.id == p.camera_sensor) cam = &x;
  if (!cam || cam->kind != io::SensorKind::kIntensityCamera)
    throw FactoryError{where + "no intensity_camera sensor '" + p.camera_sensor + "'"};
  const robot::RobotModel& cam_model = sim.robot_models()[std::size_t(p.camera_arm)];
  if (cam->robot != s.robots[std::size_t(p.camera_arm)].id ||
      (!cam->link.empty() && cam->link != cam_model.link(cam_model.dof()).name))
    throw FactoryError{where + "camera '" + p.camera_sensor + "' must ride on the camera arm's last link"};
  p.link_T_camera = pose_from_xyz_rpy(cam->pose.xyz, cam->pose.rpy);
  const std::vector<double> views = list("camera_views");
  if (views.empty() || views.size() % 6 != 0)
    throw FactoryError{where + "camera_views needs 6 numbers per view (eye xyz, look-at xyz)"};
  for (std::size_t i = 0; i < views.size(); i += 6)
    p.camera_views.emplace_back(Vec3(views[i], views[i + 1], views[i + 2]),
                                Vec3(views[i + 3], views[i + 4], views[i + 5]));
  double target = p.target_tag;
  num("target_tag", target);
  p.target_tag = int(target);
  if (find("visible_tags")) {
    p.visible_tags.clear();
    for (double v : list("visible_tags")) p.visible_tags.push_back(int(v));
  }
  num("d_th", p.d_th_m);
  num("cube_size", p.cube_size_m);
  num("speed_scale", p.speed_scale);
  num("approach_height", p.approach_height_m);
  num("operator_arm_radius", p.operator_arm_radius_m);
  num("servo_kp", p.servo_kp);
  num("servo_kv", p.servo_kv);
  num("release_ramp", p.release_ramp_s);
  num("drop_release_height", p.drop_release_height_m);
  double repicks = p.max_repicks;
  num("max_repicks", repicks);
  p.max_repicks = int(repicks);
  num("monitor_stop_distance", p.monitor_stop_distance_m);
  num("stop_decel", p.stop_decel_rad_s2);
  num("replan_wait", p.replan_wait_s);
  double replans = p.max_operator_replans;
  num("max_operator_replans", replans);
  p.max_operator_replans = int(replans);
  double max_views = p.max_camera_views;
  num("max_camera_views", max_views);
  p.max_camera_views = int(max_views);
  if (const std::vector<double> d = list("drop_point"); !d.empty()) {
    if (d.size() != 3) throw FactoryError{where + "drop_point needs 3 numbers"};
    p.drop_point = Vec3(d[0], d[1], d[2]);
  }
  // The table (first table object) as the planner's box, and the tags' size from the marker objects.
  const sim::CellWorld& world = sim.world();
  bool have_table = false, have_target = false;
  for (const io::ObjectSpec& o : s.objects) {
    if (o.kind == io::ObjectKind::kTable && !have_table) {
      const std::optional<Iso3> table_pose = world.object_pose(o.id);
      if (!table_pose) continue;
      p.table_pose = *table_pose;
      p.table_size = o.size;
      p.table_top_z_m = p.table_pose.translation().z() + 0.5 * o.size.z();
      have_table = true;
    }
    if (o.kind == io::ObjectKind::kMarker && o.marker_id == p.target_tag) {
      if (o.dictionary != io::MarkerDictionary::kAprilTag36h11)
        throw FactoryError{where + "the target marker must be an apriltag_36h11"};
      p.tag_size_m = o.size.x();
      p.plate_thickness_m = o.size.z();
      have_target = true;
    }
  }
  if (!have_table) throw FactoryError{where + "needs a table object"};
  if (!have_target) throw FactoryError{where + "no marker object with marker_id " + std::to_string(p.target_tag)};
  const sim::CellRobot& arm = world.robots()[std::size_t(p.worker)];
  if (!arm.has_gripper) throw FactoryError{where + "the worker robot needs gripper: true"};
  p.flange_T_tcp = arm.flange_T_tcp;
  const sim::Payload pl = world.gripper_payload(p.worker);
  p.payload.mass = pl.mass;
  p.payload.com = pl.com;
  p.payload.inertia = pl.inertia;
  p.seed = sim.seed();
  auto cell = cells::OcclusionPickCell::create(sim.robot_models()[std::size_t(p.worker)], cam_model, p);
  if (!cell) throw FactoryError{where + cell.error().message};
  return std::move(*cell);
}

}  // namespace cellmate::app
