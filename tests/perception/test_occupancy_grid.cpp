// Occupancy grid of the box content (seed 000, §3.1): belief of eq. (3) proved against the Bayes odds, and the
// whole pipeline on depth images rendered analytically here (ray–plane, ray–cylinder, ray–box), independent of
// the simulator: a camera 1 m above a rotated box with cylinders inside and a transient forearm.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/perception/occupancy_grid.hpp"

namespace {

using namespace cellmate;
using namespace cellmate::perception;

// ---- eq. (3) --------------------------------------------------------------------------------------------------

double printed_eq3(double l) { return 1.0 - 1.0 / (1.0 - std::exp(l)); }  // as the seed prints it

// Independent check: n measurements with inverse-model probabilities p_i and prior 0.5 give, by Bayes' rule on
// odds, O = Π p_i / (1 − p_i) and P(occupied) = O / (1 + O). Eq. (2) sums the logs, so bel(l) must equal O/(1+O).
TEST(OccupancyBelief, Eq3CorrectedEqualsBayesOddsProduct) {
  const std::vector<std::vector<double>> sequences{
      {0.7}, {0.3}, {0.7, 0.7, 0.3}, {0.62, 0.62, 0.62}, {0.9, 0.2, 0.2, 0.2, 0.6}, {0.51}, {0.3, 0.3, 0.3, 0.3}};
  for (const auto& seq : sequences) {
    double odds = 1.0, l = 0.0;
    for (double p : seq) {
      odds *= p / (1.0 - p);
      l += OccupancyGrid::log_odds_from_probability(p);  // seed 000, eq. (2)
    }
    const double direct = odds / (1.0 + odds);
    const double bel = OccupancyGrid::belief_from_log_odds(l);
    EXPECT_NEAR(bel, direct, 1e-12);
    EXPECT_GE(bel, 0.0);
    EXPECT_LE(bel, 1.0);
    // The printed form disagrees with Bayes and leaves [0, 1].
    EXPECT_GT(std::abs(printed_eq3(l) - direct), 0.06);
    EXPECT_TRUE(printed_eq3(l) < 0.0 || printed_eq3(l) > 1.0);
  }
  // The printed form at the prior l = 0 divides by zero; the corrected one gives the prior 0.5.
  EXPECT_FALSE(std::isfinite(printed_eq3(0.0)));
  EXPECT_DOUBLE_EQ(OccupancyGrid::belief_from_log_odds(0.0), 0.5);
  EXPECT_NEAR(printed_eq3(1.0), 1.0 + 1.0 / (std::exp(1.0) - 1.0), 1e-12);  // 1.58 > 1
  // Extremes stay finite and in range.
  EXPECT_DOUBLE_EQ(OccupancyGrid::belief_from_log_odds(1000.0), 1.0);
  EXPECT_DOUBLE_EQ(OccupancyGrid::belief_from_log_odds(-1000.0), 0.0);
}

// ---- analytic depth renderer ----------------------------------------------------------------------------------

constexpr double kL = 0.40, kW = 0.30, kH = 0.10;  // inner box
constexpr int kWidth = 640, kHeight = 480;
constexpr double kF = 525.0, kCx = 320.0, kCy = 240.0;

struct Cylinder {
  double x, y, r, h;  // box frame, standing on the floor
};
struct Aabb {
  Vec3 lo, hi;  // box frame
};

struct Scene {
  Iso3 world_T_box = Iso3::Identity();
  Iso3 world_T_camera = Iso3::Identity();
  std::vector<Cylinder> cylinders;
  std::vector<Aabb> boxes;  // e.g. the forearm
};

// Camera axes in the box frame for a camera looking straight down (optical z = −box z, image x along box x).
Mat3 looking_down() {
  Mat3 R;
  R.col(0) = Vec3(1, 0, 0);
  R.col(1) = Vec3(0, -1, 0);
  R.col(2) = Vec3(0, 0, -1);
  return R;
}

Scene base_scene() {
  Scene s;
  // A box yawed by 0.3 rad somewhere on the bench, floor at z = 0.8 m.
  s.world_T_box = Iso3::Identity();
  s.world_T_box.translate(Vec3(0.55, -0.2, 0.8));
  s.world_T_box.rotate(AngleAxis(0.3, Vec3::UnitZ()));
  // The camera 1 m above the box floor centre, looking straight down (optical z = −world z).
  Iso3 box_T_cam = Iso3::Identity();
  box_T_cam.translation() = Vec3(kL / 2, kW / 2, 1.0);
  box_T_cam.linear() = looking_down();
  s.world_T_camera = s.world_T_box * box_T_cam;
  s.cylinders = {{0.08, 0.09, 0.0325, 0.06}, {0.29, 0.20, 0.0325, 0.06}};
  return s;
}

std::optional<double> hit_plane(const Vec3& o, const Vec3& d, int axis, double value) {
  if (std::abs(d[axis]) < 1e-15) return std::nullopt;
  const double t = (value - o[axis]) / d[axis];
  return t > 0 ? std::optional<double>(t) : std::nullopt;
}

/// Depth per pixel (m along optical z) of the scene; t along o + t·d with d = R·(a, b, 1) is that depth.
std::vector<float> render(const Scene& s) {
  const Iso3 box_T_cam = s.world_T_box.inverse() * s.world_T_camera;
  const Vec3 o = box_T_cam.translation();
  std::vector<float> depth(std::size_t(kWidth * kHeight), 0.0f);
  for (int v = 0; v < kHeight; ++v)
    for (int u = 0; u < kWidth; ++u) {
      const Vec3 d = box_T_cam.linear() * Vec3((u + 0.5 - kCx) / kF, (v + 0.5 - kCy) / kF, 1.0);
      double best = std::numeric_limits<double>::infinity();
      auto consider = [&](std::optional<double> t, auto&& valid) {
        if (t && *t < best && valid(o + *t * d)) best = *t;
      };
      auto in_footprint = [](const Vec3& p) { return p.x() >= 0 && p.x() <= kL && p.y() >= 0 && p.y() <= kW; };
      // Box floor and the table around it (2 cm lower: the box's floor thickness).
      consider(hit_plane(o, d, 2, 0.0), in_footprint);
      consider(hit_plane(o, d, 2, -0.02), [&](const Vec3& p) { return !in_footprint(p); });
      // Rim top (1 cm walls) and the four inner wall faces.
      consider(hit_plane(o, d, 2, kH), [&](const Vec3& p) {
        return !in_footprint(p) && p.x() > -0.01 && p.x() < kL + 0.01 && p.y() > -0.01 && p.y() < kW + 0.01;
      });
      auto wall_x = [](const Vec3& p) { return p.y() >= 0 && p.y() <= kW && p.z() >= 0 && p.z() <= kH; };
      auto wall_y = [](const Vec3& p) { return p.x() >= 0 && p.x() <= kL && p.z() >= 0 && p.z() <= kH; };
      consider(hit_plane(o, d, 0, 0.0), wall_x);
      consider(hit_plane(o, d, 0, kL), wall_x);
      consider(hit_plane(o, d, 1, 0.0), wall_y);
      consider(hit_plane(o, d, 1, kW), wall_y);
      for (const Cylinder& c : s.cylinders) {
        consider(hit_plane(o, d, 2, c.h), [&](const Vec3& p) { return std::hypot(p.x() - c.x, p.y() - c.y) <= c.r; });
        // Side: |(o + t d)_xy − centre|² = r².
        const double ox = o.x() - c.x, oy = o.y() - c.y;
        const double A = d.x() * d.x() + d.y() * d.y(), B = 2 * (ox * d.x() + oy * d.y()),
                     C = ox * ox + oy * oy - c.r * c.r;
        const double disc = B * B - 4 * A * C;
        if (A > 1e-15 && disc >= 0) {
          const double t = (-B - std::sqrt(disc)) / (2 * A);
          consider(t > 0 ? std::optional<double>(t) : std::nullopt,
                   [&](const Vec3& p) { return p.z() >= 0 && p.z() <= c.h; });
        }
      }
      for (const Aabb& b : s.boxes) {  // slabs
        double t0 = 0, t1 = std::numeric_limits<double>::infinity();
        bool ok = true;
        for (int k = 0; k < 3 && ok; ++k) {
          if (std::abs(d[k]) < 1e-15) {
            ok = o[k] >= b.lo[k] && o[k] <= b.hi[k];
            continue;
          }
          double ta = (b.lo[k] - o[k]) / d[k], tb = (b.hi[k] - o[k]) / d[k];
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
          ok = t0 <= t1;
        }
        if (ok && t0 > 0 && t0 < best) best = t0;
      }
      if (std::isfinite(best)) depth[std::size_t(v * kWidth + u)] = float(best);
    }
  return depth;
}

OccupancyGridSpec box_spec() {
  OccupancyGridSpec s;
  s.length_m = kL;
  s.width_m = kW;
  s.height_m = kH;
  return s;
}

DepthFrameView view(const Scene& s, const std::vector<float>& depth) {
  return DepthFrameView{depth, kWidth, kHeight, kF, kF, kCx, kCy, s.world_T_camera, s.world_T_box};
}

OccupancyGrid make_grid() {
  auto g = OccupancyGrid::create(box_spec());
  EXPECT_TRUE(g.ok());
  return std::move(g.value());
}

/// Cell (r, c) lies entirely inside cylinder cy's footprint.
bool cell_inside(const Cylinder& cy, int r, int c, double res = 0.01) {
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      if (std::hypot((c + j) * res - cy.x, (r + i) * res - cy.y) > cy.r) return false;
  return true;
}
/// Distance of the cell centre from every cylinder is more than margin beyond its radius.
bool cell_far(const Scene& s, int r, int c, double margin, double res = 0.01) {
  for (const Cylinder& cy : s.cylinders)
    if (std::hypot((c + 0.5) * res - cy.x, (r + 0.5) * res - cy.y) < cy.r + margin) return false;
  return true;
}

// ---- tests ----------------------------------------------------------------------------------------------------

TEST(OccupancyGrid, SpecValidationAndSize) {
  const OccupancyGrid g = make_grid();
  EXPECT_EQ(g.cols(), 40);  // x along the length
  EXPECT_EQ(g.rows(), 30);
  for (float p : g.probabilities()) ASSERT_EQ(p, 0.5f);  // prior p(x) = 0.5
  OccupancyGridSpec bad = box_spec();
  bad.resolution_m = 0;
  EXPECT_FALSE(OccupancyGrid::create(bad).ok());
  bad = box_spec();
  bad.p_occ = 0.4;
  EXPECT_FALSE(OccupancyGrid::create(bad).ok());
  bad = box_spec();
  bad.length_m = std::nan("");
  EXPECT_FALSE(OccupancyGrid::create(bad).ok());
  // partial_cell_min: a 7 mm strip at the far wall gets a column with 0.5, not with 1 (whole cells) or 0.8.
  OccupancyGridSpec partial = box_spec();
  partial.length_m = 0.257;
  partial.width_m = 0.2009;
  EXPECT_EQ(OccupancyGrid::create(partial).value().cols(), 25);
  partial.partial_cell_min = 0.5;
  EXPECT_EQ(OccupancyGrid::create(partial).value().cols(), 26);
  EXPECT_EQ(OccupancyGrid::create(partial).value().rows(), 20);  // a 0.9 mm strip: no row
  partial.partial_cell_min = 0.8;
  EXPECT_EQ(OccupancyGrid::create(partial).value().cols(), 25);
  partial = box_spec();
  partial.partial_cell_min = 0.5;  // whole cells are whole cells
  EXPECT_EQ(OccupancyGrid::create(partial).value().cols(), 40);
  EXPECT_EQ(OccupancyGrid::create(partial).value().rows(), 30);
  partial.partial_cell_min = 0.0;
  EXPECT_NE(validate(partial), nullptr);
}

/// Cells entirely inside an item are occupied (> 0.9), cells 1.5 cm clear of every item are free (< 0.2).
void expect_items_and_floor(const OccupancyGrid& g, const Scene& s) {
  int inside = 0, far = 0;
  for (int r = 0; r < g.rows(); ++r)
    for (int c = 0; c < g.cols(); ++c) {
      bool in_item = false;
      for (const Cylinder& cy : s.cylinders) in_item = in_item || cell_inside(cy, r, c);
      if (in_item) {
        EXPECT_GT(g.probability(r, c), 0.9f) << r << "," << c;
        ++inside;
      } else if (cell_far(s, r, c, 0.015)) {
        EXPECT_LT(g.probability(r, c), 0.2f) << r << "," << c;  // incl. the edge cells next to the walls
        ++far;
      }
    }
  EXPECT_GT(inside, int(2 * 20 * s.cylinders.size() / 2));
  EXPECT_GT(far, 900);
}

TEST(OccupancyGrid, StaticItemsOccupiedFloorFree) {
  const Scene s = base_scene();
  const std::vector<float> depth = render(s);
  OccupancyGrid g = make_grid();
  for (int i = 0; i < 10; ++i) ASSERT_EQ(g.update(view(s, depth)), OccupancyUpdateResult::kOk);
  expect_items_and_floor(g, s);
  EXPECT_FALSE(g.nonstatic());
  EXPECT_EQ(g.last_stats().rim_points, 0);
  EXPECT_GT(g.last_stats().floor_points, 20000);
}

// After k occupied frames from the prior, a cell's OP is the Bayes odds product with p_occ (clamp not reached).
TEST(OccupancyGrid, CellBeliefFollowsEq2AndEq3) {
  const Scene s = base_scene();
  const std::vector<float> depth = render(s);
  OccupancyGrid g = make_grid();
  const int r = 9, c = 8;  // centre of the first cylinder
  double odds = 1.0;
  for (int k = 1; k <= 5; ++k) {
    ASSERT_EQ(g.update(view(s, depth)), OccupancyUpdateResult::kOk);
    odds *= 0.62 / 0.38;
    EXPECT_NEAR(g.probability(r, c), odds / (1 + odds), 1e-6) << k;
  }
}

// seed 000, §3.1: the co-worker's forearm passing inside the box for 2 frames must not become an item, while the
// static items stay occupied; nonstatic() flags it for the cell to pause.
TEST(OccupancyGrid, TransientForearmIsNotAnItem) {
  Scene s = base_scene();
  const std::vector<float> still = render(s);
  Scene arm = s;
  arm.boxes.push_back(Aabb{Vec3(0.12, 0.02, 0.03), Vec3(0.26, 0.10, 0.07)});  // a hand/forearm below the rim
  const std::vector<float> with_arm = render(arm);
  OccupancyGrid g = make_grid();
  for (int i = 0; i < 10; ++i) ASSERT_EQ(g.update(view(s, still)), OccupancyUpdateResult::kOk);
  ASSERT_FALSE(g.nonstatic());
  auto arm_cells_max = [&] {
    float m = 0;
    for (int r = 3; r < 9; ++r)
      for (int c = 13; c < 25; ++c) m = std::max(m, g.probability(r, c));
    return m;
  };
  ASSERT_LT(arm_cells_max(), 0.2f);
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(g.update(view(arm, with_arm)), OccupancyUpdateResult::kOk);
    EXPECT_TRUE(g.nonstatic());
    EXPECT_GT(g.last_stats().occupied_measurements, 60);  // the arm was seen as content
    EXPECT_LT(arm_cells_max(), 0.2f);                     // but is still free for Alg. 1 (OP < 0.2)
  }
  int frames_to_settle = 0;
  while (g.nonstatic() && frames_to_settle < 20) {
    ASSERT_EQ(g.update(view(s, still)), OccupancyUpdateResult::kOk);
    ++frames_to_settle;
  }
  EXPECT_FALSE(g.nonstatic());
  EXPECT_LE(frames_to_settle, 3);
  EXPECT_LT(arm_cells_max(), 0.2f);
  EXPECT_GT(g.probability(9, 8), 0.9f);    // first cylinder
  EXPECT_GT(g.probability(20, 29), 0.9f);  // second
}

// The same object staying (a new static item) does become occupied: the filter needs 3 consecutive frames.
TEST(OccupancyGrid, ObjectStayingThreeFramesBecomesOccupied) {
  Scene s = base_scene();
  const std::vector<float> still = render(s);
  Scene more = s;
  more.cylinders.push_back({0.20, 0.06, 0.0325, 0.06});
  const std::vector<float> with_item = render(more);
  OccupancyGrid g = make_grid();
  for (int i = 0; i < 10; ++i) ASSERT_EQ(g.update(view(s, still)), OccupancyUpdateResult::kOk);
  const int r = 6, c = 20;
  ASSERT_LT(g.probability(r, c), 0.2f);
  for (int k = 1; k <= 2; ++k) {
    ASSERT_EQ(g.update(view(more, with_item)), OccupancyUpdateResult::kOk);
    EXPECT_LT(g.probability(r, c), 0.2f) << k;
    EXPECT_TRUE(g.nonstatic());
  }
  ASSERT_EQ(g.update(view(more, with_item)), OccupancyUpdateResult::kOk);
  EXPECT_GE(g.probability(r, c), 0.2f);  // third frame: no longer free
  for (int k = 0; k < 8; ++k) ASSERT_EQ(g.update(view(more, with_item)), OccupancyUpdateResult::kOk);
  EXPECT_GT(g.probability(r, c), 0.9f);
  EXPECT_FALSE(g.nonstatic());
}

// An arm above the rim: not content, counted as rim points (nonstatic), and the cells it hides keep their state.
TEST(OccupancyGrid, ArmAboveRimIsNonstaticAndChangesNothing) {
  Scene s = base_scene();
  const std::vector<float> still = render(s);
  Scene arm = s;
  arm.boxes.push_back(Aabb{Vec3(0.05, 0.05, 0.13), Vec3(0.35, 0.12, 0.19)});
  const std::vector<float> with_arm = render(arm);
  OccupancyGrid g = make_grid();
  for (int i = 0; i < 10; ++i) ASSERT_EQ(g.update(view(s, still)), OccupancyUpdateResult::kOk);
  const std::vector<float> before(g.probabilities().begin(), g.probabilities().end());
  ASSERT_EQ(g.update(view(arm, with_arm)), OccupancyUpdateResult::kOk);
  EXPECT_TRUE(g.nonstatic());
  EXPECT_GT(g.last_stats().rim_points, 1000);
  for (int r = 6; r < 11; ++r)  // fully under the arm: unobserved, unchanged
    for (int c = 6; c < 34; ++c) EXPECT_EQ(g.probability(r, c), before[std::size_t(r * 40 + c)]) << r << "," << c;
}

// A tilted, offset camera: update() restricts itself to the image region of the box; nothing inside is lost.
TEST(OccupancyGrid, TiltedCameraStillSeesTheItems) {
  Scene s = base_scene();
  Iso3 box_T_cam = s.world_T_box.inverse() * s.world_T_camera;
  box_T_cam.translation() += Vec3(0.05, -0.35, -0.1);
  box_T_cam.rotate(AngleAxis(0.35, Vec3::UnitX()));  // optical axis tilted back towards the box
  s.world_T_camera = s.world_T_box * box_T_cam;
  const std::vector<float> depth = render(s);
  OccupancyGrid g = make_grid();
  for (int i = 0; i < 10; ++i) ASSERT_EQ(g.update(view(s, depth)), OccupancyUpdateResult::kOk);
  int free = 0;
  for (int r = 0; r < g.rows(); ++r)
    for (int c = 0; c < g.cols(); ++c) {
      free += g.probability(r, c) < 0.2f ? 1 : 0;
      for (const Cylinder& cy : s.cylinders) {
        if (cell_inside(cy, r, c)) {
          EXPECT_GT(g.probability(r, c), 0.9f) << r << "," << c;
        }
      }
    }
  EXPECT_GT(free, 700);  // walls and items hide some floor from an oblique view; those cells stay unknown
}

// min_occupied_fraction: a 60 mm item off the 1 cm lattice (x ∈ [0.153, 0.213]) touches 7 columns, its edge cells
// covered 70 % (column 15) and 30 % (column 21). Seen from straight above, any share marks all 7; half the points
// marks the 6 it mostly covers. A cell the item covers wholly stays occupied, a cell clear of it stays free.
TEST(OccupancyGrid, OccupiedFractionLeavesTheEdgeCellAnItemBarelyTouches) {
  Scene s = base_scene();
  s.cylinders = {{0.183, 0.153, 0.03, 0.05}};  // rows: y ∈ [0.123, 0.183], row 12 70 %, row 18 30 %
  const std::vector<float> depth = render(s);
  OccupancyGridSpec half = box_spec();
  half.min_occupied_fraction = 0.5;
  auto made = OccupancyGrid::create(half);
  ASSERT_TRUE(made.ok());
  OccupancyGrid with = std::move(made.value());
  OccupancyGrid without = make_grid();
  for (int i = 0; i < 10; ++i) {
    ASSERT_EQ(with.update(view(s, depth)), OccupancyUpdateResult::kOk);
    ASSERT_EQ(without.update(view(s, depth)), OccupancyUpdateResult::kOk);
  }
  const int row = 15, col = 18;  // through the item's centre
  const auto occupied_cols = [&](const OccupancyGrid& g) {
    int n = 0;
    for (int c = 0; c < g.cols(); ++c) n += g.probability(row, c) > 0.9f;
    return n;
  };
  const auto occupied_rows = [&](const OccupancyGrid& g) {
    int n = 0;
    for (int r = 0; r < g.rows(); ++r) n += g.probability(r, col) > 0.9f;
    return n;
  };
  EXPECT_EQ(occupied_cols(without), 7);
  EXPECT_EQ(occupied_rows(without), 7);
  EXPECT_EQ(occupied_cols(with), 6);
  EXPECT_EQ(occupied_rows(with), 6);
  EXPECT_GT(with.probability(row, 15), 0.9f);  // 70 %
  EXPECT_LT(with.probability(row, 21), 0.2f);  // 30 %: floor seen there
  EXPECT_GT(with.probability(12, col), 0.9f);
  EXPECT_LT(with.probability(18, col), 0.2f);
  for (int r = 0; r < with.rows(); ++r)
    for (int c = 0; c < with.cols(); ++c) {
      if (cell_inside(s.cylinders[0], r, c)) {
        EXPECT_GT(with.probability(r, c), 0.9f) << r << "," << c;
      }
      if (cell_far(s, r, c, 0.004)) {  // the cell mostly outside the item
        EXPECT_LT(with.probability(r, c), 0.2f) << r << "," << c;
      }
    }
  OccupancyGridSpec bad = box_spec();
  bad.min_occupied_fraction = 1.5;
  EXPECT_NE(validate(bad), nullptr);
  bad.min_occupied_fraction = std::nan("");
  EXPECT_NE(validate(bad), nullptr);
}

// A camera beside the box (like box_filling.yaml's, 0.30 m off the near wall): the near wall hides a strip of floor
// (0.10 × 0.30 / 0.90 ≈ 3.3 cm), whose cells stay unknown (prior 0.5, never free for Alg. 1). Carving at 4.5 cm
// (below the 6 cm items) frees the part of the strip the rays pass through at that height (shadow 1.8 cm there),
// and never a cell an item stands on.
TEST(OccupancyGrid, CarvingFreesTheStripBehindTheNearWallButNotAnItem) {
  Scene s = base_scene();
  s.cylinders = {{0.30, 0.035, 0.0325, 0.06}};  // in the strip, against the near wall
  Iso3 box_T_cam = Iso3::Identity();
  box_T_cam.translation() = Vec3(kL / 2, -0.30, 1.0);
  box_T_cam.linear() = looking_down();
  s.world_T_camera = s.world_T_box * box_T_cam;
  const std::vector<float> depth = render(s);
  OccupancyGridSpec carving = box_spec();
  carving.carve_height_m = 0.045;
  auto made = OccupancyGrid::create(carving);
  ASSERT_TRUE(made.ok());
  OccupancyGrid with = std::move(made.value());
  OccupancyGrid without = make_grid();
  for (int i = 0; i < 10; ++i) {
    ASSERT_EQ(with.update(view(s, depth)), OccupancyUpdateResult::kOk);
    ASSERT_EQ(without.update(view(s, depth)), OccupancyUpdateResult::kOk);
  }
  EXPECT_GT(with.last_stats().carved_cells, 0);
  EXPECT_EQ(without.last_stats().carved_cells, 0);
  int unknown_without = 0, freed = 0;
  for (int c = 0; c < 20; ++c) {  // away from the item (x < 0.2 m)
    // Row 2 (y 2–3 cm): hidden floor, but seen through at 4.5 cm.
    EXPECT_NEAR(without.probability(2, c), 0.5f, 1e-6) << c;
    unknown_without += std::abs(without.probability(2, c) - 0.5f) < 1e-6f;
    EXPECT_LT(with.probability(2, c), 0.2f) << c;
    freed += with.probability(2, c) < 0.2f;
    // Row 0 (y 0–1 cm): hidden at 4.5 cm too.
    EXPECT_NEAR(with.probability(0, c), 0.5f, 1e-6) << c;
  }
  EXPECT_EQ(unknown_without, 20);
  EXPECT_EQ(freed, 20);
  for (int r = 0; r < with.rows(); ++r)
    for (int c = 0; c < with.cols(); ++c)
      if (cell_inside(s.cylinders[0], r, c)) {
        EXPECT_GE(with.probability(r, c), 0.5f) << r << "," << c;
      }
  // Spec validation.
  OccupancyGridSpec bad = box_spec();
  bad.carve_height_m = kH;
  EXPECT_NE(validate(bad), nullptr);
  bad.carve_height_m = -0.01;
  EXPECT_NE(validate(bad), nullptr);
}

// The "ghost" of an item taken out from behind another (box_filling's hold that never ended): the camera 0.20 m off
// the near wall x = 0 sees two items one behind the other; the back one is removed. The front one (6 cm tall, far
// edge at x = 0.2325) hides the floor behind it to x ≈ 0.260, so the cells the back item covered there get no floor
// point and keep their belief (occupied, or the prior where even its top was hidden) without carving. Carving
// without the wall shadow frees those the rays at 4.5 cm pass through (beyond x ≈ 0.239) and leaves the strip behind
// the near wall at the prior (column 1: floor hidden by the wall, seen through at 4.5 cm), which full carving frees.
TEST(OccupancyGrid, CarvingWithoutTheWallShadowFreesARemovedItemsHiddenCells) {
  Scene s = base_scene();
  const Cylinder front{0.20, 0.15, 0.0325, 0.06}, back{0.267, 0.15, 0.0325, 0.06};
  Iso3 box_T_cam = Iso3::Identity();
  box_T_cam.translation() = Vec3(-0.20, kW / 2, 1.0);
  box_T_cam.linear() = looking_down();
  s.world_T_camera = s.world_T_box * box_T_cam;
  OccupancyGridSpec content = box_spec(), all = box_spec();
  content.carve_height_m = all.carve_height_m = 0.045;
  content.carve_wall_shadow = false;
  OccupancyGrid g = std::move(OccupancyGrid::create(content).value());
  OccupancyGrid a = std::move(OccupancyGrid::create(all).value());
  OccupancyGrid none = make_grid();
  OccupancyGrid off = std::move(OccupancyGrid::create(content).value());  // carving switched off at run time
  off.set_carving(false);
  EXPECT_TRUE(g.carving());
  EXPECT_FALSE(off.carving());
  auto run = [&](int frames) {
    const std::vector<float> depth = render(s);
    for (int i = 0; i < frames; ++i)
      for (OccupancyGrid* grid : {&g, &a, &none, &off})
        ASSERT_EQ(grid->update(view(s, depth)), OccupancyUpdateResult::kOk);
  };
  s.cylinders = {front, back};  // from the start (a full box): the floor between them never seen
  run(10);
  EXPECT_GE(g.last_stats().wall_shadow_cells, 2 * g.rows());  // columns 0–1 along the near wall, at least
  s.cylinders = {front};                                      // the back item taken out
  run(10);
  int hidden = 0, stuck_without = 0, carved = 0;
  for (int r = 0; r < g.rows(); ++r)
    for (int c = 0; c < g.cols(); ++c) {
      if (!cell_inside(back, r, c)) continue;
      const double x = (c + 0.5) * 0.01;
      if (x > 0.262) {  // floor seen: freed with and without carving
        EXPECT_LT(none.probability(r, c), 0.2f) << r << "," << c;
        EXPECT_LT(g.probability(r, c), 0.2f) << r << "," << c;
        continue;
      }
      if (x < 0.256 && (r == 14 || r == 15)) {  // behind the front item's far edge (x ≥ 0.2309 on these rows)
        ++hidden;
        stuck_without += none.probability(r, c) >= 0.5f;  // without carving: occupied or unknown, never free
      }
      if (x > 0.242) {
        EXPECT_LT(g.probability(r, c), 0.2f) << r << "," << c;  // seen through at 4.5 cm: carved free
        ++carved;
      }
    }
  EXPECT_GE(hidden, 4);
  EXPECT_EQ(stuck_without, hidden);
  EXPECT_GT(carved, 3);
  EXPECT_GT(g.last_stats().carved_cells, 0);
  EXPECT_EQ(off.last_stats().carved_cells, 0);
  for (int k = 0; k < g.rows() * g.cols(); ++k) EXPECT_EQ(off.probabilities()[k], none.probabilities()[k]) << k;
  // The front item stays occupied; the strip behind the near wall (column 1) keeps the prior without the wall
  // shadow and is freed by full carving.
  for (int r = 0; r < g.rows(); ++r)
    for (int c = 0; c < g.cols(); ++c)
      if (cell_inside(front, r, c)) {
        EXPECT_GT(g.probability(r, c), 0.9f) << r << "," << c;
      }
  for (int r = 0; r < g.rows(); ++r) {
    EXPECT_NEAR(g.probability(r, 1), 0.5f, 1e-6) << r;
    EXPECT_NEAR(none.probability(r, 1), 0.5f, 1e-6) << r;
    EXPECT_LT(a.probability(r, 1), 0.2f) << r;
  }
}

TEST(OccupancyGrid, InvalidPixelsAreSkipped) {
  const Scene s = base_scene();
  const std::vector<float> clean = render(s);
  std::vector<float> dirty = clean;
  int spoiled = 0;
  const float bad[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                       -std::numeric_limits<float>::infinity(), -1.0f, 0.0f};
  for (int v = 180; v < 300; ++v)  // inside the box's image, so inside update()'s region of interest
    for (int u = 230 + v % 7; u < 410; u += 7) {
      dirty[std::size_t(v * kWidth + u)] = bad[std::size_t(spoiled % 5)];
      ++spoiled;
    }
  OccupancyGrid a = make_grid();
  OccupancyGrid b = make_grid();
  for (int i = 0; i < 10; ++i) {
    ASSERT_EQ(a.update(view(s, clean)), OccupancyUpdateResult::kOk);
    ASSERT_EQ(b.update(view(s, dirty)), OccupancyUpdateResult::kOk);
  }
  EXPECT_EQ(b.last_stats().valid_pixels, a.last_stats().valid_pixels - spoiled);
  expect_items_and_floor(b, s);
  for (float p : b.probabilities()) ASSERT_TRUE(std::isfinite(p));
}

TEST(OccupancyGrid, BadFrameGivesResultCodeAndLeavesGrid) {
  const Scene s = base_scene();
  const std::vector<float> depth = render(s);
  OccupancyGrid g = make_grid();
  ASSERT_EQ(g.update(view(s, depth)), OccupancyUpdateResult::kOk);
  const std::vector<float> before(g.probabilities().begin(), g.probabilities().end());
  DepthFrameView f = view(s, depth);
  f.width = 320;
  EXPECT_EQ(g.update(f), OccupancyUpdateResult::kInvalidImage);
  f = view(s, depth);
  f.fx = 0;
  EXPECT_EQ(g.update(f), OccupancyUpdateResult::kInvalidIntrinsics);
  f = view(s, depth);
  f.cy = std::nan("");
  EXPECT_EQ(g.update(f), OccupancyUpdateResult::kInvalidIntrinsics);
  f = view(s, depth);
  f.world_T_box.translation().x() = std::nan("");
  EXPECT_EQ(g.update(f), OccupancyUpdateResult::kInvalidPose);
  f = view(s, depth);
  f.world_T_camera.linear() *= 2.0;  // not a rotation
  EXPECT_EQ(g.update(f), OccupancyUpdateResult::kInvalidPose);
  f = view(s, depth);
  f.depth = {};
  EXPECT_EQ(g.update(f), OccupancyUpdateResult::kInvalidImage);
  EXPECT_EQ(g.frames(), 1);
  for (std::size_t k = 0; k < before.size(); ++k) ASSERT_EQ(g.probabilities()[k], before[k]);
}

TEST(OccupancyGrid, UpdateAllocatesNothing) {
  const Scene s = base_scene();
  const std::vector<float> depth = render(s);
  OccupancyGrid g = make_grid();
  const DepthFrameView f = view(s, depth);
  const long before = cellmate::test::allocation_count();
  for (int i = 0; i < 20; ++i) ASSERT_EQ(g.update(f), OccupancyUpdateResult::kOk);
  g.reset();
  EXPECT_EQ(cellmate::test::allocation_count(), before);
}

}  // namespace
