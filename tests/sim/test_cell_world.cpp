// The cell world built from a Scenario, run in MuJoCo for real (mj_step): items fall into boxes, conveyors
// carry items by friction across belt wraps, the gripper holds an item by friction alone, boxes slide and turn,
// jigs turn, and the F/T sensor weighs the tool. Figures worth tracking are printed ([ cell ] lines).
#include "cellmate/sim/cell_world.hpp"

#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "cellmate/io/scenario.hpp"

namespace cellmate::sim {
namespace {

using io::ObjectKind;
using io::ObjectSpec;

const std::string kDemo = (std::filesystem::path(__FILE__).parent_path() / "../../scenarios/demo.yaml").string();

Vec3 v3(const mjtNum* p) { return Vec3(p[0], p[1], p[2]); }
Mat3 m3(const mjtNum* p) { return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p); }

io::Scenario empty_scenario() {
  io::Scenario s;
  s.name = "test";
  s.timestep_s = 0.001;
  return s;
}

ObjectSpec object(std::string id, ObjectKind kind, Vec3 xyz, Vec3 size = Vec3::Zero()) {
  ObjectSpec o;
  o.id = std::move(id);
  o.kind = kind;
  o.pose.xyz = xyz;
  o.size = size;
  return o;
}

ObjectSpec cylinder_item(std::string id, Vec3 xyz, double mass = 0.08, double friction = 0.8) {
  ObjectSpec o = object(std::move(id), ObjectKind::kItem, xyz);
  o.shape = io::ItemShape::kCylinder;
  o.radius = 0.025;
  o.height = 0.06;
  o.mass = mass;
  o.friction = friction;
  o.fixed = false;
  return o;
}

ObjectSpec open_box(Vec3 xyz) {
  ObjectSpec o = object("box", ObjectKind::kBox, xyz, {0.30, 0.20, 0.12});
  o.wall_thickness = 0.005;
  o.mass = 0.4;
  o.friction = 0.6;
  o.fixed = false;
  return o;
}

io::RobotSpec panda(bool gripper) {
  io::RobotSpec r;
  r.id = "arm";
  r.model = "panda";
  r.initial_q = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};
  r.control_mode = io::ControlMode::kTorque;
  r.gripper = gripper;
  r.dof = 7;
  return r;
}

CellWorld build(const io::Scenario& s) {
  auto w = CellWorld::build(s);
  EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message);
  if (!w.ok()) std::abort();
  return std::move(*w);
}

// Holds a torque-controlled robot at q_des: gravity/Coriolis compensation from MuJoCo plus joint PD.
void hold(CellWorld& w, int robot, const std::vector<double>& q_des) {
  const CellRobot& r = w.robots()[static_cast<size_t>(robot)];
  mjData* d = w.world().data();
  for (int j = 0; j < r.binding.dof; ++j) {
    const size_t k = static_cast<size_t>(j);
    const double kp = j < 4 ? 600.0 : 100.0, kd = j < 4 ? 40.0 : 5.0;
    const double q = d->qpos[r.binding.qpos_adr[k]], qd = d->qvel[r.binding.dof_adr[k]];
    d->ctrl[r.binding.actuator_id[k]] = d->qfrc_bias[r.binding.dof_adr[k]] + kp * (q_des[k] - q) - kd * qd;
  }
}

Vec3 body_pos(const CellWorld& w, int body) { return v3(w.world().data()->xpos + 3 * body); }
double body_speed(const CellWorld& w, const CellObject& o) {
  const mjtNum* v = w.world().data()->qvel + o.dof_adr;
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

TEST(CellWorld, DemoScenarioBuildsAndRuns) {
  auto sc = io::load_scenario_file(kDemo);
  ASSERT_TRUE(sc.ok()) << (sc.problems().empty() ? "" : sc.problems().front().to_string());
  auto built = CellWorld::build(*sc);
  ASSERT_TRUE(built.ok()) << built.error().message;
  CellWorld& w = *built;
  const mjModel* m = w.world().model();
  EXPECT_EQ(w.objects().size(), sc->objects.size());
  for (const ObjectSpec& o : sc->objects) {
    const CellObject* co = w.object(o.id);
    ASSERT_NE(co, nullptr) << o.id;
    EXPECT_STREQ(mj_id2name(m, mjOBJ_BODY, co->body_id), o.id.c_str());
    EXPECT_EQ(co->qpos_adr >= 0, !o.fixed) << o.id;
  }
  ASSERT_EQ(w.robots().size(), 1u);
  const CellRobot& arm = w.robots()[0];
  EXPECT_TRUE(arm.has_gripper);
  ASSERT_TRUE(arm.ft.has_value());
  EXPECT_EQ(arm.ft->sensor_id, "wrist_ft");
  EXPECT_EQ(w.conveyors().size(), 1u);
  EXPECT_EQ(static_cast<int>(w.appearance().geoms.size()), m->ngeom);
  EXPECT_NEAR(w.gripper_width(0), kGripperMaxWidth, 1e-12);
  // The algorithms' model (base included) and the simulator agree on the flange pose.
  const std::vector<double>& q0 = sc->robots[0].initial_q;
  for (int j = 0; j < 7; ++j) EXPECT_EQ(w.world().data()->qpos[arm.binding.qpos_adr[static_cast<size_t>(j)]], q0[j]);
  EXPECT_NEAR(body_pos(w, arm.binding.body_id[0]).z(), 0.75, 1e-12);
  // Items start on the belt: the conveyor's top (0.4 + 0.4 in the world) under them.
  for (const char* id : {"item1", "item2", "item3"}) EXPECT_NEAR(body_pos(w, w.object(id)->body_id).z(), 0.83, 1e-9);

  // Appearance: one entry per geom, by kind; the warm item and the robot read warmer than the ambient floor.
  auto geom_app = [&](const char* geom) {
    const int id = mj_name2id(m, mjOBJ_GEOM, geom);
    EXPECT_GE(id, 0) << geom;
    return w.appearance().geoms[static_cast<size_t>(std::max(id, 0))];
  };
  EXPECT_GT(geom_app("table_top").albedo, geom_app("conveyor_belt").albedo);
  EXPECT_FLOAT_EQ(geom_app("item1_geom").temperature_C, 30.0f);
  EXPECT_FLOAT_EQ(geom_app("item2_geom").temperature_C, 22.0f);
  EXPECT_FLOAT_EQ(geom_app("arm/panda_link3_geom0").temperature_C, 30.0f);
  EXPECT_FLOAT_EQ(geom_app("ground").temperature_C, w.appearance().ambient_temperature_C);
  EXPECT_EQ(geom_app("conveyor_marker_plate").texture, 0);
  ASSERT_EQ(w.appearance().textures.size(), 1u);
  const int plate = mj_name2id(m, mjOBJ_GEOM, "conveyor_marker_plate");
  EXPECT_EQ(m->geom_contype[plate], 0);
  EXPECT_EQ(m->geom_conaffinity[plate], 0);
  EXPECT_NEAR(m->geom_size[3 * plate], 0.5 * 0.06 * 8 / 6, 1e-12);  // 4x4 + border + 1-bit quiet zone = 8 bits

  for (int i = 0; i < 1000; ++i) {
    hold(w, 0, q0);
    w.step();
  }
  for (int i = 0; i < m->nq; ++i) ASSERT_TRUE(std::isfinite(w.world().data()->qpos[i]));
  // The arm held still; the items ride the belt.
  EXPECT_LT(std::abs(w.world().data()->qpos[arm.binding.qpos_adr[1]] - q0[1]), 5e-3);
  const double dx = body_pos(w, w.object("item2")->body_id).x() - (0.5 - 0.3);
  EXPECT_NEAR(dx, sc->objects[2].belt_speed * 1.0, 0.006);
}

// Item released over the open box (its bottom 0.16 m above the rim), at the centre, off-centre and onto a wall's
// top edge: after 3 s it rests on the box's floor inside the inner volume.
TEST(CellWorld, ItemDroppedIntoBoxComesToRestInside) {
  const Vec3 box_at(0.5, 0.0, 0.06);
  // The last three land with their rim on a wall's top edge (inner faces at x = ±0.145, y = ±0.095) and tip in.
  const Vec3 offsets[] = {{0, 0, 0},       {0.06, 0.04, 0},   {-0.09, -0.05, 0},
                          {0.125, 0.0, 0}, {-0.125, 0.03, 0}, {0.0, 0.075, 0}};
  for (const Vec3& off : offsets) {
    io::Scenario s = empty_scenario();
    s.objects.push_back(open_box(box_at));
    s.objects.push_back(cylinder_item("item", box_at + off + Vec3(0, 0, 0.25)));
    CellWorld w = build(s);
    // 3 s: an item whose rim hits the wall top spins down on its rim like a coin for ~2.5 s.
    for (int i = 0; i < 3000; ++i) w.step();
    const mjData* d = w.world().data();
    const CellObject& item = *w.object("item");
    const CellObject& box = *w.object("box");
    // Item position and axis in the box frame; the cylinder may rest upright or on its side.
    const Mat3 box_R = m3(d->xmat + 9 * box.body_id);
    const Vec3 p = box_R.transpose() * (body_pos(w, item.body_id) - body_pos(w, box.body_id));
    const Vec3 axis = box_R.transpose() * m3(d->xmat + 9 * item.body_id).col(2);
    const double t = 0.005, r = 0.025, hh = 0.03;
    // Half-extent of the cylinder along box axis k.
    auto extent = [&](int k) { return hh * std::abs(axis[k]) + r * std::sqrt(std::max(0.0, 1 - axis[k] * axis[k])); };
    SCOPED_TRACE("offset " + std::to_string(off.x()) + ", " + std::to_string(off.y()));
    EXPECT_LE(std::abs(p.x()) + extent(0), 0.15 - t + 1e-3);
    EXPECT_LE(std::abs(p.y()) + extent(1), 0.10 - t + 1e-3);
    EXPECT_NEAR(p.z() - extent(2), -0.06 + t, 1.5e-3);  // its lowest point on the box's floor
    EXPECT_LT(body_speed(w, item), 1e-3);
    std::printf("[ cell ] drop at (%+.3f, %+.3f): rests at (%+.4f, %+.4f, %+.4f) in the box, speed %.1e m/s\n", off.x(),
                off.y(), p.x(), p.y(), p.z(), body_speed(w, item));
  }
}

TEST(CellWorld, ConveyorCarriesItemsAtBeltSpeedAcrossWraps) {
  for (double speed : {0.1, -0.25}) {
    io::Scenario s = empty_scenario();
    ObjectSpec conv = object("conveyor", ObjectKind::kConveyor, {0.5, -0.6, 0.4}, {1.5, 0.3, 0.8});
    conv.belt_speed = speed;
    s.objects.push_back(conv);
    ObjectSpec item = cylinder_item("item", {speed > 0 ? -0.5 : 0.5, 0.02, 0.431});
    item.parent = "conveyor";
    s.objects.push_back(item);
    ObjectSpec box_item = object("block", ObjectKind::kItem, {speed > 0 ? -0.3 : 0.3, -0.05, 0.42}, {0.05, 0.04, 0.04});
    box_item.parent = "conveyor";
    box_item.fixed = false;
    box_item.mass = 0.2;
    s.objects.push_back(box_item);
    CellWorld w = build(s);
    ASSERT_EQ(w.conveyors().size(), 1u);
    for (int i = 0; i < 300; ++i) w.step();  // settle
    const mjData* d = w.world().data();
    const Vec3 a0 = body_pos(w, w.object("item")->body_id), b0 = body_pos(w, w.object("block")->body_id);
    int wraps = 0;
    double prev = d->qpos[w.conveyors()[0].qpos_adr];
    double worst_y = 0, worst_z = 0;
    const int steps = 2000;
    for (int i = 0; i < steps; ++i) {
      w.step();
      const double x = d->qpos[w.conveyors()[0].qpos_adr];
      if (std::abs(x - prev) > 0.5 * kBeltWrap) ++wraps;
      prev = x;
      worst_y = std::max(worst_y, std::abs(body_pos(w, w.object("item")->body_id).y() - a0.y()));
      worst_z = std::max(worst_z, std::abs(body_pos(w, w.object("item")->body_id).z() - a0.z()));
    }
    const double t = steps * 1e-3;
    const Vec3 a1 = body_pos(w, w.object("item")->body_id), b1 = body_pos(w, w.object("block")->body_id);
    const double va = (a1.x() - a0.x()) / t, vb = (b1.x() - b0.x()) / t;
    EXPECT_GE(wraps, 2);
    EXPECT_NEAR(va, speed, 0.05 * std::abs(speed));
    EXPECT_NEAR(vb, speed, 0.05 * std::abs(speed));
    EXPECT_LT(worst_y, 2e-3);
    EXPECT_LT(worst_z, 2e-3);
    EXPECT_NEAR(b1.y() - b0.y(), 0.0, 2e-3);
    std::printf(
        "[ cell ] belt %+.2f m/s: cylinder %+.5f m/s (%.2f%%), box %+.5f m/s (%.2f%%), %d wraps, "
        "cylinder off line %.2g m, height change %.2g m\n",
        speed, va, 100 * std::abs(va / speed - 1), vb, 100 * std::abs(vb / speed - 1), wraps, worst_y, worst_z);
  }
}

// An indexing belt (scenario `hold_zone`): it stops while an item sits within the zone at its downstream end
// and runs again once the item is taken away; the items behind stay where they were while it stands.
TEST(CellWorld, IndexingConveyorStopsWhileAnItemIsAtItsEnd) {
  io::Scenario s = empty_scenario();
  ObjectSpec conv = object("conveyor", ObjectKind::kConveyor, {0.5, -0.6, 0.4}, {1.0, 0.3, 0.8});
  conv.belt_speed = 0.2;
  conv.hold_zone = 0.07;  // the sensor sees an item 5 mm before it touches the stop
  s.objects.push_back(conv);
  ObjectSpec stop = object("stop", ObjectKind::kFixture, {0.48, 0.0, 0.43}, {0.04, 0.3, 0.06});
  stop.parent = "conveyor";
  s.objects.push_back(stop);
  ObjectSpec first = cylinder_item("first", {0.2, 0.0, 0.431});
  first.parent = "conveyor";
  s.objects.push_back(first);
  ObjectSpec second = cylinder_item("second", {-0.2, 0.0, 0.431});
  second.parent = "conveyor";
  s.objects.push_back(second);
  CellWorld w = build(s);
  mjData* d = w.world().data();
  const int dof = w.conveyors()[0].dof_adr;
  for (int i = 0; i < 2500; ++i) w.step();  // 0.25 m at 0.2 m/s: the first item reaches the stop
  const double x_first = body_pos(w, w.object("first")->body_id).x();
  EXPECT_NEAR(x_first, 0.5 + 0.46 - 0.025, 0.01);  // against the stop's face (0.46 local), radius 0.025
  EXPECT_TRUE(w.conveyors()[0].holding);
  EXPECT_NEAR(d->qvel[dof], 0.0, 1e-6);
  const double x_second = body_pos(w, w.object("second")->body_id).x();
  for (int i = 0; i < 1000; ++i) w.step();
  EXPECT_NEAR(body_pos(w, w.object("second")->body_id).x(), x_second, 1e-3);  // the belt stood still
  // Take the first item away (as a gripper would): the belt runs and brings the second one.
  const CellObject& f = *w.object("first");
  d->qpos[f.qpos_adr + 1] += 1.0;  // beside the conveyor
  for (int i = 0; i < 500; ++i) w.step();
  EXPECT_FALSE(w.conveyors()[0].holding);
  EXPECT_GT(body_pos(w, w.object("second")->body_id).x(), x_second + 0.05);
}

// Longer fingers (seed 000 §4) move the pads' tips and the grasp point away from the palm by the extra length;
// the grasp point stays kTcpAboveTips above the tips, and the model's flange_T_tcp follows the site.
TEST(CellWorld, FingerLengthMovesThePadsAndTheGraspPoint) {
  io::Scenario s = empty_scenario();
  s.robots.push_back(panda(true));
  const CellWorld short_fingers = build(s);
  s.robots[0].finger_length = 0.08;
  const CellWorld long_fingers = build(s);
  const mjModel* m = long_fingers.world().model();
  const int pad = mj_name2id(m, mjOBJ_GEOM, "arm/pad_left");
  ASSERT_GE(pad, 0);
  EXPECT_NEAR(2 * m->geom_size[3 * pad + 2], 0.08, 1e-12);  // the pad's full length
  EXPECT_NEAR(m->geom_pos[3 * pad + 2], 0.04, 1e-12);       // from the palm's face
  const double dz = long_fingers.robots()[0].flange_T_tcp.translation().z() -
                    short_fingers.robots()[0].flange_T_tcp.translation().z();
  EXPECT_NEAR(dz, 0.08 - 0.054, 1e-12);
  EXPECT_NEAR(long_fingers.robots()[0].flange_T_tcp.translation().z() -
                  long_fingers.robots()[0].flange_T_mount.translation().z(),
              kFingerBaseZ + 0.08 - kTcpAboveTips, 1e-12);
  const int site = long_fingers.robots()[0].gripper.tcp_site;
  EXPECT_NEAR(m->site_pos[3 * site + 2], gripper_tcp_z(0.08), 1e-12);
}

// Robot held still by gravity compensation + PD (torque mode); the item stands on a small table between the
// open fingers; close, lift, hold 2 s, open.
TEST(CellWorld, GripperHoldsItemByFriction) {
  io::Scenario s = empty_scenario();
  s.robots.push_back(panda(true));
  const std::vector<double> q0 = s.robots[0].initial_q;
  Vec3 tcp;
  {
    CellWorld probe = build(s);
    tcp = v3(probe.world().data()->site_xpos + 3 * probe.robots()[0].gripper.tcp_site);
    // The TCP site agrees with the algorithms' model + flange_T_tcp.
    const int link7 = probe.robots()[0].binding.body_id.back();
    Iso3 t = Iso3::Identity();
    t.linear() = m3(probe.world().data()->xmat + 9 * link7);
    t.translation() = body_pos(probe, link7);
    EXPECT_LT((t * probe.robots()[0].model.tool() * probe.robots()[0].flange_T_tcp.translation() - tcp).norm(), 1e-9);
  }
  s.objects.push_back(
      object("stand", ObjectKind::kTable, {tcp.x(), tcp.y(), 0.5 * (tcp.z() - 0.03)}, {0.15, 0.15, tcp.z() - 0.03}));
  s.objects.push_back(cylinder_item("item", tcp + Vec3(0, 0, 0.0005), 0.2, 0.6));
  io::SensorSpec ft;
  ft.id = "wrist_ft";
  ft.kind = io::SensorKind::kFtSensor;
  ft.robot = "arm";
  s.sensors.push_back(ft);
  CellWorld w = build(s);
  const CellRobot& arm = w.robots()[0];
  const mjData* d = w.world().data();
  const int item = w.object("item")->body_id;
  auto item_in_palm = [&] {
    const int palm = arm.gripper.palm_body;
    return Vec3(m3(d->xmat + 9 * palm).transpose() * (body_pos(w, item) - body_pos(w, palm)));
  };
  auto run = [&](double seconds, const std::vector<double>& q) {
    for (int i = 0; i < static_cast<int>(seconds * 1000); ++i) {
      hold(w, 0, q);
      w.step();
    }
  };
  run(0.3, q0);
  EXPECT_NEAR(w.gripper_width(0), kGripperMaxWidth, 1e-3);
  ASSERT_TRUE(w.set_gripper(0, 0.0));
  run(0.7, q0);
  EXPECT_NEAR(w.gripper_width(0), 0.05, 2e-3);  // stalled on the cylinder (2 × 25 mm)
  for (int f : arm.gripper.actuator)            // squeezing at the force limit
    EXPECT_NEAR(std::abs(d->actuator_force[f]), kGripperForceLimit, 1e-6);
  const Vec3 grasped = item_in_palm();
  const double z_table = body_pos(w, item).z();
  // Lift: shoulder and elbow move for 1 s.
  std::vector<double> q = q0;
  for (int i = 0; i < 1000; ++i) {
    q[1] = q0[1] + 0.3 * (i / 1000.0);
    q[3] = q0[3] + 0.4 * (i / 1000.0);
    hold(w, 0, q);
    w.step();
  }
  const Vec3 lifted = item_in_palm();
  const double rise = body_pos(w, item).z() - z_table;
  run(2.0, q);
  const Vec3 held = item_in_palm();
  const double slip_hold = (held - lifted).norm(), slip_total = (held - grasped).norm();
  std::printf(
      "[ cell ] grasp: item rose %.3f m; slip in the palm frame %.2g m while lifting, %.2g m over the 2 s "
      "hold\n",
      rise, (lifted - grasped).norm(), slip_hold);
  // The wrist F/T sensor weighs gripper + held item while the arm is still.
  const Vec3 f = m3(d->site_xmat + 9 * arm.ft->site) * v3(d->sensordata + arm.ft->force_adr);
  const double mg = (w.gripper_payload(0).mass + 0.2) * 9.81;
  std::printf("[ cell ] F/T holding the item: |f| = %.4f N for (gripper + item) g = %.4f N (error %.3f%%)\n", f.norm(),
              mg, 100 * std::abs(f.norm() / mg - 1));
  EXPECT_NEAR(f.norm(), mg, 0.02 * mg);
  EXPECT_GT(rise, 0.05);
  EXPECT_LT(slip_hold, 2e-3);
  EXPECT_LT(slip_total, 4e-3);
  // Open: it falls.
  w.set_gripper(0, kGripperMaxWidth);
  const double z_before = body_pos(w, item).z();
  run(0.5, q);
  EXPECT_LT(body_pos(w, item).z(), z_before - 0.04);
}

// The Franka Hand's fingers are coupled (one motor, rack and pinion). With two independent force-limited servos the
// squeezed item and both fingers could move together along the closing axis, held only by the joints' damping:
// carried across the bench, a shell ended 10 mm off the hand's centre. Here a 5 N push along the closing axis on a
// grasped item for 0.5 s moves it less than a millimetre, and the fingers stay at the same opening.
TEST(CellWorld, FingersMoveTogetherSoAPushAlongTheClosingAxisDoesNotMoveTheItem) {
  io::Scenario s = empty_scenario();
  s.robots.push_back(panda(true));
  Vec3 tcp;
  {
    CellWorld probe = build(s);
    tcp = v3(probe.world().data()->site_xpos + 3 * probe.robots()[0].gripper.tcp_site);
  }
  s.objects.push_back(
      object("stand", ObjectKind::kTable, {tcp.x(), tcp.y(), 0.5 * (tcp.z() - 0.03)}, {0.15, 0.15, tcp.z() - 0.03}));
  s.objects.push_back(cylinder_item("item", tcp + Vec3(0, 0, 0.0005), 0.2, 0.6));
  CellWorld w = build(s);
  const CellRobot& arm = w.robots()[0];
  mjData* d = w.world().data();
  const int item = w.object("item")->body_id;
  const std::vector<double> q0 = s.robots[0].initial_q;
  auto run = [&](double seconds) {
    for (int i = 0; i < static_cast<int>(seconds * 1000); ++i) {
      hold(w, 0, q0);
      w.step();
    }
  };
  run(0.3);
  ASSERT_TRUE(w.set_gripper(0, 0.0));
  run(0.8);
  const Vec3 closing = m3(d->xmat + 9 * arm.gripper.palm_body).col(1);
  const auto off = [&] { return (body_pos(w, item) - v3(d->site_xpos + 3 * arm.gripper.tcp_site)).dot(closing); };
  const double before = off();
  for (int k = 0; k < 3; ++k) d->xfrc_applied[6 * item + k] = 5.0 * closing[k];
  run(0.5);
  for (int k = 0; k < 3; ++k) d->xfrc_applied[6 * item + k] = 0.0;
  const double left = d->qpos[arm.gripper.qpos_adr[0]], right = d->qpos[arm.gripper.qpos_adr[1]];
  std::printf(
      "[ cell ] coupled fingers under a 5 N push: item moved %.2f mm along the closing axis; fingers %.4f, %.4f m\n",
      1e3 * (off() - before), left, right);
  EXPECT_NEAR(w.gripper_width(0), 0.05, 2e-3);  // stalled on the cylinder (2 × 25 mm)
  EXPECT_LT(std::abs(off() - before), 1e-3);
  EXPECT_NEAR(left, right, 5e-4);
}

TEST(CellWorld, FreeBoxSlidesAndTurnsFixedTableStays) {
  io::Scenario s = empty_scenario();
  s.objects.push_back(object("table", ObjectKind::kTable, {0.4, 0.0, 0.375}, {1.2, 0.8, 0.75}));
  ObjectSpec box = open_box({0.0, 0.0, 0.435});
  box.parent = "table";
  s.objects.push_back(box);
  CellWorld w = build(s);
  mjData* d = w.world().data();
  const CellObject& b = *w.object("box");
  const CellObject& t = *w.object("table");
  EXPECT_LT(t.qpos_adr, 0);
  const Vec3 table0 = body_pos(w, t.body_id);
  for (int i = 0; i < 200; ++i) w.step();
  const Vec3 p0 = body_pos(w, b.body_id);
  EXPECT_NEAR(p0.z(), 0.81, 2e-3);  // resting on the table top
  // A pusher's force (5 N > μ m g = 3.9 N: MuJoCo takes the larger friction of box and table, 1.0) and a twist
  // about z for 0.3 s.
  for (int i = 0; i < 300; ++i) {
    mjtNum* f = d->xfrc_applied + 6 * b.body_id;
    f[0] = 5.0;
    f[5] = 0.15;
    w.step();
  }
  for (int k = 0; k < 6; ++k) d->xfrc_applied[6 * b.body_id + k] = 0;
  for (int i = 0; i < 1000; ++i) w.step();
  const Vec3 p1 = body_pos(w, b.body_id);
  const Mat3 r = m3(d->xmat + 9 * b.body_id);
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  std::printf("[ cell ] pushed box moved %.3f m, turned %.3f rad; stopped at %.1e m/s\n", (p1 - p0).norm(), yaw,
              body_speed(w, b));
  EXPECT_GT(p1.x() - p0.x(), 0.05);
  EXPECT_GT(std::abs(yaw), 0.05);
  EXPECT_NEAR(p1.z(), p0.z(), 2e-3);
  EXPECT_LT(body_speed(w, b), 1e-3);  // friction stopped it
  EXPECT_EQ(body_pos(w, t.body_id), table0);
}

// object_pose and tcp_pose read the same kinematics as mjData (what app code reads instead of mjData), and
// say "none" for an unknown id, a robot without a gripper and an out-of-range index.
TEST(CellWorld, ObjectAndTcpPosesAreTheSimulatorsKinematics) {
  io::Scenario s = empty_scenario();
  s.robots.push_back(panda(true));
  s.robots.push_back(panda(false));
  s.robots[1].id = "bare";
  s.robots[1].base.xyz = Vec3(0, 1.0, 0);
  ObjectSpec table = object("table", ObjectKind::kTable, {0.6, 0.0, 0.2}, {0.4, 0.4, 0.4});
  table.pose.rpy = Vec3(0, 0, 0.3);
  s.objects.push_back(table);
  CellWorld w = build(s);
  for (int i = 0; i < 10; ++i) w.step();
  mj_forward(w.world().model(), w.world().data());
  const mjData* d = w.world().data();
  const std::optional<Iso3> t = w.object_pose("table");
  ASSERT_TRUE(t.has_value());
  const int b = w.object("table")->body_id;
  EXPECT_EQ(t->translation(), v3(d->xpos + 3 * b));
  EXPECT_EQ(t->linear(), m3(d->xmat + 9 * b));
  EXPECT_NEAR(std::atan2(t->linear()(1, 0), t->linear()(0, 0)), 0.3, 1e-12);
  EXPECT_FALSE(w.object_pose("no_such_object").has_value());
  const std::optional<Iso3> tcp = w.tcp_pose(0);
  ASSERT_TRUE(tcp.has_value());
  const int site = w.robots()[0].gripper.tcp_site;
  EXPECT_EQ(tcp->translation(), v3(d->site_xpos + 3 * site));
  EXPECT_EQ(tcp->linear(), m3(d->site_xmat + 9 * site));
  // The site is the model's flange_T_tcp: forward kinematics of the arm at its current q agrees.
  const CellRobot& r = w.robots()[0];
  const int flange = r.binding.body_id.back();
  Iso3 world_T_link = Iso3::Identity();
  world_T_link.translation() = v3(d->xpos + 3 * flange);
  world_T_link.linear() = m3(d->xmat + 9 * flange);
  EXPECT_LT((tcp->translation() - (world_T_link * r.model.tool() * r.flange_T_tcp).translation()).norm(), 1e-12);
  EXPECT_FALSE(w.tcp_pose(1).has_value());  // no gripper
  EXPECT_FALSE(w.tcp_pose(2).has_value());  // no such robot
  EXPECT_FALSE(w.tcp_pose(-1).has_value());
}

TEST(CellWorld, PanelJigTurnsAtJigSpeed) {
  io::Scenario s = empty_scenario();
  ObjectSpec panel = object("panel", ObjectKind::kPanel, {1.0, 0.0, 1.0}, {1.2, 0.004, 0.6});
  panel.radius = 1.5;
  panel.jig_speed = 0.3;
  panel.mass = 8.0;
  s.objects.push_back(panel);
  ObjectSpec marker = object("panel_marker", ObjectKind::kMarker, {0.0, 0.01, 0.0}, {0.05, 0.05, 0.001});
  marker.parent = "panel";
  s.objects.push_back(marker);
  CellWorld w = build(s);
  ASSERT_EQ(w.jigs().size(), 1u);
  const mjData* d = w.world().data();
  const int body = w.object("panel")->body_id;
  double unwrapped = 0, prev = d->qpos[w.jigs()[0].qpos_adr];
  for (int i = 0; i < 3000; ++i) {
    w.step();
    const double a = d->qpos[w.jigs()[0].qpos_adr];
    double da = a - prev;
    if (da > 3.14159) da -= 2 * 3.14159265358979;
    if (da < -3.14159) da += 2 * 3.14159265358979;
    unwrapped += da;
    prev = a;
  }
  EXPECT_NEAR(unwrapped, 0.3 * 3.0, 1e-6);
  mj_forward(w.world().model(), w.world().data());  // body poses of the current qpos
  const Mat3 r = m3(d->xmat + 9 * body);
  EXPECT_NEAR(std::atan2(r(1, 0), r(0, 0)), 0.9, 1e-6);
  // The marker is welded to the panel and turns with it.
  const Mat3 rm = m3(d->xmat + 9 * w.object("panel_marker")->body_id);
  EXPECT_LT((rm - r).norm(), 1e-9);
  EXPECT_NEAR(body_pos(w, body).z(), 1.0, 1e-9);
}

TEST(CellWorld, FtSensorWeighsTheGripper) {
  io::Scenario s = empty_scenario();
  s.robots.push_back(panda(true));
  io::SensorSpec ft;
  ft.id = "wrist_ft";
  ft.kind = io::SensorKind::kFtSensor;
  ft.robot = "arm";
  s.sensors.push_back(ft);
  CellWorld w = build(s);
  const CellRobot& arm = w.robots()[0];
  ASSERT_TRUE(arm.ft.has_value());
  const Payload pay = w.gripper_payload(0);
  EXPECT_NEAR(pay.mass, 0.73, 1e-9);
  EXPECT_NEAR(pay.com.x(), 0.0, 1e-9);
  EXPECT_NEAR(pay.com.y(), 0.0, 1e-9);
  EXPECT_GT(pay.com.z(), 0.0);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat3>(pay.inertia).eigenvalues().minCoeff(), 0.0);
  const std::vector<double> q0 = s.robots[0].initial_q;
  for (int i = 0; i < 1500; ++i) {
    hold(w, 0, q0);
    w.step();
  }
  const mjData* d = w.world().data();
  const Vec3 f_site = v3(d->sensordata + arm.ft->force_adr);
  const Vec3 f_world = m3(d->site_xmat + 9 * arm.ft->site) * f_site;
  const double mg = pay.mass * 9.81;
  const double err = std::abs(f_world.norm() - mg) / mg;
  std::printf("[ cell ] F/T: |f| = %.4f N for m g = %.4f N (error %.3f%%), world direction (%.3f %.3f %.3f)\n",
              f_world.norm(), mg, 100 * err, f_world.x() / f_world.norm(), f_world.y() / f_world.norm(),
              f_world.z() / f_world.norm());
  EXPECT_LT(err, 0.02);
  EXPECT_GT(std::abs(f_world.z()), 0.99 * f_world.norm());  // along gravity
}

// Two robots (a built-in one and a URDF one) in position mode: names prefixed by the robot id, servo targets
// start at initial_q, the exposed models carry the scenario's base, the gripper hangs below the URDF's flange.
TEST(CellWorld, RobotsFromBuiltinAndUrdfWithPositionServos) {
  io::Scenario s = empty_scenario();
  io::RobotSpec a = panda(false);
  a.id = "left";
  a.control_mode = io::ControlMode::kPosition;
  a.base.xyz = Vec3(0, 0.6, 0);
  io::RobotSpec b;
  b.id = "right";
  b.urdf = (std::filesystem::path(__FILE__).parent_path() / "../data/rrp_arm.urdf").string();
  b.base.xyz = Vec3(0, -0.6, 0);
  b.base.rpy = Vec3(0, 0, 0.5);
  b.control_mode = io::ControlMode::kPosition;
  b.initial_q = {0.3, -0.2, 0.05};
  b.gripper = true;
  b.servo.kp = {2000.0};
  b.servo.kv = {5.0};
  s.robots = {a, b};
  CellMjcfExtras ex;
  auto built = CellWorld::build(s, ex);
  ASSERT_TRUE(built.ok()) << built.error().message;
  CellWorld& w = *built;
  const mjModel* m = w.world().model();
  const mjData* d = w.world().data();
  ASSERT_EQ(w.robots().size(), 2u);
  EXPECT_GE(mj_name2id(m, mjOBJ_BODY, "left/panda_link0"), 0);
  EXPECT_GE(mj_name2id(m, mjOBJ_BODY, "right/base"), 0);
  for (size_t r = 0; r < 2; ++r) {
    const CellRobot& cr = w.robots()[r];
    EXPECT_EQ(cr.prefix, s.robots[r].id + "/");
    EXPECT_LT((cr.model.base().translation() - s.robots[r].base.xyz).norm(), 1e-12);
    EXPECT_LT((body_pos(w, cr.binding.body_id[0]) - s.robots[r].base.xyz).norm(), 1e-12);
    for (int j = 0; j < cr.binding.dof; ++j) {
      const size_t k = static_cast<size_t>(j);
      const double q0 = s.robots[r].initial_q.empty() ? 0.0 : s.robots[r].initial_q[k];
      EXPECT_EQ(d->qpos[cr.binding.qpos_adr[k]], q0);
      EXPECT_EQ(d->ctrl[cr.binding.actuator_id[k]], q0);
    }
  }
  const CellRobot& right = w.robots()[1];
  ASSERT_TRUE(right.has_gripper);
  EXPECT_EQ(m->body_parentid[right.gripper.palm_body], right.binding.body_id.back());
  EXPECT_FALSE(w.robots()[0].has_gripper);
  EXPECT_FALSE(w.set_gripper(0, 0.02));
  EXPECT_TRUE(w.set_gripper(1, 0.02));
  for (int i = 0; i < 500; ++i) w.step();
  EXPECT_NEAR(w.gripper_width(1), 0.02, 1e-3);
  for (int i = 0; i < m->nq; ++i) ASSERT_TRUE(std::isfinite(d->qpos[i]));
}

// A fixture given as a mesh file (binary STL written here): a static mesh geom; a missing file is an error.
TEST(CellWorld, FixtureFromMeshFile) {
  const std::string path = (std::filesystem::temp_directory_path() / "cellmate_test_tetra.stl").string();
  {
    const float v[4][3] = {{0, 0, 0}, {0.1f, 0, 0}, {0, 0.1f, 0}, {0, 0, 0.1f}};
    const int f[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    std::ofstream out(path, std::ios::binary);
    const char header[80] = {};
    out.write(header, sizeof header);
    const std::uint32_t n = 4;
    out.write(reinterpret_cast<const char*>(&n), 4);
    for (const auto& t : f) {
      const float normal[3] = {0, 0, 0};
      out.write(reinterpret_cast<const char*>(normal), sizeof normal);
      for (int k : t) out.write(reinterpret_cast<const char*>(v[k]), sizeof v[k]);
      const std::uint16_t attr = 0;
      out.write(reinterpret_cast<const char*>(&attr), 2);
    }
  }
  io::Scenario s = empty_scenario();
  ObjectSpec fixture = object("jig", ObjectKind::kFixture, {0.5, 0, 0.2});
  fixture.mesh = path;
  s.objects = {fixture};
  CellWorld w = build(s);
  const int g = mj_name2id(w.world().model(), mjOBJ_GEOM, "jig_geom");
  ASSERT_GE(g, 0);
  EXPECT_EQ(w.world().model()->geom_type[g], mjGEOM_MESH);
  EXPECT_LT(w.object("jig")->qpos_adr, 0);
  s.objects[0].mesh = path + ".missing";
  auto bad = CellWorld::build(s);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find(".missing"), std::string::npos) << bad.error().message;
  std::filesystem::remove(path);
}

TEST(CellWorld, BadInputIsAnError) {
  {
    io::Scenario s = empty_scenario();
    ObjectSpec a = object("a", ObjectKind::kTable, {0, 0, 0.5}, {1, 1, 1});
    ObjectSpec b = object("b", ObjectKind::kFixture, {0, 0, 0.5}, {0.1, 0.1, 0.1});
    a.parent = "b";
    b.parent = "a";
    s.objects = {a, b};
    auto w = CellWorld::build(s);
    ASSERT_FALSE(w.ok());
    EXPECT_NE(w.error().message.find("cycle"), std::string::npos) << w.error().message;
    std::printf("[ cell ] cycle: %s\n", w.error().message.c_str());
  }
  {
    io::Scenario s = empty_scenario();
    ObjectSpec a = object("a", ObjectKind::kTable, {0, 0, 0.5}, {1, 1, 1});
    a.parent = "nowhere";
    s.objects = {a};
    auto w = CellWorld::build(s);
    ASSERT_FALSE(w.ok());
    EXPECT_NE(w.error().message.find("nowhere"), std::string::npos) << w.error().message;
  }
  {
    io::Scenario s = empty_scenario();
    io::RobotSpec r;
    r.id = "ghost";
    r.urdf = "/nonexistent/robot.urdf";
    s.robots.push_back(r);
    auto w = CellWorld::build(s);
    ASSERT_FALSE(w.ok());
    EXPECT_NE(w.error().message.find("ghost"), std::string::npos) << w.error().message;
    EXPECT_NE(w.error().message.find("URDF"), std::string::npos) << w.error().message;
    std::printf("[ cell ] bad URDF: %s\n", w.error().message.c_str());
  }
  {
    io::Scenario s = empty_scenario();
    io::RobotSpec r = panda(false);
    r.initial_q = {0, 0};
    s.robots.push_back(r);
    auto w = CellWorld::build(s);
    ASSERT_FALSE(w.ok());
    EXPECT_NE(w.error().message.find("initial_q"), std::string::npos) << w.error().message;
  }
  {
    // Two items placed 3 cm into each other (MuJoCo's box-box depth reads 15 mm): refused with their names instead of
    // exploding on the first step.
    io::Scenario s = empty_scenario();
    ObjectSpec a = object("a", ObjectKind::kItem, {0, 0, 0.05}, {0.1, 0.1, 0.1});
    ObjectSpec b = object("b", ObjectKind::kItem, {0.07, 0, 0.05}, {0.1, 0.1, 0.1});
    a.fixed = b.fixed = false;
    s.objects = {a, b};
    auto w = CellWorld::build(s);
    ASSERT_FALSE(w.ok());
    EXPECT_NE(w.error().message.find("'a' and 'b' overlap by "), std::string::npos) << w.error().message;
  }
}

// Not an assertion: mj_step cost of the demo cell and of a Panda + box + 12 items cell.
TEST(CellWorld, StepCost) {
  // Thread CPU time, not wall-clock: the machine running the tests may be shared.
  auto cpu_us = [] {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return 1e6 * static_cast<double>(t.tv_sec) + 1e-3 * static_cast<double>(t.tv_nsec);
  };
  auto time_world = [&](CellWorld& w, const std::vector<double>& q, int steps) {
    const double t0 = cpu_us();
    for (int i = 0; i < steps; ++i) {
      hold(w, 0, q);
      w.step();
    }
    return (cpu_us() - t0) / steps;
  };
  auto sc = io::load_scenario_file(kDemo);
  ASSERT_TRUE(sc.ok());
  CellWorld demo = build(*sc);
  const double us_demo = time_world(demo, sc->robots[0].initial_q, 3000);

  // A Panda with gripper on a table, an open box and 12 items standing on the table (cylinders, then boxes).
  double us_many[2] = {0, 0};
  int ncon_many[2] = {0, 0};
  for (int kind = 0; kind < 2; ++kind) {
    io::Scenario s = empty_scenario();
    s.robots.push_back(panda(true));
    s.robots[0].base.xyz = Vec3(0, 0, 0.75);
    s.objects.push_back(object("table", ObjectKind::kTable, {0.4, 0.0, 0.375}, {1.2, 0.8, 0.75}));
    s.objects.push_back(open_box({0.5, 0.25, 0.81}));
    for (int i = 0; i < 12; ++i) {
      const Vec3 at(0.35 + 0.07 * (i % 4), -0.2 + 0.07 * (i / 4), 0.781);
      ObjectSpec item = cylinder_item("item" + std::to_string(i), at);
      if (kind == 1) {
        item.shape = io::ItemShape::kBox;
        item.size = Vec3(0.05, 0.05, 0.06);
      }
      s.objects.push_back(item);
    }
    CellWorld many = build(s);
    time_world(many, s.robots[0].initial_q, 300);  // settle
    us_many[kind] = time_world(many, s.robots[0].initial_q, 3000);
    ncon_many[kind] = many.world().data()->ncon;
  }
  std::printf(
      "[ cell ] mj_step (+ pre_step, PD; thread CPU time): demo %.1f us (%.0fx real time at 1 kHz, %d contacts); panda "
      "+ box + 12 "
      "cylinder items %.1f us (%.0fx, %d contacts); with 12 box items %.1f us (%.0fx, %d contacts)\n",
      us_demo, 1000.0 / us_demo, demo.world().data()->ncon, us_many[0], 1000.0 / us_many[0], ncon_many[0], us_many[1],
      1000.0 / us_many[1], ncon_many[1]);
}

}  // namespace
}  // namespace cellmate::sim
