// Alg. 2 of seed 000 (items reorganizing): Fig. 11's four iterations on a simulated box, OG* contents, stale
// entries, bad input, no allocation.
#include <gtest/gtest.h>

#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/placing/placing.hpp"

namespace {

using namespace cellmate;
using namespace cellmate::placing;

constexpr double kRes = 0.01;
constexpr double kItem = 0.065;        // motor shell, D = 7
constexpr int kRows = 20, kCols = 28;  // a 28 cm × 20 cm box: four items fill its bottom row

/// The box as the camera sees it: OP 1 in every cell an item's enclosing square touches, 0 elsewhere.
std::vector<float> render(const std::vector<Vec2>& items) {
  std::vector<float> og(std::size_t(kRows * kCols), 0.0f);
  for (const Vec2& p : items) {
    const int c0 = int(std::floor((p.x() - kItem / 2) / kRes + 1e-9)),
              c1 = int(std::ceil((p.x() + kItem / 2) / kRes - 1e-9));
    const int r0 = int(std::floor((p.y() - kItem / 2) / kRes + 1e-9)),
              r1 = int(std::ceil((p.y() + kItem / 2) / kRes - 1e-9));
    for (int r = std::max(0, r0); r < std::min(kRows, r1); ++r)
      for (int c = std::max(0, c0); c < std::min(kCols, c1); ++c) og[std::size_t(r * kCols + c)] = 1.0f;
  }
  return og;
}

struct Step {
  ReorganizeResult result;
  ReorganizeOutput out;
  std::vector<float> og_star;
};

Step step(const std::vector<Vec2>& detected, ReorganizeState& state) {
  const std::vector<float> og = render(detected);
  Step s{ReorganizeResult::kInvalidInput, {}, std::vector<float>(og.size(), -1.0f)};
  const ReorganizeInput in{GridView{kRows, kCols, kRes, og}, kItem, 0.2, detected, 0.0};
  s.result = reorganize(in, s.og_star, state, s.out);
  return s;
}

// seed 000, §5 "Items reorganizing strategy" and Fig. 11, iterations 1–4.
TEST(Reorganize, Fig11Sequence) {
  ReorganizeState state;
  // Three items left anywhere by the co-worker, away from the bottom row.
  Vec2 a(0.045, 0.14), b(0.14, 0.15), c(0.23, 0.13);

  // 1) Three detected, none reorganized: all removed from OG*, so OG* is empty and the item goes to the
  //    bottom-left corner.
  Step s1 = step({a, b, c}, state);
  ASSERT_EQ(s1.result, ReorganizeResult::kOk);
  EXPECT_EQ(s1.out.reorganized_detected, 0);
  EXPECT_EQ(s1.out.pick_index, 0);
  for (float v : s1.og_star) ASSERT_EQ(v, 0.0f);
  EXPECT_EQ(s1.out.placing.goal_row, 0);
  EXPECT_EQ(s1.out.placing.goal_col, 0);
  EXPECT_EQ(s1.out.goal_blocked_by, -1);
  a = s1.out.placing.goal;  // the robot placed it there
  ASSERT_EQ(state.count, 1);

  // 2) Still three detected, one of them reorganized and added back to OG*; the next goes on its right.
  Step s2 = step({b, c, a}, state);  // detection order does not matter
  ASSERT_EQ(s2.result, ReorganizeResult::kOk);
  EXPECT_EQ(s2.out.reorganized_detected, 1);
  EXPECT_EQ(s2.out.pick_index, 0);                            // b
  EXPECT_EQ(s2.og_star[0], 1.0f);                             // a's portion is back in OG*
  EXPECT_EQ(s2.og_star[std::size_t(15 * kCols + 14)], 0.0f);  // b's is not (it is being moved)
  EXPECT_EQ(s2.out.placing.goal_row, 0);
  EXPECT_EQ(s2.out.placing.goal_col, 7);
  b = s2.out.placing.goal;
  // … while the operator adds a new item and moves an existing one.
  const Vec2 e(0.10, 0.165);
  c = Vec2(0.20, 0.15);

  // 3) Four detected, two reorganized (added to OG*); another one is stacked to the right of the previous ones.
  Step s3 = step({e, a, c, b}, state);
  ASSERT_EQ(s3.result, ReorganizeResult::kOk);
  EXPECT_EQ(s3.out.reorganized_detected, 2);
  EXPECT_EQ(s3.out.pick_index, 0);  // e, the first not reorganized
  EXPECT_EQ(s3.out.placing.goal_row, 0);
  EXPECT_EQ(s3.out.placing.goal_col, 14);
  const Vec2 e_placed = s3.out.placing.goal;

  // 4) Only one detected item is still not reorganized: it goes close to the bottom-right edge.
  Step s4 = step({a, b, e_placed, c}, state);
  ASSERT_EQ(s4.result, ReorganizeResult::kOk);
  EXPECT_EQ(s4.out.reorganized_detected, 3);
  EXPECT_EQ(s4.out.pick_index, 3);  // c
  EXPECT_EQ(s4.out.pick_position, c);
  EXPECT_EQ(s4.out.placing.goal_row, 0);
  EXPECT_EQ(s4.out.placing.goal_col, kCols - 7);  // the last column band: bottom-right edge
  EXPECT_NEAR(s4.out.placing.goal.x() + kItem / 2, kCols * kRes, 0.005);

  // Afterwards every item is reorganized: nothing left to do.
  Step s5 = step({a, b, e_placed, s4.out.placing.goal}, state);
  EXPECT_EQ(s5.result, ReorganizeResult::kAllReorganized);
  EXPECT_EQ(s5.out.pick_index, -1);
}

// The co-worker moves an item the robot had already reorganized: its old entry matches nothing any more and is
// dropped, and the moved item is reorganized again.
TEST(Reorganize, MovedReorganizedItemIsReorganizedAgain) {
  ReorganizeState state;
  ASSERT_TRUE(state.add(Vec2(0.035, 0.035)));
  const Step s = step({Vec2(0.15, 0.15)}, state);  // it is now elsewhere
  ASSERT_EQ(s.result, ReorganizeResult::kOk);
  EXPECT_EQ(s.out.dropped_reorganized, 1);
  EXPECT_EQ(s.out.pick_index, 0);
  EXPECT_EQ(s.out.placing.goal_col, 0);  // back into the corner
  EXPECT_EQ(state.count, 1);
}

// OG* ignores items not reorganized yet (seed 000, §3.2), so a goal may lie on one of them: reported.
TEST(Reorganize, GoalOnAnUnreorganizedItemIsReported) {
  ReorganizeState state;
  const Step s = step({Vec2(0.20, 0.15), Vec2(0.04, 0.04)}, state);
  ASSERT_EQ(s.result, ReorganizeResult::kOk);
  EXPECT_EQ(s.out.pick_index, 0);
  EXPECT_EQ(s.out.placing.goal_col, 0);
  EXPECT_EQ(s.out.goal_blocked_by, 1);
}

TEST(Reorganize, BadInputAndCapacity) {
  ReorganizeState state;
  const std::vector<float> og = render({});
  std::vector<float> ws(og.size());
  std::vector<float> small(3);
  const std::vector<Vec2> det{Vec2(0.1, 0.1)};
  ReorganizeOutput out;
  EXPECT_EQ(reorganize(ReorganizeInput{GridView{kRows, kCols, kRes, og}, kItem, 0.2, det, 0.0}, small, state, out),
            ReorganizeResult::kInvalidInput);
  const std::vector<Vec2> nan_det{Vec2(std::nan(""), 0.1)};
  EXPECT_EQ(reorganize(ReorganizeInput{GridView{kRows, kCols, kRes, og}, kItem, 0.2, nan_det, 0.0}, ws, state, out),
            ReorganizeResult::kInvalidInput);
  EXPECT_EQ(reorganize(ReorganizeInput{GridView{kRows, kCols, kRes, og}, -1.0, 0.2, det, 0.0}, ws, state, out),
            ReorganizeResult::kInvalidInput);
  const std::vector<Vec2> far{Vec2(1e300, -1e300)};  // a wild detection must not overflow the cell indices
  EXPECT_EQ(reorganize(ReorganizeInput{GridView{kRows, kCols, kRes, og}, kItem, 0.2, far, 0.0}, ws, state, out),
            ReorganizeResult::kOk);
  // A full reorganized set: no room for the next item.
  ReorganizeState full;
  std::vector<Vec2> many;
  for (int i = 0; i < ReorganizeState::kCapacity; ++i) {
    ASSERT_TRUE(full.add(Vec2(0.01 * (i % 8), 0.01 * (i / 8))));
    many.push_back(full.items[std::size_t(i)]);
  }
  EXPECT_FALSE(full.add(Vec2(0, 0)));
  many.push_back(Vec2(0.25, 0.18));
  const std::vector<float> og2(og.size(), 0.0f);
  EXPECT_EQ(reorganize(ReorganizeInput{GridView{kRows, kCols, kRes, og2}, 0.005, 0.2, many, 0.004}, ws, full, out),
            ReorganizeResult::kStateFull);
}

TEST(Reorganize, NoAllocation) {
  ReorganizeState state;
  const std::vector<Vec2> det{Vec2(0.045, 0.14), Vec2(0.14, 0.15), Vec2(0.23, 0.13)};
  const std::vector<float> og = render(det);
  std::vector<float> ws(og.size());
  ReorganizeOutput out;
  const ReorganizeInput in{GridView{kRows, kCols, kRes, og}, kItem, 0.2, det, 0.0};
  const long before = cellmate::test::allocation_count();
  for (int i = 0; i < 50; ++i) {
    state.clear();
    ASSERT_EQ(reorganize(in, ws, state, out), ReorganizeResult::kOk);
  }
  EXPECT_EQ(cellmate::test::allocation_count(), before);
}

}  // namespace
