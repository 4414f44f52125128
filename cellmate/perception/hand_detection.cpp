// cellmate/perception/hand_detection.cpp — see hand_detection.hpp (seed 004 §7.2).
#include "cellmate/perception/hand_detection.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <exception>

#include <opencv2/imgproc.hpp>

namespace cellmate::perception {

const char* to_string(HandStatus s) noexcept {
  switch (s) {
    case HandStatus::kNoHand:
      return "no hand";
    case HandStatus::kHandAway:
      return "hand away";
    case HandStatus::kHandNear:
      return "hand near";
    case HandStatus::kInvalidInput:
      return "invalid input";
    case HandStatus::kInternalError:
      return "internal error";
  }
  return "?";
}

Status HandDetection::validate_params(const HandDetectionParams& p) {
  if (p.width < 8 || p.height < 8 || p.width > 8192 || p.height > 8192)
    return make_error(ErrorCode::kInvalidArgument, "image size must be 8 … 8192 px");
  if (!p.axis_point_px.allFinite()) return make_error(ErrorCode::kInvalidArgument, "axis point must be finite");
  if (!(p.annulus_min_px >= 0.0 && p.annulus_max_px > p.annulus_min_px) || !std::isfinite(p.annulus_max_px))
    return make_error(ErrorCode::kInvalidArgument, "annulus needs 0 ≤ min < max (finite)");
  if (!(p.stop_distance_px > 0.0) || !std::isfinite(p.stop_distance_px))
    return make_error(ErrorCode::kInvalidArgument, "stop_distance_px must be > 0");
  if (p.gaussian_kernel_px < 1 || p.gaussian_kernel_px % 2 == 0 || p.gaussian_kernel_px > 31)
    return make_error(ErrorCode::kInvalidArgument, "gaussian_kernel_px must be odd, 1 … 31");
  if (!(p.gaussian_sigma_px >= 0.0) || !std::isfinite(p.gaussian_sigma_px))
    return make_error(ErrorCode::kInvalidArgument, "gaussian_sigma_px must be ≥ 0");
  if (p.threshold < 0 || p.threshold > 254) return make_error(ErrorCode::kInvalidArgument, "threshold must be 0 … 254");
  if (p.morph_kernel_px < 1 || p.morph_kernel_px % 2 == 0 || p.morph_kernel_px > 15)
    return make_error(ErrorCode::kInvalidArgument, "morph_kernel_px must be odd, 1 … 15");
  if (p.min_blob_area_px < 1) return make_error(ErrorCode::kInvalidArgument, "min_blob_area_px must be ≥ 1");
  return {};
}

HandDetection::HandDetection(const HandDetectionParams& params) : p_(params), params_ok_(validate_params(params).ok()) {
  if (!params_ok_) return;
  const int w = p_.width, h = p_.height;
  blur_.create(h, w, CV_8U);
  binary_.create(h, w, CV_8U);
  scratch_.create(h, w, CV_8U);
  labels_.create(h, w, CV_32S);
  annulus_.create(h, w, CV_8U);
  const double r0 = p_.annulus_min_px * p_.annulus_min_px, r1 = p_.annulus_max_px * p_.annulus_max_px;
  for (int y = 0; y < h; ++y) {
    auto* row = annulus_.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const double dx = x - p_.axis_point_px.x(), dy = y - p_.axis_point_px.y();
      const double r2 = dx * dx + dy * dy;
      row[x] = (r2 >= r0 && r2 <= r1) ? 255 : 0;
    }
  }
  morph_kernel_ = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(p_.morph_kernel_px, p_.morph_kernel_px));
  tmp16_.create(h, w, CV_16U);
  acc_.assign(static_cast<std::size_t>(w), 0);
  {
    const cv::Mat g = cv::getGaussianKernel(p_.gaussian_kernel_px, p_.gaussian_sigma_px, CV_64F);
    gauss_w_.assign(static_cast<std::size_t>(p_.gaussian_kernel_px), 0);
    std::uint32_t sum = 0;
    for (int i = 0; i < p_.gaussian_kernel_px; ++i) {
      gauss_w_[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(std::lround(g.at<double>(i) * 256.0));
      sum += gauss_w_[static_cast<std::size_t>(i)];
    }
    gauss_w_[static_cast<std::size_t>(p_.gaussian_kernel_px / 2)] += 256 - sum;  // exactly 2⁸
  }
  const std::size_t max_runs = static_cast<std::size_t>(h) * static_cast<std::size_t>(w / 2 + 1);
  runs_.resize(max_runs);
  parent_.resize(max_runs);
  area_.resize(max_runs);
}

HandStatus HandDetection::validate_input(const Input& in) const noexcept {
  if (!params_ok_ || !in.valid || in.data == nullptr || in.width != p_.width || in.height != p_.height ||
      (in.stride_bytes != 0 && in.stride_bytes < in.width))
    return HandStatus::kInvalidInput;
  return HandStatus::kNoHand;
}

void HandDetection::step(const hal::ImageView& image, Output& out) noexcept {
  Input in;
  in.valid = image.valid && image.encoding == hal::ImageEncoding::kMono8;
  in.stamp_s = image.stamp_s;
  in.data = static_cast<const std::uint8_t*>(image.data);
  in.width = image.width;
  in.height = image.height;
  step(in, out);
}

void HandDetection::step(const Input& in, Output& out) noexcept {
  out.stamp_s = in.stamp_s;
  out.hand = false;
  out.d_h_px = out.d_centroid_px = std::numeric_limits<double>::quiet_NaN();
  out.largest_area_px = 0;
  out.blobs = 0;
  out.stop = true;
  if (validate_input(in) == HandStatus::kInvalidInput) {
    out.status = HandStatus::kInvalidInput;
    return;
  }
  try {
    // A header over the caller's pixels: no copy, no allocation.
    const cv::Mat src(
        in.height, in.width, CV_8U, const_cast<std::uint8_t*>(in.data),
        in.stride_bytes == 0 ? static_cast<std::size_t>(in.width) : static_cast<std::size_t>(in.stride_bytes));
    run(src, out);
  } catch (const std::exception&) {
    out.hand = false;
    out.d_h_px = std::numeric_limits<double>::quiet_NaN();
    out.stop = true;
    out.status = HandStatus::kInternalError;
  }
}

void HandDetection::run(const cv::Mat& src, Output& out) {
  if (p_.filters == HandDetectionParams::Filters::kOwn) {
    filter_own(src);
  } else {
    const int k = p_.gaussian_kernel_px;
    cv::GaussianBlur(src, blur_, cv::Size(k, k), p_.gaussian_sigma_px, p_.gaussian_sigma_px, cv::BORDER_REPLICATE);
    cv::threshold(blur_, binary_, p_.threshold, 255, cv::THRESH_BINARY);
    cv::erode(binary_, scratch_, morph_kernel_, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::dilate(scratch_, binary_, morph_kernel_, cv::Point(-1, -1), 2, cv::BORDER_CONSTANT, cv::Scalar(0));
  }
  cv::bitwise_and(binary_, annulus_, binary_);
  if (p_.labeling == HandDetectionParams::Labeling::kOpenCv)
    label_opencv(out);
  else
    label_runs(out);
}

namespace {

/// Horizontal min (erode) or max (dilate) over x − R … x + R of each row, outside the row = 0 (black). R is a
/// template parameter for the common sizes so that the interior loop vectorises; kDynamic uses r.
constexpr int kDynamic = -1;
template <bool kMin, int R>
void row_extremum(const cv::Mat& in, cv::Mat& out, int r_dyn) noexcept {
  const int r = R == kDynamic ? r_dyn : R;
  const int w = in.cols;
  for (int y = 0; y < in.rows; ++y) {
    const std::uint8_t* __restrict a = in.ptr<std::uint8_t>(y);
    std::uint8_t* __restrict o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < std::min(r, w); ++x) {  // borders: the outside is black
      std::uint8_t v = kMin ? 0 : a[x];
      if (!kMin)
        for (int i = -r; i <= r; ++i)
          if (x + i >= 0 && x + i < w) v = std::max(v, a[x + i]);
      o[x] = v;
    }
    for (int x = std::max(w - r, r); x < w; ++x) {
      std::uint8_t v = kMin ? 0 : a[x];
      if (!kMin)
        for (int i = -r; i <= r; ++i)
          if (x + i >= 0 && x + i < w) v = std::max(v, a[x + i]);
      o[x] = v;
    }
    for (int x = r; x < w - r; ++x) {
      std::uint8_t v = a[x - r];
      for (int i = -r + 1; i <= r; ++i) v = kMin ? std::min(v, a[x + i]) : std::max(v, a[x + i]);
      o[x] = v;
    }
  }
}

template <bool kMin>
void row_extremum_any(const cv::Mat& in, cv::Mat& out, int r) noexcept {
  switch (r) {
    case 1:
      row_extremum<kMin, 1>(in, out, r);
      break;
    case 2:
      row_extremum<kMin, 2>(in, out, r);
      break;
    case 4:
      row_extremum<kMin, 4>(in, out, r);
      break;
    default:
      row_extremum<kMin, kDynamic>(in, out, r);
      break;
  }
}

/// Vertical min or max over y − r … y + r, outside the image = 0 (black).
template <bool kMin>
void col_extremum(const cv::Mat& in, cv::Mat& out, int r) noexcept {
  const int w = in.cols, h = in.rows;
  for (int y = 0; y < h; ++y) {
    std::uint8_t* __restrict o = out.ptr<std::uint8_t>(y);
    if (kMin && (y < r || y >= h - r)) {  // erosion next to the border: black
      std::memset(o, 0, static_cast<std::size_t>(w));
      continue;
    }
    const int y0 = std::max(y - r, 0), y1 = std::min(y + r, h - 1);
    std::memcpy(o, in.ptr<std::uint8_t>(y0), static_cast<std::size_t>(w));
    for (int yi = y0 + 1; yi <= y1; ++yi) {
      const std::uint8_t* __restrict a = in.ptr<std::uint8_t>(yi);
      for (int x = 0; x < w; ++x) o[x] = kMin ? std::min(o[x], a[x]) : std::max(o[x], a[x]);
    }
  }
}

/// Horizontal Gaussian pass with K taps (8 fractional bits: Σ w = 256, so ≤ 255 · 256 fits 16 bits), replicated
/// border.
template <int K>
void gaussian_rows(const cv::Mat& src, cv::Mat& tmp, const std::uint32_t* wt, int k_dyn) noexcept {
  const int k = K == kDynamic ? k_dyn : K, r = k / 2, w = src.cols;
  std::array<std::uint16_t, 31> wl{};
  for (int i = 0; i < k; ++i) wl[static_cast<std::size_t>(i)] = static_cast<std::uint16_t>(wt[i]);
  for (int y = 0; y < src.rows; ++y) {
    const std::uint8_t* __restrict a = src.ptr<std::uint8_t>(y);
    std::uint16_t* __restrict t = tmp.ptr<std::uint16_t>(y);
    for (int x = 0; x < w; ++x) {
      if (x == r && w - r > r) x = w - r;  // the interior below
      if (x >= w) break;
      std::uint32_t acc = 0;
      for (int i = 0; i < k; ++i) acc += wl[static_cast<std::size_t>(i)] * a[std::clamp(x + i - r, 0, w - 1)];
      t[x] = static_cast<std::uint16_t>(acc);
    }
    for (int x = r; x < w - r; ++x) {
      std::uint16_t acc = 0;
      for (int i = 0; i < k; ++i)
        acc = static_cast<std::uint16_t>(acc + wl[static_cast<std::size_t>(i)] * a[x + i - r]);
      t[x] = acc;
    }
  }
}

}  // namespace

void HandDetection::filter_own(const cv::Mat& src) noexcept {
  const int w = src.cols, h = src.rows, k = p_.gaussian_kernel_px, r = k / 2;
  const std::uint32_t* wt = gauss_w_.data();
  // 1a. Horizontal Gaussian pass.
  switch (k) {
    case 3:
      gaussian_rows<3>(src, tmp16_, wt, k);
      break;
    case 5:
      gaussian_rows<5>(src, tmp16_, wt, k);
      break;
    case 7:
      gaussian_rows<7>(src, tmp16_, wt, k);
      break;
    default:
      gaussian_rows<kDynamic>(src, tmp16_, wt, k);
      break;
  }
  // 1b + 2. Vertical pass (replicated border) into a 32-bit row, then round to 8 bits and threshold in one test:
  // round(acc / 2¹⁶) > thr ⟺ acc + 2¹⁵ ≥ (thr + 1) · 2¹⁶.
  const std::uint32_t limit = ((static_cast<std::uint32_t>(p_.threshold) + 1u) << 16) - 32768u;
  if (k == 5) {
    // The default, in one pass per row with the five rows in registers. In float: every partial sum is an integer
    // ≤ 2⁸ · 255 · 2⁸ < 2²⁴, so float arithmetic is exact, and SSE2 multiplies floats in one instruction where a
    // 32-bit integer product takes several (docs/rzeppa_safety.md: 0.96 → 0.77 ms per frame).
    const float w0 = float(wt[0]), w1 = float(wt[1]), w2 = float(wt[2]);
    const float limit_f = float(limit);
    for (int y = 0; y < h; ++y) {
      const std::uint16_t* __restrict t0 = tmp16_.ptr<std::uint16_t>(std::clamp(y - 2, 0, h - 1));
      const std::uint16_t* __restrict t1 = tmp16_.ptr<std::uint16_t>(std::clamp(y - 1, 0, h - 1));
      const std::uint16_t* __restrict t2 = tmp16_.ptr<std::uint16_t>(y);
      const std::uint16_t* __restrict t3 = tmp16_.ptr<std::uint16_t>(std::clamp(y + 1, 0, h - 1));
      const std::uint16_t* __restrict t4 = tmp16_.ptr<std::uint16_t>(std::clamp(y + 2, 0, h - 1));
      std::uint8_t* __restrict b = binary_.ptr<std::uint8_t>(y);
      for (int x = 0; x < w; ++x) {
        const float a = w0 * (float(t0[x]) + float(t4[x])) + w1 * (float(t1[x]) + float(t3[x])) + w2 * float(t2[x]);
        b[x] = a >= limit_f ? 255 : 0;
      }
    }
  } else {
    std::uint32_t* __restrict acc = acc_.data();
    for (int y = 0; y < h; ++y) {
      {
        const std::uint16_t* __restrict t0 = tmp16_.ptr<std::uint16_t>(std::clamp(y - r, 0, h - 1));
        const std::uint32_t w0 = wt[0];
        for (int x = 0; x < w; ++x) acc[x] = w0 * t0[x];
      }
      for (int i = 1; i < k; ++i) {
        const std::uint16_t* __restrict ti = tmp16_.ptr<std::uint16_t>(std::clamp(y + i - r, 0, h - 1));
        const std::uint32_t wi = wt[i];
        for (int x = 0; x < w; ++x) acc[x] += wi * ti[x];
      }
      std::uint8_t* __restrict b = binary_.ptr<std::uint8_t>(y);
      for (int x = 0; x < w; ++x) b[x] = acc[x] >= limit ? 255 : 0;
    }
  }
  // 3. One erosion (outside black, as cv::erode with BORDER_CONSTANT 0), then the two dilations as one wider max.
  const int m = p_.morph_kernel_px / 2;
  row_extremum_any<true>(binary_, scratch_, m);
  col_extremum<true>(scratch_, binary_, m);
  row_extremum_any<false>(binary_, scratch_, 2 * m);
  col_extremum<false>(scratch_, binary_, 2 * m);
}

void HandDetection::label_opencv(Output& out) {
  const int n = cv::connectedComponentsWithStats(binary_, labels_, stats_, centroids_, 8, CV_32S);
  out.blobs = n - 1;
  int best = -1, best_area = 0;
  for (int l = 1; l < n; ++l) {
    const int a = stats_.at<int>(l, cv::CC_STAT_AREA);
    if (a > best_area) best_area = a, best = l;
  }
  out.largest_area_px = best_area;
  if (best < 0 || best_area < p_.min_blob_area_px) {
    out.status = HandStatus::kNoHand;
    out.stop = false;
    return;
  }
  // The blob's nearest pixel to A, over its bounding box.
  const int x0 = stats_.at<int>(best, cv::CC_STAT_LEFT), y0 = stats_.at<int>(best, cv::CC_STAT_TOP);
  const int bw = stats_.at<int>(best, cv::CC_STAT_WIDTH), bh = stats_.at<int>(best, cv::CC_STAT_HEIGHT);
  const double ax = p_.axis_point_px.x(), ay = p_.axis_point_px.y();
  double best_d2 = std::numeric_limits<double>::infinity();
  int nx = x0, ny = y0;
  for (int y = y0; y < y0 + bh; ++y) {
    const int* row = labels_.ptr<int>(y);
    const double dy2 = (y - ay) * (y - ay);
    for (int x = x0; x < x0 + bw; ++x) {
      if (row[x] != best) continue;
      const double d2 = (x - ax) * (x - ax) + dy2;
      if (d2 < best_d2) best_d2 = d2, nx = x, ny = y;
    }
  }
  out.hand = true;
  out.nearest_px = Vec2(nx, ny);
  out.d_h_px = std::sqrt(best_d2);
  out.centroid_px = Vec2(centroids_.at<double>(best, 0), centroids_.at<double>(best, 1));
  out.d_centroid_px = (out.centroid_px - p_.axis_point_px).norm();
  out.stop = out.d_h_px < p_.stop_distance_px;
  out.status = out.stop ? HandStatus::kHandNear : HandStatus::kHandAway;
}

int HandDetection::find(int i) noexcept {
  while (parent_[static_cast<std::size_t>(i)] != i) {
    const int g = parent_[static_cast<std::size_t>(parent_[static_cast<std::size_t>(i)])];
    parent_[static_cast<std::size_t>(i)] = g;  // path halving
    i = g;
  }
  return i;
}

void HandDetection::label_runs(Output& out) noexcept {
  const int w = binary_.cols, h = binary_.rows;
  int n = 0;           // runs so far
  int prev_begin = 0;  // the previous row's runs: [prev_begin, prev_end)
  int prev_end = 0;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* row = binary_.ptr<std::uint8_t>(y);
    const int row_begin = n;
    int x = 0;
    while (x < w) {
      // Skip black pixels, 8 at a time where the row allows.
      while (x + 8 <= w) {
        std::uint64_t chunk;
        std::memcpy(&chunk, row + x, 8);
        if (chunk != 0) break;
        x += 8;
      }
      while (x < w && row[x] == 0) ++x;
      if (x >= w) break;
      const int x0 = x;
      while (x < w && row[x] != 0) ++x;
      const std::size_t k = static_cast<std::size_t>(n);
      runs_[k] = Run{y, x0, x - 1};
      parent_[k] = n;
      ++n;
    }
    // Join each run of this row to the 8-adjacent runs of the previous row (both lists sorted by x).
    int j = prev_begin;
    for (int i = row_begin; i < n; ++i) {
      const Run& r = runs_[static_cast<std::size_t>(i)];
      while (j < prev_end && runs_[static_cast<std::size_t>(j)].x1 < r.x0 - 1) ++j;
      for (int m = j; m < prev_end && runs_[static_cast<std::size_t>(m)].x0 <= r.x1 + 1; ++m) {
        const int a = find(i), b = find(m);
        if (a != b) parent_[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
      }
    }
    prev_begin = row_begin;
    prev_end = n;
  }
  // Sizes per root, the largest blob.
  int blobs = 0;
  for (int i = 0; i < n; ++i) area_[static_cast<std::size_t>(i)] = 0;
  long best_area = 0;
  int best = -1;
  for (int i = 0; i < n; ++i) {
    const int root = find(i);
    parent_[static_cast<std::size_t>(i)] = root;
    if (root == i) ++blobs;
    const Run& r = runs_[static_cast<std::size_t>(i)];
    long& a = area_[static_cast<std::size_t>(root)];
    a += r.x1 - r.x0 + 1;
    if (a > best_area || (a == best_area && root < best)) best_area = a, best = root;
  }
  out.blobs = blobs;
  out.largest_area_px = static_cast<int>(best_area);
  if (best < 0 || best_area < p_.min_blob_area_px) {
    out.status = HandStatus::kNoHand;
    out.stop = false;
    return;
  }
  // Nearest pixel and centroid of the largest blob, run by run (parent_ is flat now).
  const double ax = p_.axis_point_px.x(), ay = p_.axis_point_px.y();
  double best_d2 = std::numeric_limits<double>::infinity(), sx = 0.0, sy = 0.0;
  int nx = 0, ny = 0;
  for (int i = 0; i < n; ++i) {
    if (parent_[static_cast<std::size_t>(i)] != best) continue;
    const Run& r = runs_[static_cast<std::size_t>(i)];
    const double len = r.x1 - r.x0 + 1;
    sx += 0.5 * (r.x0 + r.x1) * len;
    sy += r.y * len;
    const int x = std::clamp(static_cast<int>(std::lround(ax)), r.x0, r.x1);
    const double d2 = (x - ax) * (x - ax) + (r.y - ay) * (r.y - ay);
    if (d2 < best_d2) best_d2 = d2, nx = x, ny = r.y;
  }
  out.hand = true;
  out.nearest_px = Vec2(nx, ny);
  out.d_h_px = std::sqrt(best_d2);
  out.centroid_px = Vec2(sx / static_cast<double>(best_area), sy / static_cast<double>(best_area));
  out.d_centroid_px = (out.centroid_px - p_.axis_point_px).norm();
  out.stop = out.d_h_px < p_.stop_distance_px;
  out.status = out.stop ? HandStatus::kHandNear : HandStatus::kHandAway;
}

bool BallInsertionDetector::step(const HandDetection::Output& frame) noexcept {
  if (frame.status == HandStatus::kInvalidInput || frame.status == HandStatus::kInternalError) return false;
  if (frame.stop) {
    away_run_ = 0;
    if (++near_run_ >= p_.min_near_frames) entered_ = true;
    return false;
  }
  near_run_ = 0;
  if (!entered_) return false;
  if (++away_run_ >= p_.min_away_frames) {
    entered_ = false;
    away_run_ = 0;
    ++inserted_;
    return true;
  }
  return false;
}

}  // namespace cellmate::perception
