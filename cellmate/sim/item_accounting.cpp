// cellmate/sim/item_accounting.cpp — see item_accounting.hpp.
#include "cellmate/sim/item_accounting.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "cellmate/sim/cell_world.hpp"

namespace cellmate::sim {

// Item and object poses through CellWorld::object_pose / tcp_pose (ground truth after the last step).
nlohmann::json item_accounting(const Simulation& sim) {
  using nlohmann::json;
  const io::Scenario& sc = sim.scenario();
  const CellWorld& world = sim.world();
  json counts = json::object(), items = json::array();
  for (const io::ObjectSpec& it : sc.objects) {
    if (it.kind != io::ObjectKind::kItem) continue;
    const std::optional<Iso3> item = world.object_pose(it.id);
    if (!item) continue;
    const Vec3 p = item->translation();
    std::string where = "elsewhere";
    for (std::size_t r = 0; r < world.robots().size(); ++r)
      if (const std::optional<Iso3> tcp = world.tcp_pose(int(r)); tcp && (p - tcp->translation()).norm() < 0.04)
        where = "held:" + world.robots()[r].id;
    // Boxes first (a box stands on a table), then conveyors, then tables.
    for (const io::ObjectKind kind : {io::ObjectKind::kBox, io::ObjectKind::kConveyor, io::ObjectKind::kTable})
      for (const io::ObjectSpec& o : sc.objects) {
        if (where != "elsewhere") break;
        if (o.kind != kind) continue;
        const std::optional<Iso3> pose = world.object_pose(o.id);
        if (!pose) continue;
        const Vec3 local = pose->inverse() * p;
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
          const Vec3 local = world.object_pose(o.id)->inverse() * p;
          e["box_xy"] = {local.x() + 0.5 * o.size.x() - o.wall_thickness,
                         local.y() + 0.5 * o.size.y() - o.wall_thickness};
        }
    items.push_back(e);
  }
  json boxes = json::array();  // where each box ended (the co-worker may move it): centre and yaw, world frame
  for (const io::ObjectSpec& o : sc.objects)
    if (o.kind == io::ObjectKind::kBox)
      if (const std::optional<Iso3> pose = world.object_pose(o.id)) {
        const Iso3& T = *pose;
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

}  // namespace cellmate::sim
