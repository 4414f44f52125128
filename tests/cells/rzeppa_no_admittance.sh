#!/usr/bin/env bash
# rzeppa_no_admittance.sh — scenarios/rzeppa_no_admittance.yaml (ctest scenario.rzeppa_no_admittance, campaign): the
# nominal trajectory alone (admittance: false) on the arc identified from a live teaching in the simulator
# (data/rzeppa_taught_live.csv, the centre 5.3 mm off the rig's). The paper: blockage "systematically occurs" without
# the admittance (L442). This test checks it: a tau_s stop (eq. (24)) that is never released, the run reported as not
# done ("blocked", exit 3: the cell could not do its job), no ball captured. (With the admittance the same taught
# points assemble five balls; with rzeppa.yaml's synthetic teaching, 0.2 mm off, the run without it does not block:
# docs/rzeppa_assembly.md.)
# Measured at seed 1: at the first opening tau_s stops the arm at 4.90 s (f_x 71.0 N), it resumes and at 4.94 s
# (f_x 78.0 N) stays blocked to the end (230 s).
#   bash rzeppa_no_admittance.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init rzeppa_no_admittance "$@"
rc=0
"$cellmate" run "$root/scenarios/rzeppa_no_admittance.yaml" --out "$work/run" --quiet --seed 1 --no-log --no-report \
  2>/dev/null || rc=$?
[ "$rc" = 3 ] || lib_die "cellmate run scenarios/rzeppa_no_admittance.yaml exited $rc, not 3 (blocked: the cell could not do its job)"
summary_check "$work/run" <<'PY'
stops = [(e["t"], e["text"]) for e in j["events"] if e["text"].startswith("safety stop (tau_s")]
note(f"{len(stops)} tau_s stops, the first at {stops[0][0] if stops else float('nan'):.2f} s: "
     f"{stops[0][1] if stops else ''}; failure: {o['failure']}")
expect(not o["completed"] or m["completed"] == 0, "the assembly did not complete without the admittance")
expect(o["failure"] is not None and "blocked" in o["failure"], "blocked by a tau_s stop never released: {o['failure']}")
expect(len(stops) >= 1 and m["balls_captured"] == 0, "stopped by tau_s before any ball went in")
PY
lib_finish
