#!/usr/bin/env bash
# box_filling_scenario.sh — the scenario test of seed 000's cell on a shortened run (ctest scenario.box_filling_short):
# the first 30 s of scenarios/box_filling.yaml, then from DIR/summary.json:
#   - the robot placed at least one item (its first cycle takes ~24 s simulated),
#   - every item is accounted for — in the box, on the conveyor, held, or on the bench — none "elsewhere",
#   - no command was refused.
#   bash box_filling_scenario.sh <path/to/cellmate> <repo root> <workdir> [scenario name, default box_filling]
# (scenario.box_filling_stiff_short runs box_filling_stiff.yaml, the same start with adaptation off, seed 000 Fig. 10.)
set -euo pipefail
cellmate=$1
root=$2
work=$3
name=${4:-box_filling}
rm -rf "$work" && mkdir -p "$work"
"$cellmate" run "$root/scenarios/$name.yaml" --out "$work" --duration 30 --quiet --no-report --image-every 0
python3 - "$work/summary.json" "$name" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
name = sys.argv[2]
m = {k: v["value"] for k, v in s["outcome"]["metrics"].items()}
counts = s["items"]["counts"]
problems = []
if m["items_placed_by_robot"] < 1:
    problems.append(f"robot placed {m['items_placed_by_robot']:.0f} items in 30 s, expected >= 1")
if counts.get("elsewhere", 0):
    lost = [i["id"] for i in s["items"]["items"] if i["where"] == "elsewhere"]
    problems.append(f"items lost (neither in the box, on the conveyor, held nor on the bench): {lost}")
if s["outcome"]["refused_commands"]:
    problems.append(f"{s['outcome']['refused_commands']} commands refused")
for p in problems:
    print(f"scenario.{name}_short: FAIL:", p)
if problems:
    sys.exit(1)
print(f"scenario.{name}_short: ok: {m['items_placed_by_robot']:.0f} placed by the robot, items {counts}")
PY
