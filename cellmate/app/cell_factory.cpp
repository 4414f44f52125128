// cellmate/app/cell_factory.cpp — see cell_factory.hpp.
#include "cellmate/app/cell_factory.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include <opencv2/aruco.hpp>

#include "cellmate/cells/box_filling.hpp"
#include "cellmate/cells/demo_cell.hpp"
#include "cellmate/sim/cell_world.hpp"

namespace cellmate::app {
namespace {

// seed 000's cell: parameters from the scenario's params, the box and the conveyor marker from its objects, the
// tool (TCP, gripper mass) from the simulated world — what an integrator would read from the cell's drawings.
Result<std::unique_ptr<hal::Cell>> make_box_filling(const io::Scenario& s, const sim::Simulation& sim) {
  cells::BoxFillingParams p;
  const auto num = [&](const char* key, double& dst) {
    if (auto it = s.params.find(key); it != s.params.end())
      if (const double* v = std::get_if<double>(&it->second)) dst = *v;
  };
  const auto flag = [&](const char* key, bool& dst) {
    if (auto it = s.params.find(key); it != s.params.end())
      if (const bool* v = std::get_if<bool>(&it->second)) dst = *v;
  };
  num("item_diameter", p.item_diameter_m);
  num("item_height", p.item_height_m);
  // The items' mass: the `item_mass` param, else the first item's of the scenario (the conveyor's shells).
  for (const io::ObjectSpec& o : s.objects)
    if (o.kind == io::ObjectKind::kItem) {
      p.item_mass_kg = o.mass;
      break;
    }
  num("item_mass", p.item_mass_kg);
  num("contact_force_z", p.contact_force_z_N);
  num("place_force", p.place_force_N);
  num("abort_force", p.abort_force_N);
  num("k_high", p.impedance.k_high_N_per_m);
  num("k_low", p.impedance.k_low_N_per_m);
  num("filter_f", p.impedance.filter_f);
  flag("adaptive_impedance", p.adaptive_impedance);
  flag("reorganize", p.reorganize);
  flag("goal_finger_yaw", p.goal_finger_yaw);
  flag("new_layers", p.new_layers);
  double grid_min_points = p.grid_min_points;
  num("grid_min_points", grid_min_points);
  p.grid_min_points = int(std::lround(grid_min_points));  // OccupancyGrid::create checks the range
  if (auto it = s.params.find("park_offset"); it != s.params.end())
    if (const auto* v = std::get_if<std::vector<double>>(&it->second); v && v->size() == 3)
      p.park_offset_m = Vec3((*v)[0], (*v)[1], (*v)[2]);
  if (!(p.abort_force_N > 0) || !std::isfinite(p.abort_force_N))
    return make_error(ErrorCode::kInvalidArgument, s.source + ": param abort_force: expected a force in N > 0, got " +
                                                       std::to_string(p.abort_force_N));
  if (auto it = s.params.find("place_error"); it != s.params.end()) {
    const auto* v = std::get_if<std::vector<double>>(&it->second);
    if (!v || v->size() != 2 || !std::isfinite((*v)[0]) || !std::isfinite((*v)[1]) || std::abs((*v)[0]) > 0.05 ||
        std::abs((*v)[1]) > 0.05)
      return make_error(ErrorCode::kInvalidArgument,
                        s.source + ": param place_error: expected [dx, dy] in metres, each within ±0.05");
    p.place_error_m = Vec2((*v)[0], (*v)[1]);
  }
  if (auto it = s.params.find("set_aside"); it != s.params.end()) {
    const auto* v = std::get_if<std::vector<double>>(&it->second);
    if (!v || v->size() != 3 || !std::isfinite((*v)[0]) || !std::isfinite((*v)[1]) || !std::isfinite((*v)[2]))
      return make_error(ErrorCode::kInvalidArgument,
                        s.source + ": param set_aside: expected [x, y, z] in metres (world), finite");
    p.set_aside = Vec3((*v)[0], (*v)[1], (*v)[2]);
  }
  if (auto it = s.params.find("max_retries"); it != s.params.end()) {
    const double* v = std::get_if<double>(&it->second);
    if (!v || !(*v >= 0 && *v <= 20) || *v != std::floor(*v))
      return make_error(ErrorCode::kInvalidArgument,
                        s.source + ": param max_retries: expected a whole number of retries in [0, 20]");
    p.max_retries = int(*v);
  }
  if (sim.robot_models().size() != 1)
    return make_error(ErrorCode::kInvalidArgument, s.source + ": cell box_filling needs exactly one robot");
  const io::ObjectSpec* box = nullptr;
  const io::ObjectSpec* marker = nullptr;
  for (const io::ObjectSpec& o : s.objects) {
    if (o.kind == io::ObjectKind::kBox && !box) box = &o;
    if (o.kind == io::ObjectKind::kMarker && !marker) marker = &o;
  }
  if (!box || (!marker && !p.reorganize))  // reorganizing picks from the box: no conveyor needed
    return make_error(ErrorCode::kInvalidArgument,
                      s.source + ": cell box_filling needs a box and a conveyor marker object");
  p.box_length_m = std::max(box->size.x(), box->size.y());
  p.box_width_m = std::min(box->size.x(), box->size.y());
  p.box_height_m = box->size.z();
  p.box_wall_m = box->wall_thickness;
  const sim::CellWorld& world = sim.world();
  if (const std::optional<Iso3> box_pose = world.object_pose(box->id)) {
    p.table_z_m = box_pose->translation().z() - 0.5 * box->size.z();
    p.box_layout_centre =
        Vec3(box_pose->translation().x(), box_pose->translation().y(), p.table_z_m + box->wall_thickness);
  }
  switch (marker ? marker->dictionary : io::MarkerDictionary::kAruco4x4_50) {
    case io::MarkerDictionary::kAruco4x4_50:
      p.conveyor.dictionary = cv::aruco::DICT_4X4_50;
      break;
    case io::MarkerDictionary::kAruco5x5_100:
      p.conveyor.dictionary = cv::aruco::DICT_5X5_100;
      break;
    case io::MarkerDictionary::kAruco6x6_250:
      p.conveyor.dictionary = cv::aruco::DICT_6X6_250;
      break;
    case io::MarkerDictionary::kAprilTag36h11:
      p.conveyor.dictionary = cv::aruco::DICT_APRILTAG_36h11;
      break;
  }
  if (marker) p.conveyor.marker_id = marker->marker_id, p.conveyor.marker_side_m = marker->size.x();
  // The fixed marker-to-grasp transform (seed 000 §3.1): an offset in the marker frame, tool z pointing down.
  Vec3 offset(-0.08, 0.0, -0.0285);
  if (auto it = s.params.find("grasp_offset"); it != s.params.end())
    if (const auto* v = std::get_if<std::vector<double>>(&it->second); v && v->size() == 3)
      offset = Vec3((*v)[0], (*v)[1], (*v)[2]);
  p.conveyor.marker_T_grasp = Iso3::Identity();
  p.conveyor.marker_T_grasp.translation() = offset;
  p.conveyor.marker_T_grasp.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  const sim::CellRobot& arm = world.robots().front();
  p.flange_T_tcp = arm.flange_T_tcp;
  const sim::Payload pl = world.gripper_payload(0);
  p.payload.mass = pl.mass;
  p.payload.com = pl.com;
  p.payload.inertia = pl.inertia;
  auto cell = cells::BoxFillingCell::create(sim.robot_models().front(), p);
  if (!cell) return make_error(ErrorCode::kInvalidArgument, s.source + ": cell box_filling: " + cell.error().message);
  return std::unique_ptr<hal::Cell>(std::move(*cell));
}

}  // namespace

Result<std::unique_ptr<hal::Cell>> make_cell(const io::Scenario& s, const sim::Simulation& sim) {
  if (s.cell == io::CellType::kDemo) {
    cells::DemoCellParams p;
    const auto num = [&](const char* key, double& dst) {
      if (auto it = s.params.find(key); it != s.params.end())
        if (const double* v = std::get_if<double>(&it->second)) dst = *v;
    };
    num("segment_time", p.segment_time_s);
    num("swing", p.swing_rad);
    num("slow_distance", p.slow_distance_m);
    num("stop_distance", p.stop_distance_m);
    num("contact_force", p.contact_force_N);
    return std::unique_ptr<hal::Cell>(std::make_unique<cells::DemoCell>(sim.robot_models(), sim.command_modes(), p));
  }
  if (s.cell == io::CellType::kBoxFilling) return make_box_filling(s, sim);
  if (s.cell == io::CellType::kOcclusionPick) {
    try {
      return make_occlusion_pick(s, sim);
    } catch (const FactoryError& e) {
      return make_error(ErrorCode::kInvalidArgument, e.message);
    }
  }
  return make_error(
      ErrorCode::kInvalidArgument,
      s.source + ": cell '" + io::to_string(s.cell) +
          "' has no implementation yet (implemented: demo, box_filling, occlusion_pick); see the issue tracker");
}

}  // namespace cellmate::app
