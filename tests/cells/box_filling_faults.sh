#!/usr/bin/env bash
# box_filling_faults.sh — seed 000 §3.5's fault reactions of the box_filling cell, end to end (ctest
# scenario.box_filling_faults): two shortened runs of scenarios/box_filling.yaml with injected faults, in parallel
# (tests/data/scenarios/box_filling_faults_{a,b}.yaml).
#   A (36 s): both cameras black 6–10 s, while the first shell is lifted and Alg. 1 wants the box → pause "box not
#     found", resume when the view is back; the wrench sensor stale for 0.3 s at 17.5 s, while the shell is lowered
#     into the box → pause and resume; then the shell is placed (before the fix of session 8 the arm, lifted over
#     the box after that pause, hid the box from the camera and the run stayed paused to its end).
#   B (30 s): the depth camera frozen (frames with their old stamp) 6–10 s → pause "camera frames stale" at the end
#     of the lift, not a plan on the frozen frame (before the fix the place was planned on a 2.6 s old frame).
# Not here: the force abort (a wrench_spike is answered by the contact motion's own 3 N stop first, and the next
# motion takes its bias during the spike).
# Each: the fault triggered, the pause names the reason and the phase, it is resumed, one shell is placed, the run
# does not end paused, nothing is lost. The phases are pinned ('lift', 'descend into the box'): if a change moves
# the cycle's timing, this test says so instead of passing without testing the case.
#   bash box_filling_faults.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init box_filling_faults "$@"
for run in a b; do
  make_scenario "$root/scenarios/box_filling.yaml" "$root/tests/data/scenarios/box_filling_faults_$run.yaml" \
    "$work/$run.yaml"
done
run_scenario "$work/a.yaml" "$work/a" --duration 36 --no-log &
pa=$!
run_scenario "$work/b.yaml" "$work/b" --duration 30 --no-log &
pb=$!
wait_runs $pa $pb
check_pause() {  # DIR 'pause event' 'resume event': the pause happened and was resumed after it
  summary_check "$1" "$2" "$3" <<'PY'
pause, resume = args
tp, tr = [t for t, x in ev if x == pause], [t for t, x in ev if x == resume]
expect(tp, "an event '{pause}'")
if tp:
    expect([t for t in tr if t > tp[0]], "'{pause}' at {tp[0]:.2f} s resumed ({tr})")
PY
}
check_pause "$work/a" "pause in 'lift': box not found" "resume 'lift' (box not found cleared)"
check_pause "$work/a" "pause in 'descend into the box': external wrench stale or invalid" \
  "resume 'descend into the box' (external wrench stale or invalid cleared)"
check_pause "$work/b" "pause in 'lift': camera frames stale" "resume 'lift' (camera frames stale cleared)"
for run in a b; do
  summary_check "$work/$run" "$run" <<'PY'
run_ = args[0]
for f in j["faults"]:
    expect(f["triggered"], f"{run_}: fault {f['kind']} on {f['target']} triggered")
placed = ev_t("item 1 placed")
expect(m["items_placed_by_robot"] >= 1 and placed,
       "{args[0]}: a shell placed after the faults ({m['items_placed_by_robot']:.0f}, at {placed[:1]} s)")
expect(o["final_task_state"] != "paused", "{args[0]}: the run did not end paused ({m['time_paused']:.1f} s paused)")
note("{args[0]}: {m['pauses']:.0f} pauses, {m['time_paused']:.2f} s paused")
PY
  expect_nothing_lost "$work/$run"
done
lib_finish
