// Uses the installed cellmate: a built-in robot (FK, mass matrix), every analytic IK solution of the Gen3 lite
// (ik), a quintic point-to-point motion (planning) tracked by the Cartesian impedance controller (control).
// Exit 0 when each part gives what it should: IK postures that reproduce the pose, a finite torque command.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <cellmate/control/cartesian_impedance.hpp>
#include <cellmate/ik/gen3_lite_ik.hpp>
#include <cellmate/planning/point_to_point.hpp>
#include <cellmate/robot/builtin.hpp>
#include <cellmate/robot/dynamics.hpp>
#include <cellmate/robot/kinematics.hpp>

using namespace cellmate;

int main() {
  const auto panda = robot::builtin_robot("panda");
  const auto gen3 = robot::builtin_robot("gen3_lite");
  for (const auto* r : {&panda, &gen3})
    if (!*r) {
      std::fprintf(stderr, "consumer: %s\n", r->error().message.c_str());
      return 1;
    }
  const JointVector q0 = JointVector::Zero(panda->dof());
  const Iso3 tool = robot::tool_pose(*panda, q0);
  const JointMatrix m = robot::mass_matrix(*panda, q0);
  std::printf("consumer: %s tool at %.3f %.3f %.3f, M(0,0) = %.4f kg m^2\n", panda->name().c_str(),
              tool.translation().x(), tool.translation().y(), tool.translation().z(), m(0, 0));

  // ik: every posture of the Gen3 lite for the pose of a known q; each one's FK must give the pose back.
  const ik::Gen3LiteIk solver(*gen3);
  const JointVector q_known = JointVector::Constant(gen3->dof(), 0.4);
  const Iso3 target = robot::tool_pose(*gen3, q_known);
  std::vector<ik::IkSolution> solutions;
  solutions.reserve(16);
  const ik::IkResult ik_result = solver.solve(target, {}, solutions);
  double worst_m = 0.0;
  for (const ik::IkSolution& s : solutions)
    worst_m = std::max(worst_m, (robot::tool_pose(*gen3, s.q).translation() - target.translation()).norm());
  std::printf("consumer: gen3_lite IK %s, %zu postures, worst FK position error %.1e m\n", ik::to_string(ik_result),
              solutions.size(), worst_m);

  // planning + control: 5 cm along x in 1 ms steps; the robot is held at q (no simulator here).
  JointVector q(7);
  q << 0.0, -0.3, 0.0, -2.0, 0.0, 1.7, 0.8;
  const Iso3 start = robot::tool_pose(*panda, q);
  Iso3 goal = start;
  goal.translation().x() += 0.05;
  planning::PointToPoint motion;
  if (const Status st = motion.start(start, goal, 0.0); !st) {
    std::fprintf(stderr, "consumer: %s\n", st.error().message.c_str());
    return 1;
  }
  control::CartesianImpedance controller(*panda);
  control::CartesianImpedance::Input in;
  in.q = q;
  in.dq = JointVector::Zero(7);
  control::CartesianImpedance::Output out;
  planning::MotionReference ref;
  const int steps = int(std::ceil(motion.duration() / in.dt));
  for (int k = 0; k <= steps; ++k) {
    motion.step(k * in.dt, ref);
    in.desired_pose = ref.pose;
    in.desired_twist = ref.twist;
    controller.step(in, out);
  }
  std::printf("consumer: %.3f s motion %s, impedance %s, |tau| = %.2f N m\n", motion.duration(),
              planning::to_string(ref.outcome), control::to_string(out.status), out.tau.norm());

  const bool ok = ik_result == ik::IkResult::kOk && !solutions.empty() && worst_m < 1e-8 &&
                  ref.outcome == planning::MotionOutcome::kReached && out.status == control::ControlStatus::kOk &&
                  std::isfinite(out.tau.norm());
  return ok ? 0 : 1;
}
