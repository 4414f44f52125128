#!/usr/bin/env python3
"""Tabulates scripts/ssm_campaign.sh's runs: per seed, per variant (adaptive S(t) / constant S), and the paired
difference adaptive − constant.

usage: ssm_campaign.py OUT N   (reads OUT/runs/{adaptive,constant}_<seed>/summary.json)
A run without a summary (crashed, killed) is listed as such.
"""
import json
import os
import sys

import campaign_tables as ct

out, runs = sys.argv[1], int(sys.argv[2])
VARIANTS = ["adaptive", "constant"]

COLS = [  # key (cell metric or derived), header, format
    ("min_d_minus_S", "min d − S while moving m", "{:.3f}"),
    ("ssm_violations", "moments d < S moving", "{:.0f}"),
    ("ssm_violation_steps", "steps d < S moving", "{:.0f}"),
    ("time_stopped", "time stopped s", "{:.2f}"),
    ("time_reduced", "time reduced s", "{:.2f}"),
    ("cycle_time", "cycle time s", "{:.2f}"),
    ("cycles", "cycles", "{:.0f}"),
    ("touches", "touches", "{:.0f}"),
    ("pfl_checks", "PFL contact samples", "{:.0f}"),
    ("pfl_violations", "PFL violations", "{:.0f}"),
    ("pfl_violations_robot_approaching", "of them robot approaching", "{:.0f}"),
    ("time_pushed_while_stopped", "pushed while stopped s", "{:.2f}"),
    ("detection_precision", "precision", "{:.3f}"),
    ("detection_recall", "recall", "{:.3f}"),
    ("closest_error_mean", "closest-distance error m", "{:.3f}"),
    ("closest_error_p99", "d_perc − d_true p99 m", "{:.2f}"),
    ("closest_error_p999", "d_perc − d_true p99.9 m", "{:.2f}"),
    ("latency_mean", "latency s", "{:.3f}"),
    ("latency_max", "latency max s", "{:.3f}"),
    ("perception_delay", "perception delay s", "{:.3f}"),
    ("min_true_distance", "min true d m", "{:.3f}"),
    ("thermal_rejected_clusters", "thermal rejections", "{:.0f}"),
    ("far_people_frames", "frames with a person > 1 m off", "{:.0f}"),
    ("props_taken_as_person", "props taken as a person", "{:.0f}"),
    ("props_unchecked_as_person", "props unchecked as a person", "{:.0f}"),
]


def record(m, seed):
    f = f"{out}/runs/{m}_{seed}/summary.json"
    if not os.path.exists(f):
        return {"variant": m, "seed": seed, "crashed": True}
    j = json.load(open(f))
    mt = {k: v["value"] for k, v in j["outcome"]["metrics"].items()}
    r = {"variant": m, "seed": seed, "crashed": False, "wall_s": j.get("wall_time_s"),
         "simulated_s": j.get("simulated_time_s"), "touches": j["outcome"].get("human_robot_contacts", 0)}
    for k, _, _ in COLS:
        if k in mt:
            r[k] = mt[k]
    # The runner's PFL check of the human-robot contacts (summary.json "pfl", cellmate/sim/pfl_contacts.hpp): absent
    # without a co-worker (then "—").
    pfl = j.get("pfl")
    if pfl is not None:
        r["pfl_checks"], r["pfl_violations"] = pfl.get("checks"), pfl.get("violations")
        r["pfl_violations_robot_approaching"] = (pfl.get("robot_approaching") or {}).get("violations")
        r["pfl_worst_region"] = pfl.get("worst_region")
    return r


per_run = {m: [record(m, s) for s in range(1, runs + 1)] for m in VARIANTS}
summary = ct.summarize(per_run, VARIANTS, COLS)
for m in VARIANTS:
    summary[m]["runs_with_violation"] = sum(1 for r in per_run[m] if not r["crashed"] and r.get("ssm_violations", 0) > 0)

lines = []
for m in VARIANTS:
    lines += ct.per_seed_table(f"### {m} S (seeds 1–{runs})", per_run[m], COLS)
lines += ct.totals_table(VARIANTS, summary, COLS, runs, [
    ("runs with a moment d < S while moving", [f"{summary[m]['runs_with_violation']} / {runs}" for m in VARIANTS])])
more, paired = ct.paired_table(VARIANTS[0], VARIANTS[1], per_run, COLS)
lines += more

ct.write(out, {"runs_per_variant": runs, "summary": summary, "paired_difference": paired, "per_run": per_run}, lines)
