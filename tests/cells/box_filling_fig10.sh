#!/usr/bin/env bash
# box_filling_fig10.sh — seed 000 Fig. 10 (ctest scenario.box_filling_fig10): one placement into a pocket between
# two shells, with Alg. 1's goal and start shifted 15 mm across the pocket (`place_error`, a perception error of
# known size; tests/data/scenarios/box_filling_place_error.yaml), once with the impedance adaptation
# (scenarios/box_filling_fig10.yaml) and once without (box_filling_fig10_stiff.yaml), 26 s each (the place ends at
# ~23 s). Seed 000 §5, Fig. 10: adaptive — "being compliant on the y axis makes the robot insert the piece between
# the two items"; stiff — the force along the motion reaches the threshold first and the item is released there.
# From each run's summary.json (simulator ground truth; depth = the placed shell's y minus the mean y of the
# shells A, B, C along the wall, offset = its x minus the pocket centre):
#   - adaptive: the shell is in the pocket (on the floor, depth < 25 mm, |offset| < 5 mm);
#   - stiff: it stopped at least 8 mm shallower than the adaptive one (it jams on B's flank);
#   - both: one placement, none failed, no shell lost.
#   bash box_filling_fig10.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init box_filling_fig10 "$@"
pids=()
for s in box_filling_fig10 box_filling_fig10_stiff; do
  make_scenario "$root/scenarios/$s.yaml" "$root/tests/data/scenarios/box_filling_place_error.yaml" "$work/$s.yaml"
  run_scenario "$work/$s.yaml" "$work/$s" --duration 26 --no-log &
  pids+=($!)
done
wait_runs "${pids[@]}"
for s in box_filling_fig10 box_filling_fig10_stiff; do
  summary_expect "$work/$s" 'm["items_placed_by_robot"] == 1 and m["placements_failed"] == 0' \
    '{m["items_placed_by_robot"]:.0f} placed, {m["placements_failed"]:.0f} failed; expected 1 and 0'
  expect_nothing_lost "$work/$s"
done
summary_check "$work/box_filling_fig10" "$work/box_filling_fig10_stiff" <<'PY'  # adaptive; args[0]: stiff
def pocket(r):  # the placed shell's depth and offset in the pocket (mm), and whether it is on the floor
    sh, a, b, c = (r["item"](k)["position"] for k in ("shell1", "pocket_a", "pocket_b", "pocket_c"))
    return 1000 * (sh[1] - (a[1] + b[1] + c[1]) / 3), 1000 * (sh[0] - (a[0] + b[0]) / 2), abs(sh[2] - a[2]) < 0.005
ad, ao, af = pocket({"item": item})
sd, so, _ = pocket(run(args[0]))
expect(af and ad < 25 and abs(ao) < 5,
       "adaptive: in the pocket (depth {ad:.1f} mm, offset {ao:+.1f} mm, on the floor {af})")
expect(sd >= ad + 8, "stiff stopped {sd:.1f} mm short (offset {so:+.1f} mm), adaptive {ad:.1f} mm: seed 000 Fig. 10 "
       "expects the stiff one to stop at least 8 mm shallower, at the pocket's mouth")
PY
lib_finish
