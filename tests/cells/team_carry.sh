#!/usr/bin/env bash
# team_carry.sh — scenario test of seed 001 P01's cell (ctest scenario.team_carry): scenarios/team_carry.yaml, three
# smart_six_base carrying one load past an operator who stands by, then crosses the path. From DIR/summary.json, the
# paper's findings (P01.5 of ../shared/notes/seed001_P01-P05.md, seed L398–L424):
#   (i)   F >= F_min during scaling — to within the cell's abort_margin (1 index unit): the simulated tracker's 1 cm
#         noise costs up to 0.52 (0.4 % of F_min) on the seed's run; with exact human data the gtest
#         TeamCarry.ScalingThenImpedanceThenReturnToSigmaAtTs holds it to 1e-6);
#   (ii)  Δs dips below 0 and returns to 0 (|Δs|, |Δṡ| small at the end);
#   (iii) the impedance phase starts only when scaling cannot suffice: every switch on a kAbort of the scaling for
#         (25) (reverse motion), the path already at rest (centroid speed < 1 mm/s), after the operator starts to
#         walk (t_s > 20 s), and F rises above F_min during it;
#   (iv)  σ_r continuous at t_s (no jump beyond an ordinary step), (v) back at σ_r(t_s) (within 3 mm);
#   the load never dropped (no grip of held_by opened more than 10 mm), the task completed (the load within 2 cm of
#   the deposit station's point), no human contact.
#   bash team_carry.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init team_carry "$@"
run_scenario "$root/scenarios/team_carry.yaml" "$work/run" --no-log
summary_check "$work/run" <<'PY'
held = j["held_items"]
load = held[0] if held else None
note("F_min {m['f_min']:.2f}; min F in scaling {m['min_F_scaling']:.3f} (at {m['min_F_scaling_t']:.2f} s); "
     "delta s min {m['delta_s_min']:.3f}, final {m['delta_s_final']:.2e}; t_s {m['t_s']:.2f} s, restore "
     "{m['restore_t']:.2f} s, F at t_s {m['F_at_t_s']:.2f}, max F in impedance {m['F_max_impedance']:.2f}; "
     "sigma_r jump at t_s {m['sigma_r_jump_at_t_s']:.2e} m (max step {m['sigma_r_max_step']:.2e}), restore error "
     "{m['restore_error'] * 1000:.2f} mm; grip opening max {load['max_grip_error_m'] * 1000 if load else -1:.2f} mm; "
     "done at {j['simulated_time_s']:.2f} s")
expect(o["completed"] and m["done"] == 1, "task completed: {o['final_task_state']} {o['failure']}")
expect(m["min_F_scaling"] >= m["f_min"] - 1.0, "(i) F >= F_min - 1 in scaling: {m['min_F_scaling']:.3f} vs {m['f_min']:.3f}")
expect(m["scaling_time"] > 1.0, "a scaling phase happened: {m['scaling_time']:.2f} s")
expect(m["delta_s_min"] < -0.05, "(ii) delta s dipped: {m['delta_s_min']:.3f}")
expect(abs(m["delta_s_final"]) < 1e-3 and abs(m["delta_sd_final"]) < 1e-3,
       "(ii) delta s back at 0: {m['delta_s_final']:.2e}, {m['delta_sd_final']:.2e}")
expect(m["impedance_phases"] >= 1, "an impedance phase: {m['impedance_phases']}")
expect(m["switches_not_on_abort"] == 0 and m["switches_on_reverse_motion"] == m["impedance_phases"],
       "(iii) every switch on (25)'s abort: {m['switches_on_reverse_motion']} of {m['impedance_phases']}")
expect(m["centroid_speed_before_t_s"] < 1e-3, "(iii) the path at rest before t_s: {m['centroid_speed_before_t_s']:.2e} m/s")
expect(m["t_s"] > 20.0, "(iii) the switch after the operator starts to walk (20 s): {m['t_s']:.2f} s")
expect(m["F_max_impedance"] > m["f_min"], "F rises above F_min in impedance: {m['F_max_impedance']:.2f}")
expect(m["sigma_r_jump_at_t_s"] <= m["sigma_r_max_step"] and m["sigma_r_velocity_jump_at_t_s"] < 1e-3,
       "(iv) sigma_r continuous at t_s: {m['sigma_r_jump_at_t_s']:.2e} m, {m['sigma_r_velocity_jump_at_t_s']:.2e} m/s")
expect(m["restore_t"] > m["t_s"] and 0 <= m["restore_error"] < 3e-3,
       "(v) back at sigma_r(t_s): {m['restore_error'] * 1000:.2f} mm")
expect(load is not None and load["object"] == "load" and len(load["robots"]) == 3, "the load held by three robots")
expect(load is not None and not load["dropped"], "the load never dropped")
dist = math.dist(load["final_position"][:2], [8.0, 0.0]) if load else 9
expect(dist < 0.02 and 0.9 < load["final_position"][2] < 1.1, "the load at the deposit station: {dist * 100:.1f} cm")
expect(o["human_robot_contacts"] == 0, "no human contact: {o['human_robot_contacts']}")
expect(o["refused_commands"] == 0 and m["nonfinite_commands"] == 0, "no command refused")
PY
lib_finish
