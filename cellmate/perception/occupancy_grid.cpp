// cellmate/perception/occupancy_grid.cpp — seed 000, §3.1 "Occupancy grid". Conventions in the header.
#include "cellmate/perception/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cellmate::perception {

namespace {

/// Cells along an extent: whole cells, plus a partial one at least partial_cell_min of a cell wide.
double cells_along(double extent_m, const OccupancyGridSpec& s) noexcept {
  return std::floor(extent_m / s.resolution_m + 1.0 - s.partial_cell_min + 1e-9);
}

bool finite_pose(const Iso3& T) noexcept {
  if (!T.matrix().allFinite()) return false;
  const Mat3 R = T.linear();
  // A rotation: orthonormal and right-handed (a mirrored "pose" would put the box floor above the camera).
  return (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff() < 1e-6 && R.determinant() > 0;
}

// Single precision in the pixel loop: at ≤ 10 m a float carries ~1 µm, far below a 1 cm cell, and it halves the
// work against double.
struct PixelParams {
  float r0x, r0y, r0z, tx, ty, tz;  // box_T_camera: first rotation column and translation
  float wm, x_hi, y_hi, bm, top, H, inv_res, inv_fx, cx, rows_m1, cols_m1;
  int cols;
};

// GCC keeps float compares in branches under its default -ftrapping-math (a compare may raise an FP flag), which
// stops this loop from vectorizing; the flags are never read in cellmate, so allow it here. target_clones adds an
// AVX2 version picked at load time (ifunc), the portable SSE2 one stays the default. Measured on a 640×480 frame
// (bench/bench_placing.cpp, box filling the view): 2.1 ms scalar → 0.9 ms vectorized → 0.67 ms with AVX2.
// Clang does not model FP traps by default and gets neither attribute.
#if defined(__GNUC__) && !defined(__clang__)
#define CELLMATE_NO_TRAPPING_MATH __attribute__((optimize("no-trapping-math"), target_clones("avx2", "default")))
#else
#define CELLMATE_NO_TRAPPING_MATH
#endif

/// Pixels u_begin … u_begin+n−1 of one row (ray direction a·R₀ + (rdx, rdy, rdz) with a = (u + 0.5 − cx)/fx) →
/// slots[i] = 2·cell + is_content, −2 above the rim over the box, −1 dropped. Returns the valid depths. No
/// control flow, so the compiler vectorizes it.
CELLMATE_NO_TRAPPING_MATH int classify_chunk(const float* zs, int u_begin, int n, const PixelParams& p, float rdx,
                                             float rdy, float rdz, std::int32_t* slots) noexcept {
  constexpr float kMaxDepth = std::numeric_limits<float>::max();
  int valid_pixels = 0;
  for (int i = 0; i < n; ++i) {
    const float z = zs[i];
    // 0 = invalid; NaN, ±Inf and negatives fail. Integer masks, not && and ?:, keep the loop branch-free.
    const int valid = int(z > 0.0f) & int(z <= kMaxDepth);
    valid_pixels += valid;
    const float a = (float(u_begin + i) + 0.5f - p.cx) * p.inv_fx;
    const float x = z * (a * p.r0x + rdx) + p.tx, y = z * (a * p.r0y + rdy) + p.ty, pz = z * (a * p.r0z + rdz) + p.tz;
    // Pass-through with the detected box: inside the footprint (clear of the walls) and the height band.
    const int inside = valid & int(x >= p.wm) & int(x < p.x_hi) & int(y >= p.wm) & int(y < p.y_hi) & int(pz >= -p.bm) &
                       int(pz <= p.top);
    // Clamped before the float → int conversion, which is undefined for NaN and out-of-range values (NaN fails
    // "> 0" and becomes 0). Plain ?: rather than std::clamp: a call across the optimize attribute is not inlined.
    const float xr = x * p.inv_res, yr = y * p.inv_res;
    const float x0 = xr > 0.0f ? xr : 0.0f, y0 = yr > 0.0f ? yr : 0.0f;
    const float xs = x0 < p.cols_m1 ? x0 : p.cols_m1, ys = y0 < p.rows_m1 ? y0 : p.rows_m1;
    const int cell = int(ys) * p.cols + int(xs);
    // Bottom removal: z ≤ bm is the box floor, kept as free evidence; above it, content projected on xy.
    const int slot = 2 * cell + int(pz > p.bm);
    const int rim = int(pz > p.H);  // above the rim over the box: an arm, not content
    const int keep = -inside;       // all ones when inside
    slots[i] = (keep & (rim ? -2 : slot)) | (~keep & -1);
  }
  return valid_pixels;
}

}  // namespace

const char* to_string(OccupancyUpdateResult r) noexcept {
  switch (r) {
    case OccupancyUpdateResult::kOk:
      return "ok";
    case OccupancyUpdateResult::kInvalidImage:
      return "invalid depth image";
    case OccupancyUpdateResult::kInvalidIntrinsics:
      return "invalid intrinsics";
    case OccupancyUpdateResult::kInvalidPose:
      return "invalid pose";
  }
  return "?";
}

const char* validate(const OccupancyGridSpec& s) noexcept {
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  if (!pos(s.length_m) || !pos(s.width_m) || !pos(s.height_m)) return "box inner size must be finite and > 0";
  if (!pos(s.resolution_m)) return "resolution must be finite and > 0";
  if (!(s.partial_cell_min > 0.0 && s.partial_cell_min <= 1.0)) return "partial_cell_min must be in (0, 1]";
  const double lc = cells_along(s.length_m, s), wc = cells_along(s.width_m, s);
  if (lc < 1 || wc < 1) return "box smaller than one cell";
  if (lc * wc > 4e6) return "grid larger than 4 million cells";
  if (!std::isfinite(s.bottom_margin_m) || s.bottom_margin_m < 0 || s.bottom_margin_m >= s.height_m)
    return "bottom margin must be in [0, height)";
  if (!std::isfinite(s.above_rim_m) || s.above_rim_m < 0) return "above_rim_m must be finite and >= 0";
  if (!std::isfinite(s.wall_margin_m) || s.wall_margin_m < 0 || s.wall_margin_m >= 0.5 * s.resolution_m)
    return "wall margin must be in [0, resolution / 2)";
  if (!(s.p_occ > 0.5 && s.p_occ < 1)) return "p_occ must be in (0.5, 1)";
  if (!(s.p_free > 0 && s.p_free < 0.5)) return "p_free must be in (0, 0.5)";
  if (!std::isfinite(s.log_odds_min) || !std::isfinite(s.log_odds_max) || !(s.log_odds_min < 0) ||
      !(s.log_odds_max > 0))
    return "log-odds clamp must be finite with min < 0 < max";
  if (s.min_points_occupied < 1 || s.min_points_occupied > 60000) return "min_points_occupied must be in [1, 60000]";
  if (!(s.min_occupied_fraction >= 0.0 && s.min_occupied_fraction <= 1.0))
    return "min_occupied_fraction must be in [0, 1]";
  if (s.settle_frames < 0 || s.settle_frames > 250) return "settle_frames must be in [0, 250]";
  if (s.nonstatic_min_rim_points < 1 || s.nonstatic_min_unsettled_cells < 1) return "nonstatic minima must be >= 1";
  if (!(s.free_threshold > 0 && s.free_threshold < 1)) return "free_threshold must be in (0, 1)";
  if (!(s.carve_height_m >= 0 && s.carve_height_m < s.height_m)) return "carve_height_m must be in [0, height)";
  if (!(s.carve_margin_m >= 0 && std::isfinite(s.carve_margin_m))) return "carve_margin_m must be finite and >= 0";
  return nullptr;
}

double OccupancyGrid::belief_from_log_odds(double l) noexcept {
  // seed 000, eq. (3) corrected: bel = 1 − 1/(1 + e^l) = e^l / (1 + e^l). Two branches so that exp never
  // overflows (|l| may be large in other specs).
  if (std::isnan(l)) return 0.5;
  if (l >= 0) return 1.0 / (1.0 + std::exp(-l));
  const double e = std::exp(l);
  return e / (1.0 + e);
}

double OccupancyGrid::log_odds_from_probability(double p) noexcept { return std::log(p / (1.0 - p)); }

Result<OccupancyGrid> OccupancyGrid::create(const OccupancyGridSpec& spec) {
  if (const char* why = validate(spec)) return make_error(ErrorCode::kInvalidArgument, why);
  return OccupancyGrid(spec);
}

OccupancyGrid::OccupancyGrid(const OccupancyGridSpec& spec) : spec_(spec) {
  cols_ = int(cells_along(spec.length_m, spec));
  rows_ = int(cells_along(spec.width_m, spec));
  // seed 000, eq. (2): with p(x) = 0.5 the prior term of eq. (1) is log 1 = 0, so only the inverse model adds.
  inc_occ_ = float(log_odds_from_probability(spec.p_occ));
  inc_free_ = float(log_odds_from_probability(spec.p_free));
  const std::size_t n = std::size_t(rows_) * std::size_t(cols_);
  log_odds_.assign(n, 0.0f);
  belief_.assign(n, 0.5f);
  hits_.assign(2 * n, 0);
  settle_.assign(n, 0);
}

void OccupancyGrid::reset() noexcept {
  std::fill(log_odds_.begin(), log_odds_.end(), 0.0f);
  std::fill(belief_.begin(), belief_.end(), 0.5f);
  std::fill(settle_.begin(), settle_.end(), std::uint8_t{0});
  stats_ = OccupancyUpdateStats{};
  frames_ = 0;
}

OccupancyUpdateResult OccupancyGrid::update(const DepthFrameView& f) noexcept {
  // ≤ 2^31 pixels, so that per-cell hit counts (uint32) cannot overflow.
  if (f.width <= 0 || f.height <= 0 || double(f.width) * double(f.height) > 2147483647.0 ||
      f.depth.size() != std::size_t(f.width) * std::size_t(f.height))
    return OccupancyUpdateResult::kInvalidImage;
  if (!(std::isfinite(f.fx) && f.fx > 0 && std::isfinite(f.fy) && f.fy > 0 && std::isfinite(f.cx) &&
        std::isfinite(f.cy)))
    return OccupancyUpdateResult::kInvalidIntrinsics;
  if (!finite_pose(f.world_T_camera) || !finite_pose(f.world_T_box)) return OccupancyUpdateResult::kInvalidPose;

  // box_T_camera once per frame; then p_B = z · (R·ray) + t with R·ray = a_u·R₀ + (b_v·R₁ + R₂): two FMAs per axis
  // per pixel.
  const Iso3 box_T_camera = f.world_T_box.inverse(Eigen::Isometry) * f.world_T_camera;
  const Mat3 R = box_T_camera.linear();
  const Vec3 t = box_T_camera.translation();
  const Vec3 r0 = R.col(0), r1 = R.col(1), r2 = R.col(2);
  const double L = double(cols_) * spec_.resolution_m, W = double(rows_) * spec_.resolution_m;
  const double H = spec_.height_m, bm = spec_.bottom_margin_m, top = H + spec_.above_rim_m;
  const double inv_res = 1.0 / spec_.resolution_m;
  const double wm = spec_.wall_margin_m;
  const double x_hi = std::min(L, spec_.length_m - wm), y_hi = std::min(W, spec_.width_m - wm);

  std::fill(hits_.begin(), hits_.end(), std::uint32_t{0});
  OccupancyUpdateStats st;

  // Region of interest: a point that passes the pass-through lies in the prism footprint × [−bm, top], so its
  // pixel lies in the image bounding box of the prism's 8 corners (all in front of the camera; otherwise the
  // whole image). Pixels outside it cannot contribute, and skipping them is most of the speed (a 40 × 30 cm box
  // 1 m under a 640×480 camera covers about a quarter of the image).
  int u0 = 0, u1 = f.width - 1, v0 = 0, v1 = f.height - 1;
  {
    const Iso3 camera_T_box = box_T_camera.inverse(Eigen::Isometry);
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    bool in_front = true;
    for (int k = 0; k < 8 && in_front; ++k) {
      const Vec3 pc = camera_T_box * Vec3((k & 1) ? L : 0.0, (k & 2) ? W : 0.0, (k & 4) ? top : -bm);
      if (pc.z() <= 1e-6) {
        in_front = false;
        break;
      }
      const double uc = f.fx * pc.x() / pc.z() + f.cx - 0.5, vc = f.fy * pc.y() / pc.z() + f.cy - 0.5;
      umin = std::min(umin, uc);
      umax = std::max(umax, uc);
      vmin = std::min(vmin, vc);
      vmax = std::max(vmax, vc);
    }
    if (in_front) {
      auto clampi = [](double x, int hi) { return int(std::clamp(x, 0.0, double(hi))); };
      u0 = clampi(std::floor(umin) - 1, f.width - 1);
      u1 = clampi(std::ceil(umax) + 1, f.width - 1);
      v0 = clampi(std::floor(vmin) - 1, f.height - 1);
      v1 = clampi(std::ceil(vmax) + 1, f.height - 1);
      if (umax < 0 || vmax < 0 || umin > f.width - 1 || vmin > f.height - 1) u1 = u0 - 1;  // box not in view
    }
  }
  const double inv_fx = 1.0 / f.fx, inv_fy = 1.0 / f.fy;

  PixelParams px;
  px.r0x = float(r0.x());
  px.r0y = float(r0.y());
  px.r0z = float(r0.z());
  px.tx = float(t.x());
  px.ty = float(t.y());
  px.tz = float(t.z());
  px.wm = float(wm);
  px.x_hi = float(x_hi);
  px.y_hi = float(y_hi);
  px.bm = float(bm);
  px.top = float(top);
  px.H = float(H);
  px.inv_res = float(inv_res);
  px.inv_fx = float(inv_fx);
  px.cx = float(f.cx);
  px.rows_m1 = float(rows_ - 1);
  px.cols_m1 = float(cols_ - 1);
  px.cols = cols_;
  // Two passes per chunk of a row: (1) branch-free, vectorizable: pixel → slot (2·cell + is_content, −2 above the
  // rim, −1 dropped); (2) scalar: count runs of equal slots. Neighbouring pixels mostly fall in the same cell
  // (~30 per 1 cm cell at 1 m, ~100 at 0.5 m), so counting a run in a register avoids chaining every pixel on a
  // store-to-load dependency through the hit buffer.
  constexpr int kChunk = 128;
  std::int32_t slots[kChunk];
  int valid_pixels = 0, rim_points = 0, content_points = 0;
  std::size_t run_slot = 0;
  std::uint32_t run_count = 0;
  for (int v = v0; v <= v1; ++v) {
    const double b = (double(v) + 0.5 - f.cy) * inv_fy;
    const float rdx = float(b * r1.x() + r2.x()), rdy = float(b * r1.y() + r2.y()), rdz = float(b * r1.z() + r2.z());
    const float* depth_row = f.depth.data() + std::size_t(v) * std::size_t(f.width);
    for (int u_begin = u0; u_begin <= u1; u_begin += kChunk) {
      const int n = std::min(kChunk, u1 - u_begin + 1);
      const float* zs = depth_row + u_begin;
      valid_pixels += classify_chunk(zs, u_begin, n, px, rdx, rdy, rdz, slots);
      for (int i = 0; i < n; ++i) {
        const std::int32_t slot = slots[i];
        if (slot < 0) {
          rim_points += slot == -2 ? 1 : 0;
          continue;
        }
        content_points += slot & 1;
        if (std::size_t(slot) != run_slot) {
          if (run_count > 0) hits_[run_slot] += run_count;
          run_slot = std::size_t(slot);
          run_count = 0;
        }
        ++run_count;
      }
    }
  }
  if (run_count > 0) hits_[run_slot] += run_count;
  st.valid_pixels = valid_pixels;
  st.rim_points = rim_points;
  st.content_points = content_points;
  st.floor_points = 0;
  for (std::size_t k = 0; k < hits_.size(); k += 2) st.floor_points += int(hits_[k]);

  // Carving the cells no point fell in (see carve_height_m): the centre at carve height seen from the camera; if
  // the depth of the pixel looking at it lies beyond it, the ray passed through — free evidence. Only for unseen
  // cells (the strip behind the near wall, the shadows of items): a cell with floor or content points keeps its own
  // evidence. carve_wall_shadow = false leaves out the cells the walls hide.
  if (carving()) {
    const Iso3 camera_T_box = box_T_camera.inverse(Eigen::Isometry);
    for (int r = 0; r < rows_; ++r)
      for (int c = 0; c < cols_; ++c) {
        const std::size_t k = std::size_t(r * cols_ + c);
        if (hits_[2 * k] != 0 || hits_[2 * k + 1] != 0) continue;
        // Where the segment camera → floor centre passes the rim height: outside the inner footprint, the wall
        // hides this floor (a camera at or below the rim: every floor is taken as wall-hidden).
        const double xf = (c + 0.5) * spec_.resolution_m, yf = (r + 0.5) * spec_.resolution_m;
        bool wall_hidden = true;
        if (t.z() > H) {
          const double a = H / t.z();
          const double xh = xf + (t.x() - xf) * a, yh = yf + (t.y() - yf) * a;
          wall_hidden = xh < 0 || xh > spec_.length_m || yh < 0 || yh > spec_.width_m;
        }
        st.wall_shadow_cells += wall_hidden ? 1 : 0;
        if (wall_hidden && !spec_.carve_wall_shadow) continue;
        const Vec3 pc =
            camera_T_box * Vec3((c + 0.5) * spec_.resolution_m, (r + 0.5) * spec_.resolution_m, spec_.carve_height_m);
        if (pc.z() <= 1e-6) continue;
        const double uc = f.fx * pc.x() / pc.z() + f.cx - 0.5, vc = f.fy * pc.y() / pc.z() + f.cy - 0.5;
        const int u = int(std::lround(uc)), v = int(std::lround(vc));
        if (u < 0 || v < 0 || u >= f.width || v >= f.height) continue;
        const float z = f.depth[std::size_t(v) * std::size_t(f.width) + std::size_t(u)];
        if (z > 0.0f && z <= std::numeric_limits<float>::max() && double(z) > pc.z() + spec_.carve_margin_m) {
          hits_[2 * k] = 1;  // one floor-like (free) observation
          ++st.carved_cells;
        }
      }
  }

  const float lmin = float(spec_.log_odds_min), lmax = float(spec_.log_odds_max);
  const float thr = float(spec_.free_threshold);
  const auto settle = std::uint8_t(spec_.settle_frames);
  for (std::size_t k = 0; k < log_odds_.size(); ++k) {
    const std::uint32_t content = hits_[2 * k + 1], floor = hits_[2 * k];
    const bool occ = content >= std::uint32_t(spec_.min_points_occupied) &&
                     double(content) >= spec_.min_occupied_fraction * double(content + floor);
    const bool fr = !occ && floor > 0;
    if (!occ && !fr) {  // unobserved: eq. (2) with no measurement leaves l unchanged
      if (settle_[k] > 0) --settle_[k];
      continue;
    }
    const bool was_free = belief_[k] < thr;
    if ((occ && was_free) || (fr && !was_free))
      settle_[k] = settle;  // evidence disagrees with the current state: recent change
    else if (settle_[k] > 0)
      --settle_[k];
    // seed 000, eq. (2): l_t = l_{t−1} + log(p(x|z)/(1 − p(x|z))), clamped.
    const float l = std::clamp(log_odds_[k] + (occ ? inc_occ_ : inc_free_), lmin, lmax);
    log_odds_[k] = l;
    belief_[k] = float(belief_from_log_odds(double(l)));  // seed 000, eq. (3) corrected
    if (occ)
      ++st.occupied_measurements;
    else
      ++st.free_measurements;
  }
  for (std::uint8_t s : settle_) st.unsettled_cells += s > 0 ? 1 : 0;
  st.nonstatic =
      st.rim_points >= spec_.nonstatic_min_rim_points || st.unsettled_cells >= spec_.nonstatic_min_unsettled_cells;
  stats_ = st;
  ++frames_;
  return OccupancyUpdateResult::kOk;
}

}  // namespace cellmate::perception
