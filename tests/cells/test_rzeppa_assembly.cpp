// tests/cells/test_rzeppa_assembly.cpp — seed 004's rzeppa_assembly cell against a small kinematic world (no
// MuJoCo): the arm follows q_d exactly, its joint torques carry the engagement spring of the housing centre on the
// true joint centre S (the rig of cellmate/sim in miniature), a synthetic grey image shows a white glove. The
// scenario tests (tests/cells/rzeppa*.sh) run the cell in the simulator.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/cells/rzeppa_assembly.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/dynamics.hpp"
#include "cellmate/robot/kinematics.hpp"

using namespace cellmate;
using namespace cellmate::cells;

namespace {

const robot::RobotModel& lwr4() {
  static const robot::RobotModel m = *robot::builtin_robot("lwr4");
  return m;
}

// The cell of seed 004 §8.1 as tests/planning/test_clik.cpp places it: S and R of L393, P 60° above S towards the
// base, the arc's plane across the base direction.
struct Truth {
  Vec3 S = Vec3(-0.432, -0.421, 0.448);  // seed 004 L393
  double R = 0.241;                      // seed 004 L393
  Vec3 z, y, x;                          // rig frame: z = P→S, x = the plane normal
  Truth() {
    const Vec3 h = Vec3(-S.x(), -S.y(), 0).normalized();
    const Vec3 across(-h.y(), h.x(), 0);
    const double el = 60.0 * M_PI / 180.0;
    const Vec3 p_dir = std::cos(el) * h + std::sin(el) * Vec3::UnitZ();  // S→P
    x = p_dir.cross(across).normalized();
    z = -p_dir;
    y = z.cross(x);
  }
};

planning::ArcTeaching teaching(const Truth& tr, std::uint64_t seed = 3) {
  planning::TeachingSimulation s;
  s.B_t_S = tr.S;
  s.radius_m = tr.R;
  s.p_direction = -tr.z;
  s.plane_normal = tr.x;
  s.psi_min = -0.85, s.psi_max = 0.85;  // amplitude 1.70 rad, seed 004 L393
  s.noise_sigma_m = 0.0005;
  s.seed = seed;
  return planning::simulate_teaching(s);
}

// A kinematic world: q = q_d, the engagement spring on the housing centre H = E + R z_E.
struct World {
  Truth tr;
  double k = 20000.0, clearance = 0.0005;
  bool latched = false;
  JointVector q, dq, ddq = JointVector::Zero(7);
  double t = 0.0;
  std::vector<std::uint8_t> image = std::vector<std::uint8_t>(1024 * 768, 10);
  bool hand = false;
  Vec6 F_H = Vec6::Zero();  // force on the housing at H, moment 0, world
  bool jammed = false;      // the cage locked at psi_lock (a misplaced ball, seed 004 L469): 600 N·m/rad about x
  double psi_lock = 0.0, peak_moment = 0.0;
  bool guiding = false;  // the operator's hand pulls E towards hand_target (a 1500 N/m spring, ≤ 60 N)
  Vec3 hand_target = Vec3::Zero();
  double hand_work = 0.0;
  double peak_force = 0.0;

  hal::CellInputs inputs() {
    hal::CellInputs in;
    in.time_s = t;
    in.period_s = 0.001;
    in.robots.resize(1);
    hal::RobotState& rs = in.robots[0];
    rs.stamp_s = t;
    rs.joints_valid = true;
    rs.q = q, rs.dq = dq;
    rs.tau_J = tau();
    hal::ImageView im;
    im.sensor_id = "cam";
    im.encoding = hal::ImageEncoding::kMono8;
    im.stamp_s = std::floor(t * 10.0) / 10.0;  // 10 Hz: the test's budget
    im.valid = true;
    im.width = 1024, im.height = 768;
    im.data = image.data();
    in.images.push_back(im);
    return in;
  }
  JointVector tau() {
    robot::KinematicsData kin;
    robot::forward_kinematics(lwr4(), q, kin);
    const Iso3 E = kin.world_T_tool;
    const Vec3 H = E * Vec3(0, 0, tr.R);
    const Vec3 d = H - tr.S;
    const double s = d.dot(tr.z);
    Vec3 f = Vec3::Zero();
    if (s >= 0) latched = true;
    // Pulled straight out along the tool axis: the cage lets go.
    if (latched && s < -2 * clearance && E.linear().col(2).dot(tr.z) > std::cos(0.07)) latched = false;
    if (latched || s > -0.03) {
      Vec3 dd = latched ? d : Vec3(d - s * tr.z);
      if (!latched && s > 0) dd = d;
      const double n = dd.norm();
      if (n > clearance) f = -k * (n - clearance) * dd / n;
    }
    peak_force = std::max(peak_force, f.norm());
    Vec6 w;
    w << f, (H - E.translation()).cross(f);
    if (jammed) {
      const Vec3 e = E.translation() - tr.S;
      const double psi = std::atan2(e.dot(tr.y), -e.dot(tr.z));
      const double m = -600.0 * (psi - psi_lock);
      peak_moment = std::max(peak_moment, std::abs(m));
      w.tail<3>() += m * tr.x;
    }
    if (guiding) {
      Vec3 fh = 1500.0 * (hand_target - E.translation());
      if (fh.norm() > 60.0) fh *= 60.0 / fh.norm();
      w.head<3>() += fh;
    }
    const Jacobian J = robot::tool_jacobian(lwr4(), kin);
    // The drive's torque: the arm's inverse dynamics (q̈ from the last two velocities) minus what the world applies.
    return robot::inverse_dynamics(lwr4(), q, dq, ddq) - J.transpose() * w;
  }
  void draw_hand(bool on) {
    if (on == hand) return;
    hand = on;
    std::fill(image.begin(), image.end(), std::uint8_t(10));
    if (!on) return;
    const int cx = 512, cy = 384 + 280;  // 220 px from A at its nearest: inside d_m = 300 px
    for (int v = 0; v < 768; ++v)
      for (int u = 0; u < 1024; ++u)
        if ((u - cx) * (u - cx) + (v - cy) * (v - cy) < 60 * 60) image[std::size_t(v) * 1024 + u] = 240;
  }
};

std::string temp_csv(const planning::ArcTeaching& t) {
  const std::string path = (std::filesystem::temp_directory_path() / "cellmate_rzeppa_taught.csv").string();
  EXPECT_TRUE(write_taught_points(path, t));
  return path;
}

RzeppaAssemblyParams file_params(const std::string& csv) {
  RzeppaAssemblyParams p;
  p.camera_sensor = "cam";
  p.teaching = RzeppaTeaching::kFile;
  p.taught_points = csv;
  p.teach_noise_m = 0.001;
  p.psi_open_opt = -0.85;
  p.psi_close_opt = 0.85;
  return p;
}

// The arm's start: near the plan's own q_I (what the scenario's initial_q gives), 0.05 rad off on three joints.
JointVector start_posture(const Truth& tr) {
  auto plan = plan_rzeppa(lwr4(), teaching(tr), JointVector::Zero(7), file_params("x"));
  EXPECT_TRUE(plan) << plan.error().message;
  JointVector q = plan->trajectory.q.front();
  q[1] -= 0.05, q[3] += 0.05, q[5] -= 0.05;
  return q;
}

}  // namespace

TEST(RzeppaPlan, ThePaperArcGivesAnAssemblyInsideTheJointLimits) {
  const Truth tr;
  const planning::ArcTeaching t = teaching(tr);
  const JointVector q0 = JointVector::Zero(7);
  RzeppaAssemblyParams p = file_params("x");
  auto plan = plan_rzeppa(lwr4(), t, q0, p);
  ASSERT_TRUE(plan) << plan.error().message;
  EXPECT_NEAR(plan->arc.radius_m, tr.R, 0.002);  // seed 004 L393: R = 0.241 m
  EXPECT_LT((plan->arc.B_t_S - tr.S).norm(), 0.003);
  EXPECT_NEAR(plan->arc.amplitude_rad(), 1.70, 1e-9);  // ψ_O, ψ_C set: seed 004 L393's 1.70 rad
  EXPECT_EQ(plan->trajectory.segments.size(), 22u);    // T1, 5 × (2a 2b 2c 2d), T3: eq. (14)
  EXPECT_GT(plan->tracked.min_limit_margin_rad, 0.0);
  std::printf("plan: %zu waypoints, CLIK margin %.3f rad, R %.4f m, S error %.2f mm\n", plan->trajectory.q.size(),
              plan->tracked.min_limit_margin_rad, plan->arc.radius_m, 1e3 * (plan->arc.B_t_S - tr.S).norm());
}

TEST(RzeppaPlan, TaughtPointsRoundTripAndBadFilesSayWhere) {
  const planning::ArcTeaching t = teaching(Truth{});
  const std::string path = temp_csv(t);
  auto back = read_taught_points(path);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->B_t_E.size(), t.B_t_E.size());
  EXPECT_LT((back->B_t_E[10] - t.B_t_E[10]).norm(), 1e-8);
  EXPECT_LT((back->B_t_P_teach - t.B_t_P_teach).norm(), 1e-8);
  const std::string bad = path + ".bad";
  {
    std::FILE* f = std::fopen(bad.c_str(), "w");
    std::fputs("p_teach,0,0,0\n0.1,0.2,0.3\n0.1,zz,0.3\n", f);
    std::fclose(f);
  }
  auto r = read_taught_points(bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find(bad + ":3:1:"), std::string::npos) << r.error().message;
  EXPECT_FALSE(read_taught_points(path + ".none"));
}

TEST(RzeppaAssemblyCell, RefusesAMissingCameraAndABadSpeed) {
  RzeppaAssemblyParams p = file_params(temp_csv(teaching(Truth{})));
  p.camera_sensor.clear();
  EXPECT_FALSE(RzeppaAssemblyCell::create(lwr4(), p));
  p.camera_sensor = "cam";
  p.tcp_speed_m_per_s = 0.3;  // above requirement 4's 0.25 m/s
  EXPECT_FALSE(RzeppaAssemblyCell::create(lwr4(), p));
}

// The whole assembly of eq. (14) in the kinematic world: every ball inserted by the (synthetic) hand, the cage
// opened, closed and pivoted five times, the TCP under 0.25 m/s, no safety stop; and step() allocates nothing.
TEST(RzeppaAssemblyCell, AssemblesFiveBallsInTheKinematicWorld) {
  World w;
  const std::string csv = temp_csv(teaching(w.tr));
  RzeppaAssemblyParams p = file_params(csv);
  auto cell = RzeppaAssemblyCell::create(lwr4(), p);
  ASSERT_TRUE(cell) << cell.error().message;
  w.q = start_posture(w.tr);
  w.dq = JointVector::Zero(7);
  hal::CellInputs in = w.inputs();
  hal::CellOutputs out;
  (*cell)->start(in, out);
  ASSERT_EQ((*cell)->phase(), RzeppaPhase::kApproach) << to_string((*cell)->phase());
  double insert_since = -1, last_frame = -1;
  long allocations = 0;
  int steps = 0;
  for (; steps < 200000 && !(*cell)->done(); ++steps) {
    w.t = steps * 0.001;
    in = w.inputs();
    if (in.images[0].stamp_s != last_frame) {
      last_frame = in.images[0].stamp_s;
      (*cell)->perceive(in, out);
    }
    const long before = test::allocation_count();
    (*cell)->step(in, out);
    allocations += test::allocation_count() - before;
    const JointVector q_prev = w.q;
    w.q = out.commands[0].q_d;
    const JointVector dq_prev = w.dq;
    w.dq = (w.q - q_prev) / 0.001;
    w.ddq = (w.dq - dq_prev) / 0.001;
    // The operator: 0.4 s after the cage is open, the hand comes in for 0.6 s, then leaves.
    const bool inserting = (*cell)->phase() == RzeppaPhase::kInsert;
    if (inserting && insert_since < 0) insert_since = w.t;
    if (!inserting) insert_since = -1;
    w.draw_hand(inserting && w.t - insert_since > 0.4 && w.t - insert_since < 1.0);
  }
  EXPECT_TRUE((*cell)->done()) << to_string((*cell)->phase()) << " at " << w.t;
  EXPECT_EQ((*cell)->balls_inserted(), 5);
  EXPECT_EQ(allocations, 0);
  double peak = 0, stops = -1, time = 0, fmax = 0;
  for (const auto& m : (*cell)->metrics()) {
    if (m.name == "peak_tcp_speed") peak = m.value;
    if (m.name == "safety_stops") stops = m.value;
    if (m.name == "assembly_time") time = m.value;
    if (m.name.rfind("max_wrench_f", 0) == 0) fmax = std::max(fmax, m.value);
  }
  EXPECT_LT(peak, 0.25);  // requirement 4, seed 004 L114
  EXPECT_EQ(stops, 0);
  // The plan follows the true arc: the wrench stays well below τ_s (measured: estimate 6.3 N, engagement peak 10.1 N;
  // 30.6 N with the connecting segments tracked to 1 mm; 36 N estimate before the pivots' self-motion).
  EXPECT_LT(fmax, 40.0);
  EXPECT_LT(w.peak_force, 45.0);
  std::printf("kinematic world: %.1f s assembly, peak TCP %.3f m/s, peak engagement force %.1f N\n", time, peak,
              w.peak_force);
}

// Seed 004 §5.2 live: the operator back-drives the arm along the arc three times (a spring from the hand on the true
// arc, with an off-plane wobble the CV joint allows), lets go at P; the cell identifies the arc from what it recorded,
// leaves the tool along its axis and assembles the joint.
TEST(RzeppaAssemblyCell, LiveTeachingIdentifiesTheArcAndAssembles) {
  World w;
  const Truth& tr = w.tr;
  RzeppaAssemblyParams p;
  p.camera_sensor = "cam";
  p.teaching = RzeppaTeaching::kLive;
  p.teach_noise_m = 0.001;
  p.psi_open_opt = -0.8;
  p.psi_close_opt = 0.8;
  auto cell = RzeppaAssemblyCell::create(lwr4(), p);
  ASSERT_TRUE(cell) << cell.error().message;
  // Start engaged at P: the plan's P posture of the stored arc (where an operator would have guided the arm).
  auto plan = plan_rzeppa(lwr4(), teaching(tr), JointVector::Zero(7), file_params("x"));
  ASSERT_TRUE(plan);
  for (const planning::RzeppaSegment& s : plan->trajectory.segments)
    if (s.step == planning::RzeppaStep::k1) w.q = plan->trajectory.q[std::size_t(s.end - 1)];
  {  // exactly at the true P
    planning::ClikParams cp;
    cp.eps_t_m = 1e-5, cp.eps_r = 1e-5;
    const planning::ClikModel m = *planning::make_clik(lwr4(), cp);
    planning::ClikData d = planning::make_clik_data(m, w.q);
    Iso3 P = robot::tool_pose(lwr4(), w.q);  // its turn about the flange axis kept, its axis on the true one
    P.linear() = Eigen::Quaterniond::FromTwoVectors(P.linear().col(2), tr.z).toRotationMatrix() * P.linear();
    P.translation() = tr.S - tr.R * tr.z;
    for (int k = 0; k < 3000 && planning::clik_step(m, P, d) == planning::ClikStatus::kMoved; ++k) {
    }
    w.q = d.q;
  }
  w.dq = JointVector::Zero(7);
  w.latched = true;
  hal::CellInputs in = w.inputs();
  hal::CellOutputs out;
  (*cell)->start(in, out);
  // The hand: ψ(t) from 0 to −0.85, +0.85, −0.85, 0 at 0.04 m/s along the arc, β(t) = 0.1 sin(2π 0.23 t).
  const double speed = 0.04 / tr.R;  // rad/s
  const double legs[4][2] = {{0, -0.85}, {-0.85, 0.85}, {0.85, -0.85}, {-0.85, 0}};
  double leg_t0 = 1.0, last_frame = -1, insert_since = -1;
  int leg = 0, steps = 0;
  long allocations = 0;
  for (; steps < 400000 && !(*cell)->done(); ++steps) {
    w.t = steps * 0.001;
    double psi = 0, beta = 0;
    w.guiding = false;
    if (leg < 4 && w.t >= 1.0) {
      const double T = std::abs(legs[leg][1] - legs[leg][0]) / speed;
      const double a = std::min(1.0, (w.t - leg_t0) / T);
      psi = legs[leg][0] + (legs[leg][1] - legs[leg][0]) * 0.5 * (1 - std::cos(M_PI * a));
      beta = 0.1 * std::sin(2 * M_PI * 0.23 * w.t) * (leg == 3 ? 1 - a : 1.0);
      w.hand_target = tr.S + tr.R * (-std::cos(psi) * std::cos(beta) * tr.z + std::sin(psi) * std::cos(beta) * tr.y +
                                     std::sin(beta) * tr.x);
      w.guiding = true;
      if (a >= 1.0) ++leg, leg_t0 = w.t;
    }
    in = w.inputs();
    if (in.images[0].stamp_s != last_frame) {
      last_frame = in.images[0].stamp_s;
      (*cell)->perceive(in, out);
    }
    const long before = test::allocation_count();
    (*cell)->step(in, out);
    allocations += test::allocation_count() - before;
    const JointVector q_prev = w.q;
    w.q = out.commands[0].q_d;
    const JointVector dq_prev = w.dq;
    w.dq = (w.q - q_prev) / 0.001;
    w.ddq = (w.dq - dq_prev) / 0.001;
    const bool inserting = (*cell)->phase() == RzeppaPhase::kInsert;
    if (inserting && insert_since < 0) insert_since = w.t;
    if (!inserting) insert_since = -1;
    w.draw_hand(inserting && w.t - insert_since > 0.4 && w.t - insert_since < 1.0);
  }
  ASSERT_TRUE((*cell)->plan().has_value())
      << to_string((*cell)->phase()) << " " << ((*cell)->failure() ? (*cell)->failure() : "");
  const planning::ArcIdentification& a = (*cell)->plan()->arc;
  std::printf(
      "live teaching: %d points, R %.4f m (true %.3f), centre error %.2f mm, normal error %.1f mrad; %s at %.1f s\n",
      a.points, a.radius_m, tr.R, 1e3 * (a.B_t_S - tr.S).norm(),
      1e3 * std::acos(std::min(1.0, std::abs(a.plane_normal.dot(tr.x)))), to_string((*cell)->phase()), w.t);
  EXPECT_NEAR(a.radius_m, tr.R, 0.003);
  EXPECT_LT((a.B_t_S - tr.S).norm(), 0.003);
  EXPECT_TRUE((*cell)->done()) << ((*cell)->failure() ? (*cell)->failure() : "");
  EXPECT_EQ((*cell)->balls_inserted(), 5);
  EXPECT_EQ(allocations, 0);
}

// Seed 004 L467–469, the paper's second experiment: a misplaced ball jams the cage after the close of ball III; the
// arm pushes into the jam, τ_s (eq. (24)) stops it; the operator frees the cage with their hand at the joint (the
// hammer); the arm resumes only once the wrench is back under τ_s and the hand has left (L375), and finishes.
TEST(RzeppaAssemblyCell, AJamStopsTheArmUntilTheOperatorFreesItAndTheHandLeaves) {
  World w;
  RzeppaAssemblyParams jp = file_params(temp_csv(teaching(w.tr)));
  auto cell = RzeppaAssemblyCell::create(lwr4(), jp);
  ASSERT_TRUE(cell);
  w.q = start_posture(w.tr);
  w.dq = JointVector::Zero(7);
  hal::CellInputs in = w.inputs();
  hal::CellOutputs out;
  (*cell)->start(in, out);
  double insert_since = -1, last_frame = -1, stop_at = -1, freed_at = -1, resumed_at = -1;
  bool jam_done = false;
  for (int steps = 0; steps < 200000 && !(*cell)->done(); ++steps) {
    w.t = steps * 0.001;
    in = w.inputs();
    if (in.images[0].stamp_s != last_frame) {
      last_frame = in.images[0].stamp_s;
      (*cell)->perceive(in, out);
    }
    (*cell)->step(in, out);
    for (int e = 0; e < out.event_count; ++e) {
      const std::string text = out.events[std::size_t(e)].text.data();
      if (text.rfind("safety stop (tau_s", 0) == 0 && stop_at < 0) stop_at = w.t;
      if (text.rfind("resume", 0) == 0 && freed_at > 0 && resumed_at < 0) resumed_at = w.t;
    }
    out.event_count = 0;
    const JointVector q_prev = w.q;
    w.q = out.commands[0].q_d;
    const JointVector dq_prev = w.dq;
    w.dq = (w.q - q_prev) / 0.001;
    w.ddq = (w.dq - dq_prev) / 0.001;
    // The jam: locked when ball III is in and the cage starts closing.
    if (!jam_done && !w.jammed && (*cell)->balls_inserted() == 2 && (*cell)->phase() == RzeppaPhase::kClose) {
      const Vec3 e = robot::tool_pose(lwr4(), w.q).translation() - w.tr.S;
      w.psi_lock = std::atan2(e.dot(w.tr.y), -e.dot(w.tr.z));
      w.jammed = true;
    }
    // The operator: 1 s after the stop, the hand at the joint for 1.5 s (the jam freed after 1 s of it), then away.
    const bool hammering = stop_at > 0 && w.t > stop_at + 1.0 && w.t < stop_at + 2.5;
    if (w.jammed && stop_at > 0 && w.t > stop_at + 2.0) w.jammed = false, jam_done = true, freed_at = w.t;
    const bool inserting = (*cell)->phase() == RzeppaPhase::kInsert;
    if (inserting && insert_since < 0) insert_since = w.t;
    if (!inserting) insert_since = -1;
    w.draw_hand(hammering || (inserting && w.t - insert_since > 0.4 && w.t - insert_since < 1.0));
  }
  EXPECT_GT(stop_at, 0.0);
  EXPECT_GT(resumed_at, stop_at + 2.5);  // not before the hand left
  EXPECT_TRUE((*cell)->done());
  EXPECT_EQ((*cell)->balls_inserted(), 5);
  double stops = 0, mx = 0;
  for (const auto& m : (*cell)->metrics()) {
    if (m.name == "safety_stops") stops = m.value;
    if (m.name == "max_wrench_mx") mx = m.value;
  }
  EXPECT_GE(stops, 1);
  EXPECT_GT(mx, 25.0);  // τ_s's moment (seed 004 L420) was exceeded
  std::printf("jam: stopped at %.2f s, freed at %.2f s, resumed at %.2f s, peak moment %.1f N m (estimate %.1f)\n",
              stop_at, freed_at, resumed_at, w.peak_moment, mx);
}
