// Items the occupancy grid shows but the image detector missed (cellmate/perception/grid_items.hpp).
#include "cellmate/perception/grid_items.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "../support/alloc_counter.hpp"

namespace cellmate::perception {
namespace {

constexpr int kRows = 19, kCols = 25;  // the box_filling box: 0.25 × 0.19 m inner, 1 cm cells
constexpr double kRes = 0.01;

// OP 0.9 inside discs of radius r around the centres, 0.08 elsewhere (a seen floor).
std::vector<float> grid_with(const std::vector<Vec2>& items, double r = 0.03) {
  std::vector<float> g(std::size_t(kRows * kCols), 0.08f);
  for (int row = 0; row < kRows; ++row)
    for (int c = 0; c < kCols; ++c)
      for (const Vec2& it : items)
        if ((Vec2((c + 0.5) * kRes, (row + 0.5) * kRes) - it).norm() <= r) g[std::size_t(row * kCols + c)] = 0.9f;
  return g;
}

struct Found {
  std::array<Vec2, 8> items{};
  int count = 0;
};

Found find(const std::vector<float>& g, const std::vector<Vec2>& detected) {
  GridItemsFinder f(kRows, kCols, kRes, GridItemsParams{});
  Found out;
  f.find(g, detected, out.items, out.count);
  return out;
}

TEST(GridItems, EveryItemDetectedGivesNothing) {
  const std::vector<Vec2> items = {{0.03, 0.03}, {0.12, 0.10}, {0.20, 0.15}};
  EXPECT_EQ(find(grid_with(items), items).count, 0);
}

// The case measured in box_reorganize: a shell in the grid corner against two walls, missed by Hough, next to a
// detected one. The grid finds it within half a cell.
TEST(GridItems, MissedCornerItemIsFoundAtItsCentre) {
  const std::vector<Vec2> items = {{0.03, 0.03}, {0.09, 0.03}, {0.15, 0.12}};
  const Found f = find(grid_with(items), {items[1], items[2]});
  ASSERT_EQ(f.count, 1);
  EXPECT_LT((f.items[0] - items[0]).norm(), 0.005) << f.items[0].transpose();
}

TEST(GridItems, TwoTouchingMissedItemsGiveTwo) {
  const std::vector<Vec2> items = {{0.10, 0.08}, {0.16, 0.08}};
  const Found f = find(grid_with(items), {});
  ASSERT_EQ(f.count, 2);
  for (const Vec2& it : items) {
    double best = 1e9;
    for (int i = 0; i < f.count; ++i) best = std::min(best, (f.items[std::size_t(i)] - it).norm());
    EXPECT_LT(best, 0.006) << it.transpose();
  }
}

// A one-cell strip along a wall (noise) and a 2 × 2 cell speck are not items.
TEST(GridItems, StripsAndSpecksAreNotItems) {
  std::vector<float> g = grid_with({});
  for (int c = 0; c < kCols; ++c) g[std::size_t(c)] = 0.9f;  // row 0: along the wall
  for (int row = 8; row < 10; ++row)
    for (int c = 12; c < 14; ++c) g[std::size_t(row * kCols + c)] = 0.9f;
  EXPECT_EQ(find(g, {}).count, 0);
}

// A detected item's own disc slightly off (the detector's error) leaves a crescent that is not another item.
TEST(GridItems, DetectionOffByAFewMillimetresLeavesNoGhost) {
  const std::vector<Vec2> items = {{0.12, 0.09}};
  EXPECT_EQ(find(grid_with(items), {Vec2(0.125, 0.094)}).count, 0);
}

TEST(GridItems, BadInputGivesNothing) {
  GridItemsFinder bad(0, kCols, kRes, GridItemsParams{});
  Found out;
  const std::vector<float> g = grid_with({{0.1, 0.1}});
  EXPECT_EQ(bad.find(g, {}, out.items, out.count), 0);
  GridItemsFinder f(kRows, kCols, kRes, GridItemsParams{});
  EXPECT_EQ(f.find(std::span<const float>(g.data(), 10), {}, out.items, out.count), 0);  // wrong size
  std::vector<float> nan(g.size(), std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(f.find(nan, {}, out.items, out.count), 0);  // NaN is not content
  GridItemsParams p;
  p.item_diameter_m = -1;
  GridItemsFinder neg(kRows, kCols, kRes, p);
  EXPECT_EQ(neg.find(g, {}, out.items, out.count), 0);
  // Full output: nothing written past its end.
  std::array<Vec2, 1> one{};
  int n = 1;
  EXPECT_EQ(f.find(g, {}, one, n), 0);
  EXPECT_EQ(n, 1);
}

TEST(GridItems, FindAllocatesNothing) {
  GridItemsFinder f(kRows, kCols, kRes, GridItemsParams{});
  const std::vector<float> g = grid_with({{0.03, 0.03}, {0.15, 0.12}});
  const std::vector<Vec2> det = {{0.15, 0.12}};
  Found out;
  const long a0 = cellmate::test::allocation_count();
  f.find(g, det, out.items, out.count);
  EXPECT_EQ(cellmate::test::allocation_count() - a0, 0);
  EXPECT_EQ(out.count, 1);
}

}  // namespace
}  // namespace cellmate::perception
