#!/usr/bin/env bash
# occlusion_pick_scenario.sh — scenario test of seed 003's cell (ctest scenario.occlusion_pick_short): scenario 1
# (scenarios/occlusion_pick_1.yaml) once per method, then from DIR/summary.json:
#   - all_solutions: the target cube ends within 2 cm of the drop point, the cell reports success-relevant
#     metrics (feasible and occlusion-free solution counts > 0 and nested under the real IK solutions, grasped,
#     placed, not dropped, its camera move planned), no command refused;
#   - baseline: the run completes and the same metrics are present (its outcome is what Table 7 measures).
#   bash occlusion_pick_scenario.sh <path/to/cellmate> <repo root> <workdir>
set -euo pipefail
cellmate=$1
root=$2
work=$3
rm -rf "$work" && mkdir -p "$work"
src="$root/scenarios/occlusion_pick_1.yaml"
sed "s/^  method: all_solutions/  method: baseline/" "$src" > "$work/occlusion_pick_1_baseline.yaml"
"$cellmate" run "$src" --out "$work/ours" --quiet --no-log
"$cellmate" run "$work/occlusion_pick_1_baseline.yaml" --out "$work/baseline" --quiet --no-log
python3 - "$work" <<'PY'
import json, math, sys
work = sys.argv[1]
keys = ["feasible_solutions", "occlusion_free_solutions", "camera_views_used", "occlusion_tag_lost",
        "frames_sight_pyramid_cut", "frames_measured", "min_sight_line_distance", "grasped", "placed", "success",
        "ik_solutions", "candidate_postures", "pregrasp_branches", "dropped_while_carrying", "camera_moves_planned"]
problems = []
for run in ("ours", "baseline"):
    s = json.load(open(f"{work}/{run}/summary.json"))
    m = {k: v["value"] for k, v in s["outcome"]["metrics"].items()}
    missing = [k for k in keys if k not in m]
    if missing:
        problems.append(f"{run}: metrics missing from summary.json: {missing}")
        continue
    if s["outcome"]["refused_commands"]:
        problems.append(f"{run}: {s['outcome']['refused_commands']} commands refused")
    cube = next(i for i in s["items"]["items"] if i["id"] == "target_cube")
    d = math.dist(cube["position"][:2], [0.15, -0.40])
    print(f"{run}: cube {cube['where']} at {cube['position']}, {d * 100:.1f} cm from the drop point; "
          f"feasible {m['feasible_solutions']:.0f}, occlusion-free {m['occlusion_free_solutions']:.0f}, "
          f"frames {m['frames_measured']:.0f}, success {m['success']:.0f}")
    if run == "ours":
        if d > 0.02 or cube["position"][2] > 0.80:
            problems.append(f"ours: the cube is {d * 100:.1f} cm from the drop point (z {cube['position'][2]:.3f})")
        if m["feasible_solutions"] < 1 or m["occlusion_free_solutions"] < 1 or m["placed"] != 1:
            problems.append(f"ours: feasible {m['feasible_solutions']}, occlusion-free "
                            f"{m['occlusion_free_solutions']}, placed {m['placed']}")
        # Counts nest: real IK solutions >= within the limits >= occlusion-free >= planned-to candidates.
        if not (m["ik_solutions"] >= m["feasible_solutions"] >= m["occlusion_free_solutions"] >=
                m["candidate_postures"] >= 1):
            problems.append(f"ours: solution counts do not nest: {m['ik_solutions']}, {m['feasible_solutions']}, "
                            f"{m['occlusion_free_solutions']}, {m['candidate_postures']}")
        if m["dropped_while_carrying"] != 0 or m["camera_moves_planned"] < 1:
            problems.append(f"ours: dropped {m['dropped_while_carrying']}, camera moves planned "
                            f"{m['camera_moves_planned']}")
for p in problems:
    print("scenario.occlusion_pick_short: FAIL:", p)
sys.exit(1 if problems else 0)
PY
