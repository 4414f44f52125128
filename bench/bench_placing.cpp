// Seed 000 placing pipeline: occupancy-grid update from one depth frame and Alg. 1 / Alg. 2 on a 100×100 grid.
// Names: "Placing/<case>/cellmate" (see apps/cellmate/cmd_bench.cpp). Targets (issue 5 §8): update ≤ 1 ms for a
// 640×480 frame (the camera gives 33 ms), Alg. 1 ≤ 100 µs on 100×100.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "cellmate/perception/occupancy_grid.hpp"
#include "cellmate/placing/placing.hpp"

namespace {

using namespace cellmate;

// ---- occupancy grid: a 40×30×10 cm box 1 m under a 640×480 camera, 6 motor shells inside ----------------------

struct DepthFixture {
  static constexpr int kW = 640, kH = 480;
  static constexpr double kF = 525.0;
  Iso3 world_T_box = Iso3::Identity(), world_T_camera = Iso3::Identity();
  std::vector<float> depth;
  perception::OccupancyGrid grid;

  static perception::OccupancyGridSpec spec() {
    perception::OccupancyGridSpec s;
    s.length_m = 0.40;
    s.width_m = 0.30;
    s.height_m = 0.10;
    return s;
  }

  explicit DepthFixture(double camera_height_m) : grid(std::move(perception::OccupancyGrid::create(spec()).value())) {
    world_T_box.translate(Vec3(0.5, 0.0, 0.8));
    world_T_box.rotate(AngleAxis(0.3, Vec3::UnitZ()));
    Iso3 box_T_cam = Iso3::Identity();
    box_T_cam.translation() = Vec3(0.2, 0.15, camera_height_m);
    box_T_cam.linear() = Vec3(1, -1, -1).asDiagonal();  // optical z down
    world_T_camera = world_T_box * box_T_cam;
    // Depth by ray casting against the floor, the table around the box and the shells' top discs (side walls
    // matter little for the cost: every pixel is processed the same way).
    const double cyl[6][2] = {{0.05, 0.05}, {0.12, 0.05}, {0.05, 0.12}, {0.30, 0.20}, {0.20, 0.15}, {0.33, 0.08}};
    depth.assign(std::size_t(kW * kH), 0.0f);
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) {
        const Vec3 d = box_T_cam.linear() * Vec3((u + 0.5 - kW / 2.0) / kF, (v + 0.5 - kH / 2.0) / kF, 1.0);
        const Vec3 o = box_T_cam.translation();
        double t = (0.0 - o.z()) / d.z();
        Vec3 p = o + t * d;
        if (p.x() < 0 || p.x() > 0.40 || p.y() < 0 || p.y() > 0.30) t = (-0.02 - o.z()) / d.z();
        const double tt = (0.06 - o.z()) / d.z();
        const Vec3 q = o + tt * d;
        for (const auto& c : cyl)
          if (std::hypot(q.x() - c[0], q.y() - c[1]) < 0.0325) t = tt;
        depth[std::size_t(v * kW + u)] = float(t);
      }
  }
  perception::DepthFrameView view() const {
    return perception::DepthFrameView{depth, kW, kH, kF, kF, kW / 2.0, kH / 2.0, world_T_camera, world_T_box};
  }
};

void occupancy_update(benchmark::State& st, double camera_height_m) {
  DepthFixture f(camera_height_m);
  const perception::DepthFrameView v = f.view();
  for (auto _ : st) {
    benchmark::DoNotOptimize(f.grid.update(v));
    benchmark::ClobberMemory();
  }
  st.counters["pixels"] = double(f.depth.size());
}

// ---- Alg. 1 / Alg. 2 on 100×100 --------------------------------------------------------------------------------

constexpr int kN = 100;
constexpr double kItem = 0.065;  // motor shell, D = 7

/// A box packed with items (D×D, OP 0.95) on a 10-cell pitch: the 3-cell gaps between them are free (OP 0.076,
/// the clamped floor) but too narrow for an item, so almost every window is partly free and is rejected late.
/// With `hole`, the item at (90, 90) is missing: the first empty subgrid is at (87, 87), near the end of the scan.
std::vector<float> packed_grid(bool hole) {
  std::vector<float> og(std::size_t(kN * kN), 0.076f);
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      if (hole && i == 9 && j == 9) continue;
      for (int r = 10 * i; r < 10 * i + 7; ++r)
        for (int c = 10 * j; c < 10 * j + 7; ++c) og[std::size_t(r * kN + c)] = 0.95f;
    }
  return og;
}

void alg1(benchmark::State& st, int kind) {
  const std::vector<float> og = kind == 2 ? std::vector<float>(std::size_t(kN * kN), 0.076f) : packed_grid(kind == 0);
  const placing::PlacingInput in{placing::GridView{kN, kN, 0.01, og}, kItem, 0.2};
  placing::PlacingOutput out;
  const placing::PlacingResult expect =
      kind == 1 ? placing::PlacingResult::kNoFreeSubgrid : placing::PlacingResult::kOk;
  if (placing::compute_placing(in, out) != expect || (kind == 0 && out.goal_row != 87)) {
    st.SkipWithError("unexpected placing result");
    return;
  }
  for (auto _ : st) {
    benchmark::DoNotOptimize(placing::compute_placing(in, out));
    benchmark::ClobberMemory();
  }
}

void alg1_late(benchmark::State& st) { alg1(st, 0); }
void alg1_none(benchmark::State& st) { alg1(st, 1); }
void alg1_empty(benchmark::State& st) { alg1(st, 2); }

void alg2(benchmark::State& st) {
  // 12 items scattered over an otherwise empty 100×100 box, 6 of them already reorganized along the bottom.
  std::vector<Vec2> items;
  for (int k = 0; k < 6; ++k) items.emplace_back(0.035 + 0.07 * k, 0.035);
  for (int k = 0; k < 6; ++k) items.emplace_back(0.1 + 0.14 * k, 0.5 + 0.05 * (k % 3));
  std::vector<float> og(std::size_t(kN * kN), 0.076f);
  for (const Vec2& p : items)
    for (int r = int(p.y() * 100) - 3; r <= int(p.y() * 100) + 3; ++r)
      for (int c = int(p.x() * 100) - 3; c <= int(p.x() * 100) + 3; ++c) og[std::size_t(r * kN + c)] = 0.95f;
  std::vector<float> og_star(og.size());
  placing::ReorganizeState state;
  placing::ReorganizeOutput out;
  const placing::ReorganizeInput in{placing::GridView{kN, kN, 0.01, og}, kItem, 0.2, items, 0.0};
  for (auto _ : st) {
    state.clear();
    for (int k = 0; k < 6; ++k) state.add(items[std::size_t(k)]);
    benchmark::DoNotOptimize(placing::reorganize(in, og_star, state, out));
    benchmark::ClobberMemory();
  }
}

// 1 m: the seed's top view (the box covers a quarter of the image); 0.45 m: the box region of interest is the
// whole image, every pixel is projected (the worst case).
BENCHMARK_CAPTURE(occupancy_update, top_view_1m, 1.0)
    ->Name("Placing/occupancy_update_640x480_camera_1m/cellmate")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(occupancy_update, close_0_45m, 0.45)
    ->Name("Placing/occupancy_update_640x480_camera_0.45m/cellmate")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(alg1_late)->Name("Placing/alg1_100x100_late_goal/cellmate")->Unit(benchmark::kMicrosecond);
BENCHMARK(alg1_none)->Name("Placing/alg1_100x100_no_goal/cellmate")->Unit(benchmark::kMicrosecond);
BENCHMARK(alg1_empty)->Name("Placing/alg1_100x100_empty_box/cellmate")->Unit(benchmark::kMicrosecond);
BENCHMARK(alg2)->Name("Placing/alg2_100x100_12_items/cellmate")->Unit(benchmark::kMicrosecond);

}  // namespace
