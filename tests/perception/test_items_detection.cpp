// Items detection (seed 000, §3.1 "Items detection": Canny + Hough circles on the top view, mapped to 3-D and
// into the box frame; the shape detector is an interface). Synthetic top view from 1 m above the table (camera
// 640×480, f = 570 px, ~1.75 mm per pixel at the box bottom): grey by ray casting the analytic scene with 2×2
// supersampling — table, dark box bottom, bright rim, items as shaded discs with a dark bore (motor shells) —
// plus gaussian grey noise; depth from the same scene with 2 mm noise. Tolerance: 5 mm on the 3-D position of
// each item's top centre (the brief's), measured figures printed.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "../support/alloc_counter.hpp"
#include "cellmate/perception/items_detection.hpp"
#include "synthetic_scene.hpp"

namespace cellmate::perception {
namespace {

using testing::add_open_box;
using testing::down_camera;
using testing::planar_pose;
using testing::render_depth;
using testing::Scene;
using testing::VerticalCylinder;

constexpr double kTable = 0.75, kL = 0.40, kW = 0.30, kH = 0.12, kFloor = 0.005;

struct ItemScene {
  Scene scene;
  Iso3 world_T_box;
  std::vector<VerticalCylinder> inside;  // the items that must be found (radius in range)
};

// Box turned by 12°; four items in range (r 3.0–3.5 cm), one too small (1.5 cm), one on the table outside.
ItemScene item_scene() {
  ItemScene s;
  s.scene.table_z = kTable;
  s.world_T_box = planar_pose(0.02, -0.01, kTable, 12 * M_PI / 180);
  add_open_box(s.scene, s.world_T_box, kL, kW, kH, 0.005, kFloor);
  const double h = 0.05;
  const double items[4][3] = {{-0.12, -0.07, 0.035}, {-0.03, 0.06, 0.030}, {0.06, -0.06, 0.035}, {0.14, 0.07, 0.030}};
  for (const auto& it : items) {
    VerticalCylinder c{s.world_T_box * Vec3(it[0], it[1], kFloor), it[2], h};
    s.inside.push_back(c);
    s.scene.cylinders.push_back(c);
  }
  s.scene.cylinders.push_back({s.world_T_box * Vec3(0.15, -0.09, kFloor), 0.015, h});  // too small
  s.scene.cylinders.push_back({Vec3(-0.35, 0.15, kTable), 0.035, h});                  // outside the box
  return s;
}

// Grey level of a hit point: what a top-lit camera would see of each surface.
double shade(const ItemScene& s, const Vec3& p) {
  for (const VerticalCylinder& c : s.scene.cylinders) {
    const double rho = (p.head<2>() - c.bottom.head<2>()).norm();
    if (std::abs(p.z() - (c.bottom.z() + c.height)) < 1e-6 && rho <= c.radius) {
      if (rho < 0.3 * c.radius) return 50;                          // the bore
      return 150 + 70 * (1 - (rho / c.radius) * (rho / c.radius));  // curved-top shading
    }
    if (rho <= c.radius + 1e-6 && p.z() > c.bottom.z()) return 120;  // side
  }
  const double hz = p.z() - kTable;
  if (hz < 1e-6) return 140;          // table
  if (hz < kFloor + 1e-6) return 70;  // box bottom
  if (hz > kH - 1e-6) return 210;     // rim
  return 100;                         // walls
}

std::vector<std::uint8_t> render_grey(const ItemScene& s, const PinholeCamera& cam, double sigma, unsigned seed) {
  std::vector<std::uint8_t> g(std::size_t(cam.width * cam.height));
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  const Vec3 o = cam.world_T_camera.translation();
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      double acc = 0;
      for (int k = 0; k < 4; ++k) {
        const Vec3 dir =
            cam.world_T_camera.linear() * cam.camera_point(u + 0.25 + 0.5 * (k % 2), v + 0.25 + 0.5 * (k / 2), 1.0);
        const double t = testing::intersect(s.scene, o, dir);
        acc += std::isfinite(t) ? shade(s, o + t * dir) : 0.0;
      }
      g[std::size_t(v * cam.width + u)] = cv::saturate_cast<std::uint8_t>(acc / 4 + sigma * n(rng));
    }
  return g;
}

const PinholeCamera kCam = down_camera(Vec3(0.0, 0.0, kTable + 1.0));

BoxGeometry box_of(const ItemScene& s) { return {s.world_T_box, kL, kW, kH}; }

ItemsDetector detector(ItemsDetectorParams p = {}) {
  auto d = ItemsDetector::create(p);
  EXPECT_TRUE(d.ok()) << (d.ok() ? "" : d.error().message);
  return std::move(*d);
}

TEST(ItemsDetection, FindsTheCircularItemsInTheBox) {
  const ItemScene s = item_scene();
  const auto grey = render_grey(s, kCam, 4.0, 3);
  const auto depth = render_depth(s.scene, kCam, {0.002, 0.01, 0.0, 5});
  ItemsDetector det = detector();
  const ItemsDetection& r =
      det.detect({grey.data(), kCam.width, kCam.height}, {depth.data(), kCam.width, kCam.height}, kCam, box_of(s));
  ASSERT_EQ(r.status, ItemsStatus::kOk) << r.reason;
  ASSERT_EQ(r.items.size(), s.inside.size()) << "candidates " << r.candidates << ", radius-rejected "
                                             << r.rejected_radius << ", outside " << r.rejected_outside;
  double worst = 0, worst_xy = 0, worst_r = 0;
  for (const VerticalCylinder& c : s.inside) {
    const Vec3 top = c.bottom + Vec3(0, 0, c.height);
    const DetectedItem* best = nullptr;
    for (const DetectedItem& it : r.items)
      if (!best || (it.world_p - top).norm() < (best->world_p - top).norm()) best = &it;
    ASSERT_NE(best, nullptr);
    const double e = (best->world_p - top).norm();
    worst = std::max(worst, e);
    worst_xy = std::max(worst_xy, (best->world_p - top).head<2>().norm());
    worst_r = std::max(worst_r, std::abs(best->radius_m - c.radius));
    EXPECT_LT(e, 0.005);
    EXPECT_TRUE(best->depth_valid);
    // Box coordinates: the same point in Σ_B.
    EXPECT_LT((best->box_p - s.world_T_box.inverse() * top).norm(), 0.005);
  }
  std::printf("items at 1 m: worst 3-D position error %.2f mm (xy %.2f mm), worst radius error %.2f mm\n", worst * 1e3,
              worst_xy * 1e3, worst_r * 1e3);
  RecordProperty("worst_position_error_mm", std::to_string(worst * 1e3));
}

// Circles outside the expected radius range are rejected: with min 3.2 cm the two 3.0 cm items go (Hough still
// finds them — the pixel search range has a margin — and the metric check drops them).
TEST(ItemsDetection, RejectsRadiiOutsideTheRange) {
  const ItemScene s = item_scene();
  const auto grey = render_grey(s, kCam, 4.0, 3);
  const auto depth = render_depth(s.scene, kCam, {0.002, 0.01, 0.0, 5});
  ItemsDetectorParams p;
  p.min_radius_m = 0.032;
  ItemsDetector det = detector(p);
  const ItemsDetection& r =
      det.detect({grey.data(), kCam.width, kCam.height}, {depth.data(), kCam.width, kCam.height}, kCam, box_of(s));
  ASSERT_EQ(r.status, ItemsStatus::kOk);
  EXPECT_EQ(r.items.size(), 2u);
  EXPECT_GE(r.rejected_radius, 2);
  for (const DetectedItem& it : r.items) EXPECT_GT(it.radius_m, 0.032);
}

// The interface: any ShapeDetector plugs in. A fake one reports one square-ish shape at a known pixel; the
// mapping to 3-D must put it at the box bottom point it looks at (exact depth, no noise).
class FixedShape final : public ShapeDetector {
 public:
  explicit FixedShape(ShapeCandidate c) : c_(c) {}
  bool detect(const cv::Mat&, const cv::Mat& mask, const cv::Rect&, double, double,
              std::vector<ShapeCandidate>& out) override {
    out.clear();
    if (mask.at<std::uint8_t>(int(c_.v), int(c_.u))) out.push_back(c_);
    return true;
  }
  const char* name() const noexcept override { return "fixed"; }

 private:
  ShapeCandidate c_;
};

TEST(ItemsDetection, ShapeDetectorIsAnInterfaceAndMappingIsExact) {
  Scene sc;
  sc.table_z = kTable;
  const Iso3 box = planar_pose(0.0, 0.0, kTable, 0.3);
  add_open_box(sc, box, kL, kW, kH, 0.005, kFloor);
  const Vec3 target = box * Vec3(0.05, -0.04, kFloor);
  double u, v;
  ASSERT_TRUE(kCam.project(target, u, v));
  // A 6 cm wide "item" seen as 60 mm · 570 / ~1 m px across.
  const double rpx = 0.03 * kCam.fx / (kCam.world_T_camera.translation().z() - target.z());
  ItemsDetectorParams p;
  p.fallback_top_height_m = kFloor;  // without depth, items are taken on the box bottom
  auto d = ItemsDetector::create(
      p, std::make_unique<FixedShape>(ShapeCandidate{ShapeKind::kOther, u - 0.5, v - 0.5, rpx, 0}));
  ASSERT_TRUE(d.ok());
  EXPECT_STREQ(d->shape_detector().name(), "fixed");
  const auto depth = render_depth(sc, kCam);
  const std::vector<std::uint8_t> grey(depth.size(), 100);
  const ItemsDetection& r = d->detect({grey.data(), kCam.width, kCam.height}, {depth.data(), kCam.width, kCam.height},
                                      kCam, {box, kL, kW, kH});
  ASSERT_EQ(r.items.size(), 1u) << r.reason;
  EXPECT_EQ(r.items[0].kind, ShapeKind::kOther);
  EXPECT_LT((r.items[0].world_p - target).norm(), 1e-4);
  EXPECT_NEAR(r.items[0].radius_m, 0.03, 1e-4);
  EXPECT_NEAR(r.items[0].box_p.z(), kFloor, 1e-4);
  // Without depth the fallback plane (box bottom + kFloor) gives the same point, flagged.
  const ItemsDetection& r2 = d->detect({grey.data(), kCam.width, kCam.height}, {}, kCam, {box, kL, kW, kH});
  ASSERT_EQ(r2.items.size(), 1u);
  EXPECT_FALSE(r2.items[0].depth_valid);
  EXPECT_LT((r2.items[0].world_p - target).norm(), 1e-9);
}

TEST(ItemsDetection, BadInputGivesAReason) {
  const ItemScene s = item_scene();
  std::vector<std::uint8_t> grey(std::size_t(kCam.width * kCam.height), 0);
  std::vector<float> depth(grey.size(), std::numeric_limits<float>::quiet_NaN());  // NaN depth: skipped
  ItemsDetector det = detector();
  EXPECT_EQ(det.detect({nullptr, kCam.width, kCam.height}, {}, kCam, box_of(s)).status, ItemsStatus::kInvalidInput);
  EXPECT_EQ(det.detect({grey.data(), 10, 10}, {}, kCam, box_of(s)).status, ItemsStatus::kInvalidInput);
  EXPECT_EQ(det.detect({grey.data(), kCam.width, kCam.height}, {depth.data(), 5, 5}, kCam, box_of(s)).status,
            ItemsStatus::kInvalidInput);
  BoxGeometry b = box_of(s);
  b.world_T_box.translation().x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(det.detect({grey.data(), kCam.width, kCam.height}, {}, kCam, b).status, ItemsStatus::kInvalidInput);
  b = box_of(s);
  b.world_T_box.translation().z() = kTable + 2.0;  // above the camera
  EXPECT_EQ(det.detect({grey.data(), kCam.width, kCam.height}, {}, kCam, b).status, ItemsStatus::kInvalidInput);
  // A blank image with all-NaN depth: fine, nothing found.
  const ItemsDetection& r =
      det.detect({grey.data(), kCam.width, kCam.height}, {depth.data(), kCam.width, kCam.height}, kCam, box_of(s));
  EXPECT_EQ(r.status, ItemsStatus::kOk);
  EXPECT_TRUE(r.items.empty());
  ItemsDetectorParams p;
  p.max_radius_m = p.min_radius_m;
  EXPECT_FALSE(ItemsDetector::create(p).ok());
}

// Allocation: cv::HoughCircles allocates internally on every call (accumulator, edge lists). This measures the
// count per call after the first and checks that it does not grow with the number of calls (no leak-like growth
// of our own buffers) and stays within a bound; our own vectors keep their capacity.
TEST(ItemsDetection, AllocationsPerCallAreBounded) {
  const ItemScene s = item_scene();
  const auto grey = render_grey(s, kCam, 4.0, 3);
  const auto depth = render_depth(s.scene, kCam, {0.002, 0.01, 0.0, 5});
  ItemsDetector det = detector();
  const GreySpan g{grey.data(), kCam.width, kCam.height};
  const DepthSpan d{depth.data(), kCam.width, kCam.height};
  // OpenCV's thread pool allocates a varying number of tasks per parallel_for (CI once measured 199 for one call
  // and 784 for the next four); with the pool off the count is a property of the code, so a growth of our own
  // buffers shows as an exact mismatch.
  const int threads = cv::getNumThreads();
  cv::setNumThreads(0);
  (void)det.detect(g, d, kCam, box_of(s));
  const std::size_t cap = det.last().items.capacity();
  const long a0 = cellmate::test::allocation_count();
  (void)det.detect(g, d, kCam, box_of(s));
  const long one = cellmate::test::allocation_count() - a0;
  const long a1 = cellmate::test::allocation_count();
  for (int i = 0; i < 4; ++i) (void)det.detect(g, d, kCam, box_of(s));
  const long four = cellmate::test::allocation_count() - a1;
  std::printf("items detection: %ld operator-new calls per frame (OpenCV internals)\n", one);
  RecordProperty("allocations_per_call", std::to_string(one));
  cv::setNumThreads(threads);
  EXPECT_EQ(four, 4 * one);
  EXPECT_LT(one, 1000);
  EXPECT_EQ(det.last().items.capacity(), cap);
  EXPECT_EQ(det.last().items.size(), s.inside.size());
}

}  // namespace
}  // namespace cellmate::perception
