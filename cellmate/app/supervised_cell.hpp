// cellmate/app/supervised_cell.hpp — a cell run behind the safety supervisor (cellmate/safety/supervisor.hpp): the
// decorator that sits between a cell's outputs and the robots (issue 21 §4). Opt-in: `cellmate run --supervisor`, or
// wrap a cell with supervise(); nothing changes for a cell run without it.
//
// NOT a certified safety function (ISO 13849 / IEC 62061): a design, simulation and validation aid.
//
// step(): the inner cell's step(), then every robot's command through its own Supervisor::filter() (the robot's model
// and command mode as the simulator has them), the filtered command written back into the outputs — what the runner
// latches and applies is what the supervisor let through — and the supervisors' transitions drained into the step's
// kSafety events ("supervisor <robot id>: running -> protective stop: ..."; as many as the 8 slots the cell left free,
// the rest the next step). The per-cycle rules hold: noexcept, no allocation (the commands are fixed-capacity copies).
//
// Inputs the supervisor gets here: the robots' measured state (joints, wrench: watchdog, NaN, wrench threshold), the
// cells' commands and, when the inner cell computes them (it is a cells::SsmSampleSource, e.g. ssm_cycle with its
// cells::PeopleSafety: depth + thermal frames → people pipeline → tracker → SsmMonitor), each robot's SSM sample
// (Supervisor::Input::ssm: k, d, S, its stamp — watched for staleness by the supervisor). The perception is not run
// twice: the decorator reads the cell's sample of this step. Not yet: an SsmMonitor owned by this decorator for cells
// that do not compute SSM themselves (demo, box_filling: their scenarios' cameras are not set up for people), and
// PFL samples (a PFL check per human–robot contact, which the runner makes — sim::Simulation::pfl(), summary.json
// "pfl" — but a cell must not see; Supervisor::Input::pfl stays "not present").
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "cellmate/cells/people_safety.hpp"
#include "cellmate/core/result.hpp"
#include "cellmate/hal/cell_interface.hpp"
#include "cellmate/safety/supervisor.hpp"
#include "cellmate/sim/simulation.hpp"

namespace cellmate::app {

class SupervisedCell final : public hal::Cell {
 public:
  /// One supervisor per robot (models, modes and ids in the runner's robot order). Errors: sizes that disagree, a
  /// configuration the supervisor refuses.
  static Result<std::unique_ptr<SupervisedCell>> create(std::unique_ptr<hal::Cell> inner,
                                                        const std::vector<robot::RobotModel>& models,
                                                        const std::vector<hal::CommandMode>& modes,
                                                        std::vector<std::string> robot_ids,
                                                        const safety::SupervisorParams& params = {});

  void start(const hal::CellInputs& in, hal::CellOutputs& out) override;
  void step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept override;
  void perceive(const hal::CellInputs& in, hal::CellOutputs& out) override { inner_->perceive(in, out); }
  /// The inner cell's metrics, then per robot supervisor_<id>_{stops, refused_cycles, limited_cycles, braked_cycles,
  /// time_stopped, time_reduced}.
  std::vector<Metric> metrics() const override;
  bool done() const noexcept override { return inner_->done(); }
  const char* failure() const noexcept override { return inner_->failure(); }

  const safety::Supervisor& supervisor(int robot) const { return supervisors_.at(std::size_t(robot)); }
  /// The verdict of the last step, per robot.
  const safety::Supervisor::Verdict& last_verdict(int robot) const { return verdicts_.at(std::size_t(robot)); }
  hal::Cell& inner() noexcept { return *inner_; }
  /// Set before a step: the operator's acknowledgement (rising edge) for every robot's supervisor.
  void acknowledge(bool on) noexcept { ack_ = on; }

 private:
  SupervisedCell() = default;
  std::unique_ptr<hal::Cell> inner_;
  std::vector<safety::Supervisor> supervisors_;
  std::vector<std::string> ids_;
  std::vector<hal::RobotCommand> scratch_;
  std::vector<safety::Supervisor::Verdict> verdicts_;
  bool ack_ = false;
  const cells::SsmSampleSource* ssm_source_ = nullptr;  ///< the inner cell's SSM samples, when it computes them
};

/// The supervisor's limits a cell type states for itself (`cellmate run --supervisor`): rzeppa_assembly's running TCP
/// ceiling is seed 004's requirement 4 (L114: the TCP never above 0.25 m/s); every other cell the defaults.
safety::SupervisorParams supervisor_params_for(const io::Scenario& scenario);

/// `cell` behind one supervisor per robot of `sim` (its models, command modes and the scenario's robot ids).
Result<std::unique_ptr<hal::Cell>> supervise(std::unique_ptr<hal::Cell> cell, const sim::Simulation& sim,
                                             const safety::SupervisorParams& params = {});

}  // namespace cellmate::app
