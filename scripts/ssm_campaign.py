#!/usr/bin/env python3
"""Tabulates scripts/ssm_campaign.sh's runs: per seed, per variant (adaptive S(t) / constant S), and the paired
difference adaptive − constant.

usage: ssm_campaign.py OUT N   (reads OUT/runs/{adaptive,constant}_<seed>/summary.json)
A run without a summary (crashed, killed) is listed as such.
"""
import json
import math
import os
import sys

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
    ("time_pushed_while_stopped", "pushed while stopped s", "{:.2f}"),
    ("detection_precision", "precision", "{:.3f}"),
    ("detection_recall", "recall", "{:.3f}"),
    ("closest_error_mean", "closest-distance error m", "{:.3f}"),
    ("closest_error_p99", "d_perc − d_true p99 m", "{:.2f}"),
    ("closest_error_p999", "d_perc − d_true p99.9 m", "{:.2f}"),
    ("latency_mean", "latency s", "{:.3f}"),
    ("latency_max", "latency max s", "{:.3f}"),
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
    return r


def stats(v):
    v = [x for x in v if x is not None and not (isinstance(x, float) and math.isnan(x))]
    if not v:
        return None
    n = len(v)
    mean = sum(v) / n
    sd = math.sqrt(sum((x - mean) ** 2 for x in v) / (n - 1)) if n > 1 else 0.0
    return {"n": n, "mean": mean, "sd": sd, "min": min(v), "max": max(v)}


def fmt(f, x):
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else f.format(x)


per_run = {m: [record(m, s) for s in range(1, runs + 1)] for m in VARIANTS}
summary = {m: {k: stats([r.get(k) for r in per_run[m] if not r["crashed"]]) for k, _, _ in COLS} for m in VARIANTS}
for m in VARIANTS:
    summary[m]["crashed"] = sum(r["crashed"] for r in per_run[m])
    summary[m]["runs_with_violation"] = sum(1 for r in per_run[m] if not r["crashed"] and r.get("ssm_violations", 0) > 0)

lines = []
for m in VARIANTS:
    lines += [f"### {m} S (seeds 1–{runs})", "",
              "| seed | " + " | ".join(h for _, h, _ in COLS) + " |",
              "| --- | " + " | ".join("---" for _ in COLS) + " |"]
    for r in per_run[m]:
        if r["crashed"]:
            lines.append(f"| {r['seed']} | " + " | ".join("—" for _ in COLS) + " |")
        else:
            lines.append(f"| {r['seed']} | " + " | ".join(fmt(f, r.get(k)) for k, _, f in COLS) + " |")
    lines.append("")

lines += ["### Totals: mean ± sd (min–max) over the seeds", "",
          "| metric | " + " | ".join(VARIANTS) + " |", "| --- | " + " | ".join("---" for _ in VARIANTS) + " |"]
for k, h, f in COLS:
    f = f.replace(".0f", ".1f")
    cells = []
    for m in VARIANTS:
        s = summary[m][k]
        cells.append("—" if s is None else f"{f.format(s['mean'])} ± {f.format(s['sd'])} ({f.format(s['min'])}–"
                     f"{f.format(s['max'])})" + ("" if s["n"] == runs else f", n = {s['n']}"))
    lines.append(f"| {h} | " + " | ".join(cells) + " |")
lines.append("| runs with a moment d < S while moving | " + " | ".join(
    f"{summary[m]['runs_with_violation']} / {runs}" for m in VARIANTS) + " |")
lines.append("| crashed runs | " + " | ".join(str(summary[m]["crashed"]) for m in VARIANTS) + " |")
lines.append("")

paired = {}
a, b = VARIANTS
lines += [f"### Paired difference {a} − {b} (same seed)", "",
          "| metric | mean ± sd | 95 % interval of the mean | seeds a > b / a < b / equal |", "| --- | --- | --- | --- |"]
for k, h, f in COLS:
    d = [ra[k] - rb[k] for ra, rb in zip(per_run[a], per_run[b])
         if not ra["crashed"] and not rb["crashed"] and ra.get(k) is not None and rb.get(k) is not None
         and not math.isnan(ra[k]) and not math.isnan(rb[k])]
    s = stats(d)
    if s is None:
        continue
    f = f.replace(".0f", ".1f")
    tq = {1: 12.71, 2: 4.30, 3: 3.18, 4: 2.78, 5: 2.57, 6: 2.45, 7: 2.36, 8: 2.31, 9: 2.26, 10: 2.23, 15: 2.13,
          20: 2.09, 25: 2.06, 30: 2.04}
    dof = s["n"] - 1
    q = tq.get(dof) or (tq[max(x for x in tq if x <= dof)] if 0 < dof < 30 else 1.96)
    half = q * s["sd"] / math.sqrt(s["n"]) if s["n"] > 1 else float("nan")
    paired[k] = dict(s, ci95=[s["mean"] - half, s["mean"] + half])
    gt, lt = sum(x > 0 for x in d), sum(x < 0 for x in d)
    lines.append(f"| {h} | {f.format(s['mean'])} ± {f.format(s['sd'])} | "
                 f"[{f.format(s['mean'] - half)}, {f.format(s['mean'] + half)}] | {gt} / {lt} / {len(d) - gt - lt} |")
lines.append("")

json.dump({"runs_per_variant": runs, "summary": summary, "paired_difference": paired, "per_run": per_run},
          open(f"{out}/campaign.json", "w"), indent=1)
open(f"{out}/campaign.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
