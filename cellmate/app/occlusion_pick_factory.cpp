// cellmate/app/occlusion_pick_factory.cpp — the factory (app::make_cell) for seed 003's occlusion_pick cell: its
// parameters and roles from the scenario (declared in cellmate/cells/cell_params.cpp: `cellmate params
// occlusion_pick`), the table, the tags and the camera mounting from its objects and sensors, the worker's gripper
// (pad centre, mass) from the simulated world.
#include <algorithm>
#include <memory>
#include <optional>
#include <string>

#include "cellmate/app/cell_catalog.hpp"
#include "cellmate/app/cell_factory.hpp"
#include "cellmate/cells/cell_params.hpp"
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
  const auto& table = cells::occlusion_pick_params();
  const std::map<std::string, std::string> bound = resolve_roles(s, table.roles());
  if (std::string why = table.apply(p, s.params, bound); !why.empty()) throw FactoryError{where + why};
  const auto robot_index = [&](const char* role) {
    for (std::size_t i = 0; i < s.robots.size(); ++i)
      if (bound.count(role) && s.robots[i].id == bound.at(role)) return int(i);
    throw FactoryError{where + "no robot for role '" + role + "'"};
  };
  p.worker = robot_index("worker");
  p.camera_arm = robot_index("camera_arm");
  if (p.worker == p.camera_arm) throw FactoryError{where + "worker and camera_arm must be two robots"};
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
  if (p.camera_views.empty())
    throw FactoryError{where + "camera_views needs 6 numbers per view (eye xyz, look-at xyz)"};
  // The table (first table object) as the planner's box, and the tags' size from the marker objects.
  const sim::CellWorld& world = sim.world();
  bool have_table = false, have_target = false;
  for (const io::ObjectSpec& o : s.objects) {
    if (o.kind == io::ObjectKind::kTable && bound.count("table") && o.id == bound.at("table") && !have_table) {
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
