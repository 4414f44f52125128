// cellmate/hal/cell_interface.hpp — what a cell's logic sees of the world and what it commands, nothing more.
//
// A cell (cellmate/cells) is a controller called at a fixed rate: `step(inputs, outputs)`. Its inputs are
// measurements as a real cell would have them — noisy, late, sometimes stale or NaN — and its outputs are
// robot and gripper commands. The simulator (cellmate/sim) fills the inputs from MuJoCo; a hardware driver
// (libfranka, Kortex, FRI) would fill the same structs. Neither side includes the other (ARCHITECTURE.md).
//
// Frames and units: world frame O (z up, floor z = 0), SI units, radians; wrenches are [f; m].
// Every measurement carries the simulated time it was taken at (`stamp_s`) and a `valid` flag that the
// producer clears for a missing reading; consumers must still check values (a fault can inject NaN).
//
// Not a certified safety function: what a cell does with these inputs serves design, simulation and
// validation, and an extra software layer beside — never instead of — a certified safety controller
// (ISO 13849 / IEC 62061).
#pragma once

#include <array>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "cellmate/core/types.hpp"

namespace cellmate::hal {

/// One robot's measured state (libfranka's RobotState, reduced to what the cells use).
struct RobotState {
  double stamp_s = -1.0;                     ///< s, when q/dq/tau_J were sampled; < 0: never
  bool joints_valid = false;                 ///< a reading arrived (it may still hold NaN under a fault)
  JointVector q = JointVector::Zero(0);      ///< rad (m for prismatic joints), measured
  JointVector dq = JointVector::Zero(0);     ///< rad/s (m/s), measured
  JointVector tau_J = JointVector::Zero(0);  ///< N·m (N), measured joint torques (actuator side)

  double wrench_stamp_s = -1.0;  ///< s
  bool wrench_valid = false;
  Vec6 O_F_ext = Vec6::Zero();  ///< N, N·m: estimated external wrench on the end effector, world frame, at the EE

  double ft_stamp_s = -1.0;  ///< s
  bool ft_valid = false;
  Vec6 S_F_ft = Vec6::Zero();  ///< N, N·m: wrist force/torque sensor reading in its own frame S

  double gripper_width_m = 0.0;  ///< current finger opening (0 without a gripper)
};

enum class CommandMode : std::uint8_t {
  kTorque,    ///< tau is applied (plus the robot's own friction, none in simulation)
  kPosition,  ///< q_d is tracked by the joint servos
};

/// One robot's command for the next control period.
struct RobotCommand {
  CommandMode mode = CommandMode::kTorque;
  JointVector tau = JointVector::Zero(0);  ///< N·m (N), kTorque
  JointVector q_d = JointVector::Zero(0);  ///< rad (m), kPosition
  double gripper_width_m = -1.0;           ///< target opening; < 0 leaves the gripper as it is
};

enum class ImageEncoding : std::uint8_t { kDepth32F, kMono8, kTemperature32F };

/// A camera frame, as a view into memory the producer owns until the next step.
struct ImageView {
  std::string_view sensor_id;
  ImageEncoding encoding = ImageEncoding::kMono8;
  double stamp_s = -1.0;  ///< s, when it was rendered; < 0: no frame yet
  bool valid = false;
  int width = 0, height = 0;
  const void* data = nullptr;             ///< row-major: float metres (0 = invalid), uint8 grey, or float °C
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< pixel intrinsics
  Iso3 O_T_C = Iso3::Identity();          ///< camera pose at the stamp, OpenCV optical frame (x right, y down, z fwd)
};

/// The co-worker as a tracking system reports them (keypoints in the world frame).
struct TrackedHuman {
  double stamp_s = -1.0;
  bool valid = false;
  Vec3 head = Vec3::Zero(), pelvis = Vec3::Zero();
  Vec3 shoulder[2] = {Vec3::Zero(), Vec3::Zero()};  ///< [left, right]
  Vec3 elbow[2] = {Vec3::Zero(), Vec3::Zero()};
  Vec3 wrist[2] = {Vec3::Zero(), Vec3::Zero()};
};

/// Everything a cell's step() reads. Sizes are fixed after the first call (no allocation per step).
struct CellInputs {
  double time_s = 0.0;    ///< simulated (or wall-clock) time of this step
  double period_s = 0.0;  ///< time since the previous step
  std::vector<RobotState> robots;
  std::vector<ImageView> images;
  TrackedHuman human;
};

/// A cell-level event the runner records (task state changes, safety reactions, fault reactions).
enum class EventKind : std::uint8_t { kTaskState, kSafety, kFaultReaction, kInfo };

/// "task_state", "safety", "fault_reaction", "info": the kind as summaries and logs spell it.
inline const char* to_string(EventKind k) noexcept {
  switch (k) {
    case EventKind::kTaskState:
      return "task_state";
    case EventKind::kSafety:
      return "safety";
    case EventKind::kFaultReaction:
      return "fault_reaction";
    case EventKind::kInfo:
      return "info";
  }
  return "info";
}

struct CellEvent {
  EventKind kind = EventKind::kInfo;
  std::array<char, 120> text{};  ///< NUL-terminated, one line
};

/// What a cell reports about one robot's control, for the episode log and the report (the world never reads
/// it). Unset parts are flagged, not zero-filled, so a plot can tell "not logged" from "zero".
struct RobotTelemetry {
  bool has_target = false;
  Iso3 O_T_EE_d = Iso3::Identity();  ///< desired end-effector pose, world frame
  /// The measured pose of the same end-effector point (the cell's own FK of the measured q, its TCP); without
  /// it the log's measured pose is the robot model's tool frame, which may be another point (e.g. the flange).
  bool has_ee = false;
  Iso3 O_T_EE = Iso3::Identity();
  bool has_impedance = false;
  Vec6 K_diag = Vec6::Zero();           ///< N/m, N·m/rad: diagonal of the Cartesian stiffness in world axes
  Vec6 D_diag = Vec6::Zero();           ///< N·s/m, N·m·s/rad: diagonal of the Cartesian damping in world axes
  double separation_m = kNaN;           ///< the cell's own measure of the human–robot separation (m)
  double protective_distance_m = kNaN;  ///< the separation below which it stops (m)
  double warning_distance_m = kNaN;     ///< the separation below which it slows down (m; SSM's νS)
  double speed_scale = kNaN;            ///< 0…1, the path speed factor it applies

  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
};

/// A 2-D occupancy grid a cell publishes (a view into the cell's own memory, valid until its next step).
/// Cell (r, c) covers [c·res, (c+1)·res) × [r·res, (r+1)·res) in the grid frame O_T_grid (z up); row 0 first.
struct GridView {
  const float* probability = nullptr;  ///< rows·cols occupancy probabilities 0…1 (NaN = unknown)
  int rows = 0, cols = 0;
  double resolution_m = 0.0;
  Iso3 O_T_grid = Iso3::Identity();
  std::uint64_t version = 0;  ///< bump it when the content changes; the logger writes one message per version
  double stamp_s = -1.0;
};

/// A report panel a cell publishes: one JSON object in the cell's own memory (write it with snprintf into a
/// fixed buffer: no allocation), logged once per version on /cellmate/panels and shown by the report at the
/// time it was published. Kinds the report draws (cellmate/io/report_web/src/report.js):
///   {"id": "...", "kind": "table", "title": "...", "columns": ["...", ...], "rows": [[...], ...]}
///   {"id": "...", "kind": "grid_overlay", "title": "...", "boxes": [{"x": m, "y": m, "w": m, "h": m,
///    "color": "#rrggbb", "dash": bool}], "arrows": [{"x": m, "y": m, "dx": m, "dy": m}]}  (grid frame, m)
///   {"id": "...", "kind": "scalars", "title": "...", "unit": "...", "values": {"name": number, ...}}: a sample of
///    time series; the report plots one chart per id (group "team"), a series per name (cellmate/io/report.cpp)
///   {"id": "...", "kind": "xy", "title": "...", "x_label": "...", "y_label": "...", "equal": bool,
///    "y_range": [lo, hi], "series": [{"name": "...", "style": "points" | "line" | "marks", "dash": bool,
///    "color": "#rrggbb", "labels": ["..."], "points": [[x, y], ...]}]}: a figure (e.g. a plan, seed 004 Fig. 6), shown
///    also before its time; `equal` keeps the axes' scales equal, `y_range` draws its bounds as dashed limits,
///    `labels` name the "marks"
struct PanelView {
  std::string_view json;      ///< empty: none
  std::uint64_t version = 0;  ///< bump it when the content changes
};

/// Everything a cell reports besides its commands.
struct CellTelemetry {
  std::vector<RobotTelemetry> robots;  ///< one per robot, sized by the runner
  GridView grid;                       ///< e.g. a box's content (seed 000); empty when rows = 0
  std::array<PanelView, 4> panels{};   ///< up to four independently versioned panels
};

/// Everything a cell's step() writes.
struct CellOutputs {
  std::vector<RobotCommand> commands;  ///< one per robot, sized by the runner
  std::string_view task_state;         ///< short label for progress displays and logs (static storage)
  CellTelemetry telemetry;             ///< optional: what the cell is doing, for logs and reports
  std::array<CellEvent, 8> events{};   ///< events of this step; the runner stamps and collects them
  int event_count = 0;

  /// Records an event (printf-style, truncated to one line); allocation-free, drops beyond 8 per step.
  [[gnu::format(printf, 3, 4)]] void emit(EventKind kind, const char* format, ...) noexcept {
    if (event_count >= int(events.size())) return;
    CellEvent& e = events[std::size_t(event_count++)];
    e.kind = kind;
    std::va_list args;
    va_start(args, format);
    std::vsnprintf(e.text.data(), e.text.size(), format, args);
    va_end(args);
  }
};

/// A cell's logic: called at its control rate by the runner (simulation) or a driver loop (hardware).
/// step() must not allocate, throw, lock or do I/O; bad inputs (NaN, stale) must give a safe command.
/// Image processing belongs in perceive(), which has no such rules.
class Cell {
 public:
  virtual ~Cell() = default;
  /// Called once before the first step with the inputs' final sizes.
  virtual void start(const CellInputs& inputs, CellOutputs& outputs) = 0;
  virtual void step(const CellInputs& inputs, CellOutputs& outputs) noexcept = 0;
  /// Perception, outside the real-time rules: called by the runner before step() whenever a camera image in
  /// `inputs` is new (its stamp changed since the last call). It may allocate (OpenCV does) and may take a few
  /// milliseconds; it must not block. What it finds reaches step() through the cell's own state. The simulator
  /// calls it synchronously (deterministic); a hardware driver runs it on a perception thread and must hand its
  /// results to step() through a lock-free double buffer. Default: nothing.
  virtual void perceive(const CellInputs& inputs, CellOutputs& outputs) { (void)inputs, (void)outputs; }
  /// Outcome metrics for the run's summary (name, value, unit), read once at the end.
  struct Metric {
    std::string name;
    double value = 0.0;
    std::string unit;
  };
  virtual std::vector<Metric> metrics() const = 0;
  /// Whether the task is finished (the runner may end the run early).
  virtual bool done() const noexcept { return false; }
  /// Why the cell could not do its job (e.g. "no frame from the box camera 'top_depth' ever arrived"), or nullptr
  /// while it can. Read at the end: a run with a failure is not "completed", and its summary gives the reason.
  virtual const char* failure() const noexcept { return nullptr; }
};

}  // namespace cellmate::hal
