// cellmate/perception/items_detection.cpp — seed 000, §3.1 "Items detection" (see items_detection.hpp).
#include "cellmate/perception/items_detection.hpp"

#include <algorithm>
#include <cmath>
#include <exception>

#include <opencv2/imgproc.hpp>

namespace cellmate::perception {

bool HoughCircleDetector::detect(const cv::Mat& grey, const cv::Mat& mask, const cv::Rect& roi_in, double min_radius_px,
                                 double max_radius_px, std::vector<ShapeCandidate>& out) {
  out.clear();
  if (grey.empty() || grey.type() != CV_8UC1 || mask.size() != grey.size() || mask.type() != CV_8UC1) return false;
  if (!(min_radius_px >= 1 && max_radius_px > min_radius_px && std::isfinite(max_radius_px))) return false;
  const cv::Rect roi = roi_in & cv::Rect(0, 0, grey.cols, grey.rows);
  if (roi.width < 3 || roi.height < 3) return true;  // nothing to search
  if (blurred_.size() != grey.size() || blurred_.type() != CV_8UC1) blurred_.create(grey.size(), CV_8UC1);
  if (circles_.capacity() < 256) circles_.reserve(256);
  cv::Mat src = grey(roi), dst = blurred_(roi);
  if (p_.blur_kernel_px > 1)
    cv::GaussianBlur(src, dst, cv::Size(p_.blur_kernel_px, p_.blur_kernel_px), p_.blur_sigma_px);
  else
    src.copyTo(dst);
  // seed 000, §3.1: Canny (inside HoughCircles, thresholds canny_high / 2 and canny_high), then Hough gradient.
  cv::HoughCircles(dst, circles_, cv::HOUGH_GRADIENT, p_.dp, std::max(1.0, p_.min_dist_factor * min_radius_px),
                   p_.canny_high, p_.accumulator_threshold, int(std::floor(min_radius_px)),
                   int(std::ceil(max_radius_px)));
  const std::size_t cap = out.capacity();
  for (std::size_t k = 0; k < circles_.size(); ++k) {
    const double u = circles_[k][0] + roi.x, v = circles_[k][1] + roi.y;
    const int iu = int(std::lround(u)), iv = int(std::lround(v));
    if (iu < 0 || iv < 0 || iu >= mask.cols || iv >= mask.rows || mask.at<std::uint8_t>(iv, iu) == 0) continue;
    if (cap > 0 && out.size() >= cap) break;
    out.push_back({ShapeKind::kCircle, u, v, double(circles_[k][2]), double(k)});
  }
  return true;
}

Status validate(const ItemsDetectorParams& p) {
  auto bad = [](const char* m) { return Status(make_error(ErrorCode::kInvalidArgument, m)); };
  if (!(std::isfinite(p.min_radius_m) && std::isfinite(p.max_radius_m) && p.min_radius_m > 0 &&
        p.max_radius_m > p.min_radius_m))
    return bad("items detector: need finite 0 < min_radius_m < max_radius_m");
  if (!(std::isfinite(p.radius_search_margin) && p.radius_search_margin >= 0 && p.radius_search_margin < 0.9))
    return bad("items detector: radius_search_margin must be in [0, 0.9)");
  if (!(std::isfinite(p.wall_thickness_m) && p.wall_thickness_m >= 0 && std::isfinite(p.mask_inset_m)))
    return bad("items detector: wall_thickness_m >= 0 and mask_inset_m finite");
  if (p.depth_window_px < 0 || p.depth_window_px > 7) return bad("items detector: depth_window_px in [0, 7]");
  if (!std::isfinite(p.fallback_top_height_m)) return bad("items detector: fallback_top_height_m must be finite");
  if (p.max_items < 1 || p.max_items > 4096) return bad("items detector: max_items in [1, 4096]");
  return {};
}

Result<ItemsDetector> ItemsDetector::create(const ItemsDetectorParams& params,
                                            std::unique_ptr<ShapeDetector> detector) {
  if (Status s = validate(params); !s) return s.error();
  ItemsDetector d;
  d.p_ = params;
  d.shape_ = detector ? std::move(detector) : std::make_unique<HoughCircleDetector>();
  d.out_.items.reserve(std::size_t(params.max_items));
  d.cand_.reserve(std::size_t(params.max_items) * 2);
  return d;
}

const ItemsDetection& ItemsDetector::detect(const GreySpan& grey, const DepthSpan& depth, const PinholeCamera& cam,
                                            const BoxGeometry& box) noexcept {
  out_.items.clear();
  out_.candidates = out_.rejected_radius = out_.rejected_outside = 0;
  out_.truncated = false;
  auto fail = [&](ItemsStatus s, const char* why) -> const ItemsDetection& {
    out_.status = s;
    out_.reason = why;
    return out_;
  };
  if (!cam.valid()) return fail(ItemsStatus::kInvalidInput, "camera intrinsics or pose invalid");
  if (grey.empty() || grey.width != cam.width || grey.height != cam.height)
    return fail(ItemsStatus::kInvalidInput, "grey image empty or not the camera's size");
  const bool have_depth = !depth.empty();
  if (have_depth && (depth.width != cam.width || depth.height != cam.height))
    return fail(ItemsStatus::kInvalidInput, "depth image not the camera's size");
  if (!box.world_T_box.matrix().allFinite() || !(box.length_m > 0 && box.width_m > 0 && box.height_m > 0) ||
      !std::isfinite(box.length_m + box.width_m + box.height_m))
    return fail(ItemsStatus::kInvalidInput, "box pose or dimensions invalid");
  const double ix = 0.5 * box.length_m - p_.wall_thickness_m - p_.mask_inset_m;
  const double iy = 0.5 * box.width_m - p_.wall_thickness_m - p_.mask_inset_m;
  if (ix <= 0 || iy <= 0) return fail(ItemsStatus::kInvalidInput, "box opening empty after the inset");

  try {
    // The box opening at rim height, projected (sub-pixel polygon, 4 fractional bits).
    constexpr int kShift = 4;
    cv::Point poly[4];
    const double sx[4] = {1, -1, -1, 1}, sy[4] = {1, 1, -1, -1};
    int umin = cam.width, vmin = cam.height, umax = -1, vmax = -1;
    for (int c = 0; c < 4; ++c) {
      double u, v;
      if (!cam.project(box.world_T_box * Vec3(sx[c] * ix, sy[c] * iy, box.height_m), u, v))
        return fail(ItemsStatus::kInvalidInput, "box opening not in front of the camera");
      // OpenCV raster coordinates have pixel centres at integers: −0.5.
      const double ou = std::clamp(u - 0.5, -1e5, 1e5), ov = std::clamp(v - 0.5, -1e5, 1e5);
      poly[c] = cv::Point(int(std::lround(ou * (1 << kShift))), int(std::lround(ov * (1 << kShift))));
      umin = std::min(umin, int(std::floor(ou))), umax = std::max(umax, int(std::ceil(ou)));
      vmin = std::min(vmin, int(std::floor(ov))), vmax = std::max(vmax, int(std::ceil(ov)));
    }
    if (mask_.rows != cam.height || mask_.cols != cam.width) mask_.create(cam.height, cam.width, CV_8UC1);
    mask_.setTo(0);
    cv::fillConvexPoly(mask_, poly, 4, cv::Scalar(255), cv::LINE_8, kShift);
    const cv::Rect roi =
        cv::Rect(cv::Point(umin, vmin), cv::Point(umax + 1, vmax + 1)) & cv::Rect(0, 0, cam.width, cam.height);
    if (roi.area() == 0) return fail(ItemsStatus::kOk, "box opening outside the image");

    // Pixel radius range at the box's distance (depth of the opening's centre), widened by the margin.
    const Vec3 centre_c = cam.world_T_camera.inverse() * (box.world_T_box * Vec3(0, 0, box.height_m));
    const double f = 0.5 * (cam.fx + cam.fy);
    const double r_lo = std::max(1.0, p_.min_radius_m * f / centre_c.z() * (1 - p_.radius_search_margin));
    const double r_hi = std::max(r_lo + 1, p_.max_radius_m * f / centre_c.z() * (1 + p_.radius_search_margin));

    const cv::Mat g(cam.height, cam.width, CV_8UC1, const_cast<std::uint8_t*>(grey.data));
    if (!shape_->detect(g, mask_, roi, r_lo, r_hi, cand_))
      return fail(ItemsStatus::kDetectorFailed, "shape detector rejected the input");
    out_.candidates = int(cand_.size());

    const Iso3 box_T_world = box.world_T_box.inverse();
    const Vec3 box_up = box.world_T_box.linear().col(2);
    for (const ShapeCandidate& s : cand_) {
      const double u = s.u + 0.5, v = s.v + 0.5;  // to the simulator convention
      const float d =
          have_depth ? window_median_depth(depth, int(std::floor(u)), int(std::floor(v)), p_.depth_window_px) : 0.0f;
      DetectedItem it;
      it.kind = s.kind, it.u = u, it.v = v, it.radius_px = s.radius_px;
      double z = d;
      if (!valid_depth(d)) {
        // Ray through (u, v) against the plane at fallback height above the box bottom.
        it.depth_valid = false;
        const Vec3 dir = cam.world_T_camera.linear() * cam.camera_point(u, v, 1.0);
        const Vec3 o = cam.world_T_camera.translation();
        const Vec3 p0 = box.world_T_box * Vec3(0, 0, p_.fallback_top_height_m);
        const double den = dir.dot(box_up);
        z = std::abs(den) > 1e-9 ? (p0 - o).dot(box_up) / den : -1.0;  // dir has unit optical z: t = depth
      }
      if (!(z > 0) || !std::isfinite(z)) {
        ++out_.rejected_outside;
        continue;
      }
      it.world_p = cam.world_T_camera * cam.camera_point(u, v, z);
      it.box_p = box_T_world * it.world_p;
      it.radius_m = s.radius_px * z / f;
      if (it.radius_m < p_.min_radius_m || it.radius_m > p_.max_radius_m) {
        ++out_.rejected_radius;
        continue;
      }
      if (std::abs(it.box_p.x()) > ix || std::abs(it.box_p.y()) > iy) {
        ++out_.rejected_outside;
        continue;
      }
      if (int(out_.items.size()) >= p_.max_items) {
        out_.truncated = true;
        break;
      }
      out_.items.push_back(it);
    }
  } catch (const std::exception&) {  // cv::Exception, std::bad_alloc: a result, not a crash
    out_.items.clear();
    return fail(ItemsStatus::kDetectorFailed, "OpenCV raised an exception");
  }
  return fail(ItemsStatus::kOk, "ok");
}

}  // namespace cellmate::perception
