// cellmate/ik/solve_all.hpp — "all the IK solutions of this pose", whichever robot: the analytic all-solution solver
// where one exists (the Gen3 lite, seed 003 §4), else the numeric multi-start collection (issue 6).
//
// Why one entry point: the CLI (`cellmate ik`) and the posture selection of seed 003 §5–§7 want every posture and
// should not care which method found them; `solver` says which one did (analytic = complete, numeric = what the
// random starts found).
#pragma once

#include <vector>

#include "cellmate/core/types.hpp"
#include "cellmate/ik/numeric_ik.hpp"
#include "cellmate/robot/robot_model.hpp"

namespace cellmate::ik {

struct AllSolutions {
  const char* solver = "";  ///< "gen3_lite_analytic" or "numeric_multistart" (static string)
  std::vector<IkSolution> solutions;
};

/// gen3_lite (any model validate_gen3_lite_model() accepts) → "gen3_lite_analytic", solutions ordered by q1;
/// any other model → solve_ik_multistart ("numeric_multistart", default NumericIkParams), sorted by distance from
/// q_seed. kInvalidInput for a non-finite pose or a q_seed of the wrong size.
IkResult solve_all(const robot::RobotModel& model, const Iso3& world_T_tool, const JointVector& q_seed,
                   AllSolutions& out);

}  // namespace cellmate::ik
