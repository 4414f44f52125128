#!/usr/bin/env bash
# box_filling_overload.sh — seed 000 §3.5 "a contact far above the expected force (stop the motion, back off)" end to
# end (ctest scenario.box_filling_overload). An injected fault cannot make it: a wrench_spike is answered by the
# contact motion's own 3 N stop first, and the next motion takes its bias during the spike. So the limit is lowered
# instead: scenarios/box_filling.yaml for 26 s with the cell's abort_force at 5 N (default 40 N;
# tests/data/scenarios/box_filling_overload.yaml), below the ~7 N per axis that seed 000 §5's 10 N along û gives at
# the end of the first slide into the corner. From summary.json:
#   - an event "contact … in 'place (slide along u)' (limit 5 N) … backing off", metric force_aborts >= 1;
#   - then the cell plans the place again with the shell still held (an event "place:" after the abort, the shell
#     "held:arm"), nothing lost. Measured (session 8): abort at 20.75 s (5.4 N), re-planned at 23.49 s.
#   bash box_filling_overload.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init box_filling_overload "$@"
make_scenario "$root/scenarios/box_filling.yaml" "$root/tests/data/scenarios/box_filling_overload.yaml" \
  "$work/overload.yaml"
run_scenario "$work/overload.yaml" "$work/run" --duration 26 --no-log
summary_check "$work/run" <<'PY'
ab = [t for t, x in ev if x.startswith("contact ") and "in 'place (slide along u)' (limit 5 N)" in x
      and x.endswith("backing off")]
expect(ab and m["force_aborts"] >= 1, "an overload abort in the slide at {ab} (force_aborts {m['force_aborts']:.0f})")
if ab:
    expect([t for t in ev_t("place: goal") if t > ab[0]], "a new place planned after the abort at {ab[0]:.2f} s")
    held = [i["id"] for i in items if i["where"] == "held:arm"]
    expect(len(held) == 1, "the shell held after backing off (held: {held})")
PY
expect_nothing_lost "$work/run"
lib_finish
