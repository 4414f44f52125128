// cellmate/perception/box_measurement.cpp — the bench and a box of unknown size from depth (see box_measurement.hpp).
#include "cellmate/perception/box_measurement.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace cellmate::perception {

namespace {
bool finite_pos(double v) { return std::isfinite(v) && v > 0; }
constexpr double kTableBin = 0.001;   // table histogram bin (m)
constexpr double kHeightBin = 0.002;  // rim-height histogram bin (m)
constexpr double kRingMargin = 0.005;
constexpr double kFloorInset = 0.01;
constexpr int kMaxPerimeterBins = 512;
constexpr int kMaxCandidates = 6;
constexpr int kMinSidePoints = 10;

// q-quantile of v[0, n) (partially reorders it).
double quantile(float* v, int n, double q) {
  const int k = std::clamp(int(std::lround(q * (n - 1))), 0, n - 1);
  std::nth_element(v, v + k, v + n);
  return v[k];
}
double median_of(double* v, int n) {
  std::sort(v, v + n);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
double wrap(double a) { return std::remainder(a, 2 * M_PI); }
}  // namespace

Status validate(const BoxMeasurerParams& p) {
  auto bad = [](const char* m) { return Status(make_error(ErrorCode::kInvalidArgument, m)); };
  if (!(std::isfinite(p.table_z_min_m) && std::isfinite(p.table_z_max_m) && p.table_z_min_m < p.table_z_max_m))
    return bad("box measurer: need finite table_z_min_m < table_z_max_m");
  if ((p.table_z_max_m - p.table_z_min_m) / kTableBin > 1e6)
    return bad("box measurer: table_z_max_m - table_z_min_m must not exceed 1000 m");
  if (!p.workspace_min.allFinite() || !p.workspace_max.allFinite() ||
      (p.workspace_min.array() >= p.workspace_max.array()).any())
    return bad("box measurer: workspace_min must be < workspace_max, finite");
  if (!finite_pos(p.min_length_m) || !finite_pos(p.max_length_m) || p.min_length_m > p.max_length_m)
    return bad("box measurer: need finite 0 < min_length_m <= max_length_m");
  if (!finite_pos(p.min_width_m) || !finite_pos(p.max_width_m) || p.min_width_m > p.max_width_m)
    return bad("box measurer: need finite 0 < min_width_m <= max_width_m");
  if (p.min_width_m > p.max_length_m) return bad("box measurer: min_width_m must not exceed max_length_m");
  if (!finite_pos(p.min_height_m) || !finite_pos(p.max_height_m) || p.min_height_m > p.max_height_m)
    return bad("box measurer: need finite 0 < min_height_m <= max_height_m");
  if (p.max_height_m > 5.0) return bad("box measurer: max_height_m must not exceed 5 m");
  if (!finite_pos(p.max_wall_m)) return bad("box measurer: max_wall_m must be finite and > 0");
  if (2 * (p.max_wall_m + kRingMargin) >= p.min_width_m)
    return bad("box measurer: max_wall_m too large for min_width_m (the ring would fill the box)");
  if (!(std::isfinite(p.max_floor_m) && p.max_floor_m >= 0)) return bad("box measurer: max_floor_m must be >= 0");
  if (!finite_pos(p.table_band_m) || !finite_pos(p.rim_band_m))
    return bad("box measurer: table_band_m and rim_band_m must be finite and > 0");
  if (!(std::isfinite(p.cut_height_m) && p.cut_height_m > p.max_floor_m))
    return bad("box measurer: cut_height_m must be finite and above max_floor_m");
  if (p.cut_height_m >= p.min_height_m - p.rim_band_m)
    return bad("box measurer: cut_height_m must lie below the rim band of the lowest box (min_height_m - rim_band_m)");
  if (!(std::isfinite(p.max_table_tilt_rad) && p.max_table_tilt_rad > 0 && p.max_table_tilt_rad < M_PI / 4))
    return bad("box measurer: max_table_tilt_rad must be in (0, pi/4)");
  if (p.min_table_pixels < 3 || p.min_cluster_pixels < 1 || p.min_rim_points < 10 || p.min_occluder_pixels < 1)
    return bad(
        "box measurer: min_table_pixels >= 3, min_cluster_pixels >= 1, min_rim_points >= 10, "
        "min_occluder_pixels >= 1");
  if (!(std::isfinite(p.min_perimeter_coverage) && p.min_perimeter_coverage > 0 && p.min_perimeter_coverage <= 1))
    return bad("box measurer: min_perimeter_coverage must be in (0, 1]");
  if (!finite_pos(p.corner_tolerance_m) || !finite_pos(p.occluder_margin_m))
    return bad("box measurer: corner_tolerance_m and occluder_margin_m must be finite and > 0");
  if (!p.reference_x.allFinite() || p.reference_x.head<2>().norm() < 1e-9)
    return bad("box measurer: reference_x must be finite with a non-zero xy part");
  if (p.fuse_frames < 1 || p.fuse_frames > kMaxFuseFrames) return bad("box measurer: fuse_frames must be in 1..15");
  if (!finite_pos(p.fuse_tolerance_m) || !finite_pos(p.fuse_rotation_rad))
    return bad("box measurer: fuse_tolerance_m and fuse_rotation_rad must be finite and > 0");
  return {};
}

Result<BoxMeasurer> BoxMeasurer::create(const BoxMeasurerParams& params) {
  if (Status s = validate(params); !s) return s.error();
  BoxMeasurer m;
  m.p_ = params;
  m.table_hist_.assign(std::size_t(std::ceil((params.table_z_max_m - params.table_z_min_m) / kTableBin)) + 1, 0);
  m.height_hist_.assign(std::size_t(std::ceil((params.max_height_m + 2 * params.rim_band_m) / kHeightBin)) + 1, 0);
  return m;
}

void BoxMeasurer::fail(BoxStatus s, const char* reason) noexcept {
  out_.found = false;
  out_.pose_valid = false;
  out_.status = s;
  out_.reason = reason;
}

bool BoxMeasurer::fit_table() noexcept {
  // Mode of a 1 mm histogram of world z (5-bin window), then a plane z = a·(x−x0) + b·(y−y0) + c through the
  // points within table_band_m, refitted once on the first fit's inliers.
  std::fill(table_hist_.begin(), table_hist_.end(), 0);
  const std::size_t n = x_.size();
  const int nb = int(table_hist_.size());
  auto in_ws = [&](std::size_t i) {
    return x_[i] >= p_.workspace_min.x() && y_[i] >= p_.workspace_min.y() && x_[i] <= p_.workspace_max.x() &&
           y_[i] <= p_.workspace_max.y();
  };
  int total = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double z = z_[i];
    if (!(z >= p_.table_z_min_m && z <= p_.table_z_max_m) || !in_ws(i)) continue;  // NaN fails
    ++table_hist_[std::size_t(std::min(nb - 1, int((z - p_.table_z_min_m) / kTableBin)))];
    ++total;
  }
  if (total < p_.min_table_pixels) return false;
  int best = 0, best_s = -1;
  for (int b = 0; b < nb; ++b) {
    int s = 0;
    for (int k = std::max(0, b - 2); k <= std::min(nb - 1, b + 2); ++k) s += table_hist_[std::size_t(k)];
    if (s > best_s) best_s = s, best = b;
  }
  plane_[0] = plane_[1] = 0;
  plane_[2] = p_.table_z_min_m + (best + 0.5) * kTableBin;
  bool have_ref = false;
  for (int pass = 0; pass < 2; ++pass) {
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    int cnt = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(z_[i]) || !in_ws(i)) continue;
      if (!have_ref) pc_ = Vec2(x_[i], y_[i]), have_ref = true;  // pass 0: plane_ is flat, pc_ does not matter
      if (std::abs(double(z_[i]) - table_at(x_[i], y_[i])) > p_.table_band_m) continue;
      const Eigen::Vector3d a(double(x_[i]) - pc_.x(), double(y_[i]) - pc_.y(), 1.0);
      ata += a * a.transpose();
      atb += a * double(z_[i]);
      ++cnt;
    }
    if (cnt < p_.min_table_pixels) return false;
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
    const Eigen::Vector3d sol = ldlt.solve(atb);
    if (ldlt.info() != Eigen::Success || !sol.allFinite()) {  // collinear inliers: keep the flat mode
      out_.table_pixels = cnt;
      continue;
    }
    plane_[0] = sol.x(), plane_[1] = sol.y(), plane_[2] = sol.z();
    out_.table_pixels = cnt;
  }
  out_.table_tilt_rad = std::atan(std::hypot(plane_[0], plane_[1]));
  return true;
}

bool BoxMeasurer::fit_rim(int begin, int end, double h, const Rect* gate, const Vec2* axis, Rect& r,
                          int& n_out) const noexcept {
  const double band = p_.rim_band_m, g = p_.corner_tolerance_m;
  Vec2 gx = Vec2::UnitX(), gy = Vec2::UnitY(), gc = Vec2::Zero();
  double hx = 0, hy = 0;
  if (gate) {
    gc = gate->centre, gx = gate->axis, gy = Vec2(-gx.y(), gx.x());
    hx = 0.5 * gate->length + g, hy = 0.5 * gate->width + g;
  }
  auto take = [&](std::int32_t i, Vec2& q) {
    if (std::abs(double(z_[std::size_t(i)]) - h) > band) return false;
    q = Vec2(x_[std::size_t(i)], y_[std::size_t(i)]);
    if (!gate) return true;
    const Vec2 d = q - gc;
    return std::abs(d.dot(gx)) <= hx && std::abs(d.dot(gy)) <= hy;
  };
  int n = 0;
  Vec2 ref = Vec2::Zero(), s1 = Vec2::Zero();
  for (int k = begin; k < end; ++k) {
    Vec2 q;
    if (!take(queue_[std::size_t(k)], q)) continue;
    if (n == 0) ref = q;
    const Vec2 d = q - ref;
    s1 += d;
    ++n;
  }
  n_out = n;
  if (n < p_.min_rim_points) return false;
  const Vec2 m = s1 / n;
  // First axis: the minimum-area bounding rectangle (1° steps, then 0.05° around the best), not PCA — the camera
  // sees the walls facing away from it much denser than the others (their outer faces), and PCA of such an uneven
  // ring was off by 30° on the simulator's frames; the hull's rectangle does not depend on the density.
  // The extents along a direction are those of the points' convex hull, so the 131 trial angles below visit its
  // vertices only (Andrew's monotone chain; OpenCV's convexHull allocates per call).
  int nh = 0;
  const Vec2* hull = nullptr;
  auto area = [&](double th) {
    const Vec2 u(std::cos(th), std::sin(th)), v(-u.y(), u.x());
    double lo1 = std::numeric_limits<double>::infinity(), hi1 = -lo1, lo2 = lo1, hi2 = -lo1;
    for (int k = 0; k < nh; ++k) {
      const Vec2& d = hull[k];
      const double a = d.dot(u), b = d.dot(v);
      lo1 = std::min(lo1, a), hi1 = std::max(hi1, a), lo2 = std::min(lo2, b), hi2 = std::max(hi2, b);
    }
    return (hi1 - lo1) * (hi2 - lo2);
  };
  Vec2 ax;
  if (axis) {
    ax = *axis;
  } else {
    // The points relative to ref, sorted, in hull_[0, m); the chain (lower, then upper) behind them.
    int m = 0;
    for (int k = begin; k < end; ++k) {
      Vec2 q;
      if (take(queue_[std::size_t(k)], q)) hull_[std::size_t(m++)] = q - ref;
    }
    Vec2* pts = hull_.data();
    std::sort(pts, pts + m,
              [](const Vec2& a, const Vec2& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
    auto cross = [](const Vec2& o, const Vec2& a, const Vec2& b) {
      return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
    };
    Vec2* out = pts + m;
    int t = 0;
    if (m < 3) {
      out = pts, t = m;
    } else {
      for (int i = 0; i < m; ++i) {
        while (t >= 2 && cross(out[t - 2], out[t - 1], pts[i]) <= 0) --t;
        out[t++] = pts[i];
      }
      for (int i = m - 2, lower = t + 1; i >= 0; --i) {
        while (t >= lower && cross(out[t - 2], out[t - 1], pts[i]) <= 0) --t;
        out[t++] = pts[i];
      }
      --t;  // the last is the first
    }
    hull = out, nh = t;
    double best_th = 0, best_a = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 90; ++k)
      if (const double a = area(k * M_PI / 180); a < best_a) best_a = a, best_th = k * M_PI / 180;
    const double c = best_th;
    for (int k = -20; k <= 20; ++k)
      if (const double a = area(c + k * 0.05 * M_PI / 180); a < best_a) best_a = a, best_th = c + k * 0.05 * M_PI / 180;
    ax = Vec2(std::cos(best_th), std::sin(best_th));
  }
  if (!ax.allFinite()) return false;
  const Vec2 ay(-ax.y(), ax.x()), mean = ref + m;
  double lo1 = std::numeric_limits<double>::infinity(), hi1 = -lo1, lo2 = lo1, hi2 = -lo1;
  for (int k = begin; k < end; ++k) {
    Vec2 q;
    if (!take(queue_[std::size_t(k)], q)) continue;
    const Vec2 d = q - mean;
    const double a = d.dot(ax), b = d.dot(ay);
    lo1 = std::min(lo1, a), hi1 = std::max(hi1, a), lo2 = std::min(lo2, b), hi2 = std::max(hi2, b);
  }
  r.centre = mean + ax * (0.5 * (lo1 + hi1)) + ay * (0.5 * (lo2 + hi2));
  r.axis = ax, r.length = hi1 - lo1, r.width = hi2 - lo2;
  if (r.width > r.length) {  // x is the long side
    std::swap(r.length, r.width);
    r.axis = ay;
  }
  return true;
}

bool BoxMeasurer::wall_direction(int begin, int end, double h, const Rect& r, double inward,
                                 Vec2& axis) const noexcept {
  // As BoxDetector::wall_direction: every rim point to its nearest wall (corners skipped), centred per wall, the
  // short walls turned by 90°, the pooled scatter's major axis is the long-side direction.
  const Vec2 ax = r.axis, ay(-ax.y(), ax.x());
  const double hl = 0.5 * r.length, hw = 0.5 * r.width, corner = p_.corner_tolerance_m;
  Vec2 s1[4] = {Vec2::Zero(), Vec2::Zero(), Vec2::Zero(), Vec2::Zero()};
  Eigen::Matrix2d s2[4] = {Eigen::Matrix2d::Zero(), Eigen::Matrix2d::Zero(), Eigen::Matrix2d::Zero(),
                           Eigen::Matrix2d::Zero()};
  int cnt[4] = {0, 0, 0, 0};
  for (int k = begin; k < end; ++k) {
    const std::size_t i = std::size_t(queue_[std::size_t(k)]);
    if (std::abs(double(z_[i]) - h) > p_.rim_band_m) continue;
    const Vec2 d = Vec2(x_[i], y_[i]) - r.centre;
    const double a = d.dot(ax), b = d.dot(ay);
    const double ea = hl - std::abs(a), eb = hw - std::abs(b);
    if (ea < -corner || eb < -corner || std::min(ea, eb) > inward) continue;
    if (std::abs(ea) < corner && std::abs(eb) < corner) continue;
    int side;
    Vec2 q;
    if (std::abs(eb) < std::abs(ea))
      side = b > 0 ? 0 : 1, q = d;
    else
      side = a > 0 ? 2 : 3, q = Vec2(d.y(), -d.x());
    s1[side] += q;
    s2[side] += q * q.transpose();
    ++cnt[side];
  }
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  int used = 0;
  for (int s = 0; s < 4; ++s) {
    if (cnt[s] < kMinSidePoints) continue;
    scatter += s2[s] - s1[s] * s1[s].transpose() / cnt[s];
    used += cnt[s];
  }
  if (used < p_.min_rim_points) return false;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(scatter);
  Vec2 a = es.eigenvectors().col(1).normalized();
  if (!a.allFinite()) return false;
  if (a.dot(ax) < 0) a = -a;
  axis = a;
  return true;
}

bool BoxMeasurer::ring(int begin, int end, double h, const Rect& r, double& coverage) const noexcept {
  const Vec2 ax = r.axis, ay(-ax.y(), ax.x());
  const double hl = 0.5 * r.length, hw = 0.5 * r.width, rw = p_.max_wall_m + kRingMargin, g = p_.corner_tolerance_m;
  const double perimeter = 2 * (r.length + r.width);
  const int nbins = std::clamp(int(std::ceil(perimeter / 0.01)), 4, kMaxPerimeterBins);
  std::array<std::uint8_t, kMaxPerimeterBins> hit{};
  int n_ring = 0, n_in = 0;
  for (int k = begin; k < end; ++k) {
    const std::size_t i = std::size_t(queue_[std::size_t(k)]);
    if (std::abs(double(z_[i]) - h) > p_.rim_band_m) continue;
    const Vec2 d = Vec2(x_[i], y_[i]) - r.centre;
    const double a = d.dot(ax), b = d.dot(ay);
    const double ea = hl - std::abs(a), eb = hw - std::abs(b);
    if (ea < -g || eb < -g) continue;
    if (std::min(ea, eb) > rw) {
      ++n_in;
      continue;
    }
    ++n_ring;
    // Position along the perimeter, counter-clockwise from (+x, −y): +x side, +y side, −x side, −y side.
    double s;
    if (std::abs(ea) < std::abs(eb))
      s = a > 0 ? b + hw : r.width + r.length + (hw - b);
    else
      s = b > 0 ? r.width + (hl - a) : 2 * r.width + r.length + (a + hl);
    const int bin = std::clamp(int(s / perimeter * nbins), 0, nbins - 1);
    hit[std::size_t(bin)] = 1;
  }
  int covered = 0;
  for (int b = 0; b < nbins; ++b) covered += hit[std::size_t(b)];
  coverage = double(covered) / nbins;
  const double a_in = std::max(0.0, (r.length - 2 * rw) * (r.width - 2 * rw));
  const double a_ring = r.length * r.width - a_in;
  // Open top: far fewer rim-height points inside than on the ring, per area.
  return a_ring > 0 && n_ring >= p_.min_rim_points && double(n_in) * a_ring < 0.2 * double(n_ring) * a_in;
}

void BoxMeasurer::outer_edges(int begin, int end, double h, double inward, Rect& r) noexcept {
  const Vec2 ax = r.axis, ay(-ax.y(), ax.x());
  const double hl = 0.5 * r.length, hw = 0.5 * r.width, g = p_.corner_tolerance_m;
  // Side of a rim point (0: +x, 1: −x, 2: +y, 3: −y) and its outward offset from the centre; −1 when not a wall
  // point (outside the gate, farther inside than `inward`, or at a corner).
  auto classify = [&](std::size_t i, double& off) {
    if (std::abs(double(z_[i]) - h) > p_.rim_band_m) return -1;
    const Vec2 d = Vec2(x_[i], y_[i]) - r.centre;
    const double a = d.dot(ax), b = d.dot(ay);
    const double ea = hl - std::abs(a), eb = hw - std::abs(b);
    if (ea < -g || eb < -g || std::min(ea, eb) > inward) return -1;
    if (std::abs(ea) < g && std::abs(eb) < g) return -1;
    if (std::abs(ea) < std::abs(eb)) return off = std::abs(a), a > 0 ? 0 : 1;
    return off = std::abs(b), b > 0 ? 2 : 3;
  };
  int cnt[4] = {0, 0, 0, 0};
  for (int k = begin; k < end; ++k) {
    double off;
    const int s = classify(std::size_t(queue_[std::size_t(k)]), off);
    if (s >= 0) ++cnt[s];
  }
  const int start[4] = {0, cnt[0], cnt[0] + cnt[1], cnt[0] + cnt[1] + cnt[2]};
  int fill[4] = {start[0], start[1], start[2], start[3]};
  for (int k = begin; k < end; ++k) {
    double off;
    const int s = classify(std::size_t(queue_[std::size_t(k)]), off);
    if (s >= 0) scratch_[std::size_t(fill[s]++)] = float(off);
  }
  double outer[4] = {hl, hl, hw, hw};  // a side without points (hidden) keeps the extent
  for (int s = 0; s < 4; ++s)
    if (cnt[s] >= kMinSidePoints) outer[s] = quantile(scratch_.data() + start[s], cnt[s], 0.98);
  r.centre += ax * (0.5 * (outer[0] - outer[1])) + ay * (0.5 * (outer[2] - outer[3]));
  r.length = outer[0] + outer[1], r.width = outer[2] + outer[3];
}

bool BoxMeasurer::thickness(int begin, int end, double h, const Rect& r, double& wall) const noexcept {
  // Per side, in 2 cm segments along the wall: the innermost rim-band point (a wall facing the camera shows its
  // inner face: the exact inner edge; one facing away its top's innermost sample). The median over the segments
  // drops those where an item as tall as the rim stands against the wall; the median over the sides is the wall.
  constexpr double kSeg = 0.02;
  constexpr int kMaxSeg = 64;
  const Vec2 ax = r.axis, ay(-ax.y(), ax.x());
  const double hl = 0.5 * r.length, hw = 0.5 * r.width, rw = p_.max_wall_m + kRingMargin, g = p_.corner_tolerance_m;
  std::array<std::array<float, kMaxSeg>, 4> seg;
  for (auto& a : seg) a.fill(-1.0f);
  for (int k = begin; k < end; ++k) {
    const std::size_t i = std::size_t(queue_[std::size_t(k)]);
    if (std::abs(double(z_[i]) - h) > p_.rim_band_m) continue;
    const Vec2 d = Vec2(x_[i], y_[i]) - r.centre;
    const double a = d.dot(ax), b = d.dot(ay);
    const double ea = hl - std::abs(a), eb = hw - std::abs(b);
    if (ea < -g || eb < -g || std::min(ea, eb) > rw || (std::abs(ea) < g && std::abs(eb) < g)) continue;
    int side, j;
    double in;
    if (std::abs(ea) < std::abs(eb))
      side = a > 0 ? 0 : 1, in = ea, j = int((b + hw) / kSeg);
    else
      side = b > 0 ? 2 : 3, in = eb, j = int((a + hl) / kSeg);
    j = std::clamp(j, 0, kMaxSeg - 1);
    float& m = seg[std::size_t(side)][std::size_t(j)];
    m = std::max(m, float(in));
  }
  double per_side[4];
  int ns = 0;
  for (int s = 0; s < 4; ++s) {
    double v[kMaxSeg];
    int nv = 0;
    for (int j = 0; j < kMaxSeg; ++j)
      if (seg[std::size_t(s)][std::size_t(j)] >= 0) v[nv++] = seg[std::size_t(s)][std::size_t(j)];
    if (nv >= 3) per_side[ns++] = median_of(v, nv);
  }
  if (ns < 2) return false;
  wall = median_of(per_side, ns);
  return wall > 0 && wall <= p_.max_wall_m;
}

void BoxMeasurer::publish(const Frame& f, double coverage) noexcept {
  out_.table_valid = true;
  out_.table_z_m = f.table_z, out_.table_tilt_rad = f.tilt;
  out_.length_m = f.length, out_.width_m = f.width, out_.height_m = f.height;
  out_.wall_valid = f.wall_ok, out_.wall_m = f.wall_ok ? f.wall : 0.0;
  out_.floor_valid = f.floor_ok, out_.floor_m = f.floor_ok ? f.floor : std::numeric_limits<double>::quiet_NaN();
  Iso3 pose = Iso3::Identity();
  pose.linear() = AngleAxis(f.yaw, Vec3::UnitZ()).toRotationMatrix();
  pose.translation() = Vec3(f.cx, f.cy, f.table_z);
  out_.world_T_box = pose;
  const double sx[4] = {1, -1, -1, 1}, sy[4] = {1, 1, -1, -1};
  for (int c = 0; c < 4; ++c)
    out_.corners[std::size_t(c)] = pose * Vec3(sx[c] * 0.5 * f.length, sy[c] * 0.5 * f.width, f.height);
  out_.perimeter_coverage = coverage;
  out_.pose_valid = true;
}

const BoxMeasurement& BoxMeasurer::measure(const DepthSpan& depth, const PinholeCamera& cam) noexcept {
  out_.pose_valid = out_.table_valid = out_.wall_valid = out_.floor_valid = false;
  out_.settled = false;
  out_.frames_fused = 0;
  out_.table_pixels = out_.roi_pixels = out_.cluster_pixels = out_.rim_points = out_.floor_points = 0;
  out_.occluder_pixels = 0;
  out_.perimeter_coverage = 0;
  out_.corner_supported = {false, false, false, false};
  if (!cam.valid()) {
    fail(BoxStatus::kInvalidInput, "camera intrinsics or pose invalid");
    return out_;
  }
  if (depth.empty() || depth.width != cam.width || depth.height != cam.height) {
    fail(BoxStatus::kInvalidInput, "depth image empty or not the camera's size");
    return out_;
  }
  const std::size_t n = std::size_t(depth.width) * std::size_t(depth.height);
  if (depth.width != w_ || depth.height != h_) {  // the only allocations
    w_ = depth.width, h_ = depth.height;
    ax_.resize(std::size_t(w_)), by_.resize(std::size_t(h_));
    x_.resize(n), y_.resize(n), z_.resize(n), mask_.resize(n), queue_.resize(n), scratch_.resize(n);
    hull_.resize(2 * n + 2);
  }
  for (int u = 0; u < w_; ++u) ax_[std::size_t(u)] = float((u + 0.5 - cam.cx) / cam.fx);
  for (int v = 0; v < h_; ++v) by_[std::size_t(v)] = float((v + 0.5 - cam.cy) / cam.fy);

  // World points.
  const Mat3 rot = cam.world_T_camera.linear();
  const Vec3 t = cam.world_T_camera.translation();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  int valid = 0;
  for (int v = 0; v < h_; ++v)
    for (int u = 0; u < w_; ++u) {
      const std::size_t i = std::size_t(v) * std::size_t(w_) + std::size_t(u);
      const float d = depth.data[i];
      if (!valid_depth(d)) {
        x_[i] = y_[i] = z_[i] = nan;
        continue;
      }
      const Vec3 p = rot * Vec3(ax_[std::size_t(u)] * double(d), by_[std::size_t(v)] * double(d), double(d)) + t;
      x_[i] = float(p.x()), y_[i] = float(p.y()), z_[i] = float(p.z());
      ++valid;
    }
  if (valid == 0) {
    fail(BoxStatus::kInvalidInput, "no valid depth pixel (all 0, NaN or Inf)");
    return out_;
  }

  // 1. Table plane.
  if (!fit_table()) {
    fail(BoxStatus::kNotFound,
         "no table plane: too few points between table_z_min_m and table_z_max_m in the workspace");
    return out_;
  }
  out_.table_valid = true;
  out_.table_z_m = table_at(0.5 * (p_.workspace_min.x() + p_.workspace_max.x()),
                            0.5 * (p_.workspace_min.y() + p_.workspace_max.y()));
  if (out_.table_tilt_rad > p_.max_table_tilt_rad) {
    fail(BoxStatus::kNotFound, "table plane tilted more than max_table_tilt_rad (camera calibration?)");
    return out_;
  }

  // 2. Heights above the table plane and the pass-through.
  const double top = p_.max_height_m + p_.rim_band_m;
  int roi = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mask_[i] = 0;
    if (!std::isfinite(z_[i])) continue;
    const double hgt = double(z_[i]) - table_at(x_[i], y_[i]);
    z_[i] = float(hgt);
    if (hgt < p_.cut_height_m || hgt > top) continue;
    if (x_[i] < p_.workspace_min.x() || y_[i] < p_.workspace_min.y() || x_[i] > p_.workspace_max.x() ||
        y_[i] > p_.workspace_max.y())
      continue;
    mask_[i] = 1;
    ++roi;
  }
  out_.roi_pixels = roi;
  if (roi < p_.min_cluster_pixels) {
    fail(BoxStatus::kNotFound, "nothing stands on the table in the workspace (too few points above cut_height_m)");
    return out_;
  }

  // 3.–5. Components, rim-height candidates, the ring test.
  const int nbh = int(height_hist_.size());
  int best_begin = 0, best_end = 0, best_n = 0;
  double best_cov = -1, best_h = 0;
  Rect best;
  int tail = 0;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (mask_[seed] != 1) continue;
    const int begin = tail;
    tail = grow_component(mask_, queue_, w_, h_, seed, tail);
    if (tail - begin < p_.min_cluster_pixels) continue;
    std::fill(height_hist_.begin(), height_hist_.end(), 0);
    for (int k = begin; k < tail; ++k) {
      const double hz = z_[std::size_t(queue_[std::size_t(k)])];
      ++height_hist_[std::size_t(std::clamp(int(hz / kHeightBin), 0, nbh - 1))];
    }
    // Peaks of the 3-bin sums inside [min_height_m, max_height_m], the largest first.
    int cand[kMaxCandidates], cand_s[kMaxCandidates], nc = 0;
    auto s3 = [&](int b) {
      int s = 0;
      for (int k = std::max(0, b - 1); k <= std::min(nbh - 1, b + 1); ++k) s += height_hist_[std::size_t(k)];
      return s;
    };
    const int b_lo = std::max(1, int(p_.min_height_m / kHeightBin)),
              b_hi = std::min(nbh - 2, int(p_.max_height_m / kHeightBin));
    for (int b = b_lo; b <= b_hi; ++b) {
      const int s = s3(b);
      if (s < p_.min_rim_points || s < s3(b - 1) || s <= s3(b + 1)) continue;
      int pos;
      if (nc < kMaxCandidates)
        pos = nc++;
      else if (s > cand_s[kMaxCandidates - 1])
        pos = kMaxCandidates - 1;
      else
        continue;
      cand[pos] = b, cand_s[pos] = s;
      for (; pos > 0 && cand_s[pos] > cand_s[pos - 1]; --pos)
        std::swap(cand[pos], cand[pos - 1]), std::swap(cand_s[pos], cand_s[pos - 1]);
    }
    bool comp_ok = false;
    double comp_h = 0, comp_cov = 0;
    Rect comp;
    int comp_n = 0;
    for (int c = 0; c < nc; ++c) {
      // Rim height: the mean of the points within half the band of the peak, twice (the flat top, not the
      // wall faces below it).
      double h = (cand[c] + 0.5) * kHeightBin;
      for (int it = 0; it < 2; ++it) {
        double sum = 0;
        int cnt = 0;
        for (int k = begin; k < tail; ++k) {
          const double hz = z_[std::size_t(queue_[std::size_t(k)])];
          if (std::abs(hz - h) <= 0.5 * p_.rim_band_m) sum += hz, ++cnt;
        }
        if (cnt > 0) h = sum / cnt;
      }
      Rect r;
      int nr = 0;
      if (!fit_rim(begin, tail, h, nullptr, nullptr, r, nr)) continue;
      for (int pass = 0; pass < 6; ++pass) {
        Vec2 wall_axis;
        if (!wall_direction(begin, tail, h, r, p_.max_wall_m + kRingMargin, wall_axis)) break;
        Rect g;
        if (!fit_rim(begin, tail, h, pass == 0 ? nullptr : &r, &wall_axis, g, nr)) break;
        const double change =
            std::abs(std::atan2(r.axis.x() * g.axis.y() - r.axis.y() * g.axis.x(), r.axis.dot(g.axis)));
        r = g;
        if (change < 1e-5) break;
      }
      const double tol = p_.corner_tolerance_m;
      if (r.length < p_.min_length_m - tol || r.length > p_.max_length_m + tol || r.width < p_.min_width_m - tol ||
          r.width > p_.max_width_m + tol)
        continue;
      double cov = 0;
      if (!ring(begin, tail, h, r, cov) || cov < p_.min_perimeter_coverage) continue;
      // The walls' faces make a ring at every height below the rim: the rim is the highest ring.
      if (!comp_ok || h > comp_h) comp_ok = true, comp_h = h, comp_cov = cov, comp = r, comp_n = nr;
    }
    // Across components (two boxes, say), the better covered ring.
    if (comp_ok && comp_cov > best_cov)
      best_cov = comp_cov, best = comp, best_h = comp_h, best_begin = begin, best_end = tail, best_n = comp_n;
  }
  if (best_cov < 0) {
    fail(BoxStatus::kNotFound, "no open-top box in the size ranges (no ring of rim points on the table)");
    return out_;
  }
  out_.cluster_pixels = best_end - best_begin;
  out_.rim_points = best_n;

  // 6. Outer edges and wall thickness.
  // The outer edges on the ring, the wall from them; then the axis and the edges again from the wall points
  // only (inward ≤ wall + 3 mm): an item against a wall near rim height no longer pulls the line fit.
  outer_edges(best_begin, best_end, best_h, p_.max_wall_m + kRingMargin, best);
  double wall = 0;
  const bool wall_ok = thickness(best_begin, best_end, best_h, best, wall);
  if (wall_ok) {
    Vec2 axis2;
    if (wall_direction(best_begin, best_end, best_h, best, wall + 0.003, axis2)) {
      best.axis = axis2;
      outer_edges(best_begin, best_end, best_h, wall + 0.003, best);
    }
  }
  if (best.length < p_.min_length_m || best.length > p_.max_length_m || best.width < p_.min_width_m ||
      best.width > p_.max_width_m) {
    fail(BoxStatus::kNotFound, "the box's measured length or width is outside the size ranges");
    return out_;
  }
  const Vec2 bx = best.axis, by(-bx.y(), bx.x());

  // 7. Floor, 8. occluders: every valid pixel in the footprint.
  const double fx = 0.5 * best.length - (wall_ok ? wall : p_.max_wall_m) - kFloorInset;
  const double fy = 0.5 * best.width - (wall_ok ? wall : p_.max_wall_m) - kFloorInset;
  const double ox = 0.5 * best.length - kFloorInset, oy = 0.5 * best.width - kFloorInset;
  const double occ_top = best_h + p_.occluder_margin_m;
  int nf = 0, occ = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float hz = z_[i];
    if (!std::isfinite(hz)) continue;
    const Vec2 q = Vec2(x_[i], y_[i]) - best.centre;
    const double a = std::abs(q.dot(bx)), b = std::abs(q.dot(by));
    if (double(hz) > occ_top && a <= ox && b <= oy) ++occ;
    if (std::abs(double(hz)) < p_.cut_height_m && a <= fx && b <= fy) scratch_[std::size_t(nf++)] = hz;
  }
  out_.occluder_pixels = occ;
  out_.floor_points = nf;
  const bool floor_ok = nf >= p_.min_rim_points && fx > 0 && fy > 0;
  const double floor = floor_ok ? quantile(scratch_.data(), nf, 0.5) : 0.0;

  // Frame sign: x towards the previous x (or the reference).
  const Vec2 ref = (p_.follow_previous && have_previous_) ? previous_x_ : Vec2(p_.reference_x.head<2>());
  Vec2 axis = best.axis;
  if (axis.dot(ref) < 0) axis = -axis;
  Frame f{};
  f.cx = best.centre.x(), f.cy = best.centre.y(), f.yaw = std::atan2(axis.y(), axis.x());
  f.length = best.length, f.width = best.width, f.height = best_h, f.wall = wall, f.wall_ok = wall_ok;
  f.floor = floor, f.floor_ok = floor_ok, f.table_z = table_at(f.cx, f.cy), f.tilt = out_.table_tilt_rad;

  // Corner support (seed 000 §3.1), on this frame's rectangle.
  {
    const double sx[4] = {1, -1, -1, 1}, sy[4] = {1, 1, -1, -1};
    const Vec2 ay(-axis.y(), axis.x());
    Vec2 c2[4];
    for (int c = 0; c < 4; ++c)
      c2[c] = best.centre + axis * (sx[c] * 0.5 * best.length) + ay * (sy[c] * 0.5 * best.width);
    const double tol2 = p_.corner_tolerance_m * p_.corner_tolerance_m;
    for (int k = best_begin; k < best_end; ++k) {
      const std::size_t i = std::size_t(queue_[std::size_t(k)]);
      if (std::abs(double(z_[i]) - best_h) > p_.rim_band_m) continue;
      const Vec2 q(x_[i], y_[i]);
      for (int c = 0; c < 4; ++c)
        if ((q - c2[c]).squaredNorm() <= tol2) out_.corner_supported[std::size_t(c)] = true;
    }
  }

  if (occ >= p_.min_occluder_pixels) {  // this frame only; the history is left as it was
    publish(f, best_cov);
    out_.frames_fused = 1;
    out_.found = false;
    out_.status = BoxStatus::kOccluded;
    out_.reason = "points above the rim inside the box footprint (non-static scene)";
    return out_;
  }

  // 9. Fusion: the median over the consistent history.
  auto median_frame = [&]() {
    double v[10][kMaxFuseFrames];
    int nw = 0, nfl = 0;
    const double yref = history_[std::size_t((history_head_ + kMaxFuseFrames - 1) % kMaxFuseFrames)].yaw;
    for (int k = 0; k < history_n_; ++k) {
      const Frame& h = history_[std::size_t((history_head_ + kMaxFuseFrames - 1 - k) % kMaxFuseFrames)];
      v[0][k] = h.cx, v[1][k] = h.cy, v[2][k] = yref + wrap(h.yaw - yref), v[3][k] = h.length;
      v[4][k] = h.width, v[5][k] = h.height, v[8][k] = h.table_z, v[9][k] = h.tilt;
      if (h.wall_ok) v[6][nw++] = h.wall;
      if (h.floor_ok) v[7][nfl++] = h.floor;
    }
    Frame m{};
    m.cx = median_of(v[0], history_n_), m.cy = median_of(v[1], history_n_), m.yaw = median_of(v[2], history_n_);
    m.length = median_of(v[3], history_n_), m.width = median_of(v[4], history_n_);
    m.height = median_of(v[5], history_n_), m.table_z = median_of(v[8], history_n_);
    m.tilt = median_of(v[9], history_n_);
    m.wall_ok = nw > 0, m.wall = nw > 0 ? median_of(v[6], nw) : 0.0;
    m.floor_ok = nfl > 0, m.floor = nfl > 0 ? median_of(v[7], nfl) : 0.0;
    return m;
  };
  if (history_n_ > 0) {
    const Frame m = median_frame();
    const double tol = p_.fuse_tolerance_m;
    const bool same = std::hypot(f.cx - m.cx, f.cy - m.cy) <= tol && std::abs(f.length - m.length) <= tol &&
                      std::abs(f.width - m.width) <= tol && std::abs(f.height - m.height) <= tol &&
                      std::abs(wrap(f.yaw - m.yaw)) <= p_.fuse_rotation_rad;
    if (!same) history_n_ = 0;  // moved or exchanged: start over
  }
  history_[std::size_t(history_head_)] = f;
  history_head_ = (history_head_ + 1) % kMaxFuseFrames;
  history_n_ = std::min(history_n_ + 1, p_.fuse_frames);
  const Frame m = median_frame();
  publish(m, best_cov);
  out_.frames_fused = history_n_;
  out_.settled = history_n_ >= p_.fuse_frames;
  out_.found = true;
  out_.status = BoxStatus::kFound;
  out_.reason = "box measured";
  previous_x_ = Vec2(std::cos(m.yaw), std::sin(m.yaw));
  have_previous_ = true;
  return out_;
}

}  // namespace cellmate::perception
