// The randomized co-worker (human.randomize): draws within the stated ranges, the same for the same seed, different
// for another, none when off, independent of the sensors; pick_place into a free spot of a box (the lattice rule of
// FreeSpot in cellmate/sim/human.hpp), and no place when the box is full; the ground-truth "neighbours pushed"
// metric (NeighbourPushMonitor in cellmate/sim/item_accounting.hpp).
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cellmate/sim/cell_world.hpp"
#include "cellmate/sim/human.hpp"
#include "cellmate/sim/item_accounting.hpp"
#include "cellmate/sim/simulation.hpp"

namespace cellmate::sim {
namespace {

using io::ActionType;
constexpr double kPi = 3.14159265358979323846;

io::ObjectSpec obj(const std::string& id, io::ObjectKind kind, const Vec3& xyz, const std::string& parent = "") {
  io::ObjectSpec o;
  o.id = id;
  o.kind = kind;
  o.pose.xyz = xyz;
  o.parent = parent;
  o.fixed = !(kind == io::ObjectKind::kBox || kind == io::ObjectKind::kItem);
  return o;
}
io::ObjectSpec shell(const std::string& id, const Vec3& xyz, const std::string& parent) {
  io::ObjectSpec o = obj(id, io::ObjectKind::kItem, xyz, parent);
  o.shape = io::ItemShape::kCylinder;
  o.radius = 0.03;
  o.height = 0.05;
  o.mass = 0.15;
  o.friction = 0.6;
  return o;
}

// box_filling's bench and box (inner 0.25 × 0.19 m: a 4 × 3 lattice of 6 cm places, x ∈ {±0.03, ±0.09}, y ∈ {0,
// ±0.06} in the box frame), `in_box` shells on lattice places and one spare on the bench at the co-worker's edge.
io::Scenario bench_scene(const std::vector<Vec2>& in_box) {
  io::Scenario sc;
  sc.name = "coworker";
  sc.duration_s = 30;
  io::ObjectSpec bench = obj("bench", io::ObjectKind::kTable, Vec3(0.5, 0.0, 0.375));
  bench.size = Vec3(0.8, 0.7, 0.75);
  io::ObjectSpec box = obj("box", io::ObjectKind::kBox, Vec3(0.0, 0.0, 0.415), "bench");
  box.size = Vec3(0.26, 0.20, 0.08);
  box.mass = 2.0;
  box.friction = 0.8;
  sc.objects = {bench, box};
  for (std::size_t k = 0; k < in_box.size(); ++k)
    sc.objects.push_back(
        shell(std::string("s").append(std::to_string(k)), Vec3(in_box[k].x(), in_box[k].y(), -0.0095), "box"));
  sc.objects.push_back(shell("spare", Vec3(0.0, 0.25, 0.40), "bench"));
  return sc;
}

io::HumanSpec worker() {
  io::HumanSpec h;
  h.id = "worker";
  h.start.xyz = Vec3(0.5, 0.75, 0.0);
  h.start.rpy = Vec3(0, 0, -kPi / 2);
  return h;
}

io::HumanAction pick_free(const std::string& item, const Vec3& preferred) {
  io::HumanAction a;
  a.type = ActionType::kPickPlace;
  a.object = item;
  a.target = preferred;
  a.relative_to = "box";
  a.place = io::PlaceMode::kFreeSpot;
  a.duration_s = 2.5;
  return a;
}

// A script touching every randomized quantity, over a scenario with four spares and a box.
struct Script {
  io::Scenario sc = bench_scene({});
  io::HumanSpec spec = worker();
  Script() {
    for (int k = 1; k <= 3; ++k)
      sc.objects.push_back(shell(std::string("spare").append(std::to_string(k)), Vec3(0.1 * k, 0.25, 0.40), "bench"));
    io::HumanAction walk;
    walk.type = ActionType::kWalkTo;
    walk.start_s = 10.0;
    walk.duration_s = 2.0;
    walk.target = Vec3(0.5, 0.7, 0);
    spec.script.push_back(walk);
    for (const char* id : {"spare", "spare1", "spare2", "spare3"}) {
      io::HumanAction p = pick_free(id, Vec3(0.09, 0.06, 0.03));
      p.place = io::PlaceMode::kTarget;
      spec.script.push_back(p);
    }
    io::HumanAction push;
    push.type = ActionType::kPushBox;
    push.object = "box";
    push.start_s = 40.0;
    push.displacement = Vec3(0, -0.04, 0);
    push.duration_s = 1.5;
    io::HumanAction turn;
    turn.type = ActionType::kRotateBox;
    turn.object = "box";
    turn.angle = 0.3;
    turn.duration_s = 2.0;
    spec.script.push_back(push);
    spec.script.push_back(turn);
  }
};

TEST(CoworkerRandom, DrawsStayInTheirRangesRepeatPerSeedAndStopWhenOff) {
  Script s;
  const io::CoworkerRandomization cr = s.spec.randomize;  // the defaults: on
  ASSERT_TRUE(cr.enabled);
  std::set<std::string> orders;
  std::vector<double> walk_starts;
  int skipped = 0, picks = 0;
  for (std::uint64_t seed = 1; seed <= 60; ++seed) {
    auto h = HumanBehaviour::create(s.spec, s.sc, seed);
    ASSERT_TRUE(h.ok()) << h.error().message;
    const auto& tl = h->timeline();
    EXPECT_GE(tl[0].start_s, 10.0 - cr.at_jitter_s);
    EXPECT_LE(tl[0].start_s, 10.0 + cr.at_jitter_s);
    EXPECT_GE(tl[0].duration_s, 2.0 * (1 - cr.duration_jitter));
    EXPECT_LE(tl[0].duration_s, 2.0 * (1 + cr.duration_jitter));
    walk_starts.push_back(tl[0].start_s);
    std::string order;
    std::set<std::string_view> dealt;
    for (int i = 1; i <= 4; ++i) {
      const TimelineEntry& e = tl[std::size_t(i)];
      EXPECT_LE((e.target->head<2>() - Vec2(0.09, 0.06)).cwiseAbs().maxCoeff(), cr.place_jitter_m + 1e-12);
      EXPECT_EQ(e.target->z(), 0.03);
      dealt.insert(h->action_object(i));
      order += std::string(h->action_object(i)) + " ";
      skipped += e.skipped, ++picks;
    }
    EXPECT_EQ(dealt.size(), 4u) << "a permutation of the script's items: " << order;
    orders.insert(order);
    const TimelineEntry& push = tl[5];
    EXPECT_GE(push.start_s, 37.0);
    EXPECT_LE(push.start_s, 43.0);
    EXPECT_NEAR(push.displacement.x(), 0.0, 1e-15);
    EXPECT_GE(-push.displacement.y(), 0.04 * (1 - cr.push_jitter) - 1e-12);
    EXPECT_LE(-push.displacement.y(), 0.04 * (1 + cr.push_jitter) + 1e-12);
    EXPECT_GE(tl[6].angle, 0.3 * (1 - cr.rotate_jitter) - 1e-12);
    EXPECT_LE(tl[6].angle, 0.3 * (1 + cr.rotate_jitter) + 1e-12);
  }
  std::sort(walk_starts.begin(), walk_starts.end());
  EXPECT_GT(walk_starts.back() - walk_starts.front(), 4.0) << "the start spreads over most of ±3 s";
  EXPECT_GT(orders.size(), 10u) << "different seeds deal the items differently";
  // 240 draws at p = 0.1: 24 expected; [8, 45] is beyond 3.5 standard deviations.
  std::printf("skipped %d of %d pick_place, %zu item orders over 60 seeds\n", skipped, picks, orders.size());
  EXPECT_GE(skipped, 8);
  EXPECT_LE(skipped, 45);

  // The same seed: the same timeline and deal; another seed: a different one.
  auto a = HumanBehaviour::create(s.spec, s.sc, 42), b = HumanBehaviour::create(s.spec, s.sc, 42),
       c = HumanBehaviour::create(s.spec, s.sc, 43);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  bool differs = false;
  for (std::size_t i = 0; i < a->timeline().size(); ++i) {
    const TimelineEntry &x = a->timeline()[i], &y = b->timeline()[i], &z = c->timeline()[i];
    EXPECT_EQ(x.start_s, y.start_s);
    EXPECT_EQ(x.duration_s, y.duration_s);
    EXPECT_EQ(x.skipped, y.skipped);
    EXPECT_EQ(x.place_u, y.place_u);
    EXPECT_EQ(x.displacement, y.displacement);
    EXPECT_EQ(a->action_object(int(i)), b->action_object(int(i)));
    differs = differs || x.start_s != z.start_s || x.duration_s != z.duration_s;
  }
  EXPECT_TRUE(differs);

  // Off: the script as written, whatever the seed.
  s.spec.randomize.enabled = false;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    auto h = HumanBehaviour::create(s.spec, s.sc, seed);
    ASSERT_TRUE(h.ok());
    const auto& tl = h->timeline();
    EXPECT_EQ(tl[0].start_s, 10.0);
    EXPECT_EQ(tl[0].duration_s, 2.0);
    for (int i = 1; i <= 4; ++i) {
      EXPECT_FALSE(tl[std::size_t(i)].skipped);
      EXPECT_EQ(*tl[std::size_t(i)].target, Vec3(0.09, 0.06, 0.03));
      EXPECT_EQ(h->action_object(i), s.spec.script[std::size_t(i)].object);
    }
    EXPECT_EQ(tl[5].start_s, 40.0);
    EXPECT_EQ(tl[5].displacement, Vec3(0, -0.04, 0));
    EXPECT_EQ(tl[6].angle, 0.3);
  }
}

// The co-worker's draws come from their own stream of the seed: cameras with noise (more draws from the sensors'
// streams) leave the co-worker's timeline as it was.
TEST(CoworkerRandom, SensorNoiseDoesNotChangeTheCoworkersDraws) {
  Script s;
  s.sc.human = s.spec;
  auto timeline = [](const io::Scenario& sc) {
    auto sim = Simulation::create(sc);
    EXPECT_TRUE(sim.ok()) << (sim.ok() ? "" : sim.error().message);
    std::vector<std::pair<double, std::string>> out;
    const HumanBehaviour* h = (*sim)->human();
    for (std::size_t i = 0; i < h->timeline().size(); ++i)
      out.emplace_back(h->timeline()[i].start_s + h->timeline()[i].duration_s + h->timeline()[i].place_u,
                       std::string(h->action_object(int(i))));
    return out;
  };
  const auto quiet = timeline(s.sc);
  io::SensorSpec cam;
  cam.id = "grey";
  cam.kind = io::SensorKind::kIntensityCamera;
  cam.rate_Hz = 30;
  cam.pose.xyz = Vec3(0.5, 0, 2.0);
  cam.pose.rpy = Vec3(kPi, 0, 0);
  cam.camera.width = 16, cam.camera.height = 12, cam.camera.fx = cam.camera.fy = 12, cam.camera.cx = 8,
  cam.camera.cy = 6;
  cam.noise.type = io::NoiseType::kGaussian;
  cam.noise.stddev = 2.0;
  s.sc.sensors = {cam, cam};
  s.sc.sensors[1].id = "grey2";
  EXPECT_EQ(timeline(s.sc), quiet);
}

// A scene built as Simulation builds it (cell MJCF + the avatar), stepped with the co-worker.
struct Cell {
  io::Scenario sc;
  io::HumanSpec spec;
  std::unique_ptr<CellWorld> world;
  std::unique_ptr<HumanBehaviour> human;
  Cell(io::Scenario scenario, io::HumanSpec hs, std::uint64_t seed = 1) : sc(std::move(scenario)), spec(std::move(hs)) {
    CellMjcfExtras extras;
    extras.bodies.push_back(human_mjcf(spec));
    auto w = CellWorld::build(sc, extras);
    EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message);
    world = std::make_unique<CellWorld>(std::move(*w));
    auto h = HumanBehaviour::create(spec, sc, seed);
    EXPECT_TRUE(h.ok()) << (h.ok() ? "" : h.error().message);
    human = std::make_unique<HumanBehaviour>(std::move(*h));
    const Status st = human->bind(world->world().model());
    EXPECT_TRUE(st.ok()) << (st.ok() ? "" : st.error().message);
  }
  void run(double t_max) {
    const double dt = world->world().model()->opt.timestep;
    for (int i = 0; i * dt <= t_max; ++i) {
      human->update(i * dt, world->world().model(), world->world().data());
      world->step();
      if (human->finished() && i * dt > 1.0 && !human->carrying()) break;
    }
    for (int i = 0; i < 1000; ++i) world->step();  // let it settle
  }
  Vec3 in_box(const std::string& id) const {
    return world->object_pose("box")->inverse() * world->object_pose(id)->translation();
  }
  bool has_event(const std::string& what) const {
    for (const HumanEvent& e : human->events())
      if (e.what == what) return true;
    return false;
  }
  void print_events() const {
    for (const HumanEvent& e : human->events()) std::printf("  %6.2f %s\n", e.t, e.what.c_str());
  }
};

TEST(CoworkerRandom, FreeSpotIsTheNearestFreeLatticePlace) {
  io::HumanSpec spec = worker();
  spec.place_slide = false;  // the lattice choice and the jitter alone (the slide: the next test)
  spec.script = {pick_free("spare", Vec3(0.085, 0.065, 0.03))};
  Cell cell(bench_scene({{0.09, 0.06}, {0.03, 0.06}}), spec);
  const HumanBehaviour& h = *cell.human;
  const int box = h.object_index("box"), spare = h.object_index("spare");
  ASSERT_GE(box, 0);
  ASSERT_GE(spare, 0);
  const mjData* d = cell.world->world().data();
  // (0.09, 0.06) and (0.03, 0.06) are taken: the nearest free place to (0.085, 0.065) is (0.09, 0), the next
  // (0.03, 0); with two choices, u < 0.5 takes the first, u ≥ 0.5 the second.
  FreeSpot fs = h.free_spot(box, spare, Vec2(0.085, 0.065), 0.2, Vec2::Zero(), d);
  ASSERT_TRUE(fs.found);
  EXPECT_EQ(fs.total, 12);
  EXPECT_EQ(fs.free, 10);
  EXPECT_EQ(fs.ix, 3);
  EXPECT_EQ(fs.iy, 1);
  EXPECT_NEAR(fs.local.x(), 0.09, 1e-9);
  EXPECT_NEAR(fs.local.y(), -0.002, 1e-9) << "2 mm off the touching neighbour at (0.09, 0.06)";
  fs = h.free_spot(box, spare, Vec2(0.085, 0.065), 0.7, Vec2::Zero(), d);
  EXPECT_EQ(fs.ix, 2);
  EXPECT_EQ(fs.iy, 1);
  // A jitter towards the taken place above is pushed back to keep 2 mm from it; towards the wall, clamped.
  fs = h.free_spot(box, spare, Vec2(0.085, 0.065), 0.2, Vec2(0.0, 0.01), d);
  EXPECT_NEAR(fs.local.y(), -0.002, 2e-4) << fs.local.transpose();
  fs = h.free_spot(box, spare, Vec2(0.085, 0.065), 0.2, Vec2(0.01, -0.01), d);
  EXPECT_NEAR(fs.local.x(), 0.093, 1e-9) << "wall: inner half 0.125 − r − 2 mm";
  EXPECT_NEAR(fs.local.y(), -0.01, 1e-9);
}

// place_slide: put down at the jittered point, then slid to contact along ±x or ±y (the nearest), then along the other
// axis; 2 mm short of what it meets (seed 000 §2).
TEST(CoworkerRandom, FreeSpotSlidesTheItemToContact) {
  io::HumanSpec spec = worker();
  spec.script = {pick_free("spare", Vec3(-0.09, -0.06, 0.03))};
  {
    Cell cell(bench_scene({}), spec);  // empty box: the corner place, jittered 5 mm inwards, slides into the corner
    const HumanBehaviour& h = *cell.human;
    const FreeSpot fs = h.free_spot(h.object_index("box"), h.object_index("spare"), Vec2(-0.09, -0.06), 0.2,
                                    Vec2(0.005, 0.005), cell.world->world().data());
    ASSERT_TRUE(fs.found);
    EXPECT_NEAR(fs.local.x(), -0.093, 1e-9) << "inner half 0.125 − r − 2 mm";
    EXPECT_NEAR(fs.local.y(), -0.063, 1e-9) << "inner half 0.095 − r − 2 mm";
  }
  const std::vector<Vec2> items{{0.09, 0.06}, {0.03, 0.06}, {-0.03, -0.06}};
  Cell cell(bench_scene(items), spec);
  const HumanBehaviour& h = *cell.human;
  for (const Vec2& jitter : {Vec2(0.0, 0.0), Vec2(-0.01, -0.01), Vec2(0.01, 0.004), Vec2(-0.004, 0.01)}) {
    const FreeSpot fs = h.free_spot(h.object_index("box"), h.object_index("spare"), Vec2(0.085, 0.065), 0.2, jitter,
                                    cell.world->world().data());
    ASSERT_TRUE(fs.found);
    const Vec2 q = fs.local.head<2>();
    // Clearances: to each item (centre distance − 2r) and to each wall (inner half − |coordinate| − r).
    std::vector<double> gaps{0.125 - 0.03 - q.x(), 0.125 - 0.03 + q.x(), 0.095 - 0.03 - q.y(), 0.095 - 0.03 + q.y()};
    for (const Vec2& o : items) gaps.push_back((q - o).norm() - 0.06);
    const double least = *std::min_element(gaps.begin(), gaps.end());
    EXPECT_GE(least, 0.002 - 1e-6) << jitter.transpose() << " -> " << q.transpose();
    int contacts = 0;
    for (double g : gaps) contacts += g < 0.002 + 1e-6;
    EXPECT_GE(contacts, 1) << jitter.transpose() << " -> " << q.transpose();  // the second slide may leave the first's
  }
}

TEST(CoworkerRandom, NoFreeLatticePlaceButRoomBetweenOffLatticeItems) {
  // Rows y = −0.06 and 0 on the lattice; the third row's two shells at x = −0.083 and 0.053 (as a robot's slide
  // leaves them) take all four of its lattice places, yet a shell fits between them at the far wall: the person
  // puts it there (the 5 mm search), 2 mm clear of everything.
  std::vector<Vec2> items;
  for (double x : {-0.09, -0.03, 0.03, 0.09})
    for (double y : {-0.06, 0.0}) items.emplace_back(x, y);
  items.emplace_back(-0.083, 0.06);
  items.emplace_back(0.053, 0.06);
  io::HumanSpec spec = worker();
  spec.script = {pick_free("spare", Vec3(0.0, 0.06, 0.03))};
  Cell cell(bench_scene(items), spec);
  const HumanBehaviour& h = *cell.human;
  const FreeSpot fs = h.free_spot(h.object_index("box"), h.object_index("spare"), Vec2(0.0, 0.06), 0.2, Vec2::Zero(),
                                  cell.world->world().data());
  ASSERT_TRUE(fs.found);
  EXPECT_LT((fs.local.head<2>() - Vec2(-0.015, 0.063)).norm(), 0.006) << fs.local.transpose();
  for (const Vec2& q : items) EXPECT_GE((fs.local.head<2>() - q).norm(), 0.062 - 1e-9) << q.transpose();
  EXPECT_LE(fs.local.y(), 0.095 - 0.032 + 1e-9) << "inside the wall by r + 2 mm";
}

TEST(CoworkerRandom, PickPlaceFreeSpotPutsTheItemThere) {
  io::HumanSpec spec = worker();
  spec.randomize.enabled = false;
  spec.script = {pick_free("spare", Vec3(0.085, 0.065, 0.03))};
  Cell cell(bench_scene({{0.09, 0.06}, {0.03, 0.06}}), spec);
  cell.run(30.0);
  cell.print_events();
  EXPECT_TRUE(cell.has_event("placing spare at free spot (3, 1) of box (10 of 12 free)"));
  const Vec3 p = cell.in_box("spare");
  std::printf("spare at %.4f %.4f %.4f in the box frame; s0 %.4f %.4f, s1 %.4f %.4f\n", p.x(), p.y(), p.z(),
              cell.in_box("s0").x(), cell.in_box("s0").y(), cell.in_box("s1").x(), cell.in_box("s1").y());
  EXPECT_LT((p.head<2>() - Vec2(0.09, 0.0)).norm(), 0.015) << p.transpose();
  EXPECT_NEAR(p.z(), -0.0095, 0.005) << "on the box's floor";
}

TEST(CoworkerRandom, NoFreeSpotNoPlace) {
  std::vector<Vec2> full;
  for (double x : {-0.09, -0.03, 0.03, 0.09})
    for (double y : {-0.06, 0.0, 0.06}) full.emplace_back(x, y);
  io::HumanSpec spec = worker();
  spec.script = {pick_free("spare", Vec3(0.0, 0.0, 0.03))};
  Cell cell(bench_scene(full), spec);
  const Vec3 before = cell.world->object_pose("spare")->translation();
  cell.run(10.0);
  cell.print_events();
  EXPECT_TRUE(cell.has_event("no free spot in box for spare: not placed"));
  EXPECT_FALSE(cell.has_event("picked spare"));
  EXPECT_LT((cell.world->object_pose("spare")->translation() - before).norm(), 0.002) << "still on the bench";
}

// The metric: an item resting in the box moved by 2 cm counts once with its 2 cm; the whole box moved (items with
// it) and an item the co-worker carries do not count.
TEST(CoworkerRandom, NeighbourPushMonitorCountsRestToRestMovesInTheBoxFrame) {
  io::Scenario sc = bench_scene({{0.09, 0.06}, {-0.09, -0.06}});
  CellMjcfExtras no_sleep;
  no_sleep.sleep.enabled = false;  // the test writes qpos directly
  auto built = CellWorld::build(sc, no_sleep);
  ASSERT_TRUE(built.ok()) << built.error().message;
  CellWorld& w = *built;
  mjModel* m = w.world().model();
  mjData* d = w.world().data();
  NeighbourPushMonitor mon(sc);
  double t = 0;
  auto settle = [&](double secs, std::string_view carried = "", bool handled = false) {
    for (int i = 0; i < int(secs / m->opt.timestep); ++i) {
      w.step();
      t += m->opt.timestep;
      mon.observe(t, w, carried, handled);
    }
  };
  auto shift = [&](const std::string& id, const Vec3& by) {
    const CellObject* o = w.object(id);
    for (int k = 0; k < 3; ++k) d->qpos[o->qpos_adr + k] += by[k];
    for (int k = 0; k < 6; ++k) d->qvel[o->dof_adr + k] = 0;
    mj_forward(m, d);
  };
  settle(1.0);
  EXPECT_EQ(mon.pushes().size(), 0u) << "resting items: no push";
  shift("s0", Vec3(-0.02, 0, 0));
  settle(1.0);
  ASSERT_EQ(mon.pushes().size(), 1u);
  EXPECT_EQ(mon.pushes()[0].item, "s0");
  EXPECT_NEAR(mon.max_push_m(), 0.02, 0.002);
  EXPECT_EQ(mon.pushes_over(0.005), 1);
  // The box and its items moved together by 5 cm, over 0.1 s: the box moves, the anchors are dropped.
  for (int k = 0; k < 10; ++k) {
    for (const char* id : {"box", "s0", "s1"}) shift(id, Vec3(0.005, 0, 0));
    settle(0.01);
  }
  settle(1.0);
  EXPECT_EQ(mon.pushes().size(), 1u) << "a moved box is not a push";
  // Carried (the co-worker's item): moved 3 cm while carried, not counted; nor while the box is being handled.
  shift("s1", Vec3(0.03, 0, 0));
  settle(0.5, "s1");
  shift("s0", Vec3(0.0, 0.02, 0));
  settle(0.5, "", true);
  settle(1.0);
  EXPECT_EQ(mon.pushes().size(), 1u);
  const nlohmann::json j = mon.to_json();
  EXPECT_NEAR(j["max_neighbour_push_m"].get<double>(), 0.02, 0.002);
  EXPECT_EQ(j["pushes_over_5mm"].get<int>(), 1);
  EXPECT_EQ(j["neighbour_pushes"].size(), 1u);
}

}  // namespace
}  // namespace cellmate::sim
