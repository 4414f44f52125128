// cellmate/app/cell_factory.cpp — see cell_factory.hpp.
#include "cellmate/app/cell_factory.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "cellmate/app/cell_catalog.hpp"
#include "cellmate/cells/box_filling.hpp"
#include "cellmate/cells/cell_params.hpp"
#include "cellmate/cells/demo_cell.hpp"
#include "cellmate/cells/team_carry.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/perception/conveyor.hpp"
#include "cellmate/sim/cell_world.hpp"
#include "cellmate/sim/human.hpp"
#include "cellmate/sim/rzeppa_rig.hpp"

namespace cellmate::app {

std::optional<Vec3> pick_point_on_conveyor(const io::Scenario& s, const io::ObjectSpec& marker, double diameter,
                                           double height) {
  const auto find = [&](const std::string& id) -> const io::ObjectSpec* {
    for (const io::ObjectSpec& o : s.objects)
      if (o.id == id) return &o;
    return nullptr;
  };
  const io::ObjectSpec* conveyor = find(marker.parent);
  if (!conveyor || conveyor->kind != io::ObjectKind::kConveyor || conveyor->belt_speed == 0.0) return std::nullopt;
  const double dir = conveyor->belt_speed > 0 ? 1.0 : -1.0;  // downstream along the conveyor's x
  const double end = dir * 0.5 * conveyor->size.x();
  std::optional<double> stop;  // the centre's x, conveyor frame
  if (conveyor->hold_zone > 0) stop = end - dir * conveyor->hold_zone;
  for (const io::ObjectSpec& f : s.objects) {  // the fixture under the marker: its upstream face
    if (f.kind != io::ObjectKind::kFixture || f.parent != conveyor->id) continue;
    const Vec3 m = marker.pose.xyz - f.pose.xyz;
    if (f.pose.rpy.norm() > 1e-9 || std::abs(m.x()) > 0.5 * f.size.x() || std::abs(m.y()) > 0.5 * f.size.y()) continue;
    const double face = f.pose.xyz.x() - dir * (0.5 * f.size.x() + 0.5 * diameter);
    stop = stop ? (dir > 0 ? std::min(*stop, face) : std::max(*stop, face)) : face;
  }
  if (!stop) return std::nullopt;
  const Vec3 item(*stop, 0.0, 0.5 * conveyor->size.z() + 0.5 * height);  // conveyor frame
  return Vec3(rpy_to_rotation(marker.pose.rpy).transpose() * (item - marker.pose.xyz));
}

namespace {

// The evaluation's truth about people from the simulator (the true avatar–robot distance, the avatar's skeleton, the
// first free items as props): for metrics and the simulated detector's true box, never for control.
cells::PeopleTruthSource people_truth_source(const io::Scenario& s, const sim::Simulation& sim) {
  const sim::Simulation* simp = &sim;
  std::vector<std::string> props;  // the free items (mannequin, warm case): not people
  for (const io::ObjectSpec& o : s.objects)
    if (o.kind == io::ObjectKind::kItem && props.size() < 4) props.push_back(o.id);
  return [simp, props](cells::PeopleTruth& t) {
    const sim::HumanBehaviour* h = simp->human();
    t.valid = h != nullptr;
    if (!h) return false;
    t.distance_m = simp->human_robot_distance();
    const sim::Skeleton& sk = h->skeleton();
    t.pelvis = sk[sim::HumanJoint::kPelvis];
    t.body_count = std::min<int>(int(t.body.size()), sim::kHumanJointCount);
    for (int j = 0; j < t.body_count; ++j) t.body[std::size_t(j)] = sk.p[std::size_t(j)];
    t.prop_count = 0;
    for (const std::string& id : props)
      if (const std::optional<Iso3> pose = simp->world().object_pose(id))
        t.props[std::size_t(t.prop_count++)] = pose->translation();
    return true;
  };
}

// seed 000's cell: parameters from the scenario's params, the box and the conveyor marker from its objects, the
// tool (TCP, gripper mass) from the simulated world — what an integrator would read from the cell's drawings.
Result<std::unique_ptr<hal::Cell>> make_box_filling(const io::Scenario& s, const sim::Simulation& sim) {
  cells::BoxFillingParams p;
  // The items' mass: the `item_mass` param, else the first item's of the scenario (the conveyor's shells).
  for (const io::ObjectSpec& o : s.objects)
    if (o.kind == io::ObjectKind::kItem) {
      p.item_mass_kg = o.mass;
      break;
    }
  const auto& table = cells::box_filling_params();
  const std::map<std::string, std::string> bound = resolve_roles(s, table.roles());
  if (std::string why = table.apply(p, s.params, bound); !why.empty())
    return make_error(ErrorCode::kInvalidArgument, s.source + ": cell box_filling: " + why);
  if (sim.robot_models().size() != 1)
    return make_error(ErrorCode::kInvalidArgument, s.source + ": cell box_filling needs exactly one robot");
  const io::ObjectSpec* box = nullptr;
  const io::ObjectSpec* marker = nullptr;
  for (const io::ObjectSpec& o : s.objects) {
    if (bound.count("box") && o.id == bound.at("box")) box = &o;
    if (bound.count("conveyor") && o.id == bound.at("conveyor")) marker = &o;
  }
  if (!box || (!marker && !p.reorganize))  // reorganizing picks from the box: no conveyor needed
    return make_error(ErrorCode::kInvalidArgument,
                      s.source + ": cell box_filling needs a box and a conveyor marker object");
  const sim::CellWorld& world = sim.world();
  if (!p.measure_box) {  // a known box: its size from the scenario (measure_box, the default, measures it)
    p.box_length_m = std::max(box->size.x(), box->size.y());
    p.box_width_m = std::min(box->size.x(), box->size.y());
    p.box_height_m = box->size.z();
    p.box_wall_m = box->wall_thickness;
  }
  if (const std::optional<Iso3> box_pose = world.object_pose(box->id)) {
    const double table_z = box_pose->translation().z() - 0.5 * box->size.z();
    if (!p.measure_box) p.table_z_m = table_z;
    // Where the layout puts the box: the park pose of reorganize mode before the box is first detected only.
    p.box_layout_centre = Vec3(box_pose->translation().x(), box_pose->translation().y(), table_z + box->wall_thickness);
  }
  if (marker) p.conveyor.dictionary = perception::aruco_dictionary(io::to_string(marker->dictionary));
  if (marker) p.conveyor.marker_id = marker->marker_id, p.conveyor.marker_side_m = marker->size.x();
  // The fixed marker-to-grasp transform (seed 000 §3.1): an offset in the marker frame, tool z pointing down. Not
  // given: where the conveyor's drawing makes the first item stop, so that another item size or conveyor needs no
  // other number.
  if (marker && !s.params.count("grasp_offset"))
    if (const std::optional<Vec3> g = pick_point_on_conveyor(s, *marker, p.item_diameter_m, p.item_height_m))
      p.grasp_offset_m = *g;
  p.conveyor.marker_T_grasp = Iso3::Identity();
  p.conveyor.marker_T_grasp.translation() = p.grasp_offset_m;
  p.conveyor.marker_T_grasp.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  const sim::CellRobot& arm = world.robots().front();
  p.flange_T_tcp = arm.flange_T_tcp;
  const sim::Payload pl = world.gripper_payload(0);
  p.payload.mass = pl.mass;
  p.payload.com = pl.com;
  p.payload.inertia = pl.inertia;
  auto cell = cells::BoxFillingCell::create(sim.robot_models().front(), p);
  if (!cell) return make_error(ErrorCode::kInvalidArgument, s.source + ": cell box_filling: " + cell.error().message);
  (*cell)->set_truth_source(people_truth_source(s, sim));
  return std::unique_ptr<hal::Cell>(std::move(*cell));
}

// seed 001's SSM cycle: the parameters and bound cameras, and the evaluation's truth from the simulator (the true
// avatar–robot distance and the avatar's skeleton: metrics and the simulated detector's true box, never control).
Result<std::unique_ptr<hal::Cell>> make_ssm_cycle(const io::Scenario& s, const sim::Simulation& sim) {
  cells::SsmCycleParams p;
  const auto& table = cells::ssm_cycle_params();
  const std::map<std::string, std::string> bound = resolve_roles(s, table.roles());
  if (std::string why = table.apply(p, s.params, bound); !why.empty())
    return make_error(ErrorCode::kInvalidArgument, s.source + ": cell ssm_cycle: " + why);
  if (sim.robot_models().size() != 1)
    return make_error(ErrorCode::kInvalidArgument, s.source + ": cell ssm_cycle needs exactly one robot");
  auto cell = cells::SsmCycleCell::create(sim.robot_models().front(), sim.command_modes().front(), p);
  if (!cell) return make_error(ErrorCode::kInvalidArgument, s.source + ": cell ssm_cycle: " + cell.error().message);
  (*cell)->set_truth_source(people_truth_source(s, sim));
  return std::unique_ptr<hal::Cell>(std::move(*cell));
}

// seed 004's Rzeppa assembly: the parameters, the camera's size, the stored teaching's path, and the evaluation's
// truth from the simulated rig (never control).
Result<std::unique_ptr<hal::Cell>> make_rzeppa_assembly(const io::Scenario& s, const sim::Simulation& sim) {
  cells::RzeppaAssemblyParams p;
  const auto& table = cells::rzeppa_assembly_params();
  const std::map<std::string, std::string> bound = resolve_roles(s, table.roles());
  if (std::string why = table.apply(p, s.params, bound); !why.empty())
    return make_error(ErrorCode::kInvalidArgument, s.source + ": cell rzeppa_assembly: " + why);
  if (sim.robot_models().size() != 1)
    return make_error(ErrorCode::kInvalidArgument, s.source + ": cell rzeppa_assembly needs exactly one robot");
  for (const io::SensorSpec& sn : s.sensors)
    if (sn.id == p.camera_sensor) p.image_width = sn.camera.width, p.image_height = sn.camera.height;
  if (!p.taught_points.empty()) p.taught_points = resolve_scenario_path(s, p.taught_points);
  if (!p.save_taught_points.empty()) p.save_taught_points = resolve_scenario_path(s, p.save_taught_points);
  auto cell = cells::RzeppaAssemblyCell::create(sim.robot_models().front(), p);
  if (!cell)
    return make_error(ErrorCode::kInvalidArgument, s.source + ": cell rzeppa_assembly: " + cell.error().message);
  const sim::Simulation* simp = &sim;
  (*cell)->set_truth_source([simp](cells::RzeppaTruth& t) {
    const sim::RzeppaRig* rig = simp->rzeppa_rig();
    t.valid = rig != nullptr;
    if (!rig) return false;
    const sim::RzeppaRigTruth& r = rig->truth();
    t.B_t_S = r.W_T_S.translation();
    t.radius_m = r.radius_m;
    t.plane_normal = r.W_T_S.linear().col(0);
    t.psi = r.psi_rad;
    t.balls_captured = int(r.captured.size());
    t.balls_dropped = int(r.dropped.size());
    t.jammed = r.jammed;
    t.operator_work_J = r.guide_force_distance_J + r.ball_lift_work_J;
    t.guide_work_J = r.guide_force_distance_J;
    t.rig_work_J = r.rig_work_J + r.lift_work_J;
    t.rig_wrench << r.S_f_H, r.S_m_H;
    return true;
  });
  return std::unique_ptr<hal::Cell>(std::move(*cell));
}

}  // namespace

Result<std::unique_ptr<hal::Cell>> make_cell(const io::Scenario& s, const sim::Simulation& sim) {
  // The scenario against the cell's declaration (what `cellmate check` reports, with positions).
  if (const std::vector<io::Diagnostic> problems = check_cell(s); !problems.empty())
    return make_error(ErrorCode::kInvalidArgument, problems.front().to_string());
  if (s.cell == io::CellType::kDemo) {
    cells::DemoCellParams p;
    if (std::string why = cells::demo_params().apply(p, s.params, {}); !why.empty())
      return make_error(ErrorCode::kInvalidArgument, s.source + ": cell demo: " + why);
    return std::unique_ptr<hal::Cell>(std::make_unique<cells::DemoCell>(sim.robot_models(), sim.command_modes(), p));
  }
  if (s.cell == io::CellType::kBoxFilling) return make_box_filling(s, sim);
  if (s.cell == io::CellType::kTeamCarry) {
    cells::TeamCarryCellParams p;
    if (std::string why = cells::team_carry_params().apply(p, s.params, {}); !why.empty())
      return make_error(ErrorCode::kInvalidArgument, s.source + ": cell team_carry: " + why);
    return std::unique_ptr<hal::Cell>(std::make_unique<cells::TeamCarryCell>(sim.robot_models(), p));
  }
  if (s.cell == io::CellType::kSsmCycle) return make_ssm_cycle(s, sim);
  if (s.cell == io::CellType::kRzeppaAssembly) return make_rzeppa_assembly(s, sim);
  if (s.cell == io::CellType::kOcclusionPick) {
    try {
      return make_occlusion_pick(s, sim);
    } catch (const FactoryError& e) {
      return make_error(ErrorCode::kInvalidArgument, e.message);
    }
  }
  return make_error(ErrorCode::kInvalidArgument,
                    s.source + ": cell '" + io::to_string(s.cell) +
                        "' has no implementation yet (implemented: demo, box_filling, "
                        "occlusion_pick, team_carry, ssm_cycle, rzeppa_assembly); see the issue tracker");
}

}  // namespace cellmate::app
