// cellmate/planning/clik.hpp — the closed-loop inverse kinematics (CLIK) of seed 004 eq. (2) (§4.2, L151–176) with
// the joint-limit secondary task of eq. (21) (L387–389), and the tracker of §5.3 (L271–275) that turns the way poses
// of eq. (10) into the joint values of eq. (11).
//
// Contract (model/data split, Ruckig-style result codes):
//   ClikModel  immutable: the robot, Λ, ε_t, ε_r, the step, the secondary task and its ranges; make_clik() validates.
//   ClikData   mutable: q (in/out), the kinematics buffer, the last error; make_clik_data() sizes it.
//   clik_step(model, B_T_target, data): evaluates the error at data.q; if ‖t* − t‖ < ε_t and ‖u sin θ‖ < ε_r it
//   returns kReached and leaves q unchanged, else integrates q += Δt·q̇ with
//       q̇ = J⁺ Λ e + (I − J⁺J)(−k_g ∇g),   g(q) = ½ Σ_k ((q_k − q_k,mid) / (q_k,M − q_k,m))²   (eqs. (2), (21))
//   and returns kMoved. A NaN/Inf target or q returns kInvalidInput and leaves q unchanged (the safe command is
//   "hold"); a rank-deficient J (smallest eigenvalue of JJᵀ below singular_threshold) returns kSingular, q
//   unchanged. clik_step allocates nothing, throws nothing, takes no lock (a test counts allocations).
//   track_way_poses(): offline (it fills vectors) — the loop of §5.3 over a sequence of poses.
//
// Choices the seed leaves open:
//  - e = [t* − t; θu of R* Rᵀ] in B (core/se3.hpp pose_error), with the geometric Jacobian in B: eq. (2) writes
//    "p* − p" of a [t, θu] pose; for the rotation this is the usual axis–angle error of the CLIK literature (its
//    [38]). The stop test uses ‖u sin θ‖ as L271 does.
//  - Discrete time: explicit Euler with Δt = dt_s (default the controller's 20 ms, L385). Λ = I6 (L393) is in 1/s.
//  - Sign: eq. (2) prints "+ ∇g" while saying g is minimised (L161, L170); we descend the gradient, −k_g ∇g.
//    The gain k_g is not given; default 10: on the paper's arc k_g = 1 or 2 leave the limits, 5 to 40 keep a
//    0.15 rad margin (docs/rzeppa_identification.md).
//  - J⁺: J is assumed full row rank (L165–167); J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ with λ = pinv_damping (default 0: the exact
//    right pseudo-inverse).
//  - Ranges of eq. (21): "the available range for joint k" (L389); default the model's limits, settable per joint
//    (the assembly narrows the last joint's range by the pivot shifts of eq. (5), see rzeppa_trajectory.hpp).
//  - A step's joint motion is clamped to max_joint_step_rad per joint (scaled uniformly, the direction kept) so
//    that a far first target does not produce a wild step; not in the seed, off with a huge value.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/robot/robot_model.hpp"

namespace cellmate::planning {

struct ClikParams {
  Vec6 gain = Vec6::Ones();              ///< diagonal of Λ, 1/s (seed 004 L393: Λ = I6)
  double dt_s = 0.02;                    ///< integration step (seed 004 L385: Δt = 20 ms)
  double eps_t_m = 0.02;                 ///< ε_t (seed 004 L393)
  double eps_r = 0.005;                  ///< ε_r on ‖u sin θ‖ (seed 004 L393)
  bool joint_limit_task = true;          ///< the secondary task of eq. (21)
  double joint_limit_gain = 10.0;        ///< k_g
  JointVector range_lower, range_upper;  ///< [q_m, q_M] of eq. (21); empty: the model's limits
  double pinv_damping = 0.0;             ///< λ of J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹
  double singular_threshold = 1e-10;     ///< smallest eigenvalue of JJᵀ accepted
  double max_joint_step_rad = 0.05;      ///< per step and joint
};

struct ClikModel {
  const robot::RobotModel* robot = nullptr;
  ClikParams params;
  JointVector mid, inv_range2;  ///< q_mid and 1/(q_M − q_m)² of eq. (21)
};

/// Validates the parameters against the model (the model must outlive the ClikModel).
Result<ClikModel> make_clik(const robot::RobotModel& model, const ClikParams& params);

struct ClikData {
  JointVector q;  ///< in/out
  robot::KinematicsData kin;
  Jacobian J;
  JointVector qd;  ///< last q̇
  Vec6 error = Vec6::Zero();
  double error_t_m = 0.0;  ///< ‖t* − t‖ at the last evaluation
  double error_r = 0.0;    ///< ‖u sin θ‖ at the last evaluation
};
ClikData make_clik_data(const ClikModel& model, const JointVector& q0);

enum class ClikStatus : std::uint8_t { kMoved, kReached, kSingular, kInvalidInput };
const char* to_string(ClikStatus s) noexcept;

ClikStatus clik_step(const ClikModel& model, const Iso3& B_T_target, ClikData& data);

/// ∇g of eq. (21) at q.
JointVector joint_limit_gradient(const ClikModel& model, const JointVector& q);

/// §5.3: start at q_start, drive to poses[0], then to each pose in turn, moving on as soon as it is reached.
struct TrackedPath {
  bool ok = false;
  std::string reason;          ///< why not ok (pose index, status)
  std::vector<JointVector> q;  ///< eq. (11): one joint vector per reached way pose
  int iterations = 0;          ///< clik_step calls that moved
  double max_error_t_m = 0.0;  ///< over all iterations after poses[0] is reached
  double max_error_r = 0.0;
  double min_limit_margin_rad = 0.0;  ///< min over the iterations after poses[0] is reached and the joints of the
                                      ///< distance to the model's limits (negative: a limit was crossed)
  int worst_joint = -1;               ///< the joint of min_limit_margin_rad
};
TrackedPath track_way_poses(const ClikModel& model, const JointVector& q_start, const std::vector<Iso3>& poses,
                            int max_iterations_per_pose = 5000);

/// "First, we position the robot in the initial pose" (L271): CLIK from each start in turn to `target`; returns the
/// reached q whose smallest distance to the model's limits is largest among the runs that stayed within the limits
/// all the way, or kNoSolution. Offline.
Result<JointVector> reach_pose(const ClikModel& model, const Iso3& target, const std::vector<JointVector>& starts,
                               int max_iterations = 5000);

}  // namespace cellmate::planning
