// cellmate/cells/box_filling.cpp — see box_filling.hpp.
#include "cellmate/cells/box_filling.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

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

// The finger closing axis (world, horizontal) of the lowest pad cost over 12 axes every 15° in the grid plane
// (cost(phi), phi from the grid's x axis); among near-equals (±0.05) the least wrist turn from `current_axis`, and
// the sign kept within ±90° of it (an axis and its opposite are one grasp). `cost_out`: the chosen axis' cost.
template <class Cost>
Vec3 lowest_cost_finger_axis(const Mat3& world_R_grid, const Vec3& current_axis, Cost&& cost,
                             double& cost_out) noexcept {
  Vec3 cur = current_axis;
  cur.z() = 0;
  if (cur.norm() < 1e-6) cur = Vec3::UnitY();
  cur.normalize();
  const Vec3 cur_grid = world_R_grid.transpose() * cur;
  const double cur_phi = std::atan2(cur_grid.y(), cur_grid.x());
  double best = 1e9, best_turn = 1e9, best_phi = cur_phi;
  for (int k = 0; k < 12; ++k) {
    const double phi = k * M_PI / 12.0;
    const double c = cost(phi);
    const double turn = std::fabs(std::remainder(phi - cur_phi, M_PI));
    if (c < best - 0.05 || (c < best + 0.05 && turn < best_turn))
      best = std::min(best, c), best_turn = turn, best_phi = phi;
  }
  cost_out = best;
  Vec3 axis = world_R_grid * Vec3(std::cos(best_phi), std::sin(best_phi), 0.0);
  if (axis.dot(cur) < 0) axis = -axis;
  return axis;
}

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
    case Phase::kSetAside:
      return "set the item aside";
  }
  return "?";
}

Result<std::unique_ptr<BoxFillingCell>> BoxFillingCell::create(const robot::RobotModel& model,
                                                               const BoxFillingParams& p) {
  if (!(p.item_diameter_m > 0) || !(p.item_height_m > 0))
    return make_error(ErrorCode::kInvalidArgument, "box_filling: item size must be > 0");
  if (const char* why = perception::validate(p.layer))
    return make_error(ErrorCode::kInvalidArgument, std::string("box_filling: layer: ") + why);
  if (p.layer_frames < 1) return make_error(ErrorCode::kInvalidArgument, "box_filling: layer_frames must be >= 1");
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
  gs.min_points_occupied = p.grid_min_points;
  // Carve the strip the near wall hides at 80 % of the item height: an item there would stand higher than that
  // (occupancy_grid.hpp; without it the first row sits at y = 0.05 and the grid has no room for a third row).
  // Reorganize mode only: there the grasp axis is chosen per item (free_finger_axis), and with carving Alg. 2's
  // compaction left 5 free places instead of 3 (box_reorganize.yaml, 4 shells). In fill mode the conveyor grasp
  // closes across the near wall, so a pad needs ~2 cm beside the shell there anyway: with carving the first row
  // moved to y = 0.04, the pad met the wall, shells landed 3 cm off and the robot placed 4 instead of 5 (240 s,
  // seed 7; the stiff run lost a shell). Alg. 1 does not know the pads; that is the real fix, not done yet.
  // goal_finger_yaw (the held item turned per goal, off by default) carves too.
  // In fill mode the grid carves only while the cell holds a full box, and only the cells that content hides, not
  // the walls' shadows: a shell the co-worker took out from behind a row keeps its cells "occupied" in that row's
  // shadow otherwise, and the hold never ends (tests/cells/box_filling_resume.sh); the near-wall strip keeps the
  // prior, as before. Carving on all the time changed Alg. 1's goals (the shadows behind placed shells free): on
  // box_filling.yaml seed 7 a pad then met a neighbour and the box took 5 shells from the robot instead of 6
  // (measured, session 9), so before the first hold the episode is as it was.
  gs.carve_height_m = std::min(0.8 * p.item_height_m, 0.9 * gs.height_m);
  gs.carve_wall_shadow = p.reorganize || p.goal_finger_yaw;
  auto grid = perception::OccupancyGrid::create(gs);
  if (!grid) return grid.error();
  auto conv = perception::ConveyorLocalizer::create(p.conveyor);
  if (!conv) return conv.error();
  perception::ItemsDetectorParams ip = p.items;
  ip.wall_thickness_m = p.box_wall_m;
  ip.fallback_top_height_m = p.item_height_m;  // the grey camera's frames have no depth of their own size
  auto items = perception::ItemsDetector::create(ip);
  if (!items) return items.error();
  // The TCP is given from the flange (link n · tool()), and so is the payload: both are composed with the
  // model's own flange offset (the Panda's tool() is the flange, 0.107 m along z7).
  robot::Inertial payload = p.payload;
  payload.com = model.tool() * p.payload.com;
  payload.inertia = model.tool().linear() * p.payload.inertia * model.tool().linear().transpose();
  const robot::RobotModel m = model.with_tool(model.tool() * p.flange_T_tcp).with_payload(payload);
  // The safety layer: the arm's capsules and the gripper with what it holds as a 6 cm sphere at the TCP.
  safety::SeparationParams sp;
  sp.human_speed_floor_m_per_s = p.human_speed_floor_m_per_s;
  sp.speed_window = std::clamp(p.speed_window, 1, 15);
  sp.reaction_time_s = p.reaction_time_s;
  sp.stopping_time_s = p.stopping_time_s;
  sp.tracking_error_m = p.tracking_error_m;
  sp.robot_error_m = p.robot_error_m;
  sp.slow_band_m = p.slow_band_m;
  sp.resume_margin_m = p.resume_margin_m;
  sp.max_track_age_s = p.max_track_age_s;
  std::vector<safety::MonitoredRobot> robots;
  robots.push_back({m, {robot::CollisionShape::sphere(Vec3::Zero(), 0.06)}});
  auto sep = safety::SeparationMonitor::create(sp, std::move(robots));
  if (!sep) return make_error(ErrorCode::kInvalidArgument, "box_filling: " + sep.error().message);
  auto guard = safety::ForceGuard::create({p.abort_force_N, p.abort_debounce_s, 1});
  if (!guard) return make_error(ErrorCode::kInvalidArgument, "box_filling: " + guard.error().message);
  safety::GraspMonitorParams gp;
  gp.min_width_m = p.grasp_min_width_m;
  gp.debounce_s = p.slip_debounce_s;
  auto grasp = safety::GraspMonitor::create(gp);
  if (!grasp) return make_error(ErrorCode::kInvalidArgument, "box_filling: " + grasp.error().message);
  return std::unique_ptr<BoxFillingCell>(new BoxFillingCell(m, p, std::move(*box), std::move(*grid), std::move(*conv),
                                                            std::move(*items), std::move(*sep), *guard, *grasp));
}

BoxFillingCell::BoxFillingCell(const robot::RobotModel& model, const BoxFillingParams& p, perception::BoxDetector box,
                               perception::OccupancyGrid grid, perception::ConveyorLocalizer conveyor,
                               perception::ItemsDetector items, safety::SeparationMonitor separation,
                               safety::ForceGuard force_guard, safety::GraspMonitor grasp_monitor)
    : model_(model),
      p_(p),
      controller_(model_, p.impedance),
      box_(std::move(box)),
      grid_(std::move(grid)),
      conveyor_(std::move(conveyor)),
      items_(std::move(items)),
      separation_monitor_(std::move(separation)),
      force_guard_(force_guard),
      grasp_monitor_(grasp_monitor),
      og_star_(grid_.probabilities().size(), 0.0f),
      og_work_(grid_.probabilities().size(), 0.0f),
      grid_items_(grid_.rows(), grid_.cols(), grid_.resolution_m(), [&] {
        perception::GridItemsParams gp;
        gp.item_diameter_m = p.item_diameter_m;
        return gp;
      }()) {
  // Full carving (reorganize, goal_finger_yaw) is always on; fill mode's carves only while holding a full box
  // (create()).
  grid_.set_carving(grid_.spec().carve_wall_shadow);
}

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
  if (done_)
    return p_.reorganize ? "done: all items reorganized"
           : carrying_   ? "done: box full (holding a shell)"
                         : "done: box full";
  if (paused_) return "paused";
  if (holding_full_) return "holding: box full";
  if (p_.reorganize && all_reorganized_ && phase_ == Phase::kLocateConveyor) return "holding: all reorganized";
  switch (phase_) {
    case Phase::kLocateConveyor:
    case Phase::kApproachPick:
    case Phase::kDescendPick:
    case Phase::kGrasp:
    case Phase::kLift:
      return p_.reorganize ? "pick from box" : "pick from conveyor";
    case Phase::kMoveToStart:
    case Phase::kDescendBox:
      return "move to start pose";
    case Phase::kRelieve:
    case Phase::kPlace:
    case Phase::kRelease:
      return "place";
    case Phase::kRetreat:
    case Phase::kBackOff:
    case Phase::kSetAside:
      return "retreat";
    case Phase::kYield:
      return "yield to the co-worker";
  }
  return "?";
}

void BoxFillingCell::enter(Phase ph, double t) noexcept {
  if (ph == Phase::kLocateConveyor && phase_ != Phase::kLocateConveyor) parked_ = false, parked_since_ = -1;
  phase_ = ph;
  phase_t0_ = t;
  pre_descended_ = false;
  room_checked_ = false;
  waiting_room_ = false;
}

bool BoxFillingCell::pre_descend(double contact_z) noexcept {
  // Fast to fast_descent_margin_m above where contact is expected, so that only the last centimetres run at the
  // guarded contact speed (3 cm/s over the whole 10–18 cm approach took 3.3 s at the belt and 5–6 s into the box,
  // measured in box_filling.yaml). The contact motion still watches the force from there on.
  if (pre_descended_) return false;
  pre_descended_ = true;
  Iso3 near = ref_.pose;
  near.translation().z() = contact_z + p_.fast_descent_margin_m;
  if (near.translation().z() > ref_.pose.translation().z() - 0.01) return false;  // already close
  return start_p2p(near);
}

double BoxFillingCell::release_width() const noexcept {
  // Opening fully (80 mm) moves each pad 10 mm out of a 60 mm grasp and pushes the neighbours and the walls the
  // pads touch; release_extra_m (5 mm a side) is enough to lift the pads off the item.
  return std::min(p_.gripper_open_m, p_.item_diameter_m + p_.release_extra_m);
}

void BoxFillingCell::drop_reorganize_entry() noexcept {
  // A pick that did not end in a placement: its goal must not stay in the reorganized set.
  if (reorg_entry_ >= 0 && reorg_entry_ < reorg_state_.count) {
    reorg_state_.items[std::size_t(reorg_entry_)] = reorg_state_.items[std::size_t(reorg_state_.count - 1)];
    --reorg_state_.count;
  }
  reorg_entry_ = -1;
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
        world_T_box_ = det.world_T_box;
        // Σ_B of the detector (bottom centre on the table) → the grid frame (inner bottom corner).
        // Σ_B of the detector (bottom centre on the table) → the grid frame (inner bottom corner, on the current
        // layer).
        world_T_grid_ = det.world_T_box *
                        Eigen::Translation3d(-0.5 * inner_length(p_), -0.5 * inner_width(p_), p_.box_wall_m + layer_z_);
        if (box_static_) {
          perception::DepthFrameView f;
          f.depth =
              std::span<const float>(static_cast<const float*>(v.data), std::size_t(v.width) * std::size_t(v.height));
          f.width = v.width, f.height = v.height;
          f.fx = v.fx, f.fy = v.fy, f.cx = v.cx, f.cy = v.cy;
          f.world_T_camera = v.O_T_C;
          f.world_T_box = world_T_grid_;
          if (grid_.update(f) == perception::OccupancyUpdateResult::kOk) ++grid_frames_;
          // A new layer while the box is full: the grid starts again on it (layer.hpp).
          if (!p_.reorganize && p_.new_layers && holding_full_) {
            perception::SurfaceParams sp = p_.layer;
            sp.probe_height_m = p_.item_height_m;
            const perception::SurfaceEstimate e = perception::estimate_surface(
                perception::depth_span(v), cam, world_T_grid_, inner_length(p_), inner_width(p_), sp);
            const double room = (p_.box_height_m - p_.box_wall_m) - (layer_z_ + e.height_m);
            const bool layer = e.flat && e.height_m >= 0.5 * p_.item_height_m && room >= p_.item_height_m;
            layer_frames_ = layer ? layer_frames_ + 1 : 0;
            if (layer_frames_ >= p_.layer_frames) {
              layer_z_ += e.height_m;
              layer_frames_ = 0;
              ++layers_;
              grid_.reset();
              out.emit(hal::EventKind::kInfo,
                       "new layer %.0f mm above the box floor (%.0f%% of %d samples flat): filling it", 1e3 * layer_z_,
                       100.0 * e.fraction, e.samples);
            }
          }
          // The grid's own non-static flag (cells that changed their mind recently) is not a pause reason: with
          // depth noise, cells on an item's edge flicker for good (measured: a pause that never cleared). Points
          // above the rim (the box detector's kOccluded) are the reason, as in seed 000 §3.5.
        }
      }
      // Is an item waiting at the grasp point, where the pads can close on it? For 30 consecutive frames (1 s at
      // 30 Hz: an item still riding in has reached the end stop by then) the depth must show an item top
      // (grasp point + h/2, within −1 / +1.5 cm: the robot's own gripper hovering above is not an item) at the
      // grasp point and 8 mm inside the item's rim on both sides along the finger axis, and nothing that high
      // where the pads come down (1 cm outside the rim). Only the centre was looked at before: after a co-worker
      // took the shell, the next one lay 1.8 cm off along the fingers, and the cell grasped beside it four times
      // per "giving up" without end (scenario.box_filling_snatched).
      if (grasp_found_) {
        const perception::DepthSpan ds = perception::depth_span(v);
        const double top = world_T_grasp_.translation().z() + 0.5 * p_.item_height_m;
        const Vec3 axis = world_T_grasp_.linear().col(1);
        const auto height_at = [&](const Vec3& w, double& h) {
          double u = 0, vv = 0;
          if (!cam.project(w, u, vv)) return false;
          const float z = perception::window_median_depth(ds, int(u), int(vv), 2);
          if (!perception::valid_depth(z)) return false;
          h = cam.world_point_of_pixel(int(u), int(vv), z).z();
          return true;
        };
        const auto top_height = [&](double h) { return h > top - 0.01 && h < top + 0.015; };
        const auto is_top = [&](const Vec3& w) {
          double h = 0;
          return height_at(w, h) && top_height(h);
        };
        const auto is_low = [&](const Vec3& w) {
          double h = 0;
          return height_at(w, h) && h < top - 0.02;
        };
        // The points are taken at the item's top height: a pixel looks at the top there (from 0.9 m at 25° off
        // vertical, a point at the grasp height would look 1.1 cm beside it: off the rim).
        const Vec3 c = world_T_grasp_.translation() + Vec3(0, 0, 0.5 * p_.item_height_m);
        const double rim = 0.5 * p_.item_diameter_m;
        double hc = 0;  // the centre, read once: the item check and the blocked view
        const bool centre_seen = height_at(c, hc);
        const bool present = centre_seen && top_height(hc) && is_top(c + (rim - 0.008) * axis) &&
                             is_top(c - (rim - 0.008) * axis) && is_low(c + (rim + 0.010) * axis) &&
                             is_low(c - (rim + 0.010) * axis);
        item_frames_ = present ? item_frames_ + 1 : 0;
        // A wait for an item that does not come is said once (a shell pushed off the grasp point, e.g. by a pad,
        // or an empty belt), so the log shows why the arm stands still; again after an item was seen.
        if (present) {
          no_item_since_ = -1, no_item_reported_ = false;
        } else if (phase_ == Phase::kLocateConveyor && !holding_full_ && !carrying_) {
          if (no_item_since_ < 0) no_item_since_ = v.stamp_s;
          if (!no_item_reported_ && v.stamp_s - no_item_since_ >= p_.no_item_event_s) {
            const bool partial =
                (centre_seen && top_height(hc)) || is_top(c + (rim - 0.008) * axis) || is_top(c - (rim - 0.008) * axis);
            out.emit(hal::EventKind::kInfo, "no item between the pads at the pick point for %.0f s%s: waiting",
                     p_.no_item_event_s, partial ? " (an item lies off the grasp point)" : "");
            no_item_reported_ = true;
          }
        } else {
          no_item_since_ = -1;  // busy elsewhere: the wait starts when the arm is back above the belt
        }
        // Something well above an item top over the pick point: the arm between it and the camera.
        pick_view_blocked_ = centre_seen && hc > top + 0.05;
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
  if (p_.reorganize) {
    if (grey_slot_ >= 0 && phase_ == Phase::kLocateConveyor && parked_ && !reorg_ready_ && parked_since_ >= 0 &&
        box_found_ && box_static_ && grid_frames_ > 5) {
      const hal::ImageView& v = in.images[std::size_t(grey_slot_)];
      if (v.valid && v.stamp_s != reorg_stamp_ && v.stamp_s >= parked_since_ + p_.reorganize_settle_s) {
        reorg_stamp_ = v.stamp_s;
        plan_reorganize(v, out);
      }
    }
    return;  // no conveyor in this mode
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
    grid_.set_carving(true);  // look into the shadows for room (create())
    slots_last_ = 0;
    if (full_since_ < 0) full_since_ = t;
    return false;
  }
  if (r != placing::PlacingResult::kOk) return false;
  if (holding_full_) out.emit(hal::EventKind::kInfo, "free subgrid again (%d places): resuming", free_item_slots());
  holding_full_ = false;
  grid_.set_carving(grid_.spec().carve_wall_shadow);
  full_since_ = -1;
  slots_last_ = free_item_slots();  // before this item: how many still fit
  if (slots_initial_ < 0) slots_initial_ = slots_last_;
  if (!move) return true;
  return go_to_place(t, out);
}

bool BoxFillingCell::go_to_place(double t, hal::CellOutputs& out) noexcept {
  // Eq. (10): T_I^R = T_C^R · T_B^C · T_I^B — the item's start pose in the robot's base frame, from the
  // camera's calibration (T_C^R), the box detection (T_B^C) and Alg. 1's start (T_I^B, grid frame B).
  const Iso3 R_T_C = model_.base().inverse() * world_T_camera_;
  const Iso3 C_T_B = world_T_camera_.inverse() * world_T_grid_;
  Iso3 B_T_I = Iso3::Identity();
  const Vec2 start = placing_.start + p_.place_error_m;  // place_error_m: 0 unless an experiment injects it
  B_T_I.translation() = Vec3(start.x(), start.y(), 0.0);
  const Iso3 R_T_I = R_T_C * C_T_B * B_T_I;
  const Vec3 start_world = model_.base() * R_T_I.translation();
  const Vec3 u_grid(placing_.u_hat.x(), placing_.u_hat.y(), 0.0);
  u_world_ = world_T_grid_.linear() * u_grid;
  place_travel_ = (placing_.goal - placing_.start).norm() + 0.5 * p_.item_diameter_m;
  Iso3 above = ref_.pose;
  if (!p_.reorganize && p_.goal_finger_yaw) {
    // Turn the round item in the fingers' grip so that the pads close along the freest axis at the goal: with
    // the belt's fixed grasp the pads came down on the neighbours and the walls the item is pushed against.
    const Vec3 y = goal_finger_axis(placing_.goal, placing_.start, ref_.pose.linear().col(1)), z = -Vec3::UnitZ();
    above.linear().col(0) = y.cross(z);
    above.linear().col(1) = y;
    above.linear().col(2) = z;
  }
  above.translation() = start_world + Vec3(0, 0, p_.box_height_m + p_.approach_height_m);
  publish_overlay(t);
  out.emit(hal::EventKind::kInfo, "place: goal (%.3f, %.3f) start (%.3f, %.3f) u (%.2f, %.2f)%s", placing_.goal.x(),
           placing_.goal.y(), placing_.start.x(), placing_.start.y(), placing_.u_hat.x(), placing_.u_hat.y(),
           placing_.peg_in_hole ? " peg-in-hole" : "");
  if (p_.place_error_m.squaredNorm() > 0)
    out.emit(hal::EventKind::kInfo, "place error injected: (%.3f, %.3f) m", p_.place_error_m.x(), p_.place_error_m.y());
  return start_p2p(above);
}

Iso3 BoxFillingCell::pick_standby_pose() const noexcept {
  // Above the pick point by approach_height_m and 15 cm upstream along the belt (the grasp frame's x), in the pick
  // orientation: out of the camera's line of sight to the pick point (it looks down from above the bench).
  Iso3 standby = world_T_grasp_;
  standby.translation() += Vec3(0, 0, p_.approach_height_m) - 0.15 * world_T_grasp_.linear().col(0);
  return standby;
}

bool BoxFillingCell::over_box(const Vec3& world_p, double margin_m) const noexcept {
  const Vec3 local = world_T_grid_.inverse() * world_p;
  return local.x() > -margin_m && local.x() < inner_length(p_) + margin_m && local.y() > -margin_m &&
         local.y() < inner_width(p_) + margin_m;
}

Iso3 BoxFillingCell::clear_view_pose() const noexcept {
  // Beside the box towards the robot's base and above the rim: out of the camera's view of the box and of the
  // co-worker's reach into it; the orientation is kept (the held item stays as it is).
  const Vec3 centre = world_T_grid_ * Vec3(0.5 * inner_length(p_), 0.5 * inner_width(p_), 0.0);
  Vec3 away = model_.base().translation() - centre;
  away.z() = 0;
  away = away.norm() > 1e-6 ? Vec3(away.normalized()) : Vec3::Zero();
  Iso3 wait = ref_.pose;
  wait.translation() = centre + 0.25 * away;
  wait.translation().z() = centre.z() + p_.box_height_m + p_.approach_height_m + 0.15;
  return wait;
}

int BoxFillingCell::free_item_slots() noexcept {
  const std::span<const float> og = grid_.probabilities();
  std::copy(og.begin(), og.end(), og_work_.begin());
  placing::PlacingInput pin;
  pin.grid = {grid_.rows(), grid_.cols(), grid_.resolution_m(), og_work_};
  pin.item_diameter_m = p_.item_diameter_m;
  placing::PlacingOutput o;
  int n = 0;
  while (n < 256 && placing::compute_placing(pin, o) == placing::PlacingResult::kOk) {
    ++n;
    for (int r = o.goal_row; r < o.goal_row + o.subgrid_cells; ++r)
      for (int c = o.goal_col; c < o.goal_col + o.subgrid_cells; ++c)
        og_work_[std::size_t(r * grid_.cols() + c)] = 1.0f;
  }
  return n;
}

double BoxFillingCell::pad_cost(std::span<const float> og, const Vec2& centre, double offset, double phi,
                                bool walls_only) const noexcept {
  // The pads (sim: 12 mm thick, 20 mm deep), centres `offset` from the grasp centre along the closing axis; the
  // footprint (+ clearance) sampled every half cell; the item itself (within d/2 of the centre) excluded.
  const double res = grid_.resolution_m();
  const double along = 0.006 + p_.finger_clearance_m, across = 0.010 + p_.finger_clearance_m;
  const Vec2 n(std::cos(phi), std::sin(phi)), m(-n.y(), n.x());
  double c = 0;
  for (int side = -1; side <= 1; side += 2) {
    const Vec2 pad = centre + side * offset * n;
    for (double a = -along; a <= along + 1e-9; a += 0.5 * res)
      for (double b = -across; b <= across + 1e-9; b += 0.5 * res) {
        const Vec2 q = pad + a * n + b * m;
        if ((q - centre).norm() < 0.5 * p_.item_diameter_m) continue;
        const int col = int(std::floor(q.x() / res)), row = int(std::floor(q.y() / res));
        const bool inside = row >= 0 && col >= 0 && row < grid_.rows() && col < grid_.cols();
        c = std::max(c, !inside ? 1.0 : walls_only ? 0.0 : double(og[std::size_t(row * grid_.cols() + col)]));
      }
  }
  return c;
}

double BoxFillingCell::best_pick_cost(const Vec2& pick, bool walls_only) const noexcept {
  double best = 1e9;
  for (int k = 0; k < 12; ++k)
    best = std::min(
        best, pad_cost(grid_.probabilities(), pick, 0.5 * p_.gripper_open_m + 0.006, k * M_PI / 12.0, walls_only));
  return best;
}

Vec3 BoxFillingCell::free_finger_axis(const Vec2& pick, const Vec2& goal, const Vec3& current_axis,
                                      double& cost) const noexcept {
  // Reorganize: open at the pick on OG (the item itself excluded; a pad on a neighbour is an empty grasp) first,
  // closed on the item at the goal on OG* (the reorganized items and the walls) breaking ties (a pad there meets a
  // wall or a reorganized item while sliding in, which the compliance across û absorbs).
  return lowest_cost_finger_axis(
      world_T_grid_.linear(), current_axis,
      [&](double phi) {
        return pad_cost(grid_.probabilities(), pick, 0.5 * p_.gripper_open_m + 0.006, phi, false) +
               0.3 * pad_cost(og_star_, goal, 0.5 * p_.item_diameter_m + 0.006, phi, false);
      },
      cost);
}

Vec3 BoxFillingCell::goal_finger_axis(const Vec2& goal, const Vec2& start, const Vec3& current_axis) const noexcept {
  // Fill mode: the item is already held; the closed pads at the goal on OG (walls included), the start breaking
  // ties.
  const double offset = 0.5 * p_.item_diameter_m + 0.006;
  double cost = 0;
  return lowest_cost_finger_axis(
      world_T_grid_.linear(), current_axis,
      [&](double phi) {
        return pad_cost(grid_.probabilities(), goal, offset, phi, false) +
               0.3 * pad_cost(grid_.probabilities(), start, offset, phi, false);
      },
      cost);
}

void BoxFillingCell::plan_reorganize(const hal::ImageView& v, hal::CellOutputs& out) {
  perception::BoxGeometry bg;
  bg.world_T_box = world_T_box_;
  bg.length_m = p_.box_length_m, bg.width_m = p_.box_width_m, bg.height_m = p_.box_height_m;
  const perception::ItemsDetection& det =
      items_.detect(perception::grey_span(v), perception::DepthSpan{}, perception::camera_from_view(v), bg);
  if (det.status != perception::ItemsStatus::kOk) return;
  detected_count_ = 0;
  for (const perception::DetectedItem& it : det.items) {
    if (detected_count_ >= int(detected_.size())) break;
    const Vec3 g = world_T_grid_.inverse() * it.world_p;
    detected_[std::size_t(detected_count_++)] = g.head<2>();
  }
  // Hough misses a shell pressed into a corner against two walls (its outline merges with the wall edges; measured
  // in box_reorganize): the depth grid's content that no detected item explains is added as items.
  const int hough = detected_count_;
  const int added = grid_items_.find(grid_.probabilities(), std::span<const Vec2>(detected_.data(), std::size_t(hough)),
                                     detected_, detected_count_);
  grid_items_added_ = std::max(grid_items_added_, added);
  if (added != grid_items_last_)  // on a change only: the plan runs on every grey frame while parked
    for (int i = hough; i < detected_count_; ++i)
      out.emit(hal::EventKind::kInfo, "items: grid content at (%.3f, %.3f) that Hough did not find, taken as an item",
               detected_[std::size_t(i)].x(), detected_[std::size_t(i)].y());
  grid_items_last_ = added;
  // Graspability (not in Alg. 2, which assumes every item can be picked): an item the walls leave no room for a pad
  // on any closing axis (a shell pressed into a corner) is left where it is and joins the reorganized set — it
  // already lies against the walls; an item only its neighbours hem in is tried after the free ones
  // ("pick the first detected item that is not reorganized" then takes a free one).
  const double tol = 0.5 * p_.item_diameter_m;
  const auto reorganized = [&](const Vec2& q) {
    for (int k = 0; k < reorg_state_.count; ++k)
      if ((reorg_state_.items[std::size_t(k)] - q).norm() <= tol) return true;
    return false;
  };
  int free_first = 0;
  for (int i = 0; i < detected_count_; ++i) {
    const Vec2 q = detected_[std::size_t(i)];
    if (reorganized(q)) continue;
    if (best_pick_cost(q, true) >= 0.5) {
      if (reorg_state_.add(q)) {
        ++adopted_;
        out.emit(hal::EventKind::kInfo,
                 "item at (%.3f, %.3f): the walls leave no room for a pad, left in place (counted as reorganized)",
                 q.x(), q.y());
      }
      continue;
    }
    if (best_pick_cost(q, false) < 0.5) std::swap(detected_[std::size_t(i)], detected_[std::size_t(free_first++)]);
  }
  placing::ReorganizeInput rin;
  rin.grid = {grid_.rows(), grid_.cols(), grid_.resolution_m(), grid_.probabilities()};
  rin.item_diameter_m = p_.item_diameter_m;
  rin.detected_items = std::span<const Vec2>(detected_.data(), std::size_t(detected_count_));
  placing::ReorganizeOutput ro;
  const placing::ReorganizeResult r = placing::reorganize(rin, og_star_, reorg_state_, ro);
  slots_last_ = free_item_slots();
  if (slots_initial_ < 0) slots_initial_ = slots_last_;
  if (r == placing::ReorganizeResult::kAllReorganized) {
    if (!all_reorganized_)
      out.emit(hal::EventKind::kInfo, "Alg. 2: all %d detected items reorganized (room for %d more)", detected_count_,
               slots_last_);
    if (!all_reorganized_) all_reorganized_since_ = v.stamp_s;
    all_reorganized_ = true;
    return;
  }
  all_reorganized_ = false;
  if (r == placing::ReorganizeResult::kNoFreeSubgrid) {
    if (!holding_full_) out.emit(hal::EventKind::kInfo, "Alg. 2: no free subgrid in OG*: holding");
    holding_full_ = true;
    return;
  }
  holding_full_ = false;
  if (r != placing::ReorganizeResult::kOk) {
    out.emit(hal::EventKind::kInfo, "Alg. 2: %s", placing::to_string(r));
    return;
  }
  reorg_entry_ = reorg_state_.count - 1;
  reorg_placing_ = ro.placing;
  int pick = ro.pick_index;
  // OG* ignores the items not reorganized yet, so the goal may lie on one of them: that one is picked (it moves to
  // the goal it covers) — otherwise the placed item would land on it.
  if (ro.goal_blocked_by >= 0) pick = ro.goal_blocked_by, ++blocked_goal_picks_;
  reorg_pick_ = detected_[std::size_t(pick)];
  // The start subgrid may overlap a not-yet-reorganized item in the real OG (OG* does not see it): then place
  // straight down at the goal instead of sliding into that item.
  const std::span<const float> og = grid_.probabilities();
  const int D = reorg_placing_.subgrid_cells;
  bool start_blocked = false;
  for (int rr = reorg_placing_.start_row; rr < reorg_placing_.start_row + D && !reorg_placing_.peg_in_hole; ++rr)
    for (int c = reorg_placing_.start_col; c < reorg_placing_.start_col + D; ++c) {
      const Vec2 q((c + 0.5) * grid_.resolution_m(), (rr + 0.5) * grid_.resolution_m());
      if ((q - reorg_pick_).norm() < 0.5 * p_.item_diameter_m + grid_.resolution_m()) continue;  // the picked one
      if (rr >= 0 && c >= 0 && rr < grid_.rows() && c < grid_.cols() && og[std::size_t(rr * grid_.cols() + c)] >= 0.5f)
        start_blocked = true;
    }
  if (start_blocked) {
    ++reorg_start_fallbacks_;
    reorg_placing_.start = reorg_placing_.goal;
    reorg_placing_.start_row = reorg_placing_.goal_row, reorg_placing_.start_col = reorg_placing_.goal_col;
    reorg_placing_.u_hat.setZero();
    reorg_placing_.peg_in_hole = true;
  }
  double cost = 0;
  reorg_axis_ = free_finger_axis(reorg_pick_, reorg_placing_.goal, p_.park_finger_axis.normalized(), cost);
  out.emit(hal::EventKind::kInfo,
           "Alg. 2: %d items, %d reorganized; pick (%.3f, %.3f) to (%.3f, %.3f)%s%s; fingers (%.2f, %.2f) OP %.2f",
           detected_count_, ro.reorganized_detected, reorg_pick_.x(), reorg_pick_.y(), reorg_placing_.goal.x(),
           reorg_placing_.goal.y(), ro.goal_blocked_by >= 0 ? " (on the goal)" : "",
           start_blocked ? " straight down" : "", reorg_axis_.x(), reorg_axis_.y(), cost);
  reorg_ready_ = true;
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
  // cellmate/safety/separation_monitor.hpp: d, S_p, the scale and the stop (with its hysteresis); v_r is the
  // reference's TCP speed. Yielding moves the arm out of the box, away from the co-worker's hand: stopping it there
  // would leave the arm in the way (measured: 28 s stopped beside the hand, then the scripted co-worker pushed
  // through it), so the yield is `retreating`.
  const bool monitor = p_.separation_monitoring && cin_.valid;
  if (monitor) {
    sep_in_.time_s = in.time_s;
    sep_in_.robots[0].q = cin_.q;
    sep_in_.robots[0].speed_m_per_s = ref_.twist.head<3>().norm();
    sep_in_.robots[0].retreating = phase_ == Phase::kYield;
    sep_in_.humans = std::span<const hal::TrackedHuman>(&in.human, 1);
    separation_monitor_.step(sep_in_, sep_out_);
  } else {
    separation_monitor_.clear_stops();
  }
  if (!monitor || sep_out_.reason == safety::SeparationReason::kNoHumanTracked) {
    separation_m_ = 1e9;
    speed_scale_ = 1.0;
    if (ssm_stopped_) out.emit(hal::EventKind::kSafety, "separation: no co-worker tracked; resuming");
    ssm_stopped_ = false;
    return;
  }
  const double d = sep_out_.min_distance_m;  // +inf when the track is unusable (NaN, stale): then stopped
  protective_m_ = sep_out_.protective_distance_m;
  separation_m_ = d;
  min_separation_ = std::min(min_separation_, d);
  if (sep_out_.stop && !ssm_stopped_) {
    ++ssm_stops_;
    if (sep_out_.reason == safety::SeparationReason::kProtectiveDistance)
      out.emit(hal::EventKind::kSafety,
               "separation %.2f m < protective distance %.2f m (co-worker at %.2f m/s) in '%s': stop", d, protective_m_,
               sep_out_.human_speed_m_per_s[0], to_string(phase_));
    else
      out.emit(hal::EventKind::kSafety, "separation: %s in '%s': stop", safety::to_string(sep_out_.reason),
               to_string(phase_));
  } else if (!sep_out_.stop && ssm_stopped_) {
    out.emit(hal::EventKind::kSafety, "separation %.2f m: resuming '%s'", d, to_string(phase_));
  }
  ssm_stopped_ = sep_out_.stop;
  speed_scale_ = sep_out_.speed_scale;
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
  // Peaks are reported low-passed (first order, force_filter_s = 10 ms) and raw: the raw 1 kHz estimate of the
  // simulator's contact solver has single-sample spikes (one 2621 N sample in a reorganize run) that no force
  // sensor's bandwidth would show; the filtered peak is the figure to compare, the raw one shows the spikes.
  const double f_now = wrench_ok ? (wrench.head<3>() - bias_.head<3>()).norm() : 0.0;
  const double f_abs = wrench_ok ? wrench.head<3>().norm() : 0.0;
  const double a = cin_.dt / (p_.force_filter_s + cin_.dt);
  const bool contact_now = phase_ == Phase::kDescendPick || phase_ == Phase::kDescendBox || phase_ == Phase::kRelieve ||
                           phase_ == Phase::kPlace;
  f_contact_lp_ = !contact_now ? 0.0 : was_contact_ ? f_contact_lp_ + a * (f_now - f_contact_lp_) : f_now;
  was_contact_ = contact_now;
  f_any_lp_ += a * (f_abs - f_any_lp_);
  if (contact_now) max_force_ = std::max(max_force_, f_contact_lp_), max_force_raw_ = std::max(max_force_raw_, f_now);
  max_force_any_ = std::max(max_force_any_, f_any_lp_);
  max_force_any_raw_ = std::max(max_force_any_raw_, f_abs);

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
  // In reorganize mode the item is lifted above the box, which the arm then hides: the plan of the parked view
  // (moments before) is used instead.
  const bool waiting_for_box =
      !p_.reorganize && phase_ == Phase::kLift && planning::ended(planner_.outcome()) && carrying_;
  // While the robot is in the box it hides the box from the camera; the co-worker's hands then come from the
  // skeleton tracker: a wrist at the box (footprint + hand_margin_m, up to 40 cm above the rim). Then the robot yields:
  // it leaves the box (up and towards its base) instead of stopping in the co-worker's way, and goes back in
  // only after the hands have been away for yield_clear_s. It does not enter the box while a hand is there.
  // Two margins: hand_margin_m (a hand at the box) makes an arm in the box yield; the wider hand_approach_margin_m
  // (a hand coming to the box, e.g. taking a spare from the bench beside it) keeps the arm from going to the box
  // and turns it back on its way there, and the hands must be that far away before it goes back in. With the one
  // 0.20 m margin the arm on its way to the start pose met the hand that brought a spare, in the yield that came
  // too late (box_filling.yaml seed 7: 6 touches of the gripper at 85.7–93.7 s, counted since session 9).
  bool hand_in_box = false, hand_near_box = false;
  if (in.human.valid && box_seen_)  // the box's last pose: the arm in it hides it from the camera
    for (const Vec3& w : in.human.wrist) {
      const Vec3 local = world_T_grid_.inverse() * w;
      const auto within = [&](double m) {
        return local.x() > -m && local.x() < inner_length(p_) + m && local.y() > -m &&
               local.y() < inner_width(p_) + m && local.z() < p_.box_height_m + 0.40;
      };
      hand_in_box = hand_in_box || within(p_.hand_margin_m);
      hand_near_box = hand_near_box || within(std::max(p_.hand_margin_m, p_.hand_approach_margin_m));
    }
  if (hand_near_box)
    hand_clear_since_ = -1;
  else if (hand_clear_since_ < 0)
    hand_clear_since_ = t;
  const bool hand_clear = !hand_near_box && hand_clear_since_ >= 0 && t - hand_clear_since_ >= p_.yield_clear_s;
  const bool in_box = phase_ == Phase::kMoveToStart || phase_ == Phase::kDescendBox || phase_ == Phase::kRelieve ||
                      phase_ == Phase::kPlace;
  if (((in_box && hand_in_box) || (phase_ == Phase::kMoveToStart && hand_near_box)) && !paused_) {
    ++yields_;
    out.emit(hal::EventKind::kSafety, "co-worker's hand at the box in '%s': yielding", to_string(phase_));
    planner_.abort();
    start_p2p(clear_view_pose());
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
    if (carrying_) {  // straight up out of the box; kLift then clears the camera's view (below)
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
  const bool contact_phase = phase_ == Phase::kDescendPick || phase_ == Phase::kDescendBox || phase_ == Phase::kPlace ||
                             (phase_ == Phase::kSetAside && aside_step_ == 2);
  // Sustained for abort_debounce_s: the impact of a held item on the floor peaks at 90–120 N for a few ms at
  // 3 cm/s (measured in box_reorganize), which the contact motion's own 3 N stop already answers.
  safety::ForceGuard::Input fin;
  fin.time_s = t;
  fin.armed = !paused_ && contact_phase;
  fin.valid = wrench_ok;
  fin.force_N = force;
  safety::ForceGuard::Output fout;
  if (force_guard_.step(fin, fout) == safety::ForceGuardStatus::kAbort) {
    ++aborts_;
    const Vec3 at = kin_.world_T_tool.translation(), f = wrench.head<3>() - bias_.head<3>();
    out.emit(hal::EventKind::kSafety,
             "contact %.1f N (%.0f, %.0f, %.0f) in '%s' (limit %.0f N) at (%.3f, %.3f, %.3f): backing off", force,
             f.x(), f.y(), f.z(), to_string(phase_), p_.abort_force_N, at.x(), at.y(), at.z());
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
        if (p_.reorganize) {
          // Pick from the box (seed 000 Fig. 4 caption): park beside the box out of the camera's view, wait for
          // perceive()'s Alg. 2 plan, approach the item with the fingers along its freest side.
          // The park pose is relative to the box's last detection, or to where the cell's layout puts it before
          // the first one (the arm's start pose may hide the box from the camera).
          if (!parked_ && (box_seen_ || p_.box_layout_centre)) {
            const Vec3 centre = box_seen_
                                    ? Vec3(world_T_grid_ * Vec3(0.5 * inner_length(p_), 0.5 * inner_width(p_), 0.0))
                                    : *p_.box_layout_centre;
            // Tool z down, fingers along `park_finger_axis` (the start pose's tool, tilted, drove the Panda's wrist
            // into its limits on the way).
            const Vec3 y = p_.park_finger_axis.normalized();
            Iso3 park = Iso3::Identity();
            park.linear().col(0) = y.cross(-Vec3::UnitZ());
            park.linear().col(1) = y;
            park.linear().col(2) = -Vec3::UnitZ();
            park.translation() = centre + p_.park_offset_m;
            start_p2p(park);
            parked_ = true;
          } else if (ended && parked_since_ < 0) {
            parked_since_ = t;
          }
          if (all_reorganized_ && all_reorganized_since_ >= 0 && t - all_reorganized_since_ > p_.done_after_s &&
              !done_) {
            done_ = true;
            out.emit(hal::EventKind::kTaskState, "all items reorganized for %.0f s: done", p_.done_after_s);
          }
          if (reorg_ready_ && parked_since_ >= 0 && !hand_in_box) {
            reorg_ready_ = false;
            Iso3 grasp = Iso3::Identity();
            const Vec3 z = -Vec3::UnitZ(), y = reorg_axis_;
            grasp.linear().col(0) = y.cross(z);
            grasp.linear().col(1) = y;
            grasp.linear().col(2) = z;
            grasp.translation() = world_T_grid_ * Vec3(reorg_pick_.x(), reorg_pick_.y(), 0.5 * p_.item_height_m);
            Iso3 above = grasp;
            above.translation().z() += p_.box_height_m + p_.approach_height_m;
            cmd.gripper_width_m = p_.gripper_open_m;
            contact_z_ = grasp.translation().z();  // the pads meet the box floor near the grasp point
            if (start_p2p(above)) enter(Phase::kApproachPick, t), cycle_start_ = t;
          }
          break;
        }
        if (holding_full_) {  // box full: do not pick what cannot be placed; look again on every frame
          if (box_static_ && grid_frames_ > 5) plan_place(t, out, false);
          if (holding_full_) break;
        }
        if (grasp_found_ && item_frames_ < 30 && pick_view_blocked_ && ended &&
            (kin_.world_T_tool.translation() - pick_standby_pose().translation()).norm() > 0.02) {
          // The arm hides the pick point from the camera (after a slip it stopped on the way, in the camera's line
          // of sight: the item check never passed, scenario.box_filling_slip): wait beside it, where the check can.
          cmd.gripper_width_m = p_.gripper_open_m;
          start_p2p(pick_standby_pose());
          break;
        }
        if (grasp_found_ && item_frames_ >= 30) {
          // Is there room before picking? Without this check the last pick found the box full only when lifted,
          // and the arm then held that shell for the rest of the run (box_filling.yaml seed 7, from 116 s). The
          // grid must have seen the box since the last release (5 frames: the new item settles in 3), or the check
          // runs on the grid from before that item (measured: a pick 1.3 s after a release, full when lifted).
          // A box out of view (the arm's start pose hides it) does not hold the pick: the place waits for it.
          const bool box_in_view = box_found_ && box_static_;
          if (box_in_view && grid_frames_ < release_grid_frames_ + 5) break;
          if (box_in_view && grid_frames_ > 5 && !plan_place(t, out, false)) break;
          out.emit(hal::EventKind::kInfo,
                   "conveyor marker: grasp at (%.3f, %.3f, %.3f), fingers along (%.2f, %.2f, %.2f)",
                   world_T_grasp_.translation().x(), world_T_grasp_.translation().y(), world_T_grasp_.translation().z(),
                   world_T_grasp_.linear()(0, 1), world_T_grasp_.linear()(1, 1), world_T_grasp_.linear()(2, 1));
          Iso3 above = world_T_grasp_;
          above.translation().z() += p_.approach_height_m;
          cmd.gripper_width_m = p_.gripper_open_m;
          contact_z_ = world_T_grasp_.translation().z();  // the pads meet the belt ~5 mm below the grasp point
          if (start_p2p(above)) enter(Phase::kApproachPick, t), cycle_start_ = t;
        }
        break;
      case Phase::kApproachPick:
        if (ended && !p_.reorganize && !room_checked_) {
          // The room check before a pick (kLocateConveyor) is skipped when the arm, just back from the box, hides
          // it; above the belt the camera sees the box again. Pick only after the grid has fused 5 frames since the
          // last release and Alg. 1 still finds a free subgrid: otherwise the last shell was picked into a full
          // box and held to the end of the run (box_filling.yaml seed 7: picked 106.2 s, full when lifted at
          // 116.1 s). A box out of view holds the pick here (the place would wait for it anyway).
          const bool box_in_view = box_found_ && box_static_;
          if (!box_in_view || grid_frames_ < release_grid_frames_ + 5 || grid_frames_ <= 5) {
            if (!waiting_room_) out.emit(hal::EventKind::kInfo, "above the belt: waiting for a view of the box");
            waiting_room_ = true;
            break;
          }
          waiting_room_ = false;
          if (!plan_place(t, out, false)) {
            enter(Phase::kLocateConveyor, t);  // hold above the belt until space appears (an item removed, …)
            break;
          }
          room_checked_ = true;
        }
        if (ended && !pre_descend(contact_z_)) {
          bias_ = wrench;  // seed 000 §5: thresholds are added to the bias sensed at the motion's start
          if (start_contact(-Vec3::UnitZ(), p_.contact_force_z_N, planning::ThresholdMode::kAlongDirection,
                            ref_.pose.translation().z() - contact_z_ + 0.05))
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
          above.translation().z() += p_.approach_height_m + (p_.reorganize ? p_.box_height_m : 0.0);
          if (width < p_.grasp_min_width_m) {  // closed on nothing: an empty conveyor spot
            ++empty_grasps_;
            drop_reorganize_entry();
            out.emit(hal::EventKind::kFaultReaction, "grasp closed to %.1f mm: no item; retrying", 1e3 * width);
            cmd.gripper_width_m = p_.gripper_open_m;
            // Up and upstream (pick_standby_pose): hovering over the pick point, the gripper hid it from the
            // camera, and the item check must see it again.
            start_p2p(p_.reorganize ? above : pick_standby_pose());
            resume_ = Phase::kLocateConveyor;
            enter(Phase::kBackOff, t);
          } else if (width > p_.item_diameter_m + p_.grasp_max_extra_m) {
            // A wall or a second item between the pads: lifting would raise the box. Open and leave it; in
            // reorganize mode the item stays where it is and counts as reorganized (it is not picked again).
            ++wide_grasps_;
            drop_reorganize_entry();
            if (p_.reorganize && reorg_state_.add(reorg_pick_)) ++adopted_;
            out.emit(hal::EventKind::kFaultReaction,
                     "grasp closed to %.1f mm, wider than the %.0f mm item: something else is between the pads; "
                     "released%s",
                     1e3 * width, 1e3 * p_.item_diameter_m, p_.reorganize ? ", the item stays where it is" : "");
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
        if (ended && !p_.reorganize && over_box(kin_.world_T_tool.translation(), 0.05) &&
            (kin_.world_T_tool.translation() - clear_view_pose().translation()).norm() > 0.02) {
          // Lifted out of the box after a pause: Alg. 1 waits for a static view of the box, and an arm over the box
          // is in that view itself — the run stayed paused ("co-worker in the box") to its end after a 0.3 s stale
          // wrench while descending (fault test, session 8). Move beside the box first.
          start_p2p(clear_view_pose());
          break;
        }
        if (ended) {
          if (p_.reorganize) {
            placing_ = reorg_placing_;  // Alg. 2's start and û on OG*, planned from the parked view
            if (!hand_in_box && go_to_place(t, out)) enter(Phase::kMoveToStart, t);
          } else if (!depth_stale && box_found_ && box_static_ && grid_frames_ > 5 && !hand_near_box &&
                     plan_place(t, out, true)) {
            // !depth_stale: the planner stepped after the pause check above, so in the step the lift ends the
            // pause has not seen it yet; without this a frozen camera's last frame (2.6 s old, fault test) was
            // planned on. The next step pauses with "camera frames stale".
            enter(Phase::kMoveToStart, t);
          }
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
        // The held item's bottom meets the floor with the TCP about 4 cm above it (measured 3.8 cm): expect it at
        // floor + item height.
        if (ended && !pre_descend(world_T_grid_.translation().z() + p_.item_height_m)) {
          bias_ = wrench;
          if (start_contact(-Vec3::UnitZ(), p_.contact_force_z_N, planning::ThresholdMode::kAlongDirection,
                            ref_.pose.translation().z() - world_T_grid_.translation().z() + 0.03))
            enter(Phase::kDescendBox, t);
        }
        break;
      case Phase::kDescendBox:
        if (ended) {
          if (placing_.peg_in_hole) {
            cmd.gripper_width_m = release_width();
            enter(Phase::kRelease, t);
            release_open_ = true;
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
          // The contact stops the motion with the reference a few mm past the measured pose (8 mm, 10 N into
          // the near wall with k = 1400 N/m, box_filling.yaml seed 7); released and lifted from there, the pads
          // dragged the 2 kg box 6 mm per place. Back to the measured position, 2 mm short along û, first.
          Iso3 relieved = ref_.pose;
          relieved.translation().head<2>() = (kin_.world_T_tool.translation() - 0.002 * u_world_).head<2>();
          start_p2p(relieved);
          enter(Phase::kRelease, t);
          release_open_ = false;
        }
        break;
      case Phase::kRelease:
        if (!release_open_) {  // after kPlace: open once the press is relieved (peg-in-hole opens at once)
          if (ended) cmd.gripper_width_m = release_width(), release_open_ = true, phase_t0_ = t;
        } else if (t - phase_t0_ >= p_.release_s) {
          carrying_ = false;
          ++placed_;
          release_grid_frames_ = grid_frames_;
          const double cycle = t - cycle_start_;
          cycle_sum_ += cycle;
          cycle_max_ = std::max(cycle_max_, cycle);
          if (placed_ <= int(cycles_.size())) cycles_[std::size_t(placed_ - 1)] = cycle;
          out.emit(hal::EventKind::kTaskState, "item %d placed, cycle %.1f s", placed_, cycle);
          if (p_.reorganize && reorg_entry_ >= 0 && reorg_entry_ < reorg_state_.count && cin_.valid) {
            // Alg. 2: "once the item is placed, its final pose gets added" — the measured one, not the goal.
            const Vec3 g = world_T_grid_.inverse() * kin_.world_T_tool.translation();
            reorg_state_.items[std::size_t(reorg_entry_)] = g.head<2>();
            ++reorganized_;
            reorg_entry_ = -1;
          }
          Iso3 up = ref_.pose;
          up.translation().z() += p_.box_height_m + p_.approach_height_m;
          start_p2p(up);
          enter(Phase::kRetreat, t);
        }
        break;
      case Phase::kRetreat:
        if (ended) enter(Phase::kLocateConveyor, t);
        break;
      case Phase::kSetAside:
        if (!ended) break;
        if (aside_step_ == 0) {  // above the spot: fast to just above it, then the contact motion down
          aside_step_ = 1;
          if (pre_descend(p_.set_aside->z() + p_.item_height_m)) break;
        }
        if (aside_step_ == 1) {
          bias_ = wrench;
          if (start_contact(-Vec3::UnitZ(), p_.contact_force_z_N, planning::ThresholdMode::kAlongDirection,
                            ref_.pose.translation().z() - p_.set_aside->z() + 0.03))
            aside_step_ = 2;
        } else if (aside_step_ == 2) {  // down: open
          cmd.gripper_width_m = p_.gripper_open_m;
          phase_t0_ = t;
          aside_step_ = 3;
        } else if (aside_step_ == 3) {
          cmd.gripper_width_m = p_.gripper_open_m;
          if (t - phase_t0_ >= p_.release_s) {
            carrying_ = false;
            ++set_aside_count_;
            out.emit(hal::EventKind::kFaultReaction, "item set aside (%d so far)", set_aside_count_);
            Iso3 up = ref_.pose;
            up.translation().z() += p_.approach_height_m;
            start_p2p(up);
            aside_step_ = 4;
          }
        } else {
          enter(Phase::kLocateConveyor, t);
        }
        break;
      case Phase::kBackOff:
        if (ended) {
          if (++retries_ > p_.max_retries) {
            ++failed_;
            retries_ = 0;
            drop_reorganize_entry();
            out.emit(hal::EventKind::kFaultReaction, "giving up this item after %d retries", p_.max_retries);
            if (!p_.reorganize && carrying_ && p_.set_aside) {
              const Vec3& a = *p_.set_aside;
              out.emit(hal::EventKind::kFaultReaction, "setting the item aside at (%.3f, %.3f, %.3f)", a.x(), a.y(),
                       a.z());
              Iso3 above = ref_.pose;  // over the rim first, then across: the held item clears the box's walls
              above.translation() = Vec3(a.x(), a.y(),
                                         std::max(ref_.pose.translation().z(),
                                                  a.z() + p_.item_height_m + p_.approach_height_m + p_.box_height_m));
              aside_step_ = 0;
              if (start_p2p(above)) {
                enter(Phase::kSetAside, t);
                break;
              }
            }
            if (p_.reorganize && carrying_) {
              // Reorganizing: put it back where it was picked (free when it was picked), straight down.
              out.emit(hal::EventKind::kFaultReaction, "putting the item back at (%.3f, %.3f)", reorg_pick_.x(),
                       reorg_pick_.y());
              reorg_placing_.goal = reorg_placing_.start = reorg_pick_;
              reorg_placing_.u_hat.setZero();
              reorg_placing_.peg_in_hole = true;
            }
          }
          enter(resume_ == Phase::kMoveToStart && carrying_ ? Phase::kLift : Phase::kLocateConveyor, t);
          if (phase_ == Phase::kLift) start_p2p(ref_.pose);
        }
        break;
    }

  // Slip: carrying and the fingers close past the item → it fell out (seed issue: detect and re-pick).
  // cellmate/safety/grasp_monitor.hpp: narrower than grasp_min_width_m for slip_debounce_s.
  safety::GraspMonitor::Input gin;
  gin.time_s = t;
  gin.armed = carrying_ && (phase_ == Phase::kLift || phase_ == Phase::kMoveToStart || phase_ == Phase::kDescendBox ||
                            phase_ == Phase::kYield);
  gin.width_m = width;
  safety::GraspMonitor::Output gout;
  if (grasp_monitor_.step(gin, gout) == safety::GraspStatus::kSlipped) {
    ++slips_;
    ++failed_;
    carrying_ = false;
    drop_reorganize_entry();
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
  // Done when full for max_hold_s (if set) — also with a shell in the gripper: picked while there was room, its
  // place taken by the co-worker's items meanwhile (box_filling.yaml seed 2). It stays held (accounted for).
  if (p_.max_hold_s && holding_full_ && full_since_ >= 0 && t - full_since_ > *p_.max_hold_s && !done_ &&
      (!carrying_ || !p_.reorganize)) {
    done_ = true;
    if (carrying_) out.emit(hal::EventKind::kTaskState, "box full: done, holding a shell that has no place left");
  }

  // Control: the adaptive impedance along û in "Place" only (seed 000 §3.5), isotropic elsewhere.
  cin_.desired_pose = paused_ ? hold_pose_ : ref_.pose;
  cin_.desired_twist = paused_ ? Vec6::Zero() : ref_.twist;
  cin_.mode = p_.adaptive_impedance ? control::ImpedanceMode::kAdaptive : control::ImpedanceMode::kStiff;
  cin_.motion_vector.reset();
  if (phase_ == Phase::kPlace && !paused_ && ref_.motion_vector) cin_.motion_vector = ref_.motion_vector;
  // The held shell's weight (libfranka's setLoad): uncompensated, k_low = 200 N/m across û let the 1.5 N shell
  // sag the tool 7 mm while sliding (measured z 0.789 against 0.797 desired, box_filling.yaml seed 7).
  cin_.load_wrench.setZero();
  if (carrying_) cin_.load_wrench[2] = p_.item_mass_kg * 9.81;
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
  // Known occupied: evidence above the prior (OP > 0.5); a cell still at the prior (never seen, or its evidence
  // cancelled) is unknown and counted apart, not as occupied.
  int occupied = 0, unknown = 0;
  for (float v : grid_.probabilities()) occupied += v > 0.5f, unknown += v == 0.5f;
  const double cells = double(std::max(1, grid_.rows() * grid_.cols()));
  std::vector<Metric> m{
      {"items_placed_by_robot", double(placed_), ""},
      {"placements_failed", double(failed_), ""},
      {"empty_grasps", double(empty_grasps_), ""},
      {"wide_grasps", double(wide_grasps_), ""},
      {"slips", double(slips_), ""},
      {"items_set_aside", double(set_aside_count_), ""},
      {"layers_started", double(layers_), ""},
      {"force_aborts", double(aborts_), ""},
      {"cycle_time_mean", placed_ ? cycle_sum_ / placed_ : 0.0, "s"},
      {"cycle_time_max", cycle_max_, "s"},
      {"max_contact_force", max_force_, "N"},
      {"max_force_any_phase", max_force_any_, "N"},
      {"max_contact_force_raw", max_force_raw_, "N"},
      {"max_force_any_phase_raw", max_force_any_raw_, "N"},
      {"pauses", double(pauses_), ""},
      {"time_paused", paused_time_, "s"},
      {"time_holding_box_full", full_time_, "s"},
      {"fill_ratio_grid", occupied / cells, ""},
      {"grid_unknown_share", unknown / cells, ""},
      {"separation_stops", double(ssm_stops_), ""},
      {"yields_to_coworker", double(yields_), ""},
      {"time_stopped_separation", ssm_stopped_time_, "s"},
      {"min_separation_tracked", min_separation_ < 1e8 ? min_separation_ : -1.0, "m"},
      {"box_full", done_ && !p_.reorganize ? 1.0 : 0.0, ""},
      {"free_item_slots_initial", double(slots_initial_), ""},
      {"free_item_slots_last", double(slots_last_), ""},
  };
  if (p_.reorganize) {
    m.push_back({"items_reorganized", double(reorganized_), ""});
    m.push_back({"all_reorganized", done_ ? 1.0 : 0.0, ""});
    m.push_back({"reorganize_start_fallbacks", double(reorg_start_fallbacks_), ""});
    m.push_back({"reorganize_goal_item_picks", double(blocked_goal_picks_), ""});
    m.push_back({"items_from_grid", double(grid_items_added_), ""});  // most the grid added to Hough's in a plan
    m.push_back({"items_left_in_place", double(adopted_), ""});       // no room for a pad: counted as reorganized
  }
  for (int i = 0; i < std::min(placed_, int(cycles_.size())); ++i)
    m.push_back({"cycle_time_item_" + std::to_string(i + 1), cycles_[std::size_t(i)], "s"});
  return m;
}

const char* BoxFillingCell::failure() const noexcept {
  if (depth_slot_ < 0) return "the scenario has no image stream for the box depth camera (role box_depth)";
  if (grey_slot_ < 0) return "the scenario has no image stream for the box grey camera (role box_grey)";
  if (depth_stamp_ < 0) return "no frame from the box depth camera ever arrived";
  if (!box_seen_) return "the box was never found in the depth image";
  return nullptr;
}

}  // namespace cellmate::cells
