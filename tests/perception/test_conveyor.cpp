// Conveyor localization (seed 000, §3.1: ArUco marker + fixed marker-to-grasp transform). Synthetic images: the
// marker texture (cv::aruco::drawMarker plus a one-bit white quiet zone) projected by the exact plane homography
// of a pinhole camera, rendered 4× supersampled and area-averaged (anti-aliased edges as a real lens gives), on a
// mid-grey belt, with gaussian grey noise. Tolerances 5 mm and 2° (the brief's); measured figures printed. The
// end-to-end version with the simulator's ray-cast camera is tests/sim/test_perception_sim.cpp.
#include <gtest/gtest.h>

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "../support/alloc_counter.hpp"
#include "cellmate/perception/conveyor.hpp"
#include "synthetic_marker.hpp"
#include "synthetic_scene.hpp"

namespace cellmate::perception {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kSide = 0.06;  // black square, m

// Grey image of ArUco 4x4_50 marker `id` (black side kSide) at world_T_marker (OpenCV marker frame), seen by cam.
std::vector<std::uint8_t> render_marker(const PinholeCamera& cam, const Iso3& world_T_marker, int id, double sigma,
                                        unsigned seed) {
  const std::vector<std::uint8_t> clean =
      testing::render_aruco_marker(cam, world_T_marker, cv::aruco::DICT_4X4_50, id, kSide, 40);
  std::vector<std::uint8_t> out(std::size_t(cam.width * cam.height));
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u)
      out[std::size_t(v * cam.width + u)] =
          cv::saturate_cast<std::uint8_t>(clean[std::size_t(v * cam.width + u)] + sigma * g(rng));
  return out;
}

// Looking at `target` from `eye`, image up as close to world +y as possible.
PinholeCamera look_at(const Vec3& eye, const Vec3& target) {
  PinholeCamera c = testing::down_camera(eye);
  const Vec3 z = (target - eye).normalized();
  const Vec3 x = z.cross(Vec3::UnitY()).normalized();
  c.world_T_camera.linear() << x, z.cross(x), z;
  return c;
}

ConveyorLocalizerParams params() {
  ConveyorLocalizerParams p;
  p.dictionary = cv::aruco::DICT_4X4_50;
  p.marker_id = 7;
  p.marker_side_m = kSide;
  // Grasp 12 cm along the belt from the marker, 3 cm above it, gripper z pointing down.
  p.marker_T_grasp = Iso3::Identity();
  p.marker_T_grasp.translation() = Vec3(0.12, 0.0, 0.03);
  p.marker_T_grasp.linear() = AngleAxis(M_PI, Vec3::UnitX()).toRotationMatrix();
  return p;
}

ConveyorLocalizer localizer(const ConveyorLocalizerParams& p = params()) {
  auto l = ConveyorLocalizer::create(p);
  EXPECT_TRUE(l.ok()) << (l.ok() ? "" : l.error().message);
  return std::move(*l);
}

Iso3 marker_pose(double x, double y, double z, double yaw) {
  return testing::planar_pose(x, y, z, yaw);  // lying flat on the belt, face up
}

TEST(Conveyor, MarkerAndGraspPoseFromASyntheticView) {
  const Iso3 truth = marker_pose(0.6, 0.2, 0.8, 35 * kDeg);
  const PinholeCamera cam = look_at(truth.translation() + Vec3(-0.1, -0.15, 0.5), truth.translation());
  const auto grey = render_marker(cam, truth, 7, 3.0, 1);
  ConveyorLocalizer loc = localizer();
  const ConveyorDetection& r = loc.detect({grey.data(), cam.width, cam.height}, cam);
  ASSERT_TRUE(r.found) << r.reason;
  EXPECT_EQ(r.status, ConveyorStatus::kFound);
  const double ep = (r.world_T_marker.translation() - truth.translation()).norm();
  const double er = rotation_angle(r.world_T_marker.linear(), truth.linear());
  const Iso3 grasp_truth = truth * params().marker_T_grasp;
  const double eg = (r.world_T_grasp.translation() - grasp_truth.translation()).norm();
  std::printf("conveyor marker at %.2f m: %.2f mm, %.3f deg; grasp point %.2f mm; reprojection %.3f px\n",
              (truth.translation() - cam.world_T_camera.translation()).norm(), ep * 1e3, er / kDeg, eg * 1e3,
              r.reprojection_error_px);
  EXPECT_LT(ep, 0.005);
  EXPECT_LT(er, 2 * kDeg);
  EXPECT_LT(eg, 0.005);
  EXPECT_LT(rotation_angle(r.world_T_grasp.linear(), grasp_truth.linear()), 2 * kDeg);
}

// Property: 20 random views (distance 0.45–0.8 m, view tilt up to 30°, any marker yaw); every one within tolerance.
TEST(Conveyor, RandomViewsStayWithinTolerance) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(0, 1);
  ConveyorLocalizer loc = localizer();
  double worst_p = 0, worst_r = 0;
  for (int i = 0; i < 20; ++i) {
    const Iso3 truth = marker_pose(0.5 + 0.2 * U(rng), -0.1 + 0.2 * U(rng), 0.8, 2 * M_PI * U(rng));
    const double dist = 0.45 + 0.35 * U(rng), tilt = 30 * kDeg * U(rng), az = 2 * M_PI * U(rng);
    const Vec3 off(dist * std::sin(tilt) * std::cos(az), dist * std::sin(tilt) * std::sin(az), dist * std::cos(tilt));
    const PinholeCamera cam = look_at(truth.translation() + off, truth.translation());
    const auto grey = render_marker(cam, truth, 7, 3.0, unsigned(100 + i));
    const ConveyorDetection& r = loc.detect({grey.data(), cam.width, cam.height}, cam);
    ASSERT_TRUE(r.found) << i << ": " << r.reason;
    const double ep = (r.world_T_marker.translation() - truth.translation()).norm();
    const double er = rotation_angle(r.world_T_marker.linear(), truth.linear());
    worst_p = std::max(worst_p, ep), worst_r = std::max(worst_r, er);
    EXPECT_LT(ep, 0.005) << i;
    EXPECT_LT(er, 2 * kDeg) << i;
  }
  std::printf("20 random views: worst %.2f mm, %.3f deg\n", worst_p * 1e3, worst_r / kDeg);
}

TEST(Conveyor, OtherIdOrNoMarkerIsNotFound) {
  const Iso3 truth = marker_pose(0.6, 0.2, 0.8, 0.0);
  const PinholeCamera cam = look_at(truth.translation() + Vec3(0, 0, 0.5), truth.translation());
  ConveyorLocalizer loc = localizer();
  const auto other = render_marker(cam, truth, 3, 3.0, 2);
  const ConveyorDetection& r = loc.detect({other.data(), cam.width, cam.height}, cam);
  EXPECT_EQ(r.status, ConveyorStatus::kNotFound);
  EXPECT_EQ(r.markers_seen, 1);  // id 3 is seen, it is just not ours
  const std::vector<std::uint8_t> blank(other.size(), 110);
  EXPECT_EQ(loc.detect({blank.data(), cam.width, cam.height}, cam).status, ConveyorStatus::kNotFound);
}

TEST(Conveyor, BadInputAndParameters) {
  ConveyorLocalizer loc = localizer();
  const PinholeCamera cam = testing::down_camera(Vec3(0, 0, 1));
  std::vector<std::uint8_t> g(std::size_t(cam.width * cam.height), 0);
  EXPECT_EQ(loc.detect({nullptr, cam.width, cam.height}, cam).status, ConveyorStatus::kInvalidInput);
  EXPECT_EQ(loc.detect({g.data(), 3, 3}, cam).status, ConveyorStatus::kInvalidInput);
  PinholeCamera bad = cam;
  bad.fy = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(loc.detect({g.data(), cam.width, cam.height}, bad).status, ConveyorStatus::kInvalidInput);
  ConveyorLocalizerParams p = params();
  p.marker_id = 50;  // 4x4_50 has ids 0…49
  EXPECT_FALSE(ConveyorLocalizer::create(p).ok());
  p = params();
  p.dictionary = 999;
  EXPECT_FALSE(validate(p).ok());
  p = params();
  p.marker_side_m = -0.06;
  EXPECT_FALSE(validate(p).ok());
}

// cv::aruco allocates on every call; measured here (and bounded, so that a regression shows).
TEST(Conveyor, AllocationsPerCallAreMeasured) {
  const Iso3 truth = marker_pose(0.6, 0.2, 0.8, 0.3);
  const PinholeCamera cam = look_at(truth.translation() + Vec3(0.05, 0, 0.5), truth.translation());
  const auto grey = render_marker(cam, truth, 7, 3.0, 4);
  ConveyorLocalizer loc = localizer();
  (void)loc.detect({grey.data(), cam.width, cam.height}, cam);
  const long a0 = cellmate::test::allocation_count();
  const bool found = loc.detect({grey.data(), cam.width, cam.height}, cam).found;
  const long one = cellmate::test::allocation_count() - a0;
  std::printf("conveyor localization: %ld operator-new calls per frame (cv::aruco internals)\n", one);
  RecordProperty("allocations_per_call", std::to_string(one));
  EXPECT_TRUE(found);
  EXPECT_LT(one, 20000);
}

}  // namespace
}  // namespace cellmate::perception
