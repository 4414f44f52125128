#!/usr/bin/env bash
# box_filling_table.sh — seed 000 Fig. 10 over several seeds: scenarios/box_filling.yaml (adaptive impedance) and
# scenarios/box_filling_stiff.yaml (the same start, adaptation off), each run with seeds 1..N (sensor noise and the
# co-worker's timing vary with the seed), then one table of both.
#   scripts/box_filling_table.sh [--cellmate PATH] [--out DIR] [--runs N] [--jobs J] [--duration S] [--report-only]
# Writes DIR/table.md and DIR/table.json (mean, min and max per metric and controller, and one record per run under
# "per_run"; each run's summary.json is under DIR/runs/).
# Per run, from summary.json: shells placed by the robot, shells in the box (robot + co-worker, the simulator's
# item accounting), lost shells (anywhere but in the box, on the conveyor or held), fill ratio (grid: occupied
# cells over the box's; area: the shells' footprint over the box floor, ground truth), failed placements, contact
# and any-phase force peaks (10 ms low-pass), mean cycle, when Alg. 1 first found no free subgrid, whether the cell
# reached "done: box full", contacts with the co-worker.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cellmate="$root/build/release/cellmate"
out="$root/runs/box_filling_table"
runs=3
jobs=2
duration=240
report_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --cellmate) cellmate=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --report-only) report_only=1; shift ;;
    *) echo "box_filling_table.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -x "$cellmate" ] || { echo "box_filling_table.sh: no cellmate executable at $cellmate" >&2; exit 2; }
case "$runs$duration" in *[!0-9.]*) echo "box_filling_table.sh: --runs and --duration take numbers" >&2; exit 2 ;; esac
mkdir -p "$out/runs"
jobs_file="$out/jobs.txt"
: > "$jobs_file"
for m in box_filling box_filling_stiff; do
  for seed in $(seq 1 "$runs"); do echo "$m $seed" >> "$jobs_file"; done
done
export cellmate out duration root
if [ "$report_only" = 0 ]; then
  start=$(date +%s)
  xargs -P "$jobs" -L 1 bash -c '
    d="$out/runs/$0_$1"
    "$cellmate" run "$root/scenarios/$0.yaml" --seed "$1" --duration "$duration" --out "$d" --quiet --no-report \
      --image-every 0 > "$d.log" 2>&1 || echo "run $0 $1 failed (see $d.log)" >&2' < "$jobs_file"
  echo "box_filling_table.sh: $(wc -l < "$jobs_file") runs in $(( $(date +%s) - start )) s wall" >&2
fi
python3 - "$out" "$runs" <<'PY'
import json, os, sys
out, runs = sys.argv[1], int(sys.argv[2])
cols = [  # (key, header, format)
    ("robot", "shells placed by the robot", "{:.1f}"), ("in_box", "shells in the box", "{:.1f}"),
    ("lost", "lost shells", "{:.1f}"), ("fill_grid", "fill ratio (grid)", "{:.3f}"),
    ("fill_area", "fill ratio (area)", "{:.3f}"), ("failed", "failed placements", "{:.1f}"),
    ("force_contact", "contact force peak N", "{:.1f}"), ("force_any", "any-phase force peak N", "{:.0f}"),
    ("cycle", "mean cycle s", "{:.1f}"), ("full_at", "Alg. 1 full from s", "{:.1f}"),
    ("done", "done: box full", "{:.0%}"), ("contacts", "co-worker contacts", "{:.1f}"),
]
per_run, table = [], {}
for m in ("box_filling", "box_filling_stiff"):
    recs = []
    for seed in range(1, runs + 1):
        f = f"{out}/runs/{m}_{seed}/summary.json"
        if not os.path.exists(f):
            continue
        j = json.load(open(f))
        mt = {k: v["value"] for k, v in j["outcome"]["metrics"].items()}
        counts = j["items"]["counts"]
        in_box = sum(v for k, v in counts.items() if k.startswith("in_box"))
        kept = sum(v for k, v in counts.items() if k.startswith(("in_box", "on_conveyor", "held")))
        full = [e["t"] for e in j["events"] if e["source"] == "cell" and "no free subgrid" in e["text"]]
        r = {"scenario": m, "seed": seed, "robot": mt["items_placed_by_robot"], "in_box": in_box,
             "lost": sum(counts.values()) - kept, "fill_grid": mt["fill_ratio_grid"],
             "fill_area": sum(j["items"].get("fill_ratio_area", {}).values()), "failed": mt["placements_failed"],
             "force_contact": mt["max_contact_force"], "force_any": mt["max_force_any_phase"],
             "cycle": mt["cycle_time_mean"], "full_at": full[0] if full else None, "done": mt.get("box_full", 0),
             "contacts": j["outcome"].get("human_robot_contacts", 0), "wall_s": j.get("wall_time_s")}
        recs.append(r)
        per_run.append(r)
    row = {}
    for k, _, _ in cols:
        v = [r[k] for r in recs if r[k] is not None]
        row[k] = {"mean": sum(v) / len(v), "min": min(v), "max": max(v), "n": len(v)} if v else None
    table[m] = {"runs": len(recs), "metrics": row}
json.dump({"runs_per_controller": runs, "table": table, "per_run": per_run}, open(f"{out}/table.json", "w"), indent=1)
lines = ["| metric | " + " | ".join(f"{m} (n = {table[m]['runs']})" for m in table) + " |",
         "| --- | " + " | ".join("---" for _ in table) + " |"]
for k, h, fmt in cols:
    cells = []
    for m in table:
        c = table[m]["metrics"][k]
        cells.append("—" if c is None else f"{fmt.format(c['mean'])} ({fmt.format(c['min'])}–{fmt.format(c['max'])})"
                     + ("" if c["n"] == table[m]["runs"] else f", {c['n']} runs"))
    lines.append(f"| {h} | " + " | ".join(cells) + " |")
lines.append("")
lines.append("Mean (min–max) over seeds 1.." + str(runs) + "; per run in table.json.")
open(f"{out}/table.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
