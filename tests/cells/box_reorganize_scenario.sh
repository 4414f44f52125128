#!/usr/bin/env bash
# box_reorganize_scenario.sh — ctest scenario.box_reorganize_short: the first 45 s of scenarios/box_reorganize.yaml
# (seed 000 Alg. 2, picking from the box). From DIR/summary.json and its events:
#   - Alg. 2 ran on the parked view and detected the three shells lying in the box,
#   - at least two were picked from the box and placed again by Alg. 1 on OG* (items_reorganized; measured 2 at
#     18.6 and 42.0 s), without an empty grasp,
#   - every item is accounted for (none "elsewhere") and no command was refused.
# The whole 150 s scenario does not yet end with every item compacted (see the issue's note).
#   bash box_reorganize_scenario.sh <path/to/cellmate> <repo root> <workdir>
set -euo pipefail
cellmate=$1
root=$2
work=$3
rm -rf "$work" && mkdir -p "$work"
"$cellmate" run "$root/scenarios/box_reorganize.yaml" --out "$work" --duration 45 --quiet --no-report --image-every 0
python3 - "$work/summary.json" <<'PY'
import json, re, sys
s = json.load(open(sys.argv[1]))
m = {k: v["value"] for k, v in s["outcome"]["metrics"].items()}
items = s["items"]["items"]
problems = []
plans = [e["text"] for e in s.get("events", []) if e["text"].startswith("Alg. 2:")]
if not plans:
    problems.append("no Alg. 2 plan in 45 s")
elif not re.match(r"Alg\. 2: 3 items", plans[0]):
    problems.append(f"first plan saw other than the 3 shells in the box: {plans[0]!r}")
if m["items_reorganized"] < 2:
    problems.append(f"{m['items_reorganized']:.0f} items reorganized in 45 s, expected >= 2")
if m["empty_grasps"]:
    problems.append(f"{m['empty_grasps']:.0f} empty grasps")
lost = [i["id"] for i in items if i["where"] == "elsewhere"]
if lost:
    problems.append(f"items lost: {lost}")
if s["outcome"]["refused_commands"]:
    problems.append(f"{s['outcome']['refused_commands']} commands refused")
for p in problems:
    print("scenario.box_reorganize_short: FAIL:", p)
if problems:
    sys.exit(1)
print(f"scenario.box_reorganize_short: ok: {plans[0]}; {m['items_reorganized']:.0f} reorganized")
PY
