// cellmate/app/cell_factory.cpp — see cell_factory.hpp.
#include "cellmate/app/cell_factory.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <mujoco/mujoco.h>

#include <opencv2/aruco.hpp>

#include "cellmate/app/cell_catalog.hpp"
#include "cellmate/cells/box_filling.hpp"
#include "cellmate/cells/cell_params.hpp"
#include "cellmate/cells/demo_cell.hpp"
#include "cellmate/sim/cell_world.hpp"

namespace cellmate::app {
namespace {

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
  p.box_length_m = std::max(box->size.x(), box->size.y());
  p.box_width_m = std::min(box->size.x(), box->size.y());
  p.box_height_m = box->size.z();
  p.box_wall_m = box->wall_thickness;
  const sim::CellWorld& world = const_cast<sim::Simulation&>(sim).world();
  const auto box_object = std::find_if(world.objects().begin(), world.objects().end(),
                                       [&](const sim::CellObject& o) { return o.id == box->id; });
  if (box_object != world.objects().end()) {
    const mjData* d = world.world().data();
    p.table_z_m = d->xpos[3 * box_object->body_id + 2] - 0.5 * box->size.z();
    p.box_layout_centre =
        Vec3(d->xpos[3 * box_object->body_id], d->xpos[3 * box_object->body_id + 1], p.table_z_m + box->wall_thickness);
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

// Where every item of the scenario is at the end (ground truth from the simulator), so that no item is ever
// lost silently: "in_box:<id>" (inside a box's footprint, below its rim), "on_conveyor:<id>", "held:<robot>"
// (between a gripper's pads), "on:<table id>", or "elsewhere" (e.g. on the floor) with its position.
nlohmann::json item_accounting(const sim::Simulation& simc) {
  using nlohmann::json;
  sim::Simulation& sim = const_cast<sim::Simulation&>(simc);
  const io::Scenario& sc = sim.scenario();
  const mjData* d = sim.world().world().data();
  const auto body_of = [&](const std::string& id) {
    for (const sim::CellObject& o : sim.world().objects())
      if (o.id == id) return o.body_id;
    return -1;
  };
  const auto pose_of = [&](int b) {
    Iso3 T = Iso3::Identity();
    T.translation() = Vec3(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
    T.linear() = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * b);
    return T;
  };
  json counts = json::object(), items = json::array();
  for (const io::ObjectSpec& it : sc.objects) {
    if (it.kind != io::ObjectKind::kItem) continue;
    const int b = body_of(it.id);
    if (b < 0) continue;
    const Vec3 p = pose_of(b).translation();
    std::string where = "elsewhere";
    for (const sim::CellRobot& r : sim.world().robots()) {
      if (!r.has_gripper || r.gripper.tcp_site < 0) continue;
      const Vec3 tcp(d->site_xpos[3 * r.gripper.tcp_site], d->site_xpos[3 * r.gripper.tcp_site + 1],
                     d->site_xpos[3 * r.gripper.tcp_site + 2]);
      if ((p - tcp).norm() < 0.04) where = "held:" + r.id;
    }
    // Boxes first (a box stands on a table), then conveyors, then tables.
    for (const io::ObjectKind kind : {io::ObjectKind::kBox, io::ObjectKind::kConveyor, io::ObjectKind::kTable})
      for (const io::ObjectSpec& o : sc.objects) {
        if (where != "elsewhere") break;
        if (o.kind != kind) continue;
        const int ob = body_of(o.id);
        if (ob < 0) continue;
        const Vec3 local = pose_of(ob).inverse() * p;
        const Vec3 h = 0.5 * o.size;
        const bool inside_xy = std::abs(local.x()) < h.x() && std::abs(local.y()) < h.y();
        if (o.kind == io::ObjectKind::kBox && inside_xy && local.z() > -h.z() && local.z() < h.z())
          where = "in_box:" + o.id;
        else if (o.kind == io::ObjectKind::kConveyor && inside_xy && local.z() > h.z() && local.z() < h.z() + 0.2)
          where = "on_conveyor:" + o.id;
        else if (o.kind == io::ObjectKind::kTable && inside_xy && local.z() > h.z() && local.z() < h.z() + 0.2)
          where = "on:" + o.id;
      }
    counts[where] = counts.value(where, 0) + 1;
    json e = {{"id", it.id}, {"where", where}, {"position", {p.x(), p.y(), p.z()}}};
    if (where.rfind("in_box:", 0) == 0)  // also in the box's inner-corner frame (Alg. 1's grid frame B)
      for (const io::ObjectSpec& o : sc.objects)
        if (o.kind == io::ObjectKind::kBox && "in_box:" + o.id == where) {
          const Vec3 local = pose_of(body_of(o.id)).inverse() * p;
          e["box_xy"] = {local.x() + 0.5 * o.size.x() - o.wall_thickness,
                         local.y() + 0.5 * o.size.y() - o.wall_thickness};
        }
    items.push_back(e);
  }
  json boxes = json::array();  // where each box ended (the co-worker may move it): centre and yaw, world frame
  for (const io::ObjectSpec& o : sc.objects)
    if (o.kind == io::ObjectKind::kBox)
      if (const int b = body_of(o.id); b >= 0) {
        const Iso3 T = pose_of(b);
        boxes.push_back({{"id", o.id},
                         {"position", {T.translation().x(), T.translation().y(), T.translation().z()}},
                         {"yaw", std::atan2(T.linear()(1, 0), T.linear()(0, 0))}});
      }
  // Who put what into a box: items the co-worker's script carries (pick_place) vs the rest; and the fill ratio
  // of each box as seed 000 states it: occupied area (the items' footprints) over the box's inner area.
  std::vector<std::string> carried;
  if (sc.human)
    for (const io::HumanAction& a : sc.human->script)
      if (a.type == io::ActionType::kPickPlace && !a.object.empty()) carried.push_back(a.object);
  int by_human = 0, others = 0;
  json fill = json::object();
  for (const json& e : items) {
    const std::string where = e["where"];
    if (where.rfind("in_box:", 0) != 0) continue;
    const std::string id = e["id"];
    const bool human = std::find(carried.begin(), carried.end(), id) != carried.end();
    (human ? by_human : others) += 1;
    for (const io::ObjectSpec& it : sc.objects)
      if (it.id == id) {
        const double area =
            it.shape == io::ItemShape::kCylinder ? M_PI * it.radius * it.radius : it.size.x() * it.size.y();
        const std::string box = where.substr(7);
        fill[box] = fill.value(box, 0.0) + area;
      }
  }
  for (const io::ObjectSpec& o : sc.objects)
    if (o.kind == io::ObjectKind::kBox && fill.contains(o.id)) {
      const double inner = (o.size.x() - 2 * o.wall_thickness) * (o.size.y() - 2 * o.wall_thickness);
      fill[o.id] = double(fill[o.id]) / inner;
    }
  return {{"counts", counts},       {"in_box_from_coworker", by_human},
          {"in_box_other", others}, {"fill_ratio_area", fill},
          {"items", items},         {"boxes", boxes}};
}

}  // namespace cellmate::app
