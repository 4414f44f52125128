#!/usr/bin/env bash
# occlusion_table.sh — seed 003 Table 7 in simulation: scenarios/occlusion_pick_{1..6}.yaml, each run with seeds
# 1..N (operator arm motion and tracker noise vary with the seed) with both methods (all_solutions = the paper's,
# baseline = §9's bare-bones), then a Table-7-like table with the paper's numbers beside ours.
#   scripts/occlusion_table.sh [--cellmate PATH] [--out DIR] [--runs N] [--jobs J] [--scenarios "1 2 3 4 5 6"]
#                              [--report-only]   (only rebuild the table from DIR/runs)
# Writes DIR/table7.md and DIR/table7.json (the table, and one record per run under "per_run"; each run's
# summary.json is under DIR/runs/).
# Per run, from summary.json:
#   occlusion during the motion = the other tag lost in a camera frame (occlusion_tag_lost) or a link capsule
#     cutting a line camera → the other tag's centre or corners (frames_sight_pyramid_cut > 0);
#   collision = the simulator's ground-truth capsule distance operator–robots ≤ 0 (min_human_robot_distance_m);
#   success = the target cube ends within 2 cm of the drop point (simulator's item accounting), no occlusion and
#     no collision.
# Solution counts (of the grasp planned), seed 003's definitions: feasible = IK solutions within the joint limits
# (§8.1), occlusion-free = those passing §5's d_th test; beside them every real IK solution and the candidates the
# cell plans to (occlusion-free with the gripper, pre-grasp reached on the branch, every posture on the way free).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cellmate="$root/build/release/cellmate"
out="$root/runs/occlusion_table"
runs=10
jobs=2
scenarios="1 2 3 4 5 6"
report_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --cellmate) cellmate=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --scenarios) scenarios=$2; shift 2 ;;
    --report-only) report_only=1; shift ;;
    *) echo "occlusion_table.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -x "$cellmate" ] || { echo "occlusion_table.sh: no cellmate executable at $cellmate" >&2; exit 2; }
mkdir -p "$out/runs" "$out/scenarios"
jobs_file="$out/jobs.txt"
: > "$jobs_file"
for s in $scenarios; do
  src="$root/scenarios/occlusion_pick_$s.yaml"
  [ -f "$src" ] || { echo "occlusion_table.sh: no $src" >&2; exit 2; }
  for m in all_solutions baseline; do
    sed "s/^  method: all_solutions/  method: $m/" "$src" > "$out/scenarios/occlusion_pick_${s}_$m.yaml"
    for seed in $(seq 1 "$runs"); do echo "$s $m $seed" >> "$jobs_file"; done
  done
done
export cellmate out
if [ "$report_only" = 0 ]; then
  start=$(date +%s)
  xargs -P "$jobs" -L 1 bash -c '
    d="$out/runs/$0_$1_$2"
    "$cellmate" run "$out/scenarios/occlusion_pick_$0_$1.yaml" --seed "$2" --out "$d" --quiet --no-log > "$d.log" 2>&1 ||
      echo "run $0 $1 $2 failed (see $d.log)" >&2' < "$jobs_file"
  echo "occlusion_table.sh: $(wc -l < "$jobs_file") runs in $(( $(date +%s) - start )) s wall" >&2
fi
python3 - "$out" "$runs" "$scenarios" <<'PY'
import json, os, sys, math
out, runs, scen = sys.argv[1], int(sys.argv[2]), sys.argv[3].split()
# seed 003, Table 7 (10 attempts per scenario a-f).
paper = {
    "all_solutions": {"feasible": [8, 8, 8, 8, 8, 8], "occlusion_free": [8, 8, 8, 8, 8, 6],
                      "occluded": [0, 0, 0, 0, 2, 0], "success_pct": [100, 100, 100, 100, 80, 100]},
    "baseline": {"occluded": [0, 0, 0, 2, 10, 6], "success_pct": [100, 100, 100, 80, 0, 40]},
}
rows, table, per_run = [], {}, []
for s in scen:
    for m in ("all_solutions", "baseline"):
        r = {"runs": 0, "missing": 0, "ik": [], "feasible": [], "occlusion_free": [], "candidates": [], "views": [],
             "dropped": 0, "occluded": 0,
             "occluded_tag": 0, "occluded_geometry": 0, "collisions": 0, "placed": 0, "success": 0,
             "wall_s": [], "sim_s": [], "stops": 0, "replans": 0, "runs_stopped": 0, "min_op_tracked": [],
             "min_op_sim": []}
        for seed in range(1, runs + 1):
            f = f"{out}/runs/{s}_{m}_{seed}/summary.json"
            if not os.path.exists(f):
                r["missing"] += 1
                continue
            j = json.load(open(f))
            mt = {k: v["value"] for k, v in j["outcome"]["metrics"].items()}
            r["runs"] += 1
            r["ik"].append(mt.get("ik_solutions", float("nan")))
            r["candidates"].append(mt.get("candidate_postures", float("nan")))
            r["dropped"] += mt.get("dropped_while_carrying", 0) > 0
            r["feasible"].append(mt["feasible_solutions"])
            r["occlusion_free"].append(mt["occlusion_free_solutions"])
            r["views"].append(mt["camera_views_used"])
            tag = mt["occlusion_tag_lost"] > 0
            geo = mt["frames_sight_pyramid_cut"] > 0
            occl = tag or geo
            dmin = j["outcome"]["min_human_robot_distance_m"]
            coll = dmin is not None and dmin <= 0.0
            cube = next((i for i in j["items"]["items"] if i["id"] == "target_cube"), None)
            drop = None
            sc = open(f"{out}/scenarios/occlusion_pick_{s}_{m}.yaml").read()
            for line in sc.splitlines():
                if line.strip().startswith("drop_point:"):
                    drop = [float(x) for x in line.split("[")[1].split("]")[0].split(",")]
            placed = cube is not None and drop is not None and math.dist(cube["position"][:2], drop[:2]) < 0.02 \
                and abs(cube["position"][2] - (drop[2] + 0.015)) < 0.01
            r["occluded"] += occl
            r["occluded_tag"] += tag
            r["occluded_geometry"] += geo
            r["collisions"] += coll
            r["placed"] += placed
            r["success"] += placed and not occl and not coll
            r["stops"] += int(mt.get("operator_stops", 0))
            r["replans"] += int(mt.get("replans_operator", 0))
            r["runs_stopped"] += mt.get("operator_stops", 0) > 0
            if mt.get("min_arm_operator_distance", -1) >= 0:
                r["min_op_tracked"].append(mt["min_arm_operator_distance"])
            if dmin is not None:
                r["min_op_sim"].append(dmin)
            r["wall_s"].append(j["wall_time_s"])
            r["sim_s"].append(j["simulated_time_s"])
            per_run.append({"scenario": int(s), "method": m, "seed": seed,
                            "feasible_solutions": mt["feasible_solutions"],
                            "occlusion_free_solutions": mt["occlusion_free_solutions"],
                            "ik_solutions": mt.get("ik_solutions"), "candidate_postures": mt.get("candidate_postures"),
                            "dropped_while_carrying": mt.get("dropped_while_carrying"),
                            "pregrasp_branches": mt.get("pregrasp_branches"),
                            "occlusion_free_with_gripper": mt.get("occlusion_free_with_gripper"),
                            "descent_line_deviation_m": mt.get("descent_line_deviation"),
                            "grasp_turned": mt.get("grasp_turned"),
                            "camera_moves_planned": mt.get("camera_moves_planned"),
                            "camera_move_plan_failures": mt.get("camera_move_plan_failures"),
                            "cube_position": cube["position"] if cube else None,
                            "camera_views_used": mt["camera_views_used"],
                            "planned_view": mt.get("planned_view"), "planned_view_derived": mt.get("planned_view_derived"),
                            "occluded_tag_lost": bool(tag), "occluded_pyramid_cut": bool(geo),
                            "frames_measured": mt["frames_measured"], "min_sight_line_distance_m": mt["min_sight_line_distance"],
                            "min_human_robot_distance_m": dmin, "collision": bool(coll), "placed": bool(placed),
                            "success": bool(placed and not occl and not coll), "wall_s": j["wall_time_s"],
                            "operator_stops": mt.get("operator_stops"), "replans_operator": mt.get("replans_operator"),
                            "min_arm_operator_distance_m": mt.get("min_arm_operator_distance"),
                            "final_task_state": j["outcome"]["final_task_state"]})
        table[f"{s}/{m}"] = r
def mean(v):
    return sum(v) / len(v) if v else float("nan")
lines = ["# seed 003 Table 7 in simulation (cellmate)", "",
         f"{runs} runs per scenario and method (seeds 1..{runs}). Paper values (seed 003, Table 7) in brackets.",
         "Occlusion = the other tag lost in a frame or a link cutting its sight pyramid during the motion; "
         "collision = simulator capsule contact with the operator; success = cube within 2 cm of the drop point, "
         "no occlusion, no collision.", "",
         "Solutions (of the grasp planned): IK = every real solution; feasible = within the joint limits (seed §8.1); "
         "occlusion-free = feasible and passing §5's d_th test; candidates = what the cell plans to (also the gripper "
         "clear, and the pre-grasp reached along the IK branch with every posture on the way free).", "",
         "Operator: stops = the monitoring's stops (runs with one) / replans after them; min distance = smallest over "
         "the runs of the arms' capsules to the tracked arm cylinders (the cell's view; r = 0.06 m) and of the "
         "simulator's capsule distance (ground truth).", "",
         "| scenario | method | runs | IK solutions | feasible solutions | occlusion-free solutions | candidates | camera views | attempts with occlusion (tag lost / line cut) | collisions | dropped | operator stops (runs) / replans | min operator distance m, tracked / sim | placed | success rate % | wall s/run |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
for i, s in enumerate(scen):
    k = int(s) - 1
    for m in ("all_solutions", "baseline"):
        r = table[f"{s}/{m}"]
        pm = paper[m]
        n = max(r["runs"], 1)
        fe = f"{mean(r['feasible']):.1f}" + (f" [{pm['feasible'][k]}]" if "feasible" in pm else "")
        of = f"{mean(r['occlusion_free']):.1f}" + (f" [{pm['occlusion_free'][k]}]" if "occlusion_free" in pm else "") if m == "all_solutions" else "—"
        ik = f"{mean(r['ik']):.1f}" if m == "all_solutions" else "—"
        ca = f"{mean(r['candidates']):.1f}" if m == "all_solutions" else "—"
        lines.append(f"| {s} ({'abcdef'[k]}) | {m} | {r['runs']} | {ik} | {fe} | {of} | {ca} | {mean(r['views']):.1f} | "
                     f"{r['occluded']} ({r['occluded_tag']} / {r['occluded_geometry']}) [{pm['occluded'][k]}] | {r['collisions']} | "
                     f"{r['dropped']} | {r['stops']} ({r['runs_stopped']}) / {r['replans']} | "
                     f"{min(r['min_op_tracked'], default=float('nan')):.3f} / {min(r['min_op_sim'], default=float('nan')):.3f} | "
                     f"{r['placed']} | {100.0 * r['success'] / n:.0f} [{pm['success_pct'][k]}] | {mean(r['wall_s']):.1f} |")
open(f"{out}/table7.md", "w").write("\n".join(lines) + "\n")
json.dump({"runs_per_cell": runs, "paper": paper, "measured": table, "per_run": per_run}, open(f"{out}/table7.json", "w"), indent=1)
print("\n".join(lines))
PY
