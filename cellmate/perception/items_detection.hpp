// cellmate/perception/items_detection.hpp — items lying in the box, from the top-view grey image.
//
// Seed 000, §3.1 "Items detection": the box content is recognised by a two-dimensional geometric approach with
// a priori known shapes; circular items (gears, motor shells) by Canny edge detection followed by the Hough
// circle detector (Hough gradient method); "the software architecture allows simple integration of different
// shape detectors"; the items found in the image are mapped to 3-D (and then into the occupancy grid).
//
// Here:
//   - ShapeDetector is the interface a shape detector implements (detect() on a grey image inside a mask);
//     HoughCircleDetector is the seed's. cv::HoughCircles(HOUGH_GRADIENT) *is* the seed's two stages: it runs
//     cv::Canny(image, max(1, canny_high / 2), canny_high) itself and votes for centres along the Sobel gradient at
//     each edge pixel, so the grey image (not an edge map, which would lose the gradient directions) goes in.
//   - ItemsDetector masks the image to the box opening (the box rectangle at rim height, projected, inset by the
//     wall thickness and a margin), searches a pixel-radius range derived from the expected metric radius range
//     at the box's distance, maps each candidate centre to 3-D with the depth image (median of a small window at
//     the centre: the item's top) and the camera pose, then into box coordinates Σ_B (box_detection.hpp), and
//     rejects candidates whose metric radius is outside [min_radius_m, max_radius_m] or whose centre lies
//     outside the opening.
//
// Image coordinates: OpenCV reports centres with pixel centres at integers; ShapeCandidate keeps that
// convention, DetectedItem holds the simulator's (edges at integers, +0.5), see depth.hpp.
//
// Allocation: the detector owns its workspaces (mask, blurred image, circle list, item list with a fixed
// capacity). OpenCV's HoughCircles allocates internally on every call (its accumulator, edge and point lists);
// the count per call is measured in tests/perception/test_items_detection.cpp, not claimed to be zero.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/perception/depth.hpp"

namespace cellmate::perception {

enum class ShapeKind : std::uint8_t { kCircle, kOther };

/// One shape found in an image (OpenCV pixel convention: pixel centres at integer coordinates).
struct ShapeCandidate {
  ShapeKind kind = ShapeKind::kCircle;
  double u = 0, v = 0;   ///< centre, px
  double radius_px = 0;  ///< circle radius, or half the enclosing square's side for other shapes
  double score = 0;      ///< detector-specific confidence (Hough: accumulator rank order, 0 = best)
};

/// A shape detector over a grey image (seed 000 §3.1: "simple integration of different shape detectors").
class ShapeDetector {
 public:
  virtual ~ShapeDetector() = default;
  /// Appends the shapes whose centre lies where `mask` (CV_8UC1, same size as `grey`, non-zero = search) is set,
  /// searching radii in [min_radius_px, max_radius_px], inside `roi` (clipped to the image). `out` is cleared
  /// first; at most out.capacity() candidates are kept when capacity > 0. Returns false on unusable input.
  virtual bool detect(const cv::Mat& grey, const cv::Mat& mask, const cv::Rect& roi, double min_radius_px,
                      double max_radius_px, std::vector<ShapeCandidate>& out) = 0;
  virtual const char* name() const noexcept = 0;
};

struct HoughCircleParams {
  int blur_kernel_px = 5;  ///< Gaussian pre-blur (odd; 1 = none): Hough on raw noise finds false centres
  double blur_sigma_px = 1.2;
  double dp = 1.0;                      ///< accumulator resolution (1 = image resolution)
  double canny_high = 90.0;             ///< Canny upper threshold (lower = half), HoughCircles' param1
  double accumulator_threshold = 22.0;  ///< votes needed for a centre, HoughCircles' param2
  double min_dist_factor = 1.6;         ///< minimum centre distance = factor · min_radius_px (touching items ≈ 2)
};

/// Canny + Hough circles (cv::HoughCircles, HOUGH_GRADIENT).
class HoughCircleDetector final : public ShapeDetector {
 public:
  explicit HoughCircleDetector(const HoughCircleParams& p = {}) : p_(p) {}
  bool detect(const cv::Mat& grey, const cv::Mat& mask, const cv::Rect& roi, double min_radius_px, double max_radius_px,
              std::vector<ShapeCandidate>& out) override;
  const char* name() const noexcept override { return "hough_circles"; }
  const HoughCircleParams& params() const noexcept { return p_; }

 private:
  HoughCircleParams p_;
  cv::Mat blurred_;
  std::vector<cv::Vec3f> circles_;
};

struct ItemsDetectorParams {
  double min_radius_m = 0.025;  ///< expected item radius range (motor shells of the seed's experiments)
  double max_radius_m = 0.045;
  double radius_search_margin = 0.3;  ///< pixel search range = metric range at the box distance, ±30 %
  double wall_thickness_m = 0.005;    ///< the opening is the box rectangle inset by this …
  double mask_inset_m = 0.0;          ///< … plus this
  int depth_window_px = 2;            ///< centre depth = median over (2r+1)² pixels
  /// When the centre has no valid depth: the item top is taken at this height above the box bottom (m).
  double fallback_top_height_m = 0.0;
  int max_items = 64;
};
Status validate(const ItemsDetectorParams& p);

struct DetectedItem {
  ShapeKind kind = ShapeKind::kCircle;
  double u = 0, v = 0, radius_px = 0;  ///< image, simulator convention (edges at integers)
  Vec3 world_p = Vec3::Zero();         ///< centre of the item's top, world frame
  Vec3 box_p = Vec3::Zero();           ///< the same in the box frame Σ_B
  double radius_m = 0;
  bool depth_valid = true;  ///< false: fallback height used
};

enum class ItemsStatus : std::uint8_t { kOk, kInvalidInput, kDetectorFailed };

struct ItemsDetection {
  ItemsStatus status = ItemsStatus::kInvalidInput;
  const char* reason = "no frame yet";
  std::vector<DetectedItem> items;  ///< capacity max_items, never grown
  int candidates = 0;               ///< shapes the detector returned
  int rejected_radius = 0;          ///< metric radius outside the range
  int rejected_outside = 0;         ///< centre outside the box opening (or behind the camera)
  bool truncated = false;           ///< more than max_items accepted
};

/// The box as items detection needs it: Σ_B (box_detection.hpp) and its outer length/width/height.
struct BoxGeometry {
  Iso3 world_T_box = Iso3::Identity();
  double length_m = 0, width_m = 0, height_m = 0;
};

class ItemsDetector {
 public:
  /// `detector` null: HoughCircleDetector with default parameters.
  static Result<ItemsDetector> create(const ItemsDetectorParams& params,
                                      std::unique_ptr<ShapeDetector> detector = nullptr);

  /// One frame: grey and depth must be the camera's size (depth may be empty: every item then uses the
  /// fallback height). The result stays valid until the next call.
  const ItemsDetection& detect(const GreySpan& grey, const DepthSpan& depth, const PinholeCamera& camera,
                               const BoxGeometry& box) noexcept;

  const ItemsDetection& last() const noexcept { return out_; }
  /// The last mask (CV_8UC1, 255 inside the box opening), for inspection.
  const cv::Mat& mask() const noexcept { return mask_; }
  ShapeDetector& shape_detector() noexcept { return *shape_; }

 private:
  ItemsDetector() = default;
  ItemsDetectorParams p_;
  std::unique_ptr<ShapeDetector> shape_;
  ItemsDetection out_;
  cv::Mat mask_;
  std::vector<ShapeCandidate> cand_;
};

}  // namespace cellmate::perception
