// The separation monitor (cellmate/safety/separation_monitor.hpp): distances and the closest parts on a synthetic
// robot and skeleton with hand-computed answers, the protective distance and its stop hysteresis, the measured
// human speed, retreating, bad input (NaN, stale, wrong size, too many humans), several robots and humans, the
// builtin Panda against a brute-force distance, and no allocation in step() over many steps.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/core/geometry.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/safety/separation_monitor.hpp"

using namespace cellmate;
using namespace cellmate::safety;
using cellmate::test::allocation_count;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One prismatic joint along world x moving a vertical capsule (0,0,0)–(0,0,1), radius 0.1, from `base_x`.
robot::RobotModel slider(double base_x = 0.0) {
  robot::Link base;
  base.name = "base";
  robot::Link l;
  l.name = "post";
  l.inertial.mass = 1.0;
  l.inertial.inertia = Mat3::Identity() * 0.01;
  l.collision.push_back(robot::CollisionShape::capsule(Vec3(0, 0, 0), Vec3(0, 0, 1), 0.1));
  robot::Joint j;
  j.name = "x";
  j.type = robot::JointType::kPrismatic;
  j.axis = Vec3::UnitX();
  robot::RobotModel::Builder b("slider");
  b.base_link(base);
  b.add_joint(j, l);
  Iso3 T = Iso3::Identity();
  T.translation() = Vec3(base_x, 0, 0);
  b.base(T);
  return *b.build();
}

JointVector q1(double x) {
  JointVector q(1);
  q[0] = x;
  return q;
}

// A standing skeleton at x = `x`: torso pelvis (x,0,0.2) → mid-shoulders (x,0,0.8), arms at y = ±0.5 pointing
// away (+x), head at (x,0,1.3). Against the slider at q = 0 its torso is the closest part: 1·x − 0.1 − 0.15.
hal::TrackedHuman standing(double x, double stamp = 0.0) {
  hal::TrackedHuman h;
  h.valid = true;
  h.stamp_s = stamp;
  h.pelvis = Vec3(x, 0, 0.2);
  h.head = Vec3(x, 0, 1.3);
  for (int s = 0; s < 2; ++s) {
    const double y = s == 0 ? 0.5 : -0.5;
    h.shoulder[s] = Vec3(x, y, 0.8);
    h.elbow[s] = Vec3(x + 0.3, y, 0.8);
    h.wrist[s] = Vec3(x + 0.6, y, 0.8);
  }
  return h;
}

SeparationMonitor make(int robots = 1, int humans = 1, SeparationParams p = {}) {
  p.max_humans = humans;
  std::vector<MonitoredRobot> rs;
  for (int r = 0; r < robots; ++r) rs.push_back({slider(3.0 * r), {}});
  auto m = SeparationMonitor::create(p, std::move(rs));
  EXPECT_TRUE(m.ok());
  return std::move(*m);
}

// S_p with v_h = floor (a still human), v_r = 0: 0.2 (0.07 + 0.15) + 0.03 + 0.01.
constexpr double kSpStill = 0.2 * 0.22 + 0.04;

}  // namespace

TEST(SeparationMonitor, DistanceAndClosestPartsOnASyntheticScene) {
  const SeparationMonitor m = make();
  const PairSeparation p = m.distance(0, q1(0.0), standing(1.0));
  ASSERT_TRUE(p.present);
  EXPECT_NEAR(p.distance_m, 0.75, 1e-12);
  EXPECT_EQ(p.human_part, HumanPart::kTorso);
  EXPECT_EQ(p.robot_link, 1);
  EXPECT_EQ(p.robot_shape, 0);
  // The robot slides towards the human; at 0.9 the capsules overlap by 0.15.
  EXPECT_NEAR(m.distance(0, q1(0.5), standing(1.0)).distance_m, 0.25, 1e-12);
  EXPECT_NEAR(m.distance(0, q1(1.0), standing(1.0)).distance_m, -0.25, 1e-12);
  // Without torso and head the arms are closest: the upper arm at y = 0.5, from x = 1: √(1 + 0.25) − 0.16.
  SeparationParams arms;
  arms.body.torso = arms.body.head = false;
  const SeparationMonitor a = make(1, 1, arms);
  const PairSeparation pa = a.distance(0, q1(0.0), standing(1.0));
  EXPECT_NEAR(pa.distance_m, std::sqrt(1.25) - 0.16, 1e-12);
  EXPECT_TRUE(pa.human_part == HumanPart::kLeftUpperArm || pa.human_part == HumanPart::kRightUpperArm);
  // Not tracked: no pair.
  hal::TrackedHuman gone = standing(1.0);
  gone.valid = false;
  EXPECT_FALSE(m.distance(0, q1(0.0), gone).present);
  EXPECT_TRUE(std::isinf(m.distance(0, q1(0.0), gone).distance_m));
}

TEST(SeparationMonitor, ToolShapesCountAndAreNamed) {
  std::vector<MonitoredRobot> rs;
  // A 0.3 m sphere at the tool (= the slider's frame origin at the floor): nearer the pelvis than the post is.
  rs.push_back({slider(), {robot::CollisionShape::sphere(Vec3(0, 0, 0.2), 0.3)}});
  auto m = SeparationMonitor::create({}, std::move(rs));
  ASSERT_TRUE(m.ok());
  const PairSeparation p = m->distance(0, q1(0.0), standing(1.0));
  EXPECT_NEAR(p.distance_m, 1.0 - 0.3 - 0.15, 1e-12);
  EXPECT_EQ(p.robot_link, -1);
  EXPECT_EQ(p.robot_shape, 0);
}

TEST(SeparationMonitor, SpeedScaleStopAndHysteresis) {
  SeparationMonitor m = make();
  SeparationMonitor::Input in;
  const hal::TrackedHuman far = standing(1.0);
  in.humans = std::span<const hal::TrackedHuman>(&far, 1);
  in.robots[0].q = q1(0.0);
  SeparationMonitor::Output out;
  EXPECT_EQ(m.step(in, out), SeparationStatus::kClear);
  EXPECT_NEAR(out.min_distance_m, 0.75, 1e-12);
  EXPECT_NEAR(out.protective_distance_m, kSpStill, 1e-12);
  EXPECT_EQ(out.speed_scale, 1.0);
  EXPECT_FALSE(out.stop);
  EXPECT_EQ(out.closest_robot, 0);
  EXPECT_EQ(out.closest_human, 0);
  EXPECT_EQ(out.pairs[0][0].human_part, HumanPart::kTorso);
  // d = 0.2: scale (0.2 − S_p) / 0.25.
  in.robots[0].q = q1(0.55);
  EXPECT_EQ(m.step(in, out), SeparationStatus::kSlowed);
  EXPECT_NEAR(out.speed_scale, (0.2 - kSpStill) / 0.25, 1e-9);
  EXPECT_EQ(out.reason, SeparationReason::kProtectiveDistance);
  // d = 0.05 < S_p: stop.
  in.robots[0].q = q1(0.70);
  EXPECT_EQ(m.step(in, out), SeparationStatus::kStopped);
  EXPECT_TRUE(out.stop);
  EXPECT_EQ(out.speed_scale, 0.0);
  EXPECT_TRUE(out.robots[0].stop);
  // d = 0.1: above S_p but within S_p + resume margin: still stopped.
  in.robots[0].q = q1(0.65);
  EXPECT_EQ(m.step(in, out), SeparationStatus::kStopped);
  // d = 0.2 > S_p + 0.05: resumes, slowed.
  in.robots[0].q = q1(0.55);
  EXPECT_EQ(m.step(in, out), SeparationStatus::kSlowed);
  EXPECT_FALSE(out.stop);
  // The robot's own speed enlarges S_p: v_r = 1 m/s adds 0.07 + 0.075.
  in.robots[0].speed_m_per_s = 1.0;
  m.step(in, out);
  EXPECT_NEAR(out.protective_distance_m, kSpStill + 0.145, 1e-12);
}

TEST(SeparationMonitor, RetreatingIsNeverStoppedAndClearsTheLatch) {
  SeparationMonitor m = make();
  SeparationMonitor::Input in;
  const hal::TrackedHuman h = standing(1.0);
  in.humans = std::span<const hal::TrackedHuman>(&h, 1);
  in.robots[0].q = q1(0.70);  // d = 0.05
  SeparationMonitor::Output out;
  EXPECT_EQ(m.step(in, out), SeparationStatus::kStopped);
  in.robots[0].retreating = true;
  EXPECT_EQ(m.step(in, out), SeparationStatus::kClear);
  EXPECT_EQ(out.speed_scale, 1.0);
  // Not retreating any more at d = 0.1 (within the resume margin): the latch was cleared, so not stopped.
  in.robots[0].retreating = false;
  in.robots[0].q = q1(0.65);
  EXPECT_EQ(m.step(in, out), SeparationStatus::kSlowed);
}

TEST(SeparationMonitor, MeasuredHumanSpeedEntersTheProtectiveDistance) {
  SeparationMonitor m = make();
  SeparationMonitor::Input in;
  in.robots[0].q = q1(0.0);
  SeparationMonitor::Output out;
  hal::TrackedHuman h;
  // A human walking towards the robot at 1 m/s, tracked at 30 Hz, controller at 1 kHz.
  for (int k = 0; k <= 600; ++k) {
    const double t = k * 1e-3;
    const double stamp = std::floor(t * 30.0) / 30.0;
    h = standing(3.0 - stamp, stamp);
    in.time_s = t;
    in.humans = std::span<const hal::TrackedHuman>(&h, 1);
    m.step(in, out);
  }
  EXPECT_NEAR(out.human_speed_m_per_s[0], 1.0, 1e-6);
  EXPECT_NEAR(out.protective_distance_m, 1.0 * 0.22 + 0.04, 1e-6);
  // A tracker jump of 10 m in one frame is capped.
  h = standing(-10.0, 0.7);
  in.time_s = 0.7;
  m.step(in, out);
  EXPECT_LE(out.human_speed_m_per_s[0], 3.0);
}

TEST(SeparationMonitor, BadInputStopsWithAReason) {
  SeparationMonitor m = make();
  SeparationMonitor::Input in;
  in.robots[0].q = q1(0.0);
  SeparationMonitor::Output out;
  hal::TrackedHuman h = standing(1.0);
  in.humans = std::span<const hal::TrackedHuman>(&h, 1);
  // Nobody tracked: clear, with the reason.
  h.valid = false;
  EXPECT_EQ(m.step(in, out), SeparationStatus::kClear);
  EXPECT_EQ(out.reason, SeparationReason::kNoHumanTracked);
  EXPECT_TRUE(std::isinf(out.min_distance_m));
  // A NaN keypoint of a valid track.
  h = standing(1.0);
  h.wrist[1].y() = kNaN;
  EXPECT_EQ(m.step(in, out), SeparationStatus::kStopped);
  EXPECT_EQ(out.reason, SeparationReason::kNonFiniteHuman);
  EXPECT_EQ(out.speed_scale, 0.0);
  // Stale: the track is older than max_track_age_s.
  h = standing(1.0, 0.0);
  in.time_s = 0.3;
  EXPECT_EQ(m.step(in, out), SeparationStatus::kStopped);
  EXPECT_EQ(out.reason, SeparationReason::kStaleHuman);
  // Also a retreating robot stops when the human's whereabouts are unknown.
  in.robots[0].retreating = true;
  EXPECT_EQ(m.step(in, out), SeparationStatus::kStopped);
  in.robots[0].retreating = false;
  // Fresh again and far: after the stop latch, d = 0.75 resumes.
  h.stamp_s = 0.3;
  EXPECT_EQ(m.step(in, out), SeparationStatus::kClear);
  // Robot: NaN q, wrong size, not valid.
  in.robots[0].q = q1(kNaN);
  EXPECT_EQ(m.step(in, out), SeparationStatus::kStopped);
  EXPECT_EQ(out.reason, SeparationReason::kNonFiniteRobot);
  in.robots[0].q = JointVector::Zero(2);
  EXPECT_EQ(m.step(in, out), SeparationStatus::kStopped);
  EXPECT_EQ(out.reason, SeparationReason::kRobotInputInvalid);
  in.robots[0].q = q1(0.0);
  in.robots[0].valid = false;
  EXPECT_EQ(m.step(in, out), SeparationStatus::kStopped);
  in.robots[0].valid = true;
  in.robots[0].speed_m_per_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(m.step(in, out), SeparationStatus::kStopped);
  EXPECT_EQ(out.reason, SeparationReason::kNonFiniteRobot);
  in.robots[0].speed_m_per_s = 0.0;
  // More humans than the monitor was made for.
  const hal::TrackedHuman two[2] = {standing(1.0, 0.3), standing(2.0, 0.3)};
  in.humans = std::span<const hal::TrackedHuman>(two, 2);
  EXPECT_EQ(m.step(in, out), SeparationStatus::kStopped);
  EXPECT_EQ(out.reason, SeparationReason::kBadInput);
  // The distance query says why too.
  h.head.x() = kNaN;
  EXPECT_TRUE(std::isnan(m.distance(0, q1(0.0), h).distance_m));
  EXPECT_EQ(m.distance(0, q1(0.0), h).reason, SeparationReason::kNonFiniteHuman);
}

TEST(SeparationMonitor, SeveralRobotsAndHumansArePairedAndScaledSeparately) {
  SeparationMonitor m = make(2, 3);
  // Robot 0 at x = 0, robot 1 at x = 3. Human 0 at 1.0 (0.75 from robot 0), human 1 at 3.5 (robot 1's post
  // at 3 → 0.25), human 2 not tracked.
  hal::TrackedHuman hs[3] = {standing(1.0), standing(3.5), standing(9.0)};
  hs[2].valid = false;
  SeparationMonitor::Input in;
  in.robots[0].q = q1(0.0);
  in.robots[1].q = q1(0.3);  // robot 1's post at 3.3: 0.2 − 0.25 = −0.05 from human 1 (overlap)
  in.humans = std::span<const hal::TrackedHuman>(hs, 3);
  SeparationMonitor::Output out;
  EXPECT_EQ(m.step(in, out), SeparationStatus::kStopped);
  EXPECT_NEAR(out.pairs[0][0].distance_m, 0.75, 1e-12);
  EXPECT_NEAR(out.pairs[1][1].distance_m, -0.05, 1e-12);
  EXPECT_NEAR(out.pairs[0][1].distance_m, 3.5 - 0.25, 1e-12);
  // Robot 1 (post at 3.3) and human 0: the forearm's end (wrist 1.6 + hand 0.08, y ±0.5, z 0.8) is closest.
  EXPECT_NEAR(out.pairs[1][0].distance_m, std::hypot(3.3 - 1.68, 0.5) - 0.1 - 0.05, 1e-12);
  EXPECT_TRUE(out.pairs[1][0].human_part == HumanPart::kLeftForearm ||
              out.pairs[1][0].human_part == HumanPart::kRightForearm);
  EXPECT_FALSE(out.pairs[0][2].present);
  EXPECT_FALSE(out.pairs[1][2].present);
  EXPECT_FALSE(out.robots[0].stop);
  EXPECT_EQ(out.robots[0].speed_scale, 1.0);
  EXPECT_EQ(out.robots[0].closest_human, 0);
  EXPECT_TRUE(out.robots[1].stop);
  EXPECT_EQ(out.robots[1].closest_human, 1);
  EXPECT_EQ(out.closest_robot, 1);
  EXPECT_EQ(out.closest_human, 1);
  EXPECT_NEAR(out.min_distance_m, -0.05, 1e-12);
  EXPECT_TRUE(out.stop);
  // A NaN in human 1 stops both robots (its whereabouts are unknown to each).
  hs[1].pelvis.z() = kNaN;
  EXPECT_EQ(m.step(in, out), SeparationStatus::kStopped);
  EXPECT_TRUE(out.robots[0].stop);
  EXPECT_EQ(out.robots[0].reason, SeparationReason::kNonFiniteHuman);
  // Robot 1's joints invalid: robot 1 stops, robot 0 goes on at its own scale.
  hs[1] = standing(3.5);
  in.robots[1].valid = false;
  m.step(in, out);
  EXPECT_TRUE(out.robots[1].stop);
  EXPECT_EQ(out.robots[1].reason, SeparationReason::kRobotInputInvalid);
  EXPECT_FALSE(out.robots[0].stop);
  EXPECT_EQ(out.robots[0].speed_scale, 1.0);
}

TEST(SeparationMonitor, CreateRefusesBadRobotsAndParams) {
  EXPECT_FALSE(SeparationMonitor::create({}, {}).ok());
  std::vector<MonitoredRobot> five;
  for (int r = 0; r < 5; ++r) five.push_back({slider(), {}});
  EXPECT_FALSE(SeparationMonitor::create({}, five).ok());
  SeparationParams p;
  p.max_humans = 0;
  EXPECT_FALSE(SeparationMonitor::validate(p).ok());
  p.max_humans = kMaxHumans + 1;
  EXPECT_FALSE(SeparationMonitor::validate(p).ok());
  p = {};
  p.slow_band_m = 0;
  EXPECT_FALSE(SeparationMonitor::validate(p).ok());
  p = {};
  p.reaction_time_s = kNaN;
  EXPECT_FALSE(SeparationMonitor::validate(p).ok());
  p = {};
  p.speed_window = 16;
  EXPECT_FALSE(SeparationMonitor::validate(p).ok());
  // A robot without a single shape cannot be kept apart from anybody.
  robot::Link base, bare;
  base.name = "base", bare.name = "bare";
  bare.inertial.mass = 1.0;
  bare.inertial.inertia = Mat3::Identity() * 0.01;
  robot::RobotModel::Builder b("bare");
  b.base_link(base);
  robot::Joint j;
  j.name = "j";
  b.add_joint(j, bare);
  std::vector<MonitoredRobot> rs;
  rs.push_back({*b.build(), {}});
  const auto r = SeparationMonitor::create({}, rs);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("no collision shapes"), std::string::npos);
}

TEST(SeparationMonitor, PandaMatchesABruteForceDistanceOverRandomPostures) {
  const robot::RobotModel panda = *robot::builtin_robot("panda");
  std::vector<MonitoredRobot> rs;
  rs.push_back({panda, {robot::CollisionShape::sphere(Vec3::Zero(), 0.06)}});
  auto m = SeparationMonitor::create({}, std::move(rs));
  ASSERT_TRUE(m.ok());
  Rng rng(7);
  robot::KinematicsData kd;
  for (int n = 0; n < 200; ++n) {
    JointVector q(panda.dof());
    for (int j = 0; j < panda.dof(); ++j) q[j] = rng.uniform(panda.joint(j).limits.lower, panda.joint(j).limits.upper);
    hal::TrackedHuman h = standing(rng.uniform(0.2, 1.2));
    const Vec3 shift(0, rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3));
    for (Vec3* p :
         {&h.head, &h.pelvis, &h.shoulder[0], &h.shoulder[1], &h.elbow[0], &h.elbow[1], &h.wrist[0], &h.wrist[1]})
      *p += shift;
    // Brute force: every link capsule and the tool sphere against every body capsule.
    robot::forward_kinematics(panda, q, kd);
    const double r0 = 0.06, r1 = 0.05, rt = 0.15, rh = 0.12;
    std::vector<std::array<Vec3, 2>> seg;
    std::vector<double> rad;
    for (int s = 0; s < 2; ++s) {
      seg.push_back({h.shoulder[s], h.elbow[s]}), rad.push_back(r0);
      seg.push_back({h.elbow[s], Vec3(h.wrist[s] + 0.08 * (h.wrist[s] - h.elbow[s]).normalized())}), rad.push_back(r1);
    }
    seg.push_back({h.pelvis, 0.5 * (h.shoulder[0] + h.shoulder[1])}), rad.push_back(rt);
    seg.push_back({h.head, h.head}), rad.push_back(rh);
    double best = std::numeric_limits<double>::infinity();
    for (int k = 1; k < panda.num_links(); ++k)
      for (const robot::CollisionShape& c : panda.link(k).collision)
        for (std::size_t i = 0; i < seg.size(); ++i)
          best = std::min(
              best, capsule_distance(kd.world_T_link[std::size_t(k)] * c.p0, kd.world_T_link[std::size_t(k)] * c.p1,
                                     c.radius, seg[i][0], seg[i][1], rad[i]));
    for (std::size_t i = 0; i < seg.size(); ++i) {
      const Vec3 tcp = kd.world_T_tool.translation();
      best = std::min(best, capsule_distance(tcp, tcp, 0.06, seg[i][0], seg[i][1], rad[i]));
    }
    EXPECT_EQ(m->distance(0, q, h).distance_m, best) << "posture " << n;
  }
}

TEST(SeparationMonitor, StepAllocatesNothingOverManySteps) {
  SeparationMonitor m = make(2, 2);
  hal::TrackedHuman hs[2] = {standing(1.0), standing(3.6)};
  SeparationMonitor::Input in;
  SeparationMonitor::Output out;
  double sum = 0;
  const long before = allocation_count();
  for (int k = 0; k < 20000; ++k) {
    const double t = k * 1e-3;
    const double stamp = std::floor(t * 30.0) / 30.0;
    hs[0] = standing(1.0 + 0.5 * std::sin(stamp), stamp);
    hs[1] = standing(3.6 - 0.5 * std::cos(stamp), stamp);
    if (k % 5000 == 4000) hs[1].head.x() = kNaN;  // a bad sample now and then
    in.time_s = t;
    in.robots[0].q = q1(0.4 * std::sin(t));
    in.robots[1].q = q1(0.4 * std::cos(t));
    in.robots[0].speed_m_per_s = 0.4 * std::abs(std::cos(t));
    in.humans = std::span<const hal::TrackedHuman>(hs, 2);
    m.step(in, out);
    sum += out.speed_scale + m.distance(1, in.robots[1].q, hs[0]).distance_m;
  }
  EXPECT_EQ(allocation_count() - before, 0);
  EXPECT_TRUE(std::isfinite(sum));
}
