#!/usr/bin/env bash
# occlusion_pick_scenario.sh — scenario test of seed 003's cell (ctest scenario.occlusion_pick_short): scenario 1
# (scenarios/occlusion_pick_1.yaml) once per method (the baseline: tests/data/scenarios/occlusion_pick_1_baseline.yaml),
# then from DIR/summary.json:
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
mode=${4:-short}
. "$(dirname "$0")/lib.sh"
lib_init "occlusion_pick_$mode" "$@"
# The cube's distance from the drop point (0.15, -0.40) and whether it lies there (within 2 cm, below z 0.80).
cube='d = math.dist(item("target_cube")["position"][:2], [0.15, -0.40]); at_drop = d <= 0.02 and item("target_cube")["position"][2] < 0.80'
if [ "$mode" != short ]; then
  run_scenario "$root/scenarios/occlusion_pick_$mode.yaml" "$work/run" --no-log
  r=$work/run
  summary_check "$r" "$mode" <<PY
$cube
texts = [x for t, x in ev]
note("{args[0]}: final state {o['final_task_state']}, cube {d * 100:.1f} cm from the drop point, placed "
     "{m['placed']:.0f}, stops {m['operator_stops']:.0f}, replans {m['replans_operator']:.0f}, dropped "
     "{m['dropped_while_carrying']:.0f}, contacts {o['human_robot_contacts']}, min distance "
     "{o['min_human_robot_distance_m']:.3f} m")
expect(not (m["placed"] == 1 and not at_drop), "placed not claimed with the cube elsewhere ({d * 100:.1f} cm)")
placed = at_drop and m["placed"] == 1 and o["final_task_state"] == "done"
if args[0] == "operator":
    expect(m["operator_stops"] >= 1 and m["replans_operator"] >= 1,
           "a stop and a replan: stops {m['operator_stops']}, replans {m['replans_operator']}")
    expect(any(t.startswith("operator in the path") for t in texts) and any(t.startswith("replanned") for t in texts),
           "a stop and a replan event")
    expect(o["human_robot_contacts"] == 0 and o["min_human_robot_distance_m"] > 0,
           "no contact with the operator: {o['human_robot_contacts']}, {o['min_human_robot_distance_m']} m")
    expect(placed, "the cube placed")
else:
    f = [x for x in j["faults"] if x["kind"] == "grasp_slip"]
    expect(f and f[0]["triggered"], "the grasp_slip fault triggered")
    expect(m["dropped_while_carrying"] >= 1 and any(t.startswith("dropped while carrying") for t in texts),
           "the drop detected and reported")
    failed_named = o["final_task_state"] == "failed" and any(
        t.startswith("occlusion_pick failed: the cube was dropped") for t in texts)
    expect(placed or failed_named,
           "re-picked and placed, or failed with the drop named (state {o['final_task_state']})")
PY
  expect_no_refused "$r"
  lib_finish
fi
make_scenario "$root/scenarios/occlusion_pick_1.yaml" "$root/tests/data/scenarios/occlusion_pick_1_baseline.yaml" \
  "$work/occlusion_pick_1_baseline.yaml"
run_scenario "$root/scenarios/occlusion_pick_1.yaml" "$work/ours" --no-log
run_scenario "$work/occlusion_pick_1_baseline.yaml" "$work/baseline" --no-log
for run in ours baseline; do
  summary_check "$work/$run" "$run" <<PY
$cube
keys = ["feasible_solutions", "occlusion_free_solutions", "camera_views_used", "occlusion_tag_lost",
        "frames_sight_pyramid_cut", "frames_measured", "min_sight_line_distance", "grasped", "placed", "success",
        "ik_solutions", "candidate_postures", "pregrasp_branches", "dropped_while_carrying", "camera_moves_planned"]
missing = [k for k in keys if k not in m]
expect(not missing, "{args[0]}: every metric in summary.json (missing: {missing})")
if not missing:
    c = item("target_cube")
    note("{args[0]}: cube {c['where']} at {c['position']}, {d * 100:.1f} cm from the drop point; feasible "
         "{m['feasible_solutions']:.0f}, occlusion-free {m['occlusion_free_solutions']:.0f}, frames "
         "{m['frames_measured']:.0f}, success {m['success']:.0f}")
if not missing and args[0] == "ours":
    expect(d <= 0.02 and c["position"][2] <= 0.80,
           "ours: the cube within 2 cm of the drop point ({d * 100:.1f} cm, z {c['position'][2]:.3f})")
    expect(m["feasible_solutions"] >= 1 and m["occlusion_free_solutions"] >= 1 and m["placed"] == 1,
           "ours: feasible {m['feasible_solutions']}, occlusion-free {m['occlusion_free_solutions']}, placed "
           "{m['placed']}")
    # Counts nest: real IK solutions >= within the limits >= occlusion-free >= planned-to candidates.
    expect(m["ik_solutions"] >= m["feasible_solutions"] >= m["occlusion_free_solutions"] >= m["candidate_postures"] >= 1,
           "ours: solution counts nest: {m['ik_solutions']}, {m['feasible_solutions']}, "
           "{m['occlusion_free_solutions']}, {m['candidate_postures']}")
    expect(m["dropped_while_carrying"] == 0 and m["camera_moves_planned"] >= 1,
           "ours: dropped {m['dropped_while_carrying']}, camera moves planned {m['camera_moves_planned']}")
PY
  expect_no_refused "$work/$run"
done
lib_finish
