// MuJoCo models generated from RobotModel must agree with cellmate's own kinematics and dynamics:
// body poses, mass matrix and bias forces, for every built-in robot and for random robots with offsets,
// tilted bases and odd gravity (every path of the joint form). The issue asks for 1e-6 (M, bias) and 1e-9
// (poses); the tests hold 1e-12 (relative for M and bias, m for poses) because the measured agreement is
// ~1e-15 — a mapping error shows up far above that, rounding far below.
#include <mujoco/mujoco.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../robot/test_helpers.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/dynamics.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/sim/mjcf.hpp"

namespace cellmate::sim {
namespace {

using robot::RobotModel;

World make_world(const RobotModel& model, const RobotMjcfOptions& ro = {}, WorldMjcfOptions wo = {}) {
  auto xml = world_mjcf({WorldRobot{model, ro}}, wo);
  EXPECT_TRUE(xml.ok()) << (xml.ok() ? "" : xml.error().message);
  auto w = World::from_xml(*xml);
  EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message) << "\n" << *xml;
  return std::move(*w);
}

void set_state(World& w, const RobotBinding& b, const JointVector& q, const JointVector& qd) {
  for (int j = 0; j < b.dof; ++j) {
    w.data()->qpos[b.qpos_adr[static_cast<size_t>(j)]] = q[j];
    w.data()->qvel[b.dof_adr[static_cast<size_t>(j)]] = qd[j];
  }
}

JointVector get_q(const World& w, const RobotBinding& b) {
  JointVector q(b.dof);
  for (int j = 0; j < b.dof; ++j) q[j] = w.data()->qpos[b.qpos_adr[static_cast<size_t>(j)]];
  return q;
}

// Checks poses, M and bias of `model` in MuJoCo against cellmate for `cases` random states.
void expect_agreement(const RobotModel& model, std::uint64_t seed, int cases) {
  World w = make_world(model);
  auto bound = bind_robot(w.model(), model, "");
  ASSERT_TRUE(bound.ok()) << bound.error().message;
  const RobotBinding& b = *bound;
  const mjModel* m = w.model();
  ASSERT_EQ(m->nv, model.dof());
  Rng rng(seed);
  std::vector<mjtNum> dense(static_cast<size_t>(m->nv * m->nv));
  robot::KinematicsData kd;
  double worst_pose = 0.0, worst_m = 0.0, worst_bias = 0.0;
  for (int c = 0; c < cases; ++c) {
    const JointVector q = test::random_q(model, rng);
    const JointVector qd = test::random_vector(model.dof(), rng, 1.5);
    set_state(w, b, q, qd);
    mj_forward(m, w.data());

    robot::forward_kinematics(model, q, kd);
    for (int k = 0; k < model.num_links(); ++k) {
      const int id = b.body_id[static_cast<size_t>(k)];
      const Vec3 p(w.data()->xpos[3 * id], w.data()->xpos[3 * id + 1], w.data()->xpos[3 * id + 2]);
      const mjtNum* xq = w.data()->xquat + 4 * id;
      const Mat3 r = Quat(xq[0], xq[1], xq[2], xq[3]).toRotationMatrix();
      worst_pose = std::max({worst_pose, (p - kd.world_T_link[static_cast<size_t>(k)].translation()).norm(),
                             (r - kd.world_T_link[static_cast<size_t>(k)].linear()).norm()});
      EXPECT_LT((p - kd.world_T_link[static_cast<size_t>(k)].translation()).norm(), 1e-12)
          << model.name() << " link " << k << " case " << c;
      EXPECT_LT((r - kd.world_T_link[static_cast<size_t>(k)].linear()).norm(), 1e-12)
          << model.name() << " link " << k << " case " << c;
    }
    if (b.tool_site >= 0) {
      const mjtNum* sp = w.data()->site_xpos + 3 * b.tool_site;
      EXPECT_LT((Vec3(sp[0], sp[1], sp[2]) - kd.world_T_tool.translation()).norm(), 1e-12) << model.name();
    }

    mj_fullM(m, dense.data(), w.data()->qM);
    const JointMatrix mass = robot::mass_matrix(model, q);
    JointMatrix mj(model.dof(), model.dof());
    for (int r = 0; r < model.dof(); ++r)
      for (int s = 0; s < model.dof(); ++s)
        mj(r, s) =
            dense[static_cast<size_t>(b.dof_adr[static_cast<size_t>(r)] * m->nv + b.dof_adr[static_cast<size_t>(s)])];
    // Relative to the largest entry (M is positive definite, so that is > 0).
    const double m_scale = mass.cwiseAbs().maxCoeff();
    worst_m = std::max(worst_m, (mj - mass).cwiseAbs().maxCoeff() / m_scale);
    EXPECT_LT((mj - mass).cwiseAbs().maxCoeff(), 1e-12 * m_scale) << model.name() << " case " << c << "\nMuJoCo\n"
                                                                  << mj << "\ncellmate\n"
                                                                  << mass;

    const JointVector bias = robot::coriolis_torques(model, q, qd) + robot::gravity_torques(model, q);
    JointVector mj_bias(model.dof());
    for (int j = 0; j < model.dof(); ++j) mj_bias[j] = w.data()->qfrc_bias[b.dof_adr[static_cast<size_t>(j)]];
    // Relative, floored at 1e-3 N·m for the rare state where gravity and velocity terms nearly cancel.
    const double b_scale = std::max(1e-3, bias.cwiseAbs().maxCoeff());
    worst_bias = std::max(worst_bias, (mj_bias - bias).cwiseAbs().maxCoeff() / b_scale);
    EXPECT_LT((mj_bias - bias).cwiseAbs().maxCoeff(), 1e-12 * b_scale)
        << model.name() << " case " << c << "\nMuJoCo " << mj_bias.transpose() << "\ncellmate " << bias.transpose();
  }
  std::printf("[ agree ] %-16s worst pose %.2g, M %.2g (relative), bias %.2g (relative)\n", model.name().c_str(),
              worst_pose, worst_m, worst_bias);
}

TEST(Mjcf, BuiltinRobotsAgreeWithCellmateDynamics) {
  std::uint64_t seed = 1;
  for (std::string_view name : robot::builtin_robot_names()) {
    SCOPED_TRACE(std::string(name));
    expect_agreement(test::builtin(name), seed++, 50);
  }
}

// Random robots: offsets, arbitrary pre/post/axes, prismatic joints, tilted base, gravity not along −z.
TEST(Mjcf, RandomRobotsAgreeWithCellmateDynamics) {
  Rng rng(42);
  for (int r = 0; r < 20; ++r) {
    const RobotModel model = test::random_robot(rng, 1 + r % 9);
    SCOPED_TRACE("random robot " + std::to_string(r));
    expect_agreement(model, 100 + static_cast<std::uint64_t>(r), 10);
  }
}

// The generated joints must carry no hidden passive terms (MuJoCo's defaults, written out explicitly).
TEST(Mjcf, JointsHaveNoArmatureDampingOrFriction) {
  World w = make_world(test::builtin("panda"));
  const mjModel* m = w.model();
  for (int i = 0; i < m->nv; ++i) {
    EXPECT_EQ(m->dof_armature[i], 0.0);
    EXPECT_EQ(m->dof_damping[i], 0.0);
    EXPECT_EQ(m->dof_frictionloss[i], 0.0);
  }
}

// A robot state free of contacts (random configurations can put a link into the floor).
JointVector contact_free_q(World& w, const RobotModel& model, const RobotBinding& b, Rng& rng) {
  for (int attempt = 0; attempt < 200; ++attempt) {
    const JointVector q = test::random_q(model, rng);
    set_state(w, b, q, JointVector::Zero(model.dof()));
    mj_forward(w.model(), w.data());
    if (w.data()->ncon == 0) return q;
  }
  ADD_FAILURE() << model.name() << ": no contact-free configuration found";
  return JointVector::Zero(model.dof());
}

// Gravity compensation with cellmate's g(q) through motor actuators holds every built-in robot still
// for 2 s at 1 kHz; self-collision is off (excluded pairs), the floor is there and never touched.
TEST(Mjcf, GravityCompensatedRobotHoldsStill) {
  Rng rng(7);
  double worst = 0.0;
  for (std::string_view name : robot::builtin_robot_names()) {
    SCOPED_TRACE(std::string(name));
    const RobotModel model = test::builtin(name);
    World w = make_world(model);
    const RobotBinding b = *bind_robot(w.model(), model, "");
    for (int trial = 0; trial < 3; ++trial) {
      const JointVector q0 = contact_free_q(w, model, b, rng);
      mj_resetData(w.model(), w.data());
      set_state(w, b, q0, JointVector::Zero(model.dof()));
      for (int step = 0; step < 2000; ++step) {
        const JointVector g = robot::gravity_torques(model, get_q(w, b));
        for (int j = 0; j < b.dof; ++j) w.data()->ctrl[b.actuator_id[static_cast<size_t>(j)]] = g[j];
        mj_step(w.model(), w.data());
      }
      EXPECT_EQ(w.data()->ncon, 0);
      EXPECT_EQ(w.data()->warning[mjWARN_BADQACC].number, 0);
      const double drift = (get_q(w, b) - q0).cwiseAbs().maxCoeff();
      worst = std::max(worst, drift);
      EXPECT_LT(drift, 1e-3) << "q0 " << q0.transpose();
    }
  }
  std::printf("[ hold ] largest joint drift after 2 s: %.3g (rad or m)\n", worst);
}

// Without compensation the same robots fall: the hold-still test is not passing vacuously.
TEST(Mjcf, UncompensatedRobotFalls) {
  for (std::string_view name : robot::builtin_robot_names()) {
    SCOPED_TRACE(std::string(name));
    const RobotModel model = test::builtin(name);
    WorldMjcfOptions wo;
    wo.ground_plane = false;  // falling into the floor is fine here
    World w = make_world(model, {}, wo);
    const RobotBinding b = *bind_robot(w.model(), model, "");
    // Mid-range posture, away from the joint limits that would stop the fall.
    JointVector q0(model.dof());
    for (int j = 0; j < model.dof(); ++j) {
      const auto& l = model.joint(j).limits;
      q0[j] = 0.5 * (std::max(l.lower, -3.0) + std::min(l.upper, 3.0)) + 0.3;
    }
    set_state(w, b, q0, JointVector::Zero(model.dof()));
    for (int step = 0; step < 500; ++step) mj_step(w.model(), w.data());
    const double moved = (get_q(w, b) - q0).cwiseAbs().maxCoeff();
    EXPECT_GT(moved, 0.05);
    std::printf("[ fall ] %s moved %.3g (rad or m) in 0.5 s\n", std::string(name).c_str(), moved);
  }
}

TEST(Mjcf, PositionServoTracksTarget) {
  const RobotModel model = test::builtin("panda");
  RobotMjcfOptions ro;
  ro.actuation = Actuation::kPosition;
  ro.kp = {400.0};
  ro.kv = {40.0};
  WorldMjcfOptions wo;
  wo.gravity = Vec3::Zero();  // a pure PD servo has a steady-state error under gravity
  // kv·dt / I exceeds 2 for the light wrist links: explicit Euler would diverge, implicit damps it.
  wo.integrator = "implicit";
  World w = make_world(model, ro, wo);
  const RobotBinding b = *bind_robot(w.model(), model, "");
  JointVector target(7);
  target << 0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.5;
  for (int j = 0; j < 7; ++j) w.data()->ctrl[b.actuator_id[static_cast<size_t>(j)]] = target[j];
  for (int step = 0; step < 3000; ++step) mj_step(w.model(), w.data());
  EXPECT_LT((get_q(w, b) - target).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(Mjcf, TwoRobotsWithPrefixesShareAWorld) {
  const RobotModel panda = test::builtin("panda");
  RobotMjcfOptions left, right;
  left.prefix = "left/";
  right.prefix = "right/";
  right.base = robot::trans(0, 1.0, 0) * robot::rot_z(3.14159);
  auto xml = world_mjcf({{panda, left}, {panda, right}}, {});
  ASSERT_TRUE(xml.ok()) << xml.error().message;
  auto w = World::from_xml(*xml);
  ASSERT_TRUE(w.ok()) << w.error().message;
  EXPECT_EQ(w->model()->nv, 14);
  EXPECT_EQ(w->model()->nu, 14);
  auto l = bind_robot(w->model(), panda, "left/");
  auto r = bind_robot(w->model(), panda, "right/");
  ASSERT_TRUE(l.ok() && r.ok());
  EXPECT_NE(l->qpos_adr[0], r->qpos_adr[0]);
  const mjtNum* p = w->data()->xpos + 3 * r->body_id[0];
  EXPECT_NEAR(p[1], 1.0, 1e-12);

  auto same = world_mjcf({{panda, left}, {panda, left}}, {});
  EXPECT_FALSE(same.ok());
  EXPECT_FALSE(bind_robot(w->model(), panda, "").ok());
}

TEST(Mjcf, WorldOptionsAreValidated) {
  const RobotModel panda = test::builtin("panda");
  WorldMjcfOptions wo;
  wo.timestep = 0.0;
  EXPECT_FALSE(world_mjcf({{panda, {}}}, wo).ok());
  wo = {};
  wo.integrator = "leapfrog";
  EXPECT_FALSE(world_mjcf({{panda, {}}}, wo).ok());
  RobotMjcfOptions ro;
  ro.kp = {1.0, 2.0};
  EXPECT_FALSE(world_mjcf({{panda, ro}}, {}).ok());
  // Robots that disagree on gravity need an explicit world gravity.
  RobotMjcfOptions other;
  other.prefix = "b/";
  robot::RobotModel::Builder moon_builder("moon_arm");
  moon_builder.base_link(robot::Link{"moon_base", {}, {}});
  moon_builder.add_joint(panda.joint(0), robot::Link{"moon_link1", panda.link(1).inertial, {}});
  moon_builder.gravity({0, 0, -1.6});
  auto moon_result = moon_builder.build();
  ASSERT_TRUE(moon_result.ok()) << moon_result.error().message;
  const RobotModel& moon = *moon_result;
  EXPECT_FALSE(world_mjcf({{panda, {}}, {moon, other}}, {}).ok());
  wo = {};
  wo.cone = "conical";
  EXPECT_FALSE(world_mjcf({{panda, {}}}, wo).ok());
  wo = {};
  wo.impratio = 0.0;
  EXPECT_FALSE(world_mjcf({{panda, {}}}, wo).ok());
}

// The solver options, the preallocation sizes and the tool's children reach the compiled model.
TEST(Mjcf, SolverOptionsSizesAndToolChildrenAreWritten) {
  WorldMjcfOptions wo;
  wo.cone = "elliptic";
  wo.impratio = 10.0;
  wo.multiccd = true;
  wo.size = WorldMjcfOptions::Size{300, 1200, 2000000};
  RobotMjcfOptions ro;
  ro.tool_children = "<body name=\"flange_child\"><geom type=\"sphere\" size=\"0.01\" mass=\"0.1\"/></body>\n";
  const RobotModel panda = test::builtin("panda");
  auto xml = world_mjcf({{panda, ro}}, wo);
  ASSERT_TRUE(xml.ok());
  auto w = World::from_xml(*xml);
  ASSERT_TRUE(w.ok()) << w.error().message;
  const mjModel* m = w->model();
  EXPECT_EQ(m->opt.cone, mjCONE_ELLIPTIC);
  EXPECT_EQ(m->opt.impratio, 10.0);
  EXPECT_TRUE(m->opt.enableflags & mjENBL_MULTICCD);
  EXPECT_EQ(m->nconmax, 300);
  EXPECT_EQ(m->njmax, 1200);
  EXPECT_EQ(m->nstack, 2000000);
  const int child = mj_name2id(m, mjOBJ_BODY, "flange_child");
  ASSERT_GE(child, 0);
  EXPECT_EQ(m->body_parentid[child], mj_name2id(m, mjOBJ_BODY, panda.link(panda.dof()).name.c_str()));
  // Defaults: MuJoCo's own (pyramidal cones, impratio 1, no multiccd).
  auto plain = World::from_xml(*world_mjcf({{panda, {}}}, {}));
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->model()->opt.cone, mjCONE_PYRAMIDAL);
  EXPECT_EQ(plain->model()->opt.impratio, 1.0);
  EXPECT_FALSE(plain->model()->opt.enableflags & mjENBL_MULTICCD);
}

TEST(Mjcf, ExtraBodiesAreAdded) {
  WorldMjcfOptions wo;
  wo.extra_bodies.push_back(
      "<body name=\"item\" pos=\"0.5 0 0.5\"><freejoint/><geom type=\"box\" size=\"0.02 0.02 0.02\" mass=\"0.1\"/>"
      "</body>");
  auto xml = world_mjcf({{test::builtin("panda"), {}}}, wo);
  ASSERT_TRUE(xml.ok());
  auto w = World::from_xml(*xml);
  ASSERT_TRUE(w.ok()) << w.error().message;
  EXPECT_GE(mj_name2id(w->model(), mjOBJ_BODY, "item"), 0);
  EXPECT_EQ(w->model()->nq, 7 + 7);
}

TEST(Mjcf, BadMjcfGivesMuJoCosMessage) {
  auto broken = World::from_xml("<mujoco><worldbody><body><geom type=\"sphere\"/></body></worldbody>");
  ASSERT_FALSE(broken.ok());
  EXPECT_EQ(broken.error().code, ErrorCode::kParseError);
  EXPECT_NE(broken.error().message.find("MuJoCo"), std::string::npos);
  EXPECT_GT(broken.error().message.size(), std::string("MuJoCo: ").size()) << broken.error().message;

  auto unknown =
      World::from_xml("<mujoco><worldbody><geom type=\"sphere\" size=\"0.1\" bogus=\"1\"/></worldbody></mujoco>");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.error().message.find("bogus"), std::string::npos) << unknown.error().message;

  EXPECT_FALSE(World::from_xml("").ok());
}

// Not a benchmark (no assertion on time): prints the figures the simulation notes ask for.
TEST(Mjcf, ReportCosts) {
  const RobotModel panda = test::builtin("panda");
  using clock = std::chrono::steady_clock;
  auto ms = [](clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
  const int builds = 50;
  clock::duration generate{}, compile{};
  for (int i = 0; i < builds; ++i) {
    const auto t0 = clock::now();
    auto xml = world_mjcf({{panda, {}}}, {});
    const auto t1 = clock::now();
    auto w = World::from_xml(*xml);
    const auto t2 = clock::now();
    ASSERT_TRUE(w.ok());
    generate += t1 - t0;
    compile += t2 - t1;
  }
  World w = make_world(panda);
  const RobotBinding b = *bind_robot(w.model(), panda, "");
  JointVector q0(7);
  q0 << 0, -0.785, 0, -2.356, 0, 1.571, 0.785;
  set_state(w, b, q0, JointVector::Zero(7));
  const int steps = 20000;
  const auto t2 = clock::now();
  for (int i = 0; i < steps; ++i) mj_step(w.model(), w.data());
  const auto t3 = clock::now();
  mj_resetData(w.model(), w.data());
  set_state(w, b, q0, JointVector::Zero(7));
  for (int i = 0; i < steps; ++i) {
    const JointVector g = robot::gravity_torques(panda, get_q(w, b));
    for (int j = 0; j < 7; ++j) w.data()->ctrl[b.actuator_id[static_cast<size_t>(j)]] = g[j];
    mj_step(w.model(), w.data());
  }
  const auto t4 = clock::now();
  std::printf(
      "[ cost ] panda world: MJCF generation %.3f ms, compile (mj_loadXML + mj_makeData + mj_forward) %.3f ms; "
      "mj_step at 1 kHz, uncompensated (falling: limit/contact constraints active) %.2f us/step, "
      "held by cellmate g(q) per step (g included) %.2f us/step\n",
      ms(generate) / builds, ms(compile) / builds, 1e3 * ms(t3 - t2) / steps, 1e3 * ms(t4 - t3) / steps);
  SUCCEED();
}

// Limits and effort limits reach MuJoCo unchanged (joint range in q units, motor ctrlrange ±effort).
TEST(Mjcf, LimitsAndActuatorRangesMatchTheModel) {
  for (std::string_view name : robot::builtin_robot_names()) {
    SCOPED_TRACE(std::string(name));
    const RobotModel model = test::builtin(name);
    World w = make_world(model);
    const RobotBinding b = *bind_robot(w.model(), model, "");
    const mjModel* m = w.model();
    for (int j = 0; j < model.dof(); ++j) {
      const int jid = mj_name2id(m, mjOBJ_JOINT, model.joint(j).name.c_str());
      const auto& l = model.joint(j).limits;
      EXPECT_EQ(m->jnt_range[2 * jid], l.lower);
      EXPECT_EQ(m->jnt_range[2 * jid + 1], l.upper);
      const int a = b.actuator_id[static_cast<size_t>(j)];
      ASSERT_GE(a, 0);
      EXPECT_EQ(m->actuator_ctrlrange[2 * a], -l.effort);
      EXPECT_EQ(m->actuator_ctrlrange[2 * a + 1], l.effort);
    }
    EXPECT_GE(b.tool_site, 0);
  }
}

}  // namespace
}  // namespace cellmate::sim
