#!/usr/bin/env bash
# rzeppa_teach.sh — seed 004 from scratch in the simulator (ctest scenario.rzeppa_teach, campaign): scenarios/
# rzeppa_teach.yaml — the operator back-drives the position-controlled LWR along the cage's arc three times through
# the cell's teaching damper (§5.2), the cell identifies the arc from what it recorded (eqs. (7)–(9)), plans (§5.3,
# eqs. (11)–(14)) and assembles five balls on the identified path. From DIR/summary.json:
#   - the identified arc against the rig's truth: R within 2 mm, S within 1 cm, the plane within 0.1 rad (the seed
#     gives no figure; the hand's tremor, wobble and the bore's 0.5 mm clearance are what the fit sees);
#   - the assembly completed with five balls seen and five captured by the rig, the TCP under 0.25 m/s (L114).
# Measured at seed 1 (docs/rzeppa_assembly.md): teaching ended at 38.7 s (1938 points, 1.86 m of path); R −0.3 mm,
# S 5.3 mm, plane 0.040 rad off; five balls in 144.5 s; 3 brief tau_s stops; peak TCP 0.151 m/s.
#   bash rzeppa_teach.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init rzeppa_teach "$@"
run_scenario "$root/scenarios/rzeppa_teach.yaml" "$work/run" --seed 1 --no-log --no-report
summary_check "$work/run" <<'PY'
note(f"R error {1e3*m['radius_error']:.1f} mm, S error {1e3*m['centre_error']:.1f} mm, plane {m['plane_normal_error']:.3f} "
     f"rad, {m['taught_points']:.0f} points; assembly {m['assembly_time']:.1f} s, {m['balls_inserted']:.0f} balls, "
     f"{m['safety_stops']:.0f} tau_s stops, peak TCP {m['peak_tcp_speed']:.3f} m/s")
expect(abs(m["radius_error"]) < 0.002 and m["centre_error"] < 0.01 and m["plane_normal_error"] < 0.1,
       "the live-taught arc within 2 mm / 1 cm / 0.1 rad of the rig")
expect(o["completed"] and o["failure"] is None and m["completed"] == 1,
       "assembly completed after the live teaching: {o['final_task_state']} {o['failure']}")
expect(m["balls_inserted"] == 5 and m["balls_captured"] == 5,
       "five balls: {m['balls_inserted']:.0f} seen, {m['balls_captured']:.0f} in the rig")
expect(m["peak_tcp_speed"] < 0.25, "TCP under 0.25 m/s (L114): {m['peak_tcp_speed']:.3f}")
PY
lib_finish
