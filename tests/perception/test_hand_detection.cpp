// Seed 004 §7.2 (cellmate/perception/hand_detection.hpp) on synthetic 1024×768 grey images: a white glove over a dark
// floor at known positions → d_h within a pixel tolerance; noise specks ignored; no hand → d_h undefined; the stop
// inside d_m; the annulus bounds; bad input; the "ball inserted" event; the allocations per frame, measured.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "../support/alloc_counter.hpp"
#include "cellmate/core/rng.hpp"
#include "cellmate/perception/hand_detection.hpp"

using namespace cellmate;
using namespace cellmate::perception;
using cellmate::test::allocation_count;

namespace {

constexpr int kW = 1024, kH = 768;  // seed 004 L385
const Vec2 kA(512, 384);

/// A dark floor (grey 30) with sensor noise (σ = 6 grey levels), deterministic.
cv::Mat floor_image(std::uint64_t seed = 1) {
  cv::Mat img(kH, kW, CV_8U);
  Rng rng(seed);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) img.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(30 + 6 * rng.normal());
  return img;
}

/// A glove: a palm disc of radius r (grey 220) at c plus four fingers pointing away from A. Returns the exact
/// distance from A to the palm disc (the fingers point outwards, so the disc is the nearest part).
double draw_glove(cv::Mat& img, const Vec2& c, double r) {
  cv::circle(img, cv::Point(int(std::lround(c.x())), int(std::lround(c.y()))), int(r), cv::Scalar(220), cv::FILLED,
             cv::LINE_8);
  const Vec2 u = (c - kA).normalized();
  const Vec2 v(-u.y(), u.x());
  for (int f = -2; f <= 1; ++f) {
    const Vec2 base = c + 0.8 * r * u + (f + 0.5) * 0.45 * r * v;
    const Vec2 tip = base + 1.2 * r * u;
    cv::line(img, cv::Point(int(base.x()), int(base.y())), cv::Point(int(tip.x()), int(tip.y())), cv::Scalar(220),
             int(0.3 * r));
  }
  return (c - kA).norm() - r;
}

HandDetection::Input input_of(const cv::Mat& img) {
  HandDetection::Input in;
  in.data = img.ptr<std::uint8_t>();
  in.width = img.cols;
  in.height = img.rows;
  in.stride_bytes = int(img.step[0]);
  return in;
}

}  // namespace

TEST(HandDetection, DistanceToAKnownGloveWithinTwoPixels) {
  HandDetection det;
  HandDetection::Output out;
  // Palm radius 45 px (a glove of ~20 000 px with the fingers), at several distances and directions.
  struct Case {
    double angle, centre_dist;
  };
  // All inside the image with their fingers (the glove reaches 2 r beyond its centre).
  for (const Case c : {Case{0.0, 300.0}, Case{0.7, 250.0}, Case{2.8, 330.0}, Case{-2.6, 340.0}, Case{-1.4, 240.0}}) {
    cv::Mat img = floor_image();
    const Vec2 centre = kA + c.centre_dist * Vec2(std::cos(c.angle), std::sin(c.angle));
    const double expected = draw_glove(img, centre, 45.0);
    det.step(input_of(img), out);
    ASSERT_TRUE(out.hand) << c.angle;
    // The morphology (1 erosion, 2 dilations of 3×3) grows the blob by 1 px (√2 px diagonally); the rasterised
    // circle is within 1 px: 2.5 px tolerance.
    EXPECT_NEAR(out.d_h_px, expected, 2.5) << "angle " << c.angle;
    EXPECT_GT(out.d_centroid_px, c.centre_dist);  // the fingers pull the centroid outwards
    EXPECT_LT(out.d_centroid_px, c.centre_dist + 45.0);
    EXPECT_EQ(out.stop, out.d_h_px < 300.0);
    EXPECT_EQ(out.status, out.stop ? HandStatus::kHandNear : HandStatus::kHandAway);
    EXPECT_GT(out.largest_area_px, 6000);
  }
}

TEST(HandDetection, StopsOnlyInsideDm) {
  // seed 004 L375, L424: stop while d_h < d_m = 300 px.
  HandDetection det;
  HandDetection::Output out;
  cv::Mat img = floor_image();
  draw_glove(img, kA + Vec2(0, 330), 40.0);  // palm edge at 290 px
  det.step(input_of(img), out);
  ASSERT_TRUE(out.hand);
  EXPECT_LT(out.d_h_px, 300.0);
  EXPECT_TRUE(out.stop);
  img = floor_image();
  draw_glove(img, kA + Vec2(0, -355), 40.0);  // 315 px
  det.step(input_of(img), out);
  ASSERT_TRUE(out.hand);
  EXPECT_GT(out.d_h_px, 300.0);
  EXPECT_FALSE(out.stop);
}

TEST(HandDetection, NoHandAndSpecksLeaveDhUndefined) {
  HandDetection det;
  HandDetection::Output out;
  cv::Mat img = floor_image(3);
  det.step(input_of(img), out);
  EXPECT_FALSE(out.hand);
  EXPECT_TRUE(std::isnan(out.d_h_px));
  EXPECT_FALSE(out.stop);
  EXPECT_EQ(out.status, HandStatus::kNoHand);
  // Specks: single hot pixels, 3×3 and 12×12 bright squares (a reflection, a dropped ball) all over the annulus.
  Rng rng(9);
  for (int k = 0; k < 300; ++k) {
    const int x = int(rng.uniform(0, kW - 13)), y = int(rng.uniform(0, kH - 13));
    const int size = k % 3 == 0 ? 1 : (k % 3 == 1 ? 3 : 12);
    cv::rectangle(img, cv::Rect(x, y, size, size), cv::Scalar(255), cv::FILLED);
  }
  det.step(input_of(img), out);
  EXPECT_FALSE(out.hand);
  EXPECT_TRUE(std::isnan(out.d_h_px));
  EXPECT_FALSE(out.stop);
  EXPECT_GT(out.blobs, 50);              // the larger specks survive the morphology as blobs…
  EXPECT_LT(out.largest_area_px, 1500);  // … too small to be a hand (a few may merge: still far below)
  // With a glove among the specks: d_h is the glove's.
  const double expected = draw_glove(img, kA + Vec2(-380, 0), 45.0);
  det.step(input_of(img), out);
  ASSERT_TRUE(out.hand);
  EXPECT_NEAR(out.d_h_px, expected, 2.5);
}

TEST(HandDetection, AnnulusBounds) {
  // seed 004 L424: only 180 … 750 px from A count.
  HandDetection det;
  HandDetection::Output out;
  cv::Mat img = floor_image();
  cv::circle(img, cv::Point(512, 384), 150, cv::Scalar(220), cv::FILLED);  // inside the excluded disc
  det.step(input_of(img), out);
  EXPECT_FALSE(out.hand);
  // A glove straddling r = 180: seen, clipped at the inner bound.
  img = floor_image();
  draw_glove(img, kA + Vec2(200, 0), 50.0);
  det.step(input_of(img), out);
  ASSERT_TRUE(out.hand);
  EXPECT_GE(out.d_h_px, 180.0 - 1e-9);
  EXPECT_LT(out.d_h_px, 182.0);
  EXPECT_TRUE(out.stop);
  // The outer bound, with A near a corner so that 750 px falls inside the image.
  HandDetectionParams p;
  p.axis_point_px = Vec2(40, 40);
  HandDetection corner(p);
  img = floor_image();
  cv::circle(img, cv::Point(900, 650), 40, cv::Scalar(220), cv::FILLED);  // ~1050 px from A: beyond 750
  corner.step(input_of(img), out);
  EXPECT_FALSE(out.hand);
  cv::circle(img, cv::Point(500, 400), 40, cv::Scalar(220), cv::FILLED);  // ~585 px: inside
  corner.step(input_of(img), out);
  ASSERT_TRUE(out.hand);
  EXPECT_NEAR(out.d_h_px, std::hypot(460.0, 360.0) - 40.0, 2.5);
}

TEST(HandDetection, BadInputStops) {
  HandDetection det;
  HandDetection::Output out;
  HandDetection::Input in;
  det.step(in, out);  // no data
  EXPECT_EQ(out.status, HandStatus::kInvalidInput);
  EXPECT_TRUE(out.stop);
  cv::Mat small(480, 640, CV_8U, cv::Scalar(30));
  det.step(input_of(small), out);
  EXPECT_EQ(out.status, HandStatus::kInvalidInput);
  cv::Mat img = floor_image();
  in = input_of(img);
  in.valid = false;
  det.step(in, out);
  EXPECT_TRUE(out.stop);
  // hal image of another encoding.
  hal::ImageView view;
  view.valid = true;
  view.encoding = hal::ImageEncoding::kDepth32F;
  view.width = kW, view.height = kH, view.data = img.ptr();
  det.step(view, out);
  EXPECT_EQ(out.status, HandStatus::kInvalidInput);
  view.encoding = hal::ImageEncoding::kMono8;
  det.step(view, out);
  EXPECT_EQ(out.status, HandStatus::kNoHand);
  HandDetectionParams bad;
  bad.gaussian_kernel_px = 4;
  EXPECT_FALSE(HandDetection::validate_params(bad).ok());
  HandDetection broken(bad);
  broken.step(input_of(img), out);
  EXPECT_EQ(out.status, HandStatus::kInvalidInput);
}

TEST(BallInsertion, HandEntersThenLeaves) {
  // seed 004 L375: the hand leaving the dangerous area marks the ball as inserted.
  BallInsertionDetector ball;
  HandDetection::Output near, away, bad;
  near.stop = true, near.hand = true, near.status = HandStatus::kHandNear;
  away.stop = false, away.status = HandStatus::kNoHand;
  bad.stop = true, bad.status = HandStatus::kInvalidInput;
  int fired = 0;
  // Away only: nothing.
  for (int k = 0; k < 10; ++k) fired += ball.step(away);
  EXPECT_EQ(fired, 0);
  // One near frame is a flicker: nothing.
  ball.step(near);
  for (int k = 0; k < 10; ++k) fired += ball.step(away);
  EXPECT_EQ(fired, 0);
  // Near 2 frames, then away 3 (an invalid frame in between neither counts nor breaks the run): once.
  ball.step(near);
  ball.step(near);
  EXPECT_TRUE(ball.hand_was_in_zone());
  EXPECT_FALSE(ball.step(away));
  EXPECT_FALSE(ball.step(bad));
  EXPECT_FALSE(ball.step(away));
  EXPECT_TRUE(ball.step(away));
  for (int k = 0; k < 10; ++k) fired += ball.step(away);
  EXPECT_EQ(fired, 0);
  EXPECT_EQ(ball.inserted_count(), 1);
}

TEST(HandDetection, RunLabellingAgreesWithConnectedComponentsWithStats) {
  // cellmate's run-length labelling (the default) against cv::connectedComponentsWithStats on the same binary image:
  // the same number of blobs, the same largest area, the same d_h and centroid.
  HandDetectionParams p_cv;
  p_cv.labeling = HandDetectionParams::Labeling::kOpenCv;
  HandDetection runs, ocv(p_cv);
  HandDetection::Output a, b;
  Rng rng(21);
  for (int trial = 0; trial < 6; ++trial) {
    cv::Mat img = floor_image(100 + trial);
    for (int k = 0; k < 80; ++k) {
      const int size = 1 + int(rng.uniform(0, 20));
      cv::rectangle(img, cv::Rect(int(rng.uniform(0, kW - 21)), int(rng.uniform(0, kH - 21)), size, size),
                    cv::Scalar(255), cv::FILLED);
    }
    if (trial % 3 != 2) {
      const double ang = rng.uniform(-3.1, 3.1);
      draw_glove(img, kA + 240.0 * Vec2(std::cos(ang), std::sin(ang)), 35.0 + 5 * trial);
    }
    runs.step(input_of(img), a);
    ocv.step(input_of(img), b);
    EXPECT_EQ(a.blobs, b.blobs) << trial;
    EXPECT_EQ(a.largest_area_px, b.largest_area_px) << trial;
    EXPECT_EQ(a.hand, b.hand) << trial;
    EXPECT_EQ(a.status, b.status) << trial;
    if (a.hand && b.hand) {
      EXPECT_NEAR(a.d_h_px, b.d_h_px, 1e-9) << trial;
      EXPECT_LT((a.centroid_px - b.centroid_px).norm(), 1e-9) << trial;
    }
  }
}

TEST(HandDetection, OwnFiltersMatchOpenCvsGaussianThresholdErodeDilate) {
  // Steps 1–3 by cellmate's loops (the default) against cv::GaussianBlur, cv::threshold, cv::erode, cv::dilate on the
  // same frames: the binary images must be equal pixel for pixel, for the default 5×5 / 3×3 and for a 7×7 / 5×5.
  Rng rng(5);
  for (const auto& [gk, mk] : {std::pair{5, 3}, std::pair{7, 5}, std::pair{3, 3}}) {
    HandDetectionParams own_p, cv_p;
    own_p.gaussian_kernel_px = cv_p.gaussian_kernel_px = gk;
    own_p.morph_kernel_px = cv_p.morph_kernel_px = mk;
    cv_p.filters = HandDetectionParams::Filters::kOpenCv;
    HandDetection own(own_p), ocv(cv_p);
    HandDetection::Output a, b;
    for (int trial = 0; trial < 3; ++trial) {
      cv::Mat img = floor_image(200 + trial);
      for (int k = 0; k < 60; ++k) {
        const int size = 1 + int(rng.uniform(0, 30));
        cv::rectangle(img, cv::Rect(int(rng.uniform(0, kW - 31)), int(rng.uniform(0, kH - 31)), size, size),
                      cv::Scalar(int(rng.uniform(100, 255))), cv::FILLED);
      }
      // Blobs touching every border: the border handling counts.
      cv::circle(img, cv::Point(0, 300), 60, cv::Scalar(230), cv::FILLED);
      cv::circle(img, cv::Point(kW - 1, 500), 60, cv::Scalar(230), cv::FILLED);
      cv::circle(img, cv::Point(700, 0), 60, cv::Scalar(230), cv::FILLED);
      cv::circle(img, cv::Point(300, kH - 1), 60, cv::Scalar(230), cv::FILLED);
      own.step(input_of(img), a);
      ocv.step(input_of(img), b);
      cv::Mat diff;
      cv::compare(own.binary(), ocv.binary(), diff, cv::CMP_NE);
      EXPECT_EQ(cv::countNonZero(diff), 0) << "gaussian " << gk << " morph " << mk << " trial " << trial;
      EXPECT_EQ(a.blobs, b.blobs);
      EXPECT_EQ(a.largest_area_px, b.largest_area_px);
    }
  }
}

TEST(HandDetection, DefaultPipelineAllocatesNothingPerFrame) {
  HandDetection det;
  HandDetection::Output out;
  cv::Mat img = floor_image();
  draw_glove(img, kA + Vec2(0, 300), 45.0);
  Rng rng(9);
  for (int k = 0; k < 300; ++k)
    cv::rectangle(img, cv::Rect(int(rng.uniform(0, kW - 13)), int(rng.uniform(0, kH - 13)), 12, 12), cv::Scalar(255),
                  cv::FILLED);
  const HandDetection::Input in = input_of(img);
  det.step(in, out);
  ASSERT_TRUE(out.hand);
  const long before = allocation_count();
  for (int k = 0; k < 20; ++k) det.step(in, out);
  EXPECT_EQ(allocation_count() - before, 0);
  EXPECT_TRUE(out.hand);
}

TEST(HandDetection, OpenCvPipelineAllocationsPerFrameMeasured) {
  // The reference pipeline (Filters::kOpenCv, Labeling::kOpenCv): OpenCV's GaussianBlur, erode/dilate and
  // connectedComponentsWithStats allocate their own scratch inside each call (hand_detection.hpp). Measured here,
  // operator new only (OpenCV's fastMalloc for Mat data goes to malloc and is not counted). Measured 2026-12-25 on
  // OpenCV 4.6: blur 8–9, erode 9, dilate 10, connectedComponentsWithStats 2 (one thread) or 18 (OpenCV's parallel
  // labelling): 29 to 46 per frame.
  HandDetectionParams p;
  p.filters = HandDetectionParams::Filters::kOpenCv;
  p.labeling = HandDetectionParams::Labeling::kOpenCv;
  HandDetection det(p);
  HandDetection::Output out;
  cv::Mat img = floor_image();
  draw_glove(img, kA + Vec2(0, 300), 45.0);
  const HandDetection::Input in = input_of(img);
  det.step(in, out);  // warm-up
  long before = allocation_count();
  det.step(in, out);
  const long one = allocation_count() - before;
  before = allocation_count();
  for (int k = 0; k < 20; ++k) det.step(in, out);
  const long twenty = allocation_count() - before;
  // The same frame with 300 specks more: the count must not grow with the number of blobs.
  Rng rng(9);
  for (int k = 0; k < 300; ++k)
    cv::rectangle(img, cv::Rect(int(rng.uniform(0, kW - 13)), int(rng.uniform(0, kH - 13)), 12, 12), cv::Scalar(255),
                  cv::FILLED);
  det.step(in, out);
  ASSERT_GT(out.blobs, 100);
  before = allocation_count();
  for (int k = 0; k < 20; ++k) det.step(in, out);
  const long specks = allocation_count() - before;
  std::printf("operator new calls per frame: %ld (20 frames: %ld; with %d blobs: %ld)\n", one, twenty, out.blobs,
              specks);
  EXPECT_LE(twenty, 20 * 64);  // a regression guard, not a real-time guarantee: see docs/rzeppa_safety.md
  EXPECT_LE(specks, 20 * 64);
}
