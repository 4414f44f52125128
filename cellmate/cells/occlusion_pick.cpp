// cellmate/cells/occlusion_pick.cpp — see occlusion_pick.hpp.
#include "cellmate/cells/occlusion_pick.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "cellmate/core/angles.hpp"
#include "cellmate/core/geometry.hpp"
#include "cellmate/ik/numeric_ik.hpp"
#include "cellmate/robot/dynamics.hpp"
#include "cellmate/robot/kinematics.hpp"

namespace cellmate::cells {
namespace {

using Phase = OcclusionPickCell::Phase;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The model as simulated plus capsules around the simulator's gripper (cellmate/sim/cell_world.hpp: palm
// 0.04 × 0.18 × 0.05 m on the flange, fingers to 0.111 m), so that occlusion and collision checks see it; the
// tool becomes the pad centre. The kinematics are unchanged (rebuilt joint by joint through the public Builder).
Result<robot::RobotModel> with_gripper(const robot::RobotModel& m, const Iso3& flange_T_tcp) {
  robot::RobotModel::Builder b(m.name());
  b.source(m.source());
  b.base_link(m.link(0));
  for (int j = 0; j < m.dof(); ++j) {
    robot::Link l = m.link(j + 1);
    if (j + 1 == m.dof()) {
      const Iso3& T = m.tool();  // the flange (gripper mount) in the last link's frame
      l.collision.push_back(robot::CollisionShape::capsule(T * Vec3(0, -0.07, 0.025), T * Vec3(0, 0.07, 0.025), 0.03));
      for (const double y : {-0.035, 0.035})
        l.collision.push_back(robot::CollisionShape::capsule(T * Vec3(0, y, 0.06), T * Vec3(0, y, 0.10), 0.012));
    }
    b.add_joint(m.joint(j), l);
  }
  b.base(m.base());
  b.tool(m.tool() * flange_T_tcp);
  b.gravity(m.gravity());
  return b.build();
}

robot::Inertial in_last_link(const robot::RobotModel& m, const robot::Inertial& flange_payload) {
  robot::Inertial p = flange_payload;
  p.com = m.tool() * flange_payload.com;
  p.inertia = m.tool().linear() * flange_payload.inertia * m.tool().linear().transpose();
  return p;
}

// Camera pose looking from `eye` at `at`, optical z along the view, image x turned by `roll` about it.
Iso3 look_at(const Vec3& eye, const Vec3& at, double roll) {
  const Vec3 z = (at - eye).normalized();
  Vec3 x = z.cross(Vec3::UnitZ());
  if (x.norm() < 1e-6) x = Vec3::UnitX();
  x.normalize();
  const Vec3 y = z.cross(x);
  Mat3 R;
  R << x, y, z;
  Iso3 T = Iso3::Identity();
  T.linear() = R * AngleAxis(roll, Vec3::UnitZ()).toRotationMatrix();
  T.translation() = eye;
  return T;
}

// Smallest clearance (m, capsule surface to segment; < 0: the segment passes through a capsule) between the
// model's link capsules (links 1…n) at q and the segments. Allocation-free.
double clearance(const robot::RobotModel& m, const JointVector& q, const occ::Segment* lines, int n_lines,
                 double* axis_distance) {
  robot::KinematicsData kd;
  robot::forward_kinematics(m, q, kd);
  double c = kInf, a = kInf;
  for (int k = 1; k < m.num_links(); ++k)
    for (const robot::CollisionShape& s : m.link(k).collision) {
      const Vec3 p0 = kd.world_T_link[std::size_t(k)] * s.p0, p1 = kd.world_T_link[std::size_t(k)] * s.p1;
      for (int l = 0; l < n_lines; ++l) {
        const double d = segment_distance(p0, p1, lines[l].a, lines[l].b).distance;
        a = std::min(a, d);
        c = std::min(c, d - s.radius);
      }
    }
  if (axis_distance) *axis_distance = a;
  return c;
}

// The IK branch of posture q0 followed while the tool pose `from` rises by `rise` (m, world z), for the pre-grasp
// (issue 6 §4). Continuation with the analytic all-solution IK (seed 003 §4): steps of ≤ 1 cm, at each step the
// solution within the joint limits nearest (max |Δq_j|) the previous posture, accepted when no joint moves more
// than kBranchRate · step; otherwise the step is halved, down to 1.25 mm. A branch that still jumps there, or
// leaves the limits, is lost (a joint limit, a singularity, or two branches merging). Why a rate and not a fixed
// jump bound (the former rule: numeric IK seeded at the grasp, reject a jump > 0.6 rad): a continuous branch moves
// in proportion to the step, a jump to another branch does not shrink with it.
// `path` gets q0 and every accepted posture (the last one is the pre-grasp).
constexpr double kBranchStep = 0.01, kBranchMinStep = 0.00125;  // m
constexpr double kBranchRate = 15.0;                            // rad per m of rise, per joint (0.15 rad / cm)
bool follow_branch(const robot::RobotModel& ik_model, const Iso3& from, double rise, const JointVector& q0,
                   std::vector<JointVector>& path) {
  path.assign(1, q0);
  ik::AllSolutions all;
  double z = 0, h = kBranchStep;
  while (z < rise - 1e-12) {
    const double dz = std::min(h, rise - z);
    Iso3 T = from;
    T.translation().z() += z + dz;
    ik::solve_all(ik_model, T, path.back(), all);
    double best = kInf;
    int bi = -1;
    for (std::size_t i = 0; i < all.solutions.size(); ++i) {
      if (!all.solutions[i].within_limits) continue;
      const double d = (all.solutions[i].q - path.back()).cwiseAbs().maxCoeff();
      if (d < best) best = d, bi = int(i);
    }
    if (bi >= 0 && best <= kBranchRate * dz) {
      path.push_back(all.solutions[std::size_t(bi)].q);
      z += dz;
      h = kBranchStep;
    } else if (dz <= kBranchMinStep + 1e-12) {
      return false;
    } else {
      h = 0.5 * dz;
    }
  }
  return true;
}

// Largest horizontal distance (m) of the tool from the vertical through the tool at `a`, along the joint-space
// line a → b (the executed descent and lift), 20 samples.
double joint_line_deviation(const robot::RobotModel& m, const JointVector& a, const JointVector& b) {
  const Vec3 p0 = robot::tool_pose(m, a).translation();
  double dev = 0;
  for (int k = 1; k <= 20; ++k) {
    const Vec3 p = robot::tool_pose(m, a + (b - a) * (k / 20.0)).translation();
    dev = std::max(dev, std::hypot(p.x() - p0.x(), p.y() - p0.y()));
  }
  return dev;
}

}  // namespace

const char* OcclusionPickCell::to_string(Phase p) noexcept {
  switch (p) {
    case Phase::kCameraMove:
      return "camera to view";
    case Phase::kDetect:
      return "detect target";
    case Phase::kApproach:
      return "approach";
    case Phase::kDescend:
      return "descend";
    case Phase::kGrasp:
      return "grasp";
    case Phase::kLift:
      return "lift";
    case Phase::kToDrop:
      return "to drop point";
    case Phase::kRelease:
      return "release";
    case Phase::kRetreat:
      return "retreat";
    case Phase::kClearView:
      return "clear the view";
    case Phase::kDone:
      return "done";
    case Phase::kFailed:
      return "failed";
  }
  return "?";
}

// --- construction ------------------------------------------------------------------------------------------------

Result<std::unique_ptr<OcclusionPickCell>> OcclusionPickCell::create(const robot::RobotModel& worker,
                                                                     const robot::RobotModel& camera_arm,
                                                                     const OcclusionPickParams& p) {
  if (p.camera_views.empty()) return make_error(ErrorCode::kInvalidArgument, "occlusion_pick: no camera_views");
  if (!(p.d_th_m > 0)) return make_error(ErrorCode::kInvalidArgument, "occlusion_pick: d_th must be > 0");
  if (!(p.speed_scale > 0 && p.speed_scale <= 1))
    return make_error(ErrorCode::kInvalidArgument, "occlusion_pick: speed_scale must be in (0, 1]");
  if (!(p.cube_size_m > 0) || !(p.servo_kp > 0))
    return make_error(ErrorCode::kInvalidArgument, "occlusion_pick: cube_size and servo_kp must be > 0");
  if (p.max_camera_views < 1)
    return make_error(ErrorCode::kInvalidArgument, "occlusion_pick: max_camera_views must be >= 1");
  if (!(p.stop_decel_rad_s2 > 0) || !(p.monitor_stop_distance_m >= 0) || !(p.replan_wait_s >= 0) ||
      p.max_operator_replans < 0)
    return make_error(ErrorCode::kInvalidArgument,
                      "occlusion_pick: stop_decel must be > 0, monitor_stop_distance, replan_wait and "
                      "max_operator_replans >= 0");
  if (!(p.table_size.minCoeff() > 0))
    return make_error(ErrorCode::kInvalidArgument, "occlusion_pick: the table's size must be > 0");
  auto g = with_gripper(worker, p.flange_T_tcp);
  if (!g) return g.error();
  perception::AprilTagParams tp;
  tp.tag_size_m = p.tag_size_m;
  auto det = perception::AprilTagDetector::create(tp);
  if (!det) return det.error();
  // The safety layer: both arms' capsules (the worker's with the gripper) ↔ the operator's arms as cylinders of
  // operator_arm_radius_m (shoulder–elbow, elbow–wrist + hand_length_m), as the planner sees them.
  safety::SeparationParams sp;
  sp.body.upper_arm_radius_m = sp.body.forearm_radius_m = p.operator_arm_radius_m;
  sp.body.hand_length_m = p.hand_length_m;
  sp.body.torso = sp.body.head = false;
  std::vector<safety::MonitoredRobot> arms;
  arms.push_back({*g, {}});
  arms.push_back({camera_arm, {}});
  auto sep = safety::SeparationMonitor::create(sp, std::move(arms));
  if (!sep) return make_error(ErrorCode::kInvalidArgument, "occlusion_pick: " + sep.error().message);
  safety::GraspMonitorParams gp;
  gp.max_width_change_m = p.grasp_slip_width_m;
  auto grasp = safety::GraspMonitor::create(gp);
  if (!grasp) return make_error(ErrorCode::kInvalidArgument, "occlusion_pick: " + grasp.error().message);
  return std::unique_ptr<OcclusionPickCell>(
      new OcclusionPickCell(*g, camera_arm, p, std::move(*det), std::move(*sep), *grasp));
}

OcclusionPickCell::OcclusionPickCell(const robot::RobotModel& worker, const robot::RobotModel& camera_arm,
                                     const OcclusionPickParams& p, perception::AprilTagDetector det,
                                     safety::SeparationMonitor separation, safety::GraspMonitor grasp_monitor)
    : worker_(worker),
      worker_ik_(worker.with_tool(Iso3::Identity())),
      worker_dyn_(worker),
      camera_arm_(camera_arm),
      p_(p),
      detector_(std::move(det)),
      separation_(std::move(separation)),
      grasp_monitor_(grasp_monitor) {
  // The IK's end effector is the model's own flange frame: worker_ (tool = flange · flange_T_tcp) minus the pad
  // offset. worker_ik_ is that flange model: its tool = the original tool.
  worker_ik_ = worker.with_tool(worker.tool() * p.flange_T_tcp.inverse());
  worker_dyn_ = worker.with_payload(in_last_link(worker_ik_, p.payload));
  margin_now_ = p.planning_margin_m;
}

Iso3 OcclusionPickCell::world_T_camera(const JointVector& q_cam) const {
  robot::KinematicsData kd;
  robot::forward_kinematics(camera_arm_, q_cam, kd);
  return kd.world_T_link[std::size_t(camera_arm_.dof())] * p_.link_T_camera;
}

void OcclusionPickCell::start(const hal::CellInputs& in, hal::CellOutputs& out) {
  out.commands.resize(in.robots.size());
  out.telemetry.robots.resize(in.robots.size());
  for (std::size_t r = 0; r < in.robots.size(); ++r) {
    hal::RobotCommand& c = out.commands[r];
    c.mode = hal::CommandMode::kPosition;
    c.q_d = in.robots[r].q;
    c.tau = JointVector::Zero(in.robots[r].q.size());
  }
  out.commands[std::size_t(p_.worker)].gripper_width_m = gripper_cmd_ = p_.gripper_open_m;
  for (std::size_t i = 0; i < in.images.size(); ++i)
    if (in.images[i].sensor_id == p_.camera_sensor) camera_slot_ = int(i);
  q_worker_ref_ = in.robots[std::size_t(p_.worker)].q;
  q_home_ = q_worker_ref_;
  q_cam_ref_ = in.robots[std::size_t(p_.camera_arm)].q;
  dq_worker_ref_ = JointVector::Zero(q_worker_ref_.size());
  dq_cam_ref_ = JointVector::Zero(q_cam_ref_.size());
  scratch_dq_ = dq_worker_ref_;
  worker_traj_.reserve();
  camera_traj_.reserve();
  planned_.reserve();
  // The configured views' camera arm postures, each nearest the previous one.
  JointVector prev = q_cam_ref_;
  for (const auto& [eye, at] : p_.camera_views) {
    CameraView v;
    v.eye = eye, v.at = at;
    v.q = camera_posture(eye, at, prev);
    v.ik_done = true;
    views_.push_back(v);
    if (v.q.size() > 0) prev = v.q;
  }
  int first = -1;
  for (std::size_t v = 0; v < views_.size() && first < 0; ++v)
    if (views_[v].q.size() == 0)
      out.emit(hal::EventKind::kInfo, "camera view %zu unreachable by the camera arm: skipped", v);
    else if (plan_camera_move(in, int(v), out))
      first = int(v);
  if (first >= 0) {
    start_camera_view(first, in.time_s, out);
  } else {
    fail_reason_ = "no configured camera view reachable (block 2)";
    enter(Phase::kFailed, in.time_s, out);
  }
  out.task_state = to_string(phase_);
}

JointVector OcclusionPickCell::camera_posture(const Vec3& eye, const Vec3& at, const JointVector& prev) const {
  // IK of the last link's pose for the optical frame looking at the point, over 8 rolls about the optical axis
  // (the view does not fix it); the posture nearest prev.
  const robot::RobotModel cam_flange = camera_arm_.with_tool(Iso3::Identity());
  ik::NumericIkParams ikp;
  ikp.starts = 16;
  JointVector best = JointVector::Zero(0);
  double best_d = kInf;
  for (int r = 0; r < 8; ++r) {
    const Iso3 target = look_at(eye, at, r * M_PI / 4) * p_.link_T_camera.inverse();
    std::vector<ik::IkSolution> sols;
    ik::solve_ik_multistart(cam_flange, target, prev, ikp, sols);
    for (const ik::IkSolution& s : sols) {
      if (!s.within_limits) continue;
      const double d = (s.q - prev).cwiseAbs().maxCoeff();
      if (d < best_d) best_d = d, best = s.q;
    }
  }
  return best;
}

void OcclusionPickCell::enter(Phase ph, double t, hal::CellOutputs& out) noexcept {
  phase_ = ph;
  phase_t0_ = t;
  if (ph == Phase::kFailed) {
    measuring_ = false;
    done_t_ = t;
    out.emit(hal::EventKind::kTaskState, "occlusion_pick failed: %s", fail_reason_);
  }
  if (ph == Phase::kDone) {
    measuring_ = false;
    done_t_ = t;
  }
}

void OcclusionPickCell::start_camera_view(int v, double t, hal::CellOutputs& out) noexcept {
  view_ = v;
  ++views_tried_;
  CameraView& cv = views_[std::size_t(v)];
  cv.tried = true;
  std::swap(camera_traj_, planned_camera_);  // planned by plan_camera_move(): a swap, no allocation
  camera_traj_.t0 = t;
  out.emit(hal::EventKind::kTaskState, "camera arm to view %d%s, eye (%.2f, %.2f, %.2f) (%.1f s)", v,
           cv.derived ? " (derived)" : "", cv.eye.x(), cv.eye.y(), cv.eye.z(), camera_traj_.duration());
  enter(Phase::kCameraMove, t, out);
}

// --- block 2: the next camera view (not real-time) ---------------------------------------------------------------

double OcclusionPickCell::corridor_clearance(const Vec3& eye) const noexcept {
  // Where any top-down grasp posture's links are: above the target (pad, fingers, wrist) and from there towards
  // the worker's shoulder. A sight line far from both is one the arm can leave free (seed 003 §5, eq. (21)'s
  // distance, applied to the corridor instead of one posture's links). The camera arm reaching to the eye must
  // keep out of it too (it is an obstacle of the worker's planner): its shoulder → eye segment counts alike.
  robot::KinematicsData kw, kc;
  robot::forward_kinematics(worker_, q_worker_ref_, kw);
  robot::forward_kinematics(camera_arm_, q_cam_ref_, kc);
  const Vec3 top = target_centre_ + Vec3(0, 0, p_.view_corridor_height_m);
  const Vec3 shoulder = kw.world_T_link[1].translation(), cam_shoulder = kc.world_T_link[1].translation();
  double c = std::min(segment_distance(cam_shoulder, eye, target_centre_, top).distance,
                      segment_distance(cam_shoulder, eye, top, shoulder).distance);
  for (const Vec3& o : other_centres_)
    c = std::min(
        {c, segment_distance(eye, o, target_centre_, top).distance, segment_distance(eye, o, top, shoulder).distance});
  return c;
}

int OcclusionPickCell::next_view(const hal::CellInputs& in, hal::CellOutputs& out) {
  (void)in;
  if (views_tried_ >= p_.max_camera_views) return -1;
  const auto near_tried = [&](const Vec3& eye) {
    for (const CameraView& v : views_)
      if (v.tried && (v.eye - eye).norm() < 0.05) return true;
    return false;
  };
  // Every tag seen no more obliquely than min_view_elevation_rad (the elevation of the eye above the tag plane).
  const auto steep_enough = [&](const Vec3& eye) {
    bool ok = true;
    for (const Vec3& o : other_centres_)
      ok = ok && std::atan2(eye.z() - o.z(), std::hypot(eye.x() - o.x(), eye.y() - o.y())) >= p_.min_view_elevation_rad;
    return ok && std::atan2(eye.z() - target_centre_.z(),
                            std::hypot(eye.x() - target_centre_.x(), eye.y() - target_centre_.y())) >=
                     p_.min_view_elevation_rad;
  };
  std::vector<std::pair<double, int>> ranked;  // (−clearance, view): best first
  // The baseline (§9's bare-bones set-up has no view selection) keeps the configured order.
  if (p_.method == OcclusionMethod::kAllSolutions && have_geometry_ && !other_centres_.empty()) {
    // Derived candidates on rings around the objects' centroid, at the configured views' mean eye height and
    // below it (a lower eye keeps the camera arm's wrist within reach).
    Vec3 c = target_centre_;
    for (const Vec3& o : other_centres_) c += o;
    c /= double(other_centres_.size() + 1);
    double h = 0;
    for (const auto& ea : p_.camera_views) h += ea.first.z();
    h /= double(p_.camera_views.size());
    for (double dh : p_.view_height_offsets_m)
      for (double r : p_.view_ring_radii_m)
        for (int k = 0; k < p_.view_ring_azimuths; ++k) {
          const double phi = 2 * M_PI * k / p_.view_ring_azimuths;
          const Vec3 eye(c.x() + r * std::cos(phi), c.y() + r * std::sin(phi), h + dh);
          if (!steep_enough(eye)) continue;
          if (near_tried(eye)) continue;
          bool known = false;
          for (const CameraView& v : views_) known = known || (v.derived && (v.eye - eye).norm() < 1e-9);
          if (known) continue;
          CameraView v;
          v.eye = eye, v.at = c, v.derived = true;
          views_.push_back(v);
        }
    // Rank by clearance rounded down to 1 cm, then the eye nearest the current one first (a shorter camera move).
    const Vec3 here = views_[std::size_t(view_)].eye;
    for (std::size_t i = 0; i < views_.size(); ++i)
      if (!views_[i].tried && !near_tried(views_[i].eye))
        ranked.emplace_back(-corridor_clearance(views_[i].eye), int(i));
    const auto key = [&](const std::pair<double, int>& r) {
      return std::pair(std::floor(-r.first / 0.01), -(views_[std::size_t(r.second)].eye - here).norm());
    };
    std::stable_sort(ranked.begin(), ranked.end(), [&](const auto& a, const auto& b) { return key(a) > key(b); });
  } else {  // nothing localised yet: the configured order
    for (std::size_t i = 0; i < views_.size(); ++i)
      if (!views_[i].tried) ranked.emplace_back(0.0, int(i));
  }
  // The camera arm's reach from its shoulder (frame 1 origin): the sum of its links' origin-to-origin lengths.
  robot::KinematicsData kc;
  robot::forward_kinematics(camera_arm_, JointVector::Zero(camera_arm_.dof()), kc);
  const Vec3 cam_shoulder = kc.world_T_link[1].translation();
  double cam_reach = 0;
  for (int k = 1; k < camera_arm_.dof(); ++k)
    cam_reach +=
        (kc.world_T_link[std::size_t(k + 1)].translation() - kc.world_T_link[std::size_t(k)].translation()).norm();
  constexpr int kMaxMoveAttempts = 6;
  int move_attempts = 0;
  for (const auto& [neg_clear, i] : ranked) {
    CameraView& v = views_[std::size_t(i)];
    if (!v.ik_done && (v.eye - cam_shoulder).norm() > cam_reach) {  // beyond the chain's length: no IK needed
      v.ik_done = true;
      v.q.resize(0);
    }
    if (!v.ik_done) {
      v.q = camera_posture(v.eye, v.at, q_cam_ref_);
      v.ik_done = true;
    }
    if (v.q.size() == 0) continue;  // the camera arm cannot reach it
    // No collision-free move there now (the worker arm or the operator in the way): the next candidate. Each
    // failure costs the planner's time limit, so only a few are tried per call.
    if (!plan_camera_move(in, i, out)) {
      if (++move_attempts >= kMaxMoveAttempts) return -1;
      continue;
    }
    if (have_geometry_)
      out.emit(hal::EventKind::kInfo, "block 2: view %d ranked by sight-line clearance %.3f m from the grasp corridor",
               i, -neg_clear);
    return i;
  }
  return -1;
}

bool OcclusionPickCell::plan_camera_move(const hal::CellInputs& in, int view, hal::CellOutputs& out) {
  // The camera arm moves among the worker arm (held still while the camera moves) and, for ours, the operator
  // (§6's cylinders, as tracked now: the operator may move during the ~1–2 s move; the seed's planner has the same
  // snapshot). The baseline (§9, no obstacle detection) sees the table and the worker only.
  const CameraView& v = views_[std::size_t(view)];
  jplan::PlanningScene scene;
  add_table_and_operator(in, p_.method == OcclusionMethod::kAllSolutions, scene);
  scene.robots.push_back({&worker_, q_worker_ref_});
  jplan::PlannerParams pp;
  pp.seed = p_.seed + 100 + std::uint64_t(views_tried_);
  pp.margin_m = margin_now_;
  std::vector<jplan::PlannedPath> paths;
  jplan::PlannedPath best;
  const JointVector goal[1] = {v.q};
  const jplan::PlanResult r = jplan::plan_to_goals(camera_arm_, scene, q_cam_ref_, goal, pp, paths, best);
  if (r != jplan::PlanResult::kOk) {
    ++camera_move_failures_;
    const std::string why = !best.blocked_by.empty() ? best.blocked_by : paths.empty() ? "" : paths[0].blocked_by;
    out.emit(hal::EventKind::kInfo, "camera view %d: no collision-free camera arm move (%s%s%s)", view,
             jplan::to_string(r), why.empty() ? "" : ", ", why.c_str());
    return false;
  }
  ++camera_moves_planned_;
  planned_camera_.set(best.waypoints, camera_arm_.velocity_limits(), p_.speed_scale, 0.0);  // t0: when taken
  return true;
}

// --- planning (blocks 3-6): not real-time ----------------------------------------------------------------------

void OcclusionPickCell::add_table_and_operator(const hal::CellInputs& in, bool with_operator,
                                               jplan::PlanningScene& scene) const {
  jplan::Obstacle table;
  table.kind = jplan::Obstacle::Kind::kBox;
  table.pose = p_.table_pose;
  table.size = p_.table_size;
  table.name = "table";
  scene.obstacles.push_back(table);
  if (with_operator) add_operator(in, scene);
}

void OcclusionPickCell::add_operator(const hal::CellInputs& in, jplan::PlanningScene& scene) const {
  // Block 5: the operator's arms from the tracked skeleton as cylinders (shoulder–elbow, elbow–wrist + hand).
  const hal::TrackedHuman& h = in.human;
  if (!h.valid) return;
  for (int s = 0; s < 2; ++s) {
    const char* side = s == 0 ? "left" : "right";
    char name[48];
    std::snprintf(name, sizeof name, "operator_upper_arm_%s", side);
    scene.add_limb(h.shoulder[s], h.elbow[s], p_.operator_arm_radius_m, name);
    const Vec3 dir = (h.wrist[s] - h.elbow[s]).normalized();
    std::snprintf(name, sizeof name, "operator_forearm_%s", side);
    scene.add_limb(h.elbow[s], h.wrist[s] + p_.hand_length_m * dir, p_.operator_arm_radius_m, name);
  }
}

void OcclusionPickCell::build_scene(const hal::CellInputs& in, bool with_virtual, jplan::PlanningScene& scene) const {
  // The baseline (§9): no virtual obstacles, no operator.
  add_table_and_operator(in, with_virtual, scene);
  scene.robots.push_back({&camera_arm_, in.robots[std::size_t(p_.camera_arm)].q});
  if (!with_virtual) return;
  // §7: the lines of sight to the other objects as pyramids (apex at the camera).
  const double h2 = 0.5 * p_.cube_size_m;
  for (std::size_t i = 0; i < other_centres_.size(); ++i) {
    const Vec3& c = other_centres_[i];
    const Vec3 outline[4] = {c + Vec3(-h2, -h2, 0), c + Vec3(h2, -h2, 0), c + Vec3(h2, h2, 0), c + Vec3(-h2, h2, 0)};
    scene.add_sight_pyramid(camera_eye_, outline, "sight_" + std::to_string(i));
  }
}

bool OcclusionPickCell::plan_place(const hal::CellInputs& in, hal::CellOutputs& out, bool line_fallback) {
  // The place motion is planned like the pick's (ours: with the sight pyramids and the operator; the baseline:
  // table and camera arm only), from the held pre-grasp posture to the drop posture found at planning time.
  jplan::PlanningScene scene;
  build_scene(in, p_.method == OcclusionMethod::kAllSolutions, scene);
  jplan::PlannerParams pp;
  pp.seed = p_.seed + 1;
  pp.margin_m = margin_now_;
  std::vector<jplan::PlannedPath> paths;
  jplan::PlannedPath best;
  const JointVector goal[1] = {q_drop_above_};
  const jplan::PlanResult r = jplan::plan_to_goals(worker_, scene, q_worker_ref_, goal, pp, paths, best);
  std::vector<JointVector> w;
  if (r == jplan::PlanResult::kOk) {
    w = best.waypoints;
  } else if (!line_fallback) {
    ++place_plan_failures_;
    return false;
  } else {
    ++place_plan_failures_;
    out.emit(hal::EventKind::kInfo, "place planning failed (%s, %s): straight joint motion", jplan::to_string(r),
             best.blocked_by.c_str());
    w = {q_worker_ref_, q_drop_above_};
  }
  w.push_back(q_drop_);
  planned_.set(std::move(w), worker_.velocity_limits(), p_.speed_scale, 0.0);  // t0: when step() takes it
  return true;
}

// --- monitoring during the motion and the replan after a stop: not real-time ---------------------------------------

bool OcclusionPickCell::moving_arm(double t, int& robot, const JointTrajectory*& traj) const noexcept {
  switch (phase_) {
    case Phase::kCameraMove:
      robot = p_.camera_arm, traj = &camera_traj_;
      break;
    case Phase::kApproach:
    case Phase::kDescend:
    case Phase::kLift:
    case Phase::kToDrop:
    case Phase::kRetreat:
    case Phase::kClearView:
      robot = p_.worker, traj = &worker_traj_;
      break;
    default:
      return false;
  }
  return traj->active() && t - traj->t0 < traj->duration();
}

bool OcclusionPickCell::line_blocked(const jplan::CollisionChecker& cc, const JointVector& a, const JointVector& b,
                                     std::string* what) const {
  // Every segment of a JointTrajectory is a straight joint-space line (the quintic only times it): states at most
  // the planner's check resolution (0.02 rad, L2) apart, both ends included.
  const int n = std::max(1, int(std::ceil((b - a).norm() / jplan::PlannerParams{}.check_resolution_rad)));
  for (int k = 0; k <= n; ++k)
    if (cc.check(a + (b - a) * (double(k) / n), what)) return true;
  return false;
}

bool OcclusionPickCell::path_blocked(const hal::CellInputs& in, char* what, std::size_t what_size) {
  int r = -1;
  const JointTrajectory* tr = nullptr;
  const double t = in.time_s;
  if (!moving_arm(t, r, tr) || !in.human.valid) return false;
  const robot::RobotModel& m = r == p_.worker ? worker_ : camera_arm_;
  // The operator as tracked now; the rest of the scene (table, sight pyramids, the other arm) has not moved
  // since the path was planned around it.
  jplan::PlanningScene scene;
  add_operator(in, scene);
  if (scene.obstacles.empty()) return false;
  const jplan::CollisionChecker cc(m, scene, p_.planning_margin_m);
  // The rest of the path: the reference now, then the waypoints still ahead.
  JointVector q, dq;
  tr->eval(t, q, dq);
  const double tau = t - tr->t0;
  std::size_t i = 0;
  while (i + 1 < tr->t_end.size() && tau >= tr->t_end[i]) ++i;
  std::string hit;
  JointVector a = q;
  bool blocked = false;
  for (std::size_t k = i + 1; k < tr->waypoints.size() && !blocked; ++k) {
    blocked = line_blocked(cc, a, tr->waypoints[k], &hit);
    a = tr->waypoints[k];
  }
  // Closer than monitor_stop_distance_m now (measured joints) and the path ahead closer still.
  const JointVector& q_meas = in.robots[std::size_t(r)].q;
  const int mr = r == p_.worker ? 0 : 1;  // the separation monitor's robot index
  const double d_now = separation_.distance(mr, q_meas, in.human).distance_m;
  double d_ahead = kInf;
  if (!blocked && d_now < p_.monitor_stop_distance_m) {
    a = q;
    for (std::size_t k = i + 1; k < tr->waypoints.size(); ++k) {
      const JointVector& b = tr->waypoints[k];
      const int n = std::max(1, int(std::ceil((b - a).norm() / 0.02)));
      for (int j = 1; j <= n; ++j)
        d_ahead = std::min(d_ahead, separation_.distance(mr, a + (b - a) * (double(j) / n), in.human).distance_m);
      a = b;
    }
  }
  const bool near = d_now < p_.monitor_stop_distance_m && d_ahead < d_now;
  if (!blocked && !near) return false;
  stop_robot_ = r;
  if (blocked)
    std::snprintf(what, what_size, "the rest of the path hits %s", hit.c_str());
  else
    std::snprintf(what, what_size, "%.0f mm from the operator and closing", 1e3 * d_now);
  return true;
}

bool OcclusionPickCell::replan(const hal::CellInputs& in, hal::CellOutputs& out) {
  // From where the arm stands (the held reference), to the goal it was going to, around the operator as tracked
  // now; the pick's replan runs blocks 3–6 again on the detections it was planned on (the occlusion filter
  // included), since the moving worker may hide the target from the camera now.
  // The new path keeps monitor_stop_distance_m from the operator (not only the planning margin): a path within
  // it would be stopped again by the distance rule of path_blocked().
  margin_now_ = std::max(p_.planning_margin_m, p_.monitor_stop_distance_m);
  struct Restore {
    double& m;
    double v;
    ~Restore() { m = v; }
  } restore{margin_now_, p_.planning_margin_m};
  if (stop_robot_ == p_.camera_arm) return plan_camera_move(in, view_, out);
  switch (phase_) {
    case Phase::kApproach: {
      // The target where it was localised (camera pose and detections of the first plan): the camera arm may have
      // been pushed since, and the worker may hide the tag now.
      dets_ = plan_dets_;
      replan_pick_ = true;
      const bool ok = plan_pick(in, out);
      replan_pick_ = false;
      return ok;
    }
    case Phase::kToDrop:
      return plan_place(in, out, false);
    case Phase::kClearView:
      return plan_clear(in, out);
    case Phase::kDescend:
    case Phase::kLift:
    case Phase::kRetreat: {
      // The short joint lines at the cube and the drop point: resumed as the line from here to their end once
      // the operator leaves it free.
      const JointVector& end = phase_ == Phase::kDescend ? q_grasp_
                               : phase_ == Phase::kLift  ? q_pregrasp_
                                                         : q_drop_above_;
      jplan::PlanningScene scene;
      add_operator(in, scene);
      const jplan::CollisionChecker cc(worker_, scene, margin_now_);
      if (line_blocked(cc, q_worker_ref_, end, nullptr)) return false;
      planned_.set({q_worker_ref_, end}, worker_.velocity_limits(), p_.speed_scale, 0.0);
      return true;
    }
    default:
      return false;
  }
}

bool OcclusionPickCell::plan_clear(const hal::CellInputs& in, hal::CellOutputs& out) {
  // After a drop: from the held posture back to the start posture, planned like the pick (ours: the sight
  // pyramids and the operator; the baseline: table and camera arm).
  jplan::PlanningScene scene;
  build_scene(in, p_.method == OcclusionMethod::kAllSolutions, scene);
  jplan::PlannerParams pp;
  pp.seed = p_.seed + 2;
  pp.margin_m = margin_now_;
  std::vector<jplan::PlannedPath> paths;
  jplan::PlannedPath best;
  const JointVector goal[1] = {q_home_};
  const jplan::PlanResult r = jplan::plan_to_goals(worker_, scene, q_worker_ref_, goal, pp, paths, best);
  if (r != jplan::PlanResult::kOk) {
    out.emit(hal::EventKind::kInfo, "after the drop: no path to the start posture (%s%s%s)", jplan::to_string(r),
             best.blocked_by.empty() ? "" : ", ", best.blocked_by.c_str());
    return false;
  }
  planned_.set(best.waypoints, worker_.velocity_limits(), p_.speed_scale, 0.0);  // t0: when step() takes it
  return true;
}

bool OcclusionPickCell::plan_pick(const hal::CellInputs& in, hal::CellOutputs& out) {
  const bool ours = p_.method == OcclusionMethod::kAllSolutions;
  const JointVector q_now = q_worker_ref_;  // the held reference: where the planned path starts
  // Block 1: camera arm FK (a replan after a stop: the camera pose the first plan localised the target with).
  const Iso3 O_T_C = replan_pick_ ? plan_O_T_C_ : world_T_camera(in.robots[std::size_t(p_.camera_arm)].q);
  plan_O_T_C_ = O_T_C;
  camera_eye_ = O_T_C.translation();
  const double down = p_.plate_thickness_m + 0.5 * p_.cube_size_m;  // tag face → cube centre
  const perception::TagDetection* target = perception::find_tag(dets_, p_.target_tag);
  const Iso3 world_T_face = O_T_C * target->C_T_face;
  const Vec3 centre = world_T_face * Vec3(0, 0, -down);
  other_centres_.clear();
  lines_.clear();
  meas_lines_.clear();
  for (int id : p_.visible_tags) {
    const perception::TagDetection* d = perception::find_tag(dets_, id);
    if (!d) {
      out.emit(hal::EventKind::kInfo, "tag %d not seen at planning: its line of sight is not protected", id);
      continue;
    }
    const Iso3 f = O_T_C * d->C_T_face;
    other_centres_.push_back(f.translation());  // the tag face: what the camera must keep seeing
    const double h2 = 0.5 * p_.tag_size_m;
    const Vec3 outline[4] = {f * Vec3(-h2, -h2, 0), f * Vec3(h2, -h2, 0), f * Vec3(h2, h2, 0), f * Vec3(-h2, h2, 0)};
    occ::sight_lines(camera_eye_, f.translation(), outline, p_.d_th_m, lines_);
    // For measuring partial occlusions: the lines to the tag's centre and four corners (its sight pyramid).
    meas_lines_.push_back({camera_eye_, f.translation()});
    for (const Vec3& v : outline) meas_lines_.push_back({camera_eye_, v});
  }
  target_centre_ = world_T_face.translation();  // block 2 ranks views against this view's localisation
  have_geometry_ = true;
  // The grasp: tool z down, fingers along the tag's x (or y) axis, whichever is nearest the radial direction.
  const Vec3 fx = world_T_face.linear().col(0);
  const double cube_yaw = std::atan2(fx.y(), fx.x());
  const Vec3 rel = centre - worker_.base().translation();
  const double radial = std::atan2(rel.y(), rel.x());
  double yaw = cube_yaw;
  for (int k = 0; k < 4; ++k)
    if (std::abs(wrap_angle(cube_yaw + k * M_PI / 2 - radial)) < std::abs(wrap_angle(yaw - radial)))
      yaw = cube_yaw + k * M_PI / 2;
  // Pads' axis (tool y) across the radial direction: tool x = radial-ish, z = down. The cube has a π/2 symmetry:
  // if no posture of that grasp is occlusion-free, the grasp turned by π/2 (fingers on the other two faces) is the
  // second grasp pose (the palm, 20 cm long along the pads' axis, then lies along the radial direction instead of
  // across it). An extension of the seed, which solves one grasp pose; the metrics report the grasp planned
  // (grasp_turned).
  const Iso3 tcp_T_flange = (worker_ik_.tool().inverse() * worker_.tool()).inverse();
  Iso3 grasp = Iso3::Identity();
  std::vector<JointVector> goals, grasps, free_goals, free_grasps;
  double r_max = 0;
  for (int k = 1; k < worker_.num_links(); ++k)
    for (const robot::CollisionShape& c : worker_.link(k).collision) r_max = std::max(r_max, c.radius);
  const double buffer = std::max(p_.d_th_m - r_max, 0.0);
  for (int turn = 0; turn < (ours ? 2 : 1) && free_goals.empty(); ++turn) {
    grasp_turned_ = turn == 1;
    goals.clear(), grasps.clear();
    grasp.linear() = AngleAxis(yaw + turn * M_PI / 2, Vec3::UnitZ()).toRotationMatrix() *
                     AngleAxis(M_PI, Vec3::UnitX()).toRotationMatrix();
    grasp.translation() = centre + Vec3(0, 0, p_.grasp_above_centre_m);
    world_T_target_ = grasp;

    // Block 3: the grasp postures (all of them, or the baseline's one numeric solution from the current posture).
    std::vector<JointVector> grasp_q;
    if (ours) {
      aik::AllSolutions all;
      aik::solve_all(worker_ik_, grasp * tcp_T_flange, q_now, all);
      ik_solutions_ = int(all.solutions.size());
      for (const ik::IkSolution& s : all.solutions)
        if (s.within_limits) grasp_q.push_back(s.q);  // seed 003 §8.1: feasible = within the joint limits
    } else {
      // Like MoveIt's KDL plugin: from the current posture, restarting from random seeds until one converges; the
      // solution nearest the current posture is the one (multi-start results are sorted by that distance).
      ik::NumericIkParams ikp;
      std::vector<ik::IkSolution> sols;
      ik::solve_ik_multistart(worker_ik_, grasp * tcp_T_flange, q_now, ikp, sols);
      for (const ik::IkSolution& s : sols)
        if (s.within_limits) {
          grasp_q.push_back(s.q);
          break;
        }
    }
    feasible_ = int(grasp_q.size());
    // Block 4 (§5): the seed's criterion — the link polyline (eq. (19)) farther than d_th from every sight line,
    // d_th being the largest link radius plus a buffer. That polyline ends at the TCP, and the gripper's palm
    // reaches 10 cm across it (see with_gripper()): measured in scenario 6, with the polyline alone the palm cut
    // the other tag's sight line while grasping in 14 of 161 frames. So for the postures the cell plans to, every
    // capsule, the gripper's included, must also keep the buffer (d_th − largest radius) from the tag's sight
    // pyramid (lines to its centre and corners, Fig. 5).
    const auto seed_free = [&](const JointVector& q) {
      return occ::occlusion_distance(worker_, q, lines_).min_distance > p_.d_th_m;
    };
    const auto free = [&](const JointVector& q) {
      return seed_free(q) && clearance(worker_, q, meas_lines_.data(), int(meas_lines_.size()), nullptr) > buffer;
    };
    occlusion_free_ = occlusion_free_gripper_ = pregrasp_branches_ = 0;
    max_descent_deviation_ = 0;
    std::vector<JointVector> branch;
    for (const JointVector& qg : grasp_q) {
      // Table 7's "occlusion-free solutions" (§5, §9): grasp postures passing the d_th test.
      const bool sf = seed_free(qg), f = sf && free(qg);
      occlusion_free_ += sf;
      occlusion_free_gripper_ += f;
      // The pre-grasp, approach_height above, on the same branch (follow_branch()); every posture on the way
      // (the descent and the lift) must pass block 4 too.
      if (!follow_branch(worker_ik_, grasp * tcp_T_flange, p_.approach_height_m, qg, branch)) continue;
      ++pregrasp_branches_;
      // The descent and lift are executed as the joint-space line pre-grasp → grasp, not along the branch: how
      // far the tool strays from the vertical on that line.
      max_descent_deviation_ = std::max(max_descent_deviation_, joint_line_deviation(worker_ik_, branch.back(), qg));
      if (!ours) {
        goals.push_back(branch.back()), grasps.push_back(qg);
        continue;
      }
      bool all_free = f;
      for (std::size_t k = 1; k < branch.size() && all_free; ++k) all_free = free(branch[k]);
      if (all_free) free_goals.push_back(branch.back()), free_grasps.push_back(qg);
    }
    candidates_ = int(free_goals.size());
  }
  if (!ours) free_goals = goals, free_grasps = grasps;  // the baseline does not select
  out.emit(hal::EventKind::kInfo,
           "view %d: target at (%.3f, %.3f, %.3f), grasp%s: %d IK solutions within limits, %d occlusion-free (d_th), "
           "%d with the gripper, %d with a pre-grasp on the branch, %d candidates (descent line strays <= %.1f mm)",
           view_, centre.x(), centre.y(), centre.z(), grasp_turned_ ? " turned by pi/2" : "", feasible_,
           occlusion_free_, occlusion_free_gripper_, pregrasp_branches_, candidates_, 1e3 * max_descent_deviation_);
  if (free_goals.empty()) {
    ++plan_failures_;
    return false;
  }
  // Blocks 5-6: plan to every remaining posture; the shortest path wins.
  jplan::PlanningScene scene;
  build_scene(in, ours, scene);
  jplan::PlannerParams pp;
  pp.seed = p_.seed;
  pp.margin_m = margin_now_;
  std::vector<jplan::PlannedPath> paths;
  jplan::PlannedPath best;
  const jplan::PlanResult r = jplan::plan_to_goals(worker_, scene, q_now, free_goals, pp, paths, best);
  paths_found_ = int(paths.size());
  if (r != jplan::PlanResult::kOk) {
    ++plan_failures_;
    out.emit(hal::EventKind::kInfo, "view %d: planning failed: %s (%s)", view_, jplan::to_string(r),
             best.blocked_by.c_str());
    return false;
  }
  q_pregrasp_ = best.waypoints.back();
  q_grasp_ = free_grasps[std::size_t(best.goal_index)];
  path_length_ = best.length;
  // The drop postures, on the branch reached at the pre-grasp.
  Iso3 drop = grasp;
  drop.translation() =
      p_.drop_point + Vec3(0, 0, 0.5 * p_.cube_size_m + p_.grasp_above_centre_m + p_.drop_release_height_m);
  Iso3 drop_above = drop;
  drop_above.translation().z() += p_.approach_height_m;
  ik::NumericIkParams ikp;
  ik::IkSolution s;
  if (ik::solve_ik(worker_ik_, drop_above * tcp_T_flange, q_pregrasp_, ikp, s) != ik::IkResult::kOk ||
      !s.within_limits) {
    std::vector<ik::IkSolution> sols;
    ik::solve_ik_multistart(worker_ik_, drop_above * tcp_T_flange, q_pregrasp_, ikp, sols);
    s.q.resize(0);
    for (const ik::IkSolution& c : sols)
      if (c.within_limits) {
        s = c;
        break;
      }
    if (s.q.size() == 0) {
      fail_reason_ = "drop point unreachable";
      return false;
    }
  }
  q_drop_above_ = s.q;
  if (ik::solve_ik(worker_ik_, drop * tcp_T_flange, q_drop_above_, ikp, s) != ik::IkResult::kOk) {
    fail_reason_ = "drop point unreachable";
    return false;
  }
  q_drop_ = s.q;
  out.emit(hal::EventKind::kInfo, "view %d: %d paths, shortest %.2f rad to posture %d (%s)", view_, paths_found_,
           path_length_, best.goal_index, ours ? "all solutions" : "baseline");
  planned_.set(best.waypoints, worker_.velocity_limits(), p_.speed_scale, 0.0);  // t0: when step() takes it
  planned_view_ = view_;
  return true;
}

// --- measurement during the motion ------------------------------------------------------------------------------

void OcclusionPickCell::measure_frame(const hal::CellInputs& in) {
  ++frames_measured_;
  bool lost = false;
  for (int id : p_.visible_tags) lost = lost || perception::find_tag(dets_, id) == nullptr;
  frames_tag_lost_ += lost;
  occluded_by_phase_[std::size_t(phase_)] += lost;
  // Ground-truth geometry: the measured joints, the camera, the other tags' centres and corners as planned.
  const JointVector& q = in.robots[std::size_t(p_.worker)].q;
  if (other_centres_.empty() || !q.allFinite()) return;
  double axis = kInf;
  double centre_clear = kInf, pyramid_clear = kInf;
  for (const Vec3& c : other_centres_) {
    const occ::Segment centre_line{camera_eye_, c};
    double a = 0;
    centre_clear = std::min(centre_clear, clearance(worker_, q, &centre_line, 1, &a));
    axis = std::min(axis, a);
  }
  pyramid_clear = std::min(centre_clear, clearance(worker_, q, meas_lines_.data(), int(meas_lines_.size()), nullptr));
  min_line_distance_ = std::min(min_line_distance_, axis);
  frames_line_cut_ += centre_clear < 0;
  frames_pyramid_cut_ += pyramid_clear < 0;
  if (!lost) occluded_by_phase_[std::size_t(phase_)] += pyramid_clear < 0;
  frames_below_dth_ += axis < p_.d_th_m;
}

// --- the control step ----------------------------------------------------------------------------------------------

void OcclusionPickCell::command(const hal::CellInputs& in, hal::CellOutputs& out) noexcept {
  const double t = in.time_s;
  if (stopping_ && stop_robot_ == p_.worker)
    stop_.eval(t, q_worker_ref_, dq_worker_ref_);
  else if (worker_traj_.active())
    worker_traj_.eval(t, q_worker_ref_, dq_worker_ref_);
  if (stopping_ && stop_robot_ == p_.camera_arm)
    stop_.eval(t, q_cam_ref_, dq_cam_ref_);
  else if (camera_traj_.active())
    camera_traj_.eval(t, q_cam_ref_, dq_cam_ref_);
  // Position servo τ = kp (q_d − q) − kv q̇ with gravity fed forward: q_d = q_ref + (g(q_ref) + kv q̇_ref) / kp.
  hal::RobotCommand& w = out.commands[std::size_t(p_.worker)];
  const JointVector gw = robot::gravity_torques(worker_dyn_, q_worker_ref_);
  w.q_d = q_worker_ref_ + (gw + p_.servo_kv * dq_worker_ref_) / p_.servo_kp;
  if (holding_) {  // the cube at the pad centre: its weight through the tool Jacobian
    robot::KinematicsData kd;
    robot::forward_kinematics(worker_, q_worker_ref_, kd);
    const Jacobian J = robot::tool_jacobian(worker_, kd);
    Vec6 f = Vec6::Zero();
    f.head<3>() = -p_.cube_mass_kg * worker_.gravity();
    w.q_d += J.transpose() * f / p_.servo_kp;
  }
  w.gripper_width_m = gripper_cmd_;
  hal::RobotCommand& c = out.commands[std::size_t(p_.camera_arm)];
  c.q_d = q_cam_ref_ + (robot::gravity_torques(camera_arm_, q_cam_ref_) + p_.servo_kv * dq_cam_ref_) / p_.servo_kp;
}

// --- perception and planning: not real-time -----------------------------------------------------------------------

void OcclusionPickCell::perceive(const hal::CellInputs& in, hal::CellOutputs& out) {
  // Monitoring (ours; the baseline, §9, does not see the operator): the rest of the path being executed against
  // the operator as tracked now. A hit: step() stops the arm smoothly, then asks for a replan (Request::kReplan).
  if (p_.method == OcclusionMethod::kAllSolutions && !stop_request_ && !stopping_ && request_ == Request::kNone &&
      in.human.valid && in.human.stamp_s != monitor_stamp_) {
    monitor_stamp_ = in.human.stamp_s;
    stop_request_ = path_blocked(in, stop_what_, sizeof stop_what_);
  }
  if (camera_slot_ < 0) return;
  const hal::ImageView& v = in.images[std::size_t(camera_slot_)];
  if (!v.valid || v.stamp_s == frame_stamp_) return;
  const hal::RobotState& ws = in.robots[std::size_t(p_.worker)];
  const hal::RobotState& cs = in.robots[std::size_t(p_.camera_arm)];
  const bool joints_ok = ws.joints_valid && cs.joints_valid && ws.q.allFinite() && cs.q.allFinite();
  const bool pick = request_ == Request::kPick && reply_ == Reply::kNone && v.stamp_s >= request_t_;
  const bool place = request_ == Request::kPlace && reply_ == Reply::kNone;
  const bool replan_now = (request_ == Request::kReplan || request_ == Request::kClear) && reply_ == Reply::kNone;
  if (!pick && !place && !measuring_ && !replan_now) return;
  frame_stamp_ = v.stamp_s;
  if (pick || measuring_) detector_.detect(v, dets_);
  if (measuring_ && joints_ok) measure_frame(in);
  if (!joints_ok) return;  // plan on a frame with valid joints
  if (replan_now) {
    const bool clear = request_ == Request::kClear;
    replan_attempts_ += !clear;
    if (clear ? plan_clear(in, out) : replan(in, out))
      reply_ = Reply::kReplanned;
    else if (in.time_s - request_t_ > p_.replan_wait_s)
      reply_ = Reply::kReplanFailed;
    return;
  }
  if (place) {
    plan_place(in, out);
    reply_ = Reply::kPlacePlanned;
    return;
  }
  if (!pick) return;
  if (perception::find_tag(dets_, p_.target_tag)) {
    if (plan_pick(in, out)) {
      reply_ = Reply::kPickPlanned;
      plan_dets_ = dets_;
      return;
    }
    out.emit(hal::EventKind::kTaskState, "view %d: no occlusion-free path: next camera view (block 2)", view_);
  } else if (v.stamp_s - request_t_ > p_.detect_timeout_s) {
    out.emit(hal::EventKind::kTaskState, "view %d: target tag %d not detected: next camera view (block 2)", view_,
             p_.target_tag);
  } else {
    return;  // wait for another frame
  }
  reply_view_ = next_view(in, out);
  reply_ = reply_view_ >= 0 ? Reply::kNextView : Reply::kNoView;
  if (reply_ == Reply::kNoView && !*fail_reason_)
    fail_reason_ = drops_ > 0 ? "the cube was dropped while carrying and not found again (no camera view left)"
                              : "no camera view left (block 2)";
}

// --- the control step: real-time ------------------------------------------------------------------------------------

void OcclusionPickCell::step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept {
  const double t = in.time_s;
  const hal::RobotState& ws = in.robots[std::size_t(p_.worker)];
  const hal::RobotState& cs = in.robots[std::size_t(p_.camera_arm)];
  const bool joints_ok = ws.joints_valid && cs.joints_valid && ws.q.allFinite() && cs.q.allFinite();
  // Both arms' capsules against the operator's cylinders as the planner and the monitor see them (cellmate/safety);
  // the cell's own separation estimate is the worker's with the cylinders at half their radius.
  if (in.human.valid && joints_ok) {
    const double d_worker = separation_.distance(0, ws.q, in.human).distance_m;
    const double d_camera = separation_.distance(1, cs.q, in.human).distance_m;
    min_tracked_separation_ = std::min(min_tracked_separation_, d_worker + 0.5 * p_.operator_arm_radius_m);
    min_arm_operator_ = std::min({min_arm_operator_, d_worker, d_camera});
  }

  const bool ended_w = !worker_traj_.active() || t - worker_traj_.t0 >= worker_traj_.duration();
  const bool ended_c = !camera_traj_.active() || t - camera_traj_.t0 >= camera_traj_.duration();
  // A smooth stop of `robot` from its reference's position and velocity now (see command()).
  const auto start_stop = [&](int robot) noexcept {
    stop_robot_ = robot;
    JointTrajectory& tr = robot == p_.worker ? worker_traj_ : camera_traj_;
    JointVector q0, dq0;  // fixed capacity: no allocation
    tr.eval(t, q0, dq0);
    stop_.start(t, q0, dq0, p_.stop_decel_rad_s2);  // v(s) = v0 (1 − 3s² + 2s³), T from the peak deceleration
    stopping_ = true;
  };
  const auto go_line = [&](const JointVector& a, const JointVector& b, Phase next) noexcept {
    worker_traj_.set_line(a, b, worker_.velocity_limits(), p_.speed_scale, t);
    enter(next, t, out);
  };
  // A reply's trajectory replaces the current one (a swap: no allocation), starting now.
  const auto take_planned = [&]() noexcept {
    std::swap(worker_traj_, planned_);
    worker_traj_.t0 = t;
    hold_s_ += t - request_t_;
    request_ = Request::kNone;
    reply_ = Reply::kNone;
  };
  // The grasp while carrying (lift, the hold for the place plan, to the drop point): the pads' opening must stay
  // the one measured at the grasp. Narrower = the cube slipped out (the fingers closed further); wider = it
  // turned between the pads. Reaction: open, report the drop, hold, and pick again from the current view (the
  // cube fell onto the table) up to max_repicks times; then fail with the reason — never placed silently.
  safety::GraspMonitor::Input gin;  // cellmate/safety/grasp_monitor.hpp: |width − width at the grasp| > slip width
  gin.time_s = t;
  gin.armed = holding_ && joints_ok && (phase_ == Phase::kLift || phase_ == Phase::kToDrop);
  gin.width_m = ws.gripper_width_m;
  gin.reference_width_m = grasp_width_;
  safety::GraspMonitor::Output gout;
  if (grasp_monitor_.step(gin, gout) == safety::GraspStatus::kSlipped) {
    ++drops_;
    holding_ = false;
    gripper_cmd_ = p_.gripper_open_m;
    out.emit(hal::EventKind::kTaskState, "dropped while carrying (%s): width %.1f mm, %.1f mm at the grasp",
             to_string(phase_), 1e3 * ws.gripper_width_m, 1e3 * grasp_width_);
    // The arm stops smoothly (a stop already running goes on), then moves back to its start posture, out of the
    // camera's view — stopped mid-transport it may stand between the camera and the fallen cube — and the cube
    // is looked for again from the current view (Request::kClear, then kClearView, then kDetect).
    stop_request_ = false;
    request_ = Request::kNone, reply_ = Reply::kNone;
    if (drops_ <= p_.max_repicks) {
      if (!stopping_) start_stop(p_.worker);
      stop_cause_ = StopCause::kDrop;
    } else {
      stopping_ = false;
      worker_traj_.set_line(q_worker_ref_, q_worker_ref_, worker_.velocity_limits(), p_.speed_scale, t);
      request_ = Request::kNone;
      fail_reason_ = "the cube was dropped while carrying";
      enter(Phase::kFailed, t, out);
    }
  }
  // Monitoring's stop (perceive() found the rest of the path blocked by the operator): from the reference's
  // position and velocity now to rest along the same joint direction (command(): position and velocity
  // continuous, no jump in q_d), then hold there and ask perceive() for a path from there.
  if (stop_request_ && !stopping_ && request_ == Request::kNone && joints_ok) {
    stop_request_ = false;
    start_stop(stop_robot_);
    stop_cause_ = StopCause::kOperator;
    ++operator_stops_;
    out.emit(hal::EventKind::kSafety, "operator in the path of the %s (%s; %s): smooth stop in %.2f s",
             stop_robot_ == p_.worker ? "worker" : "camera arm", to_string(phase_), stop_what_, stop_.T);
  }
  if (stopping_ && stop_.finished(t)) {
    stopping_ = false;
    const JointVector q_end = stop_.end();  // the profile's end (fixed capacity)
    JointTrajectory& tr = stop_robot_ == p_.worker ? worker_traj_ : camera_traj_;
    const JointVector& v_max = stop_robot_ == p_.worker ? worker_.velocity_limits() : camera_arm_.velocity_limits();
    tr.set_line(q_end, q_end, v_max, p_.speed_scale, t);  // hold where it stopped
    if (stop_cause_ == StopCause::kDrop) {
      request_ = Request::kClear, request_t_ = t, reply_ = Reply::kNone;
    } else if (operator_stops_ > p_.max_operator_replans) {
      fail_reason_ = "the operator blocked the path more often than max_operator_replans";
      enter(Phase::kFailed, t, out);
    } else {
      request_ = Request::kReplan, request_t_ = t, reply_ = Reply::kNone;
    }
  }
  if (stopping_ || (request_ != Request::kNone && reply_ == Reply::kNone)) {
    // Hold while perceive() works: the references stay at the trajectories' end postures, velocity zero (or the
    // stop profile runs, command()).
  } else if ((request_ == Request::kReplan || request_ == Request::kClear) && joints_ok) {
    const bool clear = request_ == Request::kClear;
    if (reply_ == Reply::kReplanned && clear) {
      take_planned();
      enter(Phase::kClearView, t, out);
    } else if (reply_ == Reply::kReplanned) {
      ++replans_operator_;
      if (stop_robot_ == p_.worker) {
        take_planned();
      } else {
        std::swap(camera_traj_, planned_camera_);
        camera_traj_.t0 = t;
        hold_s_ += t - request_t_;
        request_ = Request::kNone, reply_ = Reply::kNone;
      }
      out.emit(hal::EventKind::kTaskState, "replanned around the operator (%s), replan %d", to_string(phase_),
               replans_operator_);
    } else {
      request_ = Request::kNone, reply_ = Reply::kNone;
      fail_reason_ = clear ? "the cube was dropped while carrying; no path out of the camera's view"
                           : "no path around the operator within replan_wait_s after a stop";
      enter(Phase::kFailed, t, out);
    }
  } else if (joints_ok) {
    switch (phase_) {
      case Phase::kCameraMove:
        if (ended_c && t - (camera_traj_.t0 + camera_traj_.duration()) >= p_.settle_s) {
          enter(Phase::kDetect, t, out);
          request_ = Request::kPick, request_t_ = t, reply_ = Reply::kNone;
        }
        break;
      case Phase::kDetect:
        if (reply_ == Reply::kPickPlanned) {
          take_planned();
          measuring_ = true;
          pick_start_t_ = t;
          enter(Phase::kApproach, t, out);
        } else if (reply_ == Reply::kNextView || reply_ == Reply::kNoView) {
          const bool next = reply_ == Reply::kNextView;
          hold_s_ += t - request_t_;
          request_ = Request::kNone, reply_ = Reply::kNone;
          if (next)
            start_camera_view(reply_view_, t, out);
          else
            enter(Phase::kFailed, t, out);
        }
        break;
      case Phase::kApproach:
        if (ended_w) go_line(q_pregrasp_, q_grasp_, Phase::kDescend);
        break;
      case Phase::kDescend:
        if (ended_w) {
          gripper_cmd_ = 0.0;
          enter(Phase::kGrasp, t, out);
        }
        break;
      case Phase::kGrasp:
        if (t - phase_t0_ >= p_.grasp_settle_s) {
          if (ws.gripper_width_m < p_.grasp_min_width_m) {
            fail_reason_ = "the gripper closed on nothing";
            gripper_cmd_ = p_.gripper_open_m;
            enter(Phase::kFailed, t, out);
          } else {
            grasped_ = holding_ = true;
            grasp_width_ = ws.gripper_width_m;
            out.emit(hal::EventKind::kTaskState, "grasped (width %.1f mm)", 1e3 * ws.gripper_width_m);
            go_line(q_grasp_, q_pregrasp_, Phase::kLift);
          }
        }
        break;
      case Phase::kLift:
        if (reply_ == Reply::kPlacePlanned) {
          take_planned();
          enter(Phase::kToDrop, t, out);
        } else if (ended_w) {
          request_ = Request::kPlace, request_t_ = t, reply_ = Reply::kNone;  // planned in perceive()
        }
        break;
      case Phase::kToDrop:
        if (ended_w) {
          release_width_ = ws.gripper_width_m;
          robot::KinematicsData kd;
          robot::forward_kinematics(worker_, ws.q, kd);
          release_pad_z_ = (kd.world_T_link[std::size_t(worker_.dof())] * worker_.tool()).translation().z();
          robot::forward_kinematics(worker_, q_worker_ref_, kd);
          release_pad_z_ref_ = (kd.world_T_link[std::size_t(worker_.dof())] * worker_.tool()).translation().z();
          enter(Phase::kRelease, t, out);
        }
        break;
      case Phase::kRelease:
        // Open as a ramp from the held width, so the pads' 70 N squeeze does not vanish in one step. The cube
        // flung off the table in scenario 5 (seeds 1 and 6) was pressed onto the table when released (fixed by
        // drop_release_height_m); with that cause gone the ramp is a precaution (docs/occlusion_pick.md).
        gripper_cmd_ = p_.release_ramp_s > 0
                           ? std::min(p_.gripper_open_m, release_width_ + (p_.gripper_open_m - release_width_) *
                                                                              (t - phase_t0_) / p_.release_ramp_s)
                           : p_.gripper_open_m;
        if (t - phase_t0_ >= p_.release_ramp_s + p_.release_s) {
          holding_ = false;
          placed_ = true;
          out.emit(hal::EventKind::kTaskState,
                   "placed at the drop point (released at width %.1f mm, pad centre z %.4f m, reference %.4f m)",
                   1e3 * release_width_, release_pad_z_, release_pad_z_ref_);
          go_line(q_drop_, q_drop_above_, Phase::kRetreat);
        }
        break;
      case Phase::kRetreat:
        if (ended_w) {
          out.emit(hal::EventKind::kTaskState, "done: %d frames measured, other tag lost in %d, line cut in %d",
                   frames_measured_, frames_tag_lost_, frames_line_cut_);
          enter(Phase::kDone, t, out);
        }
        break;
      case Phase::kClearView:
        if (ended_w) {  // out of the camera's view: look for the fallen cube (the same view)
          enter(Phase::kDetect, t, out);
          request_ = Request::kPick, request_t_ = t + p_.settle_s, reply_ = Reply::kNone;
        }
        break;
      case Phase::kDone:
      case Phase::kFailed:
        break;
    }
  }
  command(in, out);
  out.task_state = to_string(phase_);
}

std::vector<hal::Cell::Metric> OcclusionPickCell::metrics() const {
  // Table 7's "attempt with an occlusion during the motion": the other tag lost in a frame, or a link capsule
  // cutting a line camera → its centre or a corner (the sight pyramid).
  const bool occluded_tag = frames_tag_lost_ > 0, occluded_geo = frames_line_cut_ > 0;
  const bool occluded = occluded_tag || frames_pyramid_cut_ > 0;
  const bool success = placed_ && !occluded;
  std::vector<Metric> m = {
      {"method_baseline", p_.method == OcclusionMethod::kBaseline ? 1.0 : 0.0, ""},
      {"camera_views_used", double(views_tried_), ""},
      {"planned_view", double(planned_view_), ""},
      {"grasp_turned", grasp_turned_ ? 1.0 : 0.0, ""},
      {"planned_view_derived", planned_view_ >= 0 && views_[std::size_t(planned_view_)].derived ? 1.0 : 0.0, ""},
      {"planning_hold_time", hold_s_, "s"},
      {"ik_solutions", double(ik_solutions_), ""},
      {"feasible_solutions", double(feasible_), ""},
      {"occlusion_free_solutions", double(occlusion_free_), ""},
      {"occlusion_free_with_gripper", double(occlusion_free_gripper_), ""},
      {"pregrasp_branches", double(pregrasp_branches_), ""},
      {"candidate_postures", double(candidates_), ""},
      {"descent_line_deviation", max_descent_deviation_, "m"},
      {"paths_found", double(paths_found_), ""},
      {"path_length", path_length_, "rad"},
      {"plan_failures", double(plan_failures_), ""},
      {"camera_moves_planned", double(camera_moves_planned_), ""},
      {"camera_move_plan_failures", double(camera_move_failures_), ""},
      {"frames_measured", double(frames_measured_), ""},
      {"frames_other_tag_lost", double(frames_tag_lost_), ""},
      {"frames_sight_line_cut", double(frames_line_cut_), ""},
      {"frames_sight_pyramid_cut", double(frames_pyramid_cut_), ""},
      {"place_plan_failures", double(place_plan_failures_), ""},
      {"frames_sight_line_within_d_th", double(frames_below_dth_), ""},
      {"occlusion_tag_lost", occluded_tag ? 1.0 : 0.0, ""},
      {"occlusion_sight_line_cut", occluded_geo ? 1.0 : 0.0, ""},
      {"occlusion_during_motion", occluded ? 1.0 : 0.0, ""},
      {"min_sight_line_distance", frames_measured_ && !other_centres_.empty() ? min_line_distance_ : -1.0, "m"},
      {"min_tracked_operator_distance", min_tracked_separation_ < 1e8 ? min_tracked_separation_ : -1.0, "m"},
      {"grasped", grasped_ ? 1.0 : 0.0, ""},
      {"placed", placed_ ? 1.0 : 0.0, ""},
      {"dropped_while_carrying", double(drops_), ""},
      {"operator_stops", double(operator_stops_), ""},
      {"replans_operator", double(replans_operator_), ""},
      {"replan_attempts", double(replan_attempts_), ""},
      {"min_arm_operator_distance", min_arm_operator_ < 1e8 ? min_arm_operator_ : -1.0, "m"},
      {"success", success ? 1.0 : 0.0, ""},
      {"task_time", done_t_ >= 0 && pick_start_t_ >= 0 ? done_t_ - pick_start_t_ : -1.0, "s"},
  };
  // Where the occluded frames (tag lost or pyramid cut) fell: planned motions (approach, to drop point) or the
  // short joint lines at the target and the drop (descend, lift, retreat), which are not planned around sight.
  for (const Phase ph : {Phase::kApproach, Phase::kDescend, Phase::kGrasp, Phase::kLift, Phase::kToDrop,
                         Phase::kRelease, Phase::kRetreat, Phase::kClearView}) {
    std::string name = std::string("frames_occluded_") + to_string(ph);
    std::replace(name.begin(), name.end(), ' ', '_');
    m.push_back({name, double(occluded_by_phase_[std::size_t(ph)]), ""});
  }
  return m;
}

}  // namespace cellmate::cells
