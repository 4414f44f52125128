// cellmate/cells/rzeppa_assembly.cpp — see rzeppa_assembly.hpp.
#include "cellmate/cells/rzeppa_assembly.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>

#include "cellmate/core/rng.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/robot/dynamics.hpp"
#include "cellmate/robot/kinematics.hpp"

namespace cellmate::cells {
namespace {

constexpr double kCycle_s = 0.02;    // Δt of the admittance, IK and sequencing (seed 004 L385)
constexpr double kWrench_s = 0.005;  // the FRI estimate's period, averaged over 4 samples (L385)
constexpr double kPanel_s = 0.1;     // report panels at 10 Hz
const char* const kAxis[6] = {"fx", "fy", "fz", "mx", "my", "mz"};

// The pose T displaced by the small motion [δt; δθ] of E (base axes): what the IK controller is asked to reach.
Iso3 displaced(const Iso3& T, const Vec6& dp) {
  Iso3 out = T;
  out.translation() += dp.head<3>();
  const double a = dp.tail<3>().norm();
  if (a > 1e-12) out.linear() = Eigen::AngleAxisd(a, dp.tail<3>() / a).toRotationMatrix() * T.linear();
  return out;
}

RzeppaPhase phase_of(planning::RzeppaStep s) {
  switch (s) {
    case planning::RzeppaStep::k1:
      return RzeppaPhase::kConnect;
    case planning::RzeppaStep::k2a:
      return RzeppaPhase::kOpen;
    case planning::RzeppaStep::k2b:
      return RzeppaPhase::kClose;
    case planning::RzeppaStep::k2c:
      return RzeppaPhase::kBack;
    case planning::RzeppaStep::k2d:
      return RzeppaPhase::kPivot;
    case planning::RzeppaStep::k3:
      return RzeppaPhase::kDisconnect;
  }
  return RzeppaPhase::kApproach;
}

const char* roman(int ball) {
  static const char* const r[] = {"0", "I", "II", "III", "IV", "V", "VI"};
  return ball >= 0 && ball <= 6 ? r[ball] : "?";
}

// From q_from to q_to (two postures at nearly the same pose: the CLIK's visits of P) holding the end effector on the
// pose interpolated between theirs: eq. (2) with the null-space term pulling towards the interpolated posture (a
// self-motion of the redundant arm). One waypoint per `step_rad` of the largest joint change. Offline.
std::vector<JointVector> self_motion(const robot::RobotModel& model, const JointVector& q_from, const JointVector& q_to,
                                     double step_rad) {
  robot::KinematicsData kin;
  robot::forward_kinematics(model, q_from, kin);
  const Iso3 A = kin.world_T_tool;
  robot::forward_kinematics(model, q_to, kin);
  const Iso3 B = kin.world_T_tool;
  const int n = model.dof();
  const int N = std::max(1, int(std::ceil((q_to - q_from).cwiseAbs().maxCoeff() / step_rad)));
  std::vector<JointVector> out;
  JointVector q = q_from;
  for (int k = 1; k <= N; ++k) {
    const double a = double(k) / N;
    const Iso3 T = interpolate(A, B, a);
    const JointVector goal = q_from + a * (q_to - q_from);
    for (int it = 0; it < 50; ++it) {
      robot::forward_kinematics(model, q, kin);
      const Vec6 e = pose_error(T, kin.world_T_tool);
      const Jacobian J = robot::tool_jacobian(model, kin);
      const Eigen::MatrixXd Jd = J;
      const Eigen::MatrixXd Jp = Jd.transpose() * (Jd * Jd.transpose()).ldlt().solve(Eigen::MatrixXd::Identity(6, 6));
      const Eigen::VectorXd null = (Eigen::MatrixXd::Identity(n, n) - Jp * Jd) * (goal - q);
      q += Jp * e + null;
      if (e.norm() < 1e-7 && null.norm() < 1e-7) break;
    }
    out.push_back(q);
  }
  return out;
}

// The CLIK of §8.1 (L393): Λ = I6, ε_t, ε_r, eq. (21) with the last joint's range narrowed by the pivots of eq. (5).
planning::ClikParams clik_params(const robot::RobotModel& model, const RzeppaAssemblyParams& p) {
  planning::ClikParams cp;
  cp.eps_t_m = p.clik_eps_t_m;
  cp.eps_r = p.clik_eps_r;
  cp.joint_limit_gain = p.joint_limit_gain;
  cp.range_lower = model.lower_limits();
  cp.range_upper = model.upper_limits();
  const int n = model.dof();
  const Vec2 r = planning::available_last_joint_range(cp.range_lower[n - 1], cp.range_upper[n - 1]);
  cp.range_lower[n - 1] = r[0];
  cp.range_upper[n - 1] = r[1];
  return cp;
}

}  // namespace

const char* to_string(RzeppaTeaching t) noexcept { return t == RzeppaTeaching::kFile ? "file" : "live"; }

const char* to_string(RzeppaPhase p) noexcept {
  switch (p) {
    case RzeppaPhase::kTeach:
      return "teach";
    case RzeppaPhase::kPlanning:
      return "planning";
    case RzeppaPhase::kApproach:
      return "approach";
    case RzeppaPhase::kConnect:
      return "connect";
    case RzeppaPhase::kOpen:
      return "open";
    case RzeppaPhase::kInsert:
      return "insert";
    case RzeppaPhase::kClose:
      return "close";
    case RzeppaPhase::kBack:
      return "back";
    case RzeppaPhase::kPivot:
      return "pivot";
    case RzeppaPhase::kDisconnect:
      return "disconnect";
    case RzeppaPhase::kDone:
      return "done";
    case RzeppaPhase::kFailed:
      return "failed";
  }
  return "?";
}

// ---- offline ----------------------------------------------------------------------------------------------------

namespace {

// Eqs. (7)–(10): the identification and the way poses, with the cell's options.
Result<RzeppaPlan> identify(const planning::ArcTeaching& teaching, const RzeppaAssemblyParams& p) {
  planning::ArcTeaching t = teaching;
  t.options.noise_sigma_m = p.teach_noise_m;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  t.options.psi_open_rad = p.psi_open_opt ? *p.psi_open_opt : nan;
  t.options.psi_close_rad = p.psi_close_opt ? *p.psi_close_opt : nan;
  t.options.connect_length_m = p.connect_length_m;
  t.options.arc_step_rad = p.arc_step_rad;
  t.options.line_step_m = p.line_step_m;
  t.options.operator_right_hint = p.operator_right;
  RzeppaPlan plan;
  plan.arc = planning::identify_arc(t);
  if (plan.arc.result != planning::ArcFitResult::kOk)
    return make_error(ErrorCode::kInvalidArgument, "identification refused the teaching (" +
                                                       std::string(planning::to_string(plan.arc.result)) +
                                                       "): " + plan.arc.reason);
  plan.way = planning::make_way_sequence(plan.arc, t.options);
  return plan;
}

}  // namespace

Result<RzeppaPlan> plan_rzeppa(const robot::RobotModel& model, const planning::ArcTeaching& teaching,
                               const JointVector& q_start, const RzeppaAssemblyParams& p, bool keep_start) {
  auto identified = identify(teaching, p);
  if (!identified) return identified.error();
  RzeppaPlan plan = std::move(*identified);
  const planning::ClikParams cp = clik_params(model, p);
  const int n = model.dof();
  auto clik = planning::make_clik(model, cp);
  if (!clik) return make_error(clik.error().code, "CLIK: " + clik.error().message);
  // "First, we position the robot in the initial pose" (L271): the CLIK to I from the arm's posture and from 48
  // fixed starts within 70 % of the limits; the reached posture farthest from the limits (planning::reach_pose).
  std::vector<JointVector> starts{q_start};
  Rng rng(7);
  for (int k = 0; k < 48; ++k) {
    JointVector q(n);
    for (int j = 0; j < n; ++j) q[j] = 0.7 * rng.uniform(cp.range_lower[j], cp.range_upper[j]);
    starts.push_back(q);
  }
  Result<JointVector> qI =
      keep_start ? Result<JointVector>(q_start) : planning::reach_pose(*clik, plan.way.poses.front(), starts);
  if (!qI)
    return make_error(ErrorCode::kNoSolution, "no posture reaches I within the joint limits: " + qI.error().message);
  // ε_t = 2 cm is the tracking's threshold (L275); the start itself is refined to 0.1 mm, 1e-4 (the tool must enter
  // the inner race on its axis: an I off by a centimetre meets the tool's chamfer, not its bore).
  planning::ClikParams fine = cp;
  fine.eps_t_m = 1e-4, fine.eps_r = 1e-4;
  auto fine_clik = planning::make_clik(model, fine);
  if (!fine_clik) return make_error(fine_clik.error().code, "CLIK: " + fine_clik.error().message);
  planning::ClikData fd = planning::make_clik_data(*fine_clik, *qI);
  for (int k = 0;
       k < 5000 && planning::clik_step(*fine_clik, plan.way.poses.front(), fd) == planning::ClikStatus::kMoved; ++k) {
  }
  // Eq. (10) tracked in three pieces: the connecting segments I–P (steps 1 and 3) to 1 mm and 0.002 (their poses
  // differ only in translation, so ε_t = 2 cm would record q_P up to 2 cm short of P along the tool axis: the tool
  // 2 cm out of the inner race when the cage opens, the rig unlatched at every pivot in the simulator), the arcs
  // with the seed's ε_t, ε_r (L393).
  planning::ClikParams line = cp;
  line.eps_t_m = 0.001, line.eps_r = 0.002;
  auto line_clik = planning::make_clik(model, line);
  if (!line_clik) return make_error(line_clik.error().code, "CLIK: " + line_clik.error().message);
  const std::array<int, 7>& mk = plan.way.marks;
  const auto piece = [&](const planning::ClikModel& m, const JointVector& from, int a, int b) {
    return planning::track_way_poses(m, from, std::vector<Iso3>(plan.way.poses.begin() + a, plan.way.poses.begin() + b),
                                     20000);
  };
  const int n_poses = int(plan.way.poses.size());
  planning::TrackedPath t1 = piece(*line_clik, fd.q, 0, mk[1] + 1);
  planning::TrackedPath t2 = t1.ok ? piece(*clik, t1.q.back(), mk[1] + 1, mk[5] + 1) : planning::TrackedPath{};
  planning::TrackedPath t3 = t2.ok ? piece(*line_clik, t2.q.back(), mk[5] + 1, n_poses) : planning::TrackedPath{};
  plan.tracked = t1;
  plan.tracked.ok = t1.ok && t2.ok && t3.ok;
  plan.tracked.reason = !t1.ok   ? "I-P: " + t1.reason
                        : !t2.ok ? "the arcs: " + t2.reason
                        : !t3.ok ? "P-I: " + t3.reason
                                 : "";
  for (const planning::TrackedPath* t : {&t2, &t3}) {
    plan.tracked.q.insert(plan.tracked.q.end(), t->q.begin(), t->q.end());
    plan.tracked.iterations += t->iterations;
    plan.tracked.max_error_t_m = std::max(plan.tracked.max_error_t_m, t->max_error_t_m);
    plan.tracked.max_error_r = std::max(plan.tracked.max_error_r, t->max_error_r);
    if (t->ok && t->min_limit_margin_rad < plan.tracked.min_limit_margin_rad)
      plan.tracked.min_limit_margin_rad = t->min_limit_margin_rad, plan.tracked.worst_joint = t->worst_joint;
  }
  if (!plan.tracked.ok) return make_error(ErrorCode::kNoSolution, "CLIK tracking of eq. (10): " + plan.tracked.reason);
  auto prim = planning::split_primitives(plan.tracked.q, plan.way.marks);
  if (!prim) return make_error(prim.error().code, prim.error().message);
  planning::RzeppaAssemblyOptions ao;
  ao.pivot_samples = p.pivot_samples;
  auto traj = planning::assemble(*prim, ao);
  if (!traj) return make_error(traj.error().code, traj.error().message);
  plan.trajectory = std::move(*traj);
  // Eq. (14) must stay inside the joint limits (Fig. 6 right).
  const JointVector lo = model.lower_limits(), hi = model.upper_limits();
  for (std::size_t i = 0; i < plan.trajectory.q.size(); ++i)
    for (int j = 0; j < n; ++j)
      if (plan.trajectory.q[i][j] < lo[j] || plan.trajectory.q[i][j] > hi[j]) {
        char b[160];
        std::snprintf(b, sizeof b, "the assembly of eq. (14) leaves joint %d's limits at waypoint %zu (%.3f rad)",
                      j + 1, i, plan.trajectory.q[i][j]);
        return make_error(ErrorCode::kNoSolution, b);
      }
  return plan;
}

Result<planning::ArcTeaching> read_taught_points(const std::string& path) {
  std::ifstream f(path);
  if (!f) return make_error(ErrorCode::kNotFound, path + ": cannot open the taught points");
  planning::ArcTeaching t;
  std::string line;
  int ln = 0;
  bool have_p = false;
  while (std::getline(f, line)) {
    ++ln;
    if (line.empty() || line[0] == '#') continue;
    std::string s = line;
    const bool is_p = s.rfind("p_teach,", 0) == 0;
    if (is_p) s = s.substr(8);
    std::replace(s.begin(), s.end(), ',', ' ');
    std::istringstream in(s);
    double x, y, z;
    std::string rest;
    if (!(in >> x >> y >> z) || (in >> rest) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      return make_error(ErrorCode::kParseError, path + ":" + std::to_string(ln) +
                                                    ":1: expected three finite numbers x,y,z" +
                                                    (is_p ? " after p_teach," : ""));
    if (is_p) {
      if (have_p)
        return make_error(ErrorCode::kParseError, path + ":" + std::to_string(ln) + ":1: p_teach given twice");
      t.B_t_P_teach = Vec3(x, y, z), have_p = true;
    } else {
      t.B_t_E.emplace_back(x, y, z);
    }
  }
  if (!have_p) return make_error(ErrorCode::kParseError, path + ": no p_teach line (the hand-guided start, L239)");
  if (t.B_t_E.empty()) return make_error(ErrorCode::kParseError, path + ": no taught points");
  return t;
}

Status write_taught_points(const std::string& path, const planning::ArcTeaching& t) {
  std::ofstream f(path);
  if (!f) return make_error(ErrorCode::kNotFound, path + ": cannot write the taught points");
  char b[128];
  f << "# cellmate rzeppa_assembly: taught end-effector positions (seed 004 eq. (6)), base frame, m\n";
  std::snprintf(b, sizeof b, "p_teach,%.9g,%.9g,%.9g\n", t.B_t_P_teach.x(), t.B_t_P_teach.y(), t.B_t_P_teach.z());
  f << b;
  for (const Vec3& x : t.B_t_E) {
    std::snprintf(b, sizeof b, "%.9g,%.9g,%.9g\n", x.x(), x.y(), x.z());
    f << b;
  }
  if (!f) return make_error(ErrorCode::kNotFound, path + ": write failed");
  return {};
}

// ---- construction -------------------------------------------------------------------------------------------

Result<std::unique_ptr<RzeppaAssemblyCell>> RzeppaAssemblyCell::create(const robot::RobotModel& model,
                                                                       const RzeppaAssemblyParams& p) {
  const auto bad = [](const std::string& m) {
    return make_error(ErrorCode::kInvalidArgument, "rzeppa_assembly: " + m);
  };
  if (model.dof() < 6) return bad("needs an arm of at least 6 joints (seed 004 §4.1)");
  if (!p.rotor_inertia.empty() && int(p.rotor_inertia.size()) != model.dof())
    return bad("rotor_inertia needs one value per joint (" + std::to_string(model.dof()) + ")");
  if (p.camera_sensor.empty()) return bad("no camera bound (role 'camera', the grey camera over the tool)");
  if (p.teaching == RzeppaTeaching::kFile && p.taught_points.empty())
    return bad("teaching: file needs taught_points (a CSV from an earlier live teaching)");
  if (!(p.tcp_speed_m_per_s > 0) || !(p.tcp_speed_limit_m_per_s > 0) || p.tcp_speed_m_per_s > p.tcp_speed_limit_m_per_s)
    return bad("tcp_speed must be > 0 and not above tcp_speed_limit");
  control::AdmittanceParams ap;
  ap.stiffness = p.stiffness, ap.damping = p.damping, ap.deadband = p.deadband;
  if (Status s = control::SupportAdmittance::validate_params(ap); !s) return bad(s.error().message);
  safety::WrenchTestParams wp;
  wp.tau_1[2] = p.tau_1z_N;
  wp.tau_2b = p.tau_2b, wp.tau_s = p.tau_s, wp.release_ratio = p.release_ratio;
  wp.max_hand_age_s = p.max_frame_age_s;
  if (Status s = safety::WrenchTests::validate_params(wp); !s) return bad(s.error().message);
  perception::HandDetectionParams hp;
  hp.width = p.image_width, hp.height = p.image_height;
  hp.axis_point_px = p.axis_point_px ? *p.axis_point_px : Vec2(0.5 * p.image_width, 0.5 * p.image_height);
  hp.annulus_min_px = p.annulus_min_px, hp.annulus_max_px = p.annulus_max_px;
  hp.stop_distance_px = p.stop_distance_px, hp.threshold = p.threshold, hp.min_blob_area_px = p.min_blob_area_px;
  if (Status s = perception::HandDetection::validate_params(hp); !s) return bad(s.error().message);

  robot::Inertial load;
  load.mass = p.payload_mass_kg;
  load.com = model.tool() * p.payload_com;
  const robot::RobotModel dyn = p.payload_mass_kg > 0 ? model.with_payload(load) : model;
  std::unique_ptr<RzeppaAssemblyCell> c(new RzeppaAssemblyCell(model, dyn));
  c->p_ = p;
  if (p.teaching == RzeppaTeaching::kFile) {
    auto t = read_taught_points(p.taught_points);
    if (!t) return make_error(t.error().code, t.error().message);
    c->stored_ = std::move(*t);
  }
  c->est_.emplace(dyn);
  c->adm_.emplace(Iso3::Identity(), ap);
  control::AdmittanceParams tp = ap;  // the live teaching's damper: K ≈ 0, its own B and deadband
  tp.stiffness = Vec6::Constant(1e-6), tp.damping = p.teach_damping, tp.deadband = p.teach_deadband;
  if (Status s = control::SupportAdmittance::validate_params(tp); !s) return bad("teach: " + s.error().message);
  c->teach_adm_.emplace(Iso3::Identity(), tp);
  c->wt_.emplace(wp);
  c->hd_.emplace(hp);
  c->otg_.emplace(model.dof(), 0.001);
  planning::ClikParams mp;  // Δp → Δq: one step of eq. (2) with Λ Δt = 1, no secondary task
  mp.dt_s = 1.0;
  mp.joint_limit_task = false;
  mp.eps_t_m = 1e-6, mp.eps_r = 1e-6;
  mp.max_joint_step_rad = 0.2;
  auto map = planning::make_clik(model, mp);
  if (!map) return bad(map.error().message);
  c->map_.emplace(*map);
  c->map_data_ = planning::make_clik_data(*c->map_, JointVector::Zero(model.dof()));
  c->taught_.reserve(std::size_t(p.teach_max_s / kCycle_s) + 2);
  return c;
}

Status RzeppaAssemblyCell::build_run(const JointVector& q_start) {
  const planning::ArcTeaching& teaching = stored_;
  std::vector<JointVector> way_out;
  JointVector q_plan = q_start;
  if (p_.teaching == RzeppaTeaching::kLive) {
    // After a live teaching the arm is engaged where the operator let go, near P: along the identified arc to P, then
    // out along the axis to I (a CLIK on poses every arc_step / line_step, to 1 mm and 0.002: the housing leaves the
    // tool the way it came in), and the CLIK of §5.3 starts from the posture it arrives in.
    auto first = identify(teaching, p_);  // the arc and I, for the way out (the CLIK of §5.3 comes after it)
    if (!first) return first.error();
    const planning::ArcIdentification& a = first->arc;
    robot::forward_kinematics(model_, q_start, kin_);
    const Vec3 d = a.B_T_S.inverse() * kin_.world_T_tool.translation();  // E in the identified F_S
    const double psi = std::atan2(d.y(), -d.z());
    // The turn about the flange axis the operator left is kept (free in the tool; turning it to the arc's Y tangent
    // between two recorded postures would move the housing off the centre): the poses are the arc's turned by φ0.
    const Mat3 R_rel = planning::arc_pose(a, psi).linear().transpose() * kin_.world_T_tool.linear();
    const Iso3 turn(Eigen::AngleAxisd(std::atan2(R_rel(1, 0), R_rel(0, 0)), Vec3::UnitZ()));
    std::vector<Iso3> line;
    const int na = std::max(1, int(std::ceil(std::abs(psi) / p_.arc_step_rad)));
    for (int k = 1; k <= na; ++k) line.push_back(planning::arc_pose(a, psi * (1.0 - double(k) / na)) * turn);
    const Iso3 from = line.back(), to = first->way.poses.front() * turn;
    const int m = std::max(1, int(std::ceil((to.translation() - from.translation()).norm() / p_.line_step_m)));
    for (int k = 1; k <= m; ++k) line.push_back(interpolate(from, to, double(k) / m));
    planning::ClikParams fp = clik_params(model_, p_);
    fp.eps_t_m = 0.001, fp.eps_r = 0.002;
    fp.joint_limit_task = false;  // no null-space drift between two recorded postures
    auto clik = planning::make_clik(model_, fp);
    if (!clik) return clik.error();
    const planning::TrackedPath out = planning::track_way_poses(*clik, q_start, line);
    if (!out.ok) return make_error(ErrorCode::kNoSolution, "the way out of the tool to I: " + out.reason);
    way_out = out.q;
    q_plan = out.q.back();
  }
  auto plan = plan_rzeppa(model_, teaching, q_plan, p_, p_.teaching == RzeppaTeaching::kLive);
  if (!plan && p_.teaching == RzeppaTeaching::kLive) {
    // From the posture the arm is in at I the assembly leaves the joint limits: the plan's own posture at I, reached
    // by a self-motion (the flange held at I).
    auto other = plan_rzeppa(model_, teaching, q_plan, p_);
    if (!other) return other.error();
    const std::vector<JointVector> sm = self_motion(model_, q_plan, other->trajectory.q.front(), p_.approach_step_rad);
    if ((sm.back() - other->trajectory.q.front()).norm() > 1e-3)
      return make_error(ErrorCode::kNoSolution, plan.error().message +
                                                    "; and the plan's posture at I is not reachable by a self-motion "
                                                    "from the arm's (another branch of the redundancy)");
    way_out.insert(way_out.end(), sm.begin(), sm.end());
    plan = std::move(other);
  }
  if (!plan) {
    // The identification's figures stay reportable when the plan after it fails (metrics(): the arc against the truth).
    if (auto id = identify(teaching, p_)) unplanned_arc_ = std::move(id->arc);
    return plan.error();
  }
  plan_.emplace(std::move(*plan));
  const planning::RzeppaTrajectory& T = plan_->trajectory;
  waypoints_.clear();
  segments_.clear();
  JointVector q_from = q_start;
  for (const JointVector& q : way_out) waypoints_.push_back(q);
  if (!way_out.empty()) q_from = way_out.back();
  // Then joint-linear to the q_I the plan chose (free space).
  const JointVector& qI = T.q.front();
  const double far = (qI - q_from).cwiseAbs().maxCoeff();
  const int steps = std::max(1, int(std::ceil(far / p_.approach_step_rad)));
  for (int k = 1; k <= steps; ++k) waypoints_.push_back(q_from + (qI - q_from) * (double(k) / steps));
  segments_.push_back({RzeppaPhase::kApproach, 0, 0, int(waypoints_.size())});
  // Eq. (14) with one change at the pivots: the CLIK visited P three times (eq. (11)) and left it in postures up to
  // ε_t apart and a few centirad of null space apart; T2c ends in the third, T2a starts from the first. Joined
  // joint-linearly, the two moved the housing centre 9 mm off the joint centre for 0.1 s at each pivot (the kinematic
  // test world). So each pivot T2d turns the first posture, reached from the third by a self-motion at P, and T3 is
  // preceded by the self-motion back.
  const int n = model_.dof();
  JointVector q_P1 = T.q.front();
  for (const planning::RzeppaSegment& s : T.segments)
    if (s.step == planning::RzeppaStep::k1) q_P1 = T.q[std::size_t(s.end - 1)];
  segments_.back().end = int(waypoints_.size());
  planning::RzeppaSegment two_b;  // the last T2b seen (its T2c follows it)
  for (const planning::RzeppaSegment& s : T.segments) {
    if (s.step == planning::RzeppaStep::k2b) two_b = s;
    const int begin = int(waypoints_.size());
    const int first = s.step == planning::RzeppaStep::k1 ? s.begin + 1 : s.begin;  // T.q[0] ends the approach
    if (s.step == planning::RzeppaStep::k2d) {
      const JointVector& from = waypoints_.back();
      JointVector to = q_P1;
      to[n - 1] = from[n - 1];
      for (const JointVector& q : self_motion(model_, from, to, p_.approach_step_rad)) waypoints_.push_back(q);
      for (int i = first; i < s.end; ++i) {
        JointVector q = q_P1;
        q[n - 1] = T.q[std::size_t(i)][n - 1];
        waypoints_.push_back(q);
      }
    } else if (s.step == planning::RzeppaStep::k2c && two_b.end > two_b.begin) {
      // T2c = T2b's second half (P … C) reversed: the closure event may come anywhere in T2b, and the arm must
      // reverse on the path it is on (the CLIK's own C → P record is another set of postures, up to ε_t and some
      // null space away: jumping into it moved the housing centre 4 mm off the centre in the jam test).
      const int p_in_2b = two_b.begin - 1 + (plan_->way.marks[3] - plan_->way.marks[2]);
      for (int i = two_b.end - 2; i >= p_in_2b; --i) waypoints_.push_back(T.q[std::size_t(i)]);
      segments_.back().mid = segments_.back().begin + (p_in_2b - two_b.begin);  // the 2b just added
    } else {
      if (s.step == planning::RzeppaStep::k3)  // back from the first posture at P to the third, where T3 starts
        for (const JointVector& q :
             self_motion(model_, waypoints_.back(), T.q[std::size_t(s.begin - 1)], p_.approach_step_rad))
          waypoints_.push_back(q);
      for (int i = first; i < s.end; ++i) waypoints_.push_back(T.q[std::size_t(i)]);
    }
    segments_.push_back({phase_of(s.step), s.ball, begin, int(waypoints_.size())});
  }
  auto seq = control::WaypointSequencer::create(waypoints_, {p_.delta_rad, control::SequencingMetric::kCorrected});
  if (!seq) return seq.error();
  seq_.emplace(std::move(*seq));
  adm_->set_support_pose(plan_->arc.B_T_S);
  adm_->reset();
  make_fig6_panels();
  return {};
}

// Seed 004 Fig. 6 as two report panels (kind "xy", hal::PanelView): left, the taught points and the identified arc in
// the identified plane (F_S's y, z; X is the normal), with I, P, O, C; right, the waypoints' joints as a fraction of
// their ranges (0 and 1: the limits), which the replay must stay inside (§5.3).
void RzeppaAssemblyCell::make_fig6_panels() {
  const planning::ArcIdentification& a = plan_->arc;
  const Iso3 S_T_B = a.B_T_S.inverse();
  std::string js;
  char b[96];
  const auto pt = [&](const Vec3& B_p, bool first) {
    const Vec3 q = S_T_B * B_p;
    std::snprintf(b, sizeof b, "%s[%.4f,%.4f]", first ? "" : ",", q.y(), q.z());
    js += b;
  };
  std::snprintf(b, sizeof b, "R %.4f m, plane RMS %.2f mm", a.radius_m, a.plane_rms_m * 1e3);
  js = "{\"id\": \"fig6_arc\", \"kind\": \"xy\", \"title\": \"identified arc and taught points in the arc's plane "
       "(seed 004 Fig. 6 left; ";
  js += b;
  js += ")\", \"x_label\": \"y_S (m)\", \"y_label\": \"z_S (m)\", \"equal\": true, \"series\": [";
  js += "{\"name\": \"taught points\", \"style\": \"points\", \"color\": \"#9e9e9e\", \"points\": [";
  const std::size_t m = stored_.B_t_E.size(), every = std::max<std::size_t>(1, m / 1500);
  for (std::size_t i = 0; i < m; i += every) pt(stored_.B_t_E[i], i == 0);
  js +=
      "]}, {\"name\": \"identified sphere (R) in the plane\", \"style\": \"line\", \"dash\": true, \"color\": "
      "\"#90caf9\", \"points\": [";
  for (int k = 0; k <= 120; ++k) {
    const double th = 2.0 * std::numbers::pi * k / 120.0;
    std::snprintf(b, sizeof b, "%s[%.4f,%.4f]", k ? "," : "", a.radius_m * std::sin(th), -a.radius_m * std::cos(th));
    js += b;
  }
  js += "]}, {\"name\": \"identified arc O-C\", \"style\": \"line\", \"color\": \"#1565c0\", \"points\": [";
  for (int k = 0; k <= 200; ++k) pt(planning::arc_point(a, a.psi_open + a.amplitude_rad() * k / 200.0), k == 0);
  js +=
      "]}, {\"name\": \"S, I, P, O, C\", \"style\": \"marks\", \"color\": \"#c62828\", \"labels\": [\"S\", \"I\", "
      "\"P\", \"O\", \"C\"], \"points\": [";
  pt(a.B_t_S, true), pt(a.B_t_I, false), pt(a.B_t_P, false), pt(planning::arc_point(a, a.psi_open), false),
      pt(planning::arc_point(a, a.psi_close), false);
  js += "]}]}";
  fig6_arc_json_ = std::move(js);

  const JointVector lo = model_.lower_limits(), hi = model_.upper_limits();
  js = "{\"id\": \"fig6_joints\", \"kind\": \"xy\", \"title\": \"the nominal trajectory's joints within their limits "
       "(seed 004 Fig. 6 right)\", \"x_label\": \"waypoint\", \"y_label\": \"(q - q_min) / (q_max - q_min)\", "
       "\"y_range\": [0, 1], \"series\": [";
  const std::size_t w = waypoints_.size(), step = std::max<std::size_t>(1, w / 600);
  for (int j = 0; j < model_.dof(); ++j) {
    std::snprintf(b, sizeof b, "%s{\"name\": \"q%d\", \"style\": \"line\", \"points\": [", j ? ", " : "", j + 1);
    js += b;
    for (std::size_t i = 0; i < w; i += step) {
      const double f = (waypoints_[i][j] - lo[j]) / (hi[j] - lo[j]);
      std::snprintf(b, sizeof b, "%s[%zu,%.4f]", i ? "," : "", i, f);
      js += b;
    }
    js += "]}";
  }
  js += "]}";
  fig6_joints_json_ = std::move(js);
  ++fig6_version_;
}

// ---- start / step ---------------------------------------------------------------------------------------------

void RzeppaAssemblyCell::start(const hal::CellInputs& in, hal::CellOutputs& out) {
  out.commands.resize(1);
  out.telemetry.robots.resize(1);
  const int n = model_.dof();
  JointVector q0 = JointVector::Zero(n);
  if (!in.robots.empty() && in.robots[0].q.size() == n && in.robots[0].q.allFinite()) q0 = in.robots[0].q;
  q_ref_ = q_meas_ = q0;
  dq_meas_ = dq_corr_ = JointVector::Zero(n);
  oin_ = control::OtgInput::make(n, p_.otg_max_velocity, p_.otg_max_acceleration, p_.otg_max_jerk);
  oin_.current_position = q0;
  oin_.target_position = q0;
  oout_.new_position = q0;
  oout_.new_velocity = oout_.new_acceleration = JointVector::Zero(n);
  ein_.q = q0, ein_.dq = dq_meas_, ein_.tau_measured = JointVector::Zero(n), ein_.tau_model = JointVector::Zero(n);
  out.commands[0].mode = hal::CommandMode::kPosition;
  out.commands[0].q_d = q0;
  out.commands[0].tau = JointVector::Zero(n);
  next_cycle_ = next_wrench_ = next_panel_ = in.time_s;
  teach_start_ = in.time_s;
  if (p_.teaching == RzeppaTeaching::kFile) {
    if (Status s = build_run(q0); !s) {
      failure_ = "rzeppa_assembly: " + s.error().message;
      phase_ = RzeppaPhase::kFailed;
      return;
    }
    plan_ready_ = true;
    phase_ = RzeppaPhase::kApproach;
  } else {
    phase_ = RzeppaPhase::kTeach;
  }
}

void RzeppaAssemblyCell::set_phase(RzeppaPhase p, hal::CellOutputs& out, double t) noexcept {
  if (p == phase_) return;
  if (p == RzeppaPhase::kConnect && assembly_start_ < 0) assembly_start_ = t;
  if (p == RzeppaPhase::kDone) assembly_end_ = t;
  phase_ = p;
  if (current_ball_ >= 2 && current_ball_ <= 6 &&
      (p == RzeppaPhase::kOpen || p == RzeppaPhase::kInsert || p == RzeppaPhase::kClose || p == RzeppaPhase::kBack ||
       p == RzeppaPhase::kPivot))
    out.emit(hal::EventKind::kTaskState, "%s (ball %s)", to_string(p), roman(current_ball_));
  else
    out.emit(hal::EventKind::kTaskState, "%s", to_string(p));
}

bool RzeppaAssemblyCell::map_to(const Iso3& target) noexcept {
  // Newton steps of eq. (2) (Λ Δt = 1): one step is first order, and a large correction (0.15 rad about S against a
  // jam) left the housing centre 2.6 mm off (R δθ²/2); a few more make it exact. No allocation.
  for (int k = 0; k < 6; ++k) {
    const planning::ClikStatus s = planning::clik_step(*map_, target, map_data_);
    if (s == planning::ClikStatus::kReached) return true;
    if (s != planning::ClikStatus::kMoved) return k > 0;
  }
  return true;
}

void RzeppaAssemblyCell::hold() noexcept {
  if (holding_) return;
  holding_ = true;
  q_ref_ = oout_.new_position;
}

int RzeppaAssemblyCell::segment_of(int index) const noexcept {
  for (std::size_t k = 0; k < segments_.size(); ++k)
    if (index >= segments_[k].begin && index < segments_[k].end) return int(k);
  return segments_.empty() ? -1 : int(segments_.size()) - 1;
}

void RzeppaAssemblyCell::step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept {
  const double t = in.time_s;
  const int n = model_.dof();
  const hal::RobotState* rs = in.robots.empty() ? nullptr : &in.robots[0];
  joints_ok_ = rs && rs->joints_valid && rs->q.size() == n && rs->dq.size() == n && rs->tau_J.size() == n &&
               rs->q.allFinite() && rs->dq.allFinite() && rs->tau_J.allFinite() &&
               t - rs->stamp_s <= p_.max_joint_age_s + 1e-9 && rs->stamp_s >= 0;
  if (joints_ok_) q_meas_ = rs->q, dq_meas_ = rs->dq;

  // The wrench estimate every 5 ms, averaged over 4 samples (L385). External torque = τ_model − τ_J (see the header).
  if (t + 1e-9 >= next_wrench_) {
    next_wrench_ += kWrench_s;
    ein_.valid = joints_ok_;
    if (joints_ok_) {
      ein_.q = rs->q, ein_.dq = rs->dq;
      JointVector inertial = robot::mass_matrix(dyn_, rs->q) * oout_.new_acceleration;
      for (int j = 0; j < n && j < int(p_.rotor_inertia.size()); ++j)
        inertial[j] += p_.rotor_inertia[std::size_t(j)] * oout_.new_acceleration[j];
      ein_.tau_model = -(robot::gravity_torques(dyn_, rs->q) + robot::coriolis_torques(dyn_, rs->q, rs->dq) + inertial);
      ein_.tau_measured = -rs->tau_J;
    }
    est_->step(ein_, eout_);
    wrench_ok_ =
        eout_.status == control::AdmittanceStatus::kOk || eout_.reason == control::AdmittanceReason::kWindowFilling;
    if (wrench_ok_) wrench_stamp_ = t;
  }
  if (t + 1e-9 >= next_cycle_) {
    next_cycle_ += kCycle_s;
    control_cycle(in, out, t);
  }

  // The jerk-limited generator at the servo rate (L385: Reflexxes between the 20 ms controller and the joints).
  oin_.target_position = q_ref_;
  oin_.target_velocity.setZero(n);
  const control::OtgResult r = otg_->update(oin_, oout_);
  if (r != control::OtgResult::kError) oout_.pass_to_input(oin_);
  out.commands[0].mode = hal::CommandMode::kPosition;
  if (oout_.new_position.size() == n && oout_.new_position.allFinite()) out.commands[0].q_d = oout_.new_position;
  out.commands[0].gripper_width_m = -1.0;
  out.task_state = to_string(phase_);
  publish(out, t);
}

void RzeppaAssemblyCell::control_cycle(const hal::CellInputs& in, hal::CellOutputs& out, double t) noexcept {
  if (!joints_ok_) {
    if (!holding_) {
      ++joint_holds_;
      out.emit(hal::EventKind::kSafety, "joint reading missing, stale or non-finite: holding");
    }
    hold();
    return;
  }
  if (plan_requested_ && plan_ready_ && phase_ == RzeppaPhase::kPlanning) {
    out.emit(hal::EventKind::kInfo, "identified: R %.4f m, S [%.4f %.4f %.4f] m, amplitude %.3f rad, %d points",
             plan_->arc.radius_m, plan_->arc.B_t_S.x(), plan_->arc.B_t_S.y(), plan_->arc.B_t_S.z(),
             plan_->arc.amplitude_rad(), plan_->arc.points);
    holding_ = false;
    q_ref_ = oout_.new_position;
    set_phase(RzeppaPhase::kApproach, out, t);
  }
  if (!failure_.empty() && phase_ != RzeppaPhase::kFailed) {
    out.emit(hal::EventKind::kInfo, "%.110s", failure_.c_str());
    set_phase(RzeppaPhase::kFailed, out, t);
  }
  switch (phase_) {
    case RzeppaPhase::kTeach:
      teach_cycle(out, t);
      return;
    case RzeppaPhase::kPlanning:
    case RzeppaPhase::kDone:
    case RzeppaPhase::kFailed:
      hold();
      return;
    default:
      run_cycle(in, out, t);
  }
}

void RzeppaAssemblyCell::teach_cycle(hal::CellOutputs& out, double t) noexcept {
  robot::forward_kinematics(model_, q_meas_, kin_);
  const Iso3 B_T_E = kin_.world_T_tool;
  // A pure damper about the nominal joint centre on the flange axis (see the header), the state reset each cycle.
  Iso3 B_T_S = B_T_E;
  B_T_S.translation() += p_.teach_pivot_m * B_T_E.linear().col(2);
  teach_adm_->set_support_pose(B_T_S);
  teach_adm_->reset();
  control::SupportAdmittance::Input ai;
  ai.valid = wrench_ok_;
  ai.B_T_E = B_T_E;
  ai.E_h_E = eout_.E_h_E;
  teach_adm_->step(ai, aout_);
  const bool pushed = aout_.h_adm.cwiseAbs().maxCoeff() > 0.0;
  if (pushed) guided_ = true, idle_since_ = -1.0;
  if (!pushed && idle_since_ < 0) idle_since_ = t;
  // Δp → Δq from the reference (the robot follows the hand).
  robot::forward_kinematics(model_, q_ref_, kin_);
  const Iso3 target = displaced(kin_.world_T_tool, aout_.B_dp_E);
  map_data_.q = q_ref_;
  JointVector q_next = q_ref_;
  if (map_to(target)) q_next = map_data_.q;
  control::limit_tcp_speed(model_, q_ref_, q_next, kCycle_s, p_.tcp_speed_m_per_s, kin_, tcp_);
  if (tcp_.valid) q_ref_ = tcp_.q;
  holding_ = false;
  if (!taught_.empty()) teach_path_ += (B_T_E.translation() - taught_.back()).norm();
  if (taught_.size() < taught_.capacity()) taught_.push_back(B_T_E.translation());
  if (guided_ && int(taught_.size()) >= p_.teach_min_points && teach_path_ >= p_.teach_min_path_m && idle_since_ >= 0 &&
      t - idle_since_ >= p_.teach_idle_s) {
    P_teach_ = B_T_E.translation();
    plan_requested_ = true;
    out.emit(hal::EventKind::kTaskState, "teaching ended: %zu points, %.2f m of path; identifying", taught_.size(),
             teach_path_);
    set_phase(RzeppaPhase::kPlanning, out, t);
    hold();
  } else if (t - teach_start_ > p_.teach_max_s) {
    failure_ = "rzeppa_assembly: the teaching did not end within teach_max";
  }
}

void RzeppaAssemblyCell::run_cycle(const hal::CellInputs&, hal::CellOutputs& out, double t) noexcept {
  const int idx = seq_->index();
  const int sk = segment_of(idx);
  if (sk < 0) return;
  const Segment& seg = segments_[std::size_t(sk)];
  current_ball_ = seg.ball;
  if (phase_ != RzeppaPhase::kInsert || seg.phase != RzeppaPhase::kOpen) set_phase(seg.phase, out, t);
  const safety::WrenchPhase wp = phase_ == RzeppaPhase::kConnect ? safety::WrenchPhase::kConnect
                                 : phase_ == RzeppaPhase::kClose ? safety::WrenchPhase::kClose
                                                                 : safety::WrenchPhase::kOther;
  if (wp != wt_->phase()) wt_->set_phase(wp);

  // ^S h_E of eqs. (15)–(16) from the measured pose and the identified support.
  robot::forward_kinematics(model_, q_meas_, kin_);
  const Iso3 B_T_E = kin_.world_T_tool;
  const Iso3 S_T_E = plan_->arc.B_T_S.inverse() * B_T_E;
  S_h_E_ = control::wrench_transform(S_T_E) * eout_.E_h_E;
  if (wrench_ok_) max_abs_S_h_ = max_abs_S_h_.cwiseMax(S_h_E_.cwiseAbs());

  safety::WrenchTests::Input wi;
  wi.time_s = t;
  wi.wrench_valid = wrench_ok_;
  wi.wrench_stamp_s = wrench_stamp_;
  wi.S_h_E = S_h_E_;
  wi.hand_valid = hand_valid_ && t - hand_stamp_ <= p_.max_frame_age_s;
  wi.hand_stamp_s = hand_stamp_;
  wi.hand_near = hand_near_ && phase_ != RzeppaPhase::kInsert;
  wt_->step(wi, wout_);
  if (wout_.transition) {
    if (wout_.state == safety::WrenchState::kSafetyStop) {
      if (wout_.reason == safety::WrenchReason::kOverload) {
        ++safety_stops_;
        if (wout_.axis >= 0) ++stop_axis_[std::size_t(wout_.axis)];
        out.emit(hal::EventKind::kSafety, "safety stop (tau_s, eq. (24)): %s = %.1f, %s",
                 wout_.axis >= 0 ? kAxis[wout_.axis] : "?", wout_.axis >= 0 ? S_h_E_[wout_.axis] : 0.0,
                 to_string(phase_));
      } else {
        out.emit(hal::EventKind::kSafety, "safety stop: %s", safety::to_string(wout_.reason));
      }
    } else if (wout_.state == safety::WrenchState::kHandStop) {
      ++hand_stops_;
      out.emit(hal::EventKind::kSafety, "vision stop: %s (d_h %.0f px)", safety::to_string(wout_.reason), hand_d_px_);
    } else {
      out.emit(hal::EventKind::kSafety, "resume: %s", safety::to_string(wout_.reason));
    }
  }
  if (wout_.event == safety::WrenchEvent::kPReached) {
    ++p_reached_events_;
    for (const Segment& s : segments_)
      if (s.phase == RzeppaPhase::kOpen) {
        out.emit(hal::EventKind::kInfo, "P reached (f_z %.1f N, eq. (20))", S_h_E_[2]);
        seq_->jump_to(s.begin);
        break;
      }
  } else if (wout_.event == safety::WrenchEvent::kClosureComplete) {
    ++closure_events_;
    for (const Segment& s : segments_)
      if (s.phase == RzeppaPhase::kBack && s.ball == seg.ball) {
        // "Reverse the motion to return towards P" (L353). Past P (in T2b's second half, the usual case near C): T2c
        // from its waypoint nearest the arm (T2c retraces that half). Before P (a jammed cage completes the closure
        // anywhere): on along T2b to P, then to the pivot.
        out.emit(hal::EventKind::kInfo, "closure complete (%s %.1f, eq. (23))",
                 wout_.axis >= 0 ? kAxis[wout_.axis] : "?", wout_.axis >= 0 ? S_h_E_[wout_.axis] : 0.0);
        if (seg.mid >= 0 && idx < seg.mid) {
          jump_at_ = seg.mid, jump_to_ = s.end;
          break;
        }
        int best = s.begin;
        double d_best = std::numeric_limits<double>::infinity();
        for (int k = s.begin; k < s.end; ++k) {
          const double d = (waypoints_[std::size_t(k)] - q_meas_).squaredNorm();
          if (d < d_best) d_best = d, best = k;
        }
        seq_->jump_to(best);
        break;
      }
  }

  // Requirement 4 (L114): the measured TCP speed.
  const double v = control::tcp_speed(model_, q_meas_, dq_meas_, kin_);
  if (std::isfinite(v)) peak_tcp_ = std::max(peak_tcp_, v);
  const bool too_fast = !(v <= p_.tcp_speed_limit_m_per_s);
  if (too_fast && tcp_over_since_ < 0) {
    ++tcp_stops_;
    out.emit(hal::EventKind::kSafety, "tcp speed %.3f m/s above %.2f m/s: holding", v, p_.tcp_speed_limit_m_per_s);
  }
  tcp_over_since_ = too_fast ? (tcp_over_since_ < 0 ? t : tcp_over_since_) : -1.0;
  if (wout_.stop || too_fast) {
    stopped_s_ += kCycle_s;
    if (wout_.state == safety::WrenchState::kHandStop) hand_stopped_s_ += kCycle_s;
    hold();
    return;
  }
  holding_ = false;

  // Waiting at O for the ball (step 2(a), L209: "the robot stays still until ball insertion").
  if (seg.phase == RzeppaPhase::kOpen && idx == seg.end - 1) {
    const double e = (waypoints_[std::size_t(idx)] + dq_corr_ - q_meas_).norm();
    if (phase_ == RzeppaPhase::kOpen && e < p_.delta_rad) {
      set_phase(RzeppaPhase::kInsert, out, t);
      inserted_used_ = inserted_events_;  // a hand that came and went before the cage was open is no insertion
    }
  }
  if (phase_ == RzeppaPhase::kInsert) {
    insert_s_ += kCycle_s;
    if (inserted_events_ > inserted_used_) {
      inserted_used_ = inserted_events_;
      ++balls_;
      out.emit(hal::EventKind::kTaskState, "ball %s inserted (the hand left the tool, L375): %d of 5", roman(seg.ball),
               balls_);
      seq_->jump_to(seg.end);
      set_phase(RzeppaPhase::kClose, out, t);
    }
  }

  // Admittance (eqs. (15)–(19)) → Δp → Δq by the IK controller at the current waypoint.
  control::SupportAdmittance::Input ai;
  ai.valid = wrench_ok_;
  ai.enabled = p_.admittance;
  ai.B_T_E = B_T_E;
  ai.E_h_E = eout_.E_h_E;
  adm_->step(ai, aout_);
  const int i = seq_->index();
  const JointVector& qi = waypoints_[std::size_t(i)];
  // The correction's rate limited in S (tcp_speed: 2 mm and 2 mm / R per cycle), so that every reference is an exact
  // posture of the displaced path: a 0.15 rad correction undone at once after a jam was freed, its joint step scaled
  // by the TCP limit, left the housing centre 3 mm off the joint centre (kinematic test world).
  const Vec6 want = p_.admittance && aout_.status == control::AdmittanceStatus::kOk ? aout_.S_dp : Vec6::Zero();
  Vec6 d = want - dp_applied_;
  const double lim_t = p_.tcp_speed_m_per_s * kCycle_s, lim_r = lim_t / std::max(plan_->arc.radius_m, 0.05);
  if (d.head<3>().norm() > lim_t) d.head<3>() *= lim_t / d.head<3>().norm();
  if (d.tail<3>().norm() > lim_r) d.tail<3>() *= lim_r / d.tail<3>().norm();
  dp_applied_ += d;
  dq_corr_.setZero(model_.dof());
  if (dp_applied_.cwiseAbs().maxCoeff() > 0.0) {
    // The displacement of the waypoint's own pose (the lever from S to it, not to the measured E: with a 0.18 rad
    // correction against a jam the two levers' 1 cm difference put the housing centre 2 mm off the centre).
    robot::forward_kinematics(model_, qi, kin_);
    const Iso3 Ti = kin_.world_T_tool;
    const Iso3 target = displaced(
        Ti, control::support_to_base_displacement(plan_->arc.B_T_S, plan_->arc.B_T_S.inverse() * Ti, dp_applied_));
    map_data_.q = qi;
    if (map_to(target)) dq_corr_ = map_data_.q - qi;
  }
  max_dq_corr_ = std::max(max_dq_corr_, dq_corr_.cwiseAbs().maxCoeff());

  JointVector q_next;
  if (phase_ == RzeppaPhase::kInsert) {
    q_next = qi + dq_corr_;
  } else {
    control::WaypointSequencer::Input si;
    si.q_measured = q_meas_;
    si.dq = dq_corr_;
    seq_->step(si, sout_);
    if (jump_at_ >= 0 && seq_->index() > jump_at_) {
      seq_->jump_to(jump_to_);
      jump_at_ = jump_to_ = -1;
    }
    q_next = sout_.q_ref;
    // The sequencer never leaves O by itself (L209): its test uses this cycle's Δq, the insert test above the last
    // cycle's, and once (seed 1, ball V) it passed O into the closing between the two.
    if (phase_ == RzeppaPhase::kOpen && seg.phase == RzeppaPhase::kOpen && seq_->index() > seg.end - 1) {
      seq_->jump_to(seg.end - 1);
      q_next = waypoints_[std::size_t(seg.end - 1)] + dq_corr_;
    }
    if (sout_.finished) {
      set_phase(RzeppaPhase::kDone, out, t);
      out.emit(hal::EventKind::kTaskState, "assembly complete: %d balls in %.1f s", balls_, t - assembly_start_);
    }
  }
  control::limit_tcp_speed(model_, q_ref_, q_next, kCycle_s, p_.tcp_speed_m_per_s, kin_, tcp_);
  if (tcp_.valid) q_ref_ = tcp_.q;
}

void RzeppaAssemblyCell::publish(hal::CellOutputs& out, double t) noexcept {
  hal::RobotTelemetry& tel = out.telemetry.robots[0];
  if (t + 1e-9 < next_panel_) return;
  next_panel_ += kPanel_s;
  robot::forward_kinematics(model_, q_ref_, kin_);
  tel.has_target = true;
  tel.O_T_EE_d = kin_.world_T_tool;
  robot::forward_kinematics(model_, q_meas_, kin_);
  tel.has_ee = true;
  tel.O_T_EE = kin_.world_T_tool;
  ++panel_version_;
  std::snprintf(wrench_json_.data(), wrench_json_.size(),
                "{\"id\": \"wrench_S\", \"kind\": \"scalars\", \"title\": \"support-frame wrench S_h_E (seed 004 "
                "Fig. 11 top), deadband %g N / %g N m\", \"unit\": \"N, N m\", \"values\": {\"fx\": %.3f, \"fy\": "
                "%.3f, \"fz\": %.3f, \"mx\": %.3f, \"my\": %.3f, \"mz\": %.3f}}",
                p_.deadband[0], p_.deadband[3], S_h_E_[0], S_h_E_[1], S_h_E_[2], S_h_E_[3], S_h_E_[4], S_h_E_[5]);
  const JointVector& d = dq_corr_;
  const auto dj = [&](int j) { return j < d.size() ? d[j] : 0.0; };
  std::snprintf(dq_json_.data(), dq_json_.size(),
                "{\"id\": \"dq\", \"kind\": \"scalars\", \"title\": \"admittance correction dq (seed 004 Fig. 11 "
                "bottom)\", \"unit\": \"rad\", \"values\": {\"q1\": %.5f, \"q2\": %.5f, \"q3\": %.5f, \"q4\": %.5f, "
                "\"q5\": %.5f, \"q6\": %.5f, \"q7\": %.5f}}",
                dj(0), dj(1), dj(2), dj(3), dj(4), dj(5), dj(6));
  out.telemetry.panels[0] = {std::string_view(wrench_json_.data()), panel_version_};
  out.telemetry.panels[1] = {std::string_view(dq_json_.data()), panel_version_};
  if (fig6_version_ > 0) {  // once per plan: the recorder logs a version once
    out.telemetry.panels[2] = {std::string_view(fig6_arc_json_), fig6_version_};
    out.telemetry.panels[3] = {std::string_view(fig6_joints_json_), fig6_version_};
  }
  if (truth_) (void)truth_(truth_now_);
}

// ---- perception (non-real-time side) ---------------------------------------------------------------------------

void RzeppaAssemblyCell::perceive(const hal::CellInputs& in, hal::CellOutputs&) {
  for (const hal::ImageView& im : in.images) {
    if (im.sensor_id != p_.camera_sensor || im.stamp_s <= hand_stamp_) continue;
    perception::HandDetection::Output ho;
    hd_->step(im, ho);
    hand_valid_ =
        ho.status != perception::HandStatus::kInvalidInput && ho.status != perception::HandStatus::kInternalError;
    hand_near_ = ho.stop;
    hand_d_px_ = ho.d_h_px;
    hand_stamp_ = im.stamp_s;
    if (bid_.step(ho)) ++inserted_events_;
  }
  if (plan_requested_ && !plan_ready_ && failure_.empty()) {
    stored_.B_t_E = taught_;
    stored_.B_t_P_teach = P_teach_;
    if (!p_.save_taught_points.empty())
      if (Status s = write_taught_points(p_.save_taught_points, stored_); !s) failure_ = s.error().message;
    if (Status s = build_run(q_meas_); !s)
      failure_ = "rzeppa_assembly: " + s.error().message;
    else
      plan_ready_ = true;
  }
}

// ---- outcome ---------------------------------------------------------------------------------------------------

const char* RzeppaAssemblyCell::failure() const noexcept {
  if (!failure_.empty()) return failure_.c_str();
  if (phase_ == RzeppaPhase::kDone) return nullptr;
  if (wt_ && wt_->state() == safety::WrenchState::kSafetyStop)
    return "rzeppa_assembly: blocked — a safety stop (tau_s, seed 004 eq. (24)) was never released";
  // Read at the end of a run: an assembly not finished is no success.
  static constexpr const char* kUnfinished[] = {"rzeppa_assembly: the run ended during the teaching",
                                                "rzeppa_assembly: the run ended while planning",
                                                "rzeppa_assembly: the run ended before the assembly began",
                                                "rzeppa_assembly: the run ended with the assembly unfinished"};
  switch (phase_) {
    case RzeppaPhase::kTeach:
      return kUnfinished[0];
    case RzeppaPhase::kPlanning:
      return kUnfinished[1];
    case RzeppaPhase::kApproach:
      return kUnfinished[2];
    default:
      return kUnfinished[3];
  }
}

std::vector<hal::Cell::Metric> RzeppaAssemblyCell::metrics() const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<Metric> m;
  m.push_back(
      {"assembly_time", assembly_end_ > 0 && assembly_start_ >= 0 ? assembly_end_ - assembly_start_ : nan, "s"});
  m.push_back({"completed", phase_ == RzeppaPhase::kDone ? 1.0 : 0.0, ""});
  m.push_back({"balls_inserted", double(balls_), ""});
  for (int a = 0; a < 6; ++a)
    m.push_back({std::string("max_wrench_") + kAxis[a], max_abs_S_h_[a], a < 3 ? "N" : "N m"});
  m.push_back({"safety_stops", double(safety_stops_), ""});
  for (int a = 0; a < 6; ++a)
    m.push_back({std::string("safety_stops_") + kAxis[a], double(stop_axis_[std::size_t(a)]), ""});
  m.push_back({"vision_stops", double(hand_stops_), ""});
  m.push_back({"tcp_speed_stops", double(tcp_stops_), ""});
  m.push_back({"joint_holds", double(joint_holds_), ""});
  m.push_back({"p_reached_events", double(p_reached_events_), ""});
  m.push_back({"closure_events", double(closure_events_), ""});
  m.push_back({"time_stopped", stopped_s_, "s"});
  m.push_back({"time_vision_stopped", hand_stopped_s_, "s"});
  m.push_back({"time_inserting", insert_s_, "s"});
  m.push_back({"peak_tcp_speed", peak_tcp_, "m/s"});
  m.push_back({"max_dq_correction", max_dq_corr_, "rad"});
  const planning::ArcIdentification* arc = plan_ ? &plan_->arc : unplanned_arc_ ? &*unplanned_arc_ : nullptr;
  m.push_back({"taught_points", double(arc ? arc->points : int(taught_.size())), ""});
  if (arc) {
    const planning::ArcIdentification& a = *arc;
    m.push_back({"identified_radius", a.radius_m, "m"});
    m.push_back({"identified_centre_x", a.B_t_S.x(), "m"});
    m.push_back({"identified_centre_y", a.B_t_S.y(), "m"});
    m.push_back({"identified_centre_z", a.B_t_S.z(), "m"});
    m.push_back({"identified_amplitude", a.amplitude_rad(), "rad"});
    m.push_back({"fit_radial_rms", a.radial_rms_m, "m"});
    if (plan_) {
      m.push_back({"trajectory_waypoints", double(plan_->trajectory.q.size()), ""});
      m.push_back({"clik_limit_margin", plan_->tracked.min_limit_margin_rad, "rad"});
    }
    if (truth_now_.valid) {
      m.push_back({"radius_error", a.radius_m - truth_now_.radius_m, "m"});
      m.push_back({"centre_error", (a.B_t_S - truth_now_.B_t_S).norm(), "m"});
      const double c = std::min(1.0, std::abs(a.plane_normal.dot(truth_now_.plane_normal.normalized())));
      m.push_back({"plane_normal_error", std::acos(c), "rad"});
    }
  }
  if (truth_now_.valid) {
    m.push_back({"balls_captured", double(truth_now_.balls_captured), ""});
    m.push_back({"balls_dropped", double(truth_now_.balls_dropped), ""});
    m.push_back({"operator_work", truth_now_.operator_work_J, "J"});
    m.push_back({"operator_guide_work", truth_now_.guide_work_J, "J"});
    m.push_back({"arm_work_on_joint", truth_now_.rig_work_J, "J"});
    // The manual baseline (stated in docs/rzeppa_assembly.md): the same joint, the same motions, the operator doing
    // what the arm did to the joint (lifting it, working against the tool and the cage) besides inserting the balls;
    // a teaching's guiding is not part of an assembly.
    const double assembly_op = truth_now_.operator_work_J - truth_now_.guide_work_J;
    const double manual = assembly_op + truth_now_.rig_work_J;
    m.push_back({"manual_baseline_work", manual, "J"});
    m.push_back({"operator_load_reduction", manual > 0 ? 1.0 - assembly_op / manual : nan, ""});
  }
  return m;
}

}  // namespace cellmate::cells
