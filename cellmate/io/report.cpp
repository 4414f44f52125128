// cellmate/io/report.cpp — see report.hpp.
//
// The data document (JSON) that report.js reads:
//   run        /cellmate/run_info (cell, scenario, scenario_file, seed, duration_s, timestep_s) or {}
//   summary    /cellmate/summary (DIR/summary.json's content) or null for a cut log
//   log        {messages, truncated, truncation}
//   t_end      s, the last message's time
//   plots      [{id, title, unit, group, tables: [{t: [s], series: [{label, axis, dash, y: [...]}]}]}] — a plot's
//              tables have their own time bases; the page joins them. y may hold null (NaN in the log).
//   bands      [{t0, t1, state}] task-state intervals from /cellmate/task_state
//   events     [{t, kind, text}] from /cellmate/events
//   metrics    [{name, value, unit}] from /cellmate/metrics
//   scene      [{frame, type, pose: [x y z qx qy qz qw], scale: [3], color: [4], points: [x y z ...]}] /scene
//   replay     {frames: [name], tracks: [{t: [s], p: [x y z qx qy qz qw per t]} per frame]}: world poses composed
//              along the /tf + /tf_static tree (an empty parent reads as world, as older logs wrote them), only
//              frames that carry geometry, sampled at a bounded rate, then per frame only the samples that
//              linear interpolation needs (simplify_track); a frame missing in a sample keeps its previous pose
//   grids      [{t, rows, cols, resolution, origin: [7], data: [0…100 | -1]}] from /cellmate/occupancy_grid:
//              only grids that changed, at most max_grids (select_grids below says which)
//   iterations [{n, t, panel, grid}] one per grid_overlay panel (a placing iteration, seed 000 Fig. 9): its
//              time, its index in panels, and the index in grids of the grid it was computed on
//   comparison null, or comparison_json(...) (this run beside others) when the caller gave one
//   cameras    [{topic, encoding, frames: [{t, w, h, lo, hi, b64}]}] from /camera/<id>/image: at most
//              max_camera_frames per camera, evenly spread, box-filtered to at most camera_width px wide, as
//              8-bit base64 (mono8 as it is; 16UC1 depth (mm), 32FC1 thermal mapped [lo, hi] → 1…255, 0 = invalid)
//   panels     [{t, panel: {...}}] from /cellmate/panels (hal::PanelView documents the kinds), in time order
#include "cellmate/io/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <set>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "cellmate/core/text.hpp"
#include "cellmate/io/cdr.hpp"
#include "cellmate/io/report_assets.hpp"

namespace cellmate::io {
namespace {

using nlohmann::json;
namespace m = msg;

double secs(const m::Time& t) { return double(t.sec) + 1e-9 * double(t.nanosec); }

// Rounded so that the page stays small: 0.1 mm, 1e-4 of a quaternion, 1 mN. Dividing the rounded integer by
// 1/q (an exact power of ten for q = 10^-k) gives the double nearest to the decimal, which JSON prints in as
// few digits as it has; multiplying by q would not (0.1 * 3 prints as 0.30000000000000004: 2.5× the text).
double round_to(double v, double q) {
  if (q >= 1.0) return std::round(v / q) * q;
  return std::round(v / q) / std::round(1.0 / q);
}
json num(double v, double q = 1e-4) {
  if (!std::isfinite(v)) return nullptr;
  return round_to(v, q);
}

// A table of series that share a time base, decimated by min/max per bucket as samples arrive.
//
// Samples go into buckets of k consecutive samples (k = 1 at first) holding, per series, the first and last
// sample times and the minimum and maximum finite value with their sample index; when there are 2·P buckets
// (P = max(2, max_points)), neighbours merge pairwise and k doubles. So memory is O(P · series) whatever the
// run's length. Output: every sample when there are at most P; otherwise P/2 groups of consecutive buckets,
// each emitted as two points (first and last sample time of the group; the group's min and max in the order
// they occurred), so that force peaks survive. Up to 2·P samples (k = 1) the groups are exactly the former
// whole-log buckets [b·n/B, (b+1)·n/B); beyond, their edges fall on multiples of k (< n/P samples off).
class Table {
 public:
  struct Series {
    std::string label;
    int axis = -1;  // 0, 1, 2 for x, y, z (colours), -1 otherwise
    bool dash = false;
  };

  void add(std::string label, int axis = -1, bool dash = false) { series_.push_back({std::move(label), axis, dash}); }
  bool has_series() const { return !series_.empty(); }
  std::size_t series_count() const { return series_.size(); }
  bool empty() const { return n_ == 0; }
  bool all_nan() const { return !any_finite_; }

  /// One sample: y[s] per series (series_count() values).
  void push(double t, std::span<const double> y, int max_points) {
    const std::size_t ns = series_.size();
    const std::size_t cap = 2 * std::size_t(std::max(2, max_points));
    if (buckets_.empty() || buckets_.back().count == k_) {
      if (buckets_.size() == cap) halve();
      buckets_.push_back({t, t, n_, 0});
      ext_.resize(ext_.size() + 2 * ns, Extreme{std::numeric_limits<double>::quiet_NaN(), n_});
    }
    Bucket& b = buckets_.back();
    Extreme* e = ext_.data() + (buckets_.size() - 1) * 2 * ns;
    b.t1 = t;
    ++b.count;
    for (std::size_t s = 0; s < ns; ++s) {
      const Extreme x{y[s], n_};
      any_finite_ = any_finite_ || std::isfinite(y[s]);
      e[2 * s] = b.count == 1 ? x : lower(e[2 * s], x);
      e[2 * s + 1] = b.count == 1 ? x : higher(e[2 * s + 1], x);
    }
    ++n_;
  }

  json to_json(int max_points, double q) const {
    const std::size_t ns = series_.size();
    json jt = json::array();
    std::vector<json> ys(ns, json::array());
    if (n_ <= std::uint64_t(std::max(2, max_points))) {  // every sample (k is still 1)
      for (std::size_t i = 0; i < buckets_.size(); ++i) {
        jt.push_back(round_to(buckets_[i].t0, 1e-4));
        for (std::size_t s = 0; s < ns; ++s) ys[s].push_back(num(ext_[i * 2 * ns + 2 * s].v, q));
      }
    } else {
      const std::size_t m = buckets_.size(), groups = std::size_t(std::max(1, max_points / 2));
      std::vector<Extreme> lo(ns), hi(ns);
      for (std::size_t g = 0; g < groups; ++g) {
        const std::size_t j0 = g * m / groups, j1 = std::max(j0 + 1, (g + 1) * m / groups);
        for (std::size_t s = 0; s < ns; ++s) {
          lo[s] = ext_[j0 * 2 * ns + 2 * s];
          hi[s] = ext_[j0 * 2 * ns + 2 * s + 1];
          for (std::size_t j = j0 + 1; j < j1; ++j) {
            lo[s] = lower(lo[s], ext_[j * 2 * ns + 2 * s]);
            hi[s] = higher(hi[s], ext_[j * 2 * ns + 2 * s + 1]);
          }
        }
        const std::uint64_t i_first = buckets_[j0].i0, i_last = buckets_[j1 - 1].i0 + buckets_[j1 - 1].count - 1;
        jt.push_back(round_to(buckets_[j0].t0, 1e-4));
        for (std::size_t s = 0; s < ns; ++s) ys[s].push_back(num(lo[s].i <= hi[s].i ? lo[s].v : hi[s].v, q));
        if (i_last > i_first) {
          jt.push_back(round_to(buckets_[j1 - 1].t1, 1e-4));
          for (std::size_t s = 0; s < ns; ++s) ys[s].push_back(num(lo[s].i <= hi[s].i ? hi[s].v : lo[s].v, q));
        }
      }
    }
    json out = {{"t", jt}, {"series", json::array()}};
    for (std::size_t s = 0; s < ns; ++s)
      out["series"].push_back(
          {{"label", series_[s].label}, {"axis", series_[s].axis}, {"dash", series_[s].dash}, {"y", ys[s]}});
    return out;
  }

 private:
  struct Bucket {
    double t0, t1;     // s: first and last sample time
    std::uint64_t i0;  // index of the first sample
    std::uint64_t count;
  };
  struct Extreme {
    double v;         // NaN when the bucket has no finite value
    std::uint64_t i;  // its sample index (the bucket's first when v is NaN)
  };
  // The earliest minimum (maximum) finite value of two neighbouring ranges, `a` the earlier: the same as one
  // scan over both (ties keep the earlier sample; a range without a finite value keeps its first index).
  static Extreme lower(const Extreme& a, const Extreme& b) {
    return std::isfinite(b.v) && (!std::isfinite(a.v) || b.v < a.v) ? b : a;
  }
  static Extreme higher(const Extreme& a, const Extreme& b) {
    return std::isfinite(b.v) && (!std::isfinite(a.v) || b.v > a.v) ? b : a;
  }
  void halve() {
    const std::size_t ns = series_.size(), m = buckets_.size() / 2;
    for (std::size_t j = 0; j < m; ++j) {
      const Bucket &a = buckets_[2 * j], &b = buckets_[2 * j + 1];
      buckets_[j] = {a.t0, b.t1, a.i0, a.count + b.count};
      for (std::size_t s = 0; s < ns; ++s) {
        const Extreme* ea = ext_.data() + 2 * j * 2 * ns;
        const Extreme* eb = ea + 2 * ns;
        const Extreme l = lower(ea[2 * s], eb[2 * s]), h = higher(ea[2 * s + 1], eb[2 * s + 1]);
        ext_[j * 2 * ns + 2 * s] = l;
        ext_[j * 2 * ns + 2 * s + 1] = h;
      }
    }
    buckets_.resize(m);
    ext_.resize(m * 2 * ns);
    k_ *= 2;
  }

  std::vector<Series> series_;
  std::vector<Bucket> buckets_;
  std::vector<Extreme> ext_;  // per bucket, per series: min, max
  std::uint64_t n_ = 0, k_ = 1;
  bool any_finite_ = false;
};

struct Plot {
  std::string id, title, unit, group;
  std::vector<const Table*> tables;
  double q = 1e-4;
};

const char* kAxis[3] = {"x", "y", "z"};

json pose_json(const m::Pose& p) {
  return {num(p.position.x),    num(p.position.y),    num(p.position.z),   num(p.orientation.x),
          num(p.orientation.y), num(p.orientation.z), num(p.orientation.w)};
}

std::string base64(const std::vector<std::uint8_t>& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < in.size(); i += 3) {
    const std::uint32_t a = in[i], b = i + 1 < in.size() ? in[i + 1] : 0, c = i + 2 < in.size() ? in[i + 2] : 0;
    const std::uint32_t v = (a << 16) | (b << 8) | c;
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < in.size() ? k[(v >> 6) & 63] : '=';
    out += i + 2 < in.size() ? k[v & 63] : '=';
  }
  return out;
}

// One camera frame as an 8-bit thumbnail (box filter), or null for an encoding the page does not draw.
json thumbnail(const m::Image& img, int max_width, double t) {
  const bool mono = img.encoding == "mono8";
  const bool u16 = img.encoding == "16UC1";  // depth in mm, 0 = invalid (shown in m)
  const bool f32 = img.encoding == "32FC1" || u16;
  if ((!mono && !f32) || img.width == 0 || img.height == 0) return nullptr;
  const std::size_t bpp = mono ? 1 : u16 ? 2 : 4;
  if (img.step < img.width * bpp || img.data.size() < std::size_t(img.step) * img.height) return nullptr;
  const int f = std::max(1, int((img.width + std::uint32_t(max_width) - 1) / std::uint32_t(max_width)));
  const int w = int(img.width) / f, h = int(img.height) / f;
  if (w <= 0 || h <= 0) return nullptr;
  const auto value = [&](int u, int v) -> double {
    const std::uint8_t* row = img.data.data() + std::size_t(v) * img.step;
    if (mono) return row[u];
    if (u16) {
      std::uint16_t mm;
      std::memcpy(&mm, row + 2 * std::size_t(u), 2);
      return mm * 1e-3;
    }
    float x;
    std::memcpy(&x, row + 4 * std::size_t(u), 4);
    return x;
  };
  std::vector<double> avg(std::size_t(w) * std::size_t(h), 0.0);
  double lo = 1e300, hi = -1e300;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double sum = 0;
      int n = 0;
      for (int dy = 0; dy < f; ++dy)
        for (int dx = 0; dx < f; ++dx) {
          const double v = value(x * f + dx, y * f + dy);
          if (!std::isfinite(v) || (f32 && v == 0.0)) continue;  // 0 = invalid depth
          sum += v, ++n;
        }
      const double a = n ? sum / n : std::numeric_limits<double>::quiet_NaN();
      avg[std::size_t(y) * std::size_t(w) + std::size_t(x)] = a;
      if (n) lo = std::min(lo, a), hi = std::max(hi, a);
    }
  if (mono) lo = 0, hi = 255;
  if (!(hi > lo)) hi = lo + 1;
  std::vector<std::uint8_t> px(avg.size());
  for (std::size_t i = 0; i < avg.size(); ++i)
    px[i] = !std::isfinite(avg[i]) ? 0
            : mono                 ? std::uint8_t(std::clamp(avg[i], 0.0, 255.0))
                                   : std::uint8_t(1 + std::lround(254.0 * (avg[i] - lo) / (hi - lo)));
  return {{"t", round_to(t, 1e-4)}, {"w", w}, {"h", h}, {"lo", num(lo)}, {"hi", num(hi)}, {"b64", base64(px)}};
}

// --- occupancy grids: de-duplicated, thinned, and the ones the placing overlays were computed on kept ------

struct LoggedGrid {
  double t = 0;  // s, log time
  m::OccupancyGrid g;
};
struct Overlay {
  double t = 0;           // s
  std::size_t panel = 0;  // index in the data's panels
};

bool same_frame(const m::OccupancyGrid& a, const m::OccupancyGrid& b) {
  const auto& p = a.info.origin;
  const auto& q = b.info.origin;
  return a.info.width == b.info.width && a.info.height == b.info.height && a.info.resolution == b.info.resolution &&
         std::abs(p.position.x - q.position.x) < 1e-4 && std::abs(p.position.y - q.position.y) < 1e-4 &&
         std::abs(p.position.z - q.position.z) < 1e-4 && std::abs(p.orientation.x - q.orientation.x) < 1e-4 &&
         std::abs(p.orientation.y - q.orientation.y) < 1e-4 && std::abs(p.orientation.z - q.orientation.z) < 1e-4 &&
         std::abs(p.orientation.w - q.orientation.w) < 1e-4;
}

// True when some cell differs by more than `threshold` (0…100), or turned known/unknown.
bool content_changed(const m::OccupancyGrid& a, const m::OccupancyGrid& b, int threshold) {
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    const int x = a.data[i], y = b.data[i];
    if ((x < 0) != (y < 0) || std::abs(x - y) > threshold) return true;
  }
  return false;
}

// Why not every grid: a cell republishes its grid whenever a probability moves (box_filling: 2 Hz), and each
// is rows·cols numbers, so a long run's grids outweigh the rest of the page. A grid equal (within the
// threshold, same frame) to the last one kept adds nothing to see; what remains is thinned evenly to
// max_grids, except the grids the overlays were drawn on (the placing iterations), which always stay.
// As the log streams by: each overlay's grid is the last one logged at or before it (the one the cell had),
// else the first after; the others are kept at a stride that doubles (every other one dropped) whenever more
// than 2·max_grids are held, then thinned evenly to the quota at the end — so at most 2·max_grids + the
// overlays' grids are in memory, and the others kept are evenly spread as before (at a power-of-two stride of
// the distinct grids rather than exactly n/quota once there are more than 2·max_grids of them).
class GridSelector {
 public:
  explicit GridSelector(const ReportOptions& opt) : opt_(opt) {}

  void grid(double t, m::OccupancyGrid&& g) {
    if (last_ && same_frame(g, last_->g) && !content_changed(g, last_->g, opt_.grid_change_threshold)) return;
    std::optional<LoggedGrid> previous = std::move(last_);
    last_ = LoggedGrid{t, std::move(g)};
    const int d = int(n_distinct_++);
    // The overlays before the first grid get it; a grid logged at an overlay's time (after it) replaces its grid.
    for (int& od : overlay_distinct_)
      if (od < 0) od = d;
    for (std::size_t o = overlays_t_.size(); o-- > 0 && overlays_t_[o] + 1e-9 >= t;) overlay_distinct_[o] = d;
    if (previous) settle(std::move(*previous), std::size_t(d) - 1);
  }
  void overlay(double t) {
    overlays_t_.push_back(t);
    overlay_distinct_.push_back(n_distinct_ == 0 ? -1 : int(n_distinct_ - 1));
  }

  /// grids (in time order) and, per overlay, the index of its grid in them (-1: no grid at all).
  std::pair<std::vector<const LoggedGrid*>, std::vector<int>> finish() {
    if (last_) settle(std::move(*last_), n_distinct_ - 1), last_.reset();
    std::set<std::size_t> must;
    for (int d : overlay_distinct_)
      if (d >= 0) must.insert(std::size_t(d));
    std::vector<std::size_t> others;
    for (const auto& [d, g] : held_)
      if (!must.count(d)) others.push_back(d);
    const std::size_t cap = std::size_t(std::max(1, opt_.max_grids));
    const std::size_t quota = cap > must.size() ? cap - must.size() : 0;
    std::set<std::size_t> keep = must;
    if (others.size() <= quota) {
      keep.insert(others.begin(), others.end());
    } else {
      for (std::size_t k = 0; k < quota; ++k) keep.insert(others[k * others.size() / quota]);
    }
    std::vector<const LoggedGrid*> out;
    std::map<std::size_t, int> index;
    for (std::size_t d : keep) {
      auto it = held_.find(d);
      if (it == held_.end()) continue;
      index[d] = int(out.size());
      out.push_back(&it->second);
    }
    std::vector<int> og(overlay_distinct_.size(), -1);
    for (std::size_t o = 0; o < og.size(); ++o)
      if (overlay_distinct_[o] >= 0 && index.count(std::size_t(overlay_distinct_[o])))
        og[o] = index[std::size_t(overlay_distinct_[o])];
    return {std::move(out), std::move(og)};
  }

 private:
  // Distinct grid d is no longer the latest: hold it when an overlay points at it or it falls on the stride.
  void settle(LoggedGrid&& g, std::size_t d) {
    const bool must = std::find(overlay_distinct_.begin(), overlay_distinct_.end(), int(d)) != overlay_distinct_.end();
    if (must) {
      held_.emplace(d, std::move(g));
      return;
    }
    const std::uint64_t o = n_others_++;
    if (o % stride_ != 0) return;
    held_.emplace(d, std::move(g));
    others_.push_back({d, o});
    if (others_.size() > 2 * std::size_t(std::max(1, opt_.max_grids))) {
      stride_ *= 2;
      std::vector<std::pair<std::size_t, std::uint64_t>> kept;
      for (const auto& [dd, oo] : others_) {
        if (oo % stride_ == 0)
          kept.push_back({dd, oo});
        else
          held_.erase(dd);
      }
      others_ = std::move(kept);
    }
  }

  const ReportOptions& opt_;
  std::optional<LoggedGrid> last_;  // the latest distinct grid (what the next one is compared with)
  std::size_t n_distinct_ = 0;
  std::map<std::size_t, LoggedGrid> held_;                     // by distinct index
  std::vector<std::pair<std::size_t, std::uint64_t>> others_;  // held non-overlay grids: distinct, other index
  std::uint64_t n_others_ = 0, stride_ = 1;
  std::vector<double> overlays_t_;
  std::vector<int> overlay_distinct_;  // per overlay: the distinct grid it was computed on, -1 none yet
};

json grid_json(const LoggedGrid& lg) {
  const m::OccupancyGrid& s = lg.g;
  json d = json::array();
  for (std::int8_t v : s.data) d.push_back(int(v));
  return {{"t", num(lg.t)},
          {"rows", s.info.height},
          {"cols", s.info.width},
          {"resolution", s.info.resolution},
          {"origin", pose_json(s.info.origin)},
          {"data", d}};
}

// --- replay: one track per frame, simplified ----------------------------------------------------------------

// The samples of frame f's poses (7 per frame per sample in `pose`) that the page must keep so that linear
// interpolation between them (what report.js does: lerp and slerp) stays within replay_tolerance_m of every
// sample dropped, and quaternion components within replay_tolerance_q. Why: in a box-filling cell most frames
// stand still most of the time (items in the box, the human waiting) and a belt or an item on it moves at
// constant speed, so a fixed-rate replay of every frame is mostly repetition — 8 of a 120 s run's 12 MB.
// Greedy (Douglas–Peucker would keep fewer, at O(n log n) and more code): the segment from the last kept
// sample grows while every sample inside it lies on the chord; a segment is at most kMaxSpan samples long,
// which bounds the work at O(n · kMaxSpan).
std::vector<std::size_t> simplify_track(const std::vector<double>& t, const std::vector<std::vector<double>>& pose,
                                        std::size_t f, const ReportOptions& opt) {
  constexpr std::size_t kMaxSpan = 250;
  const std::size_t n = t.size();
  std::vector<std::size_t> keep;
  if (n == 0) return keep;
  const auto at = [&](std::size_t i, int k) { return pose[i][7 * f + std::size_t(k)]; };
  const auto on_chord = [&](std::size_t a, std::size_t b) {
    for (std::size_t i = a + 1; i < b; ++i) {
      const double s = t[b] > t[a] ? (t[i] - t[a]) / (t[b] - t[a]) : 0.0;
      for (int k = 0; k < 7; ++k) {
        const double v = at(a, k) + s * (at(b, k) - at(a, k));
        if (std::abs(v - at(i, k)) > (k < 3 ? opt.replay_tolerance_m : opt.replay_tolerance_q)) return false;
      }
    }
    return true;
  };
  std::size_t a = 0;
  keep.push_back(0);
  while (a + 1 < n) {
    std::size_t b = a + 1;
    while (b + 1 < n && b + 1 - a <= kMaxSpan && on_chord(a, b + 1)) ++b;
    keep.push_back(b);
    a = b;
  }
  return keep;
}

// Per-robot tables, filled from the robot's topics (/<robot>/...).
struct RobotTables {
  Table ee, ee_d, wrench, ft, joints, stiffness, separation, speed;
};

// The data document, built message by message (report_data and the streaming write_report share it). What it
// holds whatever the run's length: the decimated tables (Table), the replay samples (≤ 2·max_replay_frames:
// when more are taken, every other one is dropped and the sampling interval doubles — only when the run's
// duration is unknown), the grids (GridSelector), at most max_camera_frames thumbnails per camera; and, growing
// with the run but small, events, metrics, panels, task-state bands.
class Builder {
 public:
  /// image_total(channel): how many images that channel has (to spread max_camera_frames evenly);
  /// duration_s: the run's length when known up front (0: unknown), /cellmate/run_info's duration_s overrides it.
  Builder(const ReportOptions& opt, std::function<std::uint64_t(std::uint16_t)> image_total, double duration_s)
      : opt_(opt), image_total_(std::move(image_total)), grids_(opt), replay_duration_hint_(duration_s) {
    doc_["run"] = json::object();
    doc_["summary"] = nullptr;
  }

  void add(const McapChannel& ch, const McapSchema* sc, std::uint64_t log_time_ns, std::span<const std::uint8_t> data);

  Result<std::string> finish(std::uint64_t message_count, bool truncated, const std::string& truncation);

 private:
  RobotTables& robot(const std::string& id) {
    if (!robots_.count(id)) robot_order_.push_back(id);
    return robots_[id];
  }
  void push(Table& tb, double t, std::initializer_list<double> y) {
    tb.push(t, std::span<const double>(y.begin(), y.size()), opt_.max_points);
  }
  void tf(double t, const std::string& topic, std::span<const std::uint8_t> data);

  const ReportOptions& opt_;
  std::function<std::uint64_t(std::uint16_t)> image_total_;
  json doc_;
  std::map<std::string, RobotTables> robots_;  // by robot id, in topic order below
  std::vector<std::string> robot_order_;
  json bands_ = json::array(), events_ = json::array(), metrics_ = json::array(), scene_ = json::array(),
       panels_ = json::array();
  GridSelector grids_;
  std::string state_;
  double state_t0_ = 0.0, t_end_ = 0.0;
  std::vector<double> joint_scratch_;
  struct Scalars {
    std::string title, unit;
    std::vector<std::string> names;
    Table table;
  };
  std::map<std::string, Scalars> scalars_;  // panels of kind "scalars", by id
  std::vector<std::string> scalar_order_;
  std::vector<double> scalar_scratch_;

  // Replay: frames that carry geometry (known once /scene is read; it is written at t = 0, before /tf).
  std::vector<std::string> frames_;
  std::map<std::string, std::size_t> frame_index_;
  std::vector<double> replay_t_;
  std::vector<std::vector<double>> replay_pose_;
  std::vector<double> last_pose_;
  double replay_duration_hint_ = 0.0, next_replay_ = -1.0, replay_stretch_ = 1.0;
  struct TfEdge {
    std::string parent;
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  };
  std::map<std::string, TfEdge> tf_tree_;  // child -> parent-relative transform, from /tf and /tf_static

  // Cameras: every k-th frame so that at most max_camera_frames remain per topic.
  std::map<std::uint16_t, std::uint64_t> image_seen_;
  std::map<std::uint16_t, json> cameras_;
};

// /tf and /tf_static form a tree (parent-relative transforms): every edge is kept, and a replay sample holds each
// geometry frame's world pose composed along its parents.
void Builder::tf(double t, const std::string& topic, std::span<const std::uint8_t> data) {
  auto s = deserialize<m::TFMessage>(data);
  if (!s) return;
  for (const m::TransformStamped& ts : s->transforms) {
    TfEdge& e = tf_tree_[ts.child_frame_id];
    e.parent = ts.header.frame_id.empty() ? "world" : ts.header.frame_id;  // logs before the tree: world poses
    e.p = {ts.transform.translation.x, ts.transform.translation.y, ts.transform.translation.z};
    e.q = {ts.transform.rotation.w, ts.transform.rotation.x, ts.transform.rotation.y, ts.transform.rotation.z};
  }
  if (frames_.empty() || t < next_replay_ || topic == "/tf_static") return;
  const double duration = std::max(replay_duration_hint_, 1e-3);
  const double rate = std::min(opt_.max_replay_rate_Hz, double(opt_.max_replay_frames) / duration);
  next_replay_ = t + replay_stretch_ / std::max(rate, 1e-3) - 1e-9;
  for (std::size_t f = 0; f < frames_.size(); ++f) {
    Eigen::Vector3d wp = Eigen::Vector3d::Zero();
    Eigen::Quaterniond wq = Eigen::Quaterniond::Identity();
    std::string_view at = frames_[f];
    for (int depth = 0; at != "world" && depth < 64; ++depth) {
      const auto it = tf_tree_.find(std::string(at));
      if (it == tf_tree_.end()) break;
      wp = it->second.q * wp + it->second.p;
      wq = it->second.q * wq;
      at = it->second.parent;
    }
    if (at != "world") continue;  // not (yet) connected: keeps its previous pose
    double* p = last_pose_.data() + 7 * f;
    p[0] = wp.x(), p[1] = wp.y(), p[2] = wp.z(), p[3] = wq.x(), p[4] = wq.y(), p[5] = wq.z(), p[6] = wq.w();
  }
  replay_t_.push_back(t);
  replay_pose_.push_back(last_pose_);
  // A run longer than its stated (or unknown) duration: every other sample goes, the interval doubles.
  if (replay_t_.size() > 2 * std::size_t(std::max(1, opt_.max_replay_frames))) {
    std::size_t w = 0;
    for (std::size_t i = 0; i < replay_t_.size(); i += 2, ++w) {
      replay_t_[w] = replay_t_[i];
      replay_pose_[w] = std::move(replay_pose_[i]);
    }
    replay_t_.resize(w);
    replay_pose_.resize(w);
    replay_stretch_ *= 2;
  }
}

void Builder::add(const McapChannel& ch, const McapSchema* sc, std::uint64_t log_time_ns,
                  std::span<const std::uint8_t> data) {
  if (!sc) return;
  const std::string& topic = ch.topic;
  const std::string& type = sc->name;
  const double t = double(log_time_ns) * 1e-9;
  t_end_ = std::max(t_end_, t);
  const auto slash = topic.find('/', 1);
  const std::string head = slash == std::string::npos ? topic : topic.substr(1, slash - 1);
  const std::string tail = slash == std::string::npos ? "" : topic.substr(slash + 1);

  if (type == "std_msgs/msg/String" && topic == "/cellmate/panels") {
    auto s = deserialize<m::String>(data);
    if (!s) return;
    json j = json::parse(s->data, nullptr, false);
    if (!j.is_object() || !j.contains("id")) return;
    if (j.value("kind", "") == "scalars") {
      // A cell's scalar series (hal::PanelView: {"id", "kind": "scalars", "title", "unit", "values": {name: v}}):
      // one plot per id in the group "team", a series per name (the first message's names, in its order).
      const json& v = j.contains("values") && j["values"].is_object() ? j["values"] : json::object();
      const std::string id = j.value("id", "");
      if (!scalars_.count(id)) {
        scalar_order_.push_back(id);
        Scalars& sc0 = scalars_[id];
        sc0.title = j.value("title", id), sc0.unit = j.value("unit", "");
        for (const auto& [name, value] : v.items()) sc0.names.push_back(name), sc0.table.add(name);
      }
      Scalars& sc1 = scalars_[id];
      scalar_scratch_.clear();
      for (const std::string& name : sc1.names)
        scalar_scratch_.push_back(v.contains(name) && v[name].is_number() ? v[name].get<double>()
                                                                          : std::numeric_limits<double>::quiet_NaN());
      sc1.table.push(t, scalar_scratch_, opt_.max_points);
      return;
    }
    if (j.value("kind", "") == "grid_overlay") grids_.overlay(t);
    panels_.push_back({{"t", num(t)}, {"panel", j}});
  } else if (type == "std_msgs/msg/String" && (topic == "/cellmate/run_info" || topic == "/cellmate/summary")) {
    auto s = deserialize<m::String>(data);
    if (!s) return;
    json j = json::parse(s->data, nullptr, false);
    if (j.is_discarded()) return;
    if (topic == "/cellmate/run_info") {
      doc_["run"] = j;
      if (j.contains("duration_s") && j["duration_s"].is_number()) replay_duration_hint_ = j["duration_s"];
    } else {
      doc_["summary"] = j;
    }
  } else if (type == "cellmate_msgs/msg/TaskState") {
    auto s = deserialize<m::TaskState>(data);
    if (!s) return;
    const double ts = secs(s->stamp);
    if (!state_.empty() && ts > state_t0_)
      bands_.push_back({{"t0", num(state_t0_)}, {"t1", num(ts)}, {"state", state_}});
    state_ = s->state;
    state_t0_ = ts;
  } else if (type == "cellmate_msgs/msg/SafetyEvent") {
    auto s = deserialize<m::SafetyEvent>(data);
    if (s) events_.push_back({{"t", num(secs(s->stamp))}, {"kind", s->kind}, {"text", s->text}});
  } else if (type == "cellmate_msgs/msg/Metric") {
    auto s = deserialize<m::Metric>(data);
    if (s) metrics_.push_back({{"name", s->name}, {"value", num(s->value, 1e-6)}, {"unit", s->unit}});
  } else if (type == "visualization_msgs/msg/MarkerArray" && topic == "/scene") {
    auto s = deserialize<m::MarkerArray>(data);
    if (!s) return;
    for (const m::Marker& k : s->markers) {
      json pts = json::array();
      for (const m::Point& p : k.points) {
        pts.push_back(num(p.x));
        pts.push_back(num(p.y));
        pts.push_back(num(p.z));
      }
      scene_.push_back(
          {{"frame", k.header.frame_id},
           {"type", k.type},
           {"pose", pose_json(k.pose)},
           {"scale", {num(k.scale.x), num(k.scale.y), num(k.scale.z)}},
           {"color", {num(k.color.r, 1e-3), num(k.color.g, 1e-3), num(k.color.b, 1e-3), num(k.color.a, 1e-3)}},
           {"points", pts}});
      if (k.header.frame_id != "world" && !frame_index_.count(k.header.frame_id)) {
        frame_index_[k.header.frame_id] = frames_.size();
        frames_.push_back(k.header.frame_id);
      }
    }
    last_pose_.assign(7 * frames_.size(), 0.0);
    for (std::size_t f = 0; f < frames_.size(); ++f) last_pose_[7 * f + 6] = 1.0;
  } else if (type == "tf2_msgs/msg/TFMessage") {
    tf(t, topic, data);
  } else if (type == "sensor_msgs/msg/Image") {
    const std::uint64_t total = image_total_(ch.id), k = image_seen_[ch.id]++;
    const std::uint64_t keep = std::uint64_t(std::max(1, opt_.max_camera_frames));
    // Frame k is kept when it is the first of one of `keep` equal shares of the topic's frames.
    if (total > keep && k > 0 && (k * keep) / total == ((k - 1) * keep) / total) return;
    if (k >= std::max(total, keep)) return;  // more frames than counted: not the even spread asked for
    auto s = deserialize<m::Image>(data);
    if (!s) return;
    json th = thumbnail(*s, opt_.camera_width, t);
    if (th.is_null()) return;
    json& cam = cameras_[ch.id];
    if (cam.is_null()) cam = {{"topic", topic}, {"encoding", s->encoding}, {"frames", json::array()}};
    cam["frames"].push_back(std::move(th));
  } else if (type == "nav_msgs/msg/OccupancyGrid") {
    auto s = deserialize<m::OccupancyGrid>(data);
    if (!s || s->data.size() != std::size_t(s->info.width) * s->info.height) return;
    grids_.grid(t, std::move(*s));
  } else if (head != "cellmate" && head != "camera" && !tail.empty()) {
    // A robot's topics.
    if (type == "geometry_msgs/msg/PoseStamped" && (tail == "ee_pose" || tail == "ee_pose_desired")) {
      auto s = deserialize<m::PoseStamped>(data);
      if (!s) return;
      RobotTables& r = robot(head);
      Table& tb = tail == "ee_pose" ? r.ee : r.ee_d;
      if (!tb.has_series())
        for (int a = 0; a < 3; ++a)
          tb.add(std::string(kAxis[a]) + (tail == "ee_pose" ? " measured" : " desired"), a, tail != "ee_pose");
      push(tb, secs(s->header.stamp), {s->pose.position.x, s->pose.position.y, s->pose.position.z});
    } else if (type == "geometry_msgs/msg/WrenchStamped" && (tail == "wrench" || tail == "ft")) {
      auto s = deserialize<m::WrenchStamped>(data);
      if (!s) return;
      RobotTables& r = robot(head);
      Table& tb = tail == "wrench" ? r.wrench : r.ft;
      if (!tb.has_series()) {
        for (int a = 0; a < 3; ++a) tb.add(std::string("F") + kAxis[a], a);
        tb.add("|F|");
      }
      const auto& f = s->wrench.force;
      push(tb, secs(s->header.stamp), {f.x, f.y, f.z, std::sqrt(f.x * f.x + f.y * f.y + f.z * f.z)});
    } else if (type == "sensor_msgs/msg/JointState" && tail == "joint_states") {
      auto s = deserialize<m::JointState>(data);
      if (!s) return;
      RobotTables& r = robot(head);
      // The arm's joints (rad); the gripper's fingers (m, "<robot>/finger_left|right") are left out.
      std::size_t n = s->position.size();
      while (n > 0 && n - 1 < s->name.size() && s->name[n - 1].find("finger_") != std::string::npos) --n;
      if (!r.joints.has_series())
        for (std::size_t j = 0; j < n; ++j) r.joints.add(j < s->name.size() ? s->name[j] : "q" + std::to_string(j + 1));
      if (n != r.joints.series_count()) return;
      joint_scratch_.assign(s->position.begin(), s->position.begin() + std::ptrdiff_t(n));
      r.joints.push(secs(s->header.stamp), joint_scratch_, opt_.max_points);
    } else if (type == "cellmate_msgs/msg/ControlState" && tail == "control") {
      auto s = deserialize<m::ControlState>(data);
      if (!s) return;
      RobotTables& r = robot(head);
      const double ts = secs(s->header.stamp);
      if (s->stiffness.size() == 6) {
        if (!r.stiffness.has_series())
          for (int a = 0; a < 3; ++a) r.stiffness.add(std::string("K") + kAxis[a], a);
        push(r.stiffness, ts, {s->stiffness[0], s->stiffness[1], s->stiffness[2]});
      }
      if (!r.separation.has_series()) {
        r.separation.add("separation (cell)");
        r.separation.add("separation (true, capsules)");
        r.separation.add("protective distance", -1, true);
        r.separation.add("warning distance (νS)", -1, true);
        r.speed.add("speed scale");
      }
      push(r.separation, ts, {s->separation, s->separation_true, s->protective_distance, s->warning_distance});
      push(r.speed, ts, {s->speed_scale});
    }
  }
}

Result<std::string> Builder::finish(std::uint64_t message_count, bool truncated, const std::string& truncation) {
  const ReportOptions& opt = opt_;
  json& doc = doc_;
  doc["log"] = {{"messages", message_count}, {"truncated", truncated}, {"truncation", truncation}};
  if (!state_.empty())
    bands_.push_back({{"t0", num(state_t0_)}, {"t1", num(std::max(t_end_, state_t0_))}, {"state", state_}});

  // Plots, per robot, in the order of seed 000 Fig. 9 (position, forces, stiffness) then safety and joints.
  json plots = json::array();
  const auto add_plot = [&](const std::string& id, const std::string& title, const std::string& unit,
                            const std::string& group, std::vector<const Table*> tables, double q) {
    json jt = json::array();
    for (const Table* tb : tables)
      if (tb && !tb->empty() && !tb->all_nan()) jt.push_back(tb->to_json(opt.max_points, q));
    if (jt.empty()) return;  // the page lists what this log does not have instead of drawing empty axes
    plots.push_back({{"id", id}, {"title", title}, {"unit", unit}, {"group", group}, {"tables", jt}});
  };
  for (const std::string& id : robot_order_) {
    const RobotTables& r = robots_[id];
    add_plot(id + "/ee", "End-effector position, desired vs measured (world)", "m", id, {&r.ee_d, &r.ee}, 1e-5);
    add_plot(id + "/wrench", "External force at the end effector (tool frame)", "N", id, {&r.wrench}, 1e-3);
    add_plot(id + "/stiffness", "Cartesian stiffness (diagonal, world axes)", "N/m", id, {&r.stiffness}, 1e-2);
    add_plot(id + "/separation", "Separation vs protective distance", "m", id, {&r.separation}, 1e-4);
    add_plot(id + "/speed", "Speed scaling factor", "", id, {&r.speed}, 1e-4);
    add_plot(id + "/ft", "Wrist F/T sensor force (sensor frame)", "N", id, {&r.ft}, 1e-3);
    add_plot(id + "/joints", "Joint positions", "rad", id, {&r.joints}, 1e-4);
  }

  for (const std::string& id : scalar_order_) {
    const Scalars& sc = scalars_.at(id);
    add_plot("team/" + id, sc.title, sc.unit, "team", {&sc.table}, 1e-6);
  }

  json replay = {{"frames", frames_}, {"tracks", json::array()}};
  for (std::size_t f = 0; f < frames_.size(); ++f) {
    json jt = json::array(), jp = json::array();
    for (std::size_t i : simplify_track(replay_t_, replay_pose_, f, opt)) {
      jt.push_back(round_to(replay_t_[i], 1e-4));
      for (int k = 0; k < 7; ++k) jp.push_back(round_to(replay_pose_[i][7 * f + std::size_t(k)], 1e-4));
    }
    replay["tracks"].push_back({{"t", jt}, {"p", jp}});
  }
  doc["t_end"] = round_to(t_end_, 1e-4);
  doc["plots"] = std::move(plots);
  doc["bands"] = std::move(bands_);
  doc["events"] = std::move(events_);
  doc["metrics"] = std::move(metrics_);
  doc["scene"] = std::move(scene_);
  doc["replay"] = std::move(replay);
  auto [kept, overlay_grid] = grids_.finish();
  json grids = json::array(), iterations = json::array();
  for (const LoggedGrid* g : kept) grids.push_back(grid_json(*g));
  const std::vector<json>& panels = panels_.get_ref<const json::array_t&>();
  for (std::size_t i = 0, o = 0; i < panels.size(); ++i) {
    if (panels[i]["panel"].value("kind", "") != "grid_overlay") continue;
    const int g = overlay_grid[o++];
    if (g < 0) continue;  // an overlay before any grid has nothing to be drawn on
    iterations.push_back({{"n", iterations.size() + 1}, {"t", panels[i]["t"]}, {"panel", i}, {"grid", g}});
  }
  doc["grids"] = std::move(grids);
  doc["iterations"] = std::move(iterations);
  doc["comparison"] = nullptr;
  if (!opt.comparison_json.empty()) {
    json c = json::parse(opt.comparison_json, nullptr, false);
    if (c.is_discarded() || !c.is_object())
      return make_error(ErrorCode::kInvalidArgument, "report: the comparison is not a JSON object");
    doc["comparison"] = std::move(c);
  }
  doc["panels"] = std::move(panels_);
  doc["cameras"] = json::array();
  for (auto& [id, cam] : cameras_) doc["cameras"].push_back(std::move(cam));
  return doc.dump();
}

// The run's length from the summary's Statistics (0 when there is none).
double stats_duration(const std::optional<McapStatistics>& st) {
  if (!st || st->message_end_time < st->message_start_time) return 0.0;
  return double(st->message_end_time - st->message_start_time) * 1e-9;
}

}  // namespace

Result<std::string> report_data(const McapReader& log, const ReportOptions& opt) {
  std::map<std::uint16_t, std::uint64_t> image_total;
  for (const McapTopicStats& ts : log.topic_stats())
    if (ts.schema_name == "sensor_msgs/msg/Image") image_total[ts.channel_id] = ts.count;
  double duration = stats_duration(log.statistics());
  if (duration == 0.0 && !log.messages().empty()) {
    const auto [lo, hi] =
        std::minmax_element(log.messages().begin(), log.messages().end(),
                            [](const McapMessage& a, const McapMessage& b) { return a.log_time_ns < b.log_time_ns; });
    duration = double(hi->log_time_ns - lo->log_time_ns) * 1e-9;
  }
  Builder b(
      opt, [&image_total](std::uint16_t id) { return image_total[id]; }, duration);
  for (const McapMessage& msg : log.messages()) {
    const McapChannel* ch = log.channel(msg.channel_id);
    if (ch) b.add(*ch, log.schema(ch->schema_id), msg.log_time_ns, msg.data);
  }
  return b.finish(log.messages().size(), log.truncated(), log.truncation());
}

Result<std::string> report_data_streamed(const std::string& mcap_path, const ReportOptions& opt) {
  auto stats = McapStream::summary_statistics(mcap_path);
  if (!stats) return stats.error();
  std::map<std::uint16_t, std::uint64_t> image_total;
  double duration = stats_duration(*stats);
  if (*stats) {
    image_total = (*stats)->channel_message_counts;  // every channel's; only image channels are asked for
  } else {
    // No summary (a cut log): a first pass counts the images per camera and finds the time range, streaming too.
    std::uint64_t t0 = ~std::uint64_t(0), t1 = 0;
    auto counted = McapStream::read(
        mcap_path, [&](const McapLog&, const McapChannel& ch, const McapSchema* sc, const McapMessageView& m) {
          if (sc && sc->name == "sensor_msgs/msg/Image") ++image_total[ch.id];
          t0 = std::min(t0, m.log_time_ns), t1 = std::max(t1, m.log_time_ns);
        });
    if (!counted) return counted.error();
    if (t1 >= t0 && counted->message_count() > 0) duration = double(t1 - t0) * 1e-9;
  }
  Builder b(
      opt, [&image_total](std::uint16_t id) { return image_total[id]; }, duration);
  auto log = McapStream::read(mcap_path, [&b](const McapLog&, const McapChannel& ch, const McapSchema* sc,
                                              const McapMessageView& m) { b.add(ch, sc, m.log_time_ns, m.data); });
  if (!log) return log.error();
  return b.finish(log->message_count(), log->truncated(), log->truncation());
}

namespace {

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
}

}  // namespace

Result<std::string> report_html(const std::string& data_json) {
  const std::string_view tpl = report_assets::html_template();
  const std::string_view js = report_assets::bundle_js();
  if (tpl.empty() || js.empty())
    return make_error(ErrorCode::kNotFound,
                      "this cellmate was built without the report front end (npm was not available at build time)");
  // Inline <script> content must not contain "</script" (nor "<!--", which changes how HTML scans it). In JSON
  // '<' can only occur inside strings, where "\u003c" means the same; in the bundle's strings "<\/" does.
  std::string data = data_json, code(js);
  replace_all(data, "<", "\\u003c");
  replace_all(code, "</script", "<\\/script");
  json parsed = json::parse(data_json, nullptr, false);
  std::string title = "cellmate report";
  if (!parsed.is_discarded() && parsed.contains("run") && parsed["run"].is_object()) {
    const json& run = parsed["run"];
    if (run.contains("scenario") && run["scenario"].is_string())
      title = "cellmate · " + run["scenario"].get<std::string>();
  }
  std::string page(tpl);
  // Order matters: the data last, so that placeholders inside it are never expanded.
  replace_all(page, "{{TITLE}}", xml_escape(title));
  replace_all(page, "{{CSS}}", std::string(report_assets::style_css()));
  replace_all(page, "{{SCRIPT}}", code);
  replace_all(page, "{{DATA}}", data);
  return page;
}

Status write_report(const std::string& mcap_path, const std::string& html_path, const ReportOptions& options) {
  auto data = report_data_streamed(mcap_path, options);
  if (!data) return data.error();
  auto page = report_html(*data);
  if (!page) return page.error();
  const std::string tmp = html_path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return make_error(ErrorCode::kInvalidArgument, "cannot write " + tmp);
    f.write(page->data(), std::streamsize(page->size()));
    if (!f) return make_error(ErrorCode::kInvalidArgument, "cannot write " + tmp);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, html_path, ec);
  if (ec)
    return make_error(ErrorCode::kInvalidArgument, "cannot rename " + tmp + " to " + html_path + ": " + ec.message());
  return {};
}

}  // namespace cellmate::io

// --- comparison of runs -------------------------------------------------------------------------------------

namespace cellmate::io {
namespace {

// nlohmann's parse_error gives the byte count read when it failed (1-based: the offending byte); the line and
// column a person looks at come from counting newlines before it.
std::string line_column(const std::string& text, std::size_t byte) {
  const std::size_t end = std::min(text.size(), byte > 0 ? byte - 1 : 0);
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < end; ++i) {
    if (text[i] == '\n')
      ++line, column = 1;
    else
      ++column;
  }
  return std::to_string(line) + ":" + std::to_string(column);
}

// "[json.exception.parse_error.101] parse error at line 1, column 5: syntax error ..." → "syntax error ...".
std::string parse_message(const std::string& what) {
  const auto colon = what.find(": ");
  return colon == std::string::npos ? what : what.substr(colon + 2);
}

std::optional<double> number_at(const json& j, std::initializer_list<const char*> path) {
  const json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return std::nullopt;
    p = &(*p)[k];
  }
  if (p->is_boolean()) return p->get<bool>() ? 1.0 : 0.0;
  if (!p->is_number()) return std::nullopt;
  return p->get<double>();
}

}  // namespace

Result<RunSummary> read_run_summary(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path file = dir;
  if (fs::is_directory(file, ec)) file /= "summary.json";
  RunSummary r{dir, file.string(), "", ""};
  if (!fs::exists(fs::path(dir), ec)) return make_error(ErrorCode::kNotFound, dir + ": no such run directory");
  if (!fs::exists(file, ec))
    return make_error(ErrorCode::kNotFound, r.file + ": no such file (was the run cut short?)");
  std::ifstream f(file, std::ios::binary);
  if (!f) return make_error(ErrorCode::kNotFound, r.file + ": cannot read");
  r.json.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  try {
    const json j = json::parse(r.json);
    if (!j.is_object() || !j.contains("outcome") || !j["outcome"].is_object())
      return make_error(ErrorCode::kParseError, r.file + ": not a cellmate run summary (no \"outcome\" object)");
    r.label = j.contains("scenario") && j["scenario"].is_string() ? j["scenario"].get<std::string>()
                                                                  : fs::path(dir).filename().string();
  } catch (const json::parse_error& e) {
    return make_error(ErrorCode::kParseError,
                      r.file + ":" + line_column(r.json, e.byte) + ": " + parse_message(e.what()));
  }
  return r;
}

Result<Comparison> compare_runs(std::vector<RunSummary> runs) {
  namespace fs = std::filesystem;
  Comparison c;
  std::vector<json> docs;
  for (const RunSummary& r : runs) {
    json j = json::parse(r.json, nullptr, false);
    if (!j.is_object() || !j.contains("outcome") || !j["outcome"].is_object())
      return make_error(ErrorCode::kParseError, r.file + ": not a cellmate run summary (no \"outcome\" object)");
    const json& m = j["outcome"].value("metrics", json::object());
    if (!m.is_object()) return make_error(ErrorCode::kParseError, r.file + ": outcome.metrics is not an object");
    docs.push_back(std::move(j));
  }
  // Labels: the scenario name; the directory's name beside it when two runs share a name (adaptive vs stiff
  // runs of one scenario).
  for (std::size_t i = 0; i < runs.size(); ++i) {
    std::size_t same = 0;
    for (const RunSummary& o : runs) same += o.label == runs[i].label;
    std::string label = runs[i].label;
    if (same > 1) {
      fs::path d = fs::path(runs[i].file).parent_path();
      label += " (" + (d.filename().empty() ? d.string() : d.filename().string()) + ")";
    }
    c.runs.push_back(label);
    c.dirs.push_back(runs[i].dir);
  }
  const auto row = [&](const std::string& name, const std::string& unit, const std::string& group) -> Comparison::Row& {
    for (Comparison::Row& r : c.rows)
      if (r.name == name && r.group == group) return r;
    c.rows.push_back({name, unit, group, std::vector<std::optional<double>>(runs.size())});
    return c.rows.back();
  };
  // Metrics first (in first-seen order), then where the items are, safety, run facts.
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const json metrics = docs[i]["outcome"].value("metrics", json::object());
    for (const auto& [name, m] : metrics.items()) {
      std::optional<double> v = m.is_number() ? std::optional<double>(m.get<double>()) : number_at(m, {"value"});
      const std::string unit =
          m.is_object() && m.contains("unit") && m["unit"].is_string() ? m["unit"].get<std::string>() : "";
      row(name, unit, "metric").values[i] = v;
    }
  }
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const json* counts = nullptr;
    if (docs[i].contains("items") && docs[i]["items"].is_object() && docs[i]["items"].contains("counts"))
      counts = &docs[i]["items"]["counts"];
    if (counts && counts->is_object())
      for (const auto& [where, n] : counts->items())
        if (n.is_number()) row("items " + where, "", "items").values[i] = n.get<double>();
  }
  // A place where none of a run's items ended counts 0 for that run, not "—", when the run accounts for items.
  for (Comparison::Row& r : c.rows)
    for (std::size_t i = 0; i < docs.size(); ++i)
      if (r.group == "items" && !r.values[i] && docs[i].contains("items") && docs[i]["items"].is_object() &&
          docs[i]["items"].contains("counts") && docs[i]["items"]["counts"].is_object())
        r.values[i] = 0.0;
  for (std::size_t i = 0; i < docs.size(); ++i) {
    const json& j = docs[i];
    row("min human–robot distance", "m", "safety").values[i] = number_at(j, {"outcome", "min_human_robot_distance_m"});
    if (j.contains("safety_events") && j["safety_events"].is_array())
      row("safety events", "", "safety").values[i] = double(j["safety_events"].size());
    row("refused commands", "", "safety").values[i] = number_at(j, {"outcome", "refused_commands"});
    row("completed", "", "run").values[i] = number_at(j, {"outcome", "completed"});
    row("seed", "", "run").values[i] = number_at(j, {"seed"});
    row("simulated time", "s", "time").values[i] = number_at(j, {"simulated_time_s"});
    row("wall time", "s", "time").values[i] = number_at(j, {"wall_time_s"});
  }
  // A row nobody has (e.g. no human in any run) says nothing.
  std::erase_if(c.rows, [](const Comparison::Row& r) {
    return std::none_of(r.values.begin(), r.values.end(), [](const auto& v) { return v.has_value(); });
  });
  return c;
}

Result<Comparison> compare_run_dirs(const std::vector<std::string>& dirs) {
  std::vector<RunSummary> runs;
  for (const std::string& d : dirs) {
    auto r = read_run_summary(d);
    if (!r) return r.error();
    runs.push_back(std::move(*r));
  }
  return compare_runs(std::move(runs));
}

namespace {

std::string format_value(double v, const std::string& name) {
  if (!std::isfinite(v)) return "—";
  if (name == "completed") return v != 0 ? "yes" : "no";
  char buf[64];
  if (v == std::round(v) && std::abs(v) < 1e15)
    std::snprintf(buf, sizeof buf, "%.0f", v);
  else
    std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

// A Markdown table cell: '|' and newlines would break the row.
std::string md_cell(std::string s) {
  replace_all(s, "|", "\\|");
  replace_all(s, "\n", " ");
  return s;
}

}  // namespace

std::string comparison_markdown(const Comparison& c) {
  // Appended piece by piece (GCC 12 warns, falsely, on the chained operator+ of short literals: -Wrestrict).
  std::string out = "| |";
  for (const std::string& r : c.runs) out.append(" ").append(md_cell(r)).append(" |");
  out += "\n|---|";
  for (std::size_t i = 0; i < c.runs.size(); ++i) out += "---:|";
  out += "\n";
  for (const Comparison::Row& r : c.rows) {
    out.append("| ").append(md_cell(r.name));
    if (!r.unit.empty()) out.append(" [").append(md_cell(r.unit)).append("]");
    out += " |";
    for (const auto& v : r.values) out.append(" ").append(v ? format_value(*v, r.name) : std::string("—")).append(" |");
    out += "\n";
  }
  return out;
}

std::string comparison_json(const Comparison& c) {
  json j = {{"runs", json::array()}, {"rows", json::array()}};
  for (std::size_t i = 0; i < c.runs.size(); ++i) j["runs"].push_back({{"label", c.runs[i]}, {"dir", c.dirs[i]}});
  for (const Comparison::Row& r : c.rows) {
    json v = json::array();
    for (const auto& x : r.values) v.push_back(x && std::isfinite(*x) ? json(*x) : json(nullptr));
    j["rows"].push_back({{"name", r.name}, {"unit", r.unit}, {"group", r.group}, {"values", v}});
  }
  return j.dump();
}

}  // namespace cellmate::io
