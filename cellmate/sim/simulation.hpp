// cellmate/sim/simulation.hpp — runs a scenario: fixed-step MuJoCo physics, sensors and the cell's control at
// their own rates on simulated time, the scripted co-worker, and the scenario's faults.
//
// One physics step (timestep_s, 1 kHz by default) at simulated time t = k · timestep:
//   1. faults active at t are looked up (speed cap on the co-worker, torque bias, sensor effects);
//   2. the co-worker's avatar is posed for t (mocap bodies; items they carry follow their hand);
//   3. the world's kinematic parts advance (conveyor belt, panel jig);
//   4. every sensor whose period has elapsed samples the state at t, adds its noise and the faults, and
//      publishes into the cell's inputs (a latency fault publishes an older sample);
//   5. if the control period has elapsed, the cell's step() runs and its commands are latched (zero-order hold);
//   6. the latched commands go to the actuators: a non-finite command is refused like a real robot's driver
//      would (a "reflex": the joints are braked by a damped gravity-compensating hold) and recorded;
//   7. mj_step — split into mj_step1, then the position servos' gravity compensation (qfrc_applied = qfrc_bias of the
//      robot's dofs at this step's state) and the rzeppa_rig's wrench (rzeppa_rig.hpp, xfrc_applied), then
//      mj_step2, when the scenario has either (the same Euler step; RK4 would fall back to Euler there).
// Rates are integer numbers of physics steps (a sensor at 30 Hz on a 1 kHz physics runs every 33 steps, i.e.
// 30.3 Hz; the actual period is reported). Everything random is drawn from Rng streams forked from the seed, one
// per sensor and one for the co-worker, and MuJoCo runs single-threaded: the same scenario and seed give the
// same episode bit for bit (tested).
//
// Sensors (what each publishes into hal::CellInputs):
//   joint_state    robots[r].q, dq (noise in rad, rad/s), tau_J (the drive's torque, noise in N·m): the
//                  actuator's qfrc_actuator, plus — position servo with gravity_compensation — the gravity +
//                  Coriolis torques (qfrc_bias) the drive adds each physics step through qfrc_applied; a cell
//                  estimates τ_ext = g(q) + C q̇ − τ_J with its own model (payload included)
//   wrench         robots[r].O_F_ext: the sum of the contact forces the environment exerts on the robot's last
//                  link and everything it carries (gripper, grasped part), as a wrench at the end effector (tool
//                  frame origin), world frame — what a torque-sensing arm's estimate reports, from contacts
//                  instead of joint torques; plus bias and noise
//   ft_sensor      robots[r].S_F_ft: MuJoCo's force/torque sensor at the wrist site (tool-side wrench) + bias/noise
//   *_camera       images[i]: ray-cast frames (camera.hpp) at the camera's pose at t
//   (implicit)     human: the co-worker's keypoints at 30 Hz with 1 cm gaussian noise, as a skeleton tracker gives
// Not a certified safety function: the simulator serves design, simulation and validation.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/hal/cell_interface.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/robot/robot_model.hpp"

namespace cellmate::sim {

class CellWorld;
class HumanBehaviour;
class PflContactSampler;
class RzeppaRig;
struct WatchRegion;

struct SimulationOptions {
  std::optional<std::uint64_t> seed;  ///< overrides the scenario's seed
  /// Free objects at rest sleep until something moving comes near (cellmate/sim/sleep.hpp): several times
  /// faster for cells with many resting items. Off: every object is simulated at every step.
  bool sleep = true;
  /// Cameras with a latency render on a second thread while physics goes on (render_worker.hpp). Off: the
  /// same renders on the main thread at capture time; the episode is the same either way (tested).
  bool async_cameras = true;
  /// A depth camera and an image or thermal camera at one mount (the same link, pose, intrinsics and renderer, both
  /// with a latency: an RGB-D sensor) render from one visibility pass whenever both capture at the same step. Off:
  /// each renders its own; the images are the same bit for bit either way (tested).
  bool share_camera_renders = true;
};

/// Human–robot contact episodes (a new episode starts when the capsules touch after being apart) and their
/// total duration, from the simulator's ground truth.
struct HumanRobotContacts {
  int episodes = 0;
  double time_s = 0.0;
};

/// A stamped event of the run (from the cell, the runner or a fault).
struct RunEvent {
  double time_s = 0.0;
  hal::EventKind kind = hal::EventKind::kInfo;
  std::string source;  ///< "cell", "runner", "human" or "physics" (MuJoCo warnings)
  std::string text;
};

/// One injected fault and what happened while it was active.
struct FaultReport {
  io::FaultSpec spec;
  bool triggered = false;              ///< it was active during the run (the run reached its start)
  std::vector<std::string> reactions;  ///< cell and runner events in [start, end + 0.5 s]
};

struct SensorStats {
  std::string id;
  io::SensorKind kind = io::SensorKind::kJointState;
  double period_s = 0.0;  ///< actual sampling period (integer number of physics steps)
  std::int64_t samples = 0;
  double cost_s = 0.0;         ///< wall time spent sampling/rendering it
  bool second_thread = false;  ///< rendered on the render thread (a camera with a latency)
  std::string rendered_with;   ///< the depth camera whose renders made shared_frames of its frames (cost_s there)
  std::int64_t shared_frames = 0;
};

/// Wall time spent in each part of step() so far (s, steady clock). Cameras and robot sensors are in SensorStats
/// (a camera with a latency renders on the second thread: its cost there is not part of step()'s time).
struct StepCosts {
  double physics_s = 0.0;      ///< mj_step
  double perceive_s = 0.0;     ///< the cell's perceive() (after a new image)
  double cell_step_s = 0.0;    ///< the cell's step()
  double human_s = 0.0;        ///< the co-worker's behaviour update
  double separation_s = 0.0;   ///< the human-robot separation and contact check
  double camera_wait_s = 0.0;  ///< waiting for a camera frame rendered on the second thread
};

class Simulation {
 public:
  /// Builds the world (robots, objects, human, sensors) for the scenario. Errors: a world that does not compile,
  /// a sensor that cannot be set up (bad intrinsics), an unknown link.
  static Result<std::unique_ptr<Simulation>> create(const io::Scenario& scenario,
                                                    const SimulationOptions& options = {});
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  /// The robots as the algorithms must model them (with their base poses), in scenario order.
  const std::vector<robot::RobotModel>& robot_models() const noexcept;
  /// Their control modes (torque or position) from the scenario.
  std::vector<hal::CommandMode> command_modes() const;
  /// Sets the cell that controls the robots (not owned; may be null: the robots then hold with gravity
  /// compensation) and calls its start().
  void attach(hal::Cell* cell);

  /// Advances one physics step; false once the run is over (duration reached, or the cell is done).
  bool step();
  /// Steps until the end (or `max_steps`).
  void run(std::int64_t max_steps = -1);

  double time_s() const noexcept;
  double duration_s() const noexcept;
  double timestep_s() const noexcept;
  std::uint64_t seed() const noexcept;
  std::string_view task_state() const noexcept;
  const hal::CellInputs& inputs() const noexcept;
  const std::vector<RunEvent>& events() const noexcept;
  std::vector<FaultReport> fault_reports() const;
  std::vector<SensorStats> sensor_stats() const;
  StepCosts step_costs() const noexcept;
  /// Smallest distance between the co-worker's capsules and any robot link capsule seen so far (m); +inf
  /// without a co-worker.
  double min_human_robot_distance() const noexcept;
  /// Contacts between the co-worker and a robot, checked every 10 physics steps: the avatar's capsules interpenetrating
  /// the links' capsules, or a MuJoCo contact (penetration) of an avatar geom with any other robot geom (the gripper).
  HumanRobotContacts human_robot_contacts() const noexcept;
  /// The PFL samples of those checks (ISO/TS 15066 Table A.2 per body region, pfl_contacts.hpp) and their report over
  /// the run: ground truth for validation, never a cell input. nullptr without a co-worker.
  const PflContactSampler* pfl() const noexcept;
  /// The same distance at the current step (ground truth, m); +inf without a co-worker.
  double human_robot_distance() const noexcept;
  /// Smallest distance (m) between the robots' geometry (every geom of every link, gripper included) and a region
  /// at the current step; +inf without robots. Capsules and spheres are exact; other geoms count as their
  /// bounding capsule (boxes: along the longest axis, radius the norm of the other two half extents) or bounding
  /// sphere (meshes, cylinders, ellipsoids), so the distance errs on the near side. This is what the co-worker
  /// sees for wait_clear (the simulation hands it to HumanBehaviour as its RobotClearance).
  double robot_distance(const WatchRegion& region) const noexcept;
  /// The cell's outputs of its last step (commands, task state, telemetry).
  const hal::CellOutputs& outputs() const noexcept;
  /// Commands the runner refused (non-finite values).
  std::int64_t refused_commands() const noexcept;
  const io::Scenario& scenario() const noexcept;

  /// The MuJoCo world; read it through CellWorld's accessors (object_pose, tcp_pose), not mjData, outside sim.
  CellWorld& world() noexcept;
  const CellWorld& world() const noexcept;
  /// The co-worker; nullptr without one.
  HumanBehaviour* human() noexcept;
  const HumanBehaviour* human() const noexcept;
  /// The scenario's rzeppa_rig and its ground truth (evaluation only); nullptr without one.
  const RzeppaRig* rzeppa_rig() const noexcept;

 private:
  Simulation();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cellmate::sim
