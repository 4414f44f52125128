// The new-layer check (perception/layer.hpp) on analytic depth images: a box 12 cm tall, yawed, its first layer
// full of 6 cm shells (not a layer: the floor shows between the circles), then a sheet laid over them (a layer at
// the sheet's top), seen by a camera 1 m above from beside the box, with noise.
#include <gtest/gtest.h>

#include "../support/alloc_counter.hpp"
#include "cellmate/perception/layer.hpp"
#include "synthetic_scene.hpp"

namespace {

using namespace cellmate;
using namespace cellmate::perception;
using namespace cellmate::perception::testing;

constexpr double kL = 0.26, kW = 0.20, kH = 0.12, kWall = 0.005;

struct LayerScene {
  Scene scene;
  Iso3 world_T_box, world_T_floor;
  PinholeCamera cam;
};

LayerScene full_layer() {
  LayerScene s;
  s.world_T_box = planar_pose(0.47, 0.32, 0.75, 0.2);
  add_open_box(s.scene, s.world_T_box, kL, kW, kH, kWall, kWall);
  s.world_T_floor = s.world_T_box * Eigen::Translation3d(-(kL / 2 - kWall), -(kW / 2 - kWall), kWall);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c)
      s.scene.cylinders.push_back({s.world_T_floor * Vec3(0.0305 + 0.061 * c, 0.0305 + 0.061 * r, 0.0), 0.03, 0.05});
  s.cam = down_camera(Vec3(0.47, 0.0, 1.75));
  return s;
}

TEST(Layer, AFullLayerOfShellsIsNotFlatASheetOverItIs) {
  LayerScene s = full_layer();
  const double L = kL - 2 * kWall, W = kW - 2 * kWall;
  SurfaceParams p;
  const DepthNoise noise{0.0015, 0.005, 0.0, 3};
  std::vector<float> d = render_depth(s.scene, s.cam, noise);
  const SurfaceEstimate shells =
      estimate_surface({d.data(), s.cam.width, s.cam.height}, s.cam, s.world_T_floor, L, W, p);
  EXPECT_GE(shells.samples, p.nx * p.ny - 2);  // a dropout pixel's window may still miss
  EXPECT_FALSE(shells.flat) << shells.fraction;
  EXPECT_LT(shells.fraction, 0.8);
  // The sheet (22 × 16 cm, 4 mm) on the shells' tops.
  OrientedBox sheet;
  sheet.world_T_centre = s.world_T_floor * Eigen::Translation3d(L / 2, W / 2, 0.052);
  sheet.half = Vec3(0.11, 0.08, 0.002);
  s.scene.boxes.push_back(sheet);
  d = render_depth(s.scene, s.cam, noise);
  const DepthSpan span{d.data(), s.cam.width, s.cam.height};
  const SurfaceEstimate layer = estimate_surface(span, s.cam, s.world_T_floor, L, W, p);
  EXPECT_TRUE(layer.flat) << layer.fraction;
  EXPECT_NEAR(layer.height_m, 0.054, 0.002);
  // No allocation (real-time path of the cell).
  const long before = cellmate::test::allocation_count();
  for (int i = 0; i < 10; ++i) (void)estimate_surface(span, s.cam, s.world_T_floor, L, W, p);
  EXPECT_EQ(cellmate::test::allocation_count(), before);
  // Most of the image missing (only every 40th column valid): fewer than half the lattice reads, not flat.
  std::vector<float> holes = d;
  for (std::size_t k = 0; k < holes.size(); ++k)
    if (k % std::size_t(s.cam.width) % 40 != 0) holes[k] = 0.0f;
  const SurfaceEstimate few =
      estimate_surface({holes.data(), s.cam.width, s.cam.height}, s.cam, s.world_T_floor, L, W, p);
  EXPECT_LT(2 * few.samples, p.nx * p.ny);
  EXPECT_FALSE(few.flat);
}

TEST(Layer, BadParamsOrInputAreNotFlat) {
  LayerScene s = full_layer();
  std::vector<float> d = render_depth(s.scene, s.cam);
  const DepthSpan span{d.data(), s.cam.width, s.cam.height};
  SurfaceParams p;
  EXPECT_EQ(validate(p), nullptr);
  using Edit = void (*)(SurfaceParams&);
  const Edit edits[] = {[](SurfaceParams& q) { q.nx = 0; },
                        [](SurfaceParams& q) { q.ny = 17; },
                        [](SurfaceParams& q) { q.inset_m = -1; },
                        [](SurfaceParams& q) { q.tolerance_m = 0; },
                        [](SurfaceParams& q) { q.min_fraction = 1.5; },
                        [](SurfaceParams& q) { q.window = 8; },
                        [](SurfaceParams& q) { q.probe_height_m = std::nan(""); }};
  for (Edit bad : edits) {
    SurfaceParams q;
    bad(q);
    EXPECT_NE(validate(q), nullptr);
    const SurfaceEstimate e = estimate_surface(span, s.cam, s.world_T_floor, 0.25, 0.19, q);
    EXPECT_FALSE(e.flat);
    EXPECT_EQ(e.samples, 0);
  }
  EXPECT_FALSE(estimate_surface({}, s.cam, s.world_T_floor, 0.25, 0.19, p).flat);
  EXPECT_FALSE(estimate_surface(span, s.cam, s.world_T_floor, 0.05, 0.19, p).flat);  // smaller than the insets
  Iso3 nan_pose = s.world_T_floor;
  nan_pose.translation().x() = std::nan("");
  EXPECT_FALSE(estimate_surface(span, s.cam, nan_pose, 0.25, 0.19, p).flat);
}

}  // namespace
