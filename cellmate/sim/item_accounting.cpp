// cellmate/sim/item_accounting.cpp — see item_accounting.hpp.
#include "cellmate/sim/item_accounting.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "cellmate/sim/cell_world.hpp"
#include "cellmate/sim/human.hpp"

namespace cellmate::sim {

NeighbourPushMonitor::NeighbourPushMonitor(const io::Scenario& sc) {
  for (const io::ObjectSpec& o : sc.objects) {
    if (o.kind == io::ObjectKind::kBox) {
      Box b;
      b.id = o.id;
      b.inner_half = (0.5 * o.size.head<2>() - Vec2::Constant(o.wall_thickness)).cwiseMax(0.0);
      b.half_z = 0.5 * o.size.z();
      boxes_.push_back(b);
    }
    if (o.kind == io::ObjectKind::kItem) items_.push_back(Item{o.id, -1, Vec2::Zero(), 0, false, Vec2::Zero()});
  }
}

void NeighbourPushMonitor::observe(const Simulation& sim) {
  const HumanBehaviour* h = sim.human();
  bool handled = false;
  std::string_view carried;
  if (h != nullptr) {
    carried = h->carried_id();
    const auto type = h->current_action_type();
    handled = type && (*type == io::ActionType::kPushBox || *type == io::ActionType::kRotateBox);
  }
  observe(sim.time_s(), sim.world(), carried, handled);
}

void NeighbourPushMonitor::observe(double t, const CellWorld& world, std::string_view carried, bool box_handled) {
  if (last_t_ >= 0 && t < last_t_ + kSamplePeriod_s - 1e-9) return;
  const double dt = last_t_ >= 0 ? t - last_t_ : 0.0;
  last_t_ = t;
  for (Box& b : boxes_) {
    const std::optional<Iso3> T = world.object_pose(b.id);
    if (!T) continue;
    const Vec3 pos = T->translation();
    const double yaw = std::atan2(T->linear()(1, 0), T->linear()(0, 0));
    b.still = b.seen && dt > 0 && (pos - b.prev_pos).norm() / dt < kRestSpeed_mps &&
              std::abs(std::remainder(yaw - b.prev_yaw, 2.0 * M_PI)) / dt < 0.05 && !box_handled;
    b.prev_pos = pos, b.prev_yaw = yaw, b.seen = true;
  }
  for (Item& it : items_) {
    const std::optional<Iso3> P = world.object_pose(it.id);
    if (!P) continue;
    const Vec3 p = P->translation();
    bool held = it.id == carried;
    for (std::size_t r = 0; r < world.robots().size() && !held; ++r)
      if (const std::optional<Iso3> tcp = world.tcp_pose(int(r)))
        held = (p - tcp->translation()).norm() < kHeldRadius_m;
    int in = -1;
    Vec2 local = Vec2::Zero();
    for (std::size_t k = 0; k < boxes_.size() && in < 0; ++k) {
      const std::optional<Iso3> T = world.object_pose(boxes_[k].id);
      if (!T) continue;
      const Vec3 l = T->inverse() * p;
      if (std::abs(l.x()) < boxes_[k].inner_half.x() && std::abs(l.y()) < boxes_[k].inner_half.y() &&
          std::abs(l.z()) < boxes_[k].half_z)
        in = int(k), local = l.head<2>();
    }
    if (in < 0 || held || in != it.box || !boxes_[std::size_t(in)].still) {
      it.box = in, it.prev = local, it.still = 0, it.anchored = false;
      continue;
    }
    const double v = dt > 0 ? (local - it.prev).norm() / dt : 0.0;
    it.prev = local;
    it.still = v < kRestSpeed_mps ? it.still + 1 : 0;
    if (it.still < kSettleSamples) continue;
    if (!it.anchored) {
      it.anchored = true, it.anchor = local;
      continue;
    }
    const double d = (local - it.anchor).norm();
    if (d > kMinPush_m) {
      pushes_.push_back({t, it.id, boxes_[std::size_t(in)].id, d});
      max_ = std::max(max_, d);
      it.anchor = local;
    }
  }
}

int NeighbourPushMonitor::pushes_over(double m) const noexcept {
  return int(std::count_if(pushes_.begin(), pushes_.end(), [&](const Push& p) { return p.displacement_m > m; }));
}

nlohmann::json NeighbourPushMonitor::to_json() const {
  nlohmann::json list = nlohmann::json::array();
  for (const Push& p : pushes_) list.push_back({{"t", p.t}, {"item", p.item}, {"box", p.box}, {"m", p.displacement_m}});
  return {{"max_neighbour_push_m", max_}, {"pushes_over_5mm", pushes_over(0.005)}, {"neighbour_pushes", list}};
}

// Item and object poses through CellWorld::object_pose / tcp_pose (ground truth after the last step).
nlohmann::json item_accounting(const Simulation& sim, const NeighbourPushMonitor* pushes) {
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
        const double area = it.shape != io::ItemShape::kBox ? M_PI * it.radius * it.radius : it.size.x() * it.size.y();
        const std::string box = where.substr(7);
        fill[box] = fill.value(box, 0.0) + area;
      }
  }
  for (const io::ObjectSpec& o : sc.objects)
    if (o.kind == io::ObjectKind::kBox && fill.contains(o.id)) {
      const double inner = (o.size.x() - 2 * o.wall_thickness) * (o.size.y() - 2 * o.wall_thickness);
      fill[o.id] = double(fill[o.id]) / inner;
    }
  json out = {{"counts", counts},       {"in_box_from_coworker", by_human},
              {"in_box_other", others}, {"fill_ratio_area", fill},
              {"items", items},         {"boxes", boxes}};
  if (pushes != nullptr) out.update(pushes->to_json());
  return out;
}

void GripMonitor::observe(const Simulation& sim) {
  const CellWorld& w = sim.world();
  const std::size_t n = w.grips().size();
  if (max_.size() != n) max_.assign(n, 0.0), max_t_.assign(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double e = w.grip_error(k);
    if (!(e <= max_[k])) max_[k] = std::isfinite(e) ? e : 1e9, max_t_[k] = sim.time_s();
  }
}

nlohmann::json GripMonitor::to_json(const Simulation& sim) const {
  const CellWorld& w = sim.world();
  nlohmann::json out = nlohmann::json::array();
  std::vector<std::string> done;
  for (std::size_t k = 0; k < w.grips().size(); ++k) {
    const std::string& id = w.grips()[k].object_id;
    if (std::find(done.begin(), done.end(), id) != done.end()) continue;
    done.push_back(id);
    nlohmann::json robots = nlohmann::json::array();
    double mx = 0.0, mt = 0.0;
    for (std::size_t j = k; j < w.grips().size(); ++j) {
      if (w.grips()[j].object_id != id) continue;
      robots.push_back(w.robots()[std::size_t(w.grips()[j].robot)].id);
      if (j < max_.size() && max_[j] > mx) mx = max_[j], mt = max_t_[j];
    }
    nlohmann::json pos = nullptr;
    if (const std::optional<Iso3> p = w.object_pose(id))
      pos = {p->translation().x(), p->translation().y(), p->translation().z()};
    out.push_back({{"object", id},
                   {"robots", robots},
                   {"max_grip_error_m", mx},
                   {"max_grip_error_t", mt},
                   {"dropped", mx > tol_},
                   {"drop_tolerance_m", tol_},
                   {"final_position", pos}});
  }
  return out;
}

}  // namespace cellmate::sim
