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

// The finger closing axis (world, horizontal) of the lowest pad cost over 12 axes every 15° in the grid plane
// (cost(phi), phi from the grid's x axis); among near-equals (±0.05) the least wrist turn from `current_axis`, and
// the sign kept within ±90° of it (an axis and its opposite are one grasp). `cost_out`: the chosen axis' cost.
/// The closing axes a pad search tries (grid angles): `fixed` and 90° from it, or 12 angles 15° apart.
struct ClosingAxes {
  std::array<double, 12> phi{};
  int n = 0;
  explicit ClosingAxes(const std::optional<double>& fixed) noexcept {
    n = fixed ? 2 : 12;
    for (int k = 0; k < n; ++k) phi[std::size_t(k)] = fixed ? *fixed + k * 0.5 * M_PI : k * M_PI / 12.0;
  }
  std::span<const double> span() const noexcept { return {phi.data(), std::size_t(n)}; }
};

template <class Cost>
Vec3 lowest_cost_finger_axis(const Mat3& world_R_grid, const Vec3& current_axis, Cost&& cost, double& cost_out,
                             const ClosingAxes& axes = ClosingAxes(std::nullopt)) noexcept {
  Vec3 cur = current_axis;
  cur.z() = 0;
  if (cur.norm() < 1e-6) cur = Vec3::UnitY();
  cur.normalize();
  const Vec3 cur_grid = world_R_grid.transpose() * cur;
  const double cur_phi = std::atan2(cur_grid.y(), cur_grid.x());
  double best = 1e9, best_turn = 1e9, best_phi = cur_phi;
  for (const double phi : axes.span()) {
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
    case Phase::kGraspSettle:
      return "grasp: settle";
    case Phase::kLift:
      return "lift";
    case Phase::kMoveToStart:
      return "move to start pose";
    case Phase::kDescendBox:
      return "descend into the box";
    case Phase::kProbeLanding:
      return "probe the landing";
    case Phase::kRelieve:
      return "relieve preload";
    case Phase::kPlace:
      return "place (slide along u)";
    case Phase::kReleaseRelieve:
      return "release: relieve the press";
    case Phase::kRelease:
      return "release";
    case Phase::kRetreat:
      return "retreat";
    case Phase::kBackOff:
      return "back off";
    case Phase::kYield:
      return "yield to the co-worker";
    case Phase::kAsideApproach:
      return "set the item aside: approach";
    case Phase::kAsideDescend:
      return "set the item aside: descend";
    case Phase::kAsideOpen:
      return "set the item aside: open";
    case Phase::kAsideUp:
      return "set the item aside: up";
    case Phase::kHoldFull:
      return "hold: box full";
    case Phase::kPark:
      return "park beside the box";
    case Phase::kDetect:
      return "detect items";
    case Phase::kPaused:
      return "paused";
  }
  return "?";
}

// The parts sized by the box: its detector, the occupancy grid over its inside, the items detector (its walls).
// Made in create() from the given box, and again in perceive() once measure_box's measurement settled.
Result<BoxFillingCell::BoxParts> BoxFillingCell::make_box_parts(const BoxFillingParams& p) {
  if (!(inner_length(p) > p.item_diameter_m) || !(inner_width(p) > p.item_diameter_m))
    return make_error(ErrorCode::kInvalidArgument, "box_filling: the box's inside is smaller than one item");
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
  gs.min_occupied_fraction = p.grid_occupied_fraction;
  gs.partial_cell_min = p.grid_partial_cell;
  gs.wall_margin_m = std::min(gs.wall_margin_m, 0.45 * p.resolution_m);  // must stay under half a cell (finer grids)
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
  perception::ItemsDetectorParams ip = p.items;
  ip.wall_thickness_m = p.box_wall_m;
  ip.fallback_top_height_m = p.item_height_m;  // the grey camera's frames have no depth of their own size
  auto items = perception::ItemsDetector::create(ip);
  if (!items) return items.error();
  return BoxParts{std::move(*box), std::move(*grid), std::move(*items)};
}

Result<std::unique_ptr<BoxFillingCell>> BoxFillingCell::create(const robot::RobotModel& model,
                                                               const BoxFillingParams& p) {
  if (!(p.item_diameter_m > 0) || !(p.item_height_m > 0))
    return make_error(ErrorCode::kInvalidArgument, "box_filling: item size must be > 0");
  if (const char* why = perception::validate(p.layer))
    return make_error(ErrorCode::kInvalidArgument, std::string("box_filling: layer: ") + why);
  if (p.layer_frames < 1) return make_error(ErrorCode::kInvalidArgument, "box_filling: layer_frames must be >= 1");
  if (p.depth_stride < 1) return make_error(ErrorCode::kInvalidArgument, "box_filling: depth_stride must be >= 1");
  if (p.exact_fallback && !p.refine_from_items)  // the search uses refine_from_items' detections
    return make_error(ErrorCode::kInvalidArgument, "box_filling: exact_fallback needs refine_from_items: true");
  if (Status st = control::CartesianImpedance::validate_params(p.impedance); !st) return st.error();
  if (p.measure_box)
    if (Status st = perception::validate(p.box_measurer); !st)
      return make_error(ErrorCode::kInvalidArgument, "box_filling: box_measurer: " + st.error().message);
  auto parts = make_box_parts(p);
  if (!parts) return parts.error();
  auto conv = perception::ConveyorLocalizer::create(p.conveyor);
  if (!conv) return conv.error();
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
  auto measurer = perception::BoxMeasurer::create(p.box_measurer);
  if (!measurer) return make_error(ErrorCode::kInvalidArgument, "box_filling: " + measurer.error().message);
  // The people (people_source): the detection pipeline on the people cameras, watching the arm with its TCP.
  std::optional<PeopleSafety> people;
  if (p.people_source == PeopleSource::kPerceived) {
    if (p.people_depth_sensor.empty() || p.people_thermal_sensor.empty())
      return make_error(ErrorCode::kInvalidArgument,
                        "box_filling: people_source perceived needs a depth camera (role people_depth) and a thermal "
                        "camera (role people_thermal); or people_source: oracle");
    PeopleSafetyParams pp;
    pp.source = PeopleSource::kPerceived;
    pp.depth_sensors.push_back(p.people_depth_sensor);
    if (!p.people_depth2_sensor.empty()) pp.depth_sensors.push_back(p.people_depth2_sensor);
    pp.thermal_sensor = p.people_thermal_sensor;
    pp.people.stride = p.people_stride;
    pp.people.cluster.min_points = p.people_min_cluster_points;
    pp.people.person_min_C = p.people_min_temperature_C;
    pp.max_frame_age_s = p.people_max_frame_age_s;
    pp.box_pad_px = 3.0;
    pp.ssm.adaptive = p.people_adaptive;
    pp.ssm.ssm.nu = p.people_nu;
    pp.rated_speed_m_per_s = p.people_rated_speed_m_per_s;
    pp.ssm.ssm.sensor_uncertainty_m = p.people_sensor_uncertainty_m;
    pp.ssm.ssm.intrusion_distance_m = p.people_intrusion_m;
    pp.ssm.max_points_age_s = p.people_max_frame_age_s;
    auto ps = PeopleSafety::create(pp, {m});
    if (!ps) return make_error(ps.error().code, "box_filling: people: " + ps.error().message);
    people.emplace(std::move(*ps));
  }
  std::unique_ptr<BoxFillingCell> cell(new BoxFillingCell(m, p, std::move(*parts), std::move(*measurer),
                                                          std::move(*conv), std::move(*sep), *guard, *grasp));
  if (people) cell->people_.emplace(std::move(*people));
  return cell;
}

BoxFillingCell::BoxFillingCell(const robot::RobotModel& model, const BoxFillingParams& p, BoxParts parts,
                               perception::BoxMeasurer measurer, perception::ConveyorLocalizer conveyor,
                               safety::SeparationMonitor separation, safety::ForceGuard force_guard,
                               safety::GraspMonitor grasp_monitor)
    : model_(model),
      p_(p),
      controller_(model_, p.impedance),
      box_(std::move(parts.box)),
      measurer_(std::move(measurer)),
      grid_(std::move(parts.grid)),
      conveyor_(std::move(conveyor)),
      items_(std::move(parts.items)),
      grid_items_(grid_.rows(), grid_.cols(), grid_.resolution_m(),
                  [&] {
                    perception::GridItemsParams gp;
                    gp.item_diameter_m = p.item_diameter_m;
                    return gp;
                  }()),
      separation_monitor_(std::move(separation)),
      force_guard_(force_guard),
      grasp_monitor_(grasp_monitor),
      og_work_(grid_.probabilities().size(), 0.0f),
      og_plan_(grid_.probabilities().size(), 0.0f) {
  s_.reorg.og_star.assign(grid_.probabilities().size(), 0.0f);
  s_.perception.box_measured = !p.measure_box;
  // Full carving (reorganize, goal_finger_yaw) is always on; fill mode's carves only while holding a full box
  // (create()).
  grid_.set_carving(grid_.spec().carve_wall_shadow);
}

void BoxFillingCell::start(const hal::CellInputs& in, hal::CellOutputs& out) {
  out.commands.resize(1);
  out.telemetry.robots.resize(1);
  s_.perception.depth_slot = find_image(in, p_.depth_sensor);
  s_.perception.grey_slot = find_image(in, p_.grey_sensor);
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
  s_.fsm.hold_pose = robot::tool_pose(model_, cin_.q);
  s_.fsm.ref.pose = s_.fsm.hold_pose;
  s_.fsm.ref.twist.setZero();
  cout_.tau = JointVector::Zero(n);
  // Sizes buffers of the controller and planner outside step().
  controller_.step(cin_, cout_);
  controller_.reset();
  enter(Phase::kLocateConveyor, in.time_s);
  out.task_state = task_label();
}

const char* BoxFillingCell::task_label() const noexcept {
  // The three FSM states of seed 000 §3.5 (the report shades them like Fig. 9), and the holds beside them.
  if (s_.fsm.done)
    return p_.reorganize     ? "done: all items reorganized"
           : s_.fsm.carrying ? "done: box full (holding a shell)"
                             : "done: box full";
  if (s_.fsm.phase == Phase::kPaused) return "paused";
  if (s_.fsm.holding_full) return "holding: box full";
  if (p_.reorganize && s_.reorg.all_reorganized &&
      (s_.fsm.phase == Phase::kLocateConveyor || s_.fsm.phase == Phase::kPark || s_.fsm.phase == Phase::kDetect))
    return "holding: all reorganized";
  switch (s_.fsm.phase) {
    case Phase::kLocateConveyor:
    case Phase::kApproachPick:
    case Phase::kDescendPick:
    case Phase::kGrasp:
    case Phase::kGraspSettle:
    case Phase::kLift:
    case Phase::kPark:
    case Phase::kDetect:
      return p_.reorganize ? "pick from box" : "pick from conveyor";
    case Phase::kMoveToStart:
    case Phase::kDescendBox:
    case Phase::kProbeLanding:
      return "move to start pose";
    case Phase::kRelieve:
    case Phase::kPlace:
    case Phase::kReleaseRelieve:
    case Phase::kRelease:
      return "place";
    case Phase::kRetreat:
    case Phase::kBackOff:
    case Phase::kAsideApproach:
    case Phase::kAsideDescend:
    case Phase::kAsideOpen:
    case Phase::kAsideUp:
      return "retreat";
    case Phase::kYield:
      return "yield to the co-worker";
    case Phase::kHoldFull:  // holding_full is set whenever the FSM is in kHoldFull (returned above)
      return "holding: box full";
    case Phase::kPaused:
      return "paused";
  }
  return "?";
}

void BoxFillingCell::enter(Phase ph, double t) noexcept {
  // Reorganize mode: a new park (and settle) on every new kLocateConveyor.
  if (ph == Phase::kLocateConveyor) s_.reorg.parked_since = -1;
  s_.fsm.phase = ph;
  s_.fsm.t0 = t;
  s_.fsm.pre_descended = false;
  s_.fsm.room_checked = false;
  s_.fsm.waiting_room = false;
}

bool BoxFillingCell::pre_descend(double contact_z) noexcept {
  // Fast to fast_descent_margin_m above where contact is expected, so that only the last centimetres run at the
  // guarded contact speed (3 cm/s over the whole 10–18 cm approach took 3.3 s at the belt and 5–6 s into the box,
  // measured in box_filling.yaml). The contact motion still watches the force from there on.
  if (s_.fsm.pre_descended) return false;
  s_.fsm.pre_descended = true;
  Iso3 near = s_.fsm.ref.pose;
  near.translation().z() = contact_z + p_.fast_descent_margin_m;
  if (near.translation().z() > s_.fsm.ref.pose.translation().z() - 0.01) return false;  // already close
  return start_p2p(near);
}

double BoxFillingCell::release_width() const noexcept {
  // Opening fully (80 mm) moves each pad 10 mm out of a 60 mm grasp and pushes the neighbours and the walls the
  // pads touch; release_extra_m (5 mm a side) is enough to lift the pads off the item.
  return std::min(p_.gripper_open_m, p_.item_diameter_m + p_.release_extra_m);
}

void BoxFillingCell::drop_reorganize_entry() noexcept {
  // A pick that did not end in a placement: its goal must not stay in the reorganized set.
  if (s_.reorg.entry >= 0 && s_.reorg.entry < s_.reorg.state.count) {
    s_.reorg.state.items[std::size_t(s_.reorg.entry)] = s_.reorg.state.items[std::size_t(s_.reorg.state.count - 1)];
    --s_.reorg.state.count;
  }
  s_.reorg.entry = -1;
}

bool BoxFillingCell::start_p2p(const Iso3& to) noexcept {
  return bool(planner_.point_to_point(s_.fsm.ref.pose, to, s_.fsm.tau, p_.limits));
}

bool BoxFillingCell::start_up(double dz) noexcept {
  Iso3 up = s_.fsm.ref.pose;
  up.translation().z() += dz;
  return start_p2p(up);
}

bool BoxFillingCell::start_contact(const Vec3& direction, double force_N, planning::ThresholdMode mode,
                                   double travel_m) noexcept {
  planning::ContactMotionParams cp;
  cp.direction = direction;
  cp.speed_m_per_s = p_.contact_speed_m_per_s;
  cp.force_threshold_N = force_N;
  cp.mode = mode;
  cp.max_travel_m = travel_m;
  // Sliding (kPerAxis): a 1 ms spike of 12.8 N as a shell met a neighbour's flank stopped the Fig. 10 slide before
  // the compliance across û could act (box_filling_fig10, session 19, coupled fingers).
  cp.debounce_s = mode == planning::ThresholdMode::kPerAxis ? p_.place_debounce_s : 0.0;
  if (mode == planning::ThresholdMode::kPerAxis && s_.perception.world_T_grid.linear().allFinite()) {
    // The box's borders are the axes that stop (seed 000's box stood square to the robot; a turned box's do not
    // lie along the world's): its yaw, as a rotation about the vertical.
    const Vec3 bx = s_.perception.world_T_grid.linear().col(0);
    if (std::hypot(bx.x(), bx.y()) > 0.5)
      cp.axes = Eigen::AngleAxisd(std::atan2(bx.y(), bx.x()), Vec3::UnitZ()).toRotationMatrix();
  }
  cp.timeout_s = travel_m / p_.contact_speed_m_per_s + 5.0;
  return bool(planner_.contact(s_.fsm.ref.pose, s_.fsm.bias, s_.fsm.tau, cp));
}

void BoxFillingCell::measure_box(const perception::DepthSpan& depth, const perception::PinholeCamera& cam,
                                 hal::CellOutputs& out) {
  ++s_.perception.measure_frames;
  const perception::BoxMeasurement& m = measurer_.measure(depth, cam);
  if (!m.found || !m.settled || !m.wall_valid || m.perimeter_coverage < 0.85 ||
      !std::all_of(m.corner_supported.begin(), m.corner_supported.end(), [](bool b) { return b; }))
    return;
  BoxFillingParams q = p_;
  q.box_length_m = m.length_m, q.box_width_m = m.width_m, q.box_height_m = m.height_m;
  q.box_wall_m = m.wall_m;
  q.table_z_m = m.table_z_m;
  auto parts = make_box_parts(q);
  if (!parts) {  // e.g. an inside smaller than one item: said once, measured again on the next frames
    if (s_.perception.measure_frames % 300 == 1)
      out.emit(hal::EventKind::kInfo, "box measured but not usable: %s", parts.error().message.c_str());
    return;
  }
  p_.box_length_m = q.box_length_m, p_.box_width_m = q.box_width_m, p_.box_height_m = q.box_height_m;
  p_.box_wall_m = q.box_wall_m, p_.table_z_m = q.table_z_m;
  box_ = std::move(parts->box);
  grid_ = std::move(parts->grid);
  items_ = std::move(parts->items);
  perception::GridItemsParams gp;
  gp.item_diameter_m = p_.item_diameter_m;
  grid_items_ = perception::GridItemsFinder(grid_.rows(), grid_.cols(), grid_.resolution_m(), gp);
  og_work_.assign(grid_.probabilities().size(), 0.0f);
  og_plan_.assign(grid_.probabilities().size(), 0.0f);
  s_.reorg.og_star.assign(grid_.probabilities().size(), 0.0f);
  grid_.set_carving(grid_.spec().carve_wall_shadow);
  s_.perception.box_measured = true;
  out.emit(hal::EventKind::kInfo,
           "box measured from depth: outer %.3f x %.3f x %.3f m, wall %.1f mm, bench top at %.3f m (%d frames, "
           "median of %d); %d places for %.0f mm items",
           m.length_m, m.width_m, m.height_m, 1e3 * m.wall_m, m.table_z_m, s_.perception.measure_frames, m.frames_fused,
           placing::packing_places(inner_length(p_), inner_width(p_), p_.item_diameter_m), 1e3 * p_.item_diameter_m);
}

void BoxFillingCell::perceive(const hal::CellInputs& in, hal::CellOutputs& out) {
  if (people_) people_perceive(in);
  if (s_.perception.depth_slot >= 0) {
    const hal::ImageView& raw = in.images[std::size_t(s_.perception.depth_slot)];
    const bool fresh = raw.valid && raw.stamp_s != s_.perception.depth_stamp;
    const hal::ImageView v = fresh ? perception::decimated_depth(raw, p_.depth_stride, depth_scratch_) : raw;
    if (fresh) {
      s_.perception.depth_stamp = v.stamp_s;
      const perception::PinholeCamera cam = perception::camera_from_view(v);
      s_.perception.world_T_camera = v.O_T_C;
      // The box's size first (measure_box): until it is known, nothing is detected (box_.last() is "no frame yet").
      if (!s_.perception.box_measured) measure_box(perception::depth_span(v), cam, out);
      const perception::BoxDetection& det =
          s_.perception.box_measured ? box_.detect(perception::depth_span(v), cam) : box_.last();
      const bool was_found = s_.perception.box_found;
      s_.perception.box_found = det.pose_valid;
      s_.perception.box_static = det.found;
      if (s_.perception.box_found) {
        s_.perception.world_T_box = det.world_T_box;
        // Σ_B of the detector (bottom centre on the table) → the grid frame (inner bottom corner, on the current
        // layer).
        s_.perception.world_T_grid =
            det.world_T_box * Eigen::Translation3d(-0.5 * inner_length(p_), -0.5 * inner_width(p_),
                                                   p_.box_wall_m + s_.perception.layer_z);
        if (s_.perception.box_static) {
          perception::DepthFrameView f;
          f.depth =
              std::span<const float>(static_cast<const float*>(v.data), std::size_t(v.width) * std::size_t(v.height));
          f.width = v.width, f.height = v.height;
          f.fx = v.fx, f.fy = v.fy, f.cx = v.cx, f.cy = v.cy;
          f.world_T_camera = v.O_T_C;
          f.world_T_box = s_.perception.world_T_grid;
          if (grid_.update(f) == perception::OccupancyUpdateResult::kOk) ++s_.perception.grid_frames;
          // A new layer while the box is full: the grid starts again on it (layer.hpp).
          if (!p_.reorganize && p_.new_layers && s_.fsm.holding_full) {
            perception::SurfaceParams sp = p_.layer;
            sp.probe_height_m = p_.item_height_m;
            const perception::SurfaceEstimate e = perception::estimate_surface(
                perception::depth_span(v), cam, s_.perception.world_T_grid, inner_length(p_), inner_width(p_), sp);
            const double room = (p_.box_height_m - p_.box_wall_m) - (s_.perception.layer_z + e.height_m);
            const bool layer = e.flat && e.height_m >= 0.5 * p_.item_height_m && room >= p_.item_height_m;
            s_.perception.layer_frames = layer ? s_.perception.layer_frames + 1 : 0;
            if (s_.perception.layer_frames >= p_.layer_frames) {
              s_.perception.layer_z += e.height_m;
              s_.perception.layer_frames = 0;
              ++s_.metrics.layers;
              grid_.reset();
              out.emit(hal::EventKind::kInfo,
                       "new layer %.0f mm above the box floor (%.0f%% of %d samples flat): filling it",
                       1e3 * s_.perception.layer_z, 100.0 * e.fraction, e.samples);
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
      if (s_.perception.grasp_found) {
        const perception::DepthSpan ds = perception::depth_span(v);
        const double top = s_.perception.world_T_grasp.translation().z() + 0.5 * p_.item_height_m;
        const Vec3 axis = s_.perception.world_T_grasp.linear().col(1);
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
        const Vec3 c = s_.perception.world_T_grasp.translation() + Vec3(0, 0, 0.5 * p_.item_height_m);
        const double rim = 0.5 * p_.item_diameter_m;
        double hc = 0;  // the centre, read once: the item check and the blocked view
        const bool centre_seen = height_at(c, hc);
        const bool present = centre_seen && top_height(hc) && is_top(c + (rim - 0.008) * axis) &&
                             is_top(c - (rim - 0.008) * axis) && is_low(c + (rim + 0.010) * axis) &&
                             is_low(c - (rim + 0.010) * axis);
        s_.perception.item_frames = present ? s_.perception.item_frames + 1 : 0;
        // A wait for an item that does not come is said once (a shell pushed off the grasp point, e.g. by a pad,
        // or an empty belt), so the log shows why the arm stands still; again after an item was seen.
        if (present) {
          s_.perception.no_item_since = -1, s_.perception.no_item_reported = false;
        } else if (active() == Phase::kLocateConveyor && !s_.fsm.holding_full && !s_.fsm.carrying) {
          if (s_.perception.no_item_since < 0) s_.perception.no_item_since = v.stamp_s;
          if (!s_.perception.no_item_reported && v.stamp_s - s_.perception.no_item_since >= p_.no_item_event_s) {
            const bool partial =
                (centre_seen && top_height(hc)) || is_top(c + (rim - 0.008) * axis) || is_top(c - (rim - 0.008) * axis);
            out.emit(hal::EventKind::kInfo, "no item between the pads at the pick point for %.0f s%s: waiting",
                     p_.no_item_event_s, partial ? " (an item lies off the grasp point)" : "");
            s_.perception.no_item_reported = true;
          }
        } else {
          s_.perception.no_item_since = -1;  // busy elsewhere: the wait starts when the arm is back above the belt
        }
        // Something well above an item top over the pick point: the arm between it and the camera.
        s_.perception.pick_view_blocked = centre_seen && hc > top + 0.05;
      }
      (void)was_found;
      s_.perception.box_seen = s_.perception.box_seen || s_.perception.box_found;
      // The log says "lost" only after the box stayed lost for box_event_debounce_s (the arm above the box
      // hides it every cycle), and "found" again only after a "lost".
      if (s_.perception.box_found) {
        s_.perception.box_lost_since = -1;
        if (!s_.perception.box_reported)
          out.emit(hal::EventKind::kInfo, "box found (%s)", det.reason), s_.perception.box_reported = true;
      } else {
        if (s_.perception.box_lost_since < 0) s_.perception.box_lost_since = v.stamp_s;
        if (s_.perception.box_reported && v.stamp_s - s_.perception.box_lost_since >= p_.box_event_debounce_s) {
          out.emit(hal::EventKind::kInfo, "box lost for %.1f s (%s)", v.stamp_s - s_.perception.box_lost_since,
                   det.reason);
          s_.perception.box_reported = false;
        }
      }
      if (s_.perception.grid_frames % 15 == 1) {  // the grid on the log at 2 Hz
        hal::GridView& g = out.telemetry.grid;
        g.probability = grid_.probabilities().data();
        g.rows = grid_.rows(), g.cols = grid_.cols();
        g.resolution_m = grid_.resolution_m();
        g.O_T_grid = s_.perception.world_T_grid;
        g.stamp_s = v.stamp_s;
        g.version = ++s_.perception.grid_version;
      }
    }
  }
  if (p_.reorganize) {
    if (s_.perception.grey_slot >= 0 && active() == Phase::kDetect && !s_.reorg.ready && s_.reorg.parked_since >= 0 &&
        s_.perception.box_found && s_.perception.box_static && s_.perception.grid_frames > 5) {
      const hal::ImageView& v = in.images[std::size_t(s_.perception.grey_slot)];
      if (v.valid && v.stamp_s != s_.reorg.stamp && v.stamp_s >= s_.reorg.parked_since + p_.reorganize_settle_s) {
        s_.reorg.stamp = v.stamp_s;
        plan_reorganize(v, out);
      }
    }
    return;  // no conveyor in this mode
  }
  const Phase a = active();
  if (p_.refine_from_items && s_.perception.grey_slot >= 0) {
    // The items seen while the arm is away from the box and the view static, every 5th grey frame (2 Hz at 10 Hz).
    // Away: not going into the box, and the TCP not above it (15 cm around: the links near the tool) or at the
    // clear-view pose (the yield pose: 25 cm from the box's centre towards the base, which the camera above the box
    // sees beside the box, not over it). Without the latter a plan right after a yield had no items seen and its
    // peg-in-hole goal was not refined: it came down on a neighbour (box_filling seed 12, 3 times; session 19).
    const bool entering = a == Phase::kMoveToStart || a == Phase::kDescendBox || a == Phase::kProbeLanding ||
                          a == Phase::kRelieve || a == Phase::kPlace || a == Phase::kReleaseRelieve ||
                          a == Phase::kRelease;
    const Vec3 tool = kin_.world_T_tool.translation();
    // kHoldFull counts as away wherever the arm holds (session 18's rule for exact_fallback, which looks while
    // holding): the session 20 campaign ran so, and without it the main job's seed 7 gave 9 places instead of 10.
    const bool away =
        !entering && cin_.valid &&
        (a == Phase::kHoldFull || !over_box(tool, 0.15) || (tool - clear_view_pose().translation()).norm() < 0.03);
    if (!s_.perception.box_static) s_.seen.valid = false;
    const hal::ImageView& v = in.images[std::size_t(s_.perception.grey_slot)];
    if (away && s_.perception.box_found && s_.perception.box_static && s_.perception.grid_frames > 5 && v.valid &&
        v.stamp_s != s_.seen.stamp) {
      s_.seen.stamp = v.stamp_s;
      if (!s_.seen.valid || ++s_.seen.frames >= 5) detect_seen_items(v);
    }
  }
  // The marker is looked at above the belt (also while holding a full box there, empty-handed).
  if (s_.perception.grey_slot >= 0 && (a == Phase::kLocateConveyor || (a == Phase::kHoldFull && !s_.fsm.carrying))) {
    const hal::ImageView& v = in.images[std::size_t(s_.perception.grey_slot)];
    if (v.valid && v.stamp_s != s_.perception.grey_stamp) {
      s_.perception.grey_stamp = v.stamp_s;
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
        const Vec3 ref =
            (s_.perception.marker_locked ? s_.perception.world_T_grasp : s_.perception.marker_candidate).translation();
        const bool agrees = (p - ref).norm() <= p_.marker_tolerance_m;
        if (!s_.perception.marker_locked) {
          if (s_.perception.marker_agree > 0 && agrees) {
            ++s_.perception.marker_agree;
            s_.perception.marker_candidate.translation() += (p - ref) / double(s_.perception.marker_agree);
          } else {
            s_.perception.marker_agree = 1;
            s_.perception.marker_candidate = det.world_T_grasp;
          }
          if (s_.perception.marker_agree >= p_.marker_lock_frames) {
            s_.perception.marker_locked = true;
            s_.perception.world_T_grasp = s_.perception.marker_candidate;
            s_.perception.marker_outliers = 0;
          }
        } else if (agrees) {
          s_.perception.marker_outliers = 0;
        } else {
          const bool same_outlier = s_.perception.marker_outliers > 0 &&
                                    (p - s_.perception.marker_candidate.translation()).norm() <= p_.marker_tolerance_m;
          if (!same_outlier) s_.perception.marker_candidate = det.world_T_grasp;
          s_.perception.marker_outliers = same_outlier ? s_.perception.marker_outliers + 1 : 1;
          if (s_.perception.marker_outliers >= p_.marker_lock_frames) {
            out.emit(
                hal::EventKind::kInfo, "conveyor marker moved by %.0f mm: new pick pose",
                1e3 *
                    (s_.perception.marker_candidate.translation() - s_.perception.world_T_grasp.translation()).norm());
            s_.perception.world_T_grasp = s_.perception.marker_candidate;
            s_.perception.marker_outliers = 0;
          }
        }
      }
      s_.perception.grasp_found = s_.perception.marker_locked;
      if (plausible && s_.perception.marker_locked) s_.perception.grasp_stamp = v.stamp_s;
    }
  }
}

bool BoxFillingCell::plan_place(double t, hal::CellOutputs& out, bool move) noexcept {
  // OG, with the starts where a held item came down on something marked occupied (a high landing, on_descend_box()).
  std::span<const float> og = grid_.probabilities();
  if (s_.fsm.blocked_count > 0) {
    std::copy(og.begin(), og.end(), og_plan_.begin());
    const double res = grid_.resolution_m(), rad = 0.5 * p_.item_diameter_m;
    for (int i = 0; i < s_.fsm.blocked_count; ++i) {
      const Vec2& b = s_.fsm.blocked_starts[std::size_t(i)];
      for (int row = 0; row < grid_.rows(); ++row)
        for (int col = 0; col < grid_.cols(); ++col)
          if ((Vec2((col + 0.5) * res, (row + 0.5) * res) - b).norm() < rad)
            og_plan_[std::size_t(row * grid_.cols() + col)] = 1.0f;
    }
    og = og_plan_;
  }
  placing::PlacingInput pin;
  pin.grid = {grid_.rows(), grid_.cols(), grid_.resolution_m(), og};
  pin.item_diameter_m = p_.item_diameter_m;
  placing::PlacingResult r = placing::compute_placing(pin, s_.fsm.placing);
  s_.fsm.place_phi_set = false;
  bool exact = false;
  if (r == placing::PlacingResult::kNoFreeSubgrid && p_.exact_fallback && !p_.reorganize && s_.seen.valid &&
      exact_place(out)) {
    r = placing::PlacingResult::kOk;
    exact = true;
  }
  if (r == placing::PlacingResult::kNoFreeSubgrid) {
    if (!s_.fsm.holding_full)
      out.emit(hal::EventKind::kInfo, "no free subgrid for a %.0f mm item: holding", 1e3 * p_.item_diameter_m);
    s_.fsm.holding_full = true;
    grid_.set_carving(true);  // look into the shadows for room (create())
    s_.metrics.slots_last = 0;
    if (s_.fsm.full_since < 0) s_.fsm.full_since = t;
    return false;
  }
  if (r != placing::PlacingResult::kOk) return false;
  if (s_.fsm.holding_full)
    out.emit(hal::EventKind::kInfo, "free subgrid again (%d places): resuming", free_item_slots());
  s_.fsm.holding_full = false;
  grid_.set_carving(grid_.spec().carve_wall_shadow);
  s_.fsm.full_since = -1;
  s_.fsm.landing_probes = 0;
  s_.metrics.slots_last = free_item_slots();  // before this item: how many still fit
  if (s_.metrics.slots_initial < 0) s_.metrics.slots_initial = s_.metrics.slots_last;
  if (!exact && !p_.reorganize && p_.goal_finger_yaw && p_.start_refine_m > 0) {
    if (p_.refine_from_items && s_.seen.valid)
      refine_start_from_items(out);
    else if (!s_.fsm.placing.peg_in_hole)
      refine_start(og, out);
  }
  if (!move) return true;
  return go_to_place(t, out);
}

bool BoxFillingCell::go_to_place(double t, hal::CellOutputs& out) noexcept {
  // Eq. (10): T_I^R = T_C^R · T_B^C · T_I^B — the item's start pose in the robot's base frame, from the
  // camera's calibration (T_C^R), the box detection (T_B^C) and Alg. 1's start (T_I^B, grid frame B).
  const Iso3 R_T_C = model_.base().inverse() * s_.perception.world_T_camera;
  const Iso3 C_T_B = s_.perception.world_T_camera.inverse() * s_.perception.world_T_grid;
  Iso3 B_T_I = Iso3::Identity();
  const Vec2 start = s_.fsm.placing.start + p_.place_error_m;  // place_error_m: 0 unless an experiment injects it
  B_T_I.translation() = Vec3(start.x(), start.y(), 0.0);
  const Iso3 R_T_I = R_T_C * C_T_B * B_T_I;
  const Vec3 start_world = model_.base() * R_T_I.translation();
  const Vec3 u_grid(s_.fsm.placing.u_hat.x(), s_.fsm.placing.u_hat.y(), 0.0);
  s_.fsm.u_world = s_.perception.world_T_grid.linear() * u_grid;
  s_.fsm.place_travel = (s_.fsm.placing.goal - s_.fsm.placing.start).norm() + 0.5 * p_.item_diameter_m;
  Iso3 above = s_.fsm.ref.pose;
  if (!p_.reorganize && p_.goal_finger_yaw) {
    // Turn the round item in the fingers' grip so that the pads close along the freest axis at the goal: with
    // the belt's fixed grasp the pads came down on the neighbours and the walls the item is pushed against.
    Vec3 y = goal_finger_axis(s_.fsm.placing.goal, s_.fsm.placing.start, s_.fsm.ref.pose.linear().col(1));
    if (s_.fsm.place_phi_set) {  // refine_start(): the axis the start's pads are free on
      y = s_.perception.world_T_grid.linear() * Vec3(std::cos(s_.fsm.place_phi), std::sin(s_.fsm.place_phi), 0.0);
      if (y.dot(s_.fsm.ref.pose.linear().col(1)) < 0) y = -y;
    }
    const Vec3 z = -Vec3::UnitZ();
    above.linear().col(0) = y.cross(z);
    above.linear().col(1) = y;
    above.linear().col(2) = z;
  }
  above.translation() = start_world + Vec3(0, 0, p_.box_height_m + p_.approach_height_m);
  publish_overlay(t);
  out.emit(hal::EventKind::kInfo, "place: goal (%.3f, %.3f) start (%.3f, %.3f) u (%.2f, %.2f)%s",
           s_.fsm.placing.goal.x(), s_.fsm.placing.goal.y(), s_.fsm.placing.start.x(), s_.fsm.placing.start.y(),
           s_.fsm.placing.u_hat.x(), s_.fsm.placing.u_hat.y(), s_.fsm.placing.peg_in_hole ? " peg-in-hole" : "");
  if (p_.place_error_m.squaredNorm() > 0)
    out.emit(hal::EventKind::kInfo, "place error injected: (%.3f, %.3f) m", p_.place_error_m.x(), p_.place_error_m.y());
  return start_p2p(above);
}

Iso3 BoxFillingCell::pick_standby_pose() const noexcept {
  // Above the pick point by approach_height_m and 15 cm upstream along the belt (the grasp frame's x), in the pick
  // orientation: out of the camera's line of sight to the pick point (it looks down from above the bench).
  Iso3 standby = s_.perception.world_T_grasp;
  standby.translation() += Vec3(0, 0, p_.approach_height_m) - 0.15 * s_.perception.world_T_grasp.linear().col(0);
  return standby;
}

bool BoxFillingCell::arm_in_view() const noexcept {
  return over_box(kin_.world_T_tool.translation(), 0.05) &&
         (kin_.world_T_tool.translation() - clear_view_pose().translation()).norm() > 0.02;
}

bool BoxFillingCell::over_box(const Vec3& world_p, double margin_m) const noexcept {
  const Vec3 local = s_.perception.world_T_grid.inverse() * world_p;
  return local.x() > -margin_m && local.x() < inner_length(p_) + margin_m && local.y() > -margin_m &&
         local.y() < inner_width(p_) + margin_m;
}

Iso3 BoxFillingCell::clear_view_pose() const noexcept {
  // Beside the box towards the robot's base and above the rim: out of the camera's view of the box and of the
  // co-worker's reach into it; the orientation is kept (the held item stays as it is).
  const Vec3 centre = s_.perception.world_T_grid * Vec3(0.5 * inner_length(p_), 0.5 * inner_width(p_), 0.0);
  Vec3 away = model_.base().translation() - centre;
  away.z() = 0;
  away = away.norm() > 1e-6 ? Vec3(away.normalized()) : Vec3::Zero();
  Iso3 wait = s_.fsm.ref.pose;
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

bool BoxFillingCell::exact_place(hal::CellOutputs& out) noexcept {
  // Alg. 1's 1 cm cells see no free D×D subgrid, but the items seen (exact circles) may leave a pocket a few mm wider
  // than the item, or a disc-shaped one that no axis-aligned square of free cells covers (box_filling seed 12,
  // session 19: 13.5 mm of pad clearance between five shells): the first place (2.5 mm lattice) where the item and
  // its pads are at least exact_fallback_clearance_m clear of them and of the walls (placing::placement_clearance,
  // the allowed closing axes: the clearest of them there), on no occupied OG cell (the item's radius less 12 mm:
  // 1 cm cells) and not within 1 cm of a start where a held item already came down on something. Peg-in-hole there.
  placing::PlaceRefineInput ri;
  ri.inner_length_m = inner_length(p_), ri.inner_width_m = inner_width(p_);
  ri.item_diameter_m = p_.item_diameter_m;
  ri.items = std::span<const Vec2>(s_.seen.items.data(), std::size_t(s_.seen.count));
  const ClosingAxes axes(p_.place_finger_angle);
  const double r = 0.5 * p_.item_diameter_m, step = 0.0025;
  const std::span<const float> raw = grid_.probabilities();  // not og_plan_: its blocked starts are 6 cm discs
  double best = p_.exact_fallback_clearance_m, best_phi = 0;
  Vec2 best_c(-1, -1);
  // The first such place in Alg. 1's order (rows from the origin wall, then columns), not the clearest: the clearest
  // is a pocket's middle, and in a pocket with room for two it took both (the narrow fill box, session 20: 7 of 8).
  for (double y = r; y <= ri.inner_width_m - r + 1e-9 && best_c.x() < 0; y += step)
    for (double x = r; x <= ri.inner_length_m - r + 1e-9 && best_c.x() < 0; x += step) {
      const Vec2 c(x, y);
      bool blocked = false;
      for (int i = 0; i < s_.fsm.blocked_count; ++i)
        blocked = blocked || (c - s_.fsm.blocked_starts[std::size_t(i)]).norm() < 0.01;
      if (blocked) continue;
      // The detector misses items (2 of 10 in box_filling seed 2, touching ones): no cell of the depth grid under
      // the place may be occupied (OP below 0.65: seen content reaches it within 2 frames; unseen cells keep the
      // prior 0.5). Not "free": the floor of a pocket between shells is mostly in their shadow.
      if (!disc_below(raw, c, r - 0.012, 0.65f)) continue;
      for (const double phi : axes.span()) {
        const double cl = placing::placement_clearance(ri, c, phi);
        if (cl >= best) best = cl, best_phi = phi, best_c = c;
      }
    }
  if (best_c.x() < 0) return false;
  placing::PlacingOutput& pl = s_.fsm.placing;
  pl = placing::PlacingOutput{};
  pl.subgrid_cells = placing::subgrid_cells(p_.item_diameter_m, grid_.resolution_m());
  pl.goal = pl.start = best_c;
  pl.peg_in_hole = true;
  s_.fsm.place_phi_set = true;
  s_.fsm.place_phi = best_phi;
  ++s_.metrics.exact_places;
  out.emit(hal::EventKind::kInfo,
           "place: no free subgrid, but the items seen leave room at (%.3f, %.3f), %.1f mm clear: peg-in-hole there",
           best_c.x(), best_c.y(), 1e3 * best);
  return true;
}

bool BoxFillingCell::disc_below(std::span<const float> og, const Vec2& centre, double radius,
                                float max_op) const noexcept {
  // Every cell a point of the disc (sampled every half cell) falls in lies in the grid with OP below max_op.
  const double res = grid_.resolution_m();
  for (double a = -radius; a <= radius + 1e-9; a += 0.5 * res)
    for (double b = -radius; b <= radius + 1e-9; b += 0.5 * res) {
      if (a * a + b * b > radius * radius) continue;
      const int col = int(std::floor((centre.x() + a) / res)), row = int(std::floor((centre.y() + b) / res));
      if (row < 0 || col < 0 || row >= grid_.rows() || col >= grid_.cols()) return false;
      if (!(og[std::size_t(row * grid_.cols() + col)] < max_op)) return false;
    }
  return true;
}

void BoxFillingCell::refine_start(std::span<const float> og, hal::CellOutputs& out) noexcept {
  // The pads come down vertically beside the item at the start: a pad on a neighbour's rim holds the item above the
  // floor and the slide then carries it over the others (box_filling.yaml seed 1, t = 95 s). At the goal a pad
  // meeting a wall or neighbour sideways is taken up by the compliance across û. So: the nearest start (Alg. 1's
  // first) where the item (its radius less 2 mm) lies on free cells and, on some closing axis, both pads do; among
  // those axes the one freest at the goal. The start moves by at most start_refine_m and never past the goal.
  placing::PlacingOutput& pl = s_.fsm.placing;
  const double offset = 0.5 * p_.item_diameter_m + 0.006, r_item = 0.5 * p_.item_diameter_m - 0.002;
  const double step = 0.005, reach = p_.start_refine_m, to_goal = (pl.goal - pl.start).norm();
  const int n = int(std::floor(reach / step + 1e-9));
  const Vec2 s0 = pl.start;
  const ClosingAxes axes(p_.place_finger_angle);
  double best_d = 1e9, best_phi = 0, best_goal = 1e9;
  Vec2 best = s0;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j) {
      const Vec2 shift(i * step, j * step);
      const double d = shift.norm();
      if (d > reach + 1e-9 || d > best_d + 1e-9 || (d > 0 && d >= to_goal - 1e-9)) continue;
      const Vec2 c = s0 + shift;
      if (!disc_below(og, c, r_item, 0.2f)) continue;  // free: OP < 0.2
      for (const double phi : axes.span()) {
        if (!(pad_cost(og, c, offset, phi, false) < 0.2)) continue;
        const double g = pad_cost(og, pl.goal, offset, phi, false);
        if (d < best_d - 1e-9 || g < best_goal - 1e-9) best_d = d, best = c, best_phi = phi, best_goal = g;
      }
    }
  if (best_d > 1e8) return;  // nowhere within reach: Alg. 1's start, the axis chosen at the goal
  s_.fsm.place_phi_set = true;
  s_.fsm.place_phi = best_phi;
  if (best_d < 1e-9) return;
  pl.start = best;
  pl.u_hat = (pl.goal - pl.start).normalized();
  ++s_.metrics.start_moves;
  out.emit(hal::EventKind::kInfo, "place: start moved %.0f mm to (%.3f, %.3f): room for the pads", 1e3 * best_d,
           best.x(), best.y());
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
      s_.perception.world_T_grid.linear(), current_axis,
      [&](double phi) {
        return pad_cost(grid_.probabilities(), pick, 0.5 * p_.gripper_open_m + 0.006, phi, false) +
               0.3 * pad_cost(s_.reorg.og_star, goal, 0.5 * p_.item_diameter_m + 0.006, phi, false);
      },
      cost);
}

Vec3 BoxFillingCell::goal_finger_axis(const Vec2& goal, const Vec2& start, const Vec3& current_axis) const noexcept {
  // Fill mode: the item is already held; the closed pads at the goal on OG (walls included), the start breaking
  // ties.
  const double offset = 0.5 * p_.item_diameter_m + 0.006;
  double cost = 0;
  return lowest_cost_finger_axis(
      s_.perception.world_T_grid.linear(), current_axis,
      [&](double phi) {
        return pad_cost(grid_.probabilities(), goal, offset, phi, false) +
               0.3 * pad_cost(grid_.probabilities(), start, offset, phi, false);
      },
      cost, ClosingAxes(p_.place_finger_angle));
}

const perception::ItemsDetection& BoxFillingCell::detect_items(const hal::ImageView& v) {
  // Hough circles on the grey frame, in the detected box (seed 000 §3.1, Items detection).
  perception::BoxGeometry bg;
  bg.world_T_box = s_.perception.world_T_box;
  bg.length_m = p_.box_length_m, bg.width_m = p_.box_width_m, bg.height_m = p_.box_height_m;
  return items_.detect(perception::grey_span(v), perception::DepthSpan{}, perception::camera_from_view(v), bg);
}

void BoxFillingCell::detect_seen_items(const hal::ImageView& v) {
  BoxFillingState::SeenItems& si = s_.seen;
  si.frames = 0;
  const perception::ItemsDetection& det = detect_items(v);
  if (det.status != perception::ItemsStatus::kOk) return;
  si.count = 0;
  for (const perception::DetectedItem& it : det.items) {
    if (si.count >= int(si.items.size())) break;
    si.items[std::size_t(si.count++)] = (s_.perception.world_T_grid.inverse() * it.world_p).head<2>();
  }
  // As in plan_reorganize(): the grid's content that no detected item explains (a shell in a corner) is an item too.
  const int hough = si.count;
  grid_items_.find(grid_.probabilities(), std::span<const Vec2>(si.items.data(), std::size_t(hough)), si.items,
                   si.count);
  si.valid = true;
}

void BoxFillingCell::refine_start_from_items(hal::CellOutputs& out) noexcept {
  // placing::refine_place: the start (a peg-in-hole goal with it) moved to where the held item and its pads are
  // clearest of the items seen and the walls, on the allowed closing axes, by at most start_refine_m and never up to
  // the goal (box_filling seed 3: peg-in-hole goals 1 mm into a neighbour, "met something 76 mm above the floor").
  placing::PlacingOutput& pl = s_.fsm.placing;
  placing::PlaceRefineInput ri;
  ri.inner_length_m = inner_length(p_), ri.inner_width_m = inner_width(p_);
  ri.item_diameter_m = p_.item_diameter_m;
  ri.items = std::span<const Vec2>(s_.seen.items.data(), std::size_t(s_.seen.count));
  const ClosingAxes axes(p_.place_finger_angle);
  ri.phis = axes.span();
  ri.reach_m = p_.start_refine_m;
  if (!pl.peg_in_hole) ri.max_shift_m = (pl.goal - pl.start).norm();
  const placing::PlaceRefineOutput ro = placing::refine_place(ri, pl.start);
  s_.fsm.place_phi_set = true;
  s_.fsm.place_phi = ro.phi;
  if (ro.shift_m <= 0) return;
  pl.start = ro.place;
  if (pl.peg_in_hole)
    pl.goal = ro.place;
  else
    pl.u_hat = (pl.goal - pl.start).normalized();
  ++s_.metrics.start_moves;
  out.emit(hal::EventKind::kInfo,
           "place: %s moved %.1f mm to (%.3f, %.3f), %.1f mm clear of the items seen and the walls (was %.1f)",
           pl.peg_in_hole ? "peg-in-hole goal" : "start", 1e3 * ro.shift_m, ro.place.x(), ro.place.y(),
           1e3 * ro.clearance_m, 1e3 * ro.clearance_before_m);
}

void BoxFillingCell::plan_reorganize(const hal::ImageView& v, hal::CellOutputs& out) {
  const perception::ItemsDetection& det = detect_items(v);
  if (det.status != perception::ItemsStatus::kOk) return;
  s_.reorg.detected_count = 0;
  for (const perception::DetectedItem& it : det.items) {
    if (s_.reorg.detected_count >= int(s_.reorg.detected.size())) break;
    const Vec3 g = s_.perception.world_T_grid.inverse() * it.world_p;
    s_.reorg.detected[std::size_t(s_.reorg.detected_count++)] = g.head<2>();
  }
  // Hough misses a shell pressed into a corner against two walls (its outline merges with the wall edges; measured
  // in box_reorganize): the depth grid's content that no detected item explains is added as items.
  const int hough = s_.reorg.detected_count;
  const int added =
      grid_items_.find(grid_.probabilities(), std::span<const Vec2>(s_.reorg.detected.data(), std::size_t(hough)),
                       s_.reorg.detected, s_.reorg.detected_count);
  s_.metrics.grid_items_added = std::max(s_.metrics.grid_items_added, added);
  if (added != s_.reorg.grid_items_last)  // on a change only: the plan runs on every grey frame while parked
    for (int i = hough; i < s_.reorg.detected_count; ++i)
      out.emit(hal::EventKind::kInfo, "items: grid content at (%.3f, %.3f) that Hough did not find, taken as an item",
               s_.reorg.detected[std::size_t(i)].x(), s_.reorg.detected[std::size_t(i)].y());
  s_.reorg.grid_items_last = added;
  // Graspability (not in Alg. 2, which assumes every item can be picked): an item the walls leave no room for a pad
  // on any closing axis (a shell pressed into a corner) is left where it is and joins the reorganized set — it
  // already lies against the walls; an item only its neighbours hem in is tried after the free ones
  // ("pick the first detected item that is not reorganized" then takes a free one).
  const double tol = 0.5 * p_.item_diameter_m;
  const auto reorganized = [&](const Vec2& q) {
    for (int k = 0; k < s_.reorg.state.count; ++k)
      if ((s_.reorg.state.items[std::size_t(k)] - q).norm() <= tol) return true;
    return false;
  };
  int free_first = 0;
  for (int i = 0; i < s_.reorg.detected_count; ++i) {
    const Vec2 q = s_.reorg.detected[std::size_t(i)];
    if (reorganized(q)) continue;
    if (best_pick_cost(q, true) >= 0.5) {
      if (s_.reorg.state.add(q)) {
        ++s_.metrics.adopted;
        out.emit(hal::EventKind::kInfo,
                 "item at (%.3f, %.3f): the walls leave no room for a pad, left in place (counted as reorganized)",
                 q.x(), q.y());
      }
      continue;
    }
    if (best_pick_cost(q, false) < 0.5)
      std::swap(s_.reorg.detected[std::size_t(i)], s_.reorg.detected[std::size_t(free_first++)]);
  }
  placing::ReorganizeInput rin;
  rin.grid = {grid_.rows(), grid_.cols(), grid_.resolution_m(), grid_.probabilities()};
  rin.item_diameter_m = p_.item_diameter_m;
  rin.detected_items = std::span<const Vec2>(s_.reorg.detected.data(), std::size_t(s_.reorg.detected_count));
  placing::ReorganizeOutput ro;
  const placing::ReorganizeResult r = placing::reorganize(rin, s_.reorg.og_star, s_.reorg.state, ro);
  s_.metrics.slots_last = free_item_slots();
  if (s_.metrics.slots_initial < 0) s_.metrics.slots_initial = s_.metrics.slots_last;
  if (r == placing::ReorganizeResult::kAllReorganized) {
    if (!s_.reorg.all_reorganized)
      out.emit(hal::EventKind::kInfo, "Alg. 2: all %d detected items reorganized (room for %d more)",
               s_.reorg.detected_count, s_.metrics.slots_last);
    if (!s_.reorg.all_reorganized) s_.reorg.all_reorganized_since = v.stamp_s;
    s_.reorg.all_reorganized = true;
    return;
  }
  s_.reorg.all_reorganized = false;
  if (r == placing::ReorganizeResult::kNoFreeSubgrid) {
    if (!s_.fsm.holding_full) out.emit(hal::EventKind::kInfo, "Alg. 2: no free subgrid in OG*: holding");
    s_.fsm.holding_full = true;
    return;
  }
  s_.fsm.holding_full = false;
  if (r != placing::ReorganizeResult::kOk) {
    out.emit(hal::EventKind::kInfo, "Alg. 2: %s", placing::to_string(r));
    return;
  }
  s_.reorg.entry = s_.reorg.state.count - 1;
  s_.reorg.placing = ro.placing;
  int pick = ro.pick_index;
  // OG* ignores the items not reorganized yet, so the goal may lie on one of them: that one is picked (it moves to
  // the goal it covers) — otherwise the placed item would land on it.
  if (ro.goal_blocked_by >= 0) pick = ro.goal_blocked_by, ++s_.metrics.blocked_goal_picks;
  s_.reorg.pick = s_.reorg.detected[std::size_t(pick)];
  // The start subgrid may overlap a not-yet-reorganized item in the real OG (OG* does not see it): then place
  // straight down at the goal instead of sliding into that item.
  const std::span<const float> og = grid_.probabilities();
  const int D = s_.reorg.placing.subgrid_cells;
  bool start_blocked = false;
  for (int rr = s_.reorg.placing.start_row; rr < s_.reorg.placing.start_row + D && !s_.reorg.placing.peg_in_hole; ++rr)
    for (int c = s_.reorg.placing.start_col; c < s_.reorg.placing.start_col + D; ++c) {
      const Vec2 q((c + 0.5) * grid_.resolution_m(), (rr + 0.5) * grid_.resolution_m());
      if ((q - s_.reorg.pick).norm() < 0.5 * p_.item_diameter_m + grid_.resolution_m()) continue;  // the picked one
      if (rr >= 0 && c >= 0 && rr < grid_.rows() && c < grid_.cols() && og[std::size_t(rr * grid_.cols() + c)] >= 0.5f)
        start_blocked = true;
    }
  if (start_blocked) {
    ++s_.metrics.reorg_start_fallbacks;
    s_.reorg.placing.start = s_.reorg.placing.goal;
    s_.reorg.placing.start_row = s_.reorg.placing.goal_row, s_.reorg.placing.start_col = s_.reorg.placing.goal_col;
    s_.reorg.placing.u_hat.setZero();
    s_.reorg.placing.peg_in_hole = true;
  }
  double cost = 0;
  s_.reorg.axis = free_finger_axis(s_.reorg.pick, s_.reorg.placing.goal, p_.park_finger_axis.normalized(), cost);
  out.emit(hal::EventKind::kInfo,
           "Alg. 2: %d items, %d reorganized; pick (%.3f, %.3f) to (%.3f, %.3f)%s%s; fingers (%.2f, %.2f) OP %.2f",
           s_.reorg.detected_count, ro.reorganized_detected, s_.reorg.pick.x(), s_.reorg.pick.y(),
           s_.reorg.placing.goal.x(), s_.reorg.placing.goal.y(), ro.goal_blocked_by >= 0 ? " (on the goal)" : "",
           start_blocked ? " straight down" : "", s_.reorg.axis.x(), s_.reorg.axis.y(), cost);
  s_.reorg.ready = true;
}

void BoxFillingCell::publish_overlay(double t) noexcept {
  const double D = s_.fsm.placing.subgrid_cells * grid_.resolution_m();
  const double gx = s_.fsm.placing.goal_col * grid_.resolution_m(), gy = s_.fsm.placing.goal_row * grid_.resolution_m();
  const double sx = s_.fsm.placing.start_col * grid_.resolution_m(),
               sy = s_.fsm.placing.start_row * grid_.resolution_m();
  // Seed 000 Fig. 9: goal green, start red dashed, û as an arrow.
  std::snprintf(s_.overlay.json.data(), s_.overlay.json.size(),
                "{\"id\":\"placing\",\"kind\":\"grid_overlay\",\"title\":\"Alg. 1 at t = %.1f s (goal green, start "
                "red dashed)\",\"boxes\":[{\"x\":%.4f,\"y\":%.4f,\"w\":%.4f,\"h\":%.4f,\"color\":\"#2e7d32\"},"
                "{\"x\":%.4f,\"y\":%.4f,\"w\":%.4f,\"h\":%.4f,\"color\":\"#c62828\",\"dash\":true}],"
                "\"arrows\":[{\"x\":%.4f,\"y\":%.4f,\"dx\":%.4f,\"dy\":%.4f}]}",
                t, gx, gy, D, D, sx, sy, D, D, s_.fsm.placing.start.x(), s_.fsm.placing.start.y(),
                s_.fsm.placing.goal.x() - s_.fsm.placing.start.x(), s_.fsm.placing.goal.y() - s_.fsm.placing.start.y());
  ++s_.overlay.version;
}

void BoxFillingCell::separation(const hal::CellInputs& in, hal::CellOutputs& out) noexcept {
  // cellmate/safety/separation_monitor.hpp: d, S_p, the scale and the stop (with its hysteresis); v_r is the
  // reference's TCP speed. Yielding moves the arm out of the box, away from the co-worker's hand: stopping it there
  // would leave the arm in the way (measured: 28 s stopped beside the hand, then the scripted co-worker pushed
  // through it), so the yield is `retreating`.
  if (people_) {
    people_separation(in, out);
    return;
  }
  const bool monitor = p_.separation_monitoring && cin_.valid;
  if (monitor) {
    sep_in_.time_s = in.time_s;
    sep_in_.robots[0].q = cin_.q;
    sep_in_.robots[0].speed_m_per_s = s_.fsm.ref.twist.head<3>().norm();
    sep_in_.robots[0].retreating = active() == Phase::kYield;
    sep_in_.humans = std::span<const hal::TrackedHuman>(&in.human, 1);
    separation_monitor_.step(sep_in_, sep_out_);
  } else {
    separation_monitor_.clear_stops();
  }
  if (!monitor || sep_out_.reason == safety::SeparationReason::kNoHumanTracked) {
    s_.safety.separation_m = 1e9;
    s_.safety.speed_scale = 1.0;
    if (s_.safety.ssm_stopped) out.emit(hal::EventKind::kSafety, "separation: no co-worker tracked; resuming");
    s_.safety.ssm_stopped = false;
    return;
  }
  const double d = sep_out_.min_distance_m;  // +inf when the track is unusable (NaN, stale): then stopped
  s_.safety.protective_m = sep_out_.protective_distance_m;
  s_.safety.separation_m = d;
  s_.metrics.min_separation = std::min(s_.metrics.min_separation, d);
  if (sep_out_.stop && !s_.safety.ssm_stopped) {
    ++s_.metrics.ssm_stops;
    if (sep_out_.reason == safety::SeparationReason::kProtectiveDistance)
      out.emit(hal::EventKind::kSafety,
               "separation %.2f m < protective distance %.2f m (co-worker at %.2f m/s) in '%s': stop", d,
               s_.safety.protective_m, sep_out_.human_speed_m_per_s[0], to_string(active()));
    else
      out.emit(hal::EventKind::kSafety, "separation: %s in '%s': stop", safety::to_string(sep_out_.reason),
               to_string(active()));
  } else if (!sep_out_.stop && s_.safety.ssm_stopped) {
    out.emit(hal::EventKind::kSafety, "separation %.2f m: resuming '%s'", d, to_string(active()));
  }
  s_.safety.ssm_stopped = sep_out_.stop;
  s_.safety.speed_scale = sep_out_.speed_scale;
  if (s_.safety.speed_scale > 0.0 && s_.safety.speed_scale < 1.0) reduced_s_ += cin_.dt;
  if (s_.safety.ssm_stopped) s_.metrics.ssm_stopped_time += cin_.dt;
}

BoxFillingCell::Tick BoxFillingCell::read_inputs(const hal::CellInputs& in) noexcept {
  Tick k;
  k.t = in.time_s;
  const hal::RobotState& st = in.robots[0];
  // Inputs of the controller; a bad joint reading makes it hold (its own reason).
  k.joints_ok = st.joints_valid && st.q.size() == model_.dof() && k.t - st.stamp_s <= 0.005;
  cin_.valid = k.joints_ok;
  if (st.q.size() == model_.dof()) cin_.q = st.q, cin_.dq = st.dq;
  cin_.dt = in.period_s > 0 ? in.period_s : 1e-3;
  k.dt = cin_.dt;
  const Vec6& bias = s_.fsm.bias;
  k.wrench_ok = st.wrench_valid && st.O_F_ext.allFinite() && k.t - st.wrench_stamp_s <= 0.02;
  k.wrench = k.wrench_ok ? st.O_F_ext : bias;
  k.force = (k.wrench.head<3>() - bias.head<3>()).norm();
  k.width = st.gripper_width_m;

  // Pauses (seed 000 §3.5): non-static box content or no box; stale camera.
  const BoxFillingState::Perception& per = s_.perception;
  k.depth_stale = per.depth_slot < 0 || per.depth_stamp < 0 || k.t - per.depth_stamp > p_.stale_pause_s;
  k.why = !k.wrench_ok      ? "external wrench stale or invalid"
          : k.depth_stale   ? "camera frames stale"
          : !per.box_found  ? "box not found"
          : !per.box_static ? "co-worker in the box (non-static scene)"
                            : nullptr;
  // The box and its grid are requested when the item is lifted (seed 000 §3.5: "Move to start pose" asks the
  // Box and items detection; §5: "the box pose is computed at the beginning of every iteration"): the robot
  // waits there while the view is not static (also while it holds the item over a full box). Once it moves into
  // the box it occludes the box itself, so later losses of the detection are expected and ignored. A stale wrench
  // pauses any motion. In reorganize mode the item is lifted above the box, which the arm then hides: the plan of
  // the parked view (moments before) is used instead.
  const Phase a = active();
  // An arm still over the box (a lift out of it after a pause or a back-off) is itself the "non-static" content it
  // would wait for: it moves beside the box first (on_lift) and waits there (box_filling_overload, session 19).
  k.waiting_for_box = !p_.reorganize && (a == Phase::kLift || a == Phase::kHoldFull) &&
                      planning::ended(planner_.outcome()) && s_.fsm.carrying && !(a == Phase::kLift && arm_in_view());
  // While the robot is in the box it hides the box from the camera; the co-worker's hands then come from the
  // skeleton tracker: a wrist at the box (footprint + hand_margin_m, up to 40 cm above the rim). Then the robot yields:
  // it leaves the box (up and towards its base) instead of stopping in the co-worker's way, and goes back in
  // only after the hands have been away for yield_clear_s. It does not enter the box while a hand is there.
  // Two margins: hand_margin_m (a hand at the box) makes an arm in the box yield; the wider hand_approach_margin_m
  // (a hand coming to the box, e.g. taking a spare from the bench beside it) keeps the arm from going to the box
  // and turns it back on its way there, and the hands must be that far away before it goes back in. With the one
  // 0.20 m margin the arm on its way to the start pose met the hand that brought a spare, in the yield that came
  // too late (box_filling.yaml seed 7: 6 touches of the gripper at 85.7–93.7 s, counted since session 9).
  // Perceived people (people_source): the same test on the person points, once per frame (people_perceive()).
  if (people_) k.hand_in_box = people_hand_in_box_, k.hand_near_box = people_hand_near_box_;
  if (!people_ && in.human.valid && per.box_seen)  // the box's last pose: the arm in it hides it from the camera
    for (const Vec3& w : in.human.wrist) {
      const Vec3 local = per.world_T_grid.inverse() * w;
      k.hand_in_box = k.hand_in_box || near_box_footprint(p_, local, p_.hand_margin_m);
      k.hand_near_box =
          k.hand_near_box || near_box_footprint(p_, local, std::max(p_.hand_margin_m, p_.hand_approach_margin_m));
    }
  double& clear_since = s_.safety.hand_clear_since;
  if (k.hand_near_box)
    clear_since = -1;
  else if (clear_since < 0)
    clear_since = k.t;
  k.hand_clear = !k.hand_near_box && clear_since >= 0 && k.t - clear_since >= p_.yield_clear_s;
  return k;
}

void BoxFillingCell::force_metrics(const Tick& k) noexcept {
  // Seed 000's contact force: measured in the phases where the robot makes contact on purpose (touching the belt
  // or the box floor, sliding); the largest force at any time (a co-worker pushing the arm, collisions) apart.
  // Peaks are reported low-passed (first order, force_filter_s = 10 ms) and raw: the raw 1 kHz estimate of the
  // simulator's contact solver has single-sample spikes (one 2621 N sample in a reorganize run) that no force
  // sensor's bandwidth would show; the filtered peak is the figure to compare, the raw one shows the spikes.
  BoxFillingState::Metrics& m = s_.metrics;
  const double f_now = k.wrench_ok ? k.force : 0.0;
  const double f_abs = k.wrench_ok ? k.wrench.head<3>().norm() : 0.0;
  const double a = k.dt / (p_.force_filter_s + k.dt);
  const Phase ph = active();
  const bool contact_now = ph == Phase::kDescendPick || ph == Phase::kDescendBox || ph == Phase::kProbeLanding ||
                           ph == Phase::kRelieve || ph == Phase::kPlace;
  m.f_contact_lp = !contact_now ? 0.0 : m.was_contact ? m.f_contact_lp + a * (f_now - m.f_contact_lp) : f_now;
  m.was_contact = contact_now;
  m.f_any_lp += a * (f_abs - m.f_any_lp);
  if (contact_now)
    m.max_force = std::max(m.max_force, m.f_contact_lp), m.max_force_raw = std::max(m.max_force_raw, f_now);
  m.max_force_any = std::max(m.max_force_any, m.f_any_lp);
  m.max_force_any_raw = std::max(m.max_force_any_raw, f_abs);
}

std::optional<Phase> BoxFillingCell::guards(const Tick& k, hal::CellOutputs& out) noexcept {
  // Priority: pause > yield > abort > slip. The force and grasp monitors step every tick (their debounce); a
  // guard below one that fired is not armed (abort) or acts on a later tick (slip: the monitor keeps reporting).
  std::optional<Phase> next = pause_guard(k, out);
  if (!next && s_.fsm.phase != Phase::kPaused) next = yield_guard(k, out);
  const Phase ph = next ? *next : s_.fsm.phase;
  // Abort on a force far above any expected contact: back off upwards and redo the phase.
  const bool contact_phase = ph == Phase::kDescendPick || ph == Phase::kDescendBox || ph == Phase::kProbeLanding ||
                             ph == Phase::kPlace || ph == Phase::kAsideDescend;
  const std::optional<Phase> abort = abort_guard(k, !next && contact_phase, out);
  if (!next) next = abort;
  // Slip: carrying and the fingers close past the item (also while paused in a carrying phase).
  const Phase a = active();
  const bool slip_phase = a == Phase::kLift || a == Phase::kMoveToStart || a == Phase::kDescendBox ||
                          a == Phase::kProbeLanding || a == Phase::kYield || a == Phase::kHoldFull;
  const std::optional<Phase> slip = slip_guard(k, s_.fsm.carrying && slip_phase && !next, out);
  if (!next) next = slip;
  return next;
}

std::optional<Phase> BoxFillingCell::pause_guard(const Tick& k, hal::CellOutputs& out) noexcept {
  BoxFillingState::Fsm& f = s_.fsm;
  const bool pause = k.why && (k.waiting_for_box || !k.wrench_ok);
  const bool paused = f.phase == Phase::kPaused;
  if (pause && !paused) {
    f.interrupted = f.phase;
    f.pause_reason = k.why;
    ++s_.metrics.pauses;
    f.hold_pose = f.ref.pose;
    planner_.abort();
    out.emit(hal::EventKind::kSafety, "pause in '%s': %s", to_string(f.phase), k.why);
    return Phase::kPaused;
  }
  if (!pause && paused) return resume_from_pause(out);
  return std::nullopt;
}

Phase BoxFillingCell::resume_from_pause(hal::CellOutputs& out) noexcept {
  const BoxFillingState::Fsm& f = s_.fsm;
  const Phase was = f.interrupted;
  out.emit(hal::EventKind::kSafety, "resume '%s' (%s cleared)", to_string(was), f.pause_reason);
  // The interrupted motion is not continued (the box content may have changed): carrying → up out of the box
  // and plan again (kLift ends in Alg. 1 on the current grid); empty-handed at the box → retreat; at the
  // conveyor → locate again; parked for the items detection → detect again.
  if (f.carrying) {  // straight up out of the box; kLift then clears the camera's view
    Iso3 up = f.ref.pose;
    up.translation().z() = std::max(up.translation().z(), rim_clear_z());
    start_p2p(up);
    return Phase::kLift;
  }
  if (was == Phase::kRelease || was == Phase::kReleaseRelieve || was == Phase::kRetreat || was == Phase::kPlace) {
    start_up(p_.box_height_m + p_.approach_height_m);
    return Phase::kRetreat;
  }
  if (was == Phase::kDetect) return Phase::kDetect;  // parked: the park pose was reached
  return Phase::kLocateConveyor;
}

std::optional<Phase> BoxFillingCell::yield_guard(const Tick& k, hal::CellOutputs& out) noexcept {
  const Phase ph = s_.fsm.phase;
  const bool in_box = ph == Phase::kMoveToStart || ph == Phase::kDescendBox || ph == Phase::kProbeLanding ||
                      ph == Phase::kRelieve || ph == Phase::kPlace;
  if (!((in_box && k.hand_in_box) || (ph == Phase::kMoveToStart && k.hand_near_box))) return std::nullopt;
  ++s_.metrics.yields;
  out.emit(hal::EventKind::kSafety, "co-worker's hand at the box in '%s': yielding", to_string(ph));
  planner_.abort();
  start_p2p(clear_view_pose());
  return Phase::kYield;
}

std::optional<Phase> BoxFillingCell::abort_guard(const Tick& k, bool armed, hal::CellOutputs& out) noexcept {
  // Sustained for abort_debounce_s: the impact of a held item on the floor peaks at 90–120 N for a few ms at
  // 3 cm/s (measured in box_reorganize), which the contact motion's own 3 N stop already answers.
  safety::ForceGuard::Input fin;
  fin.time_s = k.t;
  fin.armed = armed;
  fin.valid = k.wrench_ok;
  fin.force_N = k.force;
  safety::ForceGuard::Output fout;
  if (force_guard_.step(fin, fout) != safety::ForceGuardStatus::kAbort) return std::nullopt;
  ++s_.metrics.aborts;
  BoxFillingState::Fsm& f = s_.fsm;
  const Vec3 at = kin_.world_T_tool.translation(), F = k.wrench.head<3>() - f.bias.head<3>();
  out.emit(hal::EventKind::kSafety,
           "contact %.1f N (%.0f, %.0f, %.0f) in '%s' (limit %.0f N) at (%.3f, %.3f, %.3f): backing off", k.force,
           F.x(), F.y(), F.z(), to_string(f.phase), p_.abort_force_N, at.x(), at.y(), at.z());
  f.resume = f.carrying ? Phase::kMoveToStart : Phase::kLocateConveyor;
  // In the box: straight up until the held item clears the rim (as resume_from_pause), so the move beside the box
  // that follows cannot catch a wall — 5 cm left a held shell's bottom 1 cm below the rim and the next move dragged
  // the box 1.8 cm (box_filling_overload, session 19).
  start_up(over_box(at, 0.05) ? std::max(0.05, rim_clear_z() - f.ref.pose.translation().z()) : 0.05);
  return Phase::kBackOff;
}

std::optional<Phase> BoxFillingCell::slip_guard(const Tick& k, bool armed, hal::CellOutputs& out) noexcept {
  // Seed issue: detect and re-pick. cellmate/safety/grasp_monitor.hpp: narrower than grasp_min_width_m for
  // slip_debounce_s.
  safety::GraspMonitor::Input gin;
  gin.time_s = k.t;
  gin.armed = armed;
  gin.width_m = k.width;
  safety::GraspMonitor::Output gout;
  if (grasp_monitor_.step(gin, gout) != safety::GraspStatus::kSlipped) return std::nullopt;
  ++s_.metrics.slips;
  ++s_.metrics.failed;
  s_.fsm.carrying = false;
  drop_reorganize_entry();
  out.emit(hal::EventKind::kFaultReaction, "item slipped out of the gripper (width %.1f mm): re-picking",
           1e3 * k.width);
  out.commands[0].gripper_width_m = p_.gripper_open_m;
  start_up(0.05);
  s_.fsm.resume = Phase::kLocateConveyor;
  return Phase::kBackOff;
}

void BoxFillingCell::step(const hal::CellInputs& in, hal::CellOutputs& out) noexcept {
  Tick k = read_inputs(in);  // the inputs, read once
  force_metrics(k);
  // Guards (pause > yield > abort > slip): a guard that fires decides this step's phase.
  const std::optional<Phase> guarded = guards(k, out);
  if (guarded) enter(*guarded, k.t);
  // Speed and separation: the planner runs on its own clock, slowed or stopped by the separation to the
  // co-worker (a stop keeps the path: it resumes where it stopped).
  if (cin_.valid) robot::forward_kinematics(model_, cin_.q, kin_);  // once per step: separation and telemetry
  separation(in, out);
  BoxFillingState::Fsm& f = s_.fsm;
  if (f.phase != Phase::kPaused) {
    planning::MotionReference r;
    f.tau += s_.safety.speed_scale * cin_.dt;
    planner_.step(f.tau, k.wrench, r);
    if (planner_.primitive() != planning::TrajectoryPlanner::Primitive::kNone)
      f.ref = r, f.ref.twist *= s_.safety.speed_scale;
  }
  k.ended = planning::ended(planner_.outcome());
  // No guard fired: the phase's own step returns the next phase.
  if (!guarded) {
    const Phase next = run_phase(k, out);
    if (next != f.phase) enter(next, k.t);
  }
  // Hold and done bookkeeping; then the impedance controller and the telemetry.
  hold_bookkeeping(k, out);
  control_and_telemetry(k, out);
}

Phase BoxFillingCell::run_phase(const Tick& k, hal::CellOutputs& out) noexcept {
  switch (s_.fsm.phase) {
    case Phase::kLocateConveyor:
      return on_locate_conveyor(k, out);
    case Phase::kApproachPick:
      return on_approach_pick(k, out);
    case Phase::kDescendPick:
      return on_descend_pick(k, out);
    case Phase::kGrasp:
      return on_grasp(k, out);
    case Phase::kGraspSettle:
      return on_grasp_settle(k, out);
    case Phase::kLift:
      return on_lift(k, out);
    case Phase::kMoveToStart:
      return on_move_to_start(k, out);
    case Phase::kDescendBox:
      return on_descend_box(k, out);
    case Phase::kProbeLanding:
      return on_probe_landing(k, out);
    case Phase::kRelieve:
      return on_relieve(k, out);
    case Phase::kPlace:
      return on_place(k, out);
    case Phase::kReleaseRelieve:
      return on_release_relieve(k, out);
    case Phase::kRelease:
      return on_release(k, out);
    case Phase::kRetreat:
      return on_retreat(k, out);
    case Phase::kBackOff:
      return on_back_off(k, out);
    case Phase::kYield:
      return on_yield(k, out);
    case Phase::kAsideApproach:
      return on_aside_approach(k, out);
    case Phase::kAsideDescend:
      return on_aside_descend(k, out);
    case Phase::kAsideOpen:
      return on_aside_open(k, out);
    case Phase::kAsideUp:
      return on_aside_up(k, out);
    case Phase::kHoldFull:
      return on_hold_full(k, out);
    case Phase::kPark:
      return on_park(k, out);
    case Phase::kDetect:
      return on_detect(k, out);
    case Phase::kPaused:
      return Phase::kPaused;  // pause_guard() resumes
  }
  return s_.fsm.phase;
}

void BoxFillingCell::check_all_reorganized(double t, hal::CellOutputs& out) noexcept {
  const BoxFillingState::Reorganize& r = s_.reorg;
  if (r.all_reorganized && r.all_reorganized_since >= 0 && t - r.all_reorganized_since > p_.done_after_s &&
      !s_.fsm.done) {
    s_.fsm.done = true;
    out.emit(hal::EventKind::kTaskState, "all items reorganized for %.0f s: done", p_.done_after_s);
  }
}

Phase BoxFillingCell::on_locate_conveyor(const Tick& k, hal::CellOutputs& out) noexcept {
  hal::RobotCommand& cmd = out.commands[0];
  const BoxFillingState::Perception& per = s_.perception;
  BoxFillingState::Fsm& f = s_.fsm;
  if (p_.reorganize) {
    // Pick from the box (seed 000 Fig. 4 caption): park beside the box out of the camera's view (kPark), wait for
    // perceive()'s Alg. 2 plan (kDetect), approach the item with the fingers along its freest side.
    // The park pose is relative to the box's last detection, or to where the cell's layout puts it before
    // the first one (the arm's start pose may hide the box from the camera).
    check_all_reorganized(k.t, out);
    if (!per.box_seen && !p_.box_layout_centre) return Phase::kLocateConveyor;
    const Vec3 centre = per.box_seen ? Vec3(per.world_T_grid * Vec3(0.5 * inner_length(p_), 0.5 * inner_width(p_), 0.0))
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
    return Phase::kPark;
  }
  if (f.holding_full) return Phase::kHoldFull;  // box full: do not pick what cannot be placed
  if (per.grasp_found && per.item_frames < 30 && per.pick_view_blocked && k.ended &&
      (kin_.world_T_tool.translation() - pick_standby_pose().translation()).norm() > 0.02) {
    // The arm hides the pick point from the camera (after a slip it stopped on the way, in the camera's line
    // of sight: the item check never passed, scenario.box_filling_slip): wait beside it, where the check can.
    cmd.gripper_width_m = p_.gripper_open_m;
    start_p2p(pick_standby_pose());
    return Phase::kLocateConveyor;
  }
  if (!per.grasp_found || per.item_frames < 30) return Phase::kLocateConveyor;
  // Is there room before picking? Without this check the last pick found the box full only when lifted, and the
  // arm then held that shell for the rest of the run (box_filling.yaml seed 7, from 116 s). The grid must have
  // seen the box since the last release (5 frames: the new item settles in 3), or the check runs on the grid from
  // before that item (measured: a pick 1.3 s after a release, full when lifted). A box out of view (the arm's
  // start pose hides it) does not hold the pick: the place waits for it.
  const bool box_in_view = per.box_found && per.box_static;
  if (box_in_view && per.grid_frames < f.release_grid_frames + 5) return Phase::kLocateConveyor;
  if (box_in_view && per.grid_frames > 5 && !plan_place(k.t, out, false))
    return f.holding_full ? Phase::kHoldFull : Phase::kLocateConveyor;
  const Iso3& g = per.world_T_grasp;
  out.emit(hal::EventKind::kInfo, "conveyor marker: grasp at (%.3f, %.3f, %.3f), fingers along (%.2f, %.2f, %.2f)",
           g.translation().x(), g.translation().y(), g.translation().z(), g.linear()(0, 1), g.linear()(1, 1),
           g.linear()(2, 1));
  Iso3 above = g;
  above.translation().z() += p_.approach_height_m;
  cmd.gripper_width_m = p_.gripper_open_m;
  f.contact_z = g.translation().z();  // the pads meet the belt ~5 mm below the grasp point
  if (!start_p2p(above)) return Phase::kLocateConveyor;
  s_.metrics.cycle_start = k.t;
  return Phase::kApproachPick;
}

Phase BoxFillingCell::on_park(const Tick& k, hal::CellOutputs& out) noexcept {
  check_all_reorganized(k.t, out);
  if (!k.ended) return Phase::kPark;
  s_.reorg.parked_since = k.t;
  return Phase::kDetect;
}

Phase BoxFillingCell::on_detect(const Tick& k, hal::CellOutputs& out) noexcept {
  check_all_reorganized(k.t, out);
  BoxFillingState::Reorganize& r = s_.reorg;
  if (!r.ready || k.hand_in_box) return Phase::kDetect;
  r.ready = false;
  Iso3 grasp = Iso3::Identity();
  const Vec3 z = -Vec3::UnitZ(), y = r.axis;
  grasp.linear().col(0) = y.cross(z);
  grasp.linear().col(1) = y;
  grasp.linear().col(2) = z;
  grasp.translation() = s_.perception.world_T_grid * Vec3(r.pick.x(), r.pick.y(), 0.5 * p_.item_height_m);
  Iso3 above = grasp;
  above.translation().z() += p_.box_height_m + p_.approach_height_m;
  out.commands[0].gripper_width_m = p_.gripper_open_m;
  s_.fsm.contact_z = grasp.translation().z();  // the pads meet the box floor near the grasp point
  if (!start_p2p(above)) return Phase::kDetect;
  s_.metrics.cycle_start = k.t;
  return Phase::kApproachPick;
}

Phase BoxFillingCell::on_hold_full(const Tick& k, hal::CellOutputs& out) noexcept {
  // Entered from kLocateConveyor, kApproachPick or kLift when Alg. 1 found no free subgrid; the hold ends when it
  // finds one again (the co-worker took items out, a new layer) or after max_hold_s (hold_bookkeeping()).
  const BoxFillingState::Perception& per = s_.perception;
  if (s_.fsm.carrying) {  // the lifted item waits (kLift's plan): on a fresh static view, Alg. 1 again
    if (k.ended && !k.depth_stale && per.box_found && per.box_static && per.grid_frames > 5 && !k.hand_near_box &&
        plan_place(k.t, out, true))
      return Phase::kMoveToStart;
    return Phase::kHoldFull;
  }
  if (per.box_static && per.grid_frames > 5) plan_place(k.t, out, false);  // look again on every frame
  return s_.fsm.holding_full ? Phase::kHoldFull : Phase::kLocateConveyor;
}

Phase BoxFillingCell::on_approach_pick(const Tick& k, hal::CellOutputs& out) noexcept {
  const BoxFillingState::Perception& per = s_.perception;
  BoxFillingState::Fsm& f = s_.fsm;
  if (k.ended && !p_.reorganize && !f.room_checked) {
    // The room check before a pick (kLocateConveyor) is skipped when the arm, just back from the box, hides
    // it; above the belt the camera sees the box again. Pick only after the grid has fused 5 frames since the
    // last release and Alg. 1 still finds a free subgrid: otherwise the last shell was picked into a full
    // box and held to the end of the run (box_filling.yaml seed 7: picked 106.2 s, full when lifted at
    // 116.1 s). A box out of view holds the pick here (the place would wait for it anyway).
    const bool box_in_view = per.box_found && per.box_static;
    if (!box_in_view || per.grid_frames < f.release_grid_frames + 5 || per.grid_frames <= 5) {
      if (!f.waiting_room) out.emit(hal::EventKind::kInfo, "above the belt: waiting for a view of the box");
      f.waiting_room = true;
      return Phase::kApproachPick;
    }
    f.waiting_room = false;
    // No room: hold above the belt until space appears (an item removed, …).
    if (!plan_place(k.t, out, false)) return f.holding_full ? Phase::kHoldFull : Phase::kLocateConveyor;
    f.room_checked = true;
  }
  if (k.ended && !pre_descend(f.contact_z)) {
    f.bias = k.wrench;  // seed 000 §5: thresholds are added to the bias sensed at the motion's start
    if (start_contact(-Vec3::UnitZ(), p_.contact_force_z_N, planning::ThresholdMode::kAlongDirection,
                      f.ref.pose.translation().z() - f.contact_z + 0.05))
      return Phase::kDescendPick;
  }
  return Phase::kApproachPick;
}

Phase BoxFillingCell::on_descend_pick(const Tick& k, hal::CellOutputs&) noexcept {
  if (!k.ended) return Phase::kDescendPick;
  // Off the (moving) belt before closing: pads pressed on it would be dragged along.
  start_up(p_.preload_relief_m + 0.002);
  return Phase::kGrasp;
}

Phase BoxFillingCell::on_grasp(const Tick& k, hal::CellOutputs& out) noexcept {
  if (!k.ended) return Phase::kGrasp;
  out.commands[0].gripper_width_m = 0.0;  // close; each finger stops on the item
  return Phase::kGraspSettle;
}

Phase BoxFillingCell::on_grasp_settle(const Tick& k, hal::CellOutputs& out) noexcept {
  BoxFillingState::Fsm& f = s_.fsm;
  if (k.t - f.t0 < p_.grasp_settle_s) return Phase::kGraspSettle;
  hal::RobotCommand& cmd = out.commands[0];
  Iso3 above = f.ref.pose;
  above.translation().z() += p_.approach_height_m + (p_.reorganize ? p_.box_height_m : 0.0);
  if (k.width < p_.grasp_min_width_m) {  // closed on nothing: an empty conveyor spot
    ++s_.metrics.empty_grasps;
    drop_reorganize_entry();
    out.emit(hal::EventKind::kFaultReaction, "grasp closed to %.1f mm: no item; retrying", 1e3 * k.width);
    cmd.gripper_width_m = p_.gripper_open_m;
    // Up and upstream (pick_standby_pose): hovering over the pick point, the gripper hid it from the
    // camera, and the item check must see it again.
    start_p2p(p_.reorganize ? above : pick_standby_pose());
    f.resume = Phase::kLocateConveyor;
    return Phase::kBackOff;
  }
  if (k.width > p_.item_diameter_m + p_.grasp_max_extra_m) {
    // A wall or a second item between the pads: lifting would raise the box. Open and leave it; in
    // reorganize mode the item stays where it is and counts as reorganized (it is not picked again).
    ++s_.metrics.wide_grasps;
    drop_reorganize_entry();
    if (p_.reorganize && s_.reorg.state.add(s_.reorg.pick)) ++s_.metrics.adopted;
    out.emit(hal::EventKind::kFaultReaction,
             "grasp closed to %.1f mm, wider than the %.0f mm item: something else is between the pads; "
             "released%s",
             1e3 * k.width, 1e3 * p_.item_diameter_m, p_.reorganize ? ", the item stays where it is" : "");
    cmd.gripper_width_m = p_.gripper_open_m;
    start_p2p(above);
    f.resume = Phase::kLocateConveyor;
    return Phase::kBackOff;
  }
  f.carrying = true;
  start_p2p(above);
  return Phase::kLift;
}

Phase BoxFillingCell::on_lift(const Tick& k, hal::CellOutputs& out) noexcept {
  if (!k.ended) return Phase::kLift;
  const BoxFillingState::Perception& per = s_.perception;
  if (!p_.reorganize && arm_in_view()) {
    // Lifted out of the box after a pause: Alg. 1 waits for a static view of the box, and an arm over the box
    // is in that view itself — the run stayed paused ("co-worker in the box") to its end after a 0.3 s stale
    // wrench while descending (fault test, session 8). Move beside the box first.
    start_p2p(clear_view_pose());
    return Phase::kLift;
  }
  if (p_.reorganize) {
    s_.fsm.placing = s_.reorg.placing;  // Alg. 2's start and û on OG*, planned from the parked view
    if (!k.hand_in_box && go_to_place(k.t, out)) return Phase::kMoveToStart;
    return Phase::kLift;
  }
  // !depth_stale: the planner stepped after the pause check, so in the step the lift ends the pause has not
  // seen it yet; without this a frozen camera's last frame (2.6 s old, fault test) was planned on. The next
  // step pauses with "camera frames stale".
  if (k.depth_stale || !per.box_found || !per.box_static || per.grid_frames <= 5 || k.hand_near_box)
    return Phase::kLift;
  // The items seen are what refine_start_from_items() moves the place by: after the co-worker's hand made the view
  // non-static they are seen again first (a grey frame at the clear-view pose; at most items_wait_s).
  if (p_.refine_from_items && p_.goal_finger_yaw && !s_.seen.valid && k.t - s_.fsm.t0 < p_.items_wait_s)
    return Phase::kLift;
  if (plan_place(k.t, out, true)) return Phase::kMoveToStart;
  return s_.fsm.holding_full ? Phase::kHoldFull : Phase::kLift;
}

Phase BoxFillingCell::on_yield(const Tick& k, hal::CellOutputs& out) noexcept {
  if (!k.ended || !k.hand_clear) return Phase::kYield;
  out.emit(hal::EventKind::kSafety, "co-worker's hands away from the box: resuming");
  if (!s_.fsm.carrying) return Phase::kLocateConveyor;
  start_p2p(s_.fsm.ref.pose);  // kLift ends at once and plans again on the current grid
  return Phase::kLift;
}

Phase BoxFillingCell::on_move_to_start(const Tick& k, hal::CellOutputs&) noexcept {
  BoxFillingState::Fsm& f = s_.fsm;
  const double floor_z = s_.perception.world_T_grid.translation().z();
  // The held item's bottom meets the floor with the TCP about 4 cm above it (measured 3.8 cm): expect it at
  // floor + item height.
  if (!k.ended || pre_descend(floor_z + p_.item_height_m)) return Phase::kMoveToStart;
  f.bias = k.wrench;
  if (start_contact(-Vec3::UnitZ(), p_.contact_force_z_N, planning::ThresholdMode::kAlongDirection,
                    f.ref.pose.translation().z() - floor_z + 0.03))
    return Phase::kDescendBox;
  return Phase::kMoveToStart;
}

Phase BoxFillingCell::on_descend_box(const Tick& k, hal::CellOutputs& out) noexcept {
  if (!k.ended) return Phase::kDescendBox;
  // Fill mode: the conveyor grasp holds the item by its side, so the TCP is below the item's top; a TCP an item
  // height or more over the floor means the item (or a pad) came down on something else. Up, the start marked
  // occupied, plan again. (Reorganize mode grasps from the box and descends differently: not checked there.)
  BoxFillingState::Fsm& f = s_.fsm;
  const double above_floor = kin_.world_T_tool.translation().z() - s_.perception.world_T_grid.translation().z();
  if (!p_.reorganize && above_floor >= p_.item_height_m && f.landing_probes < p_.landing_probes) {
    // The item rests on a neighbour's rim or a pad on it: hold still and read where (on_probe_landing).
    ++s_.metrics.high_landings;
    f.probe_sum.setZero();
    f.probe_n = 0;
    // Pressed on it from where it is (the measured TCP) by a contact motion that stops probe_force_N above the
    // landing's force or probe_press_m down: the static force the moment is read from, bounded. A press from the
    // contact motion's reference, already a few mm past the measured pose, reached 174 N (session 19); a 4 mm
    // point-to-point press from the measured pose still 118 N (session 20, seed 10: on a wall's top).
    f.ref.pose.translation() = kin_.world_T_tool.translation();
    f.probe_bias = f.bias;  // the moment is read from the whole contact wrench (above the free-air bias)
    f.bias = k.wrench;      // the press's threshold: above the landing's force
    if (!start_contact(-Vec3::UnitZ(), p_.probe_force_N, planning::ThresholdMode::kAlongDirection,
                       std::max(p_.probe_press_m, 1e-4)))
      return block_start_and_replan(above_floor, ", the press could not start", out);
    return Phase::kProbeLanding;
  }
  if (!p_.reorganize && above_floor >= p_.item_height_m) {
    ++s_.metrics.high_landings;
    return block_start_and_replan(above_floor, "", out);
  }
  if (s_.fsm.placing.peg_in_hole) {  // no slide: open at once
    out.commands[0].gripper_width_m = release_width();
    return Phase::kRelease;
  }
  start_up(p_.preload_relief_m);
  return Phase::kRelieve;
}

Phase BoxFillingCell::block_start_and_replan(double above_floor, const char* note, hal::CellOutputs& out) noexcept {
  // The start is taken as occupied by the next plans (until an item is placed); up, and Alg. 1 again.
  BoxFillingState::Fsm& f = s_.fsm;
  if (f.blocked_count < int(f.blocked_starts.size()))
    f.blocked_starts[std::size_t(f.blocked_count++)] = f.placing.start;
  out.emit(hal::EventKind::kFaultReaction,
           "the held item met something %.0f mm above the floor at the start (%.3f, %.3f)%s: lifting, planning again",
           1e3 * above_floor, f.placing.start.x(), f.placing.start.y(), note);
  f.resume = Phase::kMoveToStart;
  start_up(0.05);
  return Phase::kBackOff;
}

double BoxFillingCell::rim_clear_z() const noexcept {
  return s_.perception.world_T_grid.translation().z() + p_.box_height_m + p_.approach_height_m;
}

Phase BoxFillingCell::on_probe_landing(const Tick& k, hal::CellOutputs& out) noexcept {
  // Pressed probe_press_m below where it met something (the neighbours' tops, item_height over the floor), the item
  // or a pad rests on it. The contact force F at c = p_TCP + r, r_z = −h (h: the TCP over that plane) gives the
  // moment τ = r × F about the TCP, so r_x = (−h F_x − τ_y) / F_z, r_y = (τ_x − h F_y) / F_z: the place moves
  // landing_shift_m away from the contact and the item goes down again (a force-guided search; seed 000 relies on
  // the compliance across û for the same errors, which a peg-in-hole place has no slide for).
  BoxFillingState::Fsm& f = s_.fsm;
  if (!k.ended) return Phase::kProbeLanding;
  if (f.probe_n == 0) f.probe_t0 = k.t;
  if (k.t - f.probe_t0 < p_.probe_s || f.probe_n == 0) {
    f.probe_sum += k.wrench - f.probe_bias;
    ++f.probe_n;
    return Phase::kProbeLanding;
  }
  const Vec6 w = f.probe_sum / double(f.probe_n);  // on the hand from what the item (or a pad) rests on: F_z > 0
  const double above_floor = kin_.world_T_tool.translation().z() - s_.perception.world_T_grid.translation().z();
  const std::optional<Vec2> c =
      placing::landing_contact_offset(w, std::max(0.0, above_floor - p_.item_height_m), 0.5 * p_.contact_force_z_N);
  const Vec3 c_world = c ? Vec3(c->x(), c->y(), 0.0) : Vec3::Zero();
  const Vec2 dir = (s_.perception.world_T_grid.linear().transpose() * c_world).head<2>();
  ++f.landing_probes;
  // A contact farther out than the pads (≤ 0.1 m) or too light to tell is not read: back off as without the probe.
  if (!c || !(dir.norm() > 0.005 && dir.norm() < 0.1))
    return block_start_and_replan(above_floor, ", contact side not read", out);
  const Vec2 shift = -p_.landing_shift_m * dir.normalized();
  placing::PlacingOutput& pl = f.placing;
  out.emit(hal::EventKind::kFaultReaction,
           "the held item met something %.0f mm above the floor at (%.3f, %.3f), contact at (%.0f, %.0f) mm from the "
           "TCP: %.0f mm away from it and down again (%d of %d)",
           1e3 * above_floor, pl.start.x(), pl.start.y(), 1e3 * dir.x(), 1e3 * dir.y(), 1e3 * p_.landing_shift_m,
           f.landing_probes, p_.landing_probes);
  pl.start += shift;
  if (pl.peg_in_hole)
    pl.goal = pl.start;
  else if ((pl.goal - pl.start).norm() > 1e-3)
    pl.u_hat = (pl.goal - pl.start).normalized();
  if (go_to_place(k.t, out)) return Phase::kMoveToStart;
  f.resume = Phase::kMoveToStart;
  start_up(0.05);
  return Phase::kBackOff;
}

Phase BoxFillingCell::on_relieve(const Tick& k, hal::CellOutputs&) noexcept {
  BoxFillingState::Fsm& f = s_.fsm;
  if (!k.ended) return Phase::kRelieve;
  f.bias = k.wrench;
  f.place_step = 0;
  if (start_contact(f.u_world, p_.place_force_N, planning::ThresholdMode::kPerAxis, f.place_travel))
    return Phase::kPlace;
  return Phase::kRelieve;
}

Phase BoxFillingCell::on_place(const Tick& k, hal::CellOutputs&) noexcept {
  if (!k.ended) return Phase::kPlace;
  BoxFillingState::Fsm& f = s_.fsm;
  // The contact stops the motion with the reference a few mm past the measured pose (8 mm, 10 N into
  // the near wall with k = 1400 N/m, box_filling.yaml seed 7); released and lifted from there, the pads
  // dragged the 2 kg box 6 mm per place. Back to the measured position, 2 mm short along the slide, first.
  const auto relieve_along = [&](const Vec3& dir) {
    Iso3 relieved = f.ref.pose;
    relieved.translation().head<2>() = (kin_.world_T_tool.translation() - 0.002 * dir).head<2>();
    start_p2p(relieved);
  };
  if (f.place_step == 0 && p_.compact_slide && !p_.reorganize) {
    // compact_slide: along the box axis û barely moved on, towards the grid's origin side (Alg. 1 fills from
    // there), so that an item Alg. 1's 1 cm goal left beside its neighbour closes up. The first press relieved.
    const Vec2 u = f.placing.u_hat;
    const Vec2 dir = std::fabs(u.x()) < 0.3 ? Vec2(-1, 0) : std::fabs(u.y()) < 0.3 ? Vec2(0, -1) : Vec2(0, 0);
    if (dir.squaredNorm() > 0) {
      f.compact_world = s_.perception.world_T_grid.linear() * Vec3(dir.x(), dir.y(), 0.0);
      relieve_along(f.u_world);
      f.place_step = 1;
      return Phase::kPlace;
    }
  }
  if (f.place_step == 1) {
    f.bias = k.wrench;
    f.place_step = 2;
    if (start_contact(f.compact_world, p_.place_force_N, planning::ThresholdMode::kPerAxis, 0.5 * p_.item_diameter_m))
      return Phase::kPlace;
  }
  relieve_along(f.place_step == 2 ? f.compact_world : f.u_world);
  return Phase::kReleaseRelieve;
}

Phase BoxFillingCell::on_release_relieve(const Tick& k, hal::CellOutputs& out) noexcept {
  if (!k.ended) return Phase::kReleaseRelieve;
  out.commands[0].gripper_width_m = release_width();  // the press relieved: open
  return Phase::kRelease;
}

Phase BoxFillingCell::on_release(const Tick& k, hal::CellOutputs& out) noexcept {
  BoxFillingState::Fsm& f = s_.fsm;
  if (k.t - f.t0 < p_.release_s) return Phase::kRelease;
  BoxFillingState::Metrics& m = s_.metrics;
  f.carrying = false;
  f.blocked_count = 0;  // the box changed: its starts are worth looking at again
  ++m.placed;
  f.release_grid_frames = s_.perception.grid_frames;
  const double cycle = k.t - m.cycle_start;
  m.cycle_sum += cycle;
  m.cycle_max = std::max(m.cycle_max, cycle);
  if (m.placed <= int(m.cycles.size())) m.cycles[std::size_t(m.placed - 1)] = cycle;
  out.emit(hal::EventKind::kTaskState, "item %d placed, cycle %.1f s", m.placed, cycle);
  BoxFillingState::Reorganize& r = s_.reorg;
  if (p_.reorganize && r.entry >= 0 && r.entry < r.state.count && cin_.valid) {
    // Alg. 2: "once the item is placed, its final pose gets added" — the measured one, not the goal.
    const Vec3 g = s_.perception.world_T_grid.inverse() * kin_.world_T_tool.translation();
    r.state.items[std::size_t(r.entry)] = g.head<2>();
    ++m.reorganized;
    r.entry = -1;
  }
  start_up(p_.box_height_m + p_.approach_height_m);
  return Phase::kRetreat;
}

Phase BoxFillingCell::on_retreat(const Tick& k, hal::CellOutputs&) noexcept {
  return k.ended ? Phase::kLocateConveyor : Phase::kRetreat;
}

Phase BoxFillingCell::on_back_off(const Tick& k, hal::CellOutputs& out) noexcept {
  if (!k.ended) return Phase::kBackOff;
  BoxFillingState::Fsm& f = s_.fsm;
  if (++f.retries > p_.max_retries) {
    ++s_.metrics.failed;
    f.retries = 0;
    drop_reorganize_entry();
    out.emit(hal::EventKind::kFaultReaction, "giving up this item after %d retries", p_.max_retries);
    if (!p_.reorganize && f.carrying && p_.set_aside) {
      const Vec3& a = *p_.set_aside;
      out.emit(hal::EventKind::kFaultReaction, "setting the item aside at (%.3f, %.3f, %.3f)", a.x(), a.y(), a.z());
      Iso3 above = f.ref.pose;  // over the rim first, then across: the held item clears the box's walls
      above.translation() = Vec3(
          a.x(), a.y(),
          std::max(f.ref.pose.translation().z(), a.z() + p_.item_height_m + p_.approach_height_m + p_.box_height_m));
      if (start_p2p(above)) return Phase::kAsideApproach;
    }
    if (p_.reorganize && f.carrying) {
      // Reorganizing: put it back where it was picked (free when it was picked), straight down.
      BoxFillingState::Reorganize& r = s_.reorg;
      out.emit(hal::EventKind::kFaultReaction, "putting the item back at (%.3f, %.3f)", r.pick.x(), r.pick.y());
      r.placing.goal = r.placing.start = r.pick;
      r.placing.u_hat.setZero();
      r.placing.peg_in_hole = true;
    }
  }
  if (f.resume == Phase::kMoveToStart && f.carrying) {
    start_p2p(f.ref.pose);  // kLift ends at once and plans again
    return Phase::kLift;
  }
  return Phase::kLocateConveyor;
}

Phase BoxFillingCell::on_aside_approach(const Tick& k, hal::CellOutputs&) noexcept {
  // Above the spot: fast to just above it, then the contact motion down.
  BoxFillingState::Fsm& f = s_.fsm;
  if (!k.ended || pre_descend(p_.set_aside->z() + p_.item_height_m)) return Phase::kAsideApproach;
  f.bias = k.wrench;
  if (start_contact(-Vec3::UnitZ(), p_.contact_force_z_N, planning::ThresholdMode::kAlongDirection,
                    f.ref.pose.translation().z() - p_.set_aside->z() + 0.03))
    return Phase::kAsideDescend;
  return Phase::kAsideApproach;
}

Phase BoxFillingCell::on_aside_descend(const Tick& k, hal::CellOutputs& out) noexcept {
  if (!k.ended) return Phase::kAsideDescend;
  out.commands[0].gripper_width_m = p_.gripper_open_m;  // down: open
  return Phase::kAsideOpen;
}

Phase BoxFillingCell::on_aside_open(const Tick& k, hal::CellOutputs& out) noexcept {
  out.commands[0].gripper_width_m = p_.gripper_open_m;
  if (k.t - s_.fsm.t0 < p_.release_s) return Phase::kAsideOpen;
  s_.fsm.carrying = false;
  ++s_.metrics.set_aside;
  out.emit(hal::EventKind::kFaultReaction, "item set aside (%d so far)", s_.metrics.set_aside);
  start_up(p_.approach_height_m);
  return Phase::kAsideUp;
}

Phase BoxFillingCell::on_aside_up(const Tick& k, hal::CellOutputs&) noexcept {
  return k.ended ? Phase::kLocateConveyor : Phase::kAsideUp;
}

void BoxFillingCell::hold_bookkeeping(const Tick& k, hal::CellOutputs& out) noexcept {
  BoxFillingState::Fsm& f = s_.fsm;
  if (f.phase == Phase::kPaused) s_.metrics.paused_time += k.dt;
  if (f.holding_full) s_.metrics.full_time += k.dt;
  // Done when full for max_hold_s (if set) — also with a shell in the gripper: picked while there was room, its
  // place taken by the co-worker's items meanwhile (box_filling.yaml seed 2). It stays held (accounted for).
  if (p_.max_hold_s && f.holding_full && f.full_since >= 0 && k.t - f.full_since > *p_.max_hold_s && !f.done &&
      (!f.carrying || !p_.reorganize)) {
    f.done = true;
    if (f.carrying) out.emit(hal::EventKind::kTaskState, "box full: done, holding a shell that has no place left");
  }
}

void BoxFillingCell::control_and_telemetry(const Tick&, hal::CellOutputs& out) noexcept {
  const BoxFillingState::Fsm& f = s_.fsm;
  const bool paused = f.phase == Phase::kPaused;
  // Control: the adaptive impedance along û in "Place" only (seed 000 §3.5), isotropic elsewhere.
  cin_.desired_pose = paused ? f.hold_pose : f.ref.pose;
  cin_.desired_twist = paused ? Vec6::Zero() : f.ref.twist;
  cin_.mode = p_.adaptive_impedance ? control::ImpedanceMode::kAdaptive : control::ImpedanceMode::kStiff;
  cin_.motion_vector.reset();
  if (f.phase == Phase::kPlace && f.ref.motion_vector) cin_.motion_vector = f.ref.motion_vector;
  // The held shell's weight (libfranka's setLoad): uncompensated, k_low = 200 N/m across û let the 1.5 N shell
  // sag the tool 7 mm while sliding (measured z 0.789 against 0.797 desired, box_filling.yaml seed 7).
  cin_.load_wrench.setZero();
  if (f.carrying) cin_.load_wrench[2] = p_.item_mass_kg * 9.81;
  controller_.step(cin_, cout_);
  hal::RobotCommand& cmd = out.commands[0];
  cmd.mode = hal::CommandMode::kTorque;
  cmd.tau = cout_.tau;

  const BoxFillingState::Safety& sf = s_.safety;
  hal::RobotTelemetry& tm = out.telemetry.robots[0];
  tm.has_target = true;
  tm.O_T_EE_d = cin_.desired_pose;
  tm.has_ee = cin_.valid;
  if (cin_.valid) tm.O_T_EE = kin_.world_T_tool;  // the TCP, as the desired pose
  tm.has_impedance = true;
  tm.separation_m = sf.separation_m < 1e8 ? sf.separation_m : hal::RobotTelemetry::kNaN;
  tm.protective_distance_m = sf.separation_m < 1e8 ? sf.protective_m : hal::RobotTelemetry::kNaN;
  tm.speed_scale = sf.speed_scale;
  tm.K_diag = cout_.stiffness.diagonal();
  tm.D_diag = cout_.damping.diagonal();
  out.telemetry.panels[0].json = std::string_view(s_.overlay.json.data());
  out.telemetry.panels[0].version = s_.overlay.version;
  out.task_state = task_label();
}

std::vector<hal::Cell::Metric> BoxFillingCell::metrics() const {
  // Known occupied: evidence above the prior (OP > 0.5); a cell still at the prior (never seen, or its evidence
  // cancelled) is unknown and counted apart, not as occupied.
  int occupied = 0, unknown = 0;
  for (float v : grid_.probabilities()) occupied += v > 0.5f, unknown += v == 0.5f;
  const double cells = double(std::max(1, grid_.rows() * grid_.cols()));
  std::vector<Metric> m{
      {"items_placed_by_robot", double(s_.metrics.placed), ""},
      {"placements_failed", double(s_.metrics.failed), ""},
      {"empty_grasps", double(s_.metrics.empty_grasps), ""},
      {"wide_grasps", double(s_.metrics.wide_grasps), ""},
      {"slips", double(s_.metrics.slips), ""},
      {"items_set_aside", double(s_.metrics.set_aside), ""},
      {"layers_started", double(s_.metrics.layers), ""},
      {"force_aborts", double(s_.metrics.aborts), ""},
      {"cycle_time_mean", s_.metrics.placed ? s_.metrics.cycle_sum / s_.metrics.placed : 0.0, "s"},
      {"cycle_time_max", s_.metrics.cycle_max, "s"},
      {"max_contact_force", s_.metrics.max_force, "N"},
      {"max_force_any_phase", s_.metrics.max_force_any, "N"},
      {"max_contact_force_raw", s_.metrics.max_force_raw, "N"},
      {"max_force_any_phase_raw", s_.metrics.max_force_any_raw, "N"},
      {"pauses", double(s_.metrics.pauses), ""},
      {"time_paused", s_.metrics.paused_time, "s"},
      {"time_holding_box_full", s_.metrics.full_time, "s"},
      {"fill_ratio_grid", occupied / cells, ""},
      {"grid_unknown_share", unknown / cells, ""},
      {"separation_stops", double(s_.metrics.ssm_stops), ""},
      {"yields_to_coworker", double(s_.metrics.yields), ""},
      {"time_stopped_separation", s_.metrics.ssm_stopped_time, "s"},
      {"min_separation_tracked", s_.metrics.min_separation < 1e8 ? s_.metrics.min_separation : -1.0, "m"},
      {"box_full", s_.fsm.done && !p_.reorganize ? 1.0 : 0.0, ""},
      // The places of the box's packing (placing::packing_places over the box's inside): a full box takes them all.
      {"box_places", double(placing::packing_places(inner_length(p_), inner_width(p_), p_.item_diameter_m)), ""},
      // The box as the cell knows it: measured (measure_box) or given.
      {"box_length", p_.box_length_m, "m"},
      {"box_width", p_.box_width_m, "m"},
      {"box_height", p_.box_height_m, "m"},
      {"box_wall", p_.box_wall_m, "m"},
      {"box_measured", s_.perception.box_measured && p_.measure_box ? 1.0 : 0.0, ""},
      {"free_item_slots_initial", double(s_.metrics.slots_initial), ""},
      {"free_item_slots_last", double(s_.metrics.slots_last), ""},
      {"start_moves", double(s_.metrics.start_moves), ""},      // start_refine_m: starts moved for the pads
      {"high_landings", double(s_.metrics.high_landings), ""},  // the held item came down on something
      {"exact_places", double(s_.metrics.exact_places), ""},    // exact_fallback: planned where Alg. 1 saw no room
  };
  if (p_.reorganize) {
    m.push_back({"items_reorganized", double(s_.metrics.reorganized), ""});
    m.push_back({"all_reorganized", s_.fsm.done ? 1.0 : 0.0, ""});
    m.push_back({"reorganize_start_fallbacks", double(s_.metrics.reorg_start_fallbacks), ""});
    m.push_back({"reorganize_goal_item_picks", double(s_.metrics.blocked_goal_picks), ""});
    m.push_back(
        {"items_from_grid", double(s_.metrics.grid_items_added), ""});     // most the grid added to Hough's in a plan
    m.push_back({"items_left_in_place", double(s_.metrics.adopted), ""});  // no room for a pad: counted as reorganized
  }
  m.push_back({"time_reduced_speed", reduced_s_, "s"});        // the separation's speed scale in (0, 1)
  m.push_back({"people_perceived", people_ ? 1.0 : 0.0, ""});  // people_source: 1 perceived, 0 the oracle skeleton
  if (people_) {
    m.push_back({"people_frames", double(people_->frames()), ""});
    m.push_back({"time_people_unknown", people_unsafe_s_, "s"});  // k = 0: stale, learning, no frame — not distance
    // Evaluation (ground truth): the true avatar–arm capsule distance, least over the people frames, and over those
    // while the arm's reference moved.
    m.push_back({"min_separation_true", people_min_true_m_ < 1e8 ? people_min_true_m_ : -1.0, "m"});
    m.push_back(
        {"min_separation_true_moving", people_min_true_moving_m_ < 1e8 ? people_min_true_moving_m_ : -1.0, "m"});
    m.push_back({"ssm_violation_frames", double(people_violation_frames_), ""});  // d_true < S, driven, not yielding
  }
  for (int i = 0; i < std::min(s_.metrics.placed, int(s_.metrics.cycles.size())); ++i)
    m.push_back({"cycle_time_item_" + std::to_string(i + 1), s_.metrics.cycles[std::size_t(i)], "s"});
  return m;
}

const char* BoxFillingCell::failure() const noexcept {
  if (s_.perception.depth_slot < 0) return "the scenario has no image stream for the box depth camera (role box_depth)";
  if (s_.perception.grey_slot < 0) return "the scenario has no image stream for the box grey camera (role box_grey)";
  if (s_.perception.depth_stamp < 0) return "no frame from the box depth camera ever arrived";
  if (!s_.perception.box_measured) return "the box was never measured in the depth image (measure_box)";
  if (!s_.perception.box_seen) return "the box was never found in the depth image";
  if (people_ && !people_->ready())
    return "the people pipeline never learned its background (no frames from the people cameras?)";
  return nullptr;
}

}  // namespace cellmate::cells
