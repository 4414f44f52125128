// cellmate/perception/grid_items.hpp — items the occupancy grid shows that the image detector did not report.
//
// Seed 000 §3.1 finds the items in the box with Canny + Hough circles on the top view (items_detection.hpp) and
// builds the occupancy grid from depth independently. Alg. 2 (reorganizing) needs the list of items; measured in
// scenarios/box_reorganize.yaml (150 s, seed 7): a shell standing in the grid corner against two walls was missed
// by Hough (its outline merges with the wall edges), so Alg. 2 never picked it and the compaction stopped. The
// depth grid sees such an item clearly. This module is cellmate's complement (not in the seed): occupied cells
// that no detected item explains are covered greedily by item discs.
//
// Rule: a cell is "unexplained" when OP ≥ occupied_threshold and its centre is farther than r + explained_margin
// from every detected centre (r = item radius). Repeatedly, the disc position (over cell centres, clamped so that
// the disc lies inside the grid) covering the most unexplained cells is found; if it covers at least
// min_cover_fraction of a disc's cells it becomes an item (the mean of all equally good positions, so a disc-shaped
// blob gives its centre) and its cells are no longer unexplained; else the search ends. A strip along a wall
// (noise, 1 cell wide) covers at most a diameter's worth of cells and is never an item.
//
// Frames: the grid frame of occupancy_grid.hpp (inner bottom corner; cell (r, c) covers
// x ∈ [c·res, (c+1)·res), y ∈ [r·res, (r+1)·res)); the items are (x, y) in metres in that frame.
// Allocation: the finder owns its buffers, sized at construction; find() allocates nothing.
#pragma once

#include <span>
#include <utility>
#include <vector>

#include "cellmate/core/types.hpp"

namespace cellmate::perception {

struct GridItemsParams {
  double item_diameter_m = 0.06;
  float occupied_threshold = 0.5f;   ///< OP at or above this is content
  double explained_margin_m = 0.01;  ///< a cell within r + this of a detected centre belongs to that item
  double min_cover_fraction = 0.45;  ///< of a disc's cells that must be unexplained content to accept an item
  int max_items = 32;
};

class GridItemsFinder {
 public:
  /// rows × cols cells of resolution_m; `params` as above (diameter > 0, resolution > 0, sizes > 0, else find()
  /// returns 0).
  GridItemsFinder(int rows, int cols, double resolution_m, const GridItemsParams& params);

  /// Appends to `out` (from out_count on, at most out.size() in total) the centres of the items the grid shows and
  /// `detected` does not. Returns how many were added. NaN cells are not content.
  int find(std::span<const float> occupancy, std::span<const Vec2> detected, std::span<Vec2> out,
           int& out_count) noexcept;

 private:
  int rows_, cols_;
  double res_;
  GridItemsParams p_;
  std::vector<unsigned char> unexplained_;
  std::vector<std::pair<int, int>> disc_;  ///< (dr, dc) of the cells whose centres lie within r of a cell's centre
};

}  // namespace cellmate::perception
