// Speed and separation monitoring (cellmate/safety/ssm.hpp): the protective distances of seed 001 P08 eqs. (1)–(2)
// with P03 Table 3's parameters against hand-computed values, k(d) (values, continuity, slope), the robot spheres
// (coverage of the capsules and frames), the closest pair (hand-computed, and against the definition on random
// scenes), ṗ_R against finite differences, the directed speeds, the monitor on a one-joint robot with hand-computed
// answers, bad input, several robots, the quintic path and the time scaling (the path is kept, k = 0 holds, the
// velocity stays continuous within the stated bound), and no allocation in the per-cycle functions.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/safety/ssm.hpp"

using namespace cellmate;
using namespace cellmate::safety;
using cellmate::test::allocation_count;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// B + C + Z_S + Z_R of P03 Table 3 (seed 001 L1007–1012): 0.000563 + 0.20 + 0.1067 + 0.001 m.
constexpr double kConstTerms = 0.308263;

JointVector jv(std::initializer_list<double> v) {
  JointVector q(int(v.size()));
  int i = 0;
  for (double x : v) q[i++] = x;
  return q;
}

JointVector random_q(const robot::RobotModel& m, Rng& rng) {
  JointVector q(m.dof());
  for (int j = 0; j < m.dof(); ++j) {
    const auto& l = m.joint(j).limits;
    q[j] = rng.uniform(std::max(l.lower, -3.0), std::min(l.upper, 3.0));
  }
  return q;
}

// One prismatic joint along world x carrying a sphere of radius 0.05 at its frame origin.
robot::RobotModel slider(double base_x = 0.0) {
  robot::Link base;
  base.name = "base";
  robot::Link l;
  l.name = "carriage";
  l.inertial.mass = 1.0;
  l.inertial.inertia = Mat3::Identity() * 0.01;
  robot::Joint j;
  j.name = "x";
  j.type = robot::JointType::kPrismatic;
  j.axis = Vec3::UnitX();
  robot::RobotModel::Builder b("slider");
  b.base_link(base);
  b.add_joint(j, l);
  b.base(Iso3(Eigen::Translation3d(base_x, 0, 0)));
  return *b.build();
}

SsmMonitorParams with_rules(FuzzyRuleBase rb) {
  SsmMonitorParams p;
  p.fuzzy.rule_base = rb;
  return p;
}

SsmRobot slider_robot(double base_x = 0.0) { return {slider(base_x), {RobotSphere{1, Vec3::Zero(), 0.05}}}; }

// The monitor with a coarse fuzzy table (5 nodes per axis): these tests read α only where the table is exact (inputs
// outside the membership functions' bands, tabulated at the table's corners); test_fuzzy_risk.cpp tests the table.
SsmMonitor make_monitor(SsmMonitorParams p, int robots = 1) {
  p.fuzzy.ddot_nodes = p.fuzzy.temp_nodes = 5;
  std::vector<SsmRobot> rs;
  for (int r = 0; r < robots; ++r) rs.push_back(slider_robot(-3.0 * r));
  auto m = SsmMonitor::create(p, std::move(rs));
  EXPECT_TRUE(m.ok()) << (m.ok() ? "" : m.error().message);
  return std::move(*m);
}

}  // namespace

// ---- eqs. (1) and (2) ---------------------------------------------------------------------------------------------

TEST(Ssm, DefaultsAreTheSeedsTable3) {
  const SsmParams p;
  EXPECT_EQ(p.reaction_time_s, 0.10);         // seed 001 L1007
  EXPECT_EQ(p.stopping_time_s, 0.08);         // L1008
  EXPECT_EQ(p.braking_distance_m, 0.563e-3);  // L1009, as printed
  EXPECT_EQ(p.robot_uncertainty_m, 0.001);    // L1010
  EXPECT_EQ(p.sensor_uncertainty_m, 0.1067);  // L1011
  EXPECT_EQ(p.intrusion_distance_m, 0.20);    // L1012
  EXPECT_EQ(p.human_speed_m_per_s, 2.0);      // L2042
  EXPECT_EQ(p.human_speed_far_m_per_s, 1.6);  // L2042
  EXPECT_EQ(p.nu, 2.0);                       // L2351
  EXPECT_TRUE(validate(p));
  EXPECT_FALSE(validate(SsmParams{.nu = 1.0}));
  EXPECT_FALSE(validate(SsmParams{.reaction_time_s = -0.1}));
  EXPECT_FALSE(validate(SsmParams{.braking_distance_m = kNaN}));
  EXPECT_FALSE(validate(SsmParams{.human_speed_m_per_s = 0.0}));
}

// seed 001 L2038, P08 eq. (1), with P03 Table 3 and v_R = 0.5 m/s: at v_H = 2.0 m/s, S = 2.0·0.18 + 0.5·0.10 +
// 0.308263 = 0.718263 m > 0.5 m, so ISO 13855 §6.2's 1.6 m/s applies (L2042): S = 1.6·0.18 + 0.05 + 0.308263 =
// 0.646263 m.
TEST(Ssm, ProtectiveDistanceEq1) {
  const ProtectiveDistance s = protective_distance_iso(SsmParams{}, 0.5);
  EXPECT_NEAR(s.total_m, 0.646263, 1e-12);
  EXPECT_NEAR(s.human_m, 0.288, 1e-12);
  EXPECT_NEAR(s.reaction_m, 0.05, 1e-12);
  EXPECT_NEAR(s.braking_m, 0.000563, 1e-15);
  EXPECT_NEAR(s.margins_m, 0.3077, 1e-12);
  EXPECT_EQ(s.human_speed_m_per_s, 1.6);
  // Always 2.0 m/s (the rule off): 0.718263 m.
  EXPECT_NEAR(protective_distance_iso(SsmParams{.human_speed_rule = HumanSpeedRule::kConstant}, 0.5).total_m, 0.718263,
              1e-12);
  // Below 0.5 m the 2.0 m/s value stands: C = Z = 0, B = 0, T = 0.1 + 0.08: S = 0.36 m.
  const SsmParams bare{
      .braking_distance_m = 0, .intrusion_distance_m = 0, .sensor_uncertainty_m = 0, .robot_uncertainty_m = 0};
  EXPECT_NEAR(protective_distance_iso(bare, 0.0).total_m, 0.36, 1e-12);
  // 1.6 m/s may not bring S below 0.5 m: T_R + T_S = 0.28 s, S(2.0) = 0.56 > 0.5, S(1.6) = 0.448 → 0.5.
  SsmParams slow = bare;
  slow.stopping_time_s = 0.18;
  EXPECT_NEAR(protective_distance_iso(slow, 0.0).total_m, 0.5, 1e-12);
  // A negative speed is a magnitude.
  EXPECT_EQ(protective_distance_iso(SsmParams{}, -0.5).total_m, protective_distance_iso(SsmParams{}, 0.5).total_m);
}

// seed 001 L2055, P08 eq. (2): S = α (v_H T_R + v_H T_S + v_R T_R) + B + C + Z_S + Z_R.
TEST(Ssm, ProtectiveDistanceEq2) {
  // α = 0.5, v_H = 1.0, v_R = 0.4: 0.5 (0.18 + 0.04) + 0.308263 = 0.418263 m.
  EXPECT_NEAR(protective_distance_adaptive(SsmParams{}, 0.5, 1.0, 0.4).total_m, 0.418263, 1e-12);
  // α = 0: the constant terms only; α = 1 with the ISO speeds: eq. (1) without the 1.6 m/s rule.
  EXPECT_NEAR(protective_distance_adaptive(SsmParams{}, 0.0, 1.0, 0.4).total_m, kConstTerms, 1e-12);
  EXPECT_NEAR(protective_distance_adaptive(SsmParams{}, 1.0, 2.0, 0.5).total_m, 0.718263, 1e-12);
  // α outside [0, 1] is clamped, NaN taken as 1 (the larger distance).
  EXPECT_EQ(protective_distance_adaptive(SsmParams{}, 3.0, 1.0, 0.4).total_m,
            protective_distance_adaptive(SsmParams{}, 1.0, 1.0, 0.4).total_m);
  EXPECT_EQ(protective_distance_adaptive(SsmParams{}, kNaN, 1.0, 0.4).total_m,
            protective_distance_adaptive(SsmParams{}, 1.0, 1.0, 0.4).total_m);
  // S grows with α, v_H and v_R.
  EXPECT_LT(protective_distance_adaptive(SsmParams{}, 0.3, 1.0, 0.4).total_m,
            protective_distance_adaptive(SsmParams{}, 0.6, 1.0, 0.4).total_m);
  // A NaN speed gives a NaN S, and k(NaN S) = 0.
  EXPECT_TRUE(std::isnan(protective_distance_adaptive(SsmParams{}, 1.0, kNaN, 0.4).total_m));
}

// ---- k(d) ---------------------------------------------------------------------------------------------------------

TEST(Ssm, SpeedFactorValues) {
  const double S = 0.5, Sw = 1.0;
  for (const SpeedBlend b : {SpeedBlend::kCubic, SpeedBlend::kQuintic}) {
    EXPECT_EQ(speed_factor(0.3, S, Sw, b), 0.0);
    EXPECT_EQ(speed_factor(0.5, S, Sw, b), 0.0);  // d = S: stop (seed 001 L2051)
    EXPECT_EQ(speed_factor(1.0, S, Sw, b), 1.0);
    EXPECT_EQ(speed_factor(2.0, S, Sw, b), 1.0);
    EXPECT_NEAR(speed_factor(0.75, S, Sw, b), 0.5, 1e-15);  // both blends are symmetric about the middle
    EXPECT_EQ(speed_factor(kNaN, S, Sw, b), 0.0);
    EXPECT_EQ(speed_factor(0.7, kNaN, Sw, b), 0.0);
    EXPECT_EQ(speed_factor(0.7, S, kNaN, b), 0.0);
    EXPECT_EQ(speed_factor(0.7, kInf, kInf, b), 0.0);
    EXPECT_EQ(speed_factor(kInf, S, Sw, b), 1.0);
    EXPECT_EQ(speed_factor(-kInf, S, Sw, b), 0.0);
  }
  // x = 0.25: cubic 3/16 − 2/64 = 0.15625; quintic 10/64 − 15/256 + 6/1024 = 0.103515625.
  EXPECT_NEAR(speed_factor(0.625, S, Sw, SpeedBlend::kCubic), 0.15625, 1e-15);
  EXPECT_NEAR(speed_factor(0.625, S, Sw, SpeedBlend::kQuintic), 0.103515625, 1e-15);
  // S_w ≤ S: a step at S.
  EXPECT_EQ(speed_factor(0.51, S, S), 1.0);
  EXPECT_EQ(speed_factor(0.5, S, S), 0.0);
}

// C¹ at S and at νS (values and slopes meet), the slope is the derivative of k, and k never decreases with d.
TEST(Ssm, SpeedFactorIsC1WithTheStatedSlope) {
  const double S = 0.646263, Sw = 2.0 * S;  // eq. (1)'s S with Table 3, ν = 2
  for (const SpeedBlend b : {SpeedBlend::kCubic, SpeedBlend::kQuintic}) {
    const double e = 1e-7;
    EXPECT_NEAR(speed_factor(S + e, S, Sw, b), 0.0, 1e-12);
    EXPECT_NEAR(speed_factor(Sw - e, S, Sw, b), 1.0, 1e-12);
    EXPECT_NEAR(speed_factor_slope(S + e, S, Sw, b), 0.0, 1e-5);
    EXPECT_NEAR(speed_factor_slope(Sw - e, S, Sw, b), 0.0, 1e-5);
    double prev = -1.0, max_slope = 0.0;
    for (int i = 0; i <= 4000; ++i) {
      const double d = S - 0.1 + (Sw - S + 0.2) * i / 4000.0;
      const double k = speed_factor(d, S, Sw, b);
      EXPECT_GE(k, prev);
      prev = k;
      const double h = 1e-6;
      const double fd = (speed_factor(d + h, S, Sw, b) - speed_factor(d - h, S, Sw, b)) / (2 * h);
      EXPECT_NEAR(speed_factor_slope(d, S, Sw, b), fd, 1e-5) << d;
      max_slope = std::max(max_slope, speed_factor_slope(d, S, Sw, b));
    }
    // The steepest slope, at the middle: 1.5/(S_w − S) (cubic) and 1.875/(S_w − S) (quintic).
    EXPECT_NEAR(max_slope * (Sw - S), b == SpeedBlend::kCubic ? 1.5 : 1.875, 1e-4);
  }
}

TEST(Ssm, MultiRobotPolicies) {
  const double k[3] = {0.8, 0.3, 0.6}, d[3] = {0.9, 1.4, 0.7};
  double out[3];
  EXPECT_EQ(apply_policy(MultiRobotPolicy::kPerRobot, k, d, out), -1);
  EXPECT_EQ(out[0], 0.8);
  EXPECT_EQ(out[1], 0.3);
  EXPECT_EQ(apply_policy(MultiRobotPolicy::kSharedMinimum, k, d, out), 1);  // the smallest k
  for (double o : out) EXPECT_EQ(o, 0.3);
  EXPECT_EQ(apply_policy(MultiRobotPolicy::kSharedClosest, k, d, out), 2);  // robot 2 is closest (0.7 m)
  for (double o : out) EXPECT_EQ(o, 0.6);
  // A robot inside its own S (k = 0) stops the team under either shared policy.
  const double k2[3] = {0.8, 0.0, 0.6};
  EXPECT_EQ(apply_policy(MultiRobotPolicy::kSharedClosest, k2, d, out), 1);
  for (double o : out) EXPECT_EQ(o, 0.0);
  // A robot with bad input (d NaN, k 0).
  const double k3[2] = {1.0, 0.0}, d3[2] = {2.0, kNaN};
  double out2[2];
  apply_policy(MultiRobotPolicy::kSharedClosest, k3, d3, out2);
  EXPECT_EQ(out2[0], 0.0);
}

// ---- spheres ------------------------------------------------------------------------------------------------------

// Capsule dummy frames: at random postures every point of every collision capsule of links 1 … n lies inside some
// sphere, and so does the 0.05 m ball around every frame origin (seed 001 L822).
TEST(Ssm, RobotSpheresCoverTheCapsulesAndFrames) {
  for (const char* name : {"sia5f", "panda", "lwr4"}) {
    const robot::RobotModel m = *robot::builtin_robot(name);
    auto spheres = build_robot_spheres(m);
    ASSERT_TRUE(spheres.ok()) << spheres.error().message;
    WorldSpheres w(*spheres);
    RecordProperty(std::string(name) + "_spheres", std::to_string(w.size()));
    Rng rng(3);
    robot::KinematicsData kd;
    for (int n = 0; n < 20; ++n) {
      robot::forward_kinematics(m, random_q(m, rng), kd);
      w.update(kd);
      const auto covered = [&](const Vec3& p, double margin) {
        for (int j = 0; j < w.size(); ++j)
          if ((p - w.centre(j)).norm() + margin <= w.r()[j] + 1e-9) return true;
        return false;
      };
      for (int k = 1; k <= m.dof(); ++k) {
        const Iso3& T = kd.world_T_link[std::size_t(k)];
        EXPECT_TRUE(covered(T.translation(), 0.05)) << name << " frame " << k;
        for (const robot::CollisionShape& c : m.link(k).collision)
          for (int i = 0; i < 30; ++i) {
            // A random point of the capsule: on its axis, then out by up to its radius.
            const Vec3 axis = T * (c.p0 + (c.p1 - c.p0) * rng.uniform());
            Vec3 dir(rng.normal(), rng.normal(), rng.normal());
            dir.normalize();
            EXPECT_TRUE(covered(axis + dir * (c.radius * std::cbrt(rng.uniform())), 0.0)) << name << " link " << k;
          }
      }
      EXPECT_TRUE(covered(kd.world_T_tool.translation(), 0.05)) << name << " tool";
    }
  }
}

// The seed's literal chain (dummy frames between consecutive frame origins): at every posture the dummies stay on the
// segments between the frame origins — the rule that picks each segment's link holds for URDF (sia5f), standard DH
// (lwr4) and modified DH (panda) models.
TEST(Ssm, ChainDummyFramesFollowTheChain) {
  for (const char* name : {"sia5f", "lwr4", "panda"}) {
    const robot::RobotModel m = *robot::builtin_robot(name);
    auto spheres = build_robot_spheres(m, {.dummies = DummyFrames::kChain});
    ASSERT_TRUE(spheres.ok());
    WorldSpheres w(*spheres);
    Rng rng(5);
    robot::KinematicsData kd;
    for (int n = 0; n < 20; ++n) {
      robot::forward_kinematics(m, random_q(m, rng), kd);
      w.update(kd);
      std::vector<Vec3> o;
      for (int k = 0; k <= m.dof(); ++k) o.push_back(kd.world_T_link[std::size_t(k)].translation());
      o.push_back(kd.world_T_tool.translation());
      for (int j = 0; j < w.size(); ++j) {
        double best = kInf;
        for (std::size_t s = 0; s + 1 < o.size(); ++s) {
          const Vec3 ab = o[s + 1] - o[s];
          const double t =
              ab.squaredNorm() > 0 ? std::clamp((w.centre(j) - o[s]).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
          best = std::min(best, (w.centre(j) - (o[s] + t * ab)).norm());
        }
        EXPECT_LT(best, 1e-9) << name << " sphere " << j;
        EXPECT_EQ(w.r()[j], 0.05);
      }
    }
  }
}

TEST(Ssm, SphereBuilderRefusesBadParameters) {
  const robot::RobotModel m = *robot::builtin_robot("sia5f");
  EXPECT_FALSE(build_robot_spheres(m, {.spacing_m = 0.0}).ok());
  EXPECT_FALSE(build_robot_spheres(m, {.frame_radius_m = kNaN}).ok());
  EXPECT_FALSE(build_robot_spheres(m, {.spacing_m = 1e-4}).ok());  // too many spheres
  const auto frames = build_robot_spheres(m, {.dummies = DummyFrames::kNone, .tool_frame = false});
  ASSERT_TRUE(frames.ok());
  // Seven frames, of which S and L (joints 1, 2) and R and B (5, 6) coincide at every posture: five spheres.
  EXPECT_EQ(frames->size(), 5u);
}

// ---- eq. (8) ------------------------------------------------------------------------------------------------------

TEST(Ssm, ClosestPairHandComputed) {
  WorldSpheres w({RobotSphere{1, Vec3::Zero(), 0.1}, RobotSphere{1, Vec3::Zero(), 0.05}});
  const Vec3 centres[2] = {Vec3(0, 0, 0), Vec3(2, 0, 0)};
  w.set_world(centres);
  const std::vector<Vec3> pts = {Vec3(1, 0, 0), Vec3(0, 0.5, 0), Vec3(2.3, 0.4, 0)};
  ClosestPair cp;
  closest_pair(pts, w, cp);
  // Sphere 0: 0.5 − 0.1 = 0.4 (point 1); sphere 1: 1 − 0.05 = 0.95 (point 0) or 0.5 − 0.05 = 0.45 (point 2).
  EXPECT_TRUE(cp.found);
  EXPECT_TRUE(cp.all_finite);
  EXPECT_NEAR(cp.distance_m, 0.4, 1e-15);
  EXPECT_EQ(cp.point, 1);
  EXPECT_EQ(cp.sphere, 0);
  EXPECT_TRUE(cp.robot_point.isApprox(Vec3(0, 0.1, 0)));
  EXPECT_TRUE(cp.human_point.isApprox(Vec3(0, 0.5, 0)));
  // P_H inside a sphere: negative d, P_R on the surface towards P_H.
  const std::vector<Vec3> inside = {Vec3(0.02, 0, 0)};
  closest_pair(inside, w, cp);
  EXPECT_NEAR(cp.distance_m, -0.08, 1e-15);
  EXPECT_TRUE(cp.robot_point.isApprox(Vec3(0.1, 0, 0)));
  // Empty cloud: nothing found; a NaN point: flagged.
  closest_pair({}, w, cp);
  EXPECT_FALSE(cp.found);
  const std::vector<Vec3> with_nan = {Vec3(1, 0, 0), Vec3(kNaN, 0, 0), Vec3(0, kInf, 0)};
  closest_pair(with_nan, w, cp);
  EXPECT_FALSE(cp.all_finite);
  const std::vector<Vec3> all_nan = {Vec3(kNaN, 0, 0)};
  closest_pair(all_nan, w, cp);
  EXPECT_FALSE(cp.all_finite);
}

// Random scenes: the SIA5F at random postures against random clouds near it; the kernel equals the definition
// (the same distance to the last bit, the same pair).
TEST(Ssm, ClosestPairMatchesTheDefinitionOnRandomScenes) {
  const robot::RobotModel m = *robot::builtin_robot("sia5f");
  WorldSpheres w(*build_robot_spheres(m));
  Rng rng(17);
  robot::KinematicsData kd;
  for (int n = 0; n < 200; ++n) {
    robot::forward_kinematics(m, random_q(m, rng), kd);
    w.update(kd);
    std::vector<Vec3> pts(std::size_t(1 + rng.uniform_int(0, 3000)));
    const Vec3 centre(rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5), rng.uniform(0.0, 2.0));
    for (Vec3& p : pts) p = centre + Vec3(rng.normal(0, 0.3), rng.normal(0, 0.3), rng.normal(0, 0.5));
    ClosestPair a, b;
    closest_pair(pts, w, a);
    closest_pair_reference(pts, w, b);
    ASSERT_EQ(a.distance_m, b.distance_m) << n;
    EXPECT_EQ(a.point, b.point);
    EXPECT_EQ(a.sphere, b.sphere);
    EXPECT_TRUE(a.robot_point.isApprox(b.robot_point, 1e-15));
    // P_R is on the sphere and |P_H − P_R| = d when P_H is outside.
    if (a.distance_m > 0) {
      EXPECT_NEAR((a.human_point - a.robot_point).norm(), a.distance_m, 1e-12);
    }
  }
}

// ---- eqs. (12)–(14) -----------------------------------------------------------------------------------------------

TEST(Ssm, RobotPointVelocityIsTheJacobianTimesQdot) {
  const robot::RobotModel m = *robot::builtin_robot("sia5f");
  Rng rng(23);
  robot::KinematicsData kd, kp, km;
  for (int n = 0; n < 50; ++n) {
    const JointVector q = random_q(m, rng);
    JointVector dq(m.dof());
    for (int j = 0; j < m.dof(); ++j) dq[j] = rng.uniform(-1, 1);
    const int link = int(rng.uniform_int(1, m.dof()));
    const Vec3 local(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1));
    robot::forward_kinematics(m, q, kd);
    const Vec3 v = robot_point_velocity(m, kd, link, kd.world_T_link[std::size_t(link)] * local, dq);
    const double h = 1e-6;
    robot::forward_kinematics(m, JointVector(q + h * dq), kp);
    robot::forward_kinematics(m, JointVector(q - h * dq), km);
    const Vec3 fd = (kp.world_T_link[std::size_t(link)] * local - km.world_T_link[std::size_t(link)] * local) / (2 * h);
    EXPECT_NEAR((v - fd).norm(), 0.0, 1e-7);
  }
}

TEST(Ssm, DirectedSpeedsHandComputed) {
  // P_H at (1, 0, 0) approaching at 1 m/s (and sideways 0.5), the robot point at 0 moving (0.2, 0, 0.3) m/s.
  const PairSpeeds s = pair_speeds(Vec3(1, 0, 0), Vec3(-1, 0.5, 0), Vec3::Zero(), Vec3(0.2, 0, 0.3));
  EXPECT_TRUE(s.direction.isApprox(Vec3(1, 0, 0)));
  EXPECT_NEAR(s.human_m_per_s, 1.0, 1e-15);   // eq. (13)
  EXPECT_NEAR(s.robot_m_per_s, 0.2, 1e-15);   // eq. (14)
  EXPECT_NEAR(s.ddot_m_per_s, -1.2, 1e-15);   // both close the gap
  EXPECT_NEAR(s.dot_m2_per_s2, -0.2, 1e-15);  // ṗ_R · ṗ_H
  // Receding: the magnitudes are the same (|·| of eqs. (13)–(14)); ḋ carries the sign.
  const PairSpeeds r = pair_speeds(Vec3(1, 0, 0), Vec3(1, 0.5, 0), Vec3::Zero(), Vec3(-0.2, 0, 0.3));
  EXPECT_NEAR(r.human_m_per_s, 1.0, 1e-15);
  EXPECT_NEAR(r.robot_m_per_s, 0.2, 1e-15);
  EXPECT_NEAR(r.ddot_m_per_s, 1.2, 1e-15);
  // ḋ is the derivative of the distance between the moving points.
  const Vec3 ph(0.3, -0.7, 0.4), vh(0.2, 0.9, -0.1), pr(-0.2, 0.1, 0.5), vr(0.5, -0.3, 0.2);
  const double h = 1e-6;
  const double fd = (((ph + h * vh) - (pr + h * vr)).norm() - ((ph - h * vh) - (pr - h * vr)).norm()) / (2 * h);
  EXPECT_NEAR(pair_speeds(ph, vh, pr, vr).ddot_m_per_s, fd, 1e-8);
  // Coincident points: the worst case.
  const PairSpeeds c = pair_speeds(Vec3::Zero(), Vec3(0, 0.6, 0.8), Vec3::Zero(), Vec3(0.3, 0, 0.4));
  EXPECT_NEAR(c.human_m_per_s, 1.0, 1e-15);
  EXPECT_NEAR(c.robot_m_per_s, 0.5, 1e-15);
  EXPECT_NEAR(c.ddot_m_per_s, -1.5, 1e-15);
}

// ---- the monitor --------------------------------------------------------------------------------------------------

namespace {

SsmMonitor::Input slider_input(double q, double dq, std::span<const Vec3> pts, bool estimate, const Vec3& v_h) {
  SsmMonitor::Input in;
  in.robots[0].q = jv({q});
  in.robots[0].dq = jv({dq});
  in.points = pts;
  if (estimate) {
    in.robots[0].human.valid = true;
    in.robots[0].human.position_m = pts[0];
    in.robots[0].human.velocity_m_per_s = v_h;
  }
  return in;
}

}  // namespace

// The slider at q = 0 moving +x at 0.5 m/s, its 0.05 m sphere at the origin, one human point at x = 0.9 coming at
// 1 m/s: d = 0.85, ṗ_R = (0.5, 0, 0), v_H = 1, v_R = 0.5, ḋ = −1.5 (approaching: α = 1), S = 1·0.18 + 0.5·0.1 +
// 0.308263 = 0.538263 m (seed 001 L2055 with Table 3), νS = 1.076526 m, k = 3x² − 2x³ at x = (0.85 − S)/S.
TEST(SsmMonitor, HandComputedApproach) {
  for (const FuzzyRuleBase rb : {FuzzyRuleBase::kP03, FuzzyRuleBase::kP08}) {
    SsmMonitor m = make_monitor(with_rules(rb));
    const std::vector<Vec3> pts = {Vec3(0.9, 0, 0)};
    SsmMonitor::Output out;
    EXPECT_EQ(m.step(slider_input(0.0, 0.5, pts, true, Vec3(-1, 0, 0)), out), SsmStatus::kSlowed);
    const auto& r = out.robots[0];
    EXPECT_NEAR(r.pair.distance_m, 0.85, 1e-15);
    EXPECT_TRUE(r.robot_velocity.isApprox(Vec3(0.5, 0, 0)));
    EXPECT_NEAR(r.speeds.human_m_per_s, 1.0, 1e-15);
    EXPECT_NEAR(r.speeds.robot_m_per_s, 0.5, 1e-15);
    EXPECT_NEAR(r.speeds.ddot_m_per_s, -1.5, 1e-15);
    EXPECT_NEAR(r.alpha, 1.0, 1e-12);
    const double S = 0.538263;
    EXPECT_NEAR(r.protective.total_m, S, 1e-12);
    EXPECT_NEAR(r.warning_distance_m, 2 * S, 1e-12);
    const double x = (0.85 - S) / S;
    EXPECT_NEAR(r.own_speed_factor, x * x * (3 - 2 * x), 1e-12);
    EXPECT_EQ(r.speed_factor, r.own_speed_factor);
    EXPECT_NEAR(r.protective_iso_m, 0.646263, 1e-12);  // eq. (1) at v_R = ‖ṗ_R‖ = 0.5 m/s
    EXPECT_EQ(r.reason, SsmReason::kProtectiveDistance);
    // Closer than S: stop.
    const std::vector<Vec3> near = {Vec3(0.55, 0, 0)};
    EXPECT_EQ(m.step(slider_input(0.0, 0.5, near, true, Vec3(-1, 0, 0)), out), SsmStatus::kStopped);
    EXPECT_EQ(out.robots[0].speed_factor, 0.0);
    // Far: clear.
    const std::vector<Vec3> far = {Vec3(1.2, 0, 0)};
    EXPECT_EQ(m.step(slider_input(0.0, 0.5, far, true, Vec3(-1, 0, 0)), out), SsmStatus::kClear);
    EXPECT_EQ(out.robots[0].speed_factor, 1.0);
  }
}

// Receding with opposite directions (robot −x at 0.5 m/s, human +x at 1 m/s): ḋ = 1.5, ṗ_R·ṗ_H = −0.5. P03: rule 2
// alone, α = 0 and S = 0.308263 m; P08 with a body point: rules 2 and 4, α = 0.5, S = 0.5·0.23 + 0.308263.
TEST(SsmMonitor, RecedingShrinksTheProtectiveDistance) {
  const std::vector<Vec3> pts = {Vec3(0.9, 0, 0)};
  SsmMonitor::Output out;
  SsmMonitor p03 = make_monitor(with_rules(FuzzyRuleBase::kP03));
  p03.step(slider_input(0.0, -0.5, pts, true, Vec3(1, 0, 0)), out);
  EXPECT_NEAR(out.robots[0].speeds.ddot_m_per_s, 1.5, 1e-15);
  EXPECT_NEAR(out.robots[0].speeds.dot_m2_per_s2, -0.5, 1e-15);
  EXPECT_NEAR(out.robots[0].alpha, 0.0, 1e-12);
  EXPECT_NEAR(out.robots[0].protective.total_m, kConstTerms, 1e-12);
  EXPECT_EQ(out.robots[0].speed_factor, 1.0);  // 0.85 > 2 · 0.308263
  SsmMonitor p08 = make_monitor({});
  p08.step(slider_input(0.0, -0.5, pts, true, Vec3(1, 0, 0)), out);
  EXPECT_NEAR(out.robots[0].alpha, 0.5, 1e-12);
  EXPECT_NEAR(out.robots[0].protective.total_m, 0.5 * 0.23 + kConstTerms, 1e-12);
  // The same with a 28 °C point (a held notepad, seed 001 L2357): rules 2 and 5, α = 0.
  const std::vector<double> cold = {28.0};
  SsmMonitor::Input in = slider_input(0.0, -0.5, pts, true, Vec3(1, 0, 0));
  in.temperatures_C = cold;
  p08.step(in, out);
  EXPECT_NEAR(out.robots[0].alpha, 0.0, 1e-12);
}

// Without a tracker estimate: the standard's 2.0 m/s and α = 1; with adaptive = false: eq. (1) at the rated speed.
TEST(SsmMonitor, FallbacksToTheStandard) {
  const std::vector<Vec3> pts = {Vec3(0.9, 0, 0)};
  SsmMonitor::Output out;
  SsmMonitor m = make_monitor({});
  m.step(slider_input(0.0, 0.5, pts, false, Vec3::Zero()), out);
  EXPECT_EQ(out.robots[0].alpha, 1.0);
  EXPECT_NEAR(out.robots[0].protective.total_m, 2.0 * 0.18 + 0.5 * 0.1 + kConstTerms, 1e-12);
  SsmMonitorParams constant;
  constant.adaptive = false;
  SsmMonitor c = make_monitor(constant);
  SsmMonitor::Input in = slider_input(0.0, 0.5, pts, true, Vec3(1, 0, 0));
  in.robots[0].rated_speed_m_per_s = 1.0;
  c.step(in, out);
  // 2.0·0.18 + 1.0·0.1 + 0.308263 = 0.768263 > 0.5 → 1.6·0.18 + 0.1 + 0.308263 = 0.696263 m.
  EXPECT_NEAR(out.robots[0].protective.total_m, 0.696263, 1e-12);
  EXPECT_NEAR(out.robots[0].protective_iso_m, 0.696263, 1e-12);
}

TEST(SsmMonitor, BadInputStopsWithAReason) {
  SsmMonitor m = make_monitor({});
  const std::vector<Vec3> pts = {Vec3(3.0, 0, 0), Vec3(4.0, 0, 0)};
  SsmMonitor::Output out;
  const auto expect_stop = [&](const SsmMonitor::Input& in, SsmReason why) {
    EXPECT_EQ(m.step(in, out), SsmStatus::kStopped) << to_string(why);
    EXPECT_EQ(out.robots[0].speed_factor, 0.0);
    EXPECT_EQ(out.robots[0].reason, why) << to_string(out.robots[0].reason);
    EXPECT_EQ(out.reason, why);
  };
  SsmMonitor::Input ok = slider_input(0.0, 0.1, pts, true, Vec3::Zero());
  EXPECT_EQ(m.step(ok, out), SsmStatus::kClear);
  // A NaN or infinite point anywhere in the cloud.
  std::vector<Vec3> bad_pts = pts;
  bad_pts[1].y() = kNaN;
  SsmMonitor::Input in = ok;
  in.points = bad_pts;
  expect_stop(in, SsmReason::kNonFinitePoints);
  bad_pts[1].y() = kInf;
  expect_stop(in, SsmReason::kNonFinitePoints);
  // Robot joints.
  in = ok;
  in.robots[0].q[0] = kNaN;
  expect_stop(in, SsmReason::kNonFiniteRobot);
  in = ok;
  in.robots[0].dq[0] = -kInf;
  expect_stop(in, SsmReason::kNonFiniteRobot);
  in = ok;
  in.robots[0].rated_speed_m_per_s = kNaN;
  expect_stop(in, SsmReason::kNonFiniteRobot);
  in = ok;
  in.robots[0].q = jv({0.0, 1.0});
  expect_stop(in, SsmReason::kRobotInputInvalid);
  in = ok;
  in.robots[0].valid = false;
  expect_stop(in, SsmReason::kRobotInputInvalid);
  // The human estimate.
  in = ok;
  in.robots[0].human.velocity_m_per_s.x() = kNaN;
  expect_stop(in, SsmReason::kNonFiniteEstimate);
  // Temperatures: NaN at P_H (the first point is the closest), of the wrong count, NaN elsewhere (not read).
  const std::vector<double> t_bad = {kNaN, 30.0}, t_short = {30.0}, t_other = {36.0, kNaN};
  in = ok;
  in.temperatures_C = t_bad;
  expect_stop(in, SsmReason::kNonFiniteTemperature);
  in.temperatures_C = t_short;
  expect_stop(in, SsmReason::kBadInput);
  in.temperatures_C = t_other;
  EXPECT_EQ(m.step(in, out), SsmStatus::kClear);
  // Time: NaN, and a stale cloud (older than 0.1 s).
  in = ok;
  in.time_s = kNaN;
  expect_stop(in, SsmReason::kBadInput);
  in = ok;
  in.time_s = 1.0;
  in.points_stamp_s = 0.85;
  expect_stop(in, SsmReason::kStalePoints);
  // Nobody there: full speed.
  in = ok;
  in.points = {};
  EXPECT_EQ(m.step(in, out), SsmStatus::kClear);
  EXPECT_EQ(out.robots[0].reason, SsmReason::kNoHuman);
  EXPECT_EQ(out.robots[0].speed_factor, 1.0);
  // The P03 rule base does not read temperatures.
  SsmMonitor p03 = make_monitor(with_rules(FuzzyRuleBase::kP03));
  in = ok;
  in.temperatures_C = t_bad;
  EXPECT_EQ(p03.step(in, out), SsmStatus::kClear);
}

// Two sliders (bases at x = 0 and x = −3) and one human point near the first: per robot, the far one runs at 1;
// shared (smallest k), both run at the near one's k; a bad reading on one robot stops both under a shared policy.
TEST(SsmMonitor, SeveralRobots) {
  const std::vector<Vec3> pts = {Vec3(0.9, 0, 0)};
  SsmMonitor::Input in = slider_input(0.0, 0.5, pts, true, Vec3(-1, 0, 0));
  in.robots[1].q = jv({0.0});
  in.robots[1].dq = jv({0.0});
  in.robots[1].human = in.robots[0].human;
  SsmMonitor::Output out;
  SsmMonitor per = make_monitor({}, 2);
  per.step(in, out);
  const double k0 = out.robots[0].speed_factor;
  EXPECT_GT(k0, 0.0);
  EXPECT_LT(k0, 1.0);
  EXPECT_EQ(out.robots[1].speed_factor, 1.0);
  EXPECT_EQ(out.shared_from, -1);
  for (const MultiRobotPolicy pol : {MultiRobotPolicy::kSharedMinimum, MultiRobotPolicy::kSharedClosest}) {
    SsmMonitorParams sp;
    sp.policy = pol;
    SsmMonitor shared = make_monitor(sp, 2);
    shared.step(in, out);
    EXPECT_EQ(out.robots[0].speed_factor, k0) << to_string(pol);
    EXPECT_EQ(out.robots[1].speed_factor, k0);
    EXPECT_EQ(out.robots[1].own_speed_factor, 1.0);
    EXPECT_EQ(out.robots[1].reason, SsmReason::kSharedFactor);
    EXPECT_EQ(out.shared_from, 0);
    SsmMonitor::Input bad = in;
    bad.robots[1].q[0] = kNaN;
    shared.step(bad, out);
    EXPECT_EQ(out.robots[0].speed_factor, 0.0);
    EXPECT_EQ(out.robots[1].reason, SsmReason::kNonFiniteRobot);
  }
}

TEST(SsmMonitor, CreateRefusesBadRobots) {
  EXPECT_FALSE(SsmMonitor::create({}, {}).ok());
  std::vector<SsmRobot> no_spheres = {{slider(), {}}};
  EXPECT_FALSE(SsmMonitor::create({}, std::move(no_spheres)).ok());
  std::vector<SsmRobot> bad_link = {{slider(), {RobotSphere{2, Vec3::Zero(), 0.05}}}};
  EXPECT_FALSE(SsmMonitor::create({}, std::move(bad_link)).ok());
  std::vector<SsmRobot> ok = {slider_robot()};
  SsmMonitorParams zero_age;
  zero_age.max_points_age_s = 0.0;
  EXPECT_FALSE(SsmMonitor::create(zero_age, std::move(ok)).ok());
}

// ---- time scaling, eqs. (15)–(20) ---------------------------------------------------------------------------------

namespace {

// A 3-joint task through four points with velocities and accelerations (seed 001 L2259: positions, velocities,
// accelerations and times).
QuinticPath task() {
  std::vector<QuinticPath::Waypoint> w = {
      {0.0, jv({0.0, 0.0, 0.0}), jv({0, 0, 0}), jv({0, 0, 0})},
      {1.0, jv({0.5, -0.3, 0.2}), jv({0.6, -0.2, 0.1}), jv({0.1, 0.0, -0.2})},
      {2.5, jv({1.0, 0.4, -0.3}), jv({0.2, 0.5, -0.4}), jv({-0.3, 0.1, 0.0})},
      {3.5, jv({1.2, 0.5, 0.0}), jv({0, 0, 0}), jv({0, 0, 0})},
  };
  return *QuinticPath::create(w);
}

}  // namespace

TEST(TimeScaling, QuinticPathMatchesItsWaypoints) {
  const QuinticPath p = task();
  JointVector q, dq, ddq;
  p.eval(1.0, q, dq, ddq);
  EXPECT_TRUE(q.isApprox(jv({0.5, -0.3, 0.2})));
  EXPECT_TRUE(dq.isApprox(jv({0.6, -0.2, 0.1})));
  EXPECT_TRUE(ddq.isApprox(jv({0.1, 0.0, -0.2}), 1e-9));
  // Continuous position, velocity and acceleration across a waypoint.
  JointVector q2, dq2, ddq2;
  p.eval(2.5 - 1e-9, q, dq, ddq);
  p.eval(2.5 + 1e-9, q2, dq2, ddq2);
  EXPECT_LT((q - q2).norm(), 1e-8);
  EXPECT_LT((dq - dq2).norm(), 1e-7);
  EXPECT_LT((ddq - ddq2).norm(), 1e-6);
  p.eval(3.5, q, dq, ddq);
  EXPECT_TRUE(q.isApprox(jv({1.2, 0.5, 0.0})));
  p.eval(9.0, q, dq, ddq);  // after the end: the last point, at rest
  EXPECT_TRUE(q.isApprox(jv({1.2, 0.5, 0.0})));
  EXPECT_EQ(dq.norm(), 0.0);
  // p4 is the derivative of p5.
  for (double t = 0.05; t < 3.5; t += 0.1) {
    JointVector a, b, x;
    p.eval(t + 1e-6, a, x, x);
    p.eval(t - 1e-6, b, x, x);
    p.eval(t, q, dq, ddq);
    EXPECT_LT(((a - b) / 2e-6 - dq).norm(), 1e-7);
  }
  const auto at = [](double t, const JointVector& q) {
    return QuinticPath::Waypoint{t, q, JointVector(), JointVector()};
  };
  EXPECT_FALSE(QuinticPath::create({at(0.0, jv({0.0}))}).ok());
  EXPECT_FALSE(QuinticPath::create({at(0.0, jv({0.0})), at(0.0, jv({1.0}))}).ok());
  EXPECT_FALSE(QuinticPath::create({at(0.0, jv({0.0})), at(1.0, jv({1.0, 2.0}))}).ok());
  EXPECT_TRUE(QuinticPath::create({at(0.0, jv({0.0})), at(1.0, jv({1.0}))}).ok());  // rest to rest
}

// k = 1 (no limits) reproduces the planned trajectory sample for sample; a constant k = 0.5 stretches its duration
// by 1/k; the samples of any k sequence lie on the unscaled path (checked against a dense sampling of p5, not
// against the scaler's own τ) and q̇_h = p4(τ_h) k_h (eq. (20)).
TEST(TimeScaling, TheScaledTrajectoryKeepsThePath) {
  const QuinticPath path = task();
  const double Tc = 0.02;
  const TimeScalingParams free{.control_period_s = Tc, .max_k_rise_per_s = kInf, .max_k_fall_per_s = kInf};
  PathTimeScaler s(path, free);
  PathTimeScaler::Output o;
  JointVector q, dq, ddq;
  for (int h = 0; h * Tc <= 3.5; ++h) {
    s.step(1.0, o);
    path.eval(h * Tc, q, dq, ddq);
    ASSERT_LT((o.q - q).norm(), 1e-12) << h;
    ASSERT_LT((o.dq - dq).norm(), 1e-12);
  }
  int steps = 0;
  s.reset(0.0, 0.5);
  do {
    s.step(0.5, o);
    ++steps;
  } while (o.reason != TimeScalingReason::kFinished);
  EXPECT_NEAR(steps, 351, 1);  // τ advances 0.01 s per step: 350 steps to 3.5 s (+1 for the end sample, ±1 rounding)

  // A dense sampling of the unscaled path (1 ms), and the largest gap between its samples.
  std::vector<JointVector> dense;
  for (int i = 0; i <= 3500; ++i) {
    path.eval(i * 1e-3, q, dq, ddq);
    dense.push_back(q);
  }
  double gap = 0;
  for (std::size_t i = 1; i < dense.size(); ++i) gap = std::max(gap, (dense[i] - dense[i - 1]).norm());
  Rng rng(31);
  PathTimeScaler r(path, TimeScalingParams{.control_period_s = Tc});
  double k = 1.0;
  for (int h = 0; h < 600; ++h) {
    if (h % 15 == 0) k = rng.uniform() < 0.3 ? 0.0 : rng.uniform();
    r.step(k, o);
    double best = kInf;
    for (const JointVector& d : dense) best = std::min(best, (o.q - d).norm());
    ASSERT_LE(best, gap) << h;
    path.eval(o.tau_s, q, dq, ddq);
    if (o.reason != TimeScalingReason::kFinished) {
      ASSERT_LT((o.dq - dq * o.k).norm(), 1e-12);
    }
  }
}

// k = 0 holds the position exactly (and the velocity is 0); τ never goes back.
TEST(TimeScaling, ZeroFactorHoldsThePosition) {
  PathTimeScaler s(task());
  PathTimeScaler::Output o;
  for (int h = 0; h < 60; ++h) s.step(1.0, o);
  double tau = o.tau_s;
  for (int h = 0; h < 40; ++h) {  // falling at 12.5 /s: k reaches 0 within 4 steps (0.08 s = T_S)
    s.step(0.0, o);
    EXPECT_GE(o.tau_s, tau);
    tau = o.tau_s;
  }
  EXPECT_EQ(o.k, 0.0);
  const JointVector held = o.q;
  for (int h = 0; h < 500; ++h) {
    s.step(0.0, o);
    ASSERT_EQ(o.q, held);
    ASSERT_EQ(o.dq.norm(), 0.0);
  }
  // NaN demand: taken as 0, falling at the fall rate, with a reason.
  PathTimeScaler n(task());
  for (int h = 0; h < 60; ++h) n.step(1.0, o);
  n.step(kNaN, o);
  EXPECT_EQ(o.reason, TimeScalingReason::kNonFiniteFactor);
  EXPECT_NEAR(o.k, 1.0 - 12.5 * 0.02, 1e-12);
}

// Continuous velocity: with the rate limits, every joint's command changes by at most T_c (max|p4| r + max|p5''|)
// per step (r the larger rate) whatever the demanded k does; without them a step in k breaks that bound. Also the
// commanded velocity is the motion's: |(q_{h+1} − q_h)/T_c − q̇_h| ≤ max|p5''| k² T_c / 2.
TEST(TimeScaling, VelocityStaysContinuousWithinTheBound) {
  const QuinticPath path = task();
  const TimeScalingParams tp;  // T_c 0.02 s, rise 2 /s, fall 12.5 /s
  JointVector V = JointVector::Zero(3), A = JointVector::Zero(3), q, dq, ddq;
  for (int i = 0; i <= 35000; ++i) {
    path.eval(i * 1e-4, q, dq, ddq);
    V = V.cwiseMax(dq.cwiseAbs());
    A = A.cwiseMax(ddq.cwiseAbs());
  }
  V *= 1.001, A *= 1.001;
  const double r = std::max(tp.max_k_rise_per_s, tp.max_k_fall_per_s), Tc = tp.control_period_s;
  const JointVector bound = Tc * (V * r + A);
  const auto worst_ratio = [&](const TimeScalingParams& p, bool check_fd) {
    PathTimeScaler s(path, p);
    PathTimeScaler::Output o, prev;
    Rng rng(41);
    double k = 1.0, worst = 0.0;
    s.step(k, prev);
    for (int h = 1; h < 800; ++h) {
      if (h % 9 == 0) k = rng.uniform() < 0.4 ? 0.0 : 1.0;  // hard steps in the demand
      s.step(k, o);
      if (o.reason == TimeScalingReason::kFinished) break;
      for (int j = 0; j < 3; ++j) {
        worst = std::max(worst, std::abs(o.dq[j] - prev.dq[j]) / bound[j]);
        if (check_fd) {
          EXPECT_LE(std::abs((o.q[j] - prev.q[j]) / Tc - prev.dq[j]), 0.5 * A[j] * prev.k * prev.k * Tc + 1e-12);
        }
      }
      prev = o;
    }
    return worst;
  };
  EXPECT_LE(worst_ratio(tp, true), 1.0);
  EXPECT_GT(worst_ratio({.max_k_rise_per_s = kInf, .max_k_fall_per_s = kInf}, false), 1.0);
  EXPECT_FALSE(validate(TimeScalingParams{.control_period_s = 0.0}));
  EXPECT_FALSE(validate(TimeScalingParams{.max_k_fall_per_s = 0.0}));
}

// ---- no allocation per cycle --------------------------------------------------------------------------------------

TEST(Ssm, PerCycleFunctionsAllocateNothing) {
  const robot::RobotModel sia = *robot::builtin_robot("sia5f");
  std::vector<SsmRobot> robots;
  robots.push_back({sia, *build_robot_spheres(sia)});
  robots.push_back({sia.with_base(Iso3(Eigen::Translation3d(1.5, 0, 0))), *build_robot_spheres(sia)});
  SsmMonitorParams mp;
  mp.policy = MultiRobotPolicy::kSharedMinimum;
  mp.fuzzy.ddot_nodes = mp.fuzzy.temp_nodes = 9;
  SsmMonitor m = *SsmMonitor::create(mp, std::move(robots));
  Rng rng(43);
  std::vector<Vec3> pts(2000);
  std::vector<double> temps(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    pts[i] = Vec3(rng.uniform(0.3, 1.0), rng.uniform(0.5, 1.0), rng.uniform(0.0, 1.8));
    temps[i] = rng.uniform(25.0, 37.0);
  }
  SsmMonitor::Input in;
  for (int r = 0; r < 2; ++r) {
    in.robots[std::size_t(r)].q = JointVector::Zero(sia.dof());
    in.robots[std::size_t(r)].dq = JointVector::Constant(sia.dof(), 0.2);
    in.robots[std::size_t(r)].human.valid = true;
  }
  in.points = pts;
  in.temperatures_C = temps;
  SsmMonitor::Output out;
  PathTimeScaler scaler(task());
  PathTimeScaler::Output so;
  double sum = 0;
  const long before = allocation_count();
  for (int n = 0; n < 300; ++n) {
    in.time_s = in.points_stamp_s = n * 0.033;
    for (int r = 0; r < 2; ++r) {
      in.robots[std::size_t(r)].q[1] = 0.5 * std::sin(0.1 * n + r);
      in.robots[std::size_t(r)].human.position_m = out.robots[std::size_t(r)].pair.human_point;
      in.robots[std::size_t(r)].human.velocity_m_per_s = Vec3(-0.3, 0.1 * std::cos(0.2 * n), 0);
    }
    if (n % 50 == 25) pts[7].x() = kNaN;  // a bad frame now and then
    if (n % 50 == 26) pts[7].x() = 0.5;
    m.step(in, out);
    scaler.step(out.min_speed_factor, so);
    sum += out.min_speed_factor + so.q.sum() + speed_factor(0.7, 0.5, 1.0) +
           protective_distance_iso(m.params().ssm, 0.3).total_m;
  }
  EXPECT_EQ(allocation_count() - before, 0);
  EXPECT_TRUE(std::isfinite(sum));
}
