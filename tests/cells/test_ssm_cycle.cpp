// The ssm_cycle cell and its PeopleSafety component on synthetic inputs (no simulator): a Panda at its start
// posture, a depth and a thermal camera looking straight down from 4 m onto a floor, and a "person" — a 0.6 m square
// block whose top stands 1.5 m high at 34 °C — or a cold block of the same shape at 20 °C (a mannequin). Checked:
// no frame / stale frame / invalid oracle → k = 0 with a reason (never a silent k = 1); the perceived person far →
// k = 1, near → the robot stops; the cold block is not a person; the oracle source; no allocation in step() nor in
// the per-frame path once the background is learned.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "../support/alloc_counter.hpp"
#include "cellmate/cells/ssm_cycle.hpp"
#include "cellmate/robot/builtin.hpp"

namespace cellmate::cells {
namespace {

constexpr int kW = 160, kH = 120;
constexpr double kF = 80.0, kCamZ = 4.0;

struct Rig {
  robot::RobotModel model = *robot::builtin_robot("panda");
  std::unique_ptr<SsmCycleCell> cell;
  hal::CellInputs in;
  hal::CellOutputs out;
  std::vector<float> depth = std::vector<float>(kW * kH, float(kCamZ));
  std::vector<float> thermal = std::vector<float>(kW * kH, 22.0f);
  double next_frame = 0.0;
  bool freeze_thermal = false;  ///< the thermal camera stops delivering (its last frame stays in the inputs)

  explicit Rig(PeopleSource source = PeopleSource::kPerceived) {
    model = robot::builtin_robot("panda")->with_base([] {
      Iso3 b = Iso3::Identity();
      b.translation() = Vec3(0, 0, 0.75);
      return b;
    }());
    SsmCycleParams p;
    p.source = source;
    p.depth_sensor = "depth";
    p.thermal_sensor = "thermal";
    p.background_frames = 5;
    p.simulated_detector = false;  // no truth here: the thermal check alone
    auto c = SsmCycleCell::create(model, hal::CommandMode::kTorque, p);
    EXPECT_TRUE(c.ok()) << (c.ok() ? "" : c.error().message);
    cell = std::move(*c);
    in.period_s = 1e-3;
    in.robots.resize(1);
    hal::RobotState& s = in.robots[0];
    s.q = JointVector::Zero(7);
    s.q << 0, -0.5, 0, -2.2, 0, 1.7, 0.785;
    s.dq = JointVector::Zero(7);
    s.tau_J = JointVector::Zero(7);
    s.joints_valid = true;
    s.stamp_s = 0;
    in.images.resize(2);
    Iso3 T = Iso3::Identity();  // looking straight down: optical z = world −z
    T.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
    T.translation() = Vec3(0.5, 0.0, kCamZ);
    for (int i = 0; i < 2; ++i) {
      hal::ImageView& v = in.images[std::size_t(i)];
      v.sensor_id = i == 0 ? "depth" : "thermal";
      v.encoding = i == 0 ? hal::ImageEncoding::kDepth32F : hal::ImageEncoding::kTemperature32F;
      v.width = kW, v.height = kH, v.fx = v.fy = kF, v.cx = kW / 2.0, v.cy = kH / 2.0;
      v.O_T_C = T;
      v.data = i == 0 ? static_cast<const void*>(depth.data()) : static_cast<const void*>(thermal.data());
    }
    out.commands.resize(1);
    out.telemetry.robots.resize(1);
    cell->start(in, out);
  }
  /// The scene: the floor, and a block at (x, y) (none when !block) with its top at 1.5 m at temp_C.
  void scene(bool block, double x = 0, double y = 0, double temp_C = 34.0) {
    std::fill(depth.begin(), depth.end(), float(kCamZ));
    std::fill(thermal.begin(), thermal.end(), 22.0f);
    if (!block) return;
    const double zc = kCamZ - 1.5;
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) {
        const double xc = (u + 0.5 - kW / 2.0) / kF * zc, yc = (v + 0.5 - kH / 2.0) / kF * zc;
        const double wx = 0.5 + xc, wy = -yc;  // world point of the pixel at the block's top
        if (std::abs(wx - x) < 0.3 && std::abs(wy - y) < 0.3) {
          depth[std::size_t(v * kW + u)] = float(zc);
          thermal[std::size_t(v * kW + u)] = float(temp_C);
        }
      }
  }
  /// One control step; a new camera frame every 33 ms when `frames` (perceive() as the runner calls it).
  void tick(bool frames = true) {
    in.time_s += in.period_s;
    in.robots[0].stamp_s = in.time_s;
    if (frames && in.time_s >= next_frame) {
      for (hal::ImageView& v : in.images)
        if (!(freeze_thermal && v.sensor_id == "thermal")) v.valid = true, v.stamp_s = in.time_s;
      next_frame = in.time_s + 0.033;
      cell->perceive(in, out);
    }
    out.event_count = 0;
    cell->step(in, out);
  }
  void run(double s, bool frames = true) {
    for (int k = 0; k < int(s / in.period_s); ++k) tick(frames);
  }
  const PeopleSafety::RobotResult& r() const { return cell->last().robots[0]; }
};

TEST(SsmCycle, NoFrameIsAStopWithAReason) {
  Rig rig;
  rig.run(0.2, false);
  EXPECT_EQ(rig.r().k, 0.0);
  EXPECT_EQ(rig.r().reason, PeopleSafetyReason::kNoFrame);
  EXPECT_TRUE(rig.r().sample.present);
  EXPECT_EQ(rig.r().sample.speed_factor, 0.0);
  EXPECT_TRUE(rig.out.commands[0].tau.allFinite());
}

TEST(SsmCycle, PerceivedPersonFarRunsNearStopsColdBlockIsNoPersonStaleStops) {
  Rig rig;
  rig.scene(false);
  rig.run(0.2);  // the background: 5 frames of the empty floor (33 ms apart)
  EXPECT_TRUE(rig.cell->people_safety().ready());
  rig.run(0.5);
  EXPECT_EQ(rig.r().reason, PeopleSafetyReason::kNone);
  EXPECT_EQ(rig.cell->last().people, 0);
  EXPECT_EQ(rig.r().k, 1.0);  // nobody: k = 1 (kNoHuman)

  rig.scene(true, 2.3, 0.0);  // a person 1.4 m or more from the robot
  rig.run(0.5);
  ASSERT_EQ(rig.cell->last().people, 1);
  EXPECT_TRUE(std::isfinite(rig.r().ssm.pair.distance_m));
  EXPECT_GT(rig.r().ssm.pair.distance_m, 1.2);
  EXPECT_EQ(rig.r().k, 1.0);

  rig.scene(true, 0.7, 0.0);  // over the robot's forearm: the robot stops at once
  rig.run(0.1);
  EXPECT_EQ(rig.r().k, 0.0);
  EXPECT_EQ(rig.cell->last().coasting, 1);  // the far block's track, held 0.5 s (a jump of 1.6 m is a new person)
  rig.run(0.6);
  ASSERT_EQ(rig.cell->last().people, 1);
  EXPECT_LT(rig.r().ssm.pair.distance_m, rig.r().ssm.protective.total_m);
  EXPECT_EQ(rig.r().k, 0.0);
  EXPECT_EQ(std::string(rig.out.task_state), "stopped");

  rig.scene(true, 0.7, 0.0, 20.0);  // the same block, cold: a mannequin
  rig.run(0.7);                     // beyond the tracker's coasting (0.5 s)
  EXPECT_EQ(rig.cell->last().people, 0);
  bool rejected = false;
  for (const perception::ClusterInfo& c : rig.cell->people_safety().pipeline().clusters())
    rejected = rejected || c.verdict == perception::ClusterVerdict::kNotWarm;
  EXPECT_TRUE(rejected);
  EXPECT_EQ(rig.r().k, 1.0);

  rig.run(0.2, false);  // the cameras stop delivering
  EXPECT_EQ(rig.r().reason, PeopleSafetyReason::kStaleFrame);
  EXPECT_EQ(rig.r().k, 0.0);
}

// A thermal camera that stops delivering while the depth camera goes on: its last frame would pair old temperatures
// with a new cloud — the frame set is stale, k = 0 with the reason, and k comes back when it delivers again.
TEST(SsmCycle, AFrozenThermalCameraStops) {
  Rig rig;
  rig.scene(false);
  rig.run(0.7);
  ASSERT_EQ(rig.r().reason, PeopleSafetyReason::kNone);
  EXPECT_EQ(rig.r().k, 1.0);
  rig.freeze_thermal = true;
  rig.run(0.1);  // within max_frame_age_s (0.15 s): still fresh enough
  EXPECT_EQ(rig.r().reason, PeopleSafetyReason::kNone);
  rig.run(0.2);
  EXPECT_EQ(rig.r().reason, PeopleSafetyReason::kStaleCompanion);
  EXPECT_EQ(rig.r().k, 0.0);
  EXPECT_TRUE(rig.r().sample.present);
  EXPECT_EQ(rig.r().sample.speed_factor, 0.0);
  rig.freeze_thermal = false;
  rig.run(0.1);
  EXPECT_EQ(rig.r().reason, PeopleSafetyReason::kNone);
  EXPECT_EQ(rig.r().k, 1.0);
}

TEST(SsmCycle, OracleSkeleton) {
  Rig rig(PeopleSource::kOracle);
  rig.run(0.05, false);
  EXPECT_EQ(rig.r().reason, PeopleSafetyReason::kOracleInvalid);  // no skeleton yet
  EXPECT_EQ(rig.r().k, 0.0);
  hal::TrackedHuman& h = rig.in.human;
  auto place = [&h](const Vec3& at) {
    h.valid = true;
    h.pelvis = at + Vec3(0, 0, 1.0), h.head = at + Vec3(0, 0, 1.65);
    for (int s = 0; s < 2; ++s) {
      const Vec3 side(0, s ? -0.2 : 0.2, 0);
      h.shoulder[s] = at + side + Vec3(0, 0, 1.45), h.elbow[s] = at + side + Vec3(0, 0, 1.15);
      h.wrist[s] = at + side + Vec3(0, 0, 0.9);
    }
  };
  place(Vec3(3.0, 0, 0));
  for (int k = 0; k < 200; ++k) h.stamp_s = rig.in.time_s, rig.tick(false);
  EXPECT_EQ(rig.r().reason, PeopleSafetyReason::kNone);
  EXPECT_EQ(rig.r().k, 1.0);
  place(Vec3(0.6, 0, 0));
  for (int k = 0; k < 200; ++k) h.stamp_s = rig.in.time_s, rig.tick(false);
  EXPECT_EQ(rig.r().k, 0.0);
  for (int k = 0; k < 200; ++k) rig.tick(false);  // the skeleton stops updating
  EXPECT_EQ(rig.r().reason, PeopleSafetyReason::kStaleFrame);
  EXPECT_EQ(rig.r().k, 0.0);
}

TEST(SsmCycle, StepAndThePerFramePathDoNotAllocate) {
  Rig rig;
  rig.scene(false);
  rig.run(0.2);  // background learned, the pipeline built
  rig.scene(true, 1.2, 0.3);
  rig.run(0.2);
  const long before = cellmate::test::allocation_count();
  for (int k = 0; k < 3000; ++k) {
    if (k == 1000) rig.scene(true, 0.7, 0.0);
    if (k == 2000) rig.in.robots[0].q[2] = std::numeric_limits<double>::quiet_NaN();
    rig.tick();
  }
  EXPECT_EQ(cellmate::test::allocation_count() - before, 0);
  EXPECT_EQ(rig.r().k, 0.0);  // NaN joints: the monitor's reason, k = 0
  EXPECT_TRUE(rig.out.commands[0].tau.allFinite());
}

}  // namespace
}  // namespace cellmate::cells

namespace cellmate::cells {
namespace {

// best_delay on a person's distance d(t) (a random walk at walking speeds, 5 ms samples) against d seen by a camera:
// sampled every 1/30 s, `latency` s old on arrival, held until the next frame, plus a bias and 2 cm noise per frame.
// The estimate should be the latency plus half the frame period (the held frame's mean age), within 10 ms.
TEST(SsmCycle, BestDelayFindsACamerasLatencyPlusHalfAFrame) {
  for (const double latency : {0.0, 0.033, 0.1}) {
    std::mt19937 rng(7);
    std::normal_distribution<double> acc(0.0, 1.0), noise(0.0, 0.02);
    const double period = 0.005, frame = 1.0 / 30.0;
    const int n = 12000;  // 60 s
    std::vector<double> d(static_cast<std::size_t>(n));
    double v = 0.0, x = 1.5;
    for (int i = 0; i < n; ++i) {
      v = std::clamp(0.98 * v + 0.08 * acc(rng), -1.6, 1.6);
      x = std::clamp(x + v * period, 0.3, 2.4);
      d[std::size_t(i)] = x;
    }
    std::vector<std::array<float, 2>> s(static_cast<std::size_t>(n));
    double held = std::numeric_limits<double>::quiet_NaN(), next_frame = 0.0;
    for (int i = 0; i < n; ++i) {
      const double t = i * period;
      if (t + 1e-9 >= next_frame + latency) {  // the frame captured at next_frame arrives now
        const int k = std::clamp(int(std::lround(next_frame / period)), 0, n - 1);
        held = d[std::size_t(k)] + 0.1 + noise(rng);
        next_frame += frame;
      }
      s[std::size_t(i)] = {float(d[std::size_t(i)]), float(held)};
    }
    const auto [tau, corr] = best_delay(s, 0, 1, period, 0.5);
    EXPECT_NEAR(tau, latency + frame / 2, 0.010) << "latency " << latency;
    EXPECT_GT(corr, 0.5);
  }
  // Too little overlap: no estimate.
  std::vector<std::array<float, 2>> few(50, {1.0f, 1.0f});
  EXPECT_TRUE(std::isnan(best_delay(few, 0, 1, 0.005, 0.5).first));
}

}  // namespace
}  // namespace cellmate::cells
