// cellmate/cells/cell_params.cpp — see cell_params.hpp. Defaults are the params structs' own.
#include "cellmate/cells/cell_params.hpp"

#include <cmath>

namespace cellmate::cells {
namespace {

// A field of the params struct P, for the table's accessors.
#define CM_FIELD(member) \
  [](P & p) -> auto& { return p.member; }

const ParamRange kAnyForce{0.0, 500.0, true, false};  // N
const ParamRange kStiffness{0.0, 1e5, false, false};  // N/m

ParamTable<BoxFillingParams> make_box_filling() {
  using P = BoxFillingParams;
  ParamTable<P> t;
  // Roles: what the cell needs from the scenario, bound by id.
  t.role({"arm", RoleKind::kRobot, {}, "the arm that picks and places (torque control, a gripper)", true, ""},
         [](P&, const std::string&) {});
  t.role({"wrench",
          RoleKind::kSensor,
          {"wrench", "ft_sensor"},
          "the arm's external wrench (contact detection, seed 000 §3.4)",
          true,
          "arm"},
         [](P&, const std::string&) {});
  t.role({"box_depth",
          RoleKind::kSensor,
          {"depth_camera"},
          "depth camera above the box (box detection, the grid)",
          true,
          ""},
         [](P& p, const std::string& id) { p.depth_sensor = id; });
  t.role({"box_grey",
          RoleKind::kSensor,
          {"intensity_camera"},
          "grey camera at the depth camera's place (conveyor marker, items detection)",
          true,
          ""},
         [](P& p, const std::string& id) { p.grey_sensor = id; });
  t.role({"box", RoleKind::kObject, {"box"}, "the box to fill (its size; the detector measures its pose)", true, ""},
         [](P&, const std::string&) {});
  t.role({"conveyor",
          RoleKind::kObject,
          {"marker"},
          "the conveyor's ArUco marker (seed 000 §3.1; not needed with reorganize: true)",
          false,
          ""},
         [](P&, const std::string&) {});
  t.role({"people_depth",
          RoleKind::kSensor,
          {"depth_camera"},
          "depth camera watching the co-worker (people_source perceived: seed 001's pipeline)",
          false,
          ""},
         [](P& p, const std::string& id) { p.people_depth_sensor = id; });
  t.role({"people_depth2", RoleKind::kSensor, {"depth_camera"}, "a second people depth camera (optional)", false, ""},
         [](P& p, const std::string& id) { p.people_depth2_sensor = id; });
  t.role({"people_thermal",
          RoleKind::kSensor,
          {"thermal_camera"},
          "thermal camera beside the people depth camera (P08's thermal check)",
          false,
          ""},
         [](P& p, const std::string& id) { p.people_thermal_sensor = id; });
  // Items.
  t.number("item_diameter", "m", "diameter of the cylindrical items (motor shells, seed 000 §4)",
           CM_FIELD(item_diameter_m), between(0.005, 0.5));
  t.number("item_height", "m", "height of the items", CM_FIELD(item_height_m), between(0.005, 0.5));
  t.number("item_mass", "kg", "mass compensated while an item is held (default: the scenario's first item's)",
           CM_FIELD(item_mass_kg), between(0.0, 20.0));
  t.number("stale_image", "s", "a camera frame older than this is stale: wait", CM_FIELD(stale_image_s), positive());
  t.number("stale_pause", "s", "stale longer than this: pause with an event", CM_FIELD(stale_pause_s), positive());
  t.integer("depth_stride", "", "depth processing reads every n-th pixel along rows and columns (1: all)",
            CM_FIELD(depth_stride), between(1, 8));
  t.vec("grasp_offset", "m",
        "the fixed marker-to-grasp offset in the marker frame (seed 000 §3.1), tool z down (default: where the "
        "conveyor's hold zone or end stop makes the first item stop)",
        CM_FIELD(grasp_offset_m), between(-1.0, 1.0));
  // Motions (seed 000 §3.4, §5).
  t.number("max_linear_velocity", "m/s", "point-to-point path speed limit",
           CM_FIELD(limits.max_linear_velocity_m_per_s), between(0.001, 2.0));
  t.number("max_linear_acceleration", "m/s²", "point-to-point acceleration limit",
           CM_FIELD(limits.max_linear_acceleration_m_per_s2), between(0.001, 20.0));
  t.number("max_angular_velocity", "rad/s", "point-to-point rotation speed limit",
           CM_FIELD(limits.max_angular_velocity_rad_per_s), between(0.001, 10.0));
  t.number("max_angular_acceleration", "rad/s²", "point-to-point rotation acceleration limit",
           CM_FIELD(limits.max_angular_acceleration_rad_per_s2), between(0.001, 100.0));
  t.number("approach_height", "m", "above the grasp and start points", CM_FIELD(approach_height_m), between(0.0, 0.5));
  t.number("contact_speed", "m/s", "guarded (contact-detection) motion speed", CM_FIELD(contact_speed_m_per_s),
           between(0.001, 0.5));
  t.number("fast_descent_margin", "m", "point-to-point down to this above the expected contact, then guarded",
           CM_FIELD(fast_descent_margin_m), between(0.0, 0.5));
  t.number("contact_force_z", "N", "contact threshold touching the conveyor or the box floor (seed 000 §5: 3 N)",
           CM_FIELD(contact_force_z_N), kAnyForce);
  t.number("place_force", "N", "contact threshold while sliding, projected on û (seed 000 §5: 10 N)",
           CM_FIELD(place_force_N), kAnyForce);
  t.integer("landing_probes", "",
            "a held item that lands on something is moved away from the contact (the wrench's moment) this often",
            CM_FIELD(landing_probes), between(0, 10));
  t.number("landing_shift", "m", "how far a probed landing moves away from the contact", CM_FIELD(landing_shift_m),
           between(0.0005, 0.03));
  t.number("probe_press", "m", "a probed landing is pressed this far below where it met something",
           CM_FIELD(probe_press_m), between(0.0, 0.02));
  t.number("probe_force", "N", "a probed landing's press stops at this force above the landing's",
           CM_FIELD(probe_force_N), between(0.5, 30.0));
  t.number("probe_s", "s", "a probed landing averages the wrench this long", CM_FIELD(probe_s), between(0.01, 2.0));
  t.number("items_wait", "s", "a place waits at most this long for the items detector to see the box again",
           CM_FIELD(items_wait_s), between(0.0, 30.0));
  t.number("place_debounce", "s", "the sliding threshold must hold this long (an impact peak is not the wall)",
           CM_FIELD(place_debounce_s), between(0.0, 0.1));
  t.number("preload_relief", "m", "lift after touching the floor, before sliding", CM_FIELD(preload_relief_m),
           between(0.0, 0.05));
  t.number("abort_force", "N", "far above any expected contact: stop, back off, retry", CM_FIELD(abort_force_N),
           kAnyForce);
  t.number("abort_debounce", "s", "the abort force must last this long (an impact peak is not an overload)",
           CM_FIELD(abort_debounce_s), between(0.0, 1.0));
  t.flag("adaptive_impedance", "adapt the stiffness along û while placing (false: the stiff controller, Fig. 10)",
         CM_FIELD(adaptive_impedance));
  // The impedance controller (seed 000 §3.3, eqs. (6)–(9)).
  t.number("k_high", "N/m", "stiffness along the motion vector û (seed 000 §5, eq. (8))",
           CM_FIELD(impedance.k_high_N_per_m), kStiffness);
  t.number("k_low", "N/m", "stiffness across û (seed 000 §5, eq. (8))", CM_FIELD(impedance.k_low_N_per_m), kStiffness);
  t.number("k_free", "N/m", "isotropic stiffness without a motion vector", CM_FIELD(impedance.k_free_N_per_m),
           kStiffness);
  t.number("k_stiff", "N/m", "isotropic stiffness of the stiff controller", CM_FIELD(impedance.k_stiff_N_per_m),
           kStiffness);
  t.number("k_rot", "N·m/rad", "rotational stiffness", CM_FIELD(impedance.k_rot_Nm_per_rad), between(0.0, 1000.0));
  t.number("damping_ratio", "", "ζ in d = 2ζ√(k m)", CM_FIELD(impedance.damping_ratio), between(0.0, 10.0));
  t.number("effective_mass", "kg", "m in d = 2ζ√(k m)", CM_FIELD(impedance.effective_mass_kg), positive());
  t.number("effective_inertia", "kg·m²", "I in d = 2ζ√(k I)", CM_FIELD(impedance.effective_inertia_kgm2), positive());
  t.number("filter_f", "", "eq. (9)'s filter factor f per 1 ms (seed 000 §5: 0.005)", CM_FIELD(impedance.filter_f),
           unit_open_closed());
  t.number("nullspace_stiffness", "N·m/rad", "eq. (6)'s null-space stiffness",
           CM_FIELD(impedance.nullspace_stiffness_Nm_per_rad), between(0.0, 100.0));
  t.number("max_torque_rate", "N·m/s", "commanded torque rate limit", CM_FIELD(impedance.max_torque_rate_Nm_per_s),
           positive());
  t.optional_number("nullspace_damping", "N·m·s/rad", "null-space damping (default: 2√nullspace_stiffness)",
                    CM_FIELD(impedance.nullspace_damping_Nms_per_rad), non_negative());
  t.flag("compensate_gravity", "add g(q) to the torque (false for a robot that adds it itself, Panda FCI)",
         CM_FIELD(impedance.compensate_gravity));
  t.number("hold_damping", "N·m·s/rad", "joint damping of the safe hold command",
           CM_FIELD(impedance.hold_damping_Nms_per_rad), non_negative());
  t.number("filter_reference_period", "s", "the period filter_f is stated for (eq. (9); seed 000 §5: 1 ms)",
           CM_FIELD(impedance.filter_reference_period_s), between(1e-5, 1.0));
  t.number("pinv_damping", "m²", "λ² in J† = Jᵀ(JJᵀ + λ²I)⁻¹ (tiny: only guards a singular Jacobian)",
           CM_FIELD(impedance.pinv_damping), between(0.0, 1.0));
  // Gripper.
  t.number("gripper_open", "m", "opening of the open gripper", CM_FIELD(gripper_open_m), between(0.0, 0.2));
  t.number("grasp_settle", "s", "closing time before the grasp is judged", CM_FIELD(grasp_settle_s), between(0.0, 5.0));
  t.number("grasp_min_width", "m", "narrower after closing, or while carrying: no item", CM_FIELD(grasp_min_width_m),
           between(0.0, 0.2));
  t.number("grasp_max_extra", "m", "wider than the item by more than this: something else is between the pads",
           CM_FIELD(grasp_max_extra_m), between(0.0, 0.1));
  t.number("slip_debounce", "s", "a narrow opening while carrying must last this long to be a slip",
           CM_FIELD(slip_debounce_s), between(0.0, 1.0));
  t.number("release", "s", "time the gripper takes to open", CM_FIELD(release_s), between(0.0, 5.0));
  t.number("force_filter", "s", "time constant of the reported force peaks' low-pass", CM_FIELD(force_filter_s),
           between(0.0, 1.0));
  t.number("release_extra", "m", "in the box the fingers open to the item's diameter + this", CM_FIELD(release_extra_m),
           between(0.0, 0.1));
  t.integer("max_retries", "", "placement attempts of one held item before it is set aside or counted failed",
            CM_FIELD(max_retries), between(0, 20));
  t.optional_vec("set_aside", "m", "where an item that could not be placed is put down (world, bottom centre)", 3,
                 CM_FIELD(set_aside), between(-10.0, 10.0));
  // Perception: the occupancy grid, the conveyor marker, the box.
  t.flag("measure_box",
         "measure the box's size, walls and the bench height from depth (seed 000 §3.1); false: "
         "take them from the scenario's box object",
         CM_FIELD(measure_box));
  t.number("resolution", "m", "occupancy grid cell side (seed 000 §5: 1 cm)", CM_FIELD(resolution_m),
           between(0.002, 0.05));
  t.integer("grid_min_points", "", "content points in a cell for an occupied measurement", CM_FIELD(grid_min_points),
            between(1, 1000));
  t.number("grid_occupied_fraction", "", "and at least this share of the cell's points (0: any)",
           CM_FIELD(grid_occupied_fraction), between(0.0, 1.0));
  t.number("grid_partial_cell", "", "a strip at the far walls this share of a cell wide gets a cell (1: whole cells)",
           CM_FIELD(grid_partial_cell), between(0.05, 1.0));
  t.integer("marker_lock_frames", "", "agreeing marker detections that lock (or move) the pick pose",
            CM_FIELD(marker_lock_frames), between(1, 100));
  t.number("marker_tolerance", "m", "a later detection further than this from the lock disagrees",
           CM_FIELD(marker_tolerance_m), between(0.0, 0.2));
  t.flag("marker_subpixel", "refine the conveyor marker's corners to subpixel accuracy (OpenCV cornerSubPix)",
         CM_FIELD(conveyor.subpixel_corners));
  t.number("marker_max_reprojection", "px", "a marker pose whose corners reproject worse than this (RMS) is rejected",
           CM_FIELD(conveyor.max_reprojection_error_px), between(0.01, 50.0));
  t.number("box_event_debounce", "s", "\"box lost\" is logged after it stays lost this long",
           CM_FIELD(box_event_debounce_s), between(0.0, 10.0));
  // Yielding and speed and separation (after ISO/TS 15066 §5.5.4, simplified; not a certified safety function).
  t.number("hand_margin", "m", "a wrist this close to the box's footprint is at the box", CM_FIELD(hand_margin_m),
           between(0.0, 2.0));
  t.number("hand_approach_margin", "m", "a wrist this close is coming to the box: the arm stays out",
           CM_FIELD(hand_approach_margin_m), between(0.0, 3.0));
  t.number("yield_clear", "s", "the hand must have left the box this long before the arm goes back in",
           CM_FIELD(yield_clear_s), between(0.0, 60.0));
  t.flag("separation_monitoring", "scale the path speed by the separation to the tracked co-worker",
         CM_FIELD(separation_monitoring));
  t.number("human_speed_floor", "m/s", "least co-worker speed v_h in the protective distance",
           CM_FIELD(human_speed_floor_m_per_s), between(0.0, 5.0));
  t.integer("speed_window", "", "tracker frames over which the co-worker's speed is measured", CM_FIELD(speed_window),
            between(2, 64));
  t.number("reaction_time", "s", "T_r: tracker period plus latency", CM_FIELD(reaction_time_s), between(0.0, 2.0));
  t.number("stopping_time", "s", "T_s: the arm's stopping time from the path speed", CM_FIELD(stopping_time_s),
           between(0.0, 5.0));
  t.number("tracking_error", "m", "Z_d: the tracker's position uncertainty", CM_FIELD(tracking_error_m),
           between(0.0, 1.0));
  t.number("robot_error", "m", "Z_r: the robot's position uncertainty", CM_FIELD(robot_error_m), between(0.0, 1.0));
  t.number("slow_band", "m", "the speed scales from 0 at S_p to 1 at S_p + this", CM_FIELD(slow_band_m),
           between(0.0, 5.0));
  t.number("resume_margin", "m", "after a stop, resume above S_p + this", CM_FIELD(resume_margin_m), between(0.0, 1.0));
  t.number("max_track_age", "s", "a tracked co-worker older than this is stale: stop", CM_FIELD(max_track_age_s),
           positive());
  // People (issue 21 §4): perceived through seed 001's pipeline (default), or the oracle skeleton.
  t.choice(
      "people_source",
      "where the co-worker comes from: seed 001's detection pipeline on the people cameras, or the tracked skeleton "
      "(the simulator's truth; with the capsule separation monitor above)",
      {"perceived", "oracle"}, [](const P& p) { return std::string(to_string(p.people_source)); },
      [](P& p, const std::string& s) {
        p.people_source = s == "oracle" ? PeopleSource::kOracle : PeopleSource::kPerceived;
      });
  t.flag("people_adaptive", "perceived: the adaptive S(t) of seed 001 eq. (2) with the fuzzy alpha; false: eq. (1)",
         CM_FIELD(people_adaptive));
  t.number("people_sensor_uncertainty", "m", "perceived: Z_S of eq. (1) (P03 Table 3: 0.1067 m)",
           CM_FIELD(people_sensor_uncertainty_m), between(0.0, 2.0));
  t.number("people_intrusion", "m", "perceived: C of eq. (1), the intrusion distance (P03: 0.20 m)",
           CM_FIELD(people_intrusion_m), between(0.0, 2.0));
  t.number("people_rated_speed", "m/s", "perceived: v_R of eq. (1), the arm's maximum speed (constant S)",
           CM_FIELD(people_rated_speed_m_per_s), positive());
  t.integer("people_stride", "px", "perceived: the people pipeline's pixel stride", CM_FIELD(people_stride),
            between(1.0, 16.0));
  t.integer("people_min_cluster_points", "", "perceived: smallest cluster (points at the stride) kept",
            CM_FIELD(people_min_cluster_points), between(1.0, 100000.0));
  t.number("people_min_temperature", "°C", "perceived: a cluster colder than this (mean) is not a person (P08: 30 °C)",
           CM_FIELD(people_min_temperature_C), between(0.0, 39.9));
  t.number("people_max_frame_age", "s", "perceived: a newest people frame older than this is stale: stop",
           CM_FIELD(people_max_frame_age_s), positive());
  t.number("people_hand_approach_margin", "m",
           "perceived: person points this close to the box's footprint are coming to it (the wrists' "
           "hand_approach_margin; the torso at the bench front must stay outside)",
           CM_FIELD(people_hand_approach_margin_m), between(0.0, 3.0));
  t.number("people_nu", "", "perceived: the arm at full speed beyond nu S (seed 001: 2)", CM_FIELD(people_nu),
           between(1.0, 10.0));
  t.number("people_resume_margin", "m", "perceived: after a stop, resume at d >= S + this",
           CM_FIELD(people_resume_margin_m), between(0.0, 1.0));
  // Reorganize mode (seed 000 Alg. 2).
  t.flag("reorganize", "pick from the box and place again (Alg. 2) instead of filling from the conveyor",
         CM_FIELD(reorganize));
  t.number("items_min_radius", "m", "items detection: smallest item radius", CM_FIELD(items.min_radius_m),
           between(0.001, 0.5));
  t.number("items_max_radius", "m", "items detection: largest item radius", CM_FIELD(items.max_radius_m),
           between(0.001, 0.5));
  t.number("items_radius_search_margin", "", "items detection: pixel radius range = metric range ± this share",
           CM_FIELD(items.radius_search_margin), between(0.0, 1.0));
  t.number("items_mask_inset", "m", "items detection: the opening is inset by the wall and this",
           CM_FIELD(items.mask_inset_m), between(0.0, 0.1));
  t.integer("items_depth_window", "px", "items detection: centre depth is the median over (2r+1)² pixels",
            CM_FIELD(items.depth_window_px), between(0, 20));
  t.number("items_fallback_top_height", "m", "items detection: item top above the floor when the centre has no depth",
           CM_FIELD(items.fallback_top_height_m), between(0.0, 0.5));
  t.integer("items_max", "", "items detection: most items detected in one frame", CM_FIELD(items.max_items),
            between(1, 1024));
  t.number("reorganize_settle", "s", "parked beside the box this long before detecting", CM_FIELD(reorganize_settle_s),
           between(0.0, 30.0));
  t.vec("park_offset", "m", "park pose while detecting: offset from the box's floor centre (world)",
        CM_FIELD(park_offset_m), between(-2.0, 2.0));
  t.vec("park_finger_axis", "", "finger closing axis of the park pose (world, horizontal)", CM_FIELD(park_finger_axis),
        between(-1.0, 1.0));
  t.number("finger_clearance", "m", "around each pad's footprint when choosing the finger yaw",
           CM_FIELD(finger_clearance_m), between(0.0, 0.05));
  t.flag("goal_finger_yaw", "turn the held item so the pads close along the goal's freest axis",
         CM_FIELD(goal_finger_yaw));
  t.number("start_refine", "m",
           "goal_finger_yaw: move Alg. 1's start up to this far to where the item and its pads come down on free cells "
           "(0: Alg. 1's start)",
           CM_FIELD(start_refine_m), between(0.0, 0.05));
  // Holding a full box.
  t.flag("new_layers", "a flat sheet over a full layer becomes the grid's new floor", CM_FIELD(new_layers));
  t.integer("layer_frames", "", "flat-surface frames in a row for a new layer", CM_FIELD(layer_frames),
            between(1, 1000));
  t.integer("layer_nx", "", "new layer: lattice points along the box's length", CM_FIELD(layer.nx), between(1, 16));
  t.integer("layer_ny", "", "new layer: lattice points along the box's width", CM_FIELD(layer.ny), between(1, 16));
  t.number("layer_inset", "m", "new layer: lattice kept this far from the inner walls", CM_FIELD(layer.inset_m),
           between(0.0, 0.2));
  t.number("layer_probe_height", "m", "new layer: height at which a lattice point is projected into the image",
           CM_FIELD(layer.probe_height_m), between(0.0, 0.5));
  t.number("layer_tolerance", "m", "new layer: a sample this close to the median height is on the surface",
           CM_FIELD(layer.tolerance_m), between(0.0, 0.1));
  t.number("layer_min_fraction", "", "new layer: share of the samples on the surface for it to be flat",
           CM_FIELD(layer.min_fraction), unit_open_closed());
  t.integer("layer_window", "px", "new layer: median window radius of each depth read", CM_FIELD(layer.window),
            between(0, 10));
  t.number("no_item_event", "s", "no item at the pick point this long: said once", CM_FIELD(no_item_event_s),
           positive());
  t.number("done_after", "s", "reorganize mode: every item reorganized this long: done", CM_FIELD(done_after_s),
           positive());
  t.optional_number("place_finger_angle", "rad",
                    "goal_finger_yaw: the pads close along this angle from the box's length or 90° from it "
                    "(default: any of 12, by the pads' cost)",
                    CM_FIELD(place_finger_angle), between(-3.2, 3.2));
  t.flag("compact_slide", "after the slide along û, a second one along the other box axis until contact",
         CM_FIELD(compact_slide));
  t.flag("refine_from_items",
         "start_refine: move the start where the item and its pads are clearest of the items seen (detector) and walls",
         CM_FIELD(refine_from_items));
  t.flag("exact_fallback",
         "refine_from_items: no free subgrid, but room between the items seen: peg-in-hole at the clearest place",
         CM_FIELD(exact_fallback));
  t.number("exact_fallback_clearance", "m", "exact_fallback: the least clearance of the item and its pads",
           CM_FIELD(exact_fallback_clearance_m), between(0.0, 0.02));
  t.optional_number("max_hold", "s",
                    "fill mode: end the run as done after the box stayed full this long "
                    "(default: hold until space appears or the scenario ends)",
                    CM_FIELD(max_hold_s), positive());
  t.vec("place_error", "m", "experiments only: added to Alg. 1's goal and start (box grid frame), Fig. 10",
        CM_FIELD(place_error_m), between(-0.05, 0.05));
  return t;
}

ParamTable<OcclusionPickParams> make_occlusion_pick() {
  using P = OcclusionPickParams;
  ParamTable<P> t;
  t.role({"worker", RoleKind::kRobot, {}, "the arm that picks and places (position control, a gripper)", true, ""},
         [](P&, const std::string&) {});
  t.role({"camera_arm", RoleKind::kRobot, {}, "the arm that carries the camera (position control)", true, ""},
         [](P&, const std::string&) {});
  t.role({"camera",
          RoleKind::kSensor,
          {"intensity_camera"},
          "the grey camera on the camera arm's last link",
          true,
          "camera_arm"},
         [](P& p, const std::string& id) { p.camera_sensor = id; });
  t.role({"table", RoleKind::kObject, {"table"}, "the table the cubes stand on (the planner's obstacle)", true, ""},
         [](P&, const std::string&) {});
  t.choice(
      "method", "posture choice: seed 003's all-solution IK with the occlusion check, or the baseline (§9)",
      {"all_solutions", "baseline"},
      [](const P& p) { return std::string(p.method == OcclusionMethod::kBaseline ? "baseline" : "all_solutions"); },
      [](P& p, const std::string& s) {
        p.method = s == "baseline" ? OcclusionMethod::kBaseline : OcclusionMethod::kAllSolutions;
      });
  {
    ParamInfo views{"camera_views",
                    ParamType::kVector,
                    "m",
                    "candidate camera views: eye x y z, look-at x y z, … (6 numbers per view; block 2)",
                    between(-10.0, 10.0),
                    -6,
                    {},
                    {}};
    views.required = true;
    t.custom(std::move(views), [](P& p, const ParamValue& v) {
      const auto& xs = std::get<std::vector<double>>(v);
      p.camera_views.clear();
      for (std::size_t i = 0; i + 5 < xs.size(); i += 6)
        p.camera_views.emplace_back(Vec3(xs[i], xs[i + 1], xs[i + 2]), Vec3(xs[i + 3], xs[i + 4], xs[i + 5]));
    });
  }
  t.integer("target_tag", "", "AprilTag id of the cube to pick (a marker object with this id)", CM_FIELD(target_tag),
            between(0, 586));
  {
    ParamInfo tags{"visible_tags",
                   ParamType::kVector,
                   "",
                   "the other cubes' tags, whose lines of sight must stay free",
                   between(0, 586),
                   0,
                   {},
                   {}};
    tags.whole = true;
    std::vector<double> d;
    for (int id : t.defaults().visible_tags) d.push_back(id);
    if (!d.empty()) tags.default_value = ParamValue(d);
    t.custom(std::move(tags), [](P& p, const ParamValue& v) {
      p.visible_tags.clear();
      for (double x : std::get<std::vector<double>>(v)) p.visible_tags.push_back(int(x));
    });
  }
  t.number("cube_size", "m", "edge of the cubes", CM_FIELD(cube_size_m), between(0.005, 0.2));
  t.number("d_th", "m", "occlusion threshold: largest link radius + buffer (seed 003 §8.2)", CM_FIELD(d_th_m),
           between(0.0, 0.5));
  t.choice(
      "occlusion_geometry",
      "block 4's link segments: the seed's eq. (19) polyline, the collision capsules' axes, or auto "
      "(capsules if the model has them, else the polyline)",
      {"polyline", "capsules", "auto"},
      [](const P& p) {
        return std::string(p.occlusion_geometry == planning::LinkSegmentSource::kCollisionCapsules ? "capsules"
                           : p.occlusion_geometry == planning::LinkSegmentSource::kAuto            ? "auto"
                                                                                                   : "polyline");
      },
      [](P& p, const std::string& s) {
        p.occlusion_geometry = s == "capsules" ? planning::LinkSegmentSource::kCollisionCapsules
                               : s == "auto"   ? planning::LinkSegmentSource::kAuto
                                               : planning::LinkSegmentSource::kJointAxisPolyline;
      });
  t.flag("target_cone",
         "keep d_th from the camera's sight of the target itself and plan around it (Fig. 8's third "
         "pyramid)",
         CM_FIELD(target_cone));
  t.number("target_cone_keep_out", "m", "the target's sight pyramid ends this far from its tag (the gripper enters it)",
           CM_FIELD(target_cone_keep_out_m), between(0.0, 1.0));
  t.flag("derive_views", "block 2 derives new camera views by geometry (false: only the configured views, in order)",
         CM_FIELD(derive_views));
  t.number("operator_arm_radius", "m", "cylinders around the tracked operator's arm", CM_FIELD(operator_arm_radius_m),
           between(0.0, 0.5));
  t.number("hand_length", "m", "the operator's hand beyond the wrist", CM_FIELD(hand_length_m), between(0.0, 0.5));
  t.vec("drop_point", "m", "where the cube's bottom centre goes (world)", CM_FIELD(drop_point), between(-10.0, 10.0));
  t.number("approach_height", "m", "above the grasp and drop points", CM_FIELD(approach_height_m), between(0.0, 0.5));
  t.number("grasp_above_centre", "m", "grasp point above the cube's centre", CM_FIELD(grasp_above_centre_m),
           between(-0.1, 0.1));
  t.number("drop_release_height", "m", "cube bottom above the table when released", CM_FIELD(drop_release_height_m),
           between(0.0, 0.1));
  t.number("speed_scale", "", "fraction of the joint velocity limits the trajectories use", CM_FIELD(speed_scale),
           unit_open_closed());
  t.number("planning_margin", "m", "clearance the planner keeps", CM_FIELD(planning_margin_m), between(0.0, 0.2));
  t.number("detect_timeout", "s", "block 1 waits this long for the target tag", CM_FIELD(detect_timeout_s), positive());
  t.number("settle", "s", "camera settle time before detecting", CM_FIELD(settle_s), between(0.0, 10.0));
  t.number("grasp_settle", "s", "closing time before the grasp is judged", CM_FIELD(grasp_settle_s),
           between(0.0, 10.0));
  t.number("release", "s", "time the gripper takes to open", CM_FIELD(release_s), between(0.0, 10.0));
  t.number("gripper_open", "m", "opening of the open gripper", CM_FIELD(gripper_open_m), between(0.0, 0.2));
  t.number("grasp_min_width", "m", "narrower after closing: nothing between the fingers", CM_FIELD(grasp_min_width_m),
           between(0.0, 0.2));
  t.number("grasp_slip_width", "m", "opening change while carrying that means the cube is no longer held",
           CM_FIELD(grasp_slip_width_m), between(0.0, 0.1));
  t.integer("max_repicks", "", "picks again after a drop, then fail", CM_FIELD(max_repicks), between(0, 20));
  t.number("release_ramp", "s", "the gripper opens as a ramp over this time (0: a step)", CM_FIELD(release_ramp_s),
           between(0.0, 5.0));
  t.number("servo_kp", "1/s²", "the simulator's/driver's position servo gain (gravity fed forward)", CM_FIELD(servo_kp),
           positive());
  t.number("servo_kv", "1/s", "the position servo's velocity gain", CM_FIELD(servo_kv), non_negative());
  t.number("cube_mass", "kg", "mass compensated while a cube is held", CM_FIELD(cube_mass_kg), between(0.0, 10.0));
  t.numbers("view_ring_radii", "m", "block 2's derived eyes: horizontal distances to the objects' centroid", 0,
            CM_FIELD(view_ring_radii_m), between(0.0, 3.0));
  t.numbers("view_height_offsets", "m", "derived eye heights: the configured views' mean + these", 0,
            CM_FIELD(view_height_offsets_m), between(-2.0, 2.0));
  t.integer("view_ring_azimuths", "", "derived eye points per ring", CM_FIELD(view_ring_azimuths), between(1, 360));
  t.number("min_view_elevation", "rad", "derived eyes see every tag at least this high above the table plane",
           CM_FIELD(min_view_elevation_rad), between(0.0, 1.5707963267948966));
  t.number("view_corridor_height", "m", "sight corridor from the pad to above the wrist",
           CM_FIELD(view_corridor_height_m), between(0.0, 2.0));
  t.integer("max_camera_views", "", "views tried per episode (block 2, the first included)", CM_FIELD(max_camera_views),
            between(1, 100));
  t.number("monitor_stop_distance", "m", "stop when the measured capsules are this close to the operator's arm",
           CM_FIELD(monitor_stop_distance_m), between(0.0, 1.0));
  t.number("stop_decel", "rad/s²", "the smooth stop's peak deceleration, per joint", CM_FIELD(stop_decel_rad_s2),
           positive());
  t.integer("max_operator_replans", "", "operator stops replanned per episode; the next one fails it",
            CM_FIELD(max_operator_replans), between(0, 100));
  t.number("replan_wait", "s", "after a stop, a path is looked for this long, then fail", CM_FIELD(replan_wait_s),
           positive());
  t.number("stale_joint", "s", "joint readings older than this are stale: hold (no transition)",
           CM_FIELD(stale_joint_s), positive());
  return t;
}

ParamTable<DemoCellParams> make_demo() {
  using P = DemoCellParams;
  ParamTable<P> t;
  t.number("segment_time", "s", "waypoint-to-waypoint segment time at full speed", CM_FIELD(segment_time_s),
           positive());
  t.number("swing", "rad", "amplitude of the waypoints around the start posture", CM_FIELD(swing_rad),
           between(0.0, 3.2));
  t.number("slow_distance", "m", "full speed beyond this separation", CM_FIELD(slow_distance_m), non_negative());
  t.number("stop_distance", "m", "stop below this separation", CM_FIELD(stop_distance_m), non_negative());
  t.number("resume_margin", "m", "resume beyond stop_distance + this", CM_FIELD(resume_margin_m), non_negative());
  t.number("contact_force", "N", "external force that pauses the motion", CM_FIELD(contact_force_N), kAnyForce);
  t.number("contact_pause", "s", "pause after a contact", CM_FIELD(contact_pause_s), non_negative());
  t.number("kp", "N·m/rad", "joint stiffness (torque mode)", CM_FIELD(kp), non_negative());
  t.number("kd", "N·m·s/rad", "joint damping (torque mode)", CM_FIELD(kd), non_negative());
  return t;
}

ParamTable<TeamCarryCellParams> make_team_carry() {
  using P = TeamCarryCellParams;
  ParamTable<P> t;
  // Gains of seed 001 P01 (L396) as defaults.
  t.number("k_sigma", "1/s", "CLIK (9) velocity gain k_sigma (seed 001 L396: 20)", CM_FIELD(carry.k_sigma_per_s),
           positive());
  t.number("lambda_sigma", "1/s^2", "CLIK (9) position gain lambda_sigma (seed 001 L396: 100)",
           CM_FIELD(carry.lambda_sigma_per_s2), positive());
  t.number("k_d", "1/s", "scaling dynamics (30) k_d (seed 001 L396: 4.5)", CM_FIELD(carry.scaling.k_d_per_s),
           positive());
  t.number("k_p", "1/s^2", "scaling dynamics (30) k_p (seed 001 L396: 5)", CM_FIELD(carry.scaling.k_p_per_s2),
           positive());
  t.number("impedance_mass", "", "M = this * I of (32) (seed 001 L396: I)", CM_FIELD(carry.mass), positive());
  t.number("impedance_damping", "1/s", "D = this * I of (32) (seed 001 L396: 6.5 I)", CM_FIELD(carry.damping_per_s),
           positive());
  t.number("impedance_stiffness", "1/s^2", "K = this * I of (32) (seed 001 L396: 10 I)",
           CM_FIELD(carry.stiffness_per_s2), positive());
  t.number("k_r", "", "repulsive gain k_r of (33) (seed 001 L396: 15)", CM_FIELD(carry.k_r), positive());
  t.number("delta_f", "", "Delta F of (33): f_r(F) = 0 above F_min + this (seed 001 L396: 15)", CM_FIELD(carry.delta_F),
           positive());
  // The index and the Appendix's F_min (the seed gives no k1, k2, d_min: docs/safety_pfl_team.md).
  t.number("k1", "1/m", "safety index (34) distance gain k1 (seed silent)", CM_FIELD(carry.index.k1_per_m), positive());
  t.number("k2", "", "safety index (35) velocity gain k2 (seed silent)", CM_FIELD(carry.index.k2), non_negative());
  t.number("d_min", "m", "the Appendix's d_min: F_min is computed from it (L461)", CM_FIELD(carry.d_min_m), positive());
  t.number("activation_band", "", "the scaling bounds act for F <= F_min + this (discrete 'F = F_min')",
           CM_FIELD(carry.scaling.activation_band), non_negative());
  t.number("recovery_rate", "1/s", "while the bound acts, dF/dt >= this * (F_min - F)",
           CM_FIELD(carry.scaling.recovery_rate_per_s), non_negative());
  // The path (the seed gives none).
  {
    ParamInfo goal{"deposit",
                   ParamType::kVector,
                   "m",
                   "the team centroid's goal, world (the deposit station)",
                   between(-20.0, 20.0),
                   3,
                   {},
                   {}};
    goal.required = true;
    t.custom(std::move(goal), [](P& p, const ParamValue& v) {
      const auto& xs = std::get<std::vector<double>>(v);
      p.carry.centroid_goal = Vec3(xs[0], xs[1], xs[2]);
    });
  }
  t.number("path_start", "s", "the nominal timing law starts at this time", CM_FIELD(carry.path_start_s),
           non_negative());
  t.number("path_duration", "s", "the nominal rest-to-rest quintic's duration", CM_FIELD(carry.path_duration_s),
           positive());
  t.number("abort_margin", "", "scaling's abort switches to impedance only below F_min - this (else the path stops)",
           CM_FIELD(carry.abort_margin), non_negative());
  t.number("restore_position", "m", "|delta sigma_r| below this (with f_r = 0): back to the path",
           CM_FIELD(carry.restore_position_m), positive());
  t.number("restore_velocity", "m/s", "|d delta sigma_r/dt| below this (with f_r = 0): back to the path",
           CM_FIELD(carry.restore_velocity_m_s), positive());
  t.number("platform_weight", "", "pseudo-inverse weight of the base's prismatic joints (revolute: 1)",
           CM_FIELD(carry.platform_weight), positive());
  t.number("null_kp", "1/s^2", "null-space posture gain of the arm joints", CM_FIELD(carry.null_kp_per_s2),
           non_negative());
  t.number("null_kd", "1/s", "null-space joint damping", CM_FIELD(carry.null_kd_per_s), non_negative());
  t.number("stale_human", "s", "a tracked human older than this: the path brakes", CM_FIELD(carry.stale_human_s),
           positive());
  t.number("hold_brake", "1/s", "path braking rate on bad input", CM_FIELD(carry.hold_brake_per_s), positive());
  t.number("kp", "1/s^2", "inner loop (computed torque) position gain", CM_FIELD(kp_per_s2), non_negative());
  t.number("kd", "1/s", "inner loop velocity gain", CM_FIELD(kd_per_s), non_negative());
  t.number("position_filter", "s", "low-pass time constant of the human point's position", CM_FIELD(position_filter_s),
           positive());
  t.number("velocity_filter", "s", "low-pass time constant of the human point's velocity", CM_FIELD(velocity_filter_s),
           positive());
  t.number("accel_filter", "s", "low-pass time constant of the human point's acceleration", CM_FIELD(accel_filter_s),
           positive());
  t.number("stale_joint", "s", "a joint reading older than this is stale", CM_FIELD(stale_joint_s), positive());
  t.number("settle", "s", "done this long after the load reached the deposit", CM_FIELD(settle_s), non_negative());
  return t;
}

ParamTable<SsmCycleParams> make_ssm_cycle() {
  using P = SsmCycleParams;
  ParamTable<P> t;
  t.role({"arm", RoleKind::kRobot, {}, "the robot on its cyclic path (torque or position control)", true, ""},
         [](P&, const std::string&) {});
  t.role({"depth", RoleKind::kSensor, {"depth_camera"}, "depth camera watching the cell (people, P08's d1)", true, ""},
         [](P& p, const std::string& id) { p.depth_sensor = id; });
  t.role({"depth2", RoleKind::kSensor, {"depth_camera"}, "a second depth camera (optional)", false, ""},
         [](P& p, const std::string& id) { p.depth2_sensor = id; });
  t.role({"thermal", RoleKind::kSensor, {"thermal_camera"}, "thermal camera (P08's thermal check)", true, ""},
         [](P& p, const std::string& id) { p.thermal_sensor = id; });
  t.flag("adaptive", "adaptive S(t) of seed 001 eq. (2) with the fuzzy alpha; false: the constant S of eq. (1)",
         CM_FIELD(adaptive));
  t.choice(
      "people_source", "where the people come from: the detection pipeline, or the tracked skeleton (tests)",
      {"perceived", "oracle"}, [](const P& p) { return std::string(to_string(p.source)); },
      [](P& p, const std::string& s) { p.source = s == "oracle" ? PeopleSource::kOracle : PeopleSource::kPerceived; });
  t.number("swing", "rad", "amplitude of the cyclic path on the first revolute joints", CM_FIELD(swing_rad),
           between(0.0, 3.2));
  t.number("segment_time", "s", "time per path segment at k = 1", CM_FIELD(segment_time_s), positive());
  t.number("standstill_joint_speed", "rad/s", "every joint slower than this: the robot stands still",
           CM_FIELD(standstill_joint_speed), positive());
  t.number("rated_speed", "m/s", "v_R of eq. (1): the robot's maximum speed (constant S)",
           CM_FIELD(rated_speed_m_per_s), positive());
  t.integer("stride", "px", "the people pipeline's pixel stride", CM_FIELD(stride), between(1.0, 16.0));
  t.integer("min_cluster_points", "", "smallest cluster (points at the stride) the pipeline keeps",
            CM_FIELD(min_cluster_points), between(1.0, 100000.0));
  t.integer("background_frames", "", "depth frames learned as background at the start (no person in view)",
            CM_FIELD(background_frames), between(1.0, 1000.0));
  t.number("max_frame_age", "s", "a newest depth frame older than this is stale: k = 0", CM_FIELD(max_frame_age_s),
           positive());
  t.flag("simulated_detector",
         "P08's DT-CNN simulated on the true box with its Table II rates; false: the thermal check alone",
         CM_FIELD(simulated_detector));
  t.number("sensor_uncertainty", "m",
           "Z_S of eq. (1): the people sensing's distance uncertainty (P03 Table 3: 0.1067 m)",
           CM_FIELD(sensor_uncertainty_m), between(0.0, 2.0));
  t.number("person_min_temperature", "°C",
           "a cluster colder than this (mean) is not a person: P08's 30 °C (seed 001 L2134); below 40 °C",
           CM_FIELD(person_min_C), between(0.0, 39.9));
  t.number("min_speed_factor", "", "a speed factor k below this is 0: no creeping (0: off; not in the seed)",
           CM_FIELD(min_speed_factor), between(0.0, 0.99));
  t.number("kp", "1/s²", "position gain of the computed torque, through the mass matrix (torque mode)", CM_FIELD(kp),
           non_negative());
  t.number("kd", "1/s", "velocity gain of the computed torque, through the mass matrix (torque mode)", CM_FIELD(kd),
           non_negative());
  return t;
}

ParamTable<RzeppaAssemblyParams> make_rzeppa_assembly() {
  using P = RzeppaAssemblyParams;
  ParamTable<P> t;
  t.role({"arm",
          RoleKind::kRobot,
          {},
          "the 7-DOF arm in position mode holding the joint (seed 004: KUKA LWR IV)",
          true,
          ""},
         [](P&, const std::string&) {});
  t.role({"camera",
          RoleKind::kSensor,
          {"intensity_camera"},
          "grey camera looking down at the insertion tool (seed 004 §7.2: 1024 x 768)",
          true,
          ""},
         [](P& p, const std::string& id) { p.camera_sensor = id; });
  t.choice(
      "teaching", "live: the operator teaches the arc first (§5.2); file: the points of an earlier teaching",
      {"live", "file"}, [](const P& p) { return std::string(to_string(p.teaching)); },
      [](P& p, const std::string& s) { p.teaching = s == "file" ? RzeppaTeaching::kFile : RzeppaTeaching::kLive; });
  t.text("taught_points",
         "teaching: file — CSV of taught points (p_teach,x,y,z then x,y,z lines; relative to the "
         "scenario)",
         CM_FIELD(taught_points));
  t.text("save_taught_points", "teaching: live — write the taught points to this CSV (relative to the scenario)",
         CM_FIELD(save_taught_points));
  t.number("teach_noise", "m", "sigma of a taught point the arc fit expects (tremor + measurement)",
           CM_FIELD(teach_noise_m), between(1e-5, 0.05));
  t.optional_number("psi_open", "rad", "psi_m of eq. (9), the open cage O (default: the taught extreme)",
                    CM_FIELD(psi_open_opt), between(-3.14, 0.0));
  t.optional_number("psi_close", "rad", "psi_M of eq. (9), the closed cage C (default: the taught extreme)",
                    CM_FIELD(psi_close_opt), between(0.0, 3.14));
  t.number("connect_length", "m", "|IP|: the connecting segment of steps 1 and 3", CM_FIELD(connect_length_m),
           between(0.005, 0.5));
  t.number("arc_step", "rad", "psi sampling of the way poses of eq. (10)", CM_FIELD(arc_step_rad), between(1e-4, 0.2));
  t.number("line_step", "m", "sampling of the segments I-P", CM_FIELD(line_step_m), between(1e-4, 0.05));
  t.vec("operator_right", "", "world direction to the operator's right: X of F_S (L253); zero: the normal's sign rule",
        CM_FIELD(operator_right));
  t.number("teach_pivot", "m", "live teaching: the nominal flange -> joint-centre distance the damper turns about",
           CM_FIELD(teach_pivot_m), between(0.0, 1.0));
  t.number("teach_idle", "s", "the wrench inside the deadband this long ends a live teaching", CM_FIELD(teach_idle_s),
           positive());
  t.integer("teach_min_points", "", "taught points (50 Hz) before a live teaching may end", CM_FIELD(teach_min_points),
            between(4, 1e6));
  t.number("teach_min_path", "m", "and a path of the flange this long (a few passes)", CM_FIELD(teach_min_path_m),
           non_negative());
  t.vec("teach_deadband", "N, N m", "the hand-guiding deadband of the live teaching", CM_FIELD(teach_deadband),
        non_negative());
  t.number("teach_max", "s", "a live teaching longer than this fails", CM_FIELD(teach_max_s), positive());
  t.vec("teach_damping", "N s/m, N m s/rad", "the hand-guiding damper of the live teaching", CM_FIELD(teach_damping),
        positive());
  t.number("clik_eps_t", "m", "epsilon_t of the CLIK tracking (seed 004 L393: 0.02)", CM_FIELD(clik_eps_t_m),
           positive());
  t.number("clik_eps_r", "", "epsilon_r on |u sin theta| (seed 004 L393: 0.005)", CM_FIELD(clik_eps_r), positive());
  t.number("joint_limit_gain", "1/s", "k_g of the joint-limit task of eq. (21)", CM_FIELD(joint_limit_gain),
           non_negative());
  t.integer("pivot_samples", "", "waypoints of the linear pivot of step 2(d)", CM_FIELD(pivot_samples),
            between(1, 10000));
  t.number("approach_step", "rad", "largest joint step per waypoint of the approach to q_I",
           CM_FIELD(approach_step_rad), between(1e-4, 0.2));
  t.flag("admittance", "the admittance of eqs. (17)-(19); false: rzeppa_no_admittance", CM_FIELD(admittance));
  t.vec("stiffness", "N/m, N m/rad", "K of eq. (18) (eq. (22) read, control/admittance.hpp)", CM_FIELD(stiffness),
        positive());
  t.vec("damping", "N s/m, N m s/rad", "B of eq. (18)", CM_FIELD(damping), non_negative());
  t.vec("deadband", "N, N m", "h_m of eq. (17) (seed 004 L397: 8 8 8 3 3 3)", CM_FIELD(deadband), non_negative());
  t.number("delta", "rad", "delta of the waypoint sequencing (§4.3)", CM_FIELD(delta_rad), positive());
  t.number("tau_1z", "N", "tau_1,z of eq. (20): P reached (seed 004 L410: 40)", CM_FIELD(tau_1z_N), positive());
  t.vec("tau_2b", "N, N m", "tau_2b of eq. (23): closure complete (L414)", CM_FIELD(tau_2b), positive());
  t.vec("tau_s", "N, N m", "tau_s of eq. (24): safety stop (L420)", CM_FIELD(tau_s), positive());
  t.number("release_ratio", "", "a safety stop ends below this fraction of tau_s (1: the seed's rule)",
           CM_FIELD(release_ratio), unit_open_closed());
  t.integer("threshold", "", "grey level of the binarisation (§7.2 step 2)", CM_FIELD(threshold), between(0, 254));
  t.integer("min_blob_area", "px", "smallest blob taken for the hand (§7.2 step 5)", CM_FIELD(min_blob_area_px),
            between(1, 1e7));
  t.number("stop_distance", "px", "d_m (seed 004 L424: 300)", CM_FIELD(stop_distance_px), positive());
  t.number("annulus_min", "px", "inner radius of the watched annulus (L424: 180)", CM_FIELD(annulus_min_px),
           non_negative());
  t.number("annulus_max", "px", "outer radius (L424: 750)", CM_FIELD(annulus_max_px), positive());
  t.optional_vec("axis_point", "px", "A, the tool axis in the image (default: the image centre)", 2,
                 CM_FIELD(axis_point_px));
  t.number("max_frame_age", "s", "a hand report older than this stops the arm", CM_FIELD(max_frame_age_s), positive());
  t.number("tcp_speed", "m/s", "the reference's TCP speed (the paper ran at 40 % of 0.25, L451)",
           CM_FIELD(tcp_speed_m_per_s), positive());
  t.number("tcp_speed_limit", "m/s", "the measured TCP speed never above this (requirement 4, L114)",
           CM_FIELD(tcp_speed_limit_m_per_s), positive());
  t.number("otg_max_velocity", "rad/s", "the trajectory generator's joint velocity limit", CM_FIELD(otg_max_velocity),
           positive());
  t.number("otg_max_acceleration", "rad/s^2", "its acceleration limit", CM_FIELD(otg_max_acceleration), positive());
  t.number("otg_max_jerk", "rad/s^3", "its jerk limit", CM_FIELD(otg_max_jerk), positive());
  t.number("max_joint_age", "s", "a joint reading older than this holds the arm", CM_FIELD(max_joint_age_s),
           positive());
  t.numbers("rotor_inertia", "kg m^2", "the drives' rotor inertias at the joints (the wrench estimate's M q'' term)", 0,
            CM_FIELD(rotor_inertia), non_negative());
  t.number("payload_mass", "kg", "the load the flange carries (gripper + joint): the LWR's load data",
           CM_FIELD(payload_mass_kg), non_negative());
  t.vec("payload_com", "m", "its centre of mass in the flange frame", CM_FIELD(payload_com));
  return t;
}

#undef CM_FIELD

}  // namespace

const ParamTable<BoxFillingParams>& box_filling_params() {
  static const ParamTable<BoxFillingParams> t = make_box_filling();
  return t;
}
const ParamTable<OcclusionPickParams>& occlusion_pick_params() {
  static const ParamTable<OcclusionPickParams> t = make_occlusion_pick();
  return t;
}
const ParamTable<TeamCarryCellParams>& team_carry_params() {
  static const ParamTable<TeamCarryCellParams> t = make_team_carry();
  return t;
}
const ParamTable<DemoCellParams>& demo_params() {
  static const ParamTable<DemoCellParams> t = make_demo();
  return t;
}
const ParamTable<SsmCycleParams>& ssm_cycle_params() {
  static const ParamTable<SsmCycleParams> t = make_ssm_cycle();
  return t;
}
const ParamTable<RzeppaAssemblyParams>& rzeppa_assembly_params() {
  static const ParamTable<RzeppaAssemblyParams> t = make_rzeppa_assembly();
  return t;
}

}  // namespace cellmate::cells
