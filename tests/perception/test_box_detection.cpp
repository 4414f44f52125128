// Box detection from depth (seed 000, §3.1 "Box Detection"; §3.5 pause on non-static objects), on analytic depth
// images (synthetic_scene.hpp) with gaussian noise, dropouts and NaN pixels. Camera 1 m above the table, looking
// down, 640×480, f = 570 px (an ASUS Xtion-like field of view, the seed's sensor). Tolerances: 5 mm and 2° on
// the pose (the brief's), 1 cm on the measured dimensions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "../support/alloc_counter.hpp"
#include "cellmate/perception/box_detection.hpp"
#include "synthetic_scene.hpp"

namespace cellmate::perception {
namespace {

using testing::add_open_box;
using testing::DepthNoise;
using testing::down_camera;
using testing::planar_pose;
using testing::render_depth;
using testing::Scene;

constexpr double kTable = 0.75, kL = 0.40, kW = 0.30, kH = 0.12;
constexpr double kDeg = M_PI / 180.0;

BoxDetectorParams params() {
  BoxDetectorParams p;
  p.length_m = kL, p.width_m = kW, p.height_m = kH, p.table_z_m = kTable;
  return p;
}

BoxDetector detector(const BoxDetectorParams& p = params()) {
  auto d = BoxDetector::create(p);
  EXPECT_TRUE(d.ok()) << (d.ok() ? "" : d.error().message);
  return std::move(*d);
}

Scene box_scene(const Iso3& world_T_box) {
  Scene s;
  s.table_z = kTable;
  add_open_box(s, world_T_box, kL, kW, kH);
  return s;
}

const DepthNoise kNoise{0.002, 0.02, 0.005, 7};  // 2 mm σ, 2 % dropouts, 0.5 % NaN
const PinholeCamera kCam = down_camera(Vec3(0.05, -0.03, kTable + 1.0));

struct PoseError {
  double pos_m, rot_rad;
};
PoseError error(const Iso3& a, const Iso3& b) {
  return {(a.translation() - b.translation()).norm(), rotation_angle(a.linear(), b.linear())};
}

TEST(BoxDetection, FindsTheBoxOnNoisyDepth) {
  const Iso3 truth = planar_pose(0.02, 0.01, kTable, 10 * kDeg);
  const auto depth = render_depth(box_scene(truth), kCam, kNoise);
  BoxDetector det = detector();
  const BoxDetection& r = det.detect({depth.data(), kCam.width, kCam.height}, kCam);
  ASSERT_TRUE(r.found) << r.reason;
  EXPECT_EQ(r.status, BoxStatus::kFound);
  const PoseError e = error(r.world_T_box, truth);
  std::printf("box pose error: %.2f mm, %.3f deg; measured %.1f x %.1f x %.1f mm; %d rim points\n", e.pos_m * 1e3,
              e.rot_rad / kDeg, r.length_m * 1e3, r.width_m * 1e3, r.height_m * 1e3, r.rim_points);
  EXPECT_LT(e.pos_m, 0.005);
  EXPECT_LT(e.rot_rad, 2 * kDeg);
  EXPECT_NEAR(r.length_m, kL, 0.01);
  EXPECT_NEAR(r.width_m, kW, 0.01);
  EXPECT_NEAR(r.height_m, kH, 0.01);
  for (int c = 0; c < 4; ++c) EXPECT_TRUE(r.corner_supported[std::size_t(c)]) << c;
  // Corner 0 is (+x, +y) in the box frame: the true corner.
  EXPECT_LT((r.corners[0] - truth * Vec3(kL / 2, kW / 2, kH)).norm(), 0.01);
  EXPECT_FALSE(r.moved);  // first detection
  EXPECT_EQ(r.occluder_pixels, 0);
}

// The pose is re-estimated every call: translated by 0.1 m and rotated by 30°, the box is followed, with the same
// x direction (no 180° flip), and `moved` is reported.
TEST(BoxDetection, FollowsAMovedAndRotatedBox) {
  BoxDetector det = detector();
  const Iso3 a = planar_pose(0.0, 0.0, kTable, 0.0);
  const Iso3 b = planar_pose(0.07, 0.07, kTable, 30 * kDeg);  // |Δp| = 0.099 m
  const Iso3 c = planar_pose(0.07, 0.07, kTable, 75 * kDeg);  // another 45°: x keeps following, not world +x
  double worst_p = 0, worst_r = 0;
  for (const Iso3* truth : {&a, &b, &c}) {
    const auto depth = render_depth(box_scene(*truth), kCam, kNoise);
    const BoxDetection& r = det.detect({depth.data(), kCam.width, kCam.height}, kCam);
    ASSERT_TRUE(r.found) << r.reason;
    const PoseError e = error(r.world_T_box, *truth);
    worst_p = std::max(worst_p, e.pos_m), worst_r = std::max(worst_r, e.rot_rad);
    EXPECT_LT(e.pos_m, 0.005);
    EXPECT_LT(e.rot_rad, 2 * kDeg);
    EXPECT_EQ(r.moved, truth != &a);
  }
  std::printf("moved/rotated box: worst pose error %.2f mm, %.3f deg\n", worst_p * 1e3, worst_r / kDeg);
  // Without history, a box at 120° gets the frame whose x is closer to world +x, i.e. the 180° twin (−60°).
  det.reset();
  const Iso3 d = planar_pose(0.0, 0.0, kTable, 120 * kDeg);
  const auto depth = render_depth(box_scene(d), kCam, kNoise);
  const BoxDetection& r = det.detect({depth.data(), kCam.width, kCam.height}, kCam);
  ASSERT_TRUE(r.found) << r.reason;
  EXPECT_LT(rotation_angle(r.world_T_box.linear(), planar_pose(0, 0, 0, -60 * kDeg).linear()), 2 * kDeg);
}

// Items inside the box (below the rim) do not move the estimate: only rim points enter the PCA.
TEST(BoxDetection, ItemsInsideDoNotBiasThePose) {
  const Iso3 truth = planar_pose(-0.03, 0.02, kTable, -20 * kDeg);
  Scene s = box_scene(truth);
  for (int i = 0; i < 3; ++i)  // clustered in one corner, the worst case for a centroid
    s.cylinders.push_back({truth * Vec3(0.1 + 0.03 * i, 0.07 - 0.05 * i, 0.005), 0.035, 0.08});
  const auto depth = render_depth(s, kCam, kNoise);
  BoxDetector det = detector();
  const BoxDetection& r = det.detect({depth.data(), kCam.width, kCam.height}, kCam);
  ASSERT_TRUE(r.found) << r.reason;
  const PoseError e = error(r.world_T_box, truth);
  EXPECT_LT(e.pos_m, 0.005);
  EXPECT_LT(e.rot_rad, 2 * kDeg);
}

// §3.5: a forearm over the box (above the rim, inside the footprint) makes the scene non-static: kOccluded with
// the pose still reported; when it leaves, the box is found again.
TEST(BoxDetection, ForearmAboveTheRimIsReportedAsOccluded) {
  const Iso3 truth = planar_pose(0.0, 0.0, kTable, 15 * kDeg);
  Scene s = box_scene(truth);
  testing::OrientedBox arm;  // 30 cm forearm reaching in from the side, 8 cm thick, 5–13 cm above the rim
  arm.world_T_centre = truth * Eigen::Translation3d(0.12, 0.0, kH + 0.09) * AngleAxis(0.3, Vec3::UnitY());
  arm.half = Vec3(0.15, 0.04, 0.04);
  s.boxes.push_back(arm);
  BoxDetector det = detector();
  const auto occluded = render_depth(s, kCam, kNoise);
  const BoxDetection& r = det.detect({occluded.data(), kCam.width, kCam.height}, kCam);
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.status, BoxStatus::kOccluded) << r.reason;
  EXPECT_GE(r.occluder_pixels, det.params().min_occluder_pixels);
  EXPECT_TRUE(r.pose_valid);
  EXPECT_LT(error(r.world_T_box, truth).pos_m, 0.01);
  const auto clear = render_depth(box_scene(truth), kCam, kNoise);
  EXPECT_EQ(det.detect({clear.data(), kCam.width, kCam.height}, kCam).status, BoxStatus::kFound);
}

// An arm that hides a corner: the corner has no support, but something is above the rim inside the footprint,
// so the result is "occluded" (pause), not "box lost".
TEST(BoxDetection, ForearmOverACornerIsOccludedNotLost) {
  const Iso3 truth = planar_pose(0.0, 0.0, kTable, 0.0);
  Scene s = box_scene(truth);
  s.boxes.push_back({truth * Eigen::Translation3d(kL / 2 - 0.02, kW / 2 - 0.02, kH + 0.08), Vec3(0.07, 0.07, 0.04)});
  BoxDetector det = detector();
  const auto depth = render_depth(s, kCam, kNoise);
  const BoxDetection& r = det.detect({depth.data(), kCam.width, kCam.height}, kCam);
  EXPECT_FALSE(r.corner_supported[0]);
  EXPECT_EQ(r.status, BoxStatus::kOccluded) << r.reason;
  EXPECT_TRUE(r.pose_valid);
  // The hidden corner tilts a plain PCA by ~9° (the walls' line fit brings it back).
  EXPECT_LT(error(r.world_T_box, truth).pos_m, 0.005);
  EXPECT_LT(error(r.world_T_box, truth).rot_rad, 2 * kDeg);
}

TEST(BoxDetection, NoBoxWrongBoxOrPartlyOutOfViewIsNotFound) {
  BoxDetector det = detector();
  Scene empty;
  empty.table_z = kTable;
  const auto d0 = render_depth(empty, kCam, kNoise);
  const BoxDetection& r0 = det.detect({d0.data(), kCam.width, kCam.height}, kCam);
  EXPECT_EQ(r0.status, BoxStatus::kNotFound);
  EXPECT_FALSE(r0.pose_valid);

  Scene small;  // a 0.3 × 0.2 box where a 0.4 × 0.3 one is expected
  small.table_z = kTable;
  add_open_box(small, planar_pose(0, 0, kTable, 0), 0.3, 0.2, kH);
  const auto d1 = render_depth(small, kCam, kNoise);
  EXPECT_EQ(det.detect({d1.data(), kCam.width, kCam.height}, kCam).status, BoxStatus::kNotFound);

  // Half outside the image (the view at 1 m spans ±0.56 m in x).
  const auto d2 = render_depth(box_scene(planar_pose(0.6, 0, kTable, 0)), kCam, kNoise);
  EXPECT_EQ(det.detect({d2.data(), kCam.width, kCam.height}, kCam).status, BoxStatus::kNotFound);
}

// The seed's literal pass-through (d ≤ d_threshold, d_threshold = camera–table distance minus a margin) on a
// straight-down camera, with the height band opened wide.
TEST(BoxDetection, SeedPassThroughByDepthThreshold) {
  BoxDetectorParams p = params();
  p.d_threshold_m = 1.0 - 0.02;
  p.min_height_m = -10.0;
  BoxDetector det = detector(p);
  const Iso3 truth = planar_pose(0.01, 0.0, kTable, 5 * kDeg);
  const auto depth = render_depth(box_scene(truth), kCam, kNoise);
  const BoxDetection& r = det.detect({depth.data(), kCam.width, kCam.height}, kCam);
  ASSERT_TRUE(r.found) << r.reason;
  EXPECT_LT(error(r.world_T_box, truth).pos_m, 0.005);
}

// Workspace xy bounds: a box outside them is not seen; inside them it is.
TEST(BoxDetection, WorkspaceBoundsLimitTheRegionOfInterest) {
  const auto depth = render_depth(box_scene(planar_pose(0.0, 0.0, kTable, 0.1)), kCam, kNoise);
  BoxDetectorParams p = params();
  p.use_workspace = true;
  p.workspace_min = Vec2(-0.3, -0.25), p.workspace_max = Vec2(0.3, 0.25);
  EXPECT_EQ(detector(p).detect({depth.data(), kCam.width, kCam.height}, kCam).status, BoxStatus::kFound);
  p.workspace_min = Vec2(0.3, -0.5), p.workspace_max = Vec2(0.6, 0.5);  // beside the box
  EXPECT_EQ(detector(p).detect({depth.data(), kCam.width, kCam.height}, kCam).status, BoxStatus::kNotFound);
}

// A camera tilted by 25° (not straight down): the height pass-through handles it.
TEST(BoxDetection, TiltedCamera) {
  PinholeCamera cam = kCam;
  cam.world_T_camera.linear() = cam.world_T_camera.linear() * AngleAxis(25 * kDeg, Vec3::UnitX()).toRotationMatrix();
  cam.world_T_camera.translation() = Vec3(0.0, -0.45, kTable + 0.95);
  const Iso3 truth = planar_pose(0.0, 0.0, kTable, 40 * kDeg);
  const auto depth = render_depth(box_scene(truth), cam, kNoise);
  BoxDetector det = detector();
  const BoxDetection& r = det.detect({depth.data(), cam.width, cam.height}, cam);
  ASSERT_TRUE(r.found) << r.reason;
  const PoseError e = error(r.world_T_box, truth);
  std::printf("tilted camera: pose error %.2f mm, %.3f deg\n", e.pos_m * 1e3, e.rot_rad / kDeg);
  EXPECT_LT(e.pos_m, 0.005);
  EXPECT_LT(e.rot_rad, 2 * kDeg);
}

TEST(BoxDetection, BadInputGivesAReason) {
  BoxDetector det = detector();
  const auto depth = render_depth(box_scene(Iso3::Identity()), kCam);
  EXPECT_EQ(det.detect({nullptr, kCam.width, kCam.height}, kCam).status, BoxStatus::kInvalidInput);
  EXPECT_EQ(det.detect({depth.data(), 320, 240}, kCam).status, BoxStatus::kInvalidInput);
  PinholeCamera bad = kCam;
  bad.world_T_camera.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(det.detect({depth.data(), kCam.width, kCam.height}, bad).status, BoxStatus::kInvalidInput);
  bad = kCam;
  bad.fx = 0;
  EXPECT_EQ(det.detect({depth.data(), kCam.width, kCam.height}, bad).status, BoxStatus::kInvalidInput);
  // Every pixel NaN or Inf: skipped, nothing found.
  std::vector<float> nans(depth.size(), std::numeric_limits<float>::quiet_NaN());
  for (std::size_t i = 0; i < nans.size(); i += 2) nans[i] = std::numeric_limits<float>::infinity();
  const BoxDetection& r = det.detect({nans.data(), kCam.width, kCam.height}, kCam);
  EXPECT_EQ(r.status, BoxStatus::kNotFound);
  EXPECT_EQ(r.roi_pixels, 0);
}

// From a cell's inputs: a hal::ImageView (what sim or a driver produce) gives the span and the camera.
TEST(BoxDetection, FromAHalImageView) {
  const Iso3 truth = planar_pose(0.0, 0.02, kTable, -5 * kDeg);
  const auto depth = render_depth(box_scene(truth), kCam, kNoise);
  hal::ImageView view;
  view.encoding = hal::ImageEncoding::kDepth32F;
  view.valid = true;
  view.width = kCam.width, view.height = kCam.height, view.data = depth.data();
  view.fx = kCam.fx, view.fy = kCam.fy, view.cx = kCam.cx, view.cy = kCam.cy;
  view.O_T_C = kCam.world_T_camera;
  BoxDetector det = detector();
  const BoxDetection& r = det.detect(depth_span(view), camera_from_view(view));
  ASSERT_TRUE(r.found) << r.reason;
  EXPECT_LT(error(r.world_T_box, truth).pos_m, 0.005);
  view.encoding = hal::ImageEncoding::kMono8;  // wrong channel
  EXPECT_EQ(det.detect(depth_span(view), camera_from_view(view)).status, BoxStatus::kInvalidInput);
  view.encoding = hal::ImageEncoding::kDepth32F;
  view.valid = false;  // a stale / missing frame
  EXPECT_EQ(det.detect(depth_span(view), camera_from_view(view)).status, BoxStatus::kInvalidInput);
}

TEST(BoxDetection, ParametersAreValidated) {
  EXPECT_TRUE(validate(params()).ok());
  BoxDetectorParams p = params();
  p.width_m = 0.5;  // wider than long
  EXPECT_FALSE(BoxDetector::create(p).ok());
  p = params();
  p.height_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(validate(p).ok());
  p = params();
  p.min_height_m = 0.2;  // above the rim band
  EXPECT_FALSE(validate(p).ok());
  p = params();
  p.corner_tolerance_m = 0;
  EXPECT_FALSE(validate(p).ok());
}

// Real-time rule (ARCHITECTURE.md): after the first frame of a size, detect() makes no heap allocation —
// found, occluded and not-found paths alike.
TEST(BoxDetection, LaterCallsAllocateNothing) {
  BoxDetector det = detector();
  const auto a = render_depth(box_scene(planar_pose(0, 0, kTable, 0.2)), kCam, kNoise);
  Scene s = box_scene(planar_pose(0.05, 0, kTable, 0.4));
  s.boxes.push_back({planar_pose(0.05, 0, kTable + kH + 0.1, 0.0), Vec3(0.1, 0.04, 0.04)});
  const auto b = render_depth(s, kCam, kNoise);
  std::vector<float> nothing(a.size(), 0.0f);
  (void)det.detect({a.data(), kCam.width, kCam.height}, kCam);
  const long before = cellmate::test::allocation_count();
  int found = 0, occluded = 0, missing = 0;
  for (int i = 0; i < 5; ++i) {
    found += det.detect({a.data(), kCam.width, kCam.height}, kCam).status == BoxStatus::kFound;
    occluded += det.detect({b.data(), kCam.width, kCam.height}, kCam).status == BoxStatus::kOccluded;
    missing += det.detect({nothing.data(), kCam.width, kCam.height}, kCam).status == BoxStatus::kNotFound;
  }
  EXPECT_EQ(cellmate::test::allocation_count() - before, 0);
  EXPECT_EQ(found, 5);
  EXPECT_EQ(occluded, 5);
  EXPECT_EQ(missing, 5);
}

}  // namespace
}  // namespace cellmate::perception
