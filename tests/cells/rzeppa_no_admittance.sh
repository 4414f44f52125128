#!/usr/bin/env bash
# rzeppa_no_admittance.sh — scenarios/rzeppa_no_admittance.yaml (ctest scenario.rzeppa_no_admittance, campaign): the
# nominal trajectory alone. The paper reports a systematic blockage without the admittance (L442); the simulated rig
# does NOT reproduce it: the identified, CLIK-replayed path stays within the engagement's 0.5 mm clearance plus a few
# millimetres of the true arc, and the stiff arm follows it (docs/rzeppa_assembly.md, "No blockage without the
# admittance"). This test records that finding: the assembly completes, no tau_s stop, the largest support-frame
# force below tau_s — if a change to the rig or the plan makes the blockage appear, it fails and says so.
# Measured at seed 1: 176.0 s, 5 balls, max |f_y| 31.7 N, 0 stops (with the admittance: 83.0 N, 4 stops).
#   bash rzeppa_no_admittance.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init rzeppa_no_admittance "$@"
run_scenario "$root/scenarios/rzeppa_no_admittance.yaml" "$work/run" --seed 1 --no-log --no-report
summary_check "$work/run" <<'PY'
fmax = max(m["max_wrench_fx"], m["max_wrench_fy"], m["max_wrench_fz"])
note(f"{m['assembly_time']:.1f} s, {m['balls_inserted']:.0f} balls, max |f| {fmax:.1f} N, {m['safety_stops']:.0f} stops")
expect(o["completed"] and m["balls_inserted"] == 5, "completed without the admittance (no blockage in this rig)")
expect(m["safety_stops"] == 0 and fmax < 70.0, f"no tau_s stop, max |f| {fmax:.1f} N < 70 N")
PY
lib_finish
