// cellmate/safety/separation_monitor.hpp — robot–human separation and a speed-and-separation (SSM) speed scale.
//
// NOT a certified safety function (ISO 13849 / IEC 62061): a design, simulation and validation aid that runs
// beside — never instead of — a certified safety controller.
//
// The one place in cellmate where the distance between a robot's link capsules and a tracked human is computed.
// Robots: each a RobotModel whose links carry capsule/sphere collision shapes (links 1…n; the base does not move
// towards anybody), plus optional shapes fixed to the tool frame (a gripper, a held part). Humans: hal::TrackedHuman
// keypoints made capsules by a HumanBodyModel (upper arms, forearms with the hand, torso, head).
//
// Shape (Ruckig style, like control/cartesian_impedance.hpp): `create(params, robots)` validates once and returns
// the monitor; `step(const Input&, Output&) -> SeparationStatus` once per control period, noexcept, no heap
// allocation (all sizes fixed at construction: at most kMaxRobots robots and kMaxHumans humans). Its own state is
// the human-speed filter (a ring of tracker frames per human) and the stop latch per robot–human pair.
//
// Per pair (robot r, human h), after ISO/TS 15066 §5.5.4, simplified:
//   d    = min over robot shapes × human parts of capsule_distance (core/geometry.hpp), m (< 0: overlap)
//   v_h  = max(floor, min(cap, fastest tracked point over the last speed_window tracker frames))
//   S_p  = v_h (T_r + T_s) + v_r T_r + v_r T_s / 2 + Z_d + Z_r                        (protective distance)
//   stop = d < S_p (latched: stays until d ≥ S_p + resume_margin_m)
//   scale = 0 when stopped, else clamp((d − S_p) / slow_band_m, 0, 1)
// v_r is the robot's speed as the caller measures it (Input). A robot marked `retreating` (moving away from the
// human on purpose, e.g. yielding) is never stopped and runs at scale 1; its latches are cleared.
// Overall: the smallest d, the smallest scale, any stop; per robot the same over its humans.
//
// Bad input gives the safe answer with a reason: a tracked human (valid) with a NaN/Inf keypoint, or a track
// older than max_track_age_s, stops every robot (reason kNonFiniteHuman / kStaleHuman); a robot whose q is not
// valid, of the wrong size or non-finite is stopped (kRobotInputInvalid / kNonFiniteRobot). A human whose
// `valid` is false is not there (no tracker detection): no pair, and its latches are cleared.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/core/types.hpp"
#include "cellmate/hal/cell_interface.hpp"
#include "cellmate/robot/robot_model.hpp"

namespace cellmate::safety {

inline constexpr int kMaxRobots = 4;
inline constexpr int kMaxHumans = 4;

/// The human's capsules, in the order they are tested.
enum class HumanPart : std::uint8_t {
  kLeftUpperArm,
  kLeftForearm,
  kRightUpperArm,
  kRightForearm,
  kTorso,
  kHead,
  kNone,  ///< no pair (nobody tracked) or a bad input
};
inline constexpr int kHumanParts = 6;
const char* to_string(HumanPart p) noexcept;

/// Capsules around the tracked keypoints (radii of an adult's limbs).
struct HumanBodyModel {
  double upper_arm_radius_m = 0.06;  ///< shoulder → elbow
  double forearm_radius_m = 0.05;    ///< elbow → wrist + hand
  double hand_length_m = 0.08;       ///< the forearm capsule runs on beyond the wrist by this (the hand)
  bool torso = true;                 ///< pelvis → mid-shoulders
  double torso_radius_m = 0.15;
  bool head = true;  ///< a sphere at the head point
  double head_radius_m = 0.12;
};

struct SeparationParams {
  int max_humans = 1;  ///< humans per step (≤ kMaxHumans)
  HumanBodyModel body;
  double human_speed_floor_m_per_s = 0.2;  ///< v_h is at least this
  double human_speed_cap_m_per_s = 3.0;    ///< and at most this (a tracker jump is not a speed)
  int speed_window = 10;                   ///< tracker frames v_h is measured over (1 … 15)
  double reaction_time_s = 0.07;           ///< T_r
  double stopping_time_s = 0.15;           ///< T_s
  double tracking_error_m = 0.03;          ///< Z_d
  double robot_error_m = 0.01;             ///< Z_r
  double slow_band_m = 0.25;               ///< scale 0 → 1 over S_p … S_p + slow_band_m
  double resume_margin_m = 0.05;           ///< a stop ends at S_p + this
  double max_track_age_s = 0.25;           ///< a valid track older than this is stale: stop
};

/// A robot the monitor watches: its model (links' collision shapes at q) and shapes fixed to its tool frame.
struct MonitoredRobot {
  robot::RobotModel model;
  std::vector<robot::CollisionShape> tool_shapes;  ///< in the tool frame (e.g. the gripper as a sphere)
};

enum class SeparationStatus : std::uint8_t {
  kClear,    ///< every scale is 1 (or nobody tracked)
  kSlowed,   ///< some robot runs at a scale < 1
  kStopped,  ///< some robot must stop
};
enum class SeparationReason : std::uint8_t {
  kNone,
  kNoHumanTracked,      ///< no valid track: nothing to keep a distance from
  kProtectiveDistance,  ///< within a protective distance (stop) or its slow band
  kNonFiniteHuman,      ///< a valid track with a NaN/Inf keypoint or stamp
  kStaleHuman,          ///< a valid track older than max_track_age_s
  kRobotInputInvalid,   ///< q not valid or of the wrong size
  kNonFiniteRobot,      ///< NaN/Inf in q or the robot speed
  kBadInput,            ///< more humans than max_humans, a non-finite time
};
const char* to_string(SeparationStatus s) noexcept;
const char* to_string(SeparationReason r) noexcept;

/// One robot–human pair.
struct PairSeparation {
  bool present = false;  ///< the human is tracked (valid) and the robot's input was usable
  double distance_m = std::numeric_limits<double>::infinity();  ///< surface to surface, m (< 0: overlap)
  int robot_link = -1;   ///< link index of the closest robot shape (−1: a tool shape)
  int robot_shape = -1;  ///< index of that shape in the link's collision list (or in tool_shapes)
  HumanPart human_part = HumanPart::kNone;
  double protective_distance_m = 0.0;  ///< S_p
  double speed_scale = 1.0;
  bool stop = false;
  SeparationReason reason = SeparationReason::kNone;
};

class SeparationMonitor {
 public:
  struct RobotInput {
    bool valid = true;           ///< false: no usable joint reading (the robot is stopped)
    JointVector q;               ///< measured joint positions
    double speed_m_per_s = 0.0;  ///< v_r, the robot's speed (e.g. its TCP's), m/s
    bool retreating = false;     ///< moving away from the humans on purpose: never stopped, scale 1
  };
  struct Input {
    double time_s = 0.0;                          ///< now (the humans' stamps are compared with it)
    std::array<RobotInput, kMaxRobots> robots{};  ///< the first num_robots() are read
    std::span<const hal::TrackedHuman> humans;    ///< at most max_humans (absent slots: not tracked)
  };
  struct RobotOutput {
    double min_distance_m = std::numeric_limits<double>::infinity();
    int closest_human = -1;
    double speed_scale = 1.0;
    bool stop = false;
    SeparationReason reason = SeparationReason::kNone;
  };
  struct Output {
    std::array<std::array<PairSeparation, kMaxHumans>, kMaxRobots> pairs{};  ///< [robot][human]
    std::array<RobotOutput, kMaxRobots> robots{};
    std::array<double, kMaxHumans> human_speed_m_per_s{};             ///< v_h as used (floor and cap applied)
    double min_distance_m = std::numeric_limits<double>::infinity();  ///< overall
    int closest_robot = -1, closest_human = -1;                       ///< the pair of min_distance_m
    double protective_distance_m = 0.0;                               ///< S_p of that pair
    double speed_scale = 1.0;                                         ///< the smallest robot scale
    bool stop = false;                                                ///< some robot must stop
    SeparationStatus status = SeparationStatus::kClear;
    SeparationReason reason = SeparationReason::kNone;  ///< of the worst pair
  };

  /// Validates the parameters and the robots (1 … kMaxRobots, each with at least one shape) once.
  static Result<SeparationMonitor> create(const SeparationParams& params, std::vector<MonitoredRobot> robots);
  static Status validate(const SeparationParams& params);

  /// One control period: see the header comment. Allocation-free.
  SeparationStatus step(const Input& in, Output& out) noexcept;

  /// The closest pair between robot r at q and one human, without the monitor's state (no speed, no latch): for
  /// measurements and for checking postures ahead on a path. `present` is false when the human is not valid;
  /// non-finite q or keypoints give distance NaN and a reason. Allocation-free.
  PairSeparation distance(int robot, const JointVector& q, const hal::TrackedHuman& human) const noexcept;

  /// Forget every stop latch (e.g. the monitor was not consulted for a while).
  void clear_stops() noexcept;
  /// Forget the latches and the human-speed history.
  void reset() noexcept;

  int num_robots() const noexcept { return int(robots_.size()); }
  int max_humans() const noexcept { return p_.max_humans; }
  const SeparationParams& params() const noexcept { return p_; }

 private:
  struct Shape {
    int link = -1;  ///< −1: tool frame
    int index = 0;
    Vec3 p0 = Vec3::Zero(), p1 = Vec3::Zero();
    double radius = 0.0;
  };
  struct Robot {
    robot::RobotModel model;
    std::vector<Shape> shapes;
  };
  struct TrackSample {
    double t = -1;
    std::array<Vec3, 5> p{};  // head, wrists, elbows
  };
  struct HumanTrack {
    std::array<TrackSample, 16> ring{};
    int count = 0;
    double speed = 0.0;
  };
  SeparationMonitor(const SeparationParams& p, std::vector<Robot> robots) : p_(p), robots_(std::move(robots)) {}
  void update_speed(int h, const hal::TrackedHuman& human) noexcept;

  SeparationParams p_;
  std::vector<Robot> robots_;
  std::array<HumanTrack, kMaxHumans> tracks_{};
  std::array<std::array<bool, kMaxHumans>, kMaxRobots> latched_{};
};

/// Whether every keypoint and the stamp of a track are finite.
bool finite(const hal::TrackedHuman& h) noexcept;

}  // namespace cellmate::safety
