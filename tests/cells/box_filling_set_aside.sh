#!/usr/bin/env bash
# box_filling_set_aside.sh — a held shell the cell cannot place is put down in a known spot, not carried for ever
# (ctest scenario.box_filling_set_aside; the fill-mode "give up" of issue 5, no item lost silently).
# scenarios/box_filling.yaml for 45 s with abort_force 5 N (every slide into the corner aborts, as in
# box_filling_overload.sh), max_retries 1 and set_aside at (0.20, 0.45, 0.75): a free spot on the bench beside
# the box, within the Panda's reach. From DIR/summary.json:
#   - "giving up this item after 1 retries", then "setting the item aside at (0.200, 0.450, 0.750)" and "item set
#     aside", metric items_set_aside >= 1;
#   - the shell lies on the bench within 3 cm of the spot; the arm goes back to the conveyor (a grasp after it);
#   - nothing lost.
#   bash box_filling_set_aside.sh <path/to/cellmate> <repo root> <workdir>
set -euo pipefail
cellmate=$1
root=$2
work=$3
rm -rf "$work" && mkdir -p "$work"
sed -e 's/^params:$/params:\n  abort_force: 5.0\n  max_retries: 1\n  set_aside: [0.20, 0.45, 0.75]/' \
  "$root/scenarios/box_filling.yaml" > "$work/set_aside.yaml"
grep -q 'set_aside: \[0.20' "$work/set_aside.yaml" || { echo "could not set the params" >&2; exit 1; }
"$cellmate" run "$work/set_aside.yaml" --out "$work/run" --duration 45 --quiet --no-log
python3 - "$work/run/summary.json" <<'PY'
import json, math, sys
s = json.load(open(sys.argv[1]))
m = {k: v["value"] for k, v in s["outcome"]["metrics"].items()}
ev = [(e["t"], e["text"]) for e in s["events"] if e["source"] == "cell"]
problems = []
gave = [t for t, x in ev if x.startswith("giving up this item after 1 retries")]
going = [t for t, x in ev if x.startswith("setting the item aside at (0.200, 0.450, 0.750)")]
done = [t for t, x in ev if x.startswith("item set aside")]
if not gave or not going or not done or m["items_set_aside"] < 1:
    problems.append(f"no set-aside (gave up {gave}, going {going}, done {done}, items_set_aside "
                    f"{m['items_set_aside']:.0f})")
else:
    near = [i for i in s["items"]["items"] if i["where"] == "on:bench" and
            math.dist(i["position"][:2], (0.20, 0.45)) < 0.03]
    if not near:
        problems.append("no shell on the bench within 3 cm of the set-aside spot")
    if not [t for t, x in ev if x.startswith("conveyor marker: grasp") and t > done[0]]:
        problems.append(f"no pick after the set-aside at {done[0]:.2f} s")
lost = [i["id"] for i in s["items"]["items"] if i["where"] == "elsewhere"]
if lost:
    problems.append(f"items lost: {lost}")
for p in problems:
    print("scenario.box_filling_set_aside: FAIL:", p)
if problems:
    sys.exit(1)
print(f"scenario.box_filling_set_aside: ok: gave up at {gave[0]:.2f} s, set aside at {done[0]:.2f} s, "
      f"items {s['items']['counts']}")
PY
