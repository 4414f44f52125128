#!/usr/bin/env bash
# box_filling_slip.sh — the drop-and-re-pick path of seed 000's cell (ctest scenario.box_filling_slip): the first
# 36 s of scenarios/box_filling.yaml (the co-worker carries items from 40 s) with a grasp_slip fault (the pads
# frictionless for 0.5 s) while the first shell is carried from the conveyor to the box (~8.6–17 s).
# From DIR/summary.json:
#   - the cell detected the slip (metric slips >= 1, event "item slipped out of the gripper"),
#   - the dropped shell is reported, never lost silently: every shell the simulator finds outside the box, the
#     conveyor, the gripper and the bench is matched by a reported slip,
#   - the cell went on: it picked another shell and placed it in the box (items_placed_by_robot >= 1).
#   bash box_filling_slip.sh <path/to/cellmate> <repo root> <workdir>
set -euo pipefail
cellmate=$1
root=$2
work=$3
rm -rf "$work" && mkdir -p "$work"
scen="$work/box_filling_slip.yaml"
grep -q '^faults:' "$root/scenarios/box_filling.yaml" && { echo "box_filling.yaml has faults already" >&2; exit 1; }
cp "$root/scenarios/box_filling.yaml" "$scen"
cat >> "$scen" <<'YAML'

faults:
  - {kind: grasp_slip, target: arm, start: 10.0, duration: 0.5, magnitude: 0.0}
YAML
"$cellmate" run "$scen" --out "$work/run" --duration 36 --quiet --no-report --image-every 0
python3 - "$work/run/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
m = {k: v["value"] for k, v in s["outcome"]["metrics"].items()}
counts = s["items"]["counts"]
events = [e["text"] for e in s["events"] if e["source"] == "cell"]
problems = []
if m["slips"] < 1:
    problems.append(f"no slip detected (slips {m['slips']:.0f}); the pads were frictionless 10.0-10.5 s")
if not any("slipped out of the gripper" in e for e in events):
    problems.append("no 'item slipped out of the gripper' event")
lost = [i["id"] for i in s["items"]["items"] if i["where"] == "elsewhere"]
if len(lost) > m["slips"]:
    problems.append(f"{len(lost)} shells lost ({lost}) but {m['slips']:.0f} slips reported")
if m["items_placed_by_robot"] < 1:
    problems.append(f"after the slip the robot placed {m['items_placed_by_robot']:.0f} shells in 36 s, expected >= 1")
if s["outcome"]["refused_commands"]:
    problems.append(f"{s['outcome']['refused_commands']} commands refused")
for p in problems:
    print("scenario.box_filling_slip: FAIL:", p)
if problems:
    sys.exit(1)
print(f"scenario.box_filling_slip: ok: {m['slips']:.0f} slip(s) reported, lost {lost}, "
      f"{m['items_placed_by_robot']:.0f} placed afterwards, items {counts}")
PY
