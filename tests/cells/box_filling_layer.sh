#!/usr/bin/env bash
# box_filling_layer.sh — seed 000 §3.5 / issue 5: "resumes by itself when space appears (… a new layer)", end to end
# (ctest scenario.box_filling_layer). scenarios/box_filling.yaml for 45 s with a box 12 cm tall (room for two layers
# of 5 cm shells) whose first layer is full (twelve shells 1 mm apart), the spares replaced by a sheet (22 × 16 cm,
# 4 mm) on the bench, and the co-worker's script replaced: from 2 s they lay the sheet over the full layer, then leave.
# From DIR/summary.json:
#   - the cell held with the box full first ("no free subgrid … holding");
#   - it saw the new layer ("new layer … mm above the box floor"), resumed ("free subgrid again …") and put a conveyor
#     shell on it (a robot-placed shell in the box with its centre above the first layer's tops, z > 0.81 m);
#   - nothing lost, no command refused.
# Measured (session 9): held 5.46 s, new layer (54 mm, 100% of 30 samples flat) 10.43 s, resumed 10.49 s, the first
# shell on the layer at 29.52 s (z 0.834). A 24 × 18 cm sheet wedged in the co-worker's hand and turned the box 10°.
#   bash box_filling_layer.sh <path/to/cellmate> <repo root> <workdir>
set -euo pipefail
cellmate=$1
root=$2
work=$3
rm -rf "$work" && mkdir -p "$work"
python3 - "$root/scenarios/box_filling.yaml" "$work/layer.yaml" <<'PY'
import sys
s = open(sys.argv[1]).read()
i, j = s.index("  script:\n"), s.index("\nparams:")
script = """  script:
    - {action: walk_to, at: 0.5, target: [0.45, 1.0, 0.0], speed: 1.0}
    - {action: enter_zone, zone: bench_front}
    - {action: wait_clear, object: box, at: 2.0, distance: 0.10, timeout: 20}
    - {action: pick_place, object: sheet, target: [0.0, 0.0, 0.012], relative_to: box, duration: 3.0}
    - {action: leave_zone, zone: bench_front}
    - {action: walk_to, target: [0.45, 1.8, 0.0], speed: 1.0}
"""
s = s[:i] + script + s[j:]
for n in ("spare1", "spare2", "spare3", "spare4"):
    a = s.index(f"  - id: {n}")
    b = s.find("  - id: ", a + 5)
    z = s.index("\nzones:", a)
    s = s[:a] + s[(b if 0 <= b < z else z + 1):]
old_box = """    pose: {xyz: [0.12, 0.17, 0.415]}     # bench frame: the box's centre, 4 cm above the bench's centre plane top
    size: [0.26, 0.20, 0.08]             # outer; inner 0.25 × 0.19: four by three 6 cm shells"""
assert old_box in s
s = s.replace(old_box, """    pose: {xyz: [0.12, 0.17, 0.435]}
    size: [0.26, 0.20, 0.12]""")
# The first layer (box floor at z = 0.756, inner corner at world (0.345, 0.225)) and the sheet on the bench.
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
full += """  - id: sheet
    kind: item
    shape: box
    pose: {xyz: [0.62, 0.56, 0.752]}
    size: [0.22, 0.16, 0.004]
    mass: 0.1
    friction: 0.6
"""
k = s.index("\nzones:")
s = s[:k + 1].rstrip("\n") + "\n" + full + s[k:]
open(sys.argv[2], "w").write(s)
PY
"$cellmate" run "$work/layer.yaml" --out "$work/run" --duration 45 --quiet --no-log
python3 - "$work/run/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
m = {k: v["value"] for k, v in s["outcome"]["metrics"].items()}
ev = [(e["t"], e["text"]) for e in s["events"] if e["source"] == "cell"]
problems = []
held = [t for t, x in ev if x.startswith("no free subgrid")]
layer = [(t, x) for t, x in ev if x.startswith("new layer")]
resumed = [t for t, x in ev if x.startswith("free subgrid again")]
if not held:
    problems.append("no hold with the first layer full")
if not layer or m["layers_started"] < 1:
    problems.append("the sheet laid over the full layer was not taken as a new layer")
if not resumed:
    problems.append("the cell never resumed on the new layer")
items = s["items"]["items"]
up = [i for i in items if i["id"].startswith("shell") and i["where"] == "in_box:box" and i["position"][2] > 0.81]
if not up:
    problems.append(f"no conveyor shell placed on the new layer ({m['items_placed_by_robot']:.0f} placed)")
lost = [i["id"] for i in items if i["where"] == "elsewhere"]
if lost:
    problems.append(f"items lost: {lost}")
if s["outcome"]["refused_commands"]:
    problems.append(f"{s['outcome']['refused_commands']} commands refused")
for p in problems:
    print("scenario.box_filling_layer: FAIL:", p)
if problems:
    sys.exit(1)
print(f"scenario.box_filling_layer: ok: held at {held[0]:.2f} s, '{layer[0][1]}' at {layer[0][0]:.2f} s, resumed at "
      f"{resumed[0]:.2f} s, shell on the layer at {[round(v, 3) for v in up[0]['position']]}, items {s['items']['counts']}")
PY
