#!/usr/bin/env bash
# rzeppa.sh — scenario test of seed 004's Rzeppa joint assembly (ctest scenario.rzeppa): scenarios/rzeppa.yaml (cell
# rzeppa_assembly, the LWR IV in position mode, the simulated rig of cellmate/sim/rzeppa_rig.hpp) at seed 1, ~180 s
# simulated at most (~40 s wall in Release). From DIR/summary.json:
#   - the assembly completed: five balls inserted as the camera saw them (the hand came and went, L375) and five
#     captured by the rig (the ground truth), the cage closed five times with tau_2b (eq. (23));
#   - the TCP never above 0.25 m/s (requirement 4, L114), measured every cycle, the run behind the supervisor with that
#     running TCP ceiling (app::supervisor_params_for): no stop, no refused command;
#   - the identified arc against the rig's truth: R within 1 mm, S within 1 mm, the plane within 0.05 rad;
#   - no command refused; the admittance's correction of the order of Fig. 11's 0.02 rad (< 0.05 rad).
# Measured at seed 1 (docs/rzeppa_assembly.md): 140.4 s, 5 balls, peak TCP 0.162 m/s, max |f_y| 83.0 N, 4 brief
# tau_s stops at the starts of the openings.
#   bash rzeppa.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init rzeppa "$@"
run_scenario "$root/scenarios/rzeppa.yaml" "$work/run" --seed 1 --supervisor --no-log --no-report
summary_check "$work/run" <<'PY'
note("assembly {m['assembly_time']:.1f} s, {m['balls_inserted']:.0f} balls inserted, {m['balls_captured']:.0f} captured; "
     "peak TCP {m['peak_tcp_speed']:.3f} m/s; max |S_h_E| f {m['max_wrench_fx']:.1f} {m['max_wrench_fy']:.1f} "
     "{m['max_wrench_fz']:.1f} N, m {m['max_wrench_mx']:.2f} {m['max_wrench_my']:.2f} {m['max_wrench_mz']:.2f} N m; "
     "{m['safety_stops']:.0f} tau_s stops, {m['vision_stops']:.0f} vision stops; R error {1e3*m['radius_error']:.2f} mm, "
     "centre error {1e3*m['centre_error']:.2f} mm; max dq {m['max_dq_correction']:.3f} rad; operator "
     "{m['operator_work']:.2f} J vs manual {m['manual_baseline_work']:.1f} J")
expect(o["completed"] and o["failure"] is None and m["completed"] == 1,
       "assembly completed: {o['final_task_state']} {o['failure']}")
expect(m["balls_inserted"] == 5 and m["balls_captured"] == 5,
       "five balls: {m['balls_inserted']:.0f} seen, {m['balls_captured']:.0f} in the rig")
expect(m["closure_events"] == 5, "five closures by tau_2b: {m['closure_events']:.0f}")
expect(m["peak_tcp_speed"] < 0.25, "TCP under 0.25 m/s (L114): {m['peak_tcp_speed']:.3f}")
expect(abs(m["radius_error"]) < 0.001 and m["centre_error"] < 0.001 and m["plane_normal_error"] < 0.05,
       "identified arc within 1 mm / 0.05 rad of the rig")
expect(m["max_dq_correction"] < 0.05, "admittance correction {m['max_dq_correction']:.3f} rad")
expect(o["refused_commands"] == 0, "no command refused")
note("behind the supervisor (running TCP ceiling 0.25 m/s, L114): {m['supervisor_lwr_limited_cycles']:.0f} limited, "
     "{m['supervisor_lwr_refused_cycles']:.0f} refused cycles, {m['supervisor_lwr_stops']:.0f} stops")
expect(m["supervisor_lwr_stops"] == 0 and m["supervisor_lwr_refused_cycles"] == 0,
       "the supervisor never stopped the arm nor refused a command")
PY
lib_finish
