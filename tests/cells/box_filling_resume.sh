#!/usr/bin/env bash
# box_filling_resume.sh — seed 000 §3.5 / issue 5: "when no free subgrid is left the robot holds, and resumes by
# itself when space appears (an item removed …)", end to end (ctest scenario.box_filling_resume).
# scenarios/box_filling.yaml for 45 s with the box already full: twelve shells 1 mm apart in a 4 × 3 packing; the
# co-worker's script replaced: they come to the bench, and from 6 s take the two middle shells of the far row out
# (onto the bench beside the box), then leave; the spares are left out. The camera looks from the near side, so the
# middle row hides ~2.2 cm of the far row's floor: before ghost carving (occupancy_grid.hpp, carve_ghosts_only) the
# removed shells' cells in that shadow kept their occupied belief and the hold never ended (measured in session 8:
# held from 5.5 s, still no free subgrid when "done" ended the run at 15.5 s, twice). From DIR/summary.json:
#   - the cell held with the box full before the removal ("no free subgrid … holding");
#   - it resumed by itself after the removal ("free subgrid again …: resuming") and put a conveyor shell into the
#     space: a robot-placed shell in the far row (box y > 0.11 m);
#   - nothing lost, no command refused.
#   bash box_filling_resume.sh <path/to/cellmate> <repo root> <workdir>
set -euo pipefail
cellmate=$1
root=$2
work=$3
rm -rf "$work" && mkdir -p "$work"
python3 - "$root/scenarios/box_filling.yaml" "$work/resume.yaml" <<'PY'
import sys
s = open(sys.argv[1]).read()
i, j = s.index("  script:\n"), s.index("\nparams:")
script = """  script:
    - {action: walk_to, at: 0.5, target: [0.45, 1.0, 0.0], speed: 1.0}
    - {action: enter_zone, zone: bench_front}
    - {action: wait_clear, object: box, at: 6.0, distance: 0.10, timeout: 20}
    - {action: remove_item, object: full_2_1, target: [0.62, 0.55, 0.78], duration: 2.0}
    - {action: wait_clear, object: box, distance: 0.10, timeout: 20}
    - {action: remove_item, object: full_2_2, target: [0.70, 0.55, 0.78], duration: 2.0}
    - {action: leave_zone, zone: bench_front}
    - {action: walk_to, target: [0.45, 1.8, 0.0], speed: 1.0}
"""
s = s[:i] + script + s[j:]
for n in ("spare1", "spare2", "spare3", "spare4"):  # not needed; they lie between the co-worker and the box
    a = s.index(f"  - id: {n}")
    b = s.find("  - id: ", a + 5)
    z = s.index("\nzones:", a)
    s = s[:a] + s[(b if 0 <= b < z else z + 1):]
# The full box: inner corner at world (0.345, 0.225), floor at z = 0.756 (box_filling_fig10.yaml); shells 6 cm wide,
# 5 cm tall, 1 mm apart and 0.5 mm off the walls. Row 0 is along the near wall (the camera's side), row 2 the far one.
full = ""
for r in range(3):
    for c in range(4):
        x, y = 0.345 + 0.0305 + 0.061 * c, 0.225 + 0.0305 + 0.061 * r
        full += f"""  - id: full_{r}_{c}
    kind: item
    shape: cylinder
    pose: {{xyz: [{x:.4f}, {y:.4f}, 0.781]}}
    radius: 0.03
    height: 0.05
    mass: 0.15
    friction: 0.6
"""
k = s.index("\nzones:")
s = s[:k + 1].rstrip("\n") + "\n" + full + s[k:]
open(sys.argv[2], "w").write(s)
PY
"$cellmate" run "$work/resume.yaml" --out "$work/run" --duration 45 --quiet --no-log
python3 - "$work/run/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
m = {k: v["value"] for k, v in s["outcome"]["metrics"].items()}
ev = [(e["t"], e["text"]) for e in s["events"] if e["source"] == "cell"]
problems = []
held = [t for t, x in ev if x.startswith("no free subgrid")]
resumed = [t for t, x in ev if x.startswith("free subgrid again")]
if not held or held[0] > 6.0:
    problems.append(f"no hold with the box full before the removal (holds at {held})")
if not resumed:
    problems.append("the cell never resumed after the co-worker took two shells out")
items = s["items"]["items"]
far = [i for i in items if i["id"].startswith("shell") and i["where"] == "in_box:box" and i["box_xy"][1] > 0.11]
if not far:
    problems.append(f"no conveyor shell placed into the far row ({m['items_placed_by_robot']:.0f} placed)")
lost = [i["id"] for i in items if i["where"] == "elsewhere"]
if lost:
    problems.append(f"items lost: {lost}")
if s["outcome"]["refused_commands"]:
    problems.append(f"{s['outcome']['refused_commands']} commands refused")
for p in problems:
    print("scenario.box_filling_resume: FAIL:", p)
if problems:
    sys.exit(1)
print(f"scenario.box_filling_resume: ok: held at {held[0]:.2f} s, resumed at {resumed[0]:.2f} s, far-row shell at "
      f"{[round(v, 3) for v in far[0]['box_xy']]}, items {s['items']['counts']}")
PY
