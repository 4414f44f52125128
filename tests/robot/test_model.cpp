// RobotModel building and validation.
#include <gtest/gtest.h>

#include <numbers>

#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/dynamics.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/robot/robot_model.hpp"

using namespace cellmate;
using namespace cellmate::robot;

namespace {

Link link_with_mass(const std::string& name, double mass = 1.0) {
  Link l;
  l.name = name;
  l.inertial.mass = mass;
  l.inertial.inertia = Mat3::Identity() * 0.01;
  l.collision.push_back(CollisionShape::capsule(Vec3::Zero(), Vec3(0.1, 0, 0), 0.05));
  return l;
}

RobotModel::Builder planar_2r(DhConvention c = DhConvention::kStandard) {
  RobotModel::Builder b("planar2r");
  JointLimits lim{-3, 3, 2, 10};
  if (c == DhConvention::kStandard) {
    b.add_dh(c, JointType::kRevolute, {0.5, 0, 0, 0}, lim, link_with_mass("l1"));
    b.add_dh(c, JointType::kRevolute, {0.3, 0, 0, 0}, lim, link_with_mass("l2"));
  } else {
    b.add_dh(c, JointType::kRevolute, {0.0, 0, 0, 0}, lim, link_with_mass("l1"));
    b.add_dh(c, JointType::kRevolute, {0.5, 0, 0, 0}, lim, link_with_mass("l2"));
    b.tool(trans(0.3, 0, 0));
  }
  return b;
}

}  // namespace

TEST(RobotModel, BuiltinRobotsAllValidate) {
  const auto& names = builtin_robot_names();
  ASSERT_EQ(names.size(), 6u);
  const std::vector<std::pair<std::string, int>> expected{{"panda", 7},           {"gen3_lite", 6},      {"lwr4", 7},
                                                          {"m20ia_35m_slide", 7}, {"smart_six_base", 8}, {"sia5f", 7}};
  for (const auto& [name, dof] : expected) {
    const auto m = builtin_robot(name);
    ASSERT_TRUE(m.ok()) << name << ": " << m.error().message;
    EXPECT_EQ(m->dof(), dof) << name;
    EXPECT_TRUE(m->validate().ok()) << name;
    EXPECT_FALSE(m->source().empty()) << name << " must cite its data";
    // Every link with a body has a collision shape; only smart_six_base's floor (its link 0) and the
    // virtual x carriage of its planar base have none.
    for (const Link& l : m->links()) {
      if (l.name != "smart_six_floor" && l.name != "smart_six_carriage_x") {
        EXPECT_FALSE(l.collision.empty()) << name << " link " << l.name;
      }
    }
  }
  // seed 001 P09 and P01: slide first; two base prismatic joints first.
  EXPECT_EQ(builtin_robot("m20ia_35m_slide")->joint(0).type, JointType::kPrismatic);
  EXPECT_EQ(builtin_robot("smart_six_base")->joint(0).type, JointType::kPrismatic);
  EXPECT_EQ(builtin_robot("smart_six_base")->joint(1).type, JointType::kPrismatic);
}

TEST(RobotModel, UnknownBuiltinNamesTheKnownOnes) {
  const auto m = builtin_robot("ur5");
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.error().code, ErrorCode::kNotFound);
  EXPECT_NE(m.error().message.find("panda"), std::string::npos);
}

// Dereferencing a failed Result (here a misspelt name) reports the error's message, not bad_variant_access.
TEST(RobotModel, UncheckedAccessToAnUnknownBuiltinThrowsItsMessage) {
  try {
    const RobotModel m = *builtin_robot("Panda");
    FAIL() << "got a model named " << m.name();
  } catch (const ResultError& e) {
    EXPECT_EQ(e.error().code, ErrorCode::kNotFound);
    EXPECT_NE(std::string(e.what()).find("unknown robot 'Panda' (known: "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("panda"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)builtin_robot("Panda")->dof(), ResultError);
  EXPECT_EQ(builtin_robot("panda")->dof(), 7);
}

TEST(RobotModel, StandardAndModifiedDhAgreeOnAPlanarArm) {
  const RobotModel s = *planar_2r(DhConvention::kStandard).build();
  const RobotModel m = *planar_2r(DhConvention::kModified).build();
  for (double a : {0.0, 0.4, -1.2})
    for (double b : {0.0, 0.9, 2.5}) {
      JointVector q(2);
      q << a, b;
      const Iso3 ts = tool_pose(s, q), tm = tool_pose(m, q);
      // Hand-computed: x = 0.5 cos a + 0.3 cos(a + b), y likewise.
      const Vec3 p(0.5 * std::cos(a) + 0.3 * std::cos(a + b), 0.5 * std::sin(a) + 0.3 * std::sin(a + b), 0.0);
      EXPECT_LT((ts.translation() - p).norm(), 1e-15);
      EXPECT_LT((tm.translation() - p).norm(), 1e-15);
      EXPECT_LT((ts.linear() - tm.linear()).norm(), 1e-15);
    }
}

TEST(RobotModel, DhOffsetAndPrismaticJoints) {
  RobotModel::Builder b("rp");
  b.add_dh(DhConvention::kStandard, JointType::kRevolute, {0.0, 0.0, 0.0, std::numbers::pi / 2}, {-3, 3, 1, 1},
           link_with_mass("a"));
  b.add_dh(DhConvention::kStandard, JointType::kPrismatic, {0.0, 0.0, 0.1, 0.0}, {0, 1, 1, 1}, link_with_mass("b"));
  b.tool(trans(0.2, 0, 0));
  const RobotModel m = *b.build();
  JointVector q(2);
  q << 0.0, 0.4;
  // θ1 = 0 + π/2 turns the tool x offset onto world y; the slide adds d = 0.4 + 0.1 along z.
  const Iso3 t = tool_pose(m, q);
  EXPECT_LT((t.translation() - Vec3(0.0, 0.2, 0.5)).norm(), 1e-15);
  EXPECT_EQ(m.lower_limits()[1], 0.0);
  EXPECT_TRUE(m.within_limits(q));
  q[1] = 1.5;
  EXPECT_FALSE(m.within_limits(q));
  EXPECT_TRUE(m.within_limits(q, 0.6));
}

TEST(RobotModel, ValidateRefusesInconsistentModelsWithAReason) {
  auto expect_refused = [](RobotModel::Builder b, const std::string& fragment) {
    const auto r = b.build();
    ASSERT_FALSE(r.ok()) << fragment;
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidModel);
    EXPECT_NE(r.error().message.find(fragment), std::string::npos) << r.error().message;
  };
  expect_refused(RobotModel::Builder("empty"), "no joints");
  {
    auto b = planar_2r();
    Link l = link_with_mass("neg", -1.0);
    b.add_dh(DhConvention::kStandard, JointType::kRevolute, {}, {}, l);
    expect_refused(b, "negative");
  }
  {
    auto b = planar_2r();
    Link l = link_with_mass("tri");
    l.inertial.inertia = Vec3(1.0, 1.0, 3.0).asDiagonal();  // Ixx + Iyy < Izz: no real body
    b.add_dh(DhConvention::kStandard, JointType::kRevolute, {}, {}, l);
    expect_refused(b, "triangle");
  }
  {
    auto b = planar_2r();
    b.add_dh(DhConvention::kStandard, JointType::kRevolute, {}, {1.0, -1.0, 1, 1}, link_with_mass("lim"));
    expect_refused(b, "lower limit above upper");
  }
  {
    auto b = planar_2r();
    b.add_dh(DhConvention::kStandard, JointType::kRevolute, {}, {-1, 1, 0.0, 1}, link_with_mass("vel"));
    expect_refused(b, "velocity limit");
  }
  {
    auto b = planar_2r();
    b.add_dh(DhConvention::kStandard, JointType::kRevolute, {}, {}, link_with_mass("l1"));
    expect_refused(b, "two links named 'l1'");
  }
  {
    auto b = planar_2r();
    Joint j;
    j.name = "bad_axis";
    j.axis = Vec3(1, 1, 0);
    b.add_joint(j, link_with_mass("x"));
    expect_refused(b, "unit vector");
  }
  {
    auto b = planar_2r();
    Iso3 t = Iso3::Identity();
    t.linear()(0, 0) = 2.0;
    b.tool(t);
    expect_refused(b, "tool pose");
  }
  {
    auto b = planar_2r();
    b.add_dh(DhConvention::kStandard, JointType::kRevolute, {std::nan(""), 0, 0, 0}, {}, link_with_mass("nan"));
    expect_refused(b, "rigid");
  }
  {
    auto b = planar_2r();
    Link l = link_with_mass("r0");
    l.collision.push_back(CollisionShape::sphere(Vec3::Zero(), 0.0));
    b.add_dh(DhConvention::kStandard, JointType::kRevolute, {}, {}, l);
    expect_refused(b, "collision shape");
  }
  {
    RobotModel::Builder b("many");
    for (int i = 0; i <= kMaxDof; ++i)
      b.add_dh(DhConvention::kStandard, JointType::kRevolute, {}, {},
               link_with_mass(std::string("m").append(std::to_string(i))));
    expect_refused(b, "at most");
  }
}

TEST(RobotModel, WithBaseMovesTheWholeRobot) {
  const RobotModel m = *planar_2r().build();
  const Iso3 base = trans(1, 2, 3) * rot_z(0.5);
  const RobotModel moved = m.with_base(base);
  JointVector q(2);
  q << 0.3, -0.2;
  EXPECT_TRUE(tool_pose(moved, q).isApprox(base * tool_pose(m, q), 1e-14));
}

namespace cellmate::robot {
namespace {

// A payload on the flange adds exactly the holding torque of its weight at its centre of mass: −J_p(c)ᵀ m g.
TEST(RobotModel, PayloadAddsItsWeightAtItsCentreOfMass) {
  const RobotModel panda = *builtin_robot("panda");
  Inertial p;
  p.mass = 0.73;
  p.com = Vec3(0.01, -0.02, 0.06);
  p.inertia = Vec3(1e-3, 2e-3, 1.5e-3).asDiagonal();
  const RobotModel loaded = panda.with_payload(p);
  EXPECT_NEAR(loaded.links().back().inertial.mass, panda.links().back().inertial.mass + 0.73, 1e-12);
  JointVector q(7);
  q << 0.3, -0.6, 0.2, -2.0, 0.4, 1.6, -0.5;
  KinematicsData d;
  forward_kinematics(loaded, q, d);
  const Jacobian Jc = point_jacobian(loaded, d, loaded.num_links() - 1, p.com);
  const JointVector expected = gravity_torques(panda, q) - Jc.topRows<3>().transpose() * (p.mass * loaded.gravity());
  EXPECT_LT((gravity_torques(loaded, q) - expected).cwiseAbs().maxCoeff(), 1e-9);
  // Mass 0: nothing changes.
  EXPECT_EQ(panda.with_payload(Inertial{}).links().back().inertial.mass, panda.links().back().inertial.mass);
}

}  // namespace
}  // namespace cellmate::robot
