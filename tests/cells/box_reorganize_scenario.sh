#!/usr/bin/env bash
# box_reorganize_scenario.sh — ctest scenario.box_reorganize_short: the first 100 s of scenarios/box_reorganize.yaml
# (seed 000 Alg. 2, picking from the box). From DIR/summary.json and its events:
#   - Alg. 2 ran on the parked view and detected the three shells lying in the box,
#   - at least three were picked from the box and placed again by Alg. 1 on OG* (items_reorganized; measured 4, the
#     last placed at 75.4 s), without an empty or a wide grasp (a wall between the pads),
#   - the run ended with every detected item reorganized (all_reorganized; measured done at 90.9 s, the co-worker's
#     shell in the corner left in place),
#   - the compaction left room: free_item_slots_last > free_item_slots_initial with one shell more in the box
#     (measured 3 → 5),
#   - all four shells are in the box (none lifted out with the box or lost) and no command was refused.
#   bash box_reorganize_scenario.sh <path/to/cellmate> <repo root> <workdir>
set -euo pipefail
cellmate=$1
root=$2
work=$3
rm -rf "$work" && mkdir -p "$work"
"$cellmate" run "$root/scenarios/box_reorganize.yaml" --out "$work" --duration 100 --quiet --no-report --image-every 0
python3 - "$work/summary.json" <<'PY'
import json, re, sys
s = json.load(open(sys.argv[1]))
m = {k: v["value"] for k, v in s["outcome"]["metrics"].items()}
items = s["items"]["items"]
problems = []
plans = [e["text"] for e in s.get("events", []) if e["text"].startswith("Alg. 2:")]
if not plans:
    problems.append("no Alg. 2 plan in 100 s")
elif not re.match(r"Alg\. 2: 3 items", plans[0]):
    problems.append(f"first plan saw other than the 3 shells in the box: {plans[0]!r}")
if m["items_reorganized"] < 3:
    problems.append(f"{m['items_reorganized']:.0f} items reorganized in 100 s, expected >= 3")
if m["all_reorganized"] != 1:
    problems.append("the run did not end with every detected item reorganized")
if m["free_item_slots_last"] <= m["free_item_slots_initial"]:
    problems.append(f"no compaction: free item slots {m['free_item_slots_initial']:.0f} -> {m['free_item_slots_last']:.0f}")
if m["empty_grasps"] or m["wide_grasps"]:
    problems.append(f"{m['empty_grasps']:.0f} empty and {m['wide_grasps']:.0f} wide grasps")
in_box = [i["id"] for i in items if i["where"].startswith("in_box")]
if len(in_box) != 4:
    problems.append(f"{len(in_box)} shells in the box, expected 4: {[(i['id'], i['where']) for i in items]}")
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
