#!/usr/bin/env bash
# ssm_cycle.sh — scenario test of seed 001's SSM in a closed loop (ctest scenario.ssm_cycle): scenarios/ssm_campaign.yaml
# (cell ssm_cycle, adaptive S(t), the people seen only through two depth cameras, a thermal camera and P08's pipeline)
# at seed 1, 32 s simulated (~5–10 s wall in Release). From DIR/summary.json:
#   - the closed loop works: the robot slowed and stopped while the co-worker was near (time reduced and stopped),
#     and resumed (k back above 0 after a stop, time moving);
#   - no step with the ground-truth distance d < S while the robot moved (measured at seed 1 with the scenario's
#     Z_S = 0.45 m: 0 moments, min d − S 0.10 m; docs/results/ssm_campaign_50seeds.md);
#   - the cold mannequin and the 28 °C case never passed the checks as a person (props_taken_as_person 0), and the
#     thermal check refused clusters (thermal_rejected_clusters > 0); the mannequin is taken as a person without
#     evidence while the belt carries it out of the thermal camera's view (props_unchecked_as_person, printed: the
#     pipeline's safe side, unseen_is_person);
#   - the pipeline saw the co-worker: per-frame precision ≥ 0.95, recall ≥ 0.7; the closest-distance error ≤ 0.1 m
#     on average; no command refused.
# Then once more with --supervisor: the supervisor gets the cell's SSM samples (SupervisedCell reads a
# cells::SsmSampleSource): a protective stop on the SSM input fault while the background is learned, then an
# "ssm stop (d … <= S …)" stop, and the robot resumes (k back above 0 after a stop).
#   bash ssm_cycle.sh <path/to/cellmate> <repo root> <workdir>
. "$(dirname "$0")/lib.sh"
lib_init ssm_cycle "$@"
run_scenario "$root/scenarios/ssm_campaign.yaml" "$work/run" --seed 1 --no-log --no-report
summary_check "$work/run" <<'PY'
note("stopped {m['time_stopped']:.2f} s, reduced {m['time_reduced']:.2f} s, moving {m['time_moving']:.2f} s, "
     "{m['cycles']:.0f} cycles; min d - S {m['min_d_minus_S']:.3f} m, {m['ssm_violations']:.0f} moments d < S; "
     "precision {m['detection_precision']:.3f}, recall {m['detection_recall']:.3f}, closest error "
     "{m['closest_error_mean']:.3f} m; thermal rejections {m['thermal_rejected_clusters']:.0f}, props as person "
     "{m['props_taken_as_person']:.0f} (unchecked: {m['props_unchecked_as_person']:.0f}); latency {m['latency_mean']:.3f} s")
expect(m["time_stopped"] > 0.5 and m["time_reduced"] > 0.5, "slowed and stopped for the co-worker")
expect(m["resumes"] >= 1 and m["time_moving"] > 3.0,
       "resumed: {m['resumes']:.0f} resumes, {m['cycles']:.0f} cycles, {m['time_moving']:.1f} s moving")
expect(m["ssm_violations"] == 0 and m["ssm_violation_steps"] == 0 and m["min_d_minus_S"] > 0,
       "no d < S while moving (min d - S {m['min_d_minus_S']:.3f} m)")
expect(m["props_taken_as_person"] == 0, "the mannequin and the warm case never passed the checks as a person")
expect(m["thermal_rejected_clusters"] > 0, "the thermal check refused clusters")
expect(m["detection_precision"] >= 0.95 and m["detection_recall"] >= 0.7,
       "the co-worker perceived: precision {m['detection_precision']:.3f}, recall {m['detection_recall']:.3f}")
expect(m["closest_error_mean"] <= 0.1, "closest-distance error {m['closest_error_mean']:.3f} m")
expect(o["refused_commands"] == 0, "no command refused")
PY
run_scenario "$root/scenarios/ssm_campaign.yaml" "$work/sup" --seed 1 --supervisor --no-log --no-report
summary_check "$work/sup" <<'PY'
se = [e["text"] for e in j.get("safety_events", [])]
note("supervisor: {m['supervisor_arm_stops']:.0f} stops, {m['supervisor_arm_time_stopped']:.1f} s stopped; "
     "first events: {se[:3]}")
expect(se and "protective stop: ssm input fault" in se[0], "stopped on the SSM input fault at the start")
expect(any("protective stop: ssm stop (d " in t for t in se), "an SSM stop (d <= S) from the cell's samples")
expect(m["resumes"] >= 1, "resumed behind the supervisor: {m['resumes']:.0f} resumes, {m['cycles']:.0f} cycles")
PY
lib_finish
