// cellmate/perception/hand_detection.hpp — seed 004 §7.2 (L357–375), §8.2 (L424): the operator's white-gloved hand
// around the insertion tool, from one 1024×768 8-bit grey image, and the "ball inserted" event.
//
// Contract: construct with validate_params()-checked HandDetectionParams (the buffers for that image size are
// allocated there); `step(const Input&, Output&) noexcept` once per frame; never throws (an OpenCV exception is
// caught and reported as kInternalError). Bad input (no data, wrong size, valid == false) → status kInvalidInput,
// d_h undefined and stop = true (a camera that does not see cannot say the hand is away).
//
// The pipeline, L369–373 (how steps 1–3 and 5 are computed: below the list):
//   1. Gaussian filter, kernel gaussian_kernel_px² (default 5×5), σ = gaussian_sigma_px (default 0: OpenCV's
//      0.3((k − 1)/2 − 1) + 0.8 = 1.1 px for k = 5). Seed silent on both (L369): the smallest kernel that
//      averages out the single-pixel sensor noise without blurring the glove's outline by more than 2 px.
//   2. Fixed threshold (L370): white where the blurred grey > threshold (default 128). Seed silent on the value:
//      L363 assumes a white glove over a black floor, so mid-scale separates them with the widest margin either way.
//   3. One erosion and two dilations (L371), 3×3 square structuring element (seed silent: the smallest), so a
//      speck of ≤ 2×2 px disappears and the glove's gaps of up to 2 px (between fingers) close.
//   4. The annulus (L365): only pixels with annulus_min_px ≤ |p − A| ≤ annulus_max_px (180 and 750 px, L424) are
//      kept — applied after the morphology, so no blob leaks into the excluded disc around the tool.
//   5. Blob sizes (L372), 8-connectivity: by default (Labeling::kRuns) cellmate's own run-length labelling — the
//      white runs of each row, joined to the 8-adjacent runs of the row above by union–find, sizes summed per root —
//      on arrays sized at construction: no allocation, and one pass over the bytes with 8 black pixels skipped at a
//      time, where cv::connectedComponentsWithStats (Labeling::kOpenCv, kept as the reference: the tests check both
//      agree) labels every pixel and allocates inside. The largest white blob (L373) is the hand
//      if its area ≥ min_blob_area_px (default 1500 px, seed silent on "sufficiently large": a 39×39 px square,
//      about a tenth of a glove's area at this camera's scale — a dropped ball or a reflection is smaller).
//   6. d_h (L365, Fig. 3): the distance from A to the blob's nearest pixel (not its centroid: the fingertips are
//      what reaches the tool; the centroid distance is reported too). Undefined (NaN, hand = false) when no blob
//      is large enough. stop = hand && d_h < d_m, d_m = stop_distance_px = 300 px (L375, L424).
// A is the tool-axis point in the image (L365: predefined from the camera–tool pose), default the image centre.
//
// Steps 1–3 by default (Filters::kOwn) are cellmate's loops, not OpenCV's functions: OpenCV's GaussianBlur, erode and
// dilate allocate their kernels and filter engines inside every call (27 operator new per frame, measured). The own
// ones: the separable Gaussian with OpenCV's taps (cv::getGaussianKernel, at construction) in 8 fractional bits
// per pass — OpenCV's own fixed point for 8-bit images, so the result is the same — with the threshold fused into
// its second pass; the erosion with a (2m + 1)² square (outside = black, as cv::erode with BORDER_CONSTANT 0); the
// two dilations as one (4m + 1)² max (equal to two (2m + 1)² ones: the square is convex), all separable. The tests
// check them against OpenCV's functions (Filters::kOpenCv, kept as the reference): the binary images are equal pixel
// for pixel (kernels 3, 5, 7; blobs on every border). With kOwn and kRuns the per-frame call allocates nothing
// (tested); the cv::Mat buffers are members sized at construction.
// Cost: bench/bench_rzeppa_safety.cpp (target ≤ 1 ms per frame on one core; the paper's 5 ms, L424).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <opencv2/core.hpp>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/hal/cell_interface.hpp"

namespace cellmate::perception {

struct HandDetectionParams {
  int width = 1024, height = 768;       ///< L385 (Stingray F201B)
  Vec2 axis_point_px = Vec2(512, 384);  ///< A (x right, y down); default the image centre
  double annulus_min_px = 180.0;        ///< L424
  double annulus_max_px = 750.0;        ///< L424
  double stop_distance_px = 300.0;      ///< d_m, L424
  int gaussian_kernel_px = 5;           ///< odd, ≥ 1 (seed silent)
  double gaussian_sigma_px = 0.0;       ///< 0: from the kernel size (OpenCV's rule)
  int threshold = 128;                  ///< 0 … 254: white if grey > threshold (seed silent)
  int morph_kernel_px = 3;              ///< square, odd ≥ 1 (seed silent)
  int min_blob_area_px = 1500;          ///< "sufficiently large" (L373, seed silent)
  enum class Labeling : std::uint8_t { kRuns, kOpenCv };
  Labeling labeling = Labeling::kRuns;  ///< blob labelling (step 5)
  enum class Filters : std::uint8_t { kOwn, kOpenCv };
  Filters filters = Filters::kOwn;  ///< steps 1–3: cellmate's allocation-free loops, or OpenCV's functions
};

enum class HandStatus : std::uint8_t { kNoHand, kHandAway, kHandNear, kInvalidInput, kInternalError };
const char* to_string(HandStatus s) noexcept;

class HandDetection {
 public:
  struct Input {
    bool valid = true;
    double stamp_s = 0.0;
    const std::uint8_t* data = nullptr;  ///< row-major 8-bit grey
    int width = 0, height = 0;
    int stride_bytes = 0;  ///< 0: width
  };
  struct Output {
    double stamp_s = 0.0;
    bool hand = false;                                                ///< a blob ≥ min_blob_area_px
    double d_h_px = std::numeric_limits<double>::quiet_NaN();         ///< A to the blob's nearest pixel; NaN: undefined
    double d_centroid_px = std::numeric_limits<double>::quiet_NaN();  ///< A to the blob's centroid
    Vec2 nearest_px = Vec2::Zero(), centroid_px = Vec2::Zero();
    int largest_area_px = 0;  ///< the largest blob, large enough or not
    int blobs = 0;            ///< white blobs in the annulus
    bool stop = true;         ///< hand && d_h < d_m, or bad input
    HandStatus status = HandStatus::kInvalidInput;
  };

  explicit HandDetection(const HandDetectionParams& params = {});
  // Not copyable: a copied cv::Mat shares its pixels, so two copies would write the same buffers.
  HandDetection(const HandDetection&) = delete;
  HandDetection& operator=(const HandDetection&) = delete;
  HandDetection(HandDetection&&) noexcept = default;
  HandDetection& operator=(HandDetection&&) noexcept = default;
  static Status validate_params(const HandDetectionParams& params);
  HandStatus validate_input(const Input& in) const noexcept;
  void step(const Input& in, Output& out) noexcept;
  /// The same from a hal image (kMono8).
  void step(const hal::ImageView& image, Output& out) noexcept;

  /// The binary image the blobs were taken from (after the morphology and the annulus), for reports and tests.
  const cv::Mat& binary() const noexcept { return binary_; }
  const HandDetectionParams& params() const noexcept { return p_; }

 private:
  void run(const cv::Mat& src, Output& out);
  void filter_own(const cv::Mat& src) noexcept;
  void label_opencv(Output& out);
  void label_runs(Output& out) noexcept;
  int find(int i) noexcept;
  struct Run {
    int y, x0, x1;  ///< white pixels x0 … x1 (inclusive) of row y
  };
  HandDetectionParams p_;
  bool params_ok_ = false;
  cv::Mat blur_, binary_, scratch_, annulus_, labels_, stats_, centroids_, morph_kernel_, tmp16_;
  std::vector<std::uint32_t> gauss_w_;  // fixed-point Gaussian taps, Σ = 2⁸ per pass
  std::vector<std::uint32_t> acc_;      // one row of the vertical pass
  std::vector<Run> runs_;               // capacity h (w/2 + 1): every possible run
  std::vector<int> parent_;             // union–find over runs
  std::vector<long> area_;              // per root
};

/// §7.2's last sentence (L375): "as soon as the hand exits the dangerous area, the ball is considered inserted".
/// The hand must have been near (stop) for min_near_frames frames in a row, then away (no hand or d_h ≥ d_m) for
/// min_away_frames frames in a row: then `inserted` fires once. Seed silent on the counts: defaults 2 and 3 (at the
/// paper's 33 ms frame grabber, L424, 66 ms in and 100 ms out — a hand flickering at the d_m border is no
/// insertion). Invalid frames are ignored (they neither count nor break a run).
class BallInsertionDetector {
 public:
  struct Params {
    int min_near_frames = 2;
    int min_away_frames = 3;
  };
  BallInsertionDetector() = default;
  explicit BallInsertionDetector(const Params& p) : p_(p) {}
  /// True on the frame the ball is considered inserted.
  bool step(const HandDetection::Output& frame) noexcept;
  bool hand_was_in_zone() const noexcept { return entered_; }
  int inserted_count() const noexcept { return inserted_; }
  void reset() noexcept { near_run_ = away_run_ = 0, entered_ = false; }

 private:
  Params p_;
  int near_run_ = 0, away_run_ = 0, inserted_ = 0;
  bool entered_ = false;
};

}  // namespace cellmate::perception
