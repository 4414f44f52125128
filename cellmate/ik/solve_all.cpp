// cellmate/ik/solve_all.cpp — see solve_all.hpp.
#include "cellmate/ik/solve_all.hpp"

#include "cellmate/ik/gen3_lite_ik.hpp"

namespace cellmate::ik {

IkResult solve_all(const robot::RobotModel& model, const Iso3& world_T_tool, const JointVector& q_seed,
                   AllSolutions& out) {
  out.solutions.clear();
  if (q_seed.size() != model.dof() || !q_seed.allFinite()) {
    out.solver = "";
    return IkResult::kInvalidInput;
  }
  if (validate_gen3_lite_model(model) == nullptr) {
    out.solver = "gen3_lite_analytic";
    return solve_gen3_lite(model, world_T_tool, Gen3LiteIkParams{}, out.solutions);
  }
  out.solver = "numeric_multistart";
  return solve_ik_multistart(model, world_T_tool, q_seed, NumericIkParams{}, out.solutions);
}

}  // namespace cellmate::ik
