#!/usr/bin/env bash
# box_filling_scenario.sh — the scenario test of seed 000's cell on a shortened run (ctest scenario.box_filling_short):
# the first 50 s of scenarios/box_filling.yaml, then from DIR/summary.json:
#   - the robot placed at least one item (its first cycle takes ~24 s simulated at full speed, ~43 s beside the
#     perceived co-worker, who slows the arm from 3.5 s: seed 001's SSM),
#   - every item is accounted for — in the box, on the conveyor, held, or on the bench — none "elsewhere",
#   - the co-worker was perceived (seed 001's pipeline), unknown only while the people cameras learned,
#   - no command was refused.
#   bash box_filling_scenario.sh <path/to/cellmate> <repo root> <workdir> [scenario name, default box_filling]
# (scenario.box_filling_stiff_short runs box_filling_stiff.yaml, the same start with adaptation off, seed 000 Fig. 10.)
name=${4:-box_filling}
. "$(dirname "$0")/lib.sh"
lib_init "${name}_short" "$@"
run_scenario "$root/scenarios/$name.yaml" "$work" --duration 50 --no-report --image-every 0
summary_expect "$work" 'm["items_placed_by_robot"] >= 1' \
  'robot placed {m["items_placed_by_robot"]:.0f} items in 50 s, expected >= 1; items {j["items"]["counts"]}'
# The co-worker through seed 001's people pipeline (the default): perceived, and unknown only while the people
# cameras learn the empty cell (10 frames, 0.33 s).
summary_expect "$work" 'm["people_perceived"] == 1 and m["time_people_unknown"] < 1.0' \
  'people perceived {m["people_perceived"]}, unknown for {m["time_people_unknown"]:.2f} s (expected < 1 s)'
expect_nothing_lost "$work"
expect_no_refused "$work"
lib_finish
