// cellmate/cells/box_filling.cpp — see box_filling.hpp.
#include "cellmate/cells/box_filling.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "cellmate/core/geometry.hpp"
#include "cellmate/perception/depth.hpp"
#include "cellmate/robot/kinematics.hpp"

namespace cellmate::cells {
namespace {

using Phase = BoxFillingCell::Phase;

int find_image(const hal::CellInputs& in, const std::string& id) {
  for (std::size_t i = 0; i < in.images.size(); ++i)
    if (in.images[i].sensor_id == id) return int(i);
  return -1;
}

double inner_length(const BoxFillingParams& p) { return p.box_length_m - 2 * p.box_wall_m; }
double inner_width(const BoxFillingParams& p) { return p.box_width_m - 2 * p.box_wall_m; }

}  // namespace

const char* BoxFillingCell::to_string(Phase p) noexcept {
  switch (p) {
    case Phase::kLocateConveyor:
      return "locate conveyor";
    case Phase::kApproachPick:
      return "approach pick";
    case Phase::kDescendPick:
      return "descend to the conveyor";
    case Phase::kGrasp:
      return "grasp";
    case Phase::kLift:
      return "lift";
    case Phase::kMoveToStart:
      return "move to start pose";
    case Phase::kDescendBox:
      return "descend into the box";
    case Phase::kRelieve:
      return "relieve preload";
    case Phase::kPlace:
      return "place (slide along u)";
    case Phase::kRelease:
      return "release";
    case Phase::kRetreat:
      return "retreat";
    case Phase::kBackOff:
      return "back off";
    case Phase::kYield:
      return "yield to the co-worker";
  }
  return "?";
}

Result<std::unique_ptr<BoxFillingCell>> BoxFillingCell::create(const robot::RobotModel& model,
                                                               const BoxFillingParams& p) {
  if (!(p.item_diameter_m > 0) || !(p.item_height_m > 0))
    return make_error(ErrorCode::kInvalidArgument, "box_filling: item size must be > 0");
  if (!(inner_length(p) > p.item_diameter_m) || !(inner_width(p) > p.item_diameter_m))
    return make_error(ErrorCode::kInvalidArgument, "box_filling: the box's inside is smaller than one item");
  if (Status st = control::CartesianImpedance::validate_params(p.impedance); !st) return st.error();
  perception::BoxDetectorParams bp;
  bp.length_m = p.box_length_m;
  bp.width_m = p.box_width_m;
  bp.height_m = p.box_height_m;
  bp.table_z_m = p.table_z_m;
  auto box = perception::BoxDetector::create(bp);
  if (!box) return box.error();
  perception::OccupancyGridSpec gs;
  gs.length_m = inner_length(p);
  gs.width_m = inner_width(p);
  gs.height_m = p.box_height_m - p.box_wall_m;
  gs.resolution_m = p.resolution_m;
  auto grid = perception::OccupancyGrid::create(gs);
  if (!grid) return grid.error();
  auto conv = perception::ConveyorLocalizer::create(p.conveyor);
  if (!conv) return conv.error();
  // The TCP is given from the flange (link n · tool()), and so is the payload: both are composed with the
  // model's own flange offset (the Panda's tool() is the flange, 0.107 m along z7).
  robot::Inertial payload = p.payload;
  payload.com = model.tool() * p.payload.com;
  payload.inertia = model.tool().linear() * p.payload.inertia * model.tool().linear().transpose();
  const robot::RobotModel m = model.with_tool(model.tool() * p.flange_T_tcp).with_payload(payload);
  return std::unique_ptr<BoxFillingCell>(new BoxFillingCell(m, p, std::move(*box), std::move(*grid), std::move(*conv)));
}

BoxFillingCell::BoxFillingCell(const robot::RobotModel& model, const BoxFillingParams& p, perception::BoxDetector box,
                               perception::OccupancyGrid grid, perception::ConveyorLocalizer conveyor)
    : model_(model),
      p_(p),
      controller_(model_, p.impedance),
      box_(std::move(box)),
      grid_(std::move(grid)),
      conveyor_(std::move(conveyor)) {}

void BoxFillingCell::start(const hal::CellInputs& in, hal::CellOutputs& out) {
  out.commands.resize(1);
  out.telemetry.robots.resize(1);
  depth_slot_ = find_image(in, p_.depth_sensor);
  grey_slot_ = find_image(in, p_.grey_sensor);
  const int n = model_.dof();
  hal::RobotCommand& c = out.commands[0];
  c.mode = hal::CommandMode::kTorque;
  c.tau = JointVector::Zero(n);
  c.gripper_width_m = p_.gripper_open_m;
  cin_.q = JointVector::Zero(n);
  cin_.dq = JointVector::Zero(n);
  if (!in.robots.empty() && in.robots[0].q.size() == n && in.robots[0].q.allFinite()) {
    cin_.q = in.robots[0].q;
    controller_.set_nullspace_reference(cin_.q);
  }
  hold_pose_ = robot::tool_pose(model_, cin_.q);
  ref_.pose = hold_pose_;
  ref_.twist.setZero();
  cout_.tau = JointVector::Zero(n);
  // Sizes buffers of the controller and planner outside step().
  controller_.step(cin_, cout_);
  controller_.reset();
  enter(Phase::kLocateConveyor, in.time_s);
  out.task_state = task_label();
}

const char* BoxFillingCell::task_label() const noexcept {
  // The three FSM states of seed 000 §3.5 (the report shades them like Fig. 9), and the holds beside them.
  if (done_) return "done: box full";
  if (paused_) return "paused";
  if (holding_full_) return "holding: box full";
  switch (phase_) {
    case Phase::kLocateConveyor:
    case Phase::kApproachPick:
    case Phase::kDescendPick:
    case Phase::kGrasp:
    case Phase::kLift:
      return "pick from conveyor";
    case Phase::kMoveToStart:
    case Phase::kDescendBox:
      return "move to start pose";
    case Phase::kRelieve:
    case Phase::kPlace:
    case Phase::kRelease:
      return "place";
    case Phase::kRetreat:
    case Phase::kBackOff:
      return "retreat";
    case Phase::kYield:
      return "yield to the co-worker";
  }
  return "?";
}

void BoxFillingCell::enter(Phase ph, double t) noexcept {
  phase_ = ph;
  phase_t0_ = t;
}

bool BoxFillingCell::start_p2p(const Iso3& to) noexcept {
  return bool(planner_.point_to_point(ref_.pose, to, tau_, p_.limits));
}

bool BoxFillingCell::start_contact(const Vec3& direction, double force_N, planning::ThresholdMode mode,
                                   double travel_m) noexcept {
  planning::ContactMotionParams cp;
  cp.direction = direction;
  cp.speed_m_per_s = p_.contact_speed_m_per_s;
  cp.force_threshold_N = force_N;
  cp.mode = mode;
  cp.max_travel_m = travel_m;
  cp.timeout_s = travel_m / p_.contact_speed_m_per_s + 5.0;
  return bool(planner_.contact(ref_.pose, bias_, tau_, cp));
}

void BoxFillingCell::perceive(const hal::CellInputs& in, hal::CellOutputs& out) {
  if (depth_slot_ >= 0) {
    const hal::ImageView& v = in.images[std::size_t(depth_slot_)];
    if (v.valid && v.stamp_s != depth_stamp_) {
      depth_stamp_ = v.stamp_s;
      const perception::PinholeCamera cam = perception::camera_from_view(v);
      world_T_camera_ = v.O_T_C;
      const perception::BoxDetection& det = box_.detect(perception::depth_span(v), cam);
      const bool was_found = box_found_;
      box_found_ = det.pose_valid;
      box_static_ = det.found;
      if (box_found_) {
        // Σ_B of the detector (bottom centre on the table) → the grid frame (inner bottom corner).
        world_T_grid_ =
            det.world_T_box * Eigen::Translation3d(-0.5 * inner_length(p_), -0.5 * inner_width(p_), p_.box_wall_m);
        if (box_static_) {
          perception::DepthFrameView f;
          f.depth =
              std::span<const float>(static_cast<const float*>(v.data), std::size_t(v.width) * std::size_t(v.height));
          f.width = v.width, f.height = v.height;
          f.fx = v.fx, f.fy = v.fy, f.cx = v.cx, f.cy = v.cy;
          f.world_T_camera = v.O_T_C;
          f.world_T_box = world_T_grid_;
          if (grid_.update(f) == perception::OccupancyUpdateResult::kOk) ++grid_frames_;
          // The grid's own non-static flag (cells that changed their mind recently) is not a pause reason: with
          // depth noise, cells on an item's edge flicker for good (measured: a pause that never cleared). Points
          // above the rim (the box detector's kOccluded) are the reason, as in seed 000 §3.5.
        }
      }
      // Is an item waiting at the grasp point? The depth there must show an item top (grasp point + h/2),
      // for 30 consecutive frames (1 s at 30 Hz: an item still riding in has reached the end stop by then).
      if (grasp_found_) {
        double u = 0, vv = 0;
        bool present = false;
        if (cam.project(world_T_grasp_.translation(), u, vv)) {
          const float z = perception::window_median_depth(perception::depth_span(v), int(u), int(vv), 2);
          if (perception::valid_depth(z)) {
            const Vec3 pw = cam.world_point_of_pixel(int(u), int(vv), z);
            present = pw.z() > world_T_grasp_.translation().z() + 0.5 * p_.item_height_m - 0.01;
          }
        }
        item_frames_ = present ? item_frames_ + 1 : 0;
      }
      (void)was_found;
      box_seen_ = box_seen_ || box_found_;
      // The log says "lost" only after the box stayed lost for box_event_debounce_s (the arm above the box
      // hides it every cycle), and "found" again only after a "lost".
      if (box_found_) {
        box_lost_since_ = -1;
        if (!box_reported_) out.emit(hal::EventKind::kInfo, "box found (%s)", det.reason), box_reported_ = true;
      } else {
        if (box_lost_since_ < 0) box_lost_since_ = v.stamp_s;
        if (box_reported_ && v.stamp_s - box_lost_since_ >= p_.box_event_debounce_s) {
          out.emit(hal::EventKind::kInfo, "box lost for %.1f s (%s)", v.stamp_s - box_lost_since_, det.reason);
          box_reported_ = false;
        }
      }
      if (grid_frames_ % 15 == 1) {  // the grid on the log at 2 Hz
        hal::GridView& g = out.telemetry.grid;
        g.probability = grid_.probabilities().data();
        g.rows = grid_.rows(), g.cols = grid_.cols();
        g.resolution_m = grid_.resolution_m();
        g.O_T_grid = world_T_grid_;
        g.stamp_s = v.stamp_s;
        g.version = ++grid_version_;
      }
    }
  }
  if (grey_slot_ >= 0 && (phase_ == Phase::kLocateConveyor)) {
    const hal::ImageView& v = in.images[std::size_t(grey_slot_)];
    if (v.valid && v.stamp_s != grey_stamp_) {
      grey_stamp_ = v.stamp_s;
      const perception::ConveyorDetection& det =
          conveyor_.detect(perception::grey_span(v), perception::camera_from_view(v));
      // A grasp whose tool z does not point down is a flipped marker pose (the planar-target ambiguity of PnP
      // at a grazing view; measured once in simulation: fingers along (−0.09, −0.59, 0.80)): ignore the frame.
      const bool plausible = det.found && det.world_T_grasp.linear()(2, 2) < -0.95;
      // The conveyor does not move by itself: lock the pick pose once `marker_lock_frames` detections agree
      // (averaged), then ignore outliers — the arm hiding part of the marker gave poses 3–5 cm low (measured:
      // descents into the end stop at 280–690 N). A new pose is taken only when as many detections agree on it.
      if (plausible) {
        const Vec3 p = det.world_T_grasp.translation();
        const Vec3 ref = (marker_locked_ ? world_T_grasp_ : marker_candidate_).translation();
        const bool agrees = (p - ref).norm() <= p_.marker_tolerance_m;
        if (!marker_locked_) {
          if (marker_agree_ > 0 && agrees) {
            ++marker_agree_;
            marker_candidate_.translation() += (p - ref) / double(marker_agree_);
          } else {
            marker_agree_ = 1;
            marker_candidate_ = det.world_T_grasp;
          }
          if (marker_agree_ >= p_.marker_lock_frames) {
            marker_locked_ = true;
            world_T_grasp_ = marker_candidate_;
            marker_outliers_ = 0;
          }
        } else if (agrees) {
          marker_outliers_ = 0;
        } else {
          const bool same_outlier =
              marker_outliers_ > 0 && (p - marker_candidate_.translation()).norm() <= p_.marker_tolerance_m;
          if (!same_outlier) marker_candidate_ = det.world_T_grasp;
          marker_outliers_ = same_outlier ? marker_outliers_ + 1 : 1;
          if (marker_outliers_ >= p_.marker_lock_frames) {
            out.emit(hal::EventKind::kInfo, "conveyor marker moved by %.0f mm: new pick pose",
                     1e3 * (marker_candidate_.translation() - world_T_grasp_.translation()).norm());
            world_T_grasp_ = marker_candidate_;
            marker_outliers_ = 0;
          }
        }
      }
      grasp_found_ = marker_locked_;
      if (plausible && marker_locked_) grasp_stamp_ = v.stamp_s;
    }
  }
}

bool BoxFillingCell::plan_place(double t, hal::CellOutputs& out, bool move) noexcept {
  placing::PlacingInput pin;
  pin.grid = {grid_.rows(), grid_.cols(), grid_.resolution_m(), grid_.probabilities()};
  pin.item_diameter_m = p_.item_diameter_m;
  const placing::PlacingResult r = placing::compute_placing(pin, placing_);
  if (r == placing::PlacingResult::kNoFreeSubgrid) {
    if (!holding_full_)
      out.emit(hal::EventKind::kInfo, "no free subgrid for a %.0f mm item: holding", 1e3 * p_.item_diameter_m);
    holding_full_ = true;
    if (full_since_ < 0) full_since_ = t;
    return false;
  }
  if (r != placing::PlacingResult::kOk) return false;
  holding_full_ = false;
  full_since_ = -1;
  // Eq. (10): T_I^R = T_C^R · T_B^C · T_I^B — the item's start pose in the robot's base frame, from the
  // camera's calibration (T_C^R), the box detection (T_B^C) and Alg. 1's start (T_I^B, grid frame B).
  const Iso3 R_T_C = model_.base().inverse() * world_T_camera_;
  const Iso3 C_T_B = world_T_camera_.inverse() * world_T_grid_;
  Iso3 B_T_I = Iso3::Identity();
  B_T_I.translation() = Vec3(placing_.start.x(), placing_.start.y(), 0.0);
  const Iso3 R_T_I = R_T_C * C_T_B * B_T_I;
  const Vec3 start_world = model_.base() * R_T_I.translation();
  const Vec3 u_grid(placing_.u_hat.x(), placing_.u_hat.y(), 0.0);
  u_world_ = world_T_grid_.linear() * u_grid;
  place_travel_ = (placing_.goal - placing_.start).norm() + 0.5 * p_.item_diameter_m;
  Iso3 above = ref_.pose;
  above.translation() = start_world + Vec3(0, 0, p_.box_height_m + p_.approach_height_m);
  if (!move) return true;
  publish_overlay(t);
  out.emit(hal::EventKind::kInfo, "place: goal (%.3f, %.3f) start (%.3f, %.3f) u (%.2f, %.2f)%s", placing_.goal.x(),
           placing_.goal.y(), placing_.start.x(), placing_.start.y(), placing_.u_hat.x(), placing_.u_hat.y(),
           placing_.peg_in_hole ? " peg-in-hole" : "");
  return start_p2p(above);
}

void BoxFillingCell::publish_overlay(double t) noexcept {
  const double D = placing_.subgrid_cells * grid_.resolution_m();
  const double gx = placing_.goal_col * grid_.resolution_m(), gy = placing_.goal_row * grid_.resolution_m();
  const double sx = placing_.start_col * grid_.resolution_m(), sy = placing_.start_row * grid_.resolution_m();
  // Seed 000 Fig. 9: goal green, start red dashed, û as an arrow.
  std::snprintf(overlay_.data(), overlay_.size(),
                "{\"id\":\"placing\",\"kind\":\"grid_overlay\",\"title\":\"Alg. 1 at t = %.1f s (goal green, start "
                "red dashed)\",\"boxes\":[{\"x\":%.4f,\"y\":%.4f,\"w\":%.4f,\"h\":%.4f,\"color\":\"#2e7d32\"},"
                "{\"x\":%.4f,\"y\":%.4f,\"w\":%.4f,\"h\":%.4f,\"color\":\"#c62828\",\"dash\":true}],"
                "\"arrows\":[{\"x\":%.4f,\"y\":%.4f,\"dx\":%.4f,\"dy\":%.4f}]}",
                t, gx, gy, D, D, sx, sy, D, D, placing_.start.x(), placing_.start.y(),
                placing_.goal.x() - placing_.start.x(), placing_.goal.y() - placing_.start.y());
  ++overlay_version_;
}

void BoxFillingCell::separation(const hal::CellInputs& in, hal::CellOutputs& out) noexcept {
  const hal::TrackedHuman& h = in.human;
  if (!p_.separation_monitoring || !h.valid || !cin_.valid) {
    separation_m_ = 1e9;
    speed_scale_ = 1.0;
    if (ssm_stopped_) out.emit(hal::EventKind::kSafety, "separation: no co-worker tracked; resuming");
    ssm_stopped_ = false;
    return;
  }
  // v_h from the tracker frames (a new frame when the stamp changes).
  if (track_count_ == 0 || h.stamp_s != track_[std::size_t((track_count_ - 1) % int(track_.size()))].t) {
    TrackSample& ts = track_[std::size_t(track_count_ % int(track_.size()))];
    ts.t = h.stamp_s;
    ts.p = {h.head, h.wrist[0], h.wrist[1], h.elbow[0], h.elbow[1]};
    ++track_count_;
    const int w = std::clamp(p_.speed_window, 1, int(track_.size()) - 1);
    if (track_count_ > w) {
      const TrackSample& old = track_[std::size_t((track_count_ - 1 - w) % int(track_.size()))];
      double v = 0;
      if (ts.t > old.t)
        for (std::size_t i = 0; i < ts.p.size(); ++i) v = std::max(v, (ts.p[i] - old.p[i]).norm() / (ts.t - old.t));
      human_speed_ = std::min(v, 3.0);
    }
  }
  const double v_h = std::max(human_speed_, p_.human_speed_floor_m_per_s);
  // kin_ holds this step's FK of the measured q (step() computes it once for this and the telemetry).
  // The co-worker as capsules around the tracked points (radii of an adult's limbs, seed-independent):
  // upper arms, forearms with the hand (the wrist point + 8 cm along the forearm), torso, head.
  struct Capsule {
    Vec3 a, b;
    double r;
  };
  std::array<Capsule, 6> body;
  for (int s = 0; s < 2; ++s) {
    const Vec3 fore = h.wrist[s] - h.elbow[s];
    const Vec3 hand = fore.norm() > 1e-6 ? Vec3(h.wrist[s] + 0.08 * fore.normalized()) : h.wrist[s];
    body[std::size_t(2 * s)] = {h.shoulder[s], h.elbow[s], 0.06};
    body[std::size_t(2 * s + 1)] = {h.elbow[s], hand, 0.05};
  }
  body[4] = {h.pelvis, 0.5 * (h.shoulder[0] + h.shoulder[1]), 0.15};
  body[5] = {h.head, h.head, 0.12};
  double d = 1e9;
  for (int k = 1; k < model_.num_links(); ++k)
    for (const robot::CollisionShape& c : model_.link(k).collision) {
      const Iso3& T = kin_.world_T_link[std::size_t(k)];
      const Vec3 a = T * c.p0, b = T * c.p1;
      for (const Capsule& q : body) d = std::min(d, capsule_distance(a, b, c.radius, q.a, q.b, q.r));
    }
  const Vec3 tcp = kin_.world_T_tool.translation();  // the gripper and what it holds: a 6 cm sphere
  for (const Capsule& q : body) d = std::min(d, capsule_distance(tcp, tcp, 0.06, q.a, q.b, q.r));
  const double v_r = ref_.twist.head<3>().norm();
  protective_m_ = v_h * (p_.reaction_time_s + p_.stopping_time_s) + v_r * p_.reaction_time_s +
                  0.5 * v_r * p_.stopping_time_s + p_.tracking_error_m + p_.robot_error_m;
  separation_m_ = d;
  min_separation_ = std::min(min_separation_, d);
  const bool stop = ssm_stopped_ ? d < protective_m_ + p_.resume_margin_m : d < protective_m_;
  if (stop && !ssm_stopped_ && phase_ != Phase::kYield) {
    ++ssm_stops_;
    out.emit(hal::EventKind::kSafety,
             "separation %.2f m < protective distance %.2f m (co-worker at %.2f m/s) in '%s': stop", d, protective_m_,
             v_h, to_string(phase_));
  } else if ((!stop || phase_ == Phase::kYield) && ssm_stopped_) {
    out.emit(hal::EventKind::kSafety, "separation %.2f m: resuming '%s'", d, to_string(phase_));
  }
  // Yielding moves the arm out of the box, away from the co-worker's hand: stopping it there would leave the arm
  // in the way (measured: 28 s stopped beside the hand, then the scripted co-worker pushed through it).
  const bool moving_away = phase_ == Phase::kYield;
  ssm_stopped_ = stop && !moving_away;
  speed_scale_ = ssm_stopped_ ? 0.0 : moving_away ? 1.0 : std::clamp((d - protective_m_) / p_.slow_band_m, 0.0, 1.0);
  if (ssm_stopped_) ssm_stopped_time_ += cin_.dt;
}

void BoxFillingCell::step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept {
  const double t = in.time_s;
  hal::RobotCommand& cmd = out.commands[0];
  const hal::RobotState& st = in.robots[0];

  // Inputs of the controller; a bad joint reading makes it hold (its own reason).
  const bool joints_ok = st.joints_valid && st.q.size() == model_.dof() && t - st.stamp_s <= 0.005;
  cin_.valid = joints_ok;
  if (st.q.size() == model_.dof()) cin_.q = st.q, cin_.dq = st.dq;
  cin_.dt = in.period_s > 0 ? in.period_s : 1e-3;
  const bool wrench_ok = st.wrench_valid && st.O_F_ext.allFinite() && t - st.wrench_stamp_s <= 0.02;
  const Vec6 wrench = wrench_ok ? st.O_F_ext : bias_;
  const double force = (wrench.head<3>() - bias_.head<3>()).norm();
  // Seed 000's contact force: measured in the phases where the robot makes contact on purpose (touching the belt
  // or the box floor, sliding); the largest force at any time (a co-worker pushing the arm, collisions) apart.
  const double f_now = wrench_ok ? (wrench.head<3>() - bias_.head<3>()).norm() : 0.0;
  if (phase_ == Phase::kDescendPick || phase_ == Phase::kDescendBox || phase_ == Phase::kRelieve ||
      phase_ == Phase::kPlace)
    max_force_ = std::max(max_force_, f_now);
  max_force_any_ = std::max(max_force_any_, wrench_ok ? wrench.head<3>().norm() : 0.0);

  // Pauses (seed 000 §3.5): non-static box content or no box; stale camera.
  const bool depth_stale = depth_slot_ < 0 || depth_stamp_ < 0 || t - depth_stamp_ > p_.stale_pause_s;
  const char* why = !wrench_ok     ? "external wrench stale or invalid"
                    : depth_stale  ? "camera frames stale"
                    : !box_found_  ? "box not found"
                    : !box_static_ ? "co-worker in the box (non-static scene)"
                                   : nullptr;
  // The box and its grid are requested when the item is lifted (seed 000 §3.5: "Move to start pose" asks the
  // Box and items detection; §5: "the box pose is computed at the beginning of every iteration"): the robot
  // waits there while the view is not static. Once it moves into the box it occludes the box itself, so later
  // losses of the detection are expected and ignored. A stale wrench pauses any motion.
  const bool waiting_for_box = phase_ == Phase::kLift && planning::ended(planner_.outcome()) && carrying_;
  // While the robot is in the box it hides the box from the camera; the co-worker's hands then come from the
  // skeleton tracker: a wrist at the box (footprint + hand_margin_m, up to 40 cm above the rim). Then the robot yields:
  // it leaves the box (up and towards its base) instead of stopping in the co-worker's way, and goes back in
  // only after the hands have been away for yield_clear_s. It does not enter the box while a hand is there.
  bool hand_in_box = false;
  if (in.human.valid && box_seen_)  // the box's last pose: the arm in it hides it from the camera
    for (const Vec3& w : in.human.wrist) {
      const Vec3 local = world_T_grid_.inverse() * w;
      const double m = p_.hand_margin_m;
      hand_in_box = hand_in_box || (local.x() > -m && local.x() < inner_length(p_) + m && local.y() > -m &&
                                    local.y() < inner_width(p_) + m && local.z() < p_.box_height_m + 0.40);
    }
  if (hand_in_box)
    hand_clear_since_ = -1;
  else if (hand_clear_since_ < 0)
    hand_clear_since_ = t;
  const bool hand_clear = !hand_in_box && hand_clear_since_ >= 0 && t - hand_clear_since_ >= p_.yield_clear_s;
  const bool in_box = phase_ == Phase::kMoveToStart || phase_ == Phase::kDescendBox || phase_ == Phase::kRelieve ||
                      phase_ == Phase::kPlace;
  if (in_box && hand_in_box && !paused_) {
    ++yields_;
    out.emit(hal::EventKind::kSafety, "co-worker's hand at the box in '%s': yielding", to_string(phase_));
    const Vec3 centre = world_T_grid_ * Vec3(0.5 * inner_length(p_), 0.5 * inner_width(p_), 0.0);
    Vec3 away = model_.base().translation() - centre;
    away.z() = 0;
    away = away.norm() > 1e-6 ? Vec3(away.normalized()) : Vec3::Zero();
    Iso3 wait = ref_.pose;
    wait.translation() = centre + 0.25 * away;
    wait.translation().z() = centre.z() + p_.box_height_m + p_.approach_height_m + 0.15;
    planner_.abort();
    start_p2p(wait);
    enter(Phase::kYield, t);
  }
  const bool pause = why && (waiting_for_box || !wrench_ok);
  if (pause && !paused_) {
    paused_ = true;
    pause_reason_ = why;
    ++pauses_;
    hold_pose_ = ref_.pose;
    planner_.abort();
    out.emit(hal::EventKind::kSafety, "pause in '%s': %s", to_string(phase_), why);
  } else if (!pause && paused_) {
    paused_ = false;
    out.emit(hal::EventKind::kSafety, "resume '%s' (%s cleared)", to_string(phase_), pause_reason_);
    // The interrupted motion is not continued (the box content may have changed): carrying → up out of the box
    // and plan again (kLift ends in Alg. 1 on the current grid); empty-handed at the box → retreat; at the
    // conveyor → locate again.
    Iso3 up = ref_.pose;
    if (carrying_) {
      up.translation().z() =
          std::max(up.translation().z(), world_T_grid_.translation().z() + p_.box_height_m + p_.approach_height_m);
      start_p2p(up);
      enter(Phase::kLift, t);
    } else if (phase_ == Phase::kRelease || phase_ == Phase::kRetreat || phase_ == Phase::kPlace) {
      up.translation().z() += p_.box_height_m + p_.approach_height_m;
      start_p2p(up);
      enter(Phase::kRetreat, t);
    } else {
      enter(Phase::kLocateConveyor, t);
    }
  }
  if (paused_) paused_time_ += cin_.dt;

  // Abort on a force far above any expected contact: back off upwards and redo the phase.
  const bool contact_phase = phase_ == Phase::kDescendPick || phase_ == Phase::kDescendBox || phase_ == Phase::kPlace;
  if (!paused_ && wrench_ok && contact_phase && force > p_.abort_force_N) {
    ++aborts_;
    out.emit(hal::EventKind::kSafety, "contact %.1f N in '%s' (limit %.0f N): backing off", force, to_string(phase_),
             p_.abort_force_N);
    resume_ = carrying_ ? Phase::kMoveToStart : Phase::kLocateConveyor;
    Iso3 up = ref_.pose;
    up.translation().z() += 0.05;
    start_p2p(up);
    enter(Phase::kBackOff, t);
  }

  // Speed and separation: the planner runs on its own clock, slowed or stopped by the separation to the
  // co-worker (a stop keeps the path: it resumes where it stopped).
  if (cin_.valid) robot::forward_kinematics(model_, cin_.q, kin_);  // once per step: separation and telemetry
  separation(in, out);
  planning::MotionReference r;
  if (!paused_) {
    tau_ += speed_scale_ * cin_.dt;
    planner_.step(tau_, wrench, r);
    if (planner_.primitive() != planning::TrajectoryPlanner::Primitive::kNone) ref_ = r, ref_.twist *= speed_scale_;
  }
  const bool ended = planning::ended(planner_.outcome());
  const double width = st.gripper_width_m;

  if (!paused_) switch (phase_) {
      case Phase::kLocateConveyor:
        if (holding_full_) {  // box full: do not pick what cannot be placed; look again on every frame
          if (box_static_ && grid_frames_ > 5) plan_place(t, out, false);
          if (holding_full_) break;
        }
        if (grasp_found_ && item_frames_ >= 30) {
          out.emit(hal::EventKind::kInfo,
                   "conveyor marker: grasp at (%.3f, %.3f, %.3f), fingers along (%.2f, %.2f, %.2f)",
                   world_T_grasp_.translation().x(), world_T_grasp_.translation().y(), world_T_grasp_.translation().z(),
                   world_T_grasp_.linear()(0, 1), world_T_grasp_.linear()(1, 1), world_T_grasp_.linear()(2, 1));
          Iso3 above = world_T_grasp_;
          above.translation().z() += p_.approach_height_m;
          cmd.gripper_width_m = p_.gripper_open_m;
          if (start_p2p(above)) enter(Phase::kApproachPick, t), cycle_start_ = t;
        }
        break;
      case Phase::kApproachPick:
        if (ended) {
          bias_ = wrench;  // seed 000 §5: thresholds are added to the bias sensed at the motion's start
          if (start_contact(-Vec3::UnitZ(), p_.contact_force_z_N, planning::ThresholdMode::kAlongDirection,
                            p_.approach_height_m + 0.05))
            enter(Phase::kDescendPick, t);
        }
        break;
      case Phase::kDescendPick:
        if (ended) {
          // Off the (moving) belt before closing: pads pressed on it would be dragged along.
          Iso3 up = ref_.pose;
          up.translation().z() += p_.preload_relief_m + 0.002;
          start_p2p(up);
          closing_ = false;
          enter(Phase::kGrasp, t);
        }
        break;
      case Phase::kGrasp:
        if (!closing_) {
          if (ended) {
            cmd.gripper_width_m = 0.0;  // close; each finger stops on the item
            closing_ = true;
            phase_t0_ = t;
          }
        } else if (t - phase_t0_ >= p_.grasp_settle_s) {
          Iso3 above = ref_.pose;
          above.translation().z() += p_.approach_height_m;
          if (width < p_.grasp_min_width_m) {  // closed on nothing: an empty conveyor spot
            ++empty_grasps_;
            out.emit(hal::EventKind::kFaultReaction, "grasp closed to %.1f mm: no item; retrying", 1e3 * width);
            cmd.gripper_width_m = p_.gripper_open_m;
            start_p2p(above);
            resume_ = Phase::kLocateConveyor;
            enter(Phase::kBackOff, t);
          } else {
            carrying_ = true;
            start_p2p(above);
            enter(Phase::kLift, t);
          }
        }
        break;
      case Phase::kLift:
        if (ended) {
          if (box_found_ && box_static_ && grid_frames_ > 5 && !hand_in_box && plan_place(t, out, true))
            enter(Phase::kMoveToStart, t);
        }
        break;
      case Phase::kYield:
        if (ended && hand_clear) {
          out.emit(hal::EventKind::kSafety, "co-worker's hands away from the box: resuming");
          if (carrying_) {
            start_p2p(ref_.pose);  // kLift ends at once and plans again on the current grid
            enter(Phase::kLift, t);
          } else {
            enter(Phase::kLocateConveyor, t);
          }
        }
        break;
      case Phase::kMoveToStart:
        if (ended) {
          bias_ = wrench;
          if (start_contact(-Vec3::UnitZ(), p_.contact_force_z_N, planning::ThresholdMode::kAlongDirection,
                            p_.box_height_m + p_.approach_height_m + 0.03))
            enter(Phase::kDescendBox, t);
        }
        break;
      case Phase::kDescendBox:
        if (ended) {
          if (placing_.peg_in_hole) {
            cmd.gripper_width_m = p_.gripper_open_m;
            enter(Phase::kRelease, t);
          } else {
            Iso3 up = ref_.pose;
            up.translation().z() += p_.preload_relief_m;
            start_p2p(up);
            enter(Phase::kRelieve, t);
          }
        }
        break;
      case Phase::kRelieve:
        if (ended) {
          bias_ = wrench;
          if (start_contact(u_world_, p_.place_force_N, planning::ThresholdMode::kPerAxis, place_travel_))
            enter(Phase::kPlace, t);
        }
        break;
      case Phase::kPlace:
        if (ended) {
          cmd.gripper_width_m = p_.gripper_open_m;
          enter(Phase::kRelease, t);
        }
        break;
      case Phase::kRelease:
        if (t - phase_t0_ >= p_.release_s) {
          carrying_ = false;
          ++placed_;
          const double cycle = t - cycle_start_;
          cycle_sum_ += cycle;
          cycle_max_ = std::max(cycle_max_, cycle);
          if (placed_ <= int(cycles_.size())) cycles_[std::size_t(placed_ - 1)] = cycle;
          out.emit(hal::EventKind::kTaskState, "item %d placed, cycle %.1f s", placed_, cycle);
          Iso3 up = ref_.pose;
          up.translation().z() += p_.box_height_m + p_.approach_height_m;
          start_p2p(up);
          enter(Phase::kRetreat, t);
        }
        break;
      case Phase::kRetreat:
        if (ended) enter(Phase::kLocateConveyor, t);
        break;
      case Phase::kBackOff:
        if (ended) {
          if (++retries_ > p_.max_retries) {
            ++failed_;
            retries_ = 0;
            out.emit(hal::EventKind::kFaultReaction, "giving up this item after %d retries", p_.max_retries);
          }
          enter(resume_ == Phase::kMoveToStart && carrying_ ? Phase::kLift : Phase::kLocateConveyor, t);
          if (phase_ == Phase::kLift) start_p2p(ref_.pose);
        }
        break;
    }

  // Slip: carrying and the fingers close past the item → it fell out (seed issue: detect and re-pick).
  const bool narrow = carrying_ &&
                      (phase_ == Phase::kLift || phase_ == Phase::kMoveToStart || phase_ == Phase::kDescendBox ||
                       phase_ == Phase::kYield) &&
                      width < p_.grasp_min_width_m;
  narrow_since_ = narrow ? (narrow_since_ < 0 ? t : narrow_since_) : -1;
  if (narrow && t - narrow_since_ >= p_.slip_debounce_s) {
    narrow_since_ = -1;
    ++slips_;
    ++failed_;
    carrying_ = false;
    out.emit(hal::EventKind::kFaultReaction, "item slipped out of the gripper (width %.1f mm): re-picking",
             1e3 * width);
    cmd.gripper_width_m = p_.gripper_open_m;
    Iso3 up = ref_.pose;
    up.translation().z() += 0.05;
    start_p2p(up);
    resume_ = Phase::kLocateConveyor;
    enter(Phase::kBackOff, t);
  }

  if (holding_full_) full_time_ += cin_.dt;
  if (holding_full_ && full_since_ >= 0 && t - full_since_ > 10.0 && !carrying_) done_ = true;

  // Control: the adaptive impedance along û in "Place" only (seed 000 §3.5), isotropic elsewhere.
  cin_.desired_pose = paused_ ? hold_pose_ : ref_.pose;
  cin_.desired_twist = paused_ ? Vec6::Zero() : ref_.twist;
  cin_.mode = p_.adaptive_impedance ? control::ImpedanceMode::kAdaptive : control::ImpedanceMode::kStiff;
  cin_.motion_vector.reset();
  if (phase_ == Phase::kPlace && !paused_ && ref_.motion_vector) cin_.motion_vector = ref_.motion_vector;
  controller_.step(cin_, cout_);
  cmd.mode = hal::CommandMode::kTorque;
  cmd.tau = cout_.tau;

  hal::RobotTelemetry& tm = out.telemetry.robots[0];
  tm.has_target = true;
  tm.O_T_EE_d = cin_.desired_pose;
  tm.has_ee = cin_.valid;
  if (cin_.valid) tm.O_T_EE = kin_.world_T_tool;  // the TCP, as the desired pose
  tm.has_impedance = true;
  tm.separation_m = separation_m_ < 1e8 ? separation_m_ : hal::RobotTelemetry::kNaN;
  tm.protective_distance_m = separation_m_ < 1e8 ? protective_m_ : hal::RobotTelemetry::kNaN;
  tm.speed_scale = speed_scale_;
  tm.K_diag = cout_.stiffness.diagonal();
  tm.D_diag = cout_.damping.diagonal();
  out.telemetry.panels[0].json = std::string_view(overlay_.data());
  out.telemetry.panels[0].version = overlay_version_;
  out.task_state = task_label();
}

std::vector<hal::Cell::Metric> BoxFillingCell::metrics() const {
  int occupied = 0;
  for (float v : grid_.probabilities()) occupied += v >= 0.5f;
  const double cells = double(std::max(1, grid_.rows() * grid_.cols()));
  std::vector<Metric> m{
      {"items_placed_by_robot", double(placed_), ""},
      {"placements_failed", double(failed_), ""},
      {"empty_grasps", double(empty_grasps_), ""},
      {"slips", double(slips_), ""},
      {"force_aborts", double(aborts_), ""},
      {"cycle_time_mean", placed_ ? cycle_sum_ / placed_ : 0.0, "s"},
      {"cycle_time_max", cycle_max_, "s"},
      {"max_contact_force", max_force_, "N"},
      {"max_force_any_phase", max_force_any_, "N"},
      {"pauses", double(pauses_), ""},
      {"time_paused", paused_time_, "s"},
      {"time_holding_box_full", full_time_, "s"},
      {"fill_ratio_grid", occupied / cells, ""},
      {"separation_stops", double(ssm_stops_), ""},
      {"yields_to_coworker", double(yields_), ""},
      {"time_stopped_separation", ssm_stopped_time_, "s"},
      {"min_separation_tracked", min_separation_ < 1e8 ? min_separation_ : -1.0, "m"},
      {"box_full", done_ ? 1.0 : 0.0, ""},
  };
  for (int i = 0; i < std::min(placed_, int(cycles_.size())); ++i)
    m.push_back({"cycle_time_item_" + std::to_string(i + 1), cycles_[std::size_t(i)], "s"});
  return m;
}

}  // namespace cellmate::cells
