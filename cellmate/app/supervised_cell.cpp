// cellmate/app/supervised_cell.cpp — see supervised_cell.hpp.
#include "cellmate/app/supervised_cell.hpp"

#include <algorithm>
#include <utility>

namespace cellmate::app {

Result<std::unique_ptr<SupervisedCell>> SupervisedCell::create(std::unique_ptr<hal::Cell> inner,
                                                               const std::vector<robot::RobotModel>& models,
                                                               const std::vector<hal::CommandMode>& modes,
                                                               std::vector<std::string> robot_ids,
                                                               const safety::SupervisorParams& params) {
  if (!inner) return make_error(ErrorCode::kInvalidArgument, "supervised cell: no cell");
  if (models.size() != modes.size() || models.size() != robot_ids.size())
    return make_error(ErrorCode::kInvalidArgument, "supervised cell: models, modes and robot ids differ in number");
  std::unique_ptr<SupervisedCell> c(new SupervisedCell());
  c->inner_ = std::move(inner);
  c->ssm_source_ = dynamic_cast<const cells::SsmSampleSource*>(c->inner_.get());
  for (std::size_t r = 0; r < models.size(); ++r) {
    Result<safety::Supervisor> s = safety::Supervisor::create(params, models[r], modes[r]);
    if (!s) return make_error(s.error().code, "robot " + robot_ids[r] + ": " + s.error().message);
    c->supervisors_.push_back(std::move(*s));
  }
  c->ids_ = std::move(robot_ids);
  c->scratch_.resize(models.size());
  c->verdicts_.resize(models.size());
  for (std::size_t r = 0; r < models.size(); ++r) {
    c->scratch_[r].tau = JointVector::Zero(models[r].dof());
    c->scratch_[r].q_d = JointVector::Zero(models[r].dof());
  }
  return c;
}

void SupervisedCell::start(const hal::CellInputs& in, hal::CellOutputs& out) { inner_->start(in, out); }

void SupervisedCell::step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept {
  inner_->step(in, out);
  const std::size_t n = std::min({supervisors_.size(), out.commands.size(), in.robots.size()});
  safety::Supervisor::Input sin;
  sin.time_s = in.time_s;
  sin.acknowledge = ack_;
  for (std::size_t r = 0; r < n; ++r) {
    sin.ssm = safety::SsmSample{};
    if (ssm_source_) (void)ssm_source_->ssm_sample(int(r), sin.ssm);
    verdicts_[r] = supervisors_[r].filter(sin, in.robots[r], out.commands[r], in.period_s, scratch_[r]);
    out.commands[r] = scratch_[r];  // fixed-capacity vectors: a copy, no allocation
  }
  for (std::size_t r = 0; r < n; ++r) supervisors_[r].drain(out, ids_[r].c_str());
}

std::vector<hal::Cell::Metric> SupervisedCell::metrics() const {
  std::vector<Metric> m = inner_->metrics();
  for (std::size_t r = 0; r < supervisors_.size(); ++r) {
    const safety::Supervisor::Counters& c = supervisors_[r].counters();
    const std::string p = "supervisor_" + ids_[r] + "_";
    m.push_back({p + "stops", double(c.stops), ""});
    m.push_back({p + "refused_cycles", double(c.refused), ""});
    m.push_back({p + "limited_cycles", double(c.limited), ""});
    m.push_back({p + "braked_cycles", double(c.braked), ""});
    m.push_back({p + "time_stopped", c.time_stopped_s, "s"});
    m.push_back({p + "time_reduced", c.time_reduced_s, "s"});
  }
  return m;
}

safety::SupervisorParams supervisor_params_for(const io::Scenario& scenario) {
  safety::SupervisorParams p;
  if (scenario.cell == io::CellType::kRzeppaAssembly) p.running_tcp_speed_m_per_s = 0.25;  // seed 004 L114
  return p;
}

Result<std::unique_ptr<hal::Cell>> supervise(std::unique_ptr<hal::Cell> cell, const sim::Simulation& sim,
                                             const safety::SupervisorParams& params) {
  std::vector<std::string> ids;
  for (const io::RobotSpec& r : sim.scenario().robots) ids.push_back(r.id);
  auto made = SupervisedCell::create(std::move(cell), sim.robot_models(), sim.command_modes(), std::move(ids), params);
  if (!made) return made.error();
  return std::unique_ptr<hal::Cell>(std::move(*made));
}

}  // namespace cellmate::app
