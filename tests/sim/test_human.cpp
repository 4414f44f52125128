// The simulated human: avatar dimensions, walking timing and heading, reaching accuracy, the 2 m/s speed cap
// over whole scripts, constant segment lengths, seeded randomization, physical interactions in MuJoCo
// (push_box, rotate_box, remove_item from an open box), zones, posture angles, bad input and update() cost.
#include "cellmate/sim/human.hpp"

#include <malloc.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cellmate/core/geometry.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/core/se3.hpp"
#include "cellmate/sim/cell_world.hpp"
#include "cellmate/sim/mjcf.hpp"
#include "cellmate/sim/simulation.hpp"

namespace cellmate::sim {
namespace {

using io::ActionType;
constexpr double kPi = 3.14159265358979323846;

io::HumanSpec make_spec(const Vec3& start = Vec3::Zero(), double yaw = 0.0) {
  io::HumanSpec s;
  s.id = "worker";
  s.start.xyz = start;
  s.start.rpy = Vec3(0, 0, yaw);
  s.randomize.enabled = false;  // the scripts as written (the script-wide variation: test_coworker_random.cpp)
  return s;
}

io::HumanAction act(ActionType type) {
  io::HumanAction a;
  a.type = type;
  return a;
}

World make_world(const io::HumanSpec& spec, std::vector<std::string> bodies = {}) {
  WorldMjcfOptions o;
  o.extra_bodies = std::move(bodies);
  o.extra_bodies.push_back(human_mjcf(spec));
  auto xml = world_mjcf({}, o);
  EXPECT_TRUE(xml.ok()) << (xml.ok() ? "" : xml.error().message);
  auto w = World::from_xml(*xml);
  EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message) << "\n" << *xml;
  return std::move(*w);
}

HumanBehaviour make_human(const io::HumanSpec& spec, const io::Scenario& sc, World& w, std::uint64_t seed = 1) {
  auto h = HumanBehaviour::create(spec, sc, seed);
  EXPECT_TRUE(h.ok()) << (h.ok() ? "" : h.error().message);
  HumanBehaviour hb = std::move(*h);
  const Status st = hb.bind(w.model());
  EXPECT_TRUE(st.ok()) << (st.ok() ? "" : st.error().message);
  return hb;
}

// Steps time at dt until the script is done (plus `tail`) or t_max; physics only when asked (kinematic tests
// need just the mocap writes). `each` sees every step.
void run(World& w, HumanBehaviour& h, double t_max, bool physics, const std::function<void(double)>& each = nullptr,
         double tail = 0.0) {
  const double dt = w.model()->opt.timestep;
  double done_at = -1;
  for (int i = 0;; ++i) {
    const double t = i * dt;
    if (t > t_max) break;
    ASSERT_TRUE(h.update(t, w.model(), w.data()));
    if (each) each(t);
    if (physics) mj_step(w.model(), w.data());
    if (h.finished() && done_at < 0) done_at = t;
    if (done_at >= 0 && t >= done_at + tail) break;
  }
}

std::string free_box_body(const std::string& name, const Vec3& c, const Vec3& half, double mass, double friction) {
  char b[512];
  std::snprintf(b, sizeof b,
                "<body name=\"%s\" pos=\"%g %g %g\"><freejoint/><geom type=\"box\" size=\"%g %g %g\" mass=\"%g\" "
                "friction=\"%g 0.005 0.0001\"/></body>",
                name.c_str(), c.x(), c.y(), c.z(), half.x(), half.y(), half.z(), mass, friction);
  return b;
}
std::string table_body(const Vec3& c, const Vec3& half) {
  char b[256];
  std::snprintf(b, sizeof b, "<body name=\"table\" pos=\"%g %g %g\"><geom type=\"box\" size=\"%g %g %g\"/></body>",
                c.x(), c.y(), c.z(), half.x(), half.y(), half.z());
  return b;
}
io::ObjectSpec object(const std::string& id, io::ObjectKind kind, const Vec3& pos, const Vec3& size, double mass,
                      bool fixed) {
  io::ObjectSpec o;
  o.id = id;
  o.kind = kind;
  o.pose.xyz = pos;
  o.size = size;
  o.mass = mass;
  o.fixed = fixed;
  return o;
}

double yaw_of(const mjData* d, int body) {
  const mjtNum* q = d->xquat + 4 * body;
  return std::atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] * q[2] + q[3] * q[3]));
}

bool has_event(const HumanBehaviour& h, const std::string& what) {
  for (const HumanEvent& e : h.events())
    if (e.what == what) return true;
  return false;
}

// ---------------------------------------------------------------------------------------------------------------

TEST(Human, AvatarDimensions) {
  for (double height : {1.60, 1.75, 1.90}) {
    io::HumanSpec spec = make_spec(Vec3(1, 2, 0), 0.7);
    spec.avatar.height = height;
    spec.avatar.shoulder_width = 0.24 * height;
    spec.avatar.arm_length = 0.4 * height;
    World w = make_world(spec);
    io::Scenario sc;
    HumanBehaviour h = make_human(spec, sc, w);
    ASSERT_TRUE(h.update(0.0, w.model(), w.data()));
    mj_forward(w.model(), w.data());
    auto hb = bind_human(w.model());
    ASSERT_TRUE(hb.ok());
    double top = -1e9, bottom = 1e9;
    for (int g : hb->geom) {
      const mjtNum* p = w.data()->geom_xpos + 3 * g;
      const mjtNum* R = w.data()->geom_xmat + 9 * g;
      const double r = w.model()->geom_size[3 * g];
      const double half = w.model()->geom_type[g] == mjGEOM_CAPSULE ? w.model()->geom_size[3 * g + 1] : 0.0;
      for (double s : {-1.0, 1.0}) {
        const double z = p[2] + s * half * R[8];  // R[8]: z component of the geom's z axis
        top = std::max(top, z + r);
        bottom = std::min(bottom, z - r);
      }
    }
    EXPECT_NEAR(top, height, 0.02) << "standing height";
    EXPECT_NEAR(bottom, 0.0, 0.01) << "feet on the floor";
    const Skeleton& s = h.skeleton();
    EXPECT_NEAR((s[HumanJoint::kShoulderL] - s[HumanJoint::kShoulderR]).norm(), spec.avatar.shoulder_width, 1e-9);
    EXPECT_NEAR((s[HumanJoint::kShoulderL] - s[HumanJoint::kWristL]).norm(), spec.avatar.arm_length, 1e-9);
    EXPECT_NEAR(s[HumanJoint::kPelvis].x(), 1.0, 1e-12);
    EXPECT_NEAR(s[HumanJoint::kPelvis].y(), 2.0, 1e-12);
    // Left is the avatar's left: heading 0.7 rad → left is at heading + 90°.
    const Vec3 left = s[HumanJoint::kShoulderL] - s[HumanJoint::kShoulderR];
    EXPECT_NEAR(std::atan2(left.y(), left.x()), 0.7 + kPi / 2, 1e-9);
  }
}

TEST(Human, WalkToArrivesOnTimeAndFacesDirection) {
  io::HumanSpec spec = make_spec();
  auto w1 = act(ActionType::kWalkTo);
  w1.start_s = 0.5;
  w1.target = Vec3(3, 0, 0);
  w1.speed = 1.2;
  auto w2 = act(ActionType::kWalkTo);
  w2.target = Vec3(3, 2, 0);
  w2.speed = 0.8;
  spec.script = {w1, w2};
  World w = make_world(spec);
  io::Scenario sc;
  HumanBehaviour h = make_human(spec, sc, w);
  double moved_at = -1, arrived_at = -1, move2 = -1, arrived2 = -1;
  Vec2 last(0, 0);
  run(w, h, 20.0, false, [&](double t) {
    const Vec2 p = h.skeleton()[HumanJoint::kPelvis].head<2>();
    if (moved_at < 0 && p.norm() > 1e-9) moved_at = t;
    if (arrived_at < 0 && (p - Vec2(3, 0)).norm() < 1e-9) arrived_at = t;
    if (arrived_at >= 0 && move2 < 0 && (p - Vec2(3, 0)).norm() > 1e-9) move2 = t;
    if (move2 >= 0 && arrived2 < 0 && (p - Vec2(3, 2)).norm() < 1e-9) arrived2 = t;
    // Straight line: y stays 0 on the first leg.
    if (arrived_at < 0) {
      EXPECT_NEAR(p.y(), 0.0, 1e-12);
    }
    last = p;
  });
  EXPECT_NEAR(moved_at, 0.5, 2e-3);
  EXPECT_NEAR(arrived_at - moved_at, 3.0 / 1.2, 2e-3);  // distance / speed (facing +x already: no turn)
  EXPECT_NEAR(arrived2 - move2, 2.0 / 0.8, 2e-3);       // after turning in place
  EXPECT_NEAR(h.heading(), kPi / 2, 1e-9) << "faces the direction of travel";
  EXPECT_TRUE(h.finished());
  EXPECT_NEAR(h.action_start(0), 0.5, 1e-12);
  EXPECT_NEAR(h.action_start(1), h.action_end(0), 1e-12);
}

// A long script without objects: fast walks with turns, reaches high, low, far (stepping) and behind.
io::HumanSpec busy_script() {
  io::HumanSpec spec = make_spec(Vec3(0, 0, 0), 0.3);
  auto walk = [](Vec3 t, double v) {
    auto a = act(ActionType::kWalkTo);
    a.target = t;
    a.speed = v;
    a.randomize.speed_min = 0.8 * v;
    a.randomize.speed_max = std::min(2.0, 1.3 * v);
    a.randomize.start_jitter_s = 0.3;
    return a;
  };
  auto reach = [](Vec3 t, const char* hand, double dur, double v = 1.0) {
    auto a = act(ActionType::kReach);
    a.target = t;
    a.hand = hand;
    a.duration_s = dur;
    a.speed = v;
    a.randomize.position_jitter_m = 0.05;
    return a;
  };
  spec.script = {walk(Vec3(3, 1, 0), 2.0),
                 reach(Vec3(3.5, 1.2, 1.0), "right", 0.0, 2.0),
                 reach(Vec3(2.6, 1.0, 1.9), "left", 0.5),
                 walk(Vec3(0, -1, 0), 1.5),
                 reach(Vec3(0.3, -2.0, 0.5), "right", 0.0, 1.8),
                 reach(Vec3(-1.5, -1.0, 1.2), "left", 0.0, 2.0),
                 walk(Vec3(1, 1, 0), 1.0),
                 act(ActionType::kStand)};
  spec.script.back().duration_s = 0.5;
  return spec;
}

TEST(Human, SpeedNeverExceedsTwoMetresPerSecond) {
  const io::HumanSpec spec = busy_script();
  World w = make_world(spec);
  io::Scenario sc;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    HumanBehaviour h = make_human(spec, sc, w, seed);
    const double dt = w.model()->opt.timestep;
    Skeleton prev = h.skeleton();
    double worst[3] = {0, 0, 0};
    run(w, h, 60.0, false, [&](double) {
      const Skeleton& s = h.skeleton();
      const HumanJoint js[3] = {HumanJoint::kPelvis, HumanJoint::kHandL, HumanJoint::kHandR};
      for (int k = 0; k < 3; ++k) worst[k] = std::max(worst[k], (s[js[k]] - prev[js[k]]).norm() / dt);
      prev = s;
    });
    EXPECT_TRUE(h.finished());
    std::printf("seed %llu: peak speeds pelvis %.3f, left hand %.3f, right hand %.3f m/s\n",
                static_cast<unsigned long long>(seed), worst[0], worst[1], worst[2]);
    for (double v : worst) EXPECT_LE(v, 2.0 + 1e-6);
  }
}

TEST(Human, ReachPutsHandAtTarget) {
  struct Case {
    Vec3 target;
    const char* hand;
  };
  // In front, to the side, low (leaning), far (stepping), behind (turning).
  const Case cases[] = {{Vec3(0.5, -0.2, 1.2), "right"},
                        {Vec3(0.3, 0.5, 1.0), "left"},
                        {Vec3(0.45, -0.2, 0.55), "right"},
                        {Vec3(2.0, 1.0, 1.0), "right"},
                        {Vec3(-0.6, 0.1, 1.3), "left"}};
  for (const Case& c : cases) {
    io::HumanSpec spec = make_spec();
    auto a = act(ActionType::kReach);
    a.target = c.target;
    a.hand = c.hand;
    a.duration_s = 1.0;
    spec.script = {a};
    World w = make_world(spec);
    io::Scenario sc;
    HumanBehaviour h = make_human(spec, sc, w);
    run(w, h, 20.0, false);
    const HumanJoint hj = std::string(c.hand) == "left" ? HumanJoint::kHandL : HumanJoint::kHandR;
    EXPECT_LT((h.skeleton()[hj] - c.target).norm(), 0.01) << c.target.transpose();
    EXPECT_EQ(h.clamped_reaches(), 0);
    if (c.target.z() < 0.7) {
      EXPECT_GT(h.posture().trunk_flexion, 0.2) << "leans for a low target";
    }
  }
  // Out of reach (3 m up): the hand goes as close as it can, and says so.
  io::HumanSpec spec = make_spec();
  auto a = act(ActionType::kReach);
  a.target = Vec3(0.3, 0, 3.0);
  spec.script = {a};
  World w = make_world(spec);
  io::Scenario sc;
  HumanBehaviour h = make_human(spec, sc, w);
  run(w, h, 20.0, false);
  EXPECT_EQ(h.clamped_reaches(), 1);
  EXPECT_GT(h.skeleton()[HumanJoint::kHandR].z(), 2.0);
}

TEST(Human, SegmentLengthsStayConstant) {
  const io::HumanSpec spec = busy_script();
  World w = make_world(spec);
  io::Scenario sc;
  HumanBehaviour h = make_human(spec, sc, w);
  auto hb = bind_human(w.model());
  ASSERT_TRUE(hb.ok());
  const Skeleton s0 = h.skeleton();
  const std::pair<HumanJoint, HumanJoint> bones[] = {
      {HumanJoint::kPelvis, HumanJoint::kNeck},      {HumanJoint::kNeck, HumanJoint::kHead},
      {HumanJoint::kPelvis, HumanJoint::kShoulderL}, {HumanJoint::kShoulderL, HumanJoint::kShoulderR},
      {HumanJoint::kShoulderL, HumanJoint::kElbowL}, {HumanJoint::kShoulderR, HumanJoint::kElbowR},
      {HumanJoint::kElbowL, HumanJoint::kWristL},    {HumanJoint::kElbowR, HumanJoint::kWristR},
      {HumanJoint::kWristL, HumanJoint::kHandL},     {HumanJoint::kWristR, HumanJoint::kHandR},
      {HumanJoint::kHipL, HumanJoint::kKneeL},       {HumanJoint::kHipR, HumanJoint::kKneeR},
      {HumanJoint::kKneeL, HumanJoint::kAnkleL},     {HumanJoint::kKneeR, HumanJoint::kAnkleR},
      {HumanJoint::kAnkleL, HumanJoint::kToeL},      {HumanJoint::kHipL, HumanJoint::kHipR},
      {HumanJoint::kPelvis, HumanJoint::kHipR}};
  double worst = 0, worst_mocap = 0;
  int step = 0;
  run(w, h, 60.0, false, [&](double) {
    const Skeleton& s = h.skeleton();
    for (auto [a, b] : bones) worst = std::max(worst, std::abs((s[a] - s[b]).norm() - (s0[a] - s0[b]).norm()));
    // The capsules follow the skeleton: each mocap body sits at its segment's midpoint.
    if (++step % 97 == 0) {
      const int up = hb->mocap[static_cast<std::size_t>(HumanSegment::kForearmR)];
      const Vec3 mid = 0.5 * (s[HumanJoint::kElbowR] + s[HumanJoint::kWristR]);
      worst_mocap = std::max(
          worst_mocap,
          (Vec3(w.data()->mocap_pos[3 * up], w.data()->mocap_pos[3 * up + 1], w.data()->mocap_pos[3 * up + 2]) - mid)
              .norm());
    }
  });
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(worst_mocap, 1e-12);
}

TEST(Human, SeedDeterminesTimelineAndTrajectory) {
  io::HumanSpec spec = make_spec(Vec3(2, 1.5, 0), kPi);
  auto a = act(ActionType::kWalkTo);
  a.start_s = 1.0;
  a.target = Vec3(0.75, 0.75, 0);
  a.randomize = {0.5, 0.05, 1.0, 1.5};
  auto b = act(ActionType::kReach);
  b.target = Vec3(0.5, 0.4, 1.0);
  b.randomize.start_jitter_s = 0.4;
  spec.script = {a, b};
  World w = make_world(spec);
  io::Scenario sc;
  auto trajectory = [&](std::uint64_t seed, std::vector<TimelineEntry>& tl) {
    HumanBehaviour h = make_human(spec, sc, w, seed);
    tl = h.timeline();
    std::vector<Vec3> out;
    run(w, h, 10.0, false, [&](double) { out.push_back(h.skeleton()[HumanJoint::kHandR]); });
    return out;
  };
  std::vector<TimelineEntry> t1, t2;
  const auto p1 = trajectory(7, t1), p2 = trajectory(7, t2);
  ASSERT_EQ(p1.size(), p2.size());
  for (std::size_t i = 0; i < p1.size(); ++i) ASSERT_EQ(p1[i], p2[i]) << i;
  ASSERT_EQ(t1.size(), t2.size());
  for (std::size_t i = 0; i < t1.size(); ++i) {
    EXPECT_EQ(t1[i].start_s, t2[i].start_s);
    EXPECT_EQ(t1[i].delay_s, t2[i].delay_s);
    EXPECT_EQ(t1[i].speed, t2[i].speed);
    EXPECT_EQ(*t1[i].target, *t2[i].target);
  }
  std::vector<double> starts;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    auto h = HumanBehaviour::create(spec, sc, seed);
    ASSERT_TRUE(h.ok());
    const TimelineEntry& e = h->timeline()[0];
    EXPECT_GE(e.start_s, 0.5);
    EXPECT_LE(e.start_s, 1.5);
    EXPECT_GE(e.speed, 1.0);
    EXPECT_LE(e.speed, 1.5);
    EXPECT_LE((e.target->head<2>() - Vec2(0.75, 0.75)).cwiseAbs().maxCoeff(), 0.05);
    EXPECT_EQ(e.target->z(), 0.0);
    const TimelineEntry& r = h->timeline()[1];
    EXPECT_LT(r.start_s, 0.0);  // relative: after the walk, delayed by at most the jitter
    EXPECT_GE(r.delay_s, 0.0);
    EXPECT_LE(r.delay_s, 0.4);
    starts.push_back(e.start_s);
  }
  std::sort(starts.begin(), starts.end());
  EXPECT_GT(starts.back() - starts.front(), 0.3) << "different seeds give different start times";
}

// A free 0.4 kg box on a table, the human behind it.
struct TableScene {
  io::Scenario sc;
  std::vector<std::string> bodies;
  TableScene() {
    bodies.push_back(table_body(Vec3(0.8, 0, 0.375), Vec3(0.3, 0.4, 0.375)));
    bodies.push_back(free_box_body("box", Vec3(0.8, 0, 0.85), Vec3(0.1, 0.1, 0.1), 0.4, 0.6));
    sc.objects.push_back(object("box", io::ObjectKind::kBox, Vec3(0.8, 0, 0.85), Vec3(0.2, 0.2, 0.2), 0.4, false));
  }
};

TEST(Human, PushBoxMovesItByTheDisplacement) {
  for (const Vec3& disp : {Vec3(0.10, 0, 0), Vec3(0.06, 0.06, 0)}) {
    TableScene scene;
    io::HumanSpec spec = make_spec(Vec3(-0.4, 0.3, 0), 0.0);
    auto a = act(ActionType::kPushBox);
    a.object = "box";
    a.displacement = disp;
    a.duration_s = 1.0;
    spec.script = {a};
    World w = make_world(spec, scene.bodies);
    HumanBehaviour h = make_human(spec, scene.sc, w);
    const int box = mj_name2id(w.model(), mjOBJ_BODY, "box");
    const Vec3 p0(w.data()->xpos[3 * box], w.data()->xpos[3 * box + 1], w.data()->xpos[3 * box + 2]);
    run(w, h, 20.0, true, nullptr, 1.0);
    ASSERT_TRUE(h.finished());
    const Vec3 moved = Vec3(w.data()->xpos[3 * box], w.data()->xpos[3 * box + 1], w.data()->xpos[3 * box + 2]) - p0;
    const double along = moved.dot(disp.normalized()), across = (moved - along * disp.normalized()).norm();
    std::printf("push %.3f %.3f: box moved %.4f along, %.4f across, yaw %.3f rad\n", disp.x(), disp.y(), along, across,
                yaw_of(w.data(), box));
    EXPECT_GT(along, 0.5 * disp.norm());
    EXPECT_LT(along, 1.5 * disp.norm());
    EXPECT_LT(across, 0.3 * disp.norm());
    EXPECT_NEAR(moved.z(), 0.0, 0.005) << "still on the table";
  }
}

TEST(Human, RotateBoxTurnsItTheRightWay) {
  for (double angle : {0.5, -0.5}) {
    TableScene scene;
    io::HumanSpec spec = make_spec(Vec3(-0.4, 0, 0), 0.0);
    auto a = act(ActionType::kRotateBox);
    a.object = "box";
    a.angle = angle;
    a.duration_s = 1.0;
    spec.script = {a};
    World w = make_world(spec, scene.bodies);
    HumanBehaviour h = make_human(spec, scene.sc, w);
    const int box = mj_name2id(w.model(), mjOBJ_BODY, "box");
    run(w, h, 20.0, true, nullptr, 1.0);
    ASSERT_TRUE(h.finished());
    const double yaw = yaw_of(w.data(), box);
    std::printf("rotate %.2f: box yaw %.3f rad\n", angle, yaw);
    EXPECT_GT(yaw * angle, 0.0) << "right direction";
    EXPECT_GT(std::abs(yaw), 0.5 * std::abs(angle)) << "by a clear amount";
    EXPECT_LT(std::abs(yaw), 1.5 * std::abs(angle));
  }
}

TEST(Human, RemoveItemCarriesItOutOfAnOpenBoxAndDropsIt) {
  // An open bin on a table: floor + 4 walls, 0.3 × 0.2 × 0.12 m, walls 5 mm; a 4 × 4 × 6 cm item inside.
  const Vec3 c(0.7, -0.1, 0.81);
  char bin[1024];
  std::snprintf(bin, sizeof bin,
                "<body name=\"bin\" pos=\"%g %g %g\">"
                "<geom type=\"box\" size=\"0.15 0.1 0.0025\" pos=\"0 0 -0.0575\"/>"
                "<geom type=\"box\" size=\"0.0025 0.1 0.06\" pos=\"0.1475 0 0\"/>"
                "<geom type=\"box\" size=\"0.0025 0.1 0.06\" pos=\"-0.1475 0 0\"/>"
                "<geom type=\"box\" size=\"0.15 0.0025 0.06\" pos=\"0 0.0975 0\"/>"
                "<geom type=\"box\" size=\"0.15 0.0025 0.06\" pos=\"0 -0.0975 0\"/></body>",
                c.x(), c.y(), c.z());
  const Vec3 item0(0.72, -0.08, 0.755 + 0.03 + 0.001);
  std::vector<std::string> bodies = {table_body(Vec3(0.8, 0, 0.375), Vec3(0.3, 0.4, 0.375)), bin,
                                     free_box_body("item1", item0, Vec3(0.02, 0.02, 0.03), 0.08, 0.8)};
  io::Scenario sc;
  sc.objects.push_back(object("bin", io::ObjectKind::kBox, c, Vec3(0.3, 0.2, 0.12), 0.4, true));
  io::ObjectSpec item = object("item1", io::ObjectKind::kItem, item0, Vec3(0.04, 0.04, 0.06), 0.08, false);
  sc.objects.push_back(item);
  io::HumanSpec spec = make_spec(Vec3(-0.3, -0.1, 0), 0.0);
  auto a = act(ActionType::kRemoveItem);
  a.object = "item1";
  a.target = Vec3(-0.4, 0.9, 0.9);
  a.duration_s = 2.0;
  spec.script = {a};
  World w = make_world(spec, bodies);
  HumanBehaviour h = make_human(spec, sc, w);
  const int ib = mj_name2id(w.model(), mjOBJ_BODY, "item1");
  for (int i = 0; i < 200; ++i) mj_step(w.model(), w.data());  // let the item settle in the bin
  double max_z = 0;
  bool was_carried = false;
  const double t_settle = 200 * w.model()->opt.timestep;
  const double dt = w.model()->opt.timestep;
  double done = -1;
  for (int i = 0; i < 30000; ++i) {
    const double t = t_settle + i * dt;
    ASSERT_TRUE(h.update(t, w.model(), w.data()));
    mj_step(w.model(), w.data());
    max_z = std::max(max_z, w.data()->xpos[3 * ib + 2]);
    was_carried = was_carried || h.carrying();
    if (h.finished() && done < 0) done = t;
    if (done > 0 && t > done + 1.5) break;
  }
  ASSERT_TRUE(h.finished());
  EXPECT_TRUE(was_carried);
  EXPECT_FALSE(h.carrying());
  EXPECT_TRUE(has_event(h, "picked item1"));
  EXPECT_TRUE(has_event(h, "released item1"));
  EXPECT_GT(max_z, 0.81 + 0.06 + 0.03) << "lifted over the bin's rim";
  const Vec3 p(w.data()->xpos[3 * ib], w.data()->xpos[3 * ib + 1], w.data()->xpos[3 * ib + 2]);
  std::printf("item dropped at %.3f %.3f %.3f (target %.2f %.2f)\n", p.x(), p.y(), p.z(), a.target->x(), a.target->y());
  EXPECT_LT((p.head<2>() - a.target->head<2>()).norm(), 0.15) << "near the target";
  EXPECT_LT(p.z(), 0.05) << "dropped to the floor";
}

TEST(Human, ZonesAndEvents) {
  io::Scenario sc;
  io::ZoneSpec z;
  z.id = "shared_workspace";
  z.center = Vec3(2, 0, 1);
  z.size = Vec3(1, 1, 2);
  sc.zones.push_back(z);
  io::HumanSpec spec = make_spec();
  auto e = act(ActionType::kEnterZone);
  e.zone = "shared_workspace";
  auto s = act(ActionType::kStand);
  s.duration_s = 0.5;
  auto l = act(ActionType::kLeaveZone);
  l.zone = "shared_workspace";
  spec.script = {e, s, l};
  World w = make_world(spec);
  HumanBehaviour h = make_human(spec, sc, w);
  bool inside_during_stand = false;
  run(w, h, 20.0, false, [&](double) {
    if (h.current_action_type() == ActionType::kStand) {
      inside_during_stand = h.in_zone("shared_workspace") && h.in_zone(0);
      EXPECT_NE(h.state().find("stand"), std::string_view::npos) << h.state();
    }
  });
  EXPECT_TRUE(inside_during_stand);
  EXPECT_FALSE(h.in_zone("shared_workspace"));
  EXPECT_TRUE(has_event(h, "entered zone shared_workspace"));
  EXPECT_TRUE(has_event(h, "left zone shared_workspace"));
  // Entered at the centre, left to the nearest side + 0.3 m (from x = 2 the sides are equally near: +x wins).
  const Vec2 p = h.skeleton()[HumanJoint::kPelvis].head<2>();
  EXPECT_NEAR((p - Vec2(2, 0)).cwiseAbs().maxCoeff(), 0.8, 1e-9);
  EXPECT_EQ(h.events_dropped(), 0u);
  EXPECT_EQ(h.state(), "done");
}

// leave_zone's nearest side may lie across a bench: the avatar is kinematic, so that walk would sweep everything on
// the bench off it (measured in box_filling.yaml: the box and two shells thrown to the floor). The exit is the
// nearest side whose path keeps clear of the furniture.
TEST(Human, LeaveZoneDoesNotWalkThroughTheBench) {
  io::Scenario sc;
  io::ObjectSpec bench;
  bench.id = "bench";
  bench.kind = io::ObjectKind::kTable;
  bench.pose.xyz = Vec3(0.35, 0.15, 0.375);
  bench.size = Vec3(1.1, 0.9, 0.75);  // y from -0.30 to 0.60
  sc.objects.push_back(bench);
  io::ZoneSpec z;
  z.id = "bench_front";
  z.center = Vec3(0.4, 0.95, 1.0);
  z.size = Vec3(1.2, 0.6, 2.0);  // y from 0.65 to 1.25: the bench side is the nearest from y = 0.78
  sc.zones.push_back(z);
  io::HumanSpec spec = make_spec(Vec3(0.45, 1.6, 0), -kPi / 2);
  auto walk = act(ActionType::kWalkTo);
  walk.target = Vec3(0.45, 0.78, 0);
  auto leave = act(ActionType::kLeaveZone);
  leave.zone = "bench_front";
  spec.script = {walk, leave};
  World w = make_world(spec);
  HumanBehaviour h = make_human(spec, sc, w);
  double min_gap = 1e9;
  bool leaving = false;
  run(w, h, 30.0, false, [&](double) {
    if (h.current_action_type() == ActionType::kLeaveZone) leaving = true;
    if (!leaving) return;
    const Vec3 p = h.skeleton()[HumanJoint::kPelvis];
    min_gap = std::min(min_gap, p.y() - 0.60);  // to the bench's edge
  });
  ASSERT_TRUE(h.finished());
  EXPECT_FALSE(h.in_zone("bench_front"));
  const Vec2 p = h.skeleton()[HumanJoint::kPelvis].head<2>();
  EXPECT_GT(p.y(), 1.25) << "left by the far side";
  EXPECT_GT(min_gap, 0.17) << "never closer to the bench than where the leave began (0.18 m)";
  // Without furniture in the way, the nearest side is still taken (the bench side here).
  io::Scenario bare;
  bare.zones = sc.zones;
  World w2 = make_world(spec);
  HumanBehaviour h2 = make_human(spec, bare, w2);
  run(w2, h2, 30.0, false);
  EXPECT_LT(h2.skeleton()[HumanJoint::kPelvis].y(), 0.65);
}

TEST(Human, PostureOfKnownPoses) {
  // Standing: everything 0.
  io::HumanSpec spec = make_spec();
  io::Scenario sc;
  auto h = HumanBehaviour::create(spec, sc, 0);
  ASSERT_TRUE(h.ok());
  const Posture p0 = h->posture();
  EXPECT_NEAR(p0.trunk_flexion, 0, 1e-12);
  EXPECT_NEAR(p0.trunk_lateral_bend, 0, 1e-12);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(p0.arm[k].shoulder_flexion, 0, 1e-12);
    EXPECT_NEAR(p0.arm[k].shoulder_abduction, 0, 1e-12);
    EXPECT_NEAR(p0.arm[k].elbow_flexion, 0, 1e-12);
    EXPECT_NEAR(p0.knee_flexion[k], 0, 1e-12);
    EXPECT_NEAR(p0.hip_flexion[k], 0, 1e-12);
  }
  // Hand-built poses: right arm straight forward, left arm straight out with the elbow at 90° upward;
  // the trunk bent 30° forward.
  Skeleton s = h->skeleton();
  const double b = 30 * kPi / 180;
  const Vec3 pel = s[HumanJoint::kPelvis];
  const Vec3 z(std::sin(b), 0, std::cos(b)), x(std::cos(b), 0, -std::sin(b)), y(0, 1, 0);
  s[HumanJoint::kNeck] = pel + 0.5 * z;
  s[HumanJoint::kShoulderR] = pel + 0.45 * z - 0.2 * y;
  s[HumanJoint::kElbowR] = s[HumanJoint::kShoulderR] + 0.3 * x;
  s[HumanJoint::kWristR] = s[HumanJoint::kElbowR] + 0.25 * x;
  s[HumanJoint::kShoulderL] = pel + 0.45 * z + 0.2 * y;
  s[HumanJoint::kElbowL] = s[HumanJoint::kShoulderL] + 0.3 * y;
  s[HumanJoint::kWristL] = s[HumanJoint::kElbowL] + 0.25 * z;
  const Posture p = posture(s);
  EXPECT_NEAR(p.trunk_flexion, b, 1e-9);
  EXPECT_NEAR(p.arm[kRight].shoulder_flexion, kPi / 2, 1e-9);
  EXPECT_NEAR(p.arm[kRight].elbow_flexion, 0, 1e-9);
  EXPECT_NEAR(p.arm[kLeft].shoulder_abduction, kPi / 2, 1e-9);
  EXPECT_NEAR(p.arm[kLeft].elbow_flexion, kPi / 2, 1e-9);
  EXPECT_NEAR(p.hip_flexion[kLeft], b, 1e-9) << "thigh vertical, trunk bent: hip flexed by the bend";
}

TEST(Human, BadInputIsReportedNotCrashed) {
  io::Scenario sc;
  sc.objects.push_back(object("box", io::ObjectKind::kBox, Vec3(1, 0, 0.5), Vec3(0.2, 0.2, 0.2), 0.4, false));
  auto expect_error = [&](io::HumanAction a, const std::string& needle) {
    io::HumanSpec spec = make_spec();
    spec.script = {a};
    auto h = HumanBehaviour::create(spec, sc, 0);
    ASSERT_FALSE(h.ok()) << needle;
    EXPECT_NE(h.error().message.find(needle), std::string::npos) << h.error().message;
  };
  auto r = act(ActionType::kReach);
  r.target = Vec3(std::nan(""), 0, 1);
  expect_error(r, "target must be finite");
  auto p = act(ActionType::kPickPlace);
  p.object = "nothing_here";
  p.target = Vec3(1, 1, 1);
  expect_error(p, "object 'nothing_here' is not in the scenario");
  auto z = act(ActionType::kEnterZone);
  z.zone = "nowhere";
  expect_error(z, "zone 'nowhere'");
  auto hand = act(ActionType::kReach);
  hand.target = Vec3(1, 0, 1);
  hand.hand = "middle";
  expect_error(hand, "hand must be");
  auto nt = act(ActionType::kWalkTo);
  expect_error(nt, "needs a target");
  io::HumanSpec tall = make_spec();
  tall.avatar.height = 4.0;
  EXPECT_FALSE(HumanBehaviour::create(tall, sc, 0).ok());

  // In the scenario but not in the MuJoCo world, or not free: bind() says so.
  io::HumanSpec spec = make_spec();
  auto push = act(ActionType::kPushBox);
  push.object = "box";
  push.displacement = Vec3(0.1, 0, 0);
  spec.script = {push};
  auto h = HumanBehaviour::create(spec, sc, 0);
  ASSERT_TRUE(h.ok());
  World w = make_world(spec);
  const Status st = h->bind(w.model());
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("'box'"), std::string::npos) << st.error().message;
  EXPECT_FALSE(h->update(0.0, w.model(), w.data())) << "unbound: does nothing";
  World wf = make_world(spec, {"<body name=\"box\" pos=\"1 0 0.5\"><geom type=\"box\" size=\"0.1 0.1 0.1\"/></body>"});
  const Status st2 = h->bind(wf.model());
  ASSERT_FALSE(st2.ok());
  EXPECT_NE(st2.error().message.find("free body"), std::string::npos) << st2.error().message;
  // No avatar in the model.
  auto xml = world_mjcf({}, {});
  ASSERT_TRUE(xml.ok());
  auto empty = World::from_xml(*xml);
  ASSERT_TRUE(empty.ok());
  EXPECT_FALSE(bind_human(empty->model()).ok());
}

TEST(Human, SpeedOverrideFault) {
  io::HumanSpec spec = make_spec();
  auto a = act(ActionType::kWalkTo);
  a.target = Vec3(6, 0, 0);
  a.speed = 1.0;
  spec.script = {a};
  World w = make_world(spec);
  io::Scenario sc;
  HumanBehaviour h = make_human(spec, sc, w);
  EXPECT_EQ(h.max_speed(), 2.0);
  h.set_speed_override(3.0);
  EXPECT_EQ(h.max_speed(), 3.0);
  run(w, h, 10.0, false);
  EXPECT_NEAR(h.action_end(0), 2.0, 2e-3) << "6 m at 3 m/s";
  h.set_speed_override(0.0);
  EXPECT_EQ(h.max_speed(), 2.0);
}

TEST(Human, AppearanceSkinAndClothing) {
  io::HumanSpec spec = make_spec();
  World w = make_world(spec);
  auto hb = bind_human(w.model());
  ASSERT_TRUE(hb.ok());
  SceneAppearance app;
  human_appearance(w.model(), *hb, app);
  ASSERT_EQ(app.geoms.size(), static_cast<std::size_t>(w.model()->ngeom));
  auto temp = [&](HumanSegment s) {
    return app.geoms[static_cast<std::size_t>(hb->geom[static_cast<std::size_t>(s)])].temperature_C;
  };
  EXPECT_NEAR(temp(HumanSegment::kHead), 34.0f, 1e-6);
  EXPECT_NEAR(temp(HumanSegment::kHandR), 34.0f, 1e-6);
  EXPECT_NEAR(temp(HumanSegment::kForearmL), 34.0f, 1e-6);
  EXPECT_NEAR(temp(HumanSegment::kTorso), 30.0f, 1e-6);
}

// update() must not touch the heap once created and bound; also reports its cost.
// update() runs in the simulator's 1 ms loop: it must not allocate. Its cost is measured in bench/bench_sim.cpp
// (Sim/human_update), not asserted here.
TEST(Human, UpdateIsAllocationFree) {
  const io::HumanSpec spec = busy_script();
  World w = make_world(spec);
  io::Scenario sc;
  HumanBehaviour h = make_human(spec, sc, w);
  ASSERT_TRUE(h.update(0.0, w.model(), w.data()));
  const double dt = 1e-3;
  const struct mallinfo2 before = mallinfo2();
  int n = 0;
  for (; n < 40000 && !h.finished(); ++n) h.update(n * dt, w.model(), w.data());
  const struct mallinfo2 after = mallinfo2();
  EXPECT_GT(n, 1000);  // the script ran
  EXPECT_EQ(before.uordblks, after.uordblks) << "bytes in use changed during update()";
  EXPECT_EQ(before.hblkhd, after.hblkhd);
}

}  // namespace
}  // namespace cellmate::sim

namespace cellmate::sim {
namespace {

// Body MJCF for the scenario objects the demo uses (tables, conveyors: static boxes; open boxes: 5 geoms; items
// free), placed through their parent chain. A stand-in for the world builder, enough to run the demo script.
std::string scenario_body(const io::Scenario& sc, const io::ObjectSpec& o) {
  std::function<Iso3(const io::ObjectSpec&)> world_T = [&](const io::ObjectSpec& x) -> Iso3 {
    const Iso3 local = pose_from_xyz_rpy(x.pose.xyz, x.pose.rpy);
    for (const io::ObjectSpec& p : sc.objects)
      if (!x.parent.empty() && p.id == x.parent) return world_T(p) * local;
    return local;
  };
  const Iso3 T = world_T(o);
  const Vec3 c = T.translation();
  const Quat q(T.linear());
  char head[256];
  std::snprintf(head, sizeof head, "<body name=\"%s\" pos=\"%g %g %g\" quat=\"%g %g %g %g\">", o.id.c_str(), c.x(),
                c.y(), c.z(), q.w(), q.x(), q.y(), q.z());
  std::string b = head;
  char g[2048];
  const Vec3 h = 0.5 * o.size;
  if (!o.fixed) b += "<freejoint/>";
  if (o.kind == io::ObjectKind::kBox) {
    const double t = o.wall_thickness, m = o.mass / 5;
    std::snprintf(g, sizeof g,
                  "<geom type=\"box\" size=\"%g %g %g\" pos=\"0 0 %g\" mass=\"%g\" friction=\"%g 0.005 0.0001\"/>"
                  "<geom type=\"box\" size=\"%g %g %g\" pos=\"%g 0 0\" mass=\"%g\"/>"
                  "<geom type=\"box\" size=\"%g %g %g\" pos=\"%g 0 0\" mass=\"%g\"/>"
                  "<geom type=\"box\" size=\"%g %g %g\" pos=\"0 %g 0\" mass=\"%g\"/>"
                  "<geom type=\"box\" size=\"%g %g %g\" pos=\"0 %g 0\" mass=\"%g\"/>",
                  h.x(), h.y(), t / 2, -h.z() + t / 2, m, o.friction, t / 2, h.y(), h.z(), h.x() - t / 2, m, t / 2,
                  h.y(), h.z(), -h.x() + t / 2, m, h.x(), t / 2, h.z(), h.y() - t / 2, m, h.x(), t / 2, h.z(),
                  -h.y() + t / 2, m);
  } else if (o.kind == io::ObjectKind::kItem && o.shape == io::ItemShape::kCylinder) {
    std::snprintf(g, sizeof g, "<geom type=\"cylinder\" size=\"%g %g\" mass=\"%g\" friction=\"%g 0.005 0.0001\"/>",
                  o.radius, o.height / 2, o.mass, o.friction);
  } else {
    std::snprintf(g, sizeof g, "<geom type=\"box\" size=\"%g %g %g\" mass=\"%g\" friction=\"%g 0.005 0.0001\"/>", h.x(),
                  h.y(), h.z(), o.mass, o.friction);
  }
  return b + g + "</body>";
}

// The demo scenario's whole human script in a physical world (no robot): it completes, stays under 2 m/s,
// puts item4 into the box, takes it out onto the table near its target, pushes the box, and crosses the zone;
// no walk knocks the box (the script keeps the avatar off the table).
TEST(Human, DemoScenarioScriptRunsEndToEnd) {
  std::string dir = __FILE__;
  dir = dir.substr(0, dir.rfind('/'));
  auto loaded = io::load_scenario_file(dir + "/../../scenarios/demo.yaml");
  ASSERT_TRUE(loaded.ok()) << loaded.problems().front().to_string();
  const io::Scenario& sc = *loaded;
  ASSERT_TRUE(sc.human.has_value());
  std::vector<std::string> bodies;
  for (const io::ObjectSpec& o : sc.objects)
    if (o.kind != io::ObjectKind::kMarker) bodies.push_back(scenario_body(sc, o));
  World w = make_world(*sc.human, bodies);
  HumanBehaviour h = make_human(*sc.human, sc, w, sc.seed);
  const int item = mj_name2id(w.model(), mjOBJ_BODY, "item4");
  const int box = mj_name2id(w.model(), mjOBJ_BODY, "box");
  const Vec3 box0(w.data()->xpos[3 * box], w.data()->xpos[3 * box + 1], w.data()->xpos[3 * box + 2]);
  const double dt = w.model()->opt.timestep;
  Skeleton prev = h.skeleton();
  double worst = 0;
  bool first = true;
  double box_moved_at = -1;
  Vec3 box_settled = box0;
  Vec3 item_at_push(0, 0, -2), box_before_push(0, 0, -2), box_after_push(0, 0, -2), item_in_box(0, 0, -2);
  double push_start = -1;
  run(
      w, h, 60.0, true,
      [&](double t) {
        const Skeleton& s = h.skeleton();
        if (t < 0.5) box_settled = Vec3(w.data()->xpos[3 * box], w.data()->xpos[3 * box + 1], 0);  // settling
        if (t >= 0.5 && box_moved_at < 0 &&
            std::hypot(w.data()->xpos[3 * box] - box_settled.x(), w.data()->xpos[3 * box + 1] - box_settled.y()) >
                0.002) {
          box_moved_at = t;
          std::printf("box first moved at %.3f: %s, pelvis %.2f %.2f\n", t, std::string(h.state()).c_str(),
                      s[HumanJoint::kPelvis].x(), s[HumanJoint::kPelvis].y());
        }
        if (!first)
          for (HumanJoint j : {HumanJoint::kPelvis, HumanJoint::kHandL, HumanJoint::kHandR})
            worst = std::max(worst, (s[j] - prev[j]).norm() / dt);
        first = false;
        prev = s;
        const auto type = h.current_action_type();
        const Vec3 ipos(w.data()->xpos[3 * item], w.data()->xpos[3 * item + 1], w.data()->xpos[3 * item + 2]);
        const Vec3 bpos(w.data()->xpos[3 * box], w.data()->xpos[3 * box + 1], w.data()->xpos[3 * box + 2]);
        if (type == io::ActionType::kReach && item_in_box.z() < -1) item_in_box = ipos;
        if (type == io::ActionType::kPushBox) {
          if (push_start < 0) push_start = t;
          if (box_before_push.z() < -1) box_before_push = bpos;
          if (item_at_push.z() < -1 && t > h.action_start(h.current_action()) + 1.0) item_at_push = ipos;
          box_after_push = bpos;
        }
      },
      1.0);
  for (const HumanEvent& e : h.events()) std::printf("  %7.3f  %s\n", e.t, e.what.c_str());
  const Vec3 ip(w.data()->xpos[3 * item], w.data()->xpos[3 * item + 1], w.data()->xpos[3 * item + 2]);
  const Vec3 bp(w.data()->xpos[3 * box], w.data()->xpos[3 * box + 1], w.data()->xpos[3 * box + 2]);
  std::printf("peak speed %.3f m/s; item4 at %.3f %.3f %.3f; box moved %.4f %.4f\n", worst, ip.x(), ip.y(), ip.z(),
              bp.x() - box0.x(), bp.y() - box0.y());
  EXPECT_TRUE(h.finished());
  EXPECT_LE(worst, 2.0 + 1e-6);
  EXPECT_TRUE(has_event(h, "entered zone shared_workspace"));
  EXPECT_TRUE(has_event(h, "left zone shared_workspace"));
  EXPECT_TRUE(has_event(h, "picked item4"));
  EXPECT_TRUE(has_event(h, "released item4"));
  // pick_place left it inside the box (box centre 0.75, 0.2; inner half sizes 0.145 × 0.095), on its floor.
  EXPECT_LT(std::abs(item_in_box.x() - box0.x()), 0.145) << item_in_box.transpose();
  EXPECT_LT(std::abs(item_in_box.y() - box0.y()), 0.095) << item_in_box.transpose();
  EXPECT_LT(item_in_box.z(), 0.80);
  // remove_item put it back on the table top (0.75 m) near its target.
  EXPECT_LT((item_at_push.head<2>() - Vec2(0.5, 0.34)).norm(), 0.05) << item_at_push.transpose();
  EXPECT_NEAR(item_at_push.z(), 0.78, 0.01);
  // Walks are straight lines without obstacle avoidance; this script keeps the avatar off the table, so the box
  // first moves when it is pushed, and the push moves it about 5 cm along -y (away from the co-worker).
  // Hands going in and out of the box brush its walls (real contact: measured 3.8 cm of drift before the push,
  // which a box-filling cell must follow anyway, seed 000 §3.1); no walk knocks it over the table.
  EXPECT_LT((box_before_push - box_settled).head<2>().norm(), 0.06) << "the box was knocked before the push";
  const Vec3 pushed = box_after_push - box_before_push;
  std::printf("during push_box the box moved %.4f %.4f\n", pushed.x(), pushed.y());
  EXPECT_LT(pushed.y(), -0.025) << "pushed about 5 cm along -y";
  EXPECT_GT(pushed.y(), -0.075);
  EXPECT_LT(std::abs(pushed.x()), 0.02);
  // After the push the co-worker walks away without touching the box again.
  EXPECT_LT((bp - box_after_push).head<2>().norm(), 0.005);
  EXPECT_EQ(h.clamped_reaches(), 0);
}

}  // namespace
}  // namespace cellmate::sim

namespace cellmate::sim {
namespace {

// pick_place puts an item where asked on the table; hand_near holds the hand at the distance; insert_ball carries
// a ball like pick_place.
TEST(Human, PickPlaceHandNearInsertBall) {
  const Vec3 item0(0.6, -0.2, 0.78);
  const std::string ball =
      "<body name=\"ball\" pos=\"0.6 0.25 0.78\"><freejoint/><geom type=\"sphere\" size=\"0.03\" "
      "mass=\"0.05\"/></body>";
  std::vector<std::string> bodies = {table_body(Vec3(0.8, 0, 0.375), Vec3(0.3, 0.4, 0.375)),
                                     free_box_body("item1", item0, Vec3(0.02, 0.02, 0.03), 0.08, 0.8), ball};
  io::Scenario sc;
  sc.objects.push_back(object("item1", io::ObjectKind::kItem, item0, Vec3(0.04, 0.04, 0.06), 0.08, false));
  io::ObjectSpec b = object("ball", io::ObjectKind::kItem, Vec3(0.6, 0.25, 0.78), Vec3::Zero(), 0.05, false);
  b.radius = 0.03;
  sc.objects.push_back(b);
  io::HumanSpec spec = make_spec(Vec3(0.1, 0, 0), 0.0);
  auto pp = act(ActionType::kPickPlace);
  pp.object = "item1";
  pp.target = Vec3(0.75, 0.0, 0.79);  // 1 cm above the table: a gentle drop
  auto near = act(ActionType::kHandNear);
  near.object = "item1";
  near.distance = 0.15;
  near.duration_s = 1.0;
  near.hand = "left";
  auto ins = act(ActionType::kInsertBall);
  ins.object = "ball";
  ins.target = Vec3(0.9, 0.25, 0.8);
  spec.script = {pp, near, ins};
  World w = make_world(spec, bodies);
  HumanBehaviour h = make_human(spec, sc, w);
  const int ib = mj_name2id(w.model(), mjOBJ_BODY, "item1"), bb = mj_name2id(w.model(), mjOBJ_BODY, "ball");
  double near_min = 1e9, near_max = 0;
  run(
      w, h, 40.0, true,
      [&](double) {
        if (h.current_action() == 1 && h.state().find("holding") != std::string_view::npos) {
          const Vec3 ip(w.data()->xpos[3 * ib], w.data()->xpos[3 * ib + 1], w.data()->xpos[3 * ib + 2]);
          const double dist = (h.skeleton()[HumanJoint::kHandL] - ip).norm();
          near_min = std::min(near_min, dist);
          near_max = std::max(near_max, dist);
        }
      },
      1.0);
  ASSERT_TRUE(h.finished());
  const Vec3 ip(w.data()->xpos[3 * ib], w.data()->xpos[3 * ib + 1], w.data()->xpos[3 * ib + 2]);
  const Vec3 bp(w.data()->xpos[3 * bb], w.data()->xpos[3 * bb + 1], w.data()->xpos[3 * bb + 2]);
  std::printf("item1 placed at %.3f %.3f %.3f, ball at %.3f %.3f %.3f, hand_near %.4f..%.4f m\n", ip.x(), ip.y(),
              ip.z(), bp.x(), bp.y(), bp.z(), near_min, near_max);
  EXPECT_LT((ip.head<2>() - pp.target->head<2>()).norm(), 0.03);
  EXPECT_NEAR(ip.z(), 0.78, 0.01) << "standing on the table";
  EXPECT_NEAR(near_min, 0.15, 0.005);
  EXPECT_NEAR(near_max, 0.15, 0.005);
  EXPECT_TRUE(has_event(h, "picked ball"));
  EXPECT_TRUE(has_event(h, "released ball"));
  EXPECT_LT((bp.head<2>() - ins.target->head<2>()).norm(), 0.1) << "ball released over its target (it may roll)";
}

}  // namespace
}  // namespace cellmate::sim

namespace cellmate::sim {
namespace {

// pick_place relative_to an object: the target is in that object's pose when the item is carried there, not in
// the scenario's (a box the robot or the co-worker moved). The frame object here stands 12 cm from where the
// scenario puts it and is turned by 90°; the item must land at frame * target.
TEST(Human, PickPlaceRelativeToAMovedObject) {
  const Vec3 item0(0.6, -0.2, 0.78);
  const Vec3 plate_now(0.80, 0.12, 0.76);  // the scenario says (0.8, 0.0, 0.76), unturned
  char plate[256];
  std::snprintf(plate, sizeof plate,
                "<body name=\"plate\" pos=\"%g %g %g\" euler=\"0 0 90\"><geom type=\"box\" size=\"0.1 0.1 0.01\"/>"
                "</body>",
                plate_now.x(), plate_now.y(), plate_now.z());
  std::vector<std::string> bodies = {table_body(Vec3(0.8, 0, 0.375), Vec3(0.3, 0.4, 0.375)),
                                     free_box_body("item1", item0, Vec3(0.02, 0.02, 0.03), 0.08, 0.8), plate};
  io::Scenario sc;
  sc.objects.push_back(object("item1", io::ObjectKind::kItem, item0, Vec3(0.04, 0.04, 0.06), 0.08, false));
  sc.objects.push_back(object("plate", io::ObjectKind::kTable, Vec3(0.8, 0.0, 0.76), Vec3(0.2, 0.2, 0.02), 1.0, true));
  io::HumanSpec spec = make_spec(Vec3(0.1, 0, 0), 0.0);
  auto pp = act(ActionType::kPickPlace);
  pp.object = "item1";
  pp.target = Vec3(0.06, 0.0, 0.05);  // plate frame: 6 cm along its x, which the 90° turn points along world +y
  pp.relative_to = "plate";
  spec.script = {pp};
  World w = make_world(spec, bodies);
  HumanBehaviour h = make_human(spec, sc, w);
  const int ib = mj_name2id(w.model(), mjOBJ_BODY, "item1");
  run(w, h, 30.0, true, nullptr, 1.0);
  ASSERT_TRUE(h.finished());
  const Vec3 ip(w.data()->xpos[3 * ib], w.data()->xpos[3 * ib + 1], w.data()->xpos[3 * ib + 2]);
  const Vec2 expected(plate_now.x(), plate_now.y() + 0.06);
  std::printf("item1 at %.3f %.3f %.3f, expected %.3f %.3f\n", ip.x(), ip.y(), ip.z(), expected.x(), expected.y());
  // The same 3 cm as a world-frame pick_place (PickPlaceHandNearInsertBall); the two wrong readings of the target
  // (the scenario's pose of the plate, or the moved plate unturned) are 6 cm and more away.
  EXPECT_LT((ip.head<2>() - expected).norm(), 0.03) << ip.transpose();
  EXPECT_GT((ip.head<2>() - Vec2(0.86, 0.0)).norm(), 0.05);
  EXPECT_GT((ip.head<2>() - Vec2(0.86, 0.12)).norm(), 0.05);
  EXPECT_NEAR(ip.z(), 0.80, 0.015) << "on the plate (top 0.77) with its 3 cm half height";
}

// Random scripts of walks, reaches (some out of reach) and stands for random avatars: always finite, always
// finished, never over 2 m/s at the pelvis or either hand (checked with 300 scripts once; 24 kept for speed, 6 under
// the sanitizers).
TEST(Human, RandomScriptsKeepTheSpeedCap) {
  Rng rng(2024);
  io::Scenario sc;
  double worst_all = 0;
#if defined(__SANITIZE_ADDRESS__)
  const int trials = 6;  // sanitizers: 24 took 15.0 s (1.2 s in Release, which runs all 24)
#else
  const int trials = 24;
#endif
  for (int trial = 0; trial < trials; ++trial) {
    io::HumanSpec spec = make_spec(Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), 0), rng.uniform(-kPi, kPi));
    spec.avatar.height = rng.uniform(1.5, 1.95);
    spec.avatar.shoulder_width = rng.uniform(0.21, 0.26) * spec.avatar.height;
    spec.avatar.arm_length = rng.uniform(0.37, 0.42) * spec.avatar.height;
    for (int k = 0; k < 6; ++k) {
      const int kind = static_cast<int>(rng.uniform_int(0, 2));
      io::HumanAction a = act(kind == 0 ? ActionType::kWalkTo : kind == 1 ? ActionType::kReach : ActionType::kStand);
      a.speed = rng.uniform(0.3, 2.0);
      a.duration_s = kind == 2 ? rng.uniform(0, 0.5) : (rng.uniform() < 0.5 ? 0.0 : rng.uniform(0.1, 2.0));
      a.hand = rng.uniform() < 0.5 ? "left" : "right";
      if (kind == 0) a.target = Vec3(rng.uniform(-3, 3), rng.uniform(-3, 3), 0);
      if (kind == 1) a.target = Vec3(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0.0, 2.6));
      spec.script.push_back(a);
    }
    World w = make_world(spec);
    HumanBehaviour h = make_human(spec, sc, w, static_cast<std::uint64_t>(trial));
    const double dt = w.model()->opt.timestep;
    Skeleton prev = h.skeleton();
    double worst = 0;
    int shown = 0;
    bool finite = true;
    run(w, h, 120.0, false, [&](double t) {
      const Skeleton& s = h.skeleton();
      for (HumanJoint j : {HumanJoint::kPelvis, HumanJoint::kHandL, HumanJoint::kHandR}) {
        const double v = (s[j] - prev[j]).norm() / dt;
        if (v > 2.0 + 1e-6 && ++shown < 12)
          std::printf("trial %d t %.3f %s %.3f m/s in '%s'\n", trial, t, to_string(j), v,
                      std::string(h.state()).c_str());
        worst = std::max(worst, v);
      }
      for (const Vec3& p : s.p) finite = finite && p.allFinite();
      prev = s;
    });
    EXPECT_TRUE(h.finished()) << "trial " << trial;
    EXPECT_TRUE(finite) << "trial " << trial;
    EXPECT_LE(worst, 2.0 + 1e-6) << "trial " << trial;
    worst_all = std::max(worst_all, worst);
  }
  std::printf("worst speed over random scripts %.4f m/s\n", worst_all);
}

}  // namespace
}  // namespace cellmate::sim

// ---------------------------------------------------------------------------------------------------------------
// wait_clear: the co-worker waits (arms stowed) until the robots keep `distance` from a region.

namespace cellmate::sim {
namespace {

// The region's distance against brute force: the segment sampled finely, each sample's distance to the box by
// clamping in the box frame (exact for a point). Random boxes (rotated), segments and radii.
TEST(HumanWaitClear, CapsuleToBoxDistanceMatchesBruteForce) {
  Rng rng(11);
  for (int n = 0; n < 500; ++n) {
    WatchRegion w;
    w.center = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    w.R = Eigen::AngleAxisd(rng.uniform(-kPi, kPi), Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), 1).normalized())
              .toRotationMatrix();
    w.half = n % 10 == 0 ? Vec3::Zero() : Vec3(rng.uniform(0, 0.3), rng.uniform(0, 0.3), rng.uniform(0, 0.3));
    const Vec3 a(rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5));
    const Vec3 b = a + Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const double r = rng.uniform(0, 0.1);
    double brute = 1e9;
    constexpr int kSamples = 20000;
    for (int i = 0; i <= kSamples; ++i) {
      const Vec3 p = w.R.transpose() * (a + (b - a) * (double(i) / kSamples) - w.center);
      brute = std::min(brute, (p - p.cwiseMax(-w.half).cwiseMin(w.half)).norm());
    }
    const double d = w.capsule_distance(a, b, r);
    // Sampling overestimates by at most half a sample spacing (|b − a| ≤ √3 m over 20000 samples).
    EXPECT_LE(d, brute - r + 1e-12) << n;
    EXPECT_GE(d, brute - r - 0.5 * std::sqrt(3.0) / kSamples) << n;
  }
  // Closed-form cases: a vertical segment over the box's top face; a segment through the box.
  WatchRegion w;
  w.center = Vec3(1, 2, 0.5);
  w.half = Vec3(0.2, 0.1, 0.05);
  EXPECT_NEAR(w.capsule_distance(Vec3(1.1, 2, 0.8), Vec3(1.1, 2, 1.5), 0.05), 0.8 - 0.55 - 0.05, 1e-12);
  EXPECT_NEAR(w.capsule_distance(Vec3(0, 2, 0.5), Vec3(2, 2, 0.5), 0.04), -0.04, 1e-12);
}

// A stand-in robot: one capsule that sits over the region, and is moved 2 m away in the intervals `away`.
struct ScriptedRobot final : RobotClearance {
  const double* now = nullptr;
  Vec3 at = Vec3::Zero();
  std::vector<std::pair<double, double>> away;
  mutable int queries = 0;
  double robot_distance(const WatchRegion& region) const noexcept override {
    ++queries;
    Vec3 c = at;
    for (const auto& [t0, t1] : away)
      if (*now >= t0 && *now < t1) c += Vec3(0, -2.0, 0);
    return region.capsule_distance(c, c + Vec3(0, 0, 0.3), 0.05);
  }
};

// The wait ends 0.5 s (kWaitClearSettle_s) after the robot has left for good — not during a 0.3 s absence —
// the co-worker stands still with the hands at the sides meanwhile, and the next action follows.
TEST(HumanWaitClear, EndsWhenTheRobotHasLeft) {
  TableScene scene;
  io::HumanSpec spec = make_spec(Vec3(0.2, 0, 0), 0.0);
  auto w = act(ActionType::kWaitClear);
  w.object = "box";
  w.distance = 0.25;
  w.timeout_s = 20.0;
  auto push = act(ActionType::kPushBox);
  push.object = "box";
  push.displacement = Vec3(0.05, 0, 0);
  push.duration_s = 1.0;
  spec.script = {w, push};
  World world = make_world(spec, scene.bodies);
  HumanBehaviour h = make_human(spec, scene.sc, world);
  double now = 0;
  ScriptedRobot robot;
  robot.now = &now;
  robot.at = Vec3(0.8, 0, 1.0);  // 10 cm above the box's top (z 0.95)
  robot.away = {{1.0, 1.3}, {3.0, 1e9}};
  h.set_robot_clearance(&robot);
  const int box = mj_name2id(world.model(), mjOBJ_BODY, "box");
  const Vec3 box0(world.data()->xpos[3 * box], world.data()->xpos[3 * box + 1], world.data()->xpos[3 * box + 2]);
  double min_hand_to_box = 1e9, max_pelvis_move = 0;
  const Vec3 pelvis0 = h.skeleton()[HumanJoint::kPelvis];
  run(world, h, 30.0, true, [&](double t) {
    now = t;
    if (h.current_action() == 0) {
      for (HumanJoint j : {HumanJoint::kHandL, HumanJoint::kHandR})
        min_hand_to_box = std::min(min_hand_to_box, (h.skeleton()[j] - box0).norm());
      max_pelvis_move = std::max(max_pelvis_move, (h.skeleton()[HumanJoint::kPelvis] - pelvis0).norm());
    }
  });
  ASSERT_TRUE(h.finished());
  // Robot distance 2 m away from t = 3 s; clear for 0.5 s, checked each 1 ms update.
  EXPECT_NEAR(h.action_end(0), 3.5, 1.5e-3) << "not at the 0.3 s absence (1.0–1.3 s), and not at the timeout";
  EXPECT_EQ(h.wait_timeouts(), 0);
  EXPECT_TRUE(std::isnan(h.wait_distance()));
  EXPECT_GT(robot.queries, 3000);
  bool clear_event = false;
  for (const HumanEvent& e : h.events()) clear_event = clear_event || e.what.rfind("robot clear after", 0) == 0;
  EXPECT_TRUE(clear_event);
  EXPECT_GT(min_hand_to_box, 0.4) << "hands stay at the sides while waiting";
  EXPECT_LT(max_pelvis_move, 1e-9) << "standing still";
  EXPECT_GE(h.action_start(1), h.action_end(0));
  const Vec3 moved =
      Vec3(world.data()->xpos[3 * box], world.data()->xpos[3 * box + 1], world.data()->xpos[3 * box + 2]) - box0;
  EXPECT_GT(moved.x(), 0.025) << "the push after the wait happened";
}

// A robot that never leaves: the wait ends at its timeout with the event, and the script goes on. A target
// point instead of an object; no clearance query at all: nothing in the way, the wait is just the settle time.
TEST(HumanWaitClear, TimesOutWhenTheRobotStays) {
  io::HumanSpec spec = make_spec(Vec3::Zero(), 0.0);
  auto w = act(ActionType::kWaitClear);
  w.target = Vec3(0.6, 0, 1.0);
  w.distance = 0.2;
  w.timeout_s = 4.0;
  auto st = act(ActionType::kStand);
  st.duration_s = 1.0;
  spec.script = {w, st};
  {
    World world = make_world(spec);
    io::Scenario sc;
    HumanBehaviour h = make_human(spec, sc, world);
    double now = 0;
    ScriptedRobot robot;
    robot.now = &now;
    robot.at = Vec3(0.7, 0, 0.9);  // 0.1 − 0.05 m from the point
    h.set_robot_clearance(&robot);
    double seen = kPi;
    ASSERT_TRUE(h.update(0.0, world.model(), world.data()));
    const struct mallinfo2 before = mallinfo2();  // the wait's polling and its events allocate nothing
    for (int i = 1; i <= 20000 && !h.finished(); ++i) {
      now = i * 1e-3;
      h.update(now, world.model(), world.data());
      if (h.current_action() == 0 && !std::isnan(h.wait_distance())) seen = h.wait_distance();
    }
    const struct mallinfo2 after = mallinfo2();
    EXPECT_EQ(before.uordblks, after.uordblks) << "bytes in use changed during update()";
    ASSERT_TRUE(h.finished());
    EXPECT_NEAR(seen, 0.1 - 0.05, 1e-9);
    EXPECT_NEAR(h.action_end(0) - h.action_start(0), 4.0, 1e-9) << "arms already stowed: the wait is the timeout";
    EXPECT_EQ(h.wait_timeouts(), 1);
    bool timed_out = false;
    for (const HumanEvent& e : h.events()) timed_out = timed_out || e.what.rfind("wait_clear timed out", 0) == 0;
    EXPECT_TRUE(timed_out);
    EXPECT_NEAR(h.action_end(1) - h.action_start(1), 1.0, 1e-9) << "the script went on";
  }
  {
    World world = make_world(spec);
    io::Scenario sc;
    HumanBehaviour h = make_human(spec, sc, world);
    run(world, h, 20.0, false);
    ASSERT_TRUE(h.finished());
    EXPECT_NEAR(h.action_end(0) - h.action_start(0), kWaitClearSettle_s, 1.5e-3);
    EXPECT_EQ(h.wait_timeouts(), 0);
  }
}

TEST(HumanWaitClear, BadInputIsReported) {
  io::Scenario sc;
  sc.objects.push_back(object("box", io::ObjectKind::kBox, Vec3(0.8, 0, 0.85), Vec3(0.2, 0.2, 0.2), 0.4, false));
  auto try_create = [&](const io::HumanAction& a) {
    io::HumanSpec spec = make_spec();
    spec.script = {a};
    return HumanBehaviour::create(spec, sc, 1);
  };
  auto w = act(ActionType::kWaitClear);
  w.timeout_s = 5;
  EXPECT_FALSE(try_create(w).ok()) << "neither object nor target";
  w.object = "box";
  w.target = Vec3(0, 0, 1);
  EXPECT_FALSE(try_create(w).ok()) << "both";
  w.target.reset();
  EXPECT_TRUE(try_create(w).ok());
  w.object = "crate";
  EXPECT_FALSE(try_create(w).ok()) << "unknown object";
  w.object = "box";
  w.distance = -0.1;
  EXPECT_FALSE(try_create(w).ok()) << "negative distance";
  w.distance = 0.2;
  w.timeout_s = 0;
  EXPECT_FALSE(try_create(w).ok()) << "no timeout";
}

// Through the Simulation: the co-worker sees the real robot's geometry. A Panda holding its pose; a point at its
// shoulder is never clear (the wait times out), a point 2 m away is clear after the settle time. The
// simulation's distance agrees with the capsule geoms' exact distance and is bounded below by bounding spheres.
TEST(HumanWaitClear, SimulationProvidesTheRobotGeometry) {
  const std::string text =
      "name: t\ncell: demo\nduration: 6\nseed: 1\n"
      "robots:\n"
      "  - {id: arm, model: panda, base: {xyz: [0, 0, 0]}, initial_q: [0, -0.785, 0, -2.356, 0, 1.571, 0.785],"
      " gripper: true}\n"
      "human:\n"
      "  start: {xyz: [1.5, 0, 0], rpy: [0, 0, 3.14159265]}\n"
      "  script:\n"
      "    - {action: wait_clear, target: [0, 0, 0.333], distance: 0.05, timeout: 2}\n"
      "    - {action: wait_clear, target: [0, 2.5, 1.0], distance: 0.25, timeout: 2}\n";
  const io::ScenarioResult s = io::load_scenario_string(text, "t.yaml");
  ASSERT_TRUE(s.ok()) << s.problems().front().to_string();
  auto made = Simulation::create(*s);
  ASSERT_TRUE(made.ok()) << made.error().message;
  Simulation& sim = **made;
  sim.attach(nullptr);
  while (sim.step()) {
  }
  HumanBehaviour* h = sim.human();
  ASSERT_NE(h, nullptr);
  ASSERT_TRUE(h->finished());
  EXPECT_EQ(h->wait_timeouts(), 1);
  EXPECT_NEAR(h->action_end(0) - h->action_start(0), 2.0, 1e-9);
  EXPECT_NEAR(h->action_end(1) - h->action_start(1), kWaitClearSettle_s, 1.5e-3);

  const mjModel* m = sim.world().world().model();
  const mjData* d = sim.world().world().data();
  for (const Vec3& p : {Vec3(0, 0, 0.333), Vec3(0.3, 0, 0.6), Vec3(0, 2.5, 1.0), Vec3(0.5, 0.5, 0.2)}) {
    WatchRegion point;
    point.center = p;
    const double dist = sim.robot_distance(point);
    double capsules = 1e9, spheres = 1e9;
    const std::vector<int>& links = sim.world().robots()[0].binding.body_id;
    for (int g = 0; g < m->ngeom; ++g) {
      bool robot = false;  // the geom's body is a link or below one (gripper)
      for (int b = m->geom_bodyid[g]; b > 0 && !robot; b = m->body_parentid[b])
        robot = std::find(links.begin(), links.end(), b) != links.end();
      if (!robot) continue;
      const Vec3 c(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1], d->geom_xpos[3 * g + 2]);
      spheres = std::min(spheres, (p - c).norm() - m->geom_rbound[g]);
      if (m->geom_type[g] == mjGEOM_CAPSULE) {
        const Vec3 z(d->geom_xmat[9 * g + 2], d->geom_xmat[9 * g + 5], d->geom_xmat[9 * g + 8]);
        const double hl = m->geom_size[3 * g + 1];
        capsules = std::min(capsules, segment_distance(p, p, c - hl * z, c + hl * z).distance - m->geom_size[3 * g]);
      }
    }
    std::printf("robot distance to (%.2f %.2f %.2f): %.4f m (capsules %.4f, bounding spheres %.4f)\n", p.x(), p.y(),
                p.z(), dist, capsules, spheres);
    EXPECT_LE(dist, capsules + 1e-9);
    EXPECT_GE(dist, spheres - 1e-9);
  }
}

}  // namespace
}  // namespace cellmate::sim
