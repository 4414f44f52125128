// cellmate/perception/box_detection.hpp — the box (open-top container) on the table, from one depth image.
//
// Seed 000, §3.1 "Box Detection": a pass-through filter keeps the points of the region of interest
// (d ≤ d_threshold, d_threshold = camera–table distance), a segmentation clusters them, the cluster with the
// box's geometry gives the centre and principal axes, four candidate corners follow from the box dimensions, and
// the detection is positive when at least one point lies near each candidate corner. §3.5: "a successful box
// detection is given only when static objects are perceived" — points above the rim inside the footprint (the
// co-worker's forearm) make the result kOccluded so that the cell pauses.
//
// How it is done here (on the organised depth image, no point-cloud library; ARCHITECTURE.md):
//   1. Pass-through: valid depth (finite, > 0), d ≤ d_threshold_m when set (the seed's form, for a camera looking
//      straight down), and — the general form for a tilted camera — world height above the table top in
//      [min_height_m, max_height_m], optionally inside workspace xy bounds. The box floor lies below min_height_m
//      and drops out, so the box becomes a ring of wall points (plus items and whatever stands on the table).
//   2. Segmentation: 8-connected components of the kept pixels (flood fill over the image grid).
//   3. For each large component, its *rim* points — world height within rim_band_m of the box height — give the
//      centre and the principal axes by PCA in the table (xy) plane; why the rim only: items inside the box would
//      pull the centroid and tilt the axes, the rim is the box alone. The extents along the axes give the measured
//      length and width. PCA gives the first estimate only: the axis is then re-fitted from the four walls as
//      lines sharing one direction, and centre and extents re-measured along it from the rim points within
//      dimension_tolerance_m of the expected rectangle (dropping a forearm crossing the rim, a neighbouring
//      object), repeated until the axis settles. Why: PCA alone was off by 1.1° on a box turned 30° (uneven
//      sampling of the walls) and by ~9° with one corner hidden; the wall fit by 0.01° and < 2° respectively
//      (tests/perception/test_box_detection.cpp). The component whose extents match the expected length and
//      width best (each within dimension_tolerance_m) is the box.
//   4. Candidate corners: centre ± L/2 x ± W/2 y at rim height (expected or measured L, W); each needs a rim point
//      within corner_tolerance_m (xy distance), otherwise the detection is negative with the corner's index.
//   5. Occlusion: valid points higher than rim + occluder_margin_m whose xy lies inside the footprint (inset by
//      occluder_inset_m); min_occluder_pixels of them make the result kOccluded (pose still reported).
//
// Box frame Σ_B (world_T_box): origin at the bottom centre, on the table top (z = table_z_m); z = world +z (the
// table is horizontal); x along the long side; y = z × x. PCA leaves x's sign open: x is chosen to make a
// non-negative dot product with the previous found detection's x (follow_previous) or else reference_x, so a
// box rotated by less than 90° between frames keeps its frame, and the first frame is deterministic.
//
// Cost: 1.7 ms CPU per 640×480 frame (bench/bench_perception.cpp). Real-time: all buffers are sized on the first frame
// of a given size; later frames of that size allocate nothing (tested). NaN/Inf depth is invalid. Bad input gives
// status kInvalidInput and a reason, never a crash.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/perception/depth.hpp"

namespace cellmate::perception {

struct BoxDetectorParams {
  // The expected box (outer dimensions, m): length ≥ width > 0, height > 0.
  double length_m = 0.40;
  double width_m = 0.30;
  double height_m = 0.12;
  double table_z_m = 0.75;  ///< world z of the table top the box stands on

  // Pass-through (step 1).
  double d_threshold_m = 0.0;  ///< keep depth ≤ this (seed 000 §3.1); 0 disables (use the heights below)
  double min_height_m = 0.02;  ///< above the table top: lower points are table or box floor
  double max_height_m = 0.60;  ///< above the table top
  bool use_workspace = false;  ///< also keep only points with workspace_min ≤ xy ≤ workspace_max
  Vec2 workspace_min = Vec2(-1e9, -1e9);
  Vec2 workspace_max = Vec2(1e9, 1e9);

  // Segmentation and matching (steps 2–3).
  int min_cluster_pixels = 200;         ///< smaller components are noise
  int min_rim_points = 50;              ///< a box component needs at least this many rim points
  double rim_band_m = 0.015;            ///< rim points: |height − height_m| ≤ this
  double dimension_tolerance_m = 0.03;  ///< measured vs expected length / width

  // Corners (step 4).
  double corner_tolerance_m = 0.015;
  bool corners_from_measured = false;  ///< candidate corners from measured (true) or expected (false) L, W

  // Occlusion (step 5).
  double occluder_margin_m = 0.03;
  double occluder_inset_m = 0.01;
  int min_occluder_pixels = 30;

  // Frame sign (see the header comment).
  Vec3 reference_x = Vec3::UnitX();
  bool follow_previous = true;

  // "Moved" flag: pose change against the previous found detection beyond these.
  double moved_translation_m = 0.005;
  double moved_rotation_rad = 2.0 * M_PI / 180.0;
};

/// Checks ranges and finiteness; the message names the first bad field.
Status validate(const BoxDetectorParams& p);

enum class BoxStatus : std::uint8_t {
  kFound,         ///< positive detection, nothing above the rim inside the footprint
  kOccluded,      ///< the box is there but something stands above its rim (non-static scene): pause
  kNotFound,      ///< no cluster matched, or a candidate corner had no point near it (reason says which)
  kInvalidInput,  ///< bad camera or image (reason says what)
};
const char* to_string(BoxStatus s) noexcept;

struct BoxDetection {
  bool found = false;  ///< status == kFound
  BoxStatus status = BoxStatus::kNotFound;
  const char* reason = "no frame yet";  ///< static string, one line
  bool pose_valid = false;              ///< world_T_box and the measurements below are meaningful (kFound, kOccluded)
  Iso3 world_T_box = Iso3::Identity();  ///< Σ_B, see the header comment
  double length_m = 0, width_m = 0, height_m = 0;  ///< measured: extents of the rim points, rim height above table
  std::array<Vec3, 4> corners{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  ///< candidate corners (world, rim height): (+x,+y) (−x,+y) (−x,−y) (+x,−y)
  std::array<bool, 4> corner_supported{};  ///< a rim point within corner_tolerance_m
  bool moved = false;                      ///< pose changed beyond moved_* since the previous found detection
  int roi_pixels = 0;                      ///< pixels kept by the pass-through
  int cluster_pixels = 0;                  ///< pixels of the chosen component
  int rim_points = 0;                      ///< rim points used for the final PCA
  int occluder_pixels = 0;                 ///< points above the rim inside the footprint
};

class BoxDetector {
 public:
  /// Fails on invalid parameters.
  static Result<BoxDetector> create(const BoxDetectorParams& params);

  /// One frame: `depth` must be camera.width × camera.height. The result refers to this object's storage and
  /// stays valid until the next call.
  const BoxDetection& detect(const DepthSpan& depth, const PinholeCamera& camera) noexcept;

  const BoxDetection& last() const noexcept { return out_; }
  const BoxDetectorParams& params() const noexcept { return p_; }
  /// Forgets the previous detection (frame sign falls back to reference_x; `moved` is not reported).
  void reset() noexcept { have_previous_ = false; }

 private:
  BoxDetector() = default;
  struct Fit {
    Vec2 centre = Vec2::Zero();
    Vec2 axis = Vec2::UnitX();  // major axis (unit)
    double length = 0, width = 0, height = 0;
    int n = 0;
  };
  // PCA + extents of the rim points of queue_[begin, end). With `gate`, only points within the expected
  // rectangle around `gate` grown by dimension_tolerance_m count. False when too few rim points.
  // With `axis`, PCA is skipped and the extents are taken along it.
  bool fit_rim(int begin, int end, const Fit* gate, const Vec2* axis, Fit& fit) const noexcept;
  // The long-side direction from the four walls fitted as lines with one shared direction (see the .cpp).
  bool wall_direction(int begin, int end, const Fit& fit, Vec2& axis) const noexcept;
  void fail(BoxStatus s, const char* reason) noexcept;

  BoxDetectorParams p_;
  BoxDetection out_;
  bool have_previous_ = false;
  Iso3 previous_ = Iso3::Identity();
  // Per-frame workspaces (sized on the first frame of a given size).
  int w_ = 0, h_ = 0;
  std::vector<float> ax_, by_;       // ray slopes per column / row
  std::vector<float> x_, y_, z_;     // world point per pixel (z = height above the table top)
  std::vector<std::uint8_t> mask_;   // 0 = dropped, 1 = kept, 2 = visited
  std::vector<std::int32_t> queue_;  // flood-fill order; each component is a contiguous range
};

}  // namespace cellmate::perception
