// The Rzeppa rig (cellmate/sim/rzeppa_rig.hpp) and the scenario keys it came with: schema checks, the engagement
// statics against k (|d| − c), the stops and the jam's moments, the LWR's position servo with gravity compensation
// and what its tau_J carries, ball capture and drop, wait_still (a housing turning in place is not still), the guiding
// hand, determinism and pre_step's allocations. Every tolerance is stated where it is checked.
#include <mujoco/mujoco.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../support/alloc_counter.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/io/scenario.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/sim/cell_world.hpp"
#include "cellmate/sim/human.hpp"
#include "cellmate/sim/rzeppa_rig.hpp"
#include "cellmate/sim/simulation.hpp"

namespace cellmate::sim {
namespace {

constexpr double kR = 0.241;
const JointVector& q0() {
  static const JointVector q = [] {
    JointVector v = JointVector::Zero(7);
    v << 0.0, 0.6, 0.0, -1.2, 0.0, 0.7, 0.0;
    return v;
  }();
  return q;
}

std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
// Strings built by append: GCC 12's -Wrestrict / -Wstringop-overflow misfire on `"literal" + std::string` chains.
std::string vec(const Vec3& v) {
  std::string s = "[";
  s.append(num(v.x())).append(", ").append(num(v.y())).append(", ").append(num(v.z())).append("]");
  return s;
}

/// The support frame that puts the flange at q0 on the TRUE arc at ψ: F_S axes = R_F Rx(ψ)ᵀ, S = E + R z_F, moved
/// by `offset` (rig frame) and so that H lies `s` beyond S along z (s > 0: latched at the first step).
Iso3 support_at(double psi, const Vec3& offset = Vec3::Zero(), double s = 1e-6) {
  const robot::RobotModel m = robot::builtin_robot("lwr4")->with_base(pose_from_xyz_rpy(Vec3(0, 0, 0.7), Vec3::Zero()));
  const Iso3 F = robot::tool_pose(m, q0());
  Iso3 S = Iso3::Identity();
  S.linear() = F.linear() * AngleAxis(psi, Vec3::UnitX()).toRotationMatrix().transpose();
  S.translation() = F.translation() + (kR - s) * F.linear().col(2);
  S.translation() -= S.linear() * offset;  // H − S = +offset (plus the s along z_F)
  return S;
}

// The servo gains recommended in docs/rzeppa_rig.md (position-mode LWR at a 1 ms Euler step).
const std::string kServo =
    "servo: {kp: [60000, 60000, 30000, 30000, 15000, 10000, 10000], kv: [300, 300, 150, 150, 60, 40, 40], "
    "armature: [1.0, 1.0, 0.5, 0.5, 0.25, 0.15, 0.15], gravity_compensation: true}";

std::string scenario_text(const Iso3& W_T_S, const std::string& rig_extra = "", const std::string& extra = "",
                          double duration = 1.0) {
  const Vec3 rpy = rotation_to_rpy(W_T_S.linear());
  std::string s = "name: rig\ncell: demo\nduration: ";
  s.append(num(duration)).append("\nseed: 5\nrobots:\n");
  s.append("  - {id: lwr, model: lwr4, base: {xyz: [0, 0, 0.7]}, control_mode: position, ");
  s.append("initial_q: [0, 0.6, 0, -1.2, 0, 0.7, 0], ");
  s.append(kServo).append("}\nobjects:\n");
  s.append("  - {id: rig, kind: rzeppa_rig, held_by: [lwr], mass: 2.0, pose: {xyz: ");
  s.append(vec(W_T_S.translation())).append(", rpy: ").append(vec(rpy)).append("}, rzeppa: {");
  s.append(rig_extra).append("}}\n").append(extra);
  return s;
}

std::string ball_item(const char* id, const Vec3& at) {
  std::string s = "  - {id: ";
  s.append(id).append(", kind: item, shape: sphere, radius: 0.011, mass: 0.03, pose: {xyz: ");
  s.append(vec(at)).append("}}\n");
  return s;
}

io::Scenario load(const std::string& text) {
  const io::ScenarioResult r = io::load_scenario_string(text, "rig.yaml");
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.problems().front().to_string()) << "\n" << text;
  return r.ok() ? *r : io::Scenario{};
}

std::string first_problem(const std::string& text) {
  const io::ScenarioResult r = io::load_scenario_string(text, "rig.yaml");
  return r.ok() ? std::string("(accepted)") : r.problems().front().to_string();
}

/// A built world with its rig, kinematics current.
struct RigWorld {
  std::optional<CellWorld> world;
  std::optional<RzeppaRig> rig;
  explicit RigWorld(const io::Scenario& s) {
    auto w = CellWorld::build(s);
    EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message);
    world.emplace(std::move(*w));
    for (const io::ObjectSpec& o : s.objects)
      if (o.kind == io::ObjectKind::kRzeppaRig) {
        auto r = RzeppaRig::create(*world, o);
        EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
        rig.emplace(std::move(*r));
      }
    mj_forward(m(), d());
  }
  mjModel* m() { return world->world().model(); }
  mjData* d() { return world->world().data(); }
  /// One physics step with the rig's wrench (as Simulation does it).
  void step(double t, const RigHands& h = {}) {
    mj_step1(m(), d());
    rig->pre_step(m(), d(), t, h);
    mj_step2(m(), d());
  }
};

// ---- schema ------------------------------------------------------------------------------------------------

TEST(RzeppaRigSchema, NewKeysAreAcceptedAndRoundTrip) {
  const std::string text = scenario_text(support_at(0.0),
                                         "radius: 0.241, stiffness: 20000, clearance: 0.0005, balls: [b2], "
                                         "opening: [0, -0.04, 0.05], jam_ball: 1, unblock_time: 1.5, grip: [0.05, 0, "
                                         "-0.06]",
                                         "  - {id: b2, kind: item, shape: sphere, radius: 0.011, mass: 0.03, pose: "
                                         "{xyz: [0.9, 0.3, 0.1]}, albedo: 0.9}\n"
                                         "human:\n"
                                         "  avatar: {glove_albedo: 0.95}\n"
                                         "  script:\n"
                                         "    - {action: wait_still, object: rig, distance: 0.002, duration: 0.5, "
                                         "timeout: 3}\n"
                                         "    - {action: guide, object: rig, from: -0.8, to: 0.7, passes: 3, speed: "
                                         "0.05}\n");
  const io::Scenario s = load(text);
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[0].kind, io::ObjectKind::kRzeppaRig);
  EXPECT_EQ(s.objects[0].rzeppa.balls, std::vector<std::string>{"b2"});
  EXPECT_EQ(s.objects[0].rzeppa.jam_ball, 1);
  EXPECT_EQ(s.objects[1].shape, io::ItemShape::kSphere);
  EXPECT_DOUBLE_EQ(s.objects[1].albedo, 0.9);
  EXPECT_TRUE(s.robots[0].servo.gravity_compensation);
  EXPECT_EQ(s.robots[0].servo.kp.size(), 7u);
  EXPECT_DOUBLE_EQ(s.human->avatar.glove_albedo, 0.95);
  EXPECT_EQ(s.human->script[0].type, io::ActionType::kWaitStill);
  EXPECT_EQ(s.human->script[1].type, io::ActionType::kGuide);
  EXPECT_EQ(s.human->script[1].passes, 3);
  const io::ScenarioResult back = io::load_scenario_string(io::to_yaml(s), "back.yaml");
  ASSERT_TRUE(back.ok()) << back.problems().front().to_string() << io::to_yaml(s);
  EXPECT_EQ(io::to_yaml(*back), io::to_yaml(s));
}

TEST(RzeppaRigSchema, BadKeysAreRefusedWithPositions) {
  // A misspelt rig key: did-you-mean at line:column.
  const std::string bad = first_problem(scenario_text(support_at(0.0), "stifness: 100"));
  EXPECT_NE(bad.find("rig.yaml:8:"), std::string::npos) << bad;
  EXPECT_NE(bad.find("did you mean 'stiffness'"), std::string::npos) << bad;
  // servo on a torque robot.
  const std::string torque =
      first_problem("name: t\ncell: demo\nduration: 1\nrobots:\n  - {id: a, model: lwr4, servo: {kp: 100}}\n");
  EXPECT_NE(torque.find("rig.yaml:5:"), std::string::npos) << torque;
  EXPECT_NE(torque.find("servo applies to a robot in control_mode position"), std::string::npos) << torque;
  // A gain list of the wrong length.
  const std::string len = first_problem(
      "name: t\ncell: demo\nduration: 1\nrobots:\n  - {id: a, model: lwr4, control_mode: position, servo: {kp: [1, "
      "2]}}\n");
  EXPECT_NE(len.find("need 1 or 7"), std::string::npos) << len;
  // jam_ball beyond the balls.
  const std::string jam = first_problem(scenario_text(support_at(0.0), "jam_ball: 2"));
  EXPECT_NE(jam.find("jam_ball is 2, but the rig has 0 balls"), std::string::npos) << jam;
  // Held by an unknown robot.
  std::string unknown = scenario_text(support_at(0.0));
  const std::size_t at = unknown.find("held_by: [lwr]");
  ASSERT_NE(at, std::string::npos);
  unknown[at + 12] = 'x';  // held_by: [lwx]
  const std::string u = first_problem(unknown);
  EXPECT_NE(u.find("unknown robot 'lwx'"), std::string::npos) << u;
  EXPECT_NE(u.find("did you mean 'lwr'"), std::string::npos) << u;
  // A ball that is not a sphere item; a second rig; guide on a non-rig.
  const std::string ball = first_problem(scenario_text(
      support_at(0.0), "balls: [b]", "  - {id: b, kind: item, size: [0.02, 0.02, 0.02], pose: {xyz: [1, 1, 0.1]}}\n"));
  EXPECT_NE(ball.find("must be a free sphere item"), std::string::npos) << ball;
  const std::string two = first_problem(
      scenario_text(support_at(0.0), "", "  - {id: rig2, kind: rzeppa_rig, held_by: [lwr], pose: {xyz: [1, 1, 1]}}\n"));
  EXPECT_NE(two.find("at most one per scenario"), std::string::npos) << two;
  const std::string albedo =
      first_problem("name: t\ncell: demo\nduration: 1\nrobots:\n  - {id: a, model: lwr4, albedo: 1.5}\n");
  EXPECT_NE(albedo.find("albedo is 1.5, must be in [0, 1]"), std::string::npos) << albedo;
}

// The appearance keys reach the cameras' per-geom table: robot albedo, the rig's dark tool (0.1) and its housing
// (0.6), an object's albedo override, and the operator's gloves.
TEST(RzeppaRigSchema, AlbedoKeysReachTheSceneAppearance) {
  std::string text = scenario_text(support_at(0.0), "", ball_item("b2", Vec3(1, 1, 0.5)));
  const std::size_t at = text.find("control_mode: position");
  ASSERT_NE(at, std::string::npos);
  text.insert(at, "albedo: 0.3, ");
  text.append("human:\n  start: {xyz: [2, 2, 0]}\n  avatar: {glove_albedo: 0.95}\n");
  io::Scenario s = load(text);
  s.objects[1].albedo = 0.9;  // the ball
  CellMjcfExtras ex;
  ex.bodies.push_back(human_mjcf(*s.human));
  auto w = CellWorld::build(s, ex);
  ASSERT_TRUE(w.ok()) << w.error().message;
  const mjModel* m = w->world().model();
  const auto albedo = [&](const char* geom) {
    const int g = mj_name2id(m, mjOBJ_GEOM, geom);
    EXPECT_GE(g, 0) << geom;
    return g < 0 ? -1.0f : w->appearance().geoms[std::size_t(g)].albedo;
  };
  EXPECT_FLOAT_EQ(albedo("rig_tool"), 0.1f);
  EXPECT_FLOAT_EQ(albedo("rig_support"), 0.1f);
  EXPECT_FLOAT_EQ(albedo("rig_housing"), 0.6f);
  EXPECT_FLOAT_EQ(albedo("b2_geom"), 0.9f);
  const int link_geom = m->body_geomadr[w->robots()[0].binding.body_id[3]];
  ASSERT_GE(link_geom, 0);
  EXPECT_FLOAT_EQ(w->appearance().geoms[std::size_t(link_geom)].albedo, 0.3f);
  auto hb = bind_human(m);
  ASSERT_TRUE(hb.ok());
  SceneAppearance app = w->appearance();
  human_appearance(m, *hb, app, static_cast<float>(s.human->avatar.glove_albedo));
  EXPECT_FLOAT_EQ(app.geoms[std::size_t(hb->geom[std::size_t(HumanSegment::kHandR)])].albedo, 0.95f);
  EXPECT_FLOAT_EQ(app.geoms[std::size_t(hb->geom[std::size_t(HumanSegment::kForearmR)])].albedo, 0.45f);
}

// ---- statics -----------------------------------------------------------------------------------------------

TEST(RzeppaRig, OnTheArcNoWrenchAndTwoMillimetresGiveKTimesOnePointFive) {
  {  // on the arc at ψ = 0: latched at once, |d| = 1 µm < clearance: no wrench
    RigWorld w(load(scenario_text(support_at(0.0))));
    w.rig->pre_step(w.m(), w.d(), 0.0, {});
    const RzeppaRigTruth& t = w.rig->truth();
    EXPECT_EQ(t.state, RigState::kLatched);
    EXPECT_NEAR(t.psi_rad, 0.0, 1e-9);
    EXPECT_NEAR(t.beta_rad, 0.0, 1e-9);
    EXPECT_LT(t.W_f_H.norm(), 1e-9);
    EXPECT_LT(t.W_m_H.norm(), 1e-9);
  }
  {  // H 2 mm off S along x (radially, across the tool): k (2 − 0.5) mm = 30 N ± 1 %, pointing back to S
    RigWorld w(load(scenario_text(support_at(0.0, Vec3(0.002, 0, 0)))));
    w.rig->pre_step(w.m(), w.d(), 0.0, {});
    const RzeppaRigTruth& t = w.rig->truth();
    EXPECT_EQ(t.state, RigState::kLatched);
    EXPECT_NEAR(t.S_f_H.x(), -20000.0 * 0.0015, 0.01 * 30.0);
    EXPECT_NEAR(t.S_f_H.norm(), 30.0, 0.3);
    // Applied on the last link at its COM: the same force, and the moment of a force at H.
    const int body = w.world->robots()[0].binding.body_id.back();
    const Vec3 f(w.d()->xfrc_applied[6 * body], w.d()->xfrc_applied[6 * body + 1], w.d()->xfrc_applied[6 * body + 2]);
    EXPECT_LT((f - t.W_f_H).norm(), 1e-12);
  }
  {  // beyond close_stop by 0.05 rad: −k_s · 0.05 = −15 N·m about x (± 1e-6 relative), no force
    RigWorld w(load(scenario_text(support_at(0.85))));
    w.rig->pre_step(w.m(), w.d(), 0.0, {});
    const RzeppaRigTruth& t = w.rig->truth();
    EXPECT_NEAR(t.psi_rad, 0.85, 1e-9);
    EXPECT_EQ(t.state, RigState::kLatched);
    EXPECT_NEAR(t.S_m_H.x(), -300.0 * 0.05, 15.0 * 1e-6);
    EXPECT_NEAR(t.S_m_H.y(), 0.0, 1e-9);
    EXPECT_LT(t.W_f_H.norm(), 1e-9);
  }
  {  // inserting (s < 0, not yet latched): the axial part is not sprung; across the axis the lead-in's clearance,
     // 0.5 mm + 4 mm · (1 cm / 3 cm) at s = −1 cm: −k (2 − 1.833) mm = −3.33 N (± 1 %)
    RigWorld w(load(scenario_text(support_at(0.0, Vec3(0.002, 0, 0), -0.01))));
    w.rig->pre_step(w.m(), w.d(), 0.0, {});
    const RzeppaRigTruth& t = w.rig->truth();
    EXPECT_EQ(t.state, RigState::kInserting);
    const double c_lat = 0.0005 + 0.004 * (0.01 / 0.03);
    EXPECT_NEAR(t.S_f_H.x(), -20000.0 * (0.002 - c_lat), 0.034);
    EXPECT_NEAR(t.S_f_H.z(), 0.0, 1e-9);
  }
  {  // passing by 2 cm off the axis within the insert depth: not engaged (beyond the 4.5 mm lead-in)
    RigWorld w(load(scenario_text(support_at(0.0, Vec3(0.02, 0, 0), -0.01))));
    w.rig->pre_step(w.m(), w.d(), 0.0, {});
    EXPECT_EQ(w.rig->truth().state, RigState::kFree);
    EXPECT_LT(w.rig->truth().W_f_H.norm(), 1e-12);
  }
  {  // free: 5 cm before the tool
    RigWorld w(load(scenario_text(support_at(0.0, Vec3(0.002, 0, 0), -0.05))));
    w.rig->pre_step(w.m(), w.d(), 0.0, {});
    EXPECT_EQ(w.rig->truth().state, RigState::kFree);
    EXPECT_LT(w.rig->truth().W_f_H.norm(), 1e-12);
  }
}

// ---- the servo with gravity compensation ---------------------------------------------------------------------

/// Steps a no-cell simulation (the position servo holds initial_q) for `seconds`.
std::unique_ptr<Simulation> hold(const std::string& text, double seconds) {
  auto sim = Simulation::create(load(text));
  EXPECT_TRUE(sim.ok()) << (sim.ok() ? "" : sim.error().message);
  if (!sim) return nullptr;
  (*sim)->attach(nullptr);
  (*sim)->run(std::int64_t(std::llround(seconds / 1e-3)));
  return std::move(*sim);
}

TEST(RzeppaRig, GravityCompensatedServoHoldsAndTauJCarriesTheRigForce) {
  const std::string sensors = "sensors:\n  - {id: joints, kind: joint_state, robot: lwr, rate: 1000}\n";
  // On the arc: steady error < 1e-4 rad, tau_J = the true gravity torques (arm + housing) within 0.05 N·m, and
  // no rig force (|d| stays inside the 0.5 mm clearance).
  auto sim = hold(scenario_text(support_at(0.0), "", sensors), 1.0);
  ASSERT_TRUE(sim);
  const CellWorld& w = sim->world();
  const RobotBinding& b = w.robots()[0].binding;
  const mjData* d = w.world().data();
  const hal::RobotState& st = sim->inputs().robots[0];
  for (int j = 0; j < 7; ++j) {
    EXPECT_LT(std::abs(st.q[j] - q0()[j]), 1e-4) << "joint " << j;
    EXPECT_NEAR(st.tau_J[j], d->qfrc_bias[b.dof_adr[std::size_t(j)]], 0.05) << "joint " << j;
  }
  ASSERT_NE(sim->rzeppa_rig(), nullptr);
  EXPECT_EQ(sim->rzeppa_rig()->truth().state, RigState::kLatched);
  EXPECT_LT(sim->rzeppa_rig()->truth().W_f_H.norm(), 1e-9);

  // S 1 mm off H across the tool: ~10 N on the housing; tau_J − g(q) = −J_Hᵀ F within 5 % of |J_Hᵀ F|.
  auto push = hold(scenario_text(support_at(0.0, Vec3(0.001, 0, 0)), "", sensors), 1.0);
  ASSERT_TRUE(push);
  const CellWorld& pw = push->world();
  mjModel* pm = const_cast<mjModel*>(pw.world().model());
  mjData* pd = const_cast<mjData*>(pw.world().data());
  const RzeppaRigTruth& t = push->rzeppa_rig()->truth();
  EXPECT_GT(t.W_f_H.norm(), 4.0);  // 10 N at first; the servo gives way (springs in series)
  EXPECT_LT(t.W_f_H.norm(), 10.01);
  std::vector<mjtNum> jacp(std::size_t(3 * pm->nv));
  const Vec3 H = pw.object_pose("rig")->translation() + t.W_d;
  const int body = pw.robots()[0].binding.body_id.back();
  mj_jac(pm, pd, jacp.data(), nullptr, H.data(), body);
  const RobotBinding& pb = pw.robots()[0].binding;
  Eigen::VectorXd jtf(7), meas(7);
  for (int j = 0; j < 7; ++j) {
    const int dof = pb.dof_adr[std::size_t(j)];
    jtf[j] = 0;
    for (int r = 0; r < 3; ++r) jtf[j] += jacp[std::size_t(r * pm->nv + dof)] * t.W_f_H[r];
    meas[j] = push->inputs().robots[0].tau_J[j] - pd->qfrc_bias[dof];
  }
  EXPECT_LT((meas + jtf).norm(), 0.05 * jtf.norm())
      << "tau_J - g: " << meas.transpose() << "\n-J^T F: " << (-jtf).transpose();
}

/// Pushes the housing at H with 20 N along each rig axis in turn (xfrc_applied on the housing body, which the rig
/// never writes), 0.6 s each after a 0.3 s settle, and returns the displacement of H per axis (m, the component along
/// the push). q_d stays fixed (no cell): what the admittance's environment model must take as the arm's stiffness.
Vec3 displacement_under_push(const std::string& text, double force) {
  auto sim = Simulation::create(load(text));
  EXPECT_TRUE(sim.ok()) << (sim.ok() ? "" : sim.error().message);
  Vec3 out = Vec3::Zero();
  if (!sim) return out;
  Simulation& x = **sim;
  x.attach(nullptr);
  x.run(300);
  mjModel* m = x.world().world().model();
  mjData* d = x.world().world().data();
  const int housing = mj_name2id(m, mjOBJ_BODY, "rig_housing");
  const int site = x.world().robots()[0].binding.tool_site;
  const Mat3 RS = x.rzeppa_rig()->truth().W_T_S.linear();
  const auto H = [&] {
    const Mat3 Rf = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * site);
    return Vec3(Vec3(d->site_xpos[3 * site], d->site_xpos[3 * site + 1], d->site_xpos[3 * site + 2]) + kR * Rf.col(2));
  };
  for (int axis = 0; axis < 3; ++axis) {
    const Vec3 H0 = H();
    const Vec3 f = force * RS.col(axis);
    const Vec3 com(d->xipos[3 * housing], d->xipos[3 * housing + 1], d->xipos[3 * housing + 2]);
    const Vec3 mom = (H0 - com).cross(f);
    for (int i = 0; i < 3; ++i) d->xfrc_applied[6 * housing + i] = f[i], d->xfrc_applied[6 * housing + 3 + i] = mom[i];
    x.run(600);
    out[axis] = (H() - H0).dot(RS.col(axis));
    for (int i = 0; i < 6; ++i) d->xfrc_applied[6 * housing + i] = 0.0;
    x.run(600);
  }
  return out;
}

// The arm's stiffness at H with the recommended servo (docs/rzeppa_rig.md): a real LWR in position mode moves < 1 mm
// under 20 N; latched, the engagement spring adds its 20 kN/m in parallel beyond the 0.5 mm clearance (60 N pushes).
TEST(RzeppaRig, StiffnessAtTheHousingCentre) {
  const Vec3 free = displacement_under_push(scenario_text(support_at(0.0, Vec3(0, 0, -0.05)), "", "", 5.0), 20.0);
  const Vec3 free60 = displacement_under_push(scenario_text(support_at(0.0, Vec3(0, 0, -0.05)), "", "", 5.0), 60.0);
  const Vec3 latched = displacement_under_push(scenario_text(support_at(0.0), "", "", 5.0), 60.0);
  std::printf(
      "rig stiffness at H along rig x y z: arm alone, 20 N: %.0f %.0f %.0f N/m (%.3f %.3f %.3f mm); 60 N: %.3f "
      "%.3f %.3f mm; arm + engagement, 60 N: %.3f %.3f %.3f mm\n",
      20 / free.x(), 20 / free.y(), 20 / free.z(), 1e3 * free.x(), 1e3 * free.y(), 1e3 * free.z(), 1e3 * free60.x(),
      1e3 * free60.y(), 1e3 * free60.z(), 1e3 * latched.x(), 1e3 * latched.y(), 1e3 * latched.z());
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(free[i], 0.0) << i;
    EXPECT_LT(free[i], 1e-3) << i;          // < 1 mm under 20 N
    EXPECT_LT(latched[i], free60[i]) << i;  // the engagement stiffens it
  }
}

// ---- balls, jam --------------------------------------------------------------------------------------------

TEST(RzeppaRig, BallCapturedAtTheOpeningDropsElsewhereAndTheJamLocksUntilTapped) {
  const Iso3 S = support_at(-0.9);
  const Vec3 opening = S * Vec3(0, -0.04, 0.05);
  const Vec3 far = opening + Vec3(0.1, 0, 0);
  std::string balls = ball_item("b2", opening);
  balls.append(ball_item("b3", far));
  RigWorld w(load(scenario_text(S, "balls: [b2, b3], jam_ball: 1", balls)));
  RzeppaRig& rig = *w.rig;
  RigHands hands;
  hands.valid = true;
  hands.hand = {Vec3(5, 5, 1), Vec3(5, 5, 1)};  // far from S
  hands.carried_ball = 1;                       // b3 in the hand at first: released later
  w.step(0.0, hands);
  const RzeppaRigTruth& t = rig.truth();
  ASSERT_EQ(t.captured.size(), 1u);  // b2 at the opening with the cage open (ψ = open_stop)
  EXPECT_EQ(t.captured[0].ball, 0);
  hands.carried_ball = -1;
  double time = 0.0;
  for (int k = 1; k <= 600; ++k) w.step(time = k * 1e-3, hands);  // 0.6 s: b3 falls from ~0.5 m
  EXPECT_EQ(t.captured.size(), 1u);
  ASSERT_EQ(t.dropped.size(), 1u);
  EXPECT_EQ(t.dropped[0], 1);
  // The captured ball moved with the housing: its pose in the flange frame is what it was (1e-9 m).
  const mjData* d = w.d();
  const int site = w.world->robots()[0].binding.tool_site;
  const int b2 = w.world->object("b2")->qpos_adr;
  const Mat3 Rf = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * site);
  const Vec3 pf(d->site_xpos[3 * site], d->site_xpos[3 * site + 1], d->site_xpos[3 * site + 2]);
  const Vec3 F_ball = Rf.transpose() * (Vec3(d->qpos[b2], d->qpos[b2 + 1], d->qpos[b2 + 2]) - pf);
  const Iso3 F0w = robot::tool_pose(w.world->robots()[0].model, q0());
  EXPECT_LT((F_ball - F0w.inverse() * opening).norm(), 1e-3);  // the flange moved < 1 mm under the servo
  // The jam: locked at ψ ≈ −0.9; turning the support by −0.05 about x moves ψ by +0.05 → −600 · 0.05 = −30 N·m
  // about x (± 1 %: the flange sits ~µm off the arc under the servo).
  EXPECT_TRUE(t.jammed);
  EXPECT_NEAR(t.jam_psi_rad, -0.9, 1e-3);
  Iso3 turned = S;
  turned.linear() = S.linear() * AngleAxis(-0.05, Vec3::UnitX()).toRotationMatrix();
  rig.set_frame(turned);
  rig.pre_step(w.m(), w.d(), time += 1e-3, hands);
  EXPECT_NEAR(t.psi_rad - t.jam_psi_rad, 0.05, 1e-3);
  EXPECT_NEAR(t.S_m_H.x(), -600.0 * (t.psi_rad - t.jam_psi_rad), 1e-6);
  EXPECT_NEAR(t.S_m_H.x(), -30.0, 0.3);
  // A hand within 0.12 m of S for 1.5 s frees it (± one step).
  hands.hand[1] = S.translation() + Vec3(0, 0, 0.05);
  const double t_tap = time;
  for (int k = 1; k <= 1600 && t.jammed; ++k) rig.pre_step(w.m(), w.d(), time = t_tap + k * 1e-3, hands);
  EXPECT_FALSE(t.jammed);
  EXPECT_NEAR(t.freed_s - t_tap, 1.5, 2e-3);
  rig.pre_step(w.m(), w.d(), time += 1e-3, hands);
  EXPECT_NEAR(t.S_m_H.x(), 0.0, 1e-9);  // −0.85 rad: inside the stops, no lock
}

TEST(RzeppaRig, PreStepAllocatesNothing) {
  const Iso3 S = support_at(-0.9);
  RigWorld w(load(scenario_text(S, "balls: [b2], jam_ball: 1", ball_item("b2", S * Vec3(0, -0.04, 0.05)))));
  RigHands hands;
  hands.valid = true;
  hands.guiding = true;
  hands.hand = {S.translation(), S.translation() + Vec3(0.02, 0, 0)};
  w.rig->pre_step(w.m(), w.d(), 0.0, hands);  // the capture, the jam and their events happen in here
  const long before = test::allocation_count();
  for (int k = 1; k < 2000; ++k) w.rig->pre_step(w.m(), w.d(), k * 1e-3, hands);
  EXPECT_EQ(test::allocation_count() - before, 0);
  EXPECT_FALSE(w.rig->truth().jammed);  // and the taps freed it on the way
}

// ---- the co-worker: wait_still, guide ----------------------------------------------------------------------

TEST(RzeppaRig, WaitStillEndsWhenTheObjectStopsAndTimesOutOtherwise) {
  for (const char* speed : {"0", "0.1"}) {
    std::string text = "name: w\ncell: demo\nduration: 4\nseed: 2\nobjects:\n";
    text.append("  - {id: belt, kind: conveyor, size: [2.0, 0.3, 0.5], pose: {xyz: [0, 0, 0.25]}, belt_speed: ");
    text.append(speed).append("}\n");
    text.append(
        "  - {id: box, kind: item, size: [0.05, 0.05, 0.05], mass: 0.2, pose: {xyz: [-0.5, 0, 0.526]}}\n"
        "human:\n"
        "  start: {xyz: [0, 1.5, 0], rpy: [0, 0, -1.57]}\n"
        "  randomize: false\n"
        "  script:\n"
        "    - {action: wait_still, object: box, distance: 0.003, duration: 0.5, timeout: 2.5}\n");
    auto sim = Simulation::create(load(text));
    ASSERT_TRUE(sim.ok()) << sim.error().message;
    (*sim)->attach(nullptr);
    (*sim)->run(3500);
    const HumanBehaviour* h = (*sim)->human();
    ASSERT_TRUE(h->finished());
    if (std::string(speed) == "0") {
      EXPECT_EQ(h->still_timeouts(), 0);
      EXPECT_LT(h->action_end(0) - h->action_start(0), 1.5);  // settles within ~0.1 s, then 0.5 s still
      EXPECT_GE(h->action_end(0) - h->action_start(0), 0.5);
    } else {
      EXPECT_EQ(h->still_timeouts(), 1);  // carried along at 0.1 m/s: 5 cm per 0.5 s
      EXPECT_NEAR(h->action_end(0) - h->action_start(0), 2.5, 0.01);
    }
  }
}

/// Position mode: q0 with the last joint turning at `rate` rad/s (the housing turns about the flange axis, its origin
/// at the flange stays put — a pivot, step 2(d)).
class TurnLastJoint final : public hal::Cell {
 public:
  explicit TurnLastJoint(double rate) : rate_(rate) {}
  void start(const hal::CellInputs&, hal::CellOutputs& out) override {
    out.commands.resize(1);
    out.commands[0].mode = hal::CommandMode::kPosition;
    out.commands[0].q_d = q0();
  }
  void step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept override {
    out.commands[0].q_d = q0();
    out.commands[0].q_d[6] += rate_ * in.time_s;
  }
  std::vector<Metric> metrics() const override { return {}; }

 private:
  double rate_;
};

TEST(RzeppaRig, WaitStillSeesTheHousingTurnInPlace) {
  // wait_still's orientation test (docs/rzeppa_rig.md): the housing turning about the flange at 0.3 rad/s moves a point
  // 0.1 m from its origin 15 mm per 0.5 s, so the 2 mm wait times out, while its origin (on the axis) moves < 2 mm;
  // standing, the wait ends after its 0.5 s.
  for (const double rate : {0.0, 0.3}) {
    const std::string human =
        "sensors:\n  - {id: joints, kind: joint_state, robot: lwr, rate: 1000}\n"
        "human:\n  start: {xyz: [1.2, 1.2, 0], rpy: [0, 0, 0]}\n  randomize: false\n  script:\n"
        "    - {action: wait_still, object: rig, distance: 0.002, duration: 0.5, timeout: 2.5}\n";
    auto sim = Simulation::create(load(scenario_text(support_at(0.0), "", human, 3.0)));
    ASSERT_TRUE(sim.ok()) << sim.error().message;
    TurnLastJoint cell(rate);
    (*sim)->attach(&cell);
    const robot::RobotModel m =
        robot::builtin_robot("lwr4")->with_base(pose_from_xyz_rpy(Vec3(0, 0, 0.7), Vec3::Zero()));
    const Iso3 F0 = robot::tool_pose(m, q0());
    double origin_moved = 0.0, turned = 0.0;
    for (int k = 0; k < 2800 && (*sim)->step(); ++k) {
      const JointVector& q = (*sim)->inputs().robots[0].q;
      ASSERT_EQ(q.size(), 7);
      const Iso3 F = robot::tool_pose(m, q);  // the flange, where the housing body's origin is
      origin_moved = std::max(origin_moved, (F.translation() - F0.translation()).norm());
      turned = std::max(turned, Eigen::AngleAxisd(F0.linear().transpose() * F.linear()).angle());
    }
    const HumanBehaviour* h = (*sim)->human();
    ASSERT_TRUE(h->finished());
    if (rate == 0.0) {
      EXPECT_EQ(h->still_timeouts(), 0);
      EXPECT_LT(h->action_end(0) - h->action_start(0), 1.5);
    } else {
      EXPECT_LT(origin_moved, 0.002) << "the housing's origin must stay put for this test to mean anything";
      EXPECT_GT(turned, 0.5);
      EXPECT_EQ(h->still_timeouts(), 1);
      EXPECT_NEAR(h->action_end(0) - h->action_start(0), 2.5, 0.01);
    }
  }
}

/// The guide scenario: the co-worker 0.6 m beyond the rig's S (away from the robot's base), sweeping ψ ∈ [−0.3,
/// 0.3] twice.
std::string guide_text() {
  const Iso3 S = support_at(0.0);
  const Vec3 stand = S.translation() - Vec3(0.6, 0.0, 0.0);
  std::string human = "human:\n  start: {xyz: [";
  human.append(num(stand.x())).append(", ").append(num(stand.y())).append(", 0], rpy: [0, 0, 0]}\n");
  human.append("  script:\n    - {action: guide, object: rig, from: -0.3, to: 0.3, passes: 2, speed: 0.2}\n");
  return scenario_text(S, "", human, 8.0);
}

TEST(RzeppaRig, GuideSweepsTheArcAgainstAStiffRobotAndIsDeterministic) {
  std::vector<Vec3> path[2];
  double peak = 0, work = 0, psi_min = 1, psi_max = -1;
  int crossings = 0;
  for (int run = 0; run < 2; ++run) {
    auto sim = Simulation::create(load(guide_text()));
    ASSERT_TRUE(sim.ok()) << sim.error().message;
    (*sim)->attach(nullptr);
    const HumanBehaviour* h = (*sim)->human();
    double last_psi = 0;
    for (int k = 0; k < 8000 && (*sim)->step(); ++k) {
      path[run].push_back(h->skeleton()[HumanJoint::kHandR]);

      if (run == 0 && h->guiding()) {
        const double psi = h->guide_psi((*sim)->time_s());
        psi_min = std::min(psi_min, psi), psi_max = std::max(psi_max, psi);
        if ((psi > 0) != (last_psi > 0)) ++crossings;
        last_psi = psi;
        peak = std::max(peak, (*sim)->rzeppa_rig()->truth().W_f_hand.norm());
      }
    }
    if (run == 0) {
      work = (*sim)->rzeppa_rig()->truth().guide_force_distance_J;
      EXPECT_GT((*sim)->rzeppa_rig()->truth().guide_time_s, 2.0);
      EXPECT_TRUE(h->finished()) << h->state();

      EXPECT_EQ(h->clamped_reaches(), 0);
    }
  }
  EXPECT_NEAR(psi_min, -0.3, 1e-3);
  EXPECT_NEAR(psi_max, 0.3, 1e-3);
  EXPECT_EQ(crossings, 2);  // 0 → −0.3 → 0.3 → −0.3 → 0: through 0 on the two passes
  // The robot holds its posture (no cell): the hand (G is 7.8 cm from S: ±0.3 rad moves it ±2.3 cm) stretches
  // the 1500 N/m spring to > 20 N.
  EXPECT_GT(peak, 20.0);
  EXPECT_LE(peak, 60.0 + 1e-9);
  EXPECT_GT(work, 1.0);
  ASSERT_EQ(path[0].size(), path[1].size());
  for (std::size_t k = 0; k < path[0].size(); ++k) ASSERT_EQ(path[0][k], path[1][k]) << "step " << k;
}

}  // namespace
}  // namespace cellmate::sim
