// cellmate/sim/item_accounting.hpp — where every item of a scenario is now, from the simulator's ground truth,
// so that no item is ever lost silently (the `items` block of a run's summary.json), and how far items resting in
// a box were pushed by what went on around them (NeighbourPushMonitor).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "cellmate/core/types.hpp"
#include "cellmate/sim/simulation.hpp"

namespace cellmate::sim {

/// "Neighbours pushed", ground truth: how far items already resting in a box were moved while others were put in.
/// Sampled every kSamplePeriod_s. Per item, in the frame of the box it is in (so a box that is pushed or turned
/// moves nothing): the item is *at rest* when its xy speed in that frame is below kRestSpeed_mps; after
/// kSettleSamples consecutive rest samples it is *anchored* at its position. A later stretch of kSettleSamples rest
/// samples at more than kMinPush_m from the anchor is one *push* (its size: that distance, xy, m), and the item is
/// anchored again there. The anchor is dropped (no push counted) while the item is out of every box, carried by
/// the co-worker, within kHeldRadius_m of a robot's TCP (held, or just released by the gripper), or while its box
/// moves (faster than kRestSpeed_mps or 0.05 rad/s) or the co-worker pushes or turns a box. So the robot's own
/// item (held until the gripper leaves it) and the co-worker's do not count until they have settled; everything
/// they push afterwards does, whoever pushed it (the robot's slide, a gripper pad, a hand, an item dropped on it).
class NeighbourPushMonitor {
 public:
  static constexpr double kSamplePeriod_s = 0.01;
  static constexpr double kRestSpeed_mps = 0.005;
  static constexpr int kSettleSamples = 20;  ///< 0.2 s
  static constexpr double kMinPush_m = 0.001;
  static constexpr double kHeldRadius_m = 0.04;
  struct Push {
    double t = 0;  ///< s, when the item came to rest at its new place
    std::string item, box;
    double displacement_m = 0;
  };

  explicit NeighbourPushMonitor(const io::Scenario& scenario);
  /// One look at the world at time t (s); calls closer than kSamplePeriod_s to the last sample are ignored.
  /// `carried`: the id of the item the co-worker carries ("" when none); `box_handled`: the co-worker is pushing or
  /// turning a box.
  void observe(double t, const CellWorld& world, std::string_view carried, bool box_handled);
  /// The same from a running Simulation (its world and co-worker).
  void observe(const Simulation& sim);

  /// The largest push so far (m); 0 when none.
  double max_push_m() const noexcept { return max_; }
  /// Pushes larger than `m` (m).
  int pushes_over(double m) const noexcept;
  const std::vector<Push>& pushes() const noexcept { return pushes_; }
  /// {"max_neighbour_push_m", "pushes_over_5mm", "neighbour_pushes": [{"t", "item", "box", "m"}, …]}.
  nlohmann::json to_json() const;

 private:
  struct Box {
    std::string id;
    Vec2 inner_half = Vec2::Zero();
    double half_z = 0;
    Vec3 prev_pos = Vec3::Zero();
    double prev_yaw = 0;
    bool seen = false, still = false;
  };
  struct Item {
    std::string id;
    int box = -1;
    Vec2 prev = Vec2::Zero();
    int still = 0;
    bool anchored = false;
    Vec2 anchor = Vec2::Zero();
  };
  std::vector<Box> boxes_;
  std::vector<Item> items_;
  std::vector<Push> pushes_;
  double last_t_ = -1.0;
  double max_ = 0.0;
};

/// {"counts": {where: n}, "items": [{"id", "where", "position"}]} with where = "in_box:<id>" (inside a box's
/// footprint, below its rim), "on_conveyor:<id>", "held:<robot>" (at a gripper's TCP), "on:<table id>", or
/// "elsewhere" (e.g. on the floor). Also "in_box_from_coworker" (items the co-worker's script carries that are in a
/// box), "in_box_other" (the rest in boxes: the robot's placements and items that started there) and
/// "fill_ratio_area" {box id: items' footprint area / the box's inner area}. An item in a box also has "box_xy" (m,
/// in the box's inner bottom corner frame, x along the box's own x: Alg. 1's grid frame when x is the length), and
/// "boxes" [{"id", "position" (centre, world), "yaw" (rad, world z)}] says where each box ended. With `pushes`, its
/// to_json() fields too ("max_neighbour_push_m", "pushes_over_5mm", "neighbour_pushes").
nlohmann::json item_accounting(const Simulation& sim, const NeighbourPushMonitor* pushes = nullptr);

/// Items held by robots (io::ObjectSpec::held_by), ground truth: the largest violation of each grip's connect
/// constraint over the run (the distance between the tool point and the item's anchor, CellWorld::grip_error). A
/// grip that opened more than `drop_tolerance_m` (default 10 mm: a real gripper would have slipped) counts as the
/// item DROPPED. Sampled at every observe(); no allocation after the first call.
class GripMonitor {
 public:
  explicit GripMonitor(double drop_tolerance_m = 0.01) : tol_(drop_tolerance_m) {}
  void observe(const Simulation& sim);
  /// [{"object", "robots": [ids], "max_grip_error_m", "max_grip_error_t", "dropped", "drop_tolerance_m",
  ///   "final_position": [x, y, z]}] per held item; [] when none.
  nlohmann::json to_json(const Simulation& sim) const;

 private:
  double tol_;
  std::vector<double> max_, max_t_;
};

}  // namespace cellmate::sim
