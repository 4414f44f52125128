// PFL samples from human–robot contacts (cellmate/sim/pfl_contacts.hpp) in small MuJoCo scenes: the mocap avatar
// and a "robot" capsule placed against one of its parts at a known penetration (the spring model: a body welded to
// the world makes no MuJoCo contact with the avatar), a moving one (MuJoCo's contact, the impact estimate), a box
// that pins the part; the transient → quasi-static rule over time; no contact, no check; no allocation.
#include <mujoco/mujoco.h>

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../support/alloc_counter.hpp"
#include "cellmate/safety/pfl.hpp"
#include "cellmate/sim/human.hpp"
#include "cellmate/sim/mjcf.hpp"
#include "cellmate/sim/mjcf_text.hpp"
#include "cellmate/sim/pfl_contacts.hpp"

namespace cellmate::sim {
namespace {

using safety::AvatarPart;
using safety::BodyRegion;
using safety::ContactKind;
using safety::PflReason;
using safety::PflStatus;

io::HumanSpec spec() {
  io::HumanSpec s;
  s.id = "worker";
  s.randomize.enabled = false;
  return s;
}

/// The avatar's part `seg` as built (its axis a → b and radius), from a model with the avatar alone.
struct Part {
  Vec3 a, b;
  double r;
};
Part part_geometry(HumanSegment seg) {
  WorldMjcfOptions o;
  o.extra_bodies.push_back(human_mjcf(spec()));
  auto w = World::from_xml(*world_mjcf({}, o));
  EXPECT_TRUE(w.ok());
  mj_forward(w->model(), w->data());
  const int g = bind_human(w->model())->geom[std::size_t(seg)];
  const mjtNum* p = w->data()->geom_xpos + 3 * g;
  const mjtNum* R = w->data()->geom_xmat + 9 * g;
  const Vec3 c(p[0], p[1], p[2]), z(R[2], R[5], R[8]);
  const double half = w->model()->geom_type[g] == mjGEOM_CAPSULE ? w->model()->geom_size[3 * g + 1] : 0.0;
  return {c - half * z, c + half * z, w->model()->geom_size[3 * g]};
}

/// A probe capsule (radius rp) crossing the part's axis at fraction `along`, on the side `side`
/// (perpendicular to the axis), its own axis perpendicular to both: it overlaps the part by exactly `depth`.
struct Probe {
  Vec3 centre, axis;
};
Probe probe_against(const Part& p, double along, const Vec3& side, double rp, double depth) {
  const Vec3 u = (p.b - p.a).normalized();
  const Vec3 n = (side - side.dot(u) * u).normalized();
  return {p.a + along * (p.b - p.a) + (p.r + rp - depth) * n, u.cross(n).normalized()};
}

std::string capsule_body(const std::string& name, const Probe& pr, double rp, const std::string& joint = "",
                         double mass = 1.0, double half = 0.05) {
  using mjcf_text::num;
  const Vec3 a = pr.centre - half * pr.axis, b = pr.centre + half * pr.axis;
  return "<body name=\"" + name + "\">" + joint + "<geom type=\"capsule\" fromto=\"" + num(a.x()) + " " + num(a.y()) +
         " " + num(a.z()) + " " + num(b.x()) + " " + num(b.y()) + " " + num(b.z()) + "\" size=\"" + num(rp) +
         "\" mass=\"" + num(mass) + "\"/></body>\n";
}

struct Scene {
  World world;
  PflContactSampler sampler;
};

/// The avatar, the bodies given (the first named "robot*" are the robot's) and a sampler bound to them.
Scene scene(const std::vector<std::string>& bodies) {
  WorldMjcfOptions o;
  o.extra_bodies = bodies;
  o.extra_bodies.push_back(human_mjcf(spec()));
  auto xml = world_mjcf({}, o);
  EXPECT_TRUE(xml.ok());
  auto w = World::from_xml(*xml);
  EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message);
  Scene s{std::move(*w), {}};
  const mjModel* m = s.world.model();
  std::vector<int> robot_of_body(std::size_t(m->nbody), -1);
  for (int b = 1; b < m->nbody; ++b)
    if (std::string(mj_id2name(m, mjOBJ_BODY, b)).rfind("robot", 0) == 0) robot_of_body[std::size_t(b)] = 0;
  auto hb = bind_human(m);
  EXPECT_TRUE(hb.ok());
  s.sampler.setup(m, *hb, robot_of_body);
  mj_forward(s.world.model(), s.world.data());
  return s;
}

constexpr double kRp = 0.03;
const Vec3 kFront(1, 0, 0);  // the avatar faces +x

TEST(PflContacts, SpringModelOnTheAbdomenTransientThenQuasiStatic) {
  const Part torso = part_geometry(HumanSegment::kTorso);
  for (const double depth : {0.01, 0.02}) {
    SCOPED_TRACE(depth);
    Scene s = scene({capsule_body("robot_link0", probe_against(torso, 0.2, kFront, kRp, depth), kRp)});
    int transient = 0, quasi = 0;
    for (int i = 0; i <= 100; ++i) {  // 1 s of checks every 10 ms, the robot and the avatar still
      const double t = 0.01 * i;
      ASSERT_EQ(s.sampler.sample(s.world.model(), s.world.data(), t), 1);
      const PflSample& x = s.sampler.last()[0];
      EXPECT_EQ(x.part, AvatarPart::kTorso);
      EXPECT_EQ(x.contact.region, BodyRegion::kAbdomen);
      EXPECT_EQ(x.source, PflForceSource::kSpringModel);
      EXPECT_EQ(x.mujoco_force_N, 0.0);  // welded to the world: MuJoCo makes no contact with the mocap avatar
      EXPECT_NEAR(x.penetration_m, depth, 1e-9);
      EXPECT_NEAR(x.contact.force_N, 10e3 * depth, 1e-6);  // K_abdomen = 10 N/mm
      EXPECT_NEAR(x.duration_s, t, 1e-12);
      EXPECT_FALSE(x.pinned);
      EXPECT_FALSE(x.robot_approaching);
      EXPECT_EQ(x.robot, 0);
      const bool qs = t > kQuasiStaticAfter_s;
      EXPECT_EQ(x.contact.kind, qs ? ContactKind::kQuasiStatic : ContactKind::kTransient) << t;
      (qs ? quasi : transient) += 1;
      // 100 N: below 110 N (quasi-static) and 220 N (transient); 200 N: below 220 N, above 110 N.
      const bool violated = depth > 0.015 && qs;
      EXPECT_EQ(x.check.status, violated ? PflStatus::kViolation : PflStatus::kOk) << t;
      if (violated) {
        EXPECT_EQ(x.check.reason, PflReason::kForceExceeded);
      }
    }
    EXPECT_EQ(transient, 51);
    EXPECT_EQ(quasi, 50);
    const safety::PflReport& r = s.sampler.report();
    EXPECT_EQ(r.checks(), 101);
    EXPECT_EQ(r.violations(), depth > 0.015 ? 50 : 0);
    EXPECT_EQ(r.region(BodyRegion::kAbdomen).checks, 101);
    EXPECT_NEAR(r.region(BodyRegion::kAbdomen).max_force_N, 10e3 * depth, 1e-6);
    EXPECT_EQ(s.sampler.counts().spring, 101);
    EXPECT_EQ(s.sampler.counts().transient, 51);
    EXPECT_EQ(s.sampler.counts().robot_approaching, 0);
    const nlohmann::json j = pfl_summary_json(s.sampler);
    EXPECT_EQ(j["checks"], 101);
    EXPECT_EQ(j["violations"], depth > 0.015 ? 50 : 0);
    ASSERT_EQ(j["regions"].size(), 1u);
    EXPECT_EQ(j["regions"][0]["region"], "abdomen");
    EXPECT_EQ(j["worst_region"], depth > 0.015 ? nlohmann::json("abdomen") : nlohmann::json(nullptr));
    // The worst sample: the first quasi-static one (ratio F/110 N against F/220 N before).
    EXPECT_EQ(j["worst_sample"]["part"], "torso");
    EXPECT_NEAR(j["worst_sample"]["t"].get<double>(), 0.51, 1e-9);
    EXPECT_EQ(j["worst_sample"]["kind"], "quasi-static");
    EXPECT_NEAR(j["worst_sample"]["ratio"].get<double>(), 10e3 * depth / 110.0, 1e-9);
  }
}

TEST(PflContacts, TheTorsoAboveItsSplitIsChest) {
  const Part torso = part_geometry(HumanSegment::kTorso);
  Scene s = scene({capsule_body("robot_link0", probe_against(torso, 0.7, kFront, kRp, 0.004), kRp)});
  ASSERT_EQ(s.sampler.sample(s.world.model(), s.world.data(), 0.0), 1);
  EXPECT_EQ(s.sampler.last()[0].contact.region, BodyRegion::kChest);
  EXPECT_NEAR(s.sampler.last()[0].contact.force_N, 25e3 * 0.004, 1e-6);  // K_chest = 25 N/mm
}

TEST(PflContacts, APinnedPartIsQuasiStaticFromItsFirstCheck) {
  // A fixed box 1 mm behind the back (within kPinMargin_m): the torso cannot recoil.
  const Part torso = part_geometry(HumanSegment::kTorso);
  const Probe back = probe_against(torso, 0.2, -kFront, 0.05, -0.001);  // centre 0.05 + 1 mm off the surface
  using mjcf_text::num;
  const std::string box = "<body name=\"wall\" pos=\"" + num(back.centre.x()) + " " + num(back.centre.y()) + " " +
                          num(back.centre.z()) + "\"><geom type=\"box\" size=\"0.05 0.05 0.05\"/></body>\n";
  Scene s = scene({capsule_body("robot_link0", probe_against(torso, 0.2, kFront, kRp, 0.02), kRp), box});
  ASSERT_EQ(s.sampler.sample(s.world.model(), s.world.data(), 0.0), 1);
  const PflSample& x = s.sampler.last()[0];
  EXPECT_TRUE(x.pinned);
  EXPECT_EQ(x.contact.kind, ContactKind::kQuasiStatic);
  EXPECT_EQ(x.check.status, PflStatus::kViolation);  // 200 N > 110 N quasi-static
  EXPECT_EQ(s.sampler.counts().pinned, 1);
}

TEST(PflContacts, AMovingLinkGivesMuJoCosContactAndTheImpactEstimate) {
  // A light capsule on a slide joint overlapping the right upper arm by 1 mm and moving towards it at v: MuJoCo
  // makes the contact; the transient force is at least v √(m_H K) = v √(3 kg · 30 N/mm) = v · 300 N·s/m.
  const Part arm = part_geometry(HumanSegment::kUpperArmR);
  const Probe pr = probe_against(arm, 0.5, kFront, kRp, 0.001);
  const Vec3 u = (arm.b - arm.a).normalized();
  const Vec3 n = (kFront - kFront.dot(u) * u).normalized();  // from the arm towards the probe
  using mjcf_text::num;
  const std::string joint = "<joint name=\"slide\" type=\"slide\" pos=\"" + num(pr.centre.x()) + " " +
                            num(pr.centre.y()) + " " + num(pr.centre.z()) + "\" axis=\"" + num(-n.x()) + " " +
                            num(-n.y()) + " " + num(-n.z()) + "\"/>";
  for (const double v : {0.5, 1.2}) {
    SCOPED_TRACE(v);
    Scene s = scene({capsule_body("robot_probe", pr, kRp, joint, 0.05, 0.02)});
    s.world.data()->qvel[0] = v;  // towards the arm
    mj_forward(s.world.model(), s.world.data());
    ASSERT_EQ(s.sampler.sample(s.world.model(), s.world.data(), 0.0), 1);
    const PflSample& x = s.sampler.last()[0];
    EXPECT_EQ(x.part, AvatarPart::kUpperArmR);
    EXPECT_EQ(x.contact.region, BodyRegion::kUpperArmElbow);
    EXPECT_GT(x.mujoco_force_N, 0.0);
    EXPECT_EQ(x.spring_force_N, 0.0);
    EXPECT_NEAR(x.approach_speed_mps, v, 1e-3 * v);
    EXPECT_NEAR(x.robot_speed_mps, v, 1e-3 * v);
    EXPECT_TRUE(x.robot_approaching);
    EXPECT_NEAR(x.impact_force_N, 300.0 * v, 0.5);
    EXPECT_EQ(x.contact.kind, ContactKind::kTransient);
    EXPECT_GE(x.contact.force_N, x.impact_force_N);
    EXPECT_GE(x.contact.force_N, x.mujoco_force_N);
    // Transient limit 2 × 150 N: 150 N passes, 360 N does not.
    EXPECT_EQ(x.check.status, v > 1.0 ? PflStatus::kViolation : PflStatus::kOk) << x.contact.force_N;
  }
}

TEST(PflContacts, NoContactNoCheck) {
  const Part torso = part_geometry(HumanSegment::kTorso);
  Scene s = scene({capsule_body("robot_link0", probe_against(torso, 0.2, kFront, kRp, -0.05), kRp)});  // 5 cm off
  for (int i = 0; i < 50; ++i) EXPECT_EQ(s.sampler.sample(s.world.model(), s.world.data(), 0.01 * i), 0);
  EXPECT_EQ(s.sampler.report().checks(), 0);
  EXPECT_EQ(s.sampler.counts().samples, 0);
  const nlohmann::json j = pfl_summary_json(s.sampler);
  EXPECT_EQ(j["checks"], 0);
  EXPECT_TRUE(j["regions"].empty());
  EXPECT_TRUE(j["worst_region"].is_null());
  EXPECT_TRUE(j["worst_sample"].is_null());
}

TEST(PflContacts, SamplingAllocatesNothing) {
  const Part torso = part_geometry(HumanSegment::kTorso);
  const Part arm = part_geometry(HumanSegment::kUpperArmR);
  const Probe back = probe_against(torso, 0.2, -kFront, 0.05, -0.001);
  using mjcf_text::num;
  const std::string box = "<body name=\"wall\" pos=\"" + num(back.centre.x()) + " " + num(back.centre.y()) + " " +
                          num(back.centre.z()) + "\"><geom type=\"box\" size=\"0.05 0.05 0.05\"/></body>\n";
  const std::string joint = "<joint type=\"slide\" axis=\"-1 0 0\"/>";
  Scene s = scene({capsule_body("robot_link0", probe_against(torso, 0.2, kFront, kRp, 0.02), kRp), box,
                   capsule_body("robot_probe", probe_against(arm, 0.5, kFront, kRp, 0.001), kRp, joint, 0.05, 0.02)});
  s.world.data()->qvel[0] = 0.5;
  mj_forward(s.world.model(), s.world.data());
  ASSERT_EQ(s.sampler.sample(s.world.model(), s.world.data(), 0.0), 2);  // torso (spring, pinned) and arm (MuJoCo)
  const long before = test::allocation_count();
  int n = 0;
  for (int i = 1; i <= 1000; ++i) n += s.sampler.sample(s.world.model(), s.world.data(), 0.01 * i);
  EXPECT_EQ(test::allocation_count() - before, 0);
  EXPECT_EQ(n, 2000);
}

}  // namespace
}  // namespace cellmate::sim
