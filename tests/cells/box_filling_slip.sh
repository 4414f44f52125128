#!/usr/bin/env bash
# box_filling_slip.sh — the drop-and-re-pick path of seed 000's cell (ctest scenario.box_filling_slip): the first
# 36 s of scenarios/box_filling.yaml (the co-worker carries items from 40 s) with a grasp_slip fault (the pads
# frictionless for 0.5 s, tests/data/scenarios/box_filling_slip.yaml) while the first shell is carried from the
# conveyor to the box (~8.6–17 s). From DIR/summary.json:
#   - the cell detected the slip (metric slips >= 1, event "item slipped out of the gripper"),
#   - the dropped shell is reported, never lost silently: every shell the simulator finds outside the box, the
#     conveyor, the gripper and the bench is matched by a reported slip,
#   - the cell went on: it picked another shell and placed it in the box (items_placed_by_robot >= 1).
#   bash box_filling_slip.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init box_filling_slip "$@"
make_scenario "$root/scenarios/box_filling.yaml" "$root/tests/data/scenarios/box_filling_slip.yaml" "$work/slip.yaml"
run_scenario "$work/slip.yaml" "$work/run" --duration 36 --no-report --image-every 0
r=$work/run
summary_expect "$r" 'm["slips"] >= 1' 'slip detected (slips {m["slips"]:.0f}); the pads were frictionless 10.0-10.5 s'
summary_expect "$r" 'any("slipped out of the gripper" in x for t, x in ev)' "an 'item slipped out of the gripper' event"
summary_expect "$r" 'len(lost) <= m["slips"]' '{len(lost)} shells lost ({lost}), {m["slips"]:.0f} slips reported'
summary_expect "$r" 'm["items_placed_by_robot"] >= 1' \
  'after the slip the robot placed {m["items_placed_by_robot"]:.0f} shells in 36 s, expected >= 1'
expect_no_refused "$r"
summary_check "$r" <<'PY'
note("items {j['items']['counts']}")
PY
lib_finish
