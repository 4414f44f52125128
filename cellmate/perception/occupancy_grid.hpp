// cellmate/perception/occupancy_grid.hpp — occupancy grid of a box's content from depth frames (seed 000, §3.1
// "Occupancy grid"), fused over frames so that the co-worker's forearm is not taken as an item.
//
// Frames. Box frame B: origin at the INNER BOTTOM CORNER of the box, x along the inner length, y along the inner
// width, z up (out of the floor); the inside is [0, L] × [0, W] × [0, H]. The corner (not the centre) is chosen so
// that grid metres are box metres: cell (r, c) covers x ∈ [c·res, (c+1)·res), y ∈ [r·res, (r+1)·res), exactly the
// frame cellmate/placing's Alg. 1 returns its goal and start in (goal_x = (c + D/2)·res). A detector that gives
// the box centre pose converts with world_T_box = world_T_centre · Translation(−L/2, −W/2, −H_floor).
// cols = floor(L / res), rows = floor(W / res): only whole cells, a partial strip at the far walls is left out
// (Alg. 1 treats outside cells as occupied anyway) — unless partial_cell_min < 1. Camera: OpenCV optical frame; pixel
// (u, v) looks along
// ((u + 0.5 − cx)/fx, (v + 0.5 − cy)/fy, 1) (the simulator's convention, cellmate/sim/camera.hpp); depth is metres
// along optical z, 0 = invalid; NaN, Inf, ≤ 0 are skipped.
//
// Per frame (seed 000, §3.1): every valid pixel becomes a point p in B;
//  - pass-through with the detected box: points with (x, y) outside the inner footprint, or within wall_margin_m
//    of an inner wall, are dropped (a camera above the box sees the inner wall faces; those points are the box's
//    border, and Alg. 1 already treats the border as occupied, so marking the edge cells would lose a row of
//    places);
//  - bottom removal: |z| ≤ bottom_margin_m is the floor of the box — FREE evidence for its cell (the floor was
//    seen there, so nothing stands on it); z < −bottom_margin_m is dropped (noise / a hole);
//  - bottom_margin_m < z ≤ H: content — OCCUPIED evidence for its cell after projection to the xy plane;
//  - H < z ≤ H + above_rim_m: something above the rim inside the footprint (an arm reaching over) — not put in the
//    grid, counted as rim points for the nonstatic indicator.
// A cell's measurement for the frame is "occupied" when ≥ min_points_occupied content points fell in it (one
// stray pixel is not an item) and they are ≥ min_occupied_fraction of its points (0 by default), else "free" when a
// floor point did, else none (occluded / not seen: unchanged). One measurement per cell per frame, not per pixel: at
// 640×480 from 1 m a 1 cm cell gets ~40 pixels, and 40 independent updates would make a single frame (e.g. of a
// forearm) decisive.
//
// Bayes filter: seed 000, eq. (1) with prior p(x) = 0.5, i.e. eq. (2): l_t = l_{t−1} + log(p/(1−p)), p = p_occ
// or p_free (inverse measurement model), clamped to [log_odds_min, log_odds_max] so that a cell can change its
// mind within a bounded number of frames. Belief, seed 000 eq. (3) CORRECTED: bel = 1 − 1/(1 + exp l) (the
// logistic of l); the printed 1 − 1/(1 − exp l) leaves [0, 1] for every l ≠ −∞ and divides by zero at l = 0
// (tests/perception/test_occupancy_grid.cpp proves it against the product of the Bayes odds). Unseen cells keep
// the prior 0.5, which Alg. 1 (free = OP < 0.2) treats as not free.
//
// Fusion against non-static objects (seed 000, §3.1: "neglect nonstatic objects … human upper limb"):
//  1. Slow occupancy: p_occ = 0.62 (+0.49 per frame) against a floor of log_odds_min = −2.5: a free cell needs
//     3 consecutive occupied frames to reach OP ≥ 0.2 (2 frames give 0.18), so a forearm dipping into the box for
//     2 frames never blocks a place. Freeing is faster (p_free = 0.3, −0.85 per frame): the arm's trace is gone
//     one or two frames after it leaves, and an item the co-worker removes frees its cells quickly.
//  2. Recent-change detector: a cell whose measurement disagrees with its current state (occupied evidence on a
//     free cell, or free evidence on a not-free one) is "unsettled" for settle_frames frames after that.
//  3. nonstatic() = rim points ≥ nonstatic_min_rim_points, or unsettled cells ≥ nonstatic_min_unsettled_cells.
//     The cell pauses placing while it is true (seed 000 §3.5 / issue 5: pause while the co-worker's hand is in
//     the box); a static new item settles after ~3 frames, a forearm settles once it has left.
// Real time: all buffers are sized at construction; update() allocates nothing (tested). Only the pixels inside
// the image bounding box of the box prism (footprint × [−bottom_margin, H + above_rim]) are visited. Measured
// (bench/bench_placing.cpp, this project's shared 2-core machine under load 7–10, Release, CPU time): 640×480
// frame, camera 1 m above a 40 × 30 cm box 0.14–0.17 ms; camera 0.45 m above it (every pixel projected)
// 0.50–0.67 ms. The pixel pass is branch-free and vectorized (AVX2 clone where available; the same float operations,
// no FMA contraction).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"

namespace cellmate::perception {

struct OccupancyGridSpec {
  double length_m = 0.0;           ///< inner length L (box x)
  double width_m = 0.0;            ///< inner width W (box y)
  double height_m = 0.0;           ///< inner height H (floor to rim)
  double resolution_m = 0.01;      ///< cell side (seed 000 §5: 1 cm)
  double bottom_margin_m = 0.005;  ///< points within this of the floor are floor (free evidence)
  double above_rim_m = 0.25;       ///< how far above the rim points still count as "arm over the box" (forearm height)
  double wall_margin_m = 0.003;    ///< points this close to an inner wall are wall, not content (dropped)
  double p_occ = 0.62;             ///< inverse measurement model, occupied evidence
  double p_free = 0.30;            ///< inverse measurement model, free evidence
  double log_odds_min = -2.5;      ///< clamp (OP 0.076)
  double log_odds_max = 3.0;       ///< clamp (OP 0.953)
  int min_points_occupied = 2;     ///< content points needed in a cell for an occupied measurement
  /// And at least this share of the cell's points (content / (content + floor)); 0: any share (as before).
  /// A 60 mm item off the 1 cm lattice touches 7 cells across, its two edge cells covering one cell between them:
  /// with 0.5 the grid shows the six it mostly covers on the side the camera sees the floor beside it, and Alg. 1's
  /// D = 6 subgrid fits next to it (docs/box_filling.md). Cells whose floor is hidden (shadows) stay as before.
  double min_occupied_fraction = 0.0;
  /// A strip at the far walls narrower than a cell gets a column (row) of its own when it is at least this share of
  /// a cell wide; 1: whole cells only (as before). Such a cell reaches past the wall; points beyond the wall are
  /// dropped as everywhere. 0.5 lets Alg. 1 use the last 7 mm of a 257 mm inside (a 26th column; docs/box_filling.md).
  double partial_cell_min = 1.0;
  int settle_frames = 3;                  ///< a cell is unsettled for this many frames after a disagreeing measurement
  int nonstatic_min_rim_points = 30;      ///< rim points that make the frame nonstatic
  int nonstatic_min_unsettled_cells = 1;  ///< unsettled cells that make the grid nonstatic
  double free_threshold = 0.2;            ///< OP below this is free (seed 000 §3.2), for the change detector
  /// Carving (cellmate, not in the seed; 0 = off): a cell whose floor was not seen in a frame (the wall between it
  /// and the camera hides the strip along the near wall: 0.08 m × 0.30 / 0.95 ≈ 2.5 cm in box_filling.yaml, where
  /// it cost the box a row of places) gets free evidence when the pixel looking at its centre at this height sees
  /// past that point by carve_margin_m: nothing that tall stands there. Set it below the items' height.
  double carve_height_m = 0.0;
  double carve_margin_m = 0.005;
  /// Also carve the cells whose floor the box's own walls hide from the camera (the segment from the camera to the
  /// cell's floor centre crosses the rim height outside the inner footprint). false (box_filling's fill mode): only
  /// the cells that content hides are carved — an item taken out from behind a row keeps its cells "occupied" in
  /// that row's shadow otherwise (~2.2 cm behind a 5 cm shell 1 m under the camera), and a box the co-worker
  /// emptied stays full (tests/cells/box_filling_resume.sh) — while the strip behind the near wall keeps the prior,
  /// as with carving off.
  bool carve_wall_shadow = true;
};

/// nullptr when usable, otherwise why not (static text).
const char* validate(const OccupancyGridSpec& spec) noexcept;

/// One depth frame and the poses it is seen from.
struct DepthFrameView {
  std::span<const float> depth;  ///< row-major, index v·width + u, metres along optical z
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< pixel centre convention above
  Iso3 world_T_camera = Iso3::Identity();
  Iso3 world_T_box = Iso3::Identity();  ///< detected box pose (frame B above)
};

enum class OccupancyUpdateResult : std::uint8_t {
  kOk,
  kInvalidImage,       ///< size ≤ 0, or depth.size() ≠ width·height
  kInvalidIntrinsics,  ///< fx, fy not finite > 0, or cx, cy not finite
  kInvalidPose,        ///< a pose with NaN/Inf or a non-rotation
};
const char* to_string(OccupancyUpdateResult r) noexcept;

/// What the last update saw.
struct OccupancyUpdateStats {
  int valid_pixels = 0;    ///< finite depth > 0, within the image region of interest of the box
  int content_points = 0;  ///< above the bottom margin, below the rim, inside the footprint
  int floor_points = 0;    ///< within the bottom margin
  int rim_points = 0;      ///< above the rim over the footprint
  int occupied_measurements = 0, free_measurements = 0;  ///< cells
  int carved_cells = 0;       ///< of the free measurements: cells whose floor was hidden, free by carving
  int wall_shadow_cells = 0;  ///< of the cells without points: those whose floor a wall hides (not carved if off)
  int unsettled_cells = 0;
  bool nonstatic = false;
};

class OccupancyGrid {
 public:
  /// Validates the spec and sizes every buffer.
  static Result<OccupancyGrid> create(const OccupancyGridSpec& spec);

  /// Fuses one depth frame (seed 000 §3.1, eqs. (2)–(3)). No heap allocation. On a non-kOk result the grid is
  /// unchanged.
  OccupancyUpdateResult update(const DepthFrameView& frame) noexcept;

  /// All cells back to the prior (log odds 0, OP 0.5), change detector cleared.
  void reset() noexcept;
  /// Carving (carve_height_m > 0) on or off from the next update; on at construction. box_filling's fill mode
  /// carves only while it holds a full box.
  void set_carving(bool on) noexcept { carving_ = on; }
  bool carving() const noexcept { return carving_ && spec_.carve_height_m > 0; }

  int rows() const noexcept { return rows_; }
  int cols() const noexcept { return cols_; }
  double resolution_m() const noexcept { return spec_.resolution_m; }
  const OccupancyGridSpec& spec() const noexcept { return spec_; }
  /// OP = bel per cell, row-major (r·cols + c) — what cellmate::placing::GridView::occupancy wants.
  std::span<const float> probabilities() const noexcept { return belief_; }
  float probability(int r, int c) const noexcept { return belief_[index(r, c)]; }
  float log_odds(int r, int c) const noexcept { return log_odds_[index(r, c)]; }
  bool unsettled(int r, int c) const noexcept { return settle_[index(r, c)] > 0; }
  /// True while something moves in or over the box (see the header comment): the cell should not place.
  bool nonstatic() const noexcept { return stats_.nonstatic; }
  const OccupancyUpdateStats& last_stats() const noexcept { return stats_; }
  long frames() const noexcept { return frames_; }

  /// seed 000, eq. (3) corrected: bel = 1 − 1/(1 + exp l), evaluated without overflow.
  static double belief_from_log_odds(double l) noexcept;
  /// log(p / (1 − p)), the increment of eq. (2).
  static double log_odds_from_probability(double p) noexcept;

 private:
  explicit OccupancyGrid(const OccupancyGridSpec& spec);
  std::size_t index(int r, int c) const noexcept { return std::size_t(r) * std::size_t(cols_) + std::size_t(c); }

  OccupancyGridSpec spec_;
  int rows_ = 0, cols_ = 0;
  float inc_occ_ = 0, inc_free_ = 0;
  std::vector<float> log_odds_, belief_;
  std::vector<std::uint32_t> hits_;   // per frame and cell: [2k] floor points, [2k + 1] content points
  std::vector<std::uint8_t> settle_;  // frames left unsettled
  OccupancyUpdateStats stats_;
  long frames_ = 0;
  bool carving_ = true;
};

}  // namespace cellmate::perception
