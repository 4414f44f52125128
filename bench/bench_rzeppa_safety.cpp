// Seed 004's per-cycle and per-frame pieces: the hand detection of §7.2 on a 1024×768 grey frame (target ≤ 1 ms on one
// core; the paper: 5 ms for the whole pipeline, seed 004 L424), on one OpenCV thread and on OpenCV's default pool;
// the wrench from the LWR IV's joint torques, one admittance step (eqs. (15)–(19)), one wrench-test step (§7.1),
// and the TCP speed limiter. Numbers: docs/rzeppa_safety.md. Names: "<Operation>/<case>/<implementation>".
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "cellmate/control/admittance.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/perception/hand_detection.hpp"
#include "cellmate/robot/builtin.hpp"
#include "cellmate/robot/dynamics.hpp"
#include "cellmate/safety/wrench_tests.hpp"

namespace {

using namespace cellmate;

/// A dark noisy floor with a white glove 280 px from the tool axis and a few specks: the cell's typical frame.
cv::Mat hand_frame() {
  cv::Mat img(768, 1024, CV_8U);
  Rng rng(1);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(30 + 6 * rng.normal());
  cv::circle(img, cv::Point(512 + 325, 384), 45, cv::Scalar(220), cv::FILLED);
  for (int f = 0; f < 4; ++f)
    cv::line(img, cv::Point(870, 350 + 20 * f), cv::Point(930, 345 + 22 * f), cv::Scalar(220), 13);
  for (int k = 0; k < 30; ++k)
    cv::rectangle(img, cv::Rect(int(rng.uniform(0, 1000)), int(rng.uniform(0, 740)), 6, 6), cv::Scalar(255),
                  cv::FILLED);
  return img;
}

void hand_detection(benchmark::State& st, int threads, bool opencv_labelling) {
  const int before = cv::getNumThreads();
  if (threads > 0) cv::setNumThreads(threads);
  static const cv::Mat img = hand_frame();
  perception::HandDetectionParams p;
  if (opencv_labelling) {  // the reference pipeline: OpenCV's filters and connectedComponentsWithStats
    p.labeling = perception::HandDetectionParams::Labeling::kOpenCv;
    p.filters = perception::HandDetectionParams::Filters::kOpenCv;
  }
  perception::HandDetection det(p);
  perception::HandDetection::Input in;
  in.data = img.ptr<std::uint8_t>();
  in.width = img.cols, in.height = img.rows;
  perception::HandDetection::Output out;
  for (auto _ : st) {
    det.step(in, out);
    // DoNotOptimize(out.d_h_px) here left a pointer in d_h_px (Debian 12's Google Benchmark 1.7.1, GCC 12 -O3: the
    // "+r" alternative of its asm on a double); the address of the whole output is enough.
    benchmark::DoNotOptimize(&out);
    benchmark::ClobberMemory();
  }
  st.counters["d_h_px"] = out.d_h_px;
  st.counters["blobs"] = out.blobs;
  st.counters["largest_px"] = out.largest_area_px;
  st.counters["opencv_threads"] = cv::getNumThreads();
  cv::setNumThreads(before);
}

struct Lwr {
  Lwr() : model(*robot::builtin_robot("lwr4")) {
    q.resize(7);
    q << 0.3, 0.6, 0.1, -1.2, 0.2, 0.8, 0.1;
    dq = JointVector::Constant(7, 0.05);
    tau = robot::gravity_torques(model, q) + JointVector::Constant(7, 2.0);
  }
  robot::RobotModel model;
  JointVector q, dq, tau;
};

Lwr& lwr() {
  static Lwr l;
  return l;
}

void wrench_estimate(benchmark::State& st) {
  Lwr& l = lwr();
  control::WrenchEstimator est(l.model);
  control::WrenchEstimator::Input in;
  in.q = l.q, in.dq = l.dq, in.tau_measured = l.tau;
  control::WrenchEstimator::Output out;
  for (auto _ : st) {
    est.step(in, out);
    benchmark::DoNotOptimize(out.E_h_E);
  }
}

void admittance_step(benchmark::State& st) {
  Lwr& l = lwr();
  Iso3 B_T_S = Iso3::Identity();
  B_T_S.translation() = Vec3(-0.432, -0.421, 0.448);  // seed 004 L393
  control::SupportAdmittance adm(B_T_S);
  control::SupportAdmittance::Input in;
  in.B_T_E = robot::tool_pose(l.model, l.q);
  in.E_h_E << 15, -12, 20, 4, -5, 3.5;
  control::SupportAdmittance::Output out;
  for (auto _ : st) {
    adm.step(in, out);
    benchmark::DoNotOptimize(out.B_dp_E);
  }
}

void wrench_tests_step(benchmark::State& st) {
  safety::WrenchTests wt;
  wt.set_phase(safety::WrenchPhase::kClose);
  safety::WrenchTests::Input in;
  in.S_h_E << 20, 30, 10, 5, 4, 3;
  safety::WrenchTests::Output out;
  for (auto _ : st) {
    wt.step(in, out);
    benchmark::DoNotOptimize(out.state);
  }
}

void tcp_limit(benchmark::State& st) {
  Lwr& l = lwr();
  robot::KinematicsData kd;
  control::TcpSpeedLimit lim;
  JointVector q1 = l.q;
  q1[0] += 0.05;  // ~0.6 m/s asked: the limiter works
  for (auto _ : st) {
    control::limit_tcp_speed(l.model, l.q, q1, 0.02, control::kCollaborativeTcpSpeed_m_per_s, kd, lim);
    benchmark::DoNotOptimize(lim.q);
  }
  st.counters["speed_in"] = lim.speed_in;
  st.counters["speed_out"] = lim.speed_out;
}

}  // namespace

// cellmate: the default (own filters and run labelling, no allocation); opencv: OpenCV's GaussianBlur, threshold,
// erode, dilate and connectedComponentsWithStats (the reference).
BENCHMARK_CAPTURE(hand_detection, one_thread, 1, false)
    ->Name("HandDetection/1024x768_1thread/cellmate")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(hand_detection, one_thread_cv, 1, true)
    ->Name("HandDetection/1024x768_1thread/opencv")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(hand_detection, default_threads, 0, false)
    ->Name("HandDetection/1024x768_opencv_pool/cellmate")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(hand_detection, default_threads_cv, 0, true)
    ->Name("HandDetection/1024x768_opencv_pool/opencv")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(wrench_estimate)->Name("WrenchFromTorques/lwr4/cellmate");
BENCHMARK(admittance_step)->Name("AdmittanceStep/lwr4/cellmate");
BENCHMARK(wrench_tests_step)->Name("WrenchTestsStep/rzeppa/cellmate");
BENCHMARK(tcp_limit)->Name("TcpSpeedLimit/lwr4/cellmate");
