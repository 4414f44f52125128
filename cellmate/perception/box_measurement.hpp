// cellmate/perception/box_measurement.hpp — the bench and an open-top box of unknown size on it, measured from
// the depth frames of a calibrated camera looking down (issue 20 §1: "the box's size and pose are measured from
// the depth data as seed 000 §3.1 says"; BoxDetector then follows a box whose size is known).
//
// Contract: `BoxMeasurer::create(params)` refuses bad parameters (validate() names the field); `measure(depth,
// camera)` takes one depth frame (camera.width × camera.height, m along optical z, 0 / NaN / Inf invalid) and
// returns a BoxMeasurement with a status and a one-line reason, like BoxDetection:
//   kFound        the box is measured; the values are the median over the last frames_fused consistent frames
//   kOccluded     something stands above the rim inside the footprint (the co-worker's forearm, seed 000 §3.5):
//                 this frame's own values are reported (pose_valid), the fused history is left as it was
//   kNotFound     no table plane, or no component of the scene looks like an open-top box in the size ranges
//   kInvalidInput bad camera, empty image, wrong size, or no valid depth pixel at all
// Parameters are ranges only (table height, workspace, box size, wall and floor thickness): no expected box.
// Buffers are sized on the first frame of a given size; later frames of that size allocate nothing (tested).
//
// How (seed 000 §3.1's pass-through, segmentation, centre and principal axes, corners), per frame:
//   1. Table: world z of the valid points in the workspace whose z lies in [table_z_min_m, table_z_max_m] →
//      1 mm histogram, its mode (5-bin window) is the first estimate; then a least-squares plane z = a·x + b·y + c
//      through the points within table_band_m of it, refitted once on its own inliers. Heights below are above
//      this plane (the box stands on it); tilt > max_table_tilt_rad is kNotFound (a mis-calibrated camera).
//   2. Pass-through: heights in [cut_height_m, max_height_m + rim_band_m] — the box floor and
//      the table drop out, the box becomes a ring of wall points (plus items and what stands on the table).
//   3. Segmentation: 8-connected components on the image grid (flood fill).
//   4. Rim height candidates per component: 2 mm height histogram; up to six peaks in [min_height_m,
//      max_height_m]. The rim is one such peak (its top faces are flat); item tops and an arm make others.
//   5. For each candidate: rim points |height − h| ≤ rim_band_m → the minimum-area bounding rectangle in xy
//      (1°, then 0.05° steps) gives the first axis, then the axis is re-fitted from the four walls as lines sharing
//      one direction (as BoxDetector), extents along it, repeated until the axis settles. Accepted when length/width
//      lie in the ranges, the rim points form a ring (their density inside the rectangle inset by max_wall_m + 5 mm is
//      below 0.2 × the density on the ring: a solid slab, a lid or a tray of item tops fails) and cover ≥
//      min_perimeter_coverage of the perimeter in 1 cm bins (an arm over a corner hides a part). In a component the
//      highest accepted peak wins, across components the best coverage.
//   6. Edges, per side: rim-band points assigned to their nearest side; the outer edge is the 98th percentile of
//      their outward offsets (centre and L × W from the four); the inner edge per 2 cm wall segment is its
//      innermost rim-band point, the wall thickness the median over segments, then over sides. The axis and the
//      outer edges are then re-fitted from the wall points only (inward ≤ wall + 3 mm).
//   7. Floor: the median height of the points below cut_height_m inside the rectangle inset by wall + 1 cm.
//   8. Occlusion (points higher than rim + occluder_margin_m inside the footprint) and the four corners' support
//      (a rim point within corner_tolerance_m, seed 000 §3.1) as BoxDetector.
//   9. Fusion: a found, unoccluded frame whose size and pose agree with the current median (fuse_tolerance_m,
//      fuse_rotation_rad) joins the history (the last fuse_frames frames); one that does not restarts it (the
//      box was moved or exchanged). Every reported value is the median over the history.
//
// Choices the seed leaves open, and why:
//  - The table is found, not given: the camera is calibrated (world z up), the bench is the dominant horizontal
//    surface in the workspace. A 1 mm mode then a plane fit: the mode ignores the box floor (5 mm up) and the
//    floor of the room; the plane fit uses every inlier (mean, sub-mm).
//  - Rim height from a height peak, not the component's top: an arm above the rim or an item sticking out would
//    be the top; the ring test tells the rim from item tops and lids.
//  - Outer edges from percentiles of the wall points in the rim band, not the extremes: walls facing away from
//    the camera show their outer face (exact outer edge), walls facing it only their top (outermost sample up to
//    one pixel footprint inside the edge); the 98th percentile drops noise outliers and keeps the edge.
//  - Wall thickness from the rim band's width seen from above (outer − inner edge of the rim-band points per
//    side, median of the four sides): a wall facing the camera shows its inner face (exact inner edge), one facing
//    away its top only. Items standing against a wall do not reach the rim band unless they are as tall as the box.
//  - Floor thickness from the floor's height (the inner floor seen through the open top), NaN when the box is
//    full (floor_valid false).
//  - fuse_frames = 5 by default: at 30 Hz that is 0.17 s, the median of 5 halves the per-frame scatter of the
//    pixel-quantised edges and rejects one odd frame (an arm entering), and a box that is moved restarts it.
//
//  - First axis from the minimum-area rectangle, not seed 000's principal components: on the simulator's frame
//    of scenarios/box_filling.yaml the walls facing away from the camera (outer faces seen) hold most rim-band
//    points and PCA of that uneven ring was 30° off; the hull's rectangle does not depend on the density.
//  - The rim is the highest height peak whose points form a ring: the walls' faces make rings at every height
//    below it.
//
// Measured accuracy (worst case; tests/perception/test_box_measurement.cpp: 640×480, f = 570 px, 1 m above the
// table, 1.5 mm σ depth noise, 0.5 % dropouts, boxes 0.26×0.20×0.08, 0.34×0.24×0.10, 0.20×0.16×0.06 at yaws
// 10°, −35°, 0° on tables at 0.75, 0.72, 0.80 m): single frame size 1.2 mm, rim height 0.5 mm, table 0.2 mm,
// yaw 0.02°, centre 0.3 mm, wall 0.4 mm, floor 0.2 mm; median of 5 frames about the same (size 1.1 mm). With items
// inside (one 5 mm below the rim in a corner) and clutter beside: size 0.2 mm, wall 0.4 mm; arm over a corner
// (kOccluded, this frame): size 0.3 mm. At 320×240 (the cell's depth_stride 2): size 1.2 mm, wall 0.3 mm.
// On the simulator's top_depth frame (tests/sim/test_box_measurement_sim.cpp): size 1.9 mm, rim 0.7 mm, table
// 0.3 mm, yaw 0.03°, wall 0.9 mm, floor 0.3 mm. Asserted: size ±3 mm, rim ±2 mm, table ±2 mm, yaw ±0.5°,
// centre ±3 mm, wall ±2 mm, floor ±2 mm.
// Weak: an item standing against a wall whose top reaches the rim band can still bias the wall and its segment
// (the medians drop it while it covers less than half a wall); a box full to the brim fails the open-top test;
// the table is assumed to be the dominant surface in the workspace, within max_table_tilt_rad of horizontal.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/perception/box_detection.hpp"
#include "cellmate/perception/depth.hpp"

namespace cellmate::perception {

struct BoxMeasurerParams {
  // Where the bench top may be (world z, m) and where boxes may stand (world xy).
  double table_z_min_m = 0.40;
  double table_z_max_m = 1.20;
  Vec2 workspace_min = Vec2(-10, -10);
  Vec2 workspace_max = Vec2(10, 10);

  // Box size ranges (outer, m): length is the long side.
  double min_length_m = 0.10, max_length_m = 0.60;
  double min_width_m = 0.06, max_width_m = 0.50;
  double min_height_m = 0.04, max_height_m = 0.30;  ///< rim above the table
  double max_wall_m = 0.015;                        ///< wall thickness upper bound
  double max_floor_m = 0.015;                       ///< floor thickness upper bound

  // Pass-through and bands (noise-dependent).
  double cut_height_m = 0.02;  ///< above the table: lower points are table or box floor (> max_floor_m)
  double table_band_m = 0.004;
  double rim_band_m = 0.006;
  double max_table_tilt_rad = 2.0 * M_PI / 180.0;
  int min_table_pixels = 1000;
  int min_cluster_pixels = 200;
  int min_rim_points = 50;
  double min_perimeter_coverage = 0.6;
  double corner_tolerance_m = 0.015;

  // Occlusion (seed 000 §3.5).
  double occluder_margin_m = 0.03;
  int min_occluder_pixels = 30;

  // Frame sign (as BoxDetectorParams).
  Vec3 reference_x = Vec3::UnitX();
  bool follow_previous = true;

  // Fusion over frames.
  int fuse_frames = 5;  ///< 1 … kMaxFuseFrames
  double fuse_tolerance_m = 0.01;
  double fuse_rotation_rad = 2.0 * M_PI / 180.0;
};
inline constexpr int kMaxFuseFrames = 15;

/// Checks ranges and finiteness; the message names the first bad field.
Status validate(const BoxMeasurerParams& p);

struct BoxMeasurement {
  bool found = false;  ///< status == kFound
  BoxStatus status = BoxStatus::kNotFound;
  const char* reason = "no frame yet";  ///< static string, one line
  bool pose_valid = false;              ///< the box values below are meaningful (kFound, kOccluded)
  bool table_valid = false;             ///< table_z_m, table_tilt_rad meaningful
  double table_z_m = 0;                 ///< world z of the table plane at the box centre (else at the workspace)
  double table_tilt_rad = 0;
  Iso3 world_T_box = Iso3::Identity();  ///< BoxDetector's Σ_B: bottom centre on the table, x long side, z up
  double length_m = 0, width_m = 0;     ///< outer, length ≥ width
  double height_m = 0;                  ///< rim above the table
  bool wall_valid = false;
  double wall_m = 0;  ///< wall thickness
  bool floor_valid = false;
  double floor_m = 0;  ///< inner floor height above the table (floor thickness)
  std::array<Vec3, 4> corners{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  ///< outer corners at rim height: (+x,+y) (−x,+y) (−x,−y) (+x,−y)
  std::array<bool, 4> corner_supported{};
  int frames_fused = 0;  ///< frames in the median (kFound); 1 for kOccluded (this frame only)
  bool settled = false;  ///< frames_fused ≥ fuse_frames
  // Diagnostics.
  int table_pixels = 0, roi_pixels = 0, cluster_pixels = 0, rim_points = 0, floor_points = 0, occluder_pixels = 0;
  double perimeter_coverage = 0;
};

class BoxMeasurer {
 public:
  static Result<BoxMeasurer> create(const BoxMeasurerParams& params);

  /// One frame; the result refers to this object's storage and stays valid until the next call.
  const BoxMeasurement& measure(const DepthSpan& depth, const PinholeCamera& camera) noexcept;

  const BoxMeasurement& last() const noexcept { return out_; }
  const BoxMeasurerParams& params() const noexcept { return p_; }
  /// Forgets the fused history and the previous frame sign.
  void reset() noexcept { history_n_ = 0, have_previous_ = false; }

 private:
  BoxMeasurer() = default;
  struct Rect {
    Vec2 centre = Vec2::Zero();
    Vec2 axis = Vec2::UnitX();
    double length = 0, width = 0;
  };
  struct Frame {  // one frame's measurement, in the fused quantities
    double cx, cy, yaw, length, width, height, wall, floor, table_z, tilt;
    bool wall_ok, floor_ok;
  };
  bool fit_rim(int begin, int end, double h, const Rect* gate, const Vec2* axis, Rect& r, int& n) const noexcept;
  // `inward`: only points at most this far inside the outer edges.
  bool wall_direction(int begin, int end, double h, const Rect& r, double inward, Vec2& axis) const noexcept;
  // Ring test and perimeter coverage of the rim points at h against r.
  bool ring(int begin, int end, double h, const Rect& r, double& coverage) const noexcept;
  // Outer edges from per-side percentiles of the wall points (inward ≤ `inward`); updates r.
  void outer_edges(int begin, int end, double h, double inward, Rect& r) noexcept;
  // Wall thickness from the inner edges (median over wall segments and sides); false when unknown.
  bool thickness(int begin, int end, double h, const Rect& r, double& wall) const noexcept;
  bool fit_table() noexcept;
  double table_at(double x, double y) const noexcept {
    return plane_[0] * (x - pc_.x()) + plane_[1] * (y - pc_.y()) + plane_[2];
  }
  void fail(BoxStatus s, const char* reason) noexcept;
  void publish(const Frame& f, double coverage) noexcept;

  BoxMeasurerParams p_;
  BoxMeasurement out_;
  bool have_previous_ = false;
  Vec2 previous_x_ = Vec2::UnitX();
  std::array<Frame, kMaxFuseFrames> history_{};
  int history_n_ = 0, history_head_ = 0;
  double plane_[3] = {0, 0, 0};
  Vec2 pc_ = Vec2::Zero();  // plane's xy reference
  // Sized at create.
  std::vector<int> table_hist_, height_hist_;
  // Per-frame workspaces (sized on the first frame of a given size).
  int w_ = 0, h_ = 0;
  std::vector<float> ax_, by_;       // ray slopes per column / row
  std::vector<float> x_, y_, z_;     // world point per pixel; z_ becomes height above the table plane
  std::vector<std::uint8_t> mask_;   // 0 = dropped, 1 = kept, 2 = visited
  std::vector<std::int32_t> queue_;  // flood-fill order; each component is a contiguous range
  std::vector<float> scratch_;       // per-side offsets, floor heights
  mutable std::vector<Vec2> hull_;   // fit_rim: the rim points, then their convex hull (sized with the image)
};

}  // namespace cellmate::perception
