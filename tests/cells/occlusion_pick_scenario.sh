#!/usr/bin/env bash
# occlusion_pick_scenario.sh — scenario test of seed 003's cell (ctest scenario.occlusion_pick_short): scenario 1
# (scenarios/occlusion_pick_1.yaml) once per method, then from DIR/summary.json:
#   - all_solutions: the target cube ends within 2 cm of the drop point, the cell reports success-relevant
#     metrics (feasible and occlusion-free solution counts > 0 and nested under the real IK solutions, grasped,
#     placed, not dropped, its camera move planned), no command refused;
#   - baseline: the run completes and the same metrics are present (its outcome is what Table 7 measures).
# With MODE = operator (ctest scenario.occlusion_pick_operator): scenarios/occlusion_pick_operator.yaml, the
# operator reaching into the worker's approach: the monitoring stopped the arm (a safety event) and replanned, the
# simulator's capsules never touched the operator, and the cube was still placed within 2 cm of the drop point.
# With MODE = slip (ctest scenario.occlusion_pick_slip): scenarios/occlusion_pick_slip.yaml, the grasp_slip fault
# during the move to the drop point: the fault triggered, the drop was detected and reported by an event, and the
# run either placed the cube within 2 cm of the drop point (re-picked) or failed with a reason naming the drop;
# "placed" never claimed with the cube elsewhere.
#   bash occlusion_pick_scenario.sh <path/to/cellmate> <repo root> <workdir> [short|operator|slip]
set -euo pipefail
cellmate=$1
root=$2
work=$3
mode=${4:-short}
rm -rf "$work" && mkdir -p "$work"
if [ "$mode" != short ]; then
  "$cellmate" run "$root/scenarios/occlusion_pick_$mode.yaml" --out "$work/run" --quiet --no-log
  python3 - "$work/run/summary.json" "$mode" <<'PY'
import json, math, sys
s = json.load(open(sys.argv[1]))
mode = sys.argv[2]
o = s["outcome"]
m = {k: v["value"] for k, v in o["metrics"].items()}
texts = [e["text"] for e in s["events"] if e["source"] == "cell"]
cube = next(i for i in s["items"]["items"] if i["id"] == "target_cube")
d = math.dist(cube["position"][:2], [0.15, -0.40])
at_drop = d <= 0.02 and cube["position"][2] < 0.80
print(f"{mode}: final state {o['final_task_state']}, cube {d * 100:.1f} cm from the drop point, placed {m['placed']:.0f}, "
      f"stops {m['operator_stops']:.0f}, replans {m['replans_operator']:.0f}, dropped {m['dropped_while_carrying']:.0f}, "
      f"contacts {o['human_robot_contacts']}, min distance {o['min_human_robot_distance_m']:.3f} m")
problems = []
if o["refused_commands"]:
    problems.append(f"{o['refused_commands']} commands refused")
if m["placed"] == 1 and not at_drop:
    problems.append(f"placed claimed with the cube {d * 100:.1f} cm from the drop point")
if mode == "operator":
    if m["operator_stops"] < 1 or m["replans_operator"] < 1:
        problems.append(f"no stop/replan: stops {m['operator_stops']}, replans {m['replans_operator']}")
    if not any(t.startswith("operator in the path") for t in texts) or not any(t.startswith("replanned") for t in texts):
        problems.append("no stop or replan event")
    if o["human_robot_contacts"] != 0 or o["min_human_robot_distance_m"] <= 0:
        problems.append(f"contact with the operator: {o['human_robot_contacts']}, {o['min_human_robot_distance_m']} m")
    if not (at_drop and m["placed"] == 1 and o["final_task_state"] == "done"):
        problems.append("the cube was not placed")
else:
    f = [x for x in s["faults"] if x["kind"] == "grasp_slip"]
    if not f or not f[0]["triggered"]:
        problems.append("the grasp_slip fault did not trigger")
    if m["dropped_while_carrying"] < 1 or not any(t.startswith("dropped while carrying") for t in texts):
        problems.append("the drop was not detected / reported")
    failed_named = o["final_task_state"] == "failed" and any(
        t.startswith("occlusion_pick failed: the cube was dropped") for t in texts)
    if not ((at_drop and m["placed"] == 1 and o["final_task_state"] == "done") or failed_named):
        problems.append(f"neither re-picked and placed nor failed with the drop named (state {o['final_task_state']})")
for p in problems:
    print(f"scenario.occlusion_pick_{mode}: FAIL:", p)
sys.exit(1 if problems else 0)
PY
  exit
fi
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
