#!/usr/bin/env python3
"""Tabulates scripts/box_filling_campaign.sh's runs: per seed, per controller, and the paired difference.

usage: box_filling_campaign.py OUT N SCENARIO...   (reads OUT/runs/<scenario>_<seed>/summary.json)
A run without a summary (crashed, killed) is listed as such and counts as not full.
"""
import json
import os
import sys

import campaign_tables as ct

out, runs, scenarios = sys.argv[1], int(sys.argv[2]), sys.argv[3:]

COLS = [  # key, header, format; the order of the per-seed table
    ("filled", "places filled", "{:.0f}"), ("places", "places in the box", "{:.0f}"),
    ("robot", "robot items", "{:.0f}"), ("coworker", "co-worker items", "{:.0f}"), ("lost", "lost", "{:.0f}"),
    ("failed", "failed placements", "{:.0f}"), ("retries", "retries (force aborts)", "{:.0f}"),
    ("pushed_mm", "neighbours pushed mm", "{:.1f}"), ("force", "peak contact force N", "{:.1f}"),
    ("full_at", "time to full s", "{:.1f}"), ("touches", "touches", "{:.0f}"),
    ("min_sep_cm", "min separation cm", "{:.1f}"), ("full", "box full", "{:.0f}"),
]


def record(m, seed):
    f = f"{out}/runs/{m}_{seed}/summary.json"
    if not os.path.exists(f):
        return {"scenario": m, "seed": seed, "crashed": True, "full": 0}
    j = json.load(open(f))
    mt = {k: v["value"] for k, v in j["outcome"]["metrics"].items()}
    items = j["items"]
    counts = items["counts"]
    in_box = sum(v for k, v in counts.items() if k.startswith("in_box"))
    kept = sum(v for k, v in counts.items() if k.startswith(("in_box", "on_conveyor", "held", "on:")))
    full = [e["t"] for e in j["events"] if e["source"] == "cell" and "no free subgrid" in e["text"]]
    places = mt.get("box_places")
    push = items.get("max_neighbour_push_m")
    return {
        "scenario": m, "seed": seed, "crashed": False,
        "filled": in_box, "places": places,
        "full": 1 if places and in_box >= places else 0,
        "robot": mt.get("items_placed_by_robot"), "coworker": items.get("in_box_from_coworker"),
        "lost": sum(counts.values()) - kept,
        "failed": mt.get("placements_failed"), "retries": mt.get("force_aborts"),
        "pushed_mm": None if push is None else 1000 * push,
        "force": mt.get("max_contact_force"), "full_at": full[0] if full else None,
        "touches": j["outcome"].get("human_robot_contacts", 0),
        "min_sep_cm": None if j["outcome"].get("min_human_robot_distance_m") is None
        else 100 * j["outcome"]["min_human_robot_distance_m"],
        "final_state": j["outcome"].get("final_task_state"), "wall_s": j.get("wall_time_s"),
    }


per_run = {m: [record(m, s) for s in range(1, runs + 1)] for m in scenarios}
summary = ct.summarize(per_run, scenarios, COLS)
for m in scenarios:
    summary[m]["full_share"] = sum(r["full"] for r in per_run[m]) / max(1, len(per_run[m]))

lines = []
for m in scenarios:
    lines += ct.per_seed_table(f"### {m} (seeds 1–{runs})", per_run[m], COLS,
                               ("final state", lambda r: r["final_state"], "no summary (crashed)"))
lines += ct.totals_table(scenarios, summary, COLS, runs, [
    ("runs with the box full", [f"{sum(r['full'] for r in per_run[m])} / {runs}" for m in scenarios])])
paired = {}
if len(scenarios) == 2:
    more, paired = ct.paired_table(scenarios[0], scenarios[1], per_run, COLS)
    lines += more

ct.write(out, {"runs_per_controller": runs, "summary": summary, "paired_difference": paired, "per_run": per_run},
         lines)
