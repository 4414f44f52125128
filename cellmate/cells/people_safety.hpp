// cellmate/cells/people_safety.hpp — seed 001's perceived people driving speed and separation monitoring, as one
// reusable per-cell component (issue 21 §1/§4): hal::CellInputs (depth + thermal frames, the robots' joint states)
// → PeoplePipeline (perception/people_pipeline.hpp) → PersonTracker (perception/person_tracker.hpp) → SsmMonitor
// (safety/ssm.hpp) → per robot the speed factor k and a Supervisor SsmSample (safety/supervisor.hpp).
//
// NOT a certified safety function (ISO 13849 / IEC 62061): a design, simulation and validation aid that runs beside —
// never instead of — a certified safety controller.
//
// ---- Contract ---------------------------------------------------------------------------------------------------
// create() validates the parameters and the robots and may allocate. perceive(in, truth) is the per-frame path (the
// cell's perceive(): called when an image is new); its first frames learn the background and build the pipeline
// (allocations there, once); after that it is noexcept in effect and makes no heap allocation (tested:
// tests/cells/test_people_safety.cpp). step(in, out) is the per-cycle path: noexcept, no allocation, no lock, no
// I/O. Two sources of people (PeopleSource):
//   perceived (default)  the detection pipeline on the bound depth cameras and the thermal camera;
//   oracle               the TrackedHuman skeleton of CellInputs (the simulator's truth + 1 cm noise): for tests.
// The safe answers (never a silent k = 1):
//   - before the background is learned, a bound camera never delivered, its newest frame older than
//     max_frame_age_s, the pipeline not valid (valid() false), a non-finite point: every k = 0 with a reason
//     (PeopleSafetyReason) — "someone may be anywhere";
//   - the oracle's skeleton not valid or older than max_frame_age_s: k = 0 (kOracleInvalid / kStaleFrame);
//   - the monitor's own reasons (SsmReason: stale cloud, bad joints, NaN) are passed through with k = 0.
//
// ---- Choices the seed leaves open -------------------------------------------------------------------------------
//  - The detector: P08's DT-CNN (L2144–2152) is simulated (SimulatedPersonDetector: P08 Table II's 11.85 % misses
//    and 2.47 % false positives, L2329) on the true box of the person, which the caller gives per frame
//    (FrameTruth::thermal_box_points: points on the true body, projected with box_of_points into the thermal
//    image). A real cell would run its detector there instead. No truth given (or detector = none): no detector
//    result (boxes_valid false) and every cluster that passes the thermal check is a person (people_pipeline.hpp).
//  - Coasting: a detector miss leaves the person's clusters "not in a box" and so not a person for that frame (12 %
//    of frames at P08's rate). A person does not vanish for one frame: while a confirmed track has no detection
//    (at most its tracker's max_missing_s, 0.5 s), its last points are kept, shifted by the track's velocity times
//    the time since they were seen (P08 gives no rule; the tracker's prediction is the natural one). The
//    monitor's cloud is then the people of this frame plus the coasting tracks' points (at most
//    kMaxPoints / kMaxPersonTracks = 2500 held per track: a larger person is held in part).
//  - The thermal frame and the other depth cameras' frames are the newest ones the inputs hold; each must be at most
//    max_frame_age_s older than the fused depth frame (and valid), else the frame set is stale and every k = 0
//    (kStaleCompanion): a frozen thermal camera would pair old temperatures with a new cloud, a frozen second depth
//    camera hide whoever stands in its part of the cell.
//  - p̂_H, ṗ̂_H for eqs. (13), (14) and the fuzzy α: P08 filters the closest point P_H itself (L2184); here the
//    tracker tracks cluster centroids (a steadier measurement than a closest point that jumps across the body),
//    and the estimate given to the monitor is this robot's previous P_H with the velocity of the confirmed track
//    whose centroid is nearest to it. No confirmed track: no estimate (the monitor's ISO v_H and α = 1).
//  - The oracle's points: the 11 keypoints and 5 cm samples along the segments between them (head–shoulders–
//    elbows–wrists, shoulders–pelvis) — the body's axis, not its surface: d is larger than the surface distance by
//    the limb's radius (5–15 cm). For tests, not for results.
//  - Temperatures: none are passed to the monitor (every point a body point, 37 °C): the pipeline has already
//    applied P08's thermal check to whole clusters (L2134).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "cellmate/core/result.hpp"
#include "cellmate/hal/cell_interface.hpp"
#include "cellmate/perception/people_fusion.hpp"
#include "cellmate/perception/people_pipeline.hpp"
#include "cellmate/perception/person_tracker.hpp"
#include "cellmate/robot/kinematics.hpp"
#include "cellmate/safety/ssm.hpp"
#include "cellmate/safety/supervisor.hpp"

namespace cellmate::cells {

enum class PeopleSource : std::uint8_t { kPerceived, kOracle };
const char* to_string(PeopleSource s) noexcept;

enum class PeopleSafetyReason : std::uint8_t {
  kNone,
  kLearningBackground,  ///< the background is not learned yet: k = 0
  kNoFrame,             ///< a bound camera never delivered (or not in the inputs): k = 0
  kStaleFrame,          ///< the newest depth frame (oracle: skeleton) is older than max_frame_age_s: k = 0
  kStaleCompanion,      ///< another bound camera's newest frame is missing or max_frame_age_s behind the fused one
  kPipelineInvalid,     ///< the pipeline made no statement about people: k = 0
  kOracleInvalid,       ///< the oracle skeleton is not valid or not finite: k = 0
  kPipelineError,       ///< the pipeline could not be built from the frames (wrong sizes, intrinsics): k = 0
  kMonitor,             ///< the monitor's own reason (RobotOutput::reason) gave k = 0
};
const char* to_string(PeopleSafetyReason r) noexcept;

struct PeopleSafetyParams {
  PeopleSource source = PeopleSource::kPerceived;
  std::vector<std::string> depth_sensors;  ///< ids of the depth cameras (1 … kPeopleMaxCameras); the first is fused
  std::string thermal_sensor;              ///< id of the thermal camera
  perception::PeopleParams people;         ///< the pipeline
  perception::PersonTrackerParams tracker;
  perception::SimulatedDetectorParams detector;
  bool simulated_detector = true;  ///< false: no detector (thermal check only)
  safety::SsmMonitorParams ssm;
  /// v_R of eq. (1) for every robot (its maximum speed, L2043): the constant S (ssm.adaptive false) and S_ISO;
  /// none: ‖ṗ_R‖, the closest point's current speed.
  std::optional<double> rated_speed_m_per_s;
  safety::SphereModelParams spheres;
  int background_frames = 10;     ///< depth frames per camera learned as background (the cell empty of people)
  double max_frame_age_s = 0.15;  ///< a newest frame older than this is stale: k = 0 (≥ the frame period + latency)
  double box_pad_px = 1.0;        ///< the true box's padding (simulated detector)
  bool coast = true;              ///< keep a confirmed track's last points while it has no detection
};
Status validate(const PeopleSafetyParams& p);

/// Per frame, what the evaluation (the simulator) knows: points on the true body for the simulated detector's box.
struct FrameTruth {
  std::span<const Vec3> thermal_box_points;  ///< world, m; empty: no person (or not known)
  bool known = false;                        ///< false: no truth at all (no simulated detector)
};

/// What the evaluation (the simulator) knows at a step — ground truth for metrics and for the simulated detector's
/// true box, never for control. The factory (app/cell_factory.cpp) hands it to the cells that watch people.
struct PeopleTruth {
  bool valid = false;
  double distance_m = 0.0;      ///< avatar capsules to robot link capsules
  Vec3 pelvis = Vec3::Zero();   ///< world
  std::array<Vec3, 20> body{};  ///< the skeleton's joints (box of the simulated detector)
  int body_count = 0;
  std::array<Vec3, 4> props{};  ///< where the objects that are not people are (e.g. a mannequin), world
  int prop_count = 0;
};
using PeopleTruthSource = std::function<bool(PeopleTruth&)>;

class PeopleSafety {
 public:
  static constexpr int kMaxPoints = 20000;  ///< monitor cloud capacity (people + coasting points)

  struct RobotResult {
    double k = 0.0;  ///< what to apply (0 with any reason other than kNone)
    PeopleSafetyReason reason = PeopleSafetyReason::kLearningBackground;
    safety::SsmMonitor::RobotOutput ssm;  ///< the monitor's answer (pair, S, νS, α) when it ran
    safety::SsmSample sample;             ///< for Supervisor::Input::ssm
  };
  struct Output {
    std::array<RobotResult, safety::kSsmMaxRobots> robots{};
    int people = 0;    ///< people of the last frame (plus coasting tracks)
    int coasting = 0;  ///< of them, held from a confirmed track without a detection
    double frame_stamp_s = -1.0;
  };

  /// `models`: the robots in CellInputs order (1 … kSsmMaxRobots), with their bases.
  static Result<PeopleSafety> create(const PeopleSafetyParams& p, std::vector<robot::RobotModel> models);

  /// Per frame (the cell's perceive()): when the bound depth camera has a new frame, runs the detector, the
  /// pipeline and the tracker (or learns the background). `truth` feeds the simulated detector.
  void perceive(const hal::CellInputs& in, const FrameTruth& truth);
  /// Per cycle: the monitor on the current cloud and the robots' joints.
  void step(const hal::CellInputs& in, Output& out) noexcept;

  const PeopleSafetyParams& params() const noexcept { return p_; }
  bool ready() const noexcept { return pipeline_.ready(); }
  const perception::PeoplePipeline& pipeline() const noexcept { return pipeline_; }
  const perception::PersonTracker& tracker() const noexcept { return *tracker_; }
  /// The people of the last frame (perceived source); empty for the oracle.
  std::span<const perception::Person> people() const noexcept { return pipeline_.people(); }
  /// The monitor's current cloud (people + coasting, or the oracle's points).
  std::span<const Vec3> cloud() const noexcept { return {cloud_.data(), std::size_t(n_cloud_)}; }
  long frames() const noexcept { return frames_; }

 private:
  explicit PeopleSafety(const PeopleSafetyParams& p) : p_(p) {}
  int find_image(const hal::CellInputs& in, const std::string& id) const noexcept;
  bool build_pipeline(const hal::CellInputs& in);
  void robot_spheres(const hal::CellInputs& in) noexcept;
  void oracle_cloud(const hal::TrackedHuman& h) noexcept;

  PeopleSafetyParams p_;
  std::vector<robot::RobotModel> models_;
  std::optional<safety::SsmMonitor> monitor_;
  std::vector<safety::WorldSpheres> world_;
  std::vector<robot::KinematicsData> kd_;
  std::vector<perception::BodySphere> body_;  ///< every robot's spheres (self-filter)
  perception::PeoplePipeline pipeline_;
  std::optional<perception::PersonTracker> tracker_;
  perception::SimulatedPersonDetector detector_;
  bool built_ = false, build_failed_ = false;
  int bg_frames_ = 0;
  double last_depth_stamp_ = -1.0, last_frame_stamp_ = -1.0;
  std::vector<perception::DepthSpan> spans_;
  std::array<perception::PersonBox, 4> boxes_{};
  std::vector<Vec3> centroids_;
  // Coasting: per tracker slot, the id and the last points of its person.
  struct Held {
    std::uint32_t id = 0;
    double stamp_s = 0.0;
    int n = 0;
    std::vector<Vec3> points;
  };
  std::vector<Held> held_;
  std::vector<Vec3> cloud_;
  int n_cloud_ = 0, n_people_ = 0, n_coasting_ = 0;
  bool pipeline_valid_ = false;
  bool companion_stale_ = false;  ///< the last frame set had a missing or stale thermal or second depth frame
  long frames_ = 0;
  std::array<safety::SsmMonitor::HumanEstimate, safety::kSsmMaxRobots> estimate_{};
  safety::SsmMonitor::Output ssm_out_;
};

}  // namespace cellmate::cells

namespace cellmate::cells {

/// A cell that computes SSM samples itself (with a PeopleSafety): SupervisedCell (app/supervised_cell.hpp) feeds
/// them to each robot's Supervisor::Input::ssm. Per cycle, noexcept.
class SsmSampleSource {
 public:
  virtual ~SsmSampleSource() = default;
  /// This step's sample for robot `robot` (false: none, e.g. a robot the cell does not watch).
  virtual bool ssm_sample(int robot, safety::SsmSample& out) const noexcept = 0;
};

}  // namespace cellmate::cells
