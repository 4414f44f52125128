// Per-frame perception of seed 000 §3.1 (cellmate/perception): box detection on a 640×480 depth frame, Hough
// item detection on a 640×480 grey image, ArUco conveyor localization on a 640×480 grey image. The frames are
// synthetic (tests/perception/synthetic_scene.hpp: a 0.4 × 0.3 × 0.12 m open box with four items on a table,
// 1 m below a straight-down camera, 2 mm depth noise, 2 % dropouts), built once outside the timed loop.
// Measured (`cellmate bench perception`, this project's shared 2-core build machine, Release, CPU time per frame):
// box detection 1.7 ms, Hough items 0.50 ms, ArUco conveyor 1.1 ms (wall time 2–3× higher while the machine was
// loaded by other builds). The camera delivers a frame every 33 ms (30 Hz, seed 000 §4).
// No peer is measured: the seed's own pipeline ran PCL/OpenCV ROS nodes that are not part of this build.
#include <benchmark/benchmark.h>

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <random>

#include "cellmate/perception/box_detection.hpp"
#include "cellmate/perception/conveyor.hpp"
#include "cellmate/perception/items_detection.hpp"
#include "tests/perception/synthetic_scene.hpp"

namespace {

using namespace cellmate;
using namespace cellmate::perception;

constexpr double kTable = 0.75, kL = 0.40, kW = 0.30, kH = 0.12;

struct Frames {
  PinholeCamera cam;
  Iso3 world_T_box;
  std::vector<float> depth;
  std::vector<std::uint8_t> grey;
  std::vector<std::uint8_t> marker;
  PinholeCamera marker_cam;
};

const Frames& frames() {
  static const Frames f = [] {
    Frames fr;
    fr.cam = testing::down_camera(Vec3(0.0, 0.0, kTable + 1.0));
    fr.world_T_box = testing::planar_pose(0.02, -0.01, kTable, 0.2);
    testing::Scene s;
    s.table_z = kTable;
    testing::add_open_box(s, fr.world_T_box, kL, kW, kH);
    const double items[4][3] = {{-0.12, -0.07, 0.035}, {-0.03, 0.06, 0.030}, {0.06, -0.06, 0.035}, {0.14, 0.07, 0.03}};
    for (const auto& it : items) s.cylinders.push_back({fr.world_T_box * Vec3(it[0], it[1], 0.005), it[2], 0.05});
    fr.depth = testing::render_depth(s, fr.cam, {0.002, 0.02, 0.0, 3});
    // Grey: dark box bottom, bright rim outline, items as bright discs with a dark bore, noise.
    cv::Mat g(fr.cam.height, fr.cam.width, CV_8UC1, cv::Scalar(140));
    cv::Point rim[4];
    const double sx[4] = {1, -1, -1, 1}, sy[4] = {1, 1, -1, -1};
    for (int c = 0; c < 4; ++c) {
      double u, v;
      fr.cam.project(fr.world_T_box * Vec3(sx[c] * kL / 2, sy[c] * kW / 2, kH), u, v);
      rim[c] = cv::Point(int(u), int(v));
    }
    cv::fillConvexPoly(g, rim, 4, cv::Scalar(210));
    for (cv::Point& p : rim) p = p * 0.97 + cv::Point(int(0.03 * fr.cam.cx), int(0.03 * fr.cam.cy));
    cv::fillConvexPoly(g, rim, 4, cv::Scalar(70));
    for (const auto& c : s.cylinders) {
      double u, v;
      fr.cam.project(c.bottom + Vec3(0, 0, c.height), u, v);
      const double r = c.radius * fr.cam.fx / (1.0 - 0.055);
      cv::circle(g, cv::Point(int(u), int(v)), int(r), cv::Scalar(200), cv::FILLED, cv::LINE_AA);
      cv::circle(g, cv::Point(int(u), int(v)), int(0.3 * r), cv::Scalar(50), cv::FILLED, cv::LINE_AA);
    }
    cv::Mat noise(g.size(), CV_16SC1);
    cv::randn(noise, 0, 4);
    cv::Mat g16;
    g.convertTo(g16, CV_16SC1);
    g16 += noise;
    g16.convertTo(g, CV_8UC1);
    fr.grey.assign(g.datastart, g.dataend);
    // Marker: ArUco 4x4_50 id 7, 6 cm, drawn fronto-parallel 0.5 m away (≈ 68 px).
    fr.marker_cam = testing::down_camera(Vec3(0, 0, 0.5));
    cv::Mat mk;
    cv::aruco::drawMarker(cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), 7, 72, mk, 1);
    cv::Mat img(480, 640, CV_8UC1, cv::Scalar(110));
    cv::Mat quiet(96, 96, CV_8UC1, cv::Scalar(255));
    quiet.copyTo(img(cv::Rect(272, 192, 96, 96)));
    mk.copyTo(img(cv::Rect(284, 204, 72, 72)));
    fr.marker.assign(img.datastart, img.dataend);
    return fr;
  }();
  return f;
}

void BM_BoxDetection(benchmark::State& state) {
  const Frames& f = frames();
  BoxDetectorParams p;
  p.length_m = kL, p.width_m = kW, p.height_m = kH, p.table_z_m = kTable;
  auto det = BoxDetector::create(p);
  if (!det.ok()) {
    state.SkipWithError("create failed");
    return;
  }
  const DepthSpan d{f.depth.data(), f.cam.width, f.cam.height};
  if (!det->detect(d, f.cam).found) state.SkipWithError("box not found");
  for (auto _ : state) benchmark::DoNotOptimize(det->detect(d, f.cam).found);
  state.counters["rim_points"] = det->last().rim_points;
}

void BM_HoughItems(benchmark::State& state) {
  const Frames& f = frames();
  auto det = ItemsDetector::create({});
  if (!det.ok()) {
    state.SkipWithError("create failed");
    return;
  }
  const GreySpan g{f.grey.data(), f.cam.width, f.cam.height};
  const DepthSpan d{f.depth.data(), f.cam.width, f.cam.height};
  const BoxGeometry box{f.world_T_box, kL, kW, kH};
  for (auto _ : state) benchmark::DoNotOptimize(det->detect(g, d, f.cam, box).items.size());
  state.counters["items"] = double(det->last().items.size());
}

void BM_ConveyorAruco(benchmark::State& state) {
  const Frames& f = frames();
  ConveyorLocalizerParams p;
  p.marker_id = 7;
  auto loc = ConveyorLocalizer::create(p);
  if (!loc.ok()) {
    state.SkipWithError("create failed");
    return;
  }
  const GreySpan g{f.marker.data(), 640, 480};
  if (!loc->detect(g, f.marker_cam).found) state.SkipWithError("marker not found");
  for (auto _ : state) benchmark::DoNotOptimize(loc->detect(g, f.marker_cam).found);
}

BENCHMARK(BM_BoxDetection)->Name("Perception/BoxDetection_depth640x480/cellmate")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HoughItems)->Name("Perception/HoughItems_grey640x480/cellmate")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ConveyorAruco)->Name("Perception/ConveyorAruco_grey640x480/cellmate")->Unit(benchmark::kMillisecond);

}  // namespace
