// cellmate/sim/sleep.hpp — free objects at rest "sleep": they stop taking part in collision and integration
// until something that moves comes near them. MuJoCo 2.2.2 has no sleeping (3.x added islands), and a dozen
// resting cylinders with multi-point contacts cost most of a step (measured: 64 contacts, ~120 µs collision +
// ~230 µs constraint solve per 1 ms step for a Panda, a box and 12 items), so the cells that fill boxes would run
// below real time without it.
//
// Rules (all checked in pre_step, before each mj_step):
//   - An awake free object is a candidate once its pose stayed within the tolerances for `rest_time_s`. Candidates
//     near each other (items in a box, the box) fall asleep together, provided none of them is near an awake body
//     that moves: a robot link, the gripper, the co-worker's mocap segments, a running belt, the jig, or an awake
//     free object that is not a candidate. A body with dofs moves while a dof of its chain has a non-zero velocity:
//     the shells queued on a stopped (indexing) belt sleep, and wake when it restarts (docs/simulation_speed.md).
//     "Near" means two geoms come within `margin_m` by both their bounding spheres and capsules that contain them
//     (exact for spheres and capsules; a cylinder's axis, a box's longest axis), so that a thin box wall is not
//     near an arm that is 10 cm above it.
//   - A sleeping object keeps its pose exactly (qpos restored, qvel zeroed), its geoms have contype and
//     conaffinity 0 (no contacts), and an applied force cancels its weight.
//   - It wakes, with its contacts back, when an awake moving body comes within `margin_m` of it, when someone
//     writes its qpos (the co-worker carrying it), or on wake_all(); waking spreads to sleeping neighbours.
// Cameras are unaffected (they do not look at contype). Deterministic: the same states give the same decisions.
#pragma once

#include <vector>

struct mjModel_;
struct mjData_;

namespace cellmate::sim {

struct SleepOptions {
  bool enabled = true;
  double position_tolerance_m = 1e-3;  ///< m: at rest while the position stays this close to where rest began
  double angle_tolerance_rad = 1e-2;   ///< rad: and the orientation this close
  double rest_time_s = 0.3;            ///< s at rest before it may sleep
  double margin_m = 0.02;              ///< m between bounding spheres that counts as "near"
};

/// The sleep state of a world's free objects (bodies with a free joint that are scenario objects).
class SleepManager {
 public:
  SleepManager() = default;
  /// `free_bodies`: MuJoCo body ids of the sleepable objects (each with a free joint).
  SleepManager(const mjModel_* m, std::vector<int> free_bodies, const SleepOptions& options);

  /// Updates who sleeps; call before mj_step (after anything that moves mocap bodies or writes qpos).
  /// Allocation-free.
  void update(const mjModel_* m, mjData_* d) noexcept;
  void wake_all(const mjModel_* m, mjData_* d) noexcept;
  bool asleep(int body) const noexcept;
  int sleeping_count() const noexcept;
  const SleepOptions& options() const noexcept { return opt_; }

 private:
  struct Obj {
    int body = -1, qadr = -1, dadr = -1;
    int geom0 = 0, ngeom = 0;
    double rest = 0.0;  // s at rest
    bool asleep = false;
    bool candidate = false;
    double pose[7] = {};  // qpos when it fell asleep
    double ref[7] = {};   // qpos when the current rest began
  };
  void sleep(const mjModel_* m, mjData_* d, Obj& o) noexcept;
  void wake(const mjModel_* m, mjData_* d, Obj& o) noexcept;
  bool near(const mjModel_* m, const mjData_* d, const Obj& o, int other_body) const noexcept;
  /// Mover i moves now: mocap, or a dof of its chain has a non-zero velocity (a stopped belt does not).
  bool moving(const mjModel_* m, const mjData_* d, std::size_t i) const noexcept;

  SleepOptions opt_;
  std::vector<Obj> objs_;
  std::vector<int> body_obj_;  // body id -> index into objs_, −1 for none
  std::vector<int> movers_;    // bodies that move by themselves (dofs or mocap) and are not sleepable objects
  std::vector<int> mover_dofs_, mover_dof0_, mover_ndof_;  // per mover: the dofs of its chain (none for mocap)
  std::vector<int> contype_, conaffinity_;                 // original values per geom
};

}  // namespace cellmate::sim
