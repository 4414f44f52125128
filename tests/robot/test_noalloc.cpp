// Kinematics and dynamics run inside 1 kHz control steps: they must not touch the heap.
// This binary links tests/support/alloc_counter.cpp, which counts allocations.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/core/polynomial.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/dynamics.hpp"
#include "cellmate/robot/kinematics.hpp"

using cellmate::test::allocation_count;

using namespace cellmate;
using namespace cellmate::robot;

TEST(RealTime, KinematicsAndDynamicsDoNotAllocate) {
  for (std::string_view name : builtin_robot_names()) {
    const RobotModel m = *builtin_robot(name);
    JointVector q = JointVector::Constant(m.dof(), 0.1);
    JointVector qd = JointVector::Constant(m.dof(), 0.2);
    KinematicsData d;
    double sink = 0.0;
    const long before = allocation_count();
    for (int i = 0; i < 1000; ++i) {
      q[0] += 1e-4;
      forward_kinematics(m, q, d);
      const Jacobian j = tool_jacobian(m, d);
      const Jacobian jp = point_jacobian(m, d, m.dof() / 2, Vec3(0.01, 0.02, 0.03));
      const Vec6 a = tool_jacobian_dot_qdot(m, d, qd);
      const JointMatrix mm = mass_matrix(m, q);
      const JointVector g = gravity_torques(m, q);
      const JointVector c = coriolis_torques(m, q, qd);
      const JointVector t = inverse_dynamics(m, q, qd, qd);
      const JointVector f = forward_dynamics(m, q, qd, t);
      const ForceEllipsoid e = force_ellipsoid(j.topRows<3>());
      sink += j(0, 0) + jp(1, 0) + a[0] + mm(0, 0) + g[0] + c[0] + f[0] + e.semi_axes[0];
    }
    EXPECT_EQ(allocation_count() - before, 0) << name;
    EXPECT_TRUE(std::isfinite(sink));
  }
}

TEST(RealTime, CoriolisMatrixDoesNotAllocate) {
  const RobotModel m = *builtin_robot("panda");
  const JointVector q = JointVector::Constant(m.dof(), 0.3);
  const JointVector qd = JointVector::Constant(m.dof(), -0.4);
  const long before = allocation_count();
  double sink = 0.0;
  for (int i = 0; i < 20; ++i) sink += coriolis_matrix(m, q, qd)(1, 2) + mass_matrix_derivative(m, q, 2)(0, 0);
  EXPECT_EQ(allocation_count() - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(RealTime, PolynomialRootsAllocateOnlyTheResult) {
  // find_real_roots keeps everything up to the returned vector on the stack (seed 003's IK calls it per pose).
  Rng rng(7);
  std::vector<double> c(17);
  for (int t = 0; t < 200; ++t) {
    for (double& ci : c) ci = rng.normal();
    const long before = allocation_count();
    const auto r = find_real_roots(c);
    ASSERT_TRUE(r.ok());
    EXPECT_LE(allocation_count() - before, r->roots.empty() ? 0 : 1);
  }
}

TEST(RealTime, FixedStorageRootFindersDoNotAllocate) {
  // find_real_roots_isolated and find_real_roots_bernstein (the IK's, seed 003) fill a RealRootsFixed: no allocation
  // at all, also with the IK's noise options (zero points, clusters) and for polynomials with roots near ±∞.
  Rng rng(11);
  std::vector<double> c(17);
  PolynomialRootsOptions noisy;
  noisy.residual_tolerance = 1e3;
  noisy.coefficient_noise = 1e-14;
  RealRootsFixed out;
  long found = 0;
  for (int t = 0; t < 400; ++t) {
    for (double& ci : c) ci = rng.normal() * std::pow(10.0, rng.normal());
    if (t % 4 == 0) c[16] *= 1e-9;                      // a root near infinity
    if (t % 4 == 1) c[2] = c[1] * c[1] / (4.0 * c[0]);  // a double root near 0 ... roughly (c0 + c1 x + c2 x^2)
    const PolynomialRootsOptions& o = t % 2 ? noisy : PolynomialRootsOptions{};
    const long before = allocation_count();
    const Status a = find_real_roots_isolated(c, o, out);
    found += out.count;
    const Status b = find_real_roots_bernstein(c, o, out);
    found += out.count;
    EXPECT_EQ(allocation_count() - before, 0) << t;
    ASSERT_TRUE(a.ok() && b.ok());
  }
  EXPECT_GT(found, 0);
}
