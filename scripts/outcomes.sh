#!/usr/bin/env bash
# scripts/outcomes.sh — every shipped scenario (or the ones named) run at its own seed, and one table of outcomes:
# the before/after check of a change that should keep the cells' behaviour (issue 18 §2).
#   bash scripts/outcomes.sh OUTDIR [scenarios/X.yaml …]     # runs, then prints OUTDIR/outcomes.md
#   bash scripts/outcomes.sh --table OUTDIR                    # the table of runs already in OUTDIR
#   bash scripts/outcomes.sh --diff BEFORE AFTER               # both tables and the rows that differ
# Uses build/release/cellmate (CELLMATE=… to override). Not part of CI: 14 runs take about 15 minutes.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cellmate=${CELLMATE:-$root/build/release/cellmate}

table() {
  python3 - "$1" <<'PY'
import json, os, sys
d = sys.argv[1]
rows = []
def hr(v):
    return "–" if v is None else f"{v:.3f}"
for name in sorted(os.listdir(d)):
    f = os.path.join(d, name, "summary.json")
    if not os.path.isfile(f):
        continue
    j = json.load(open(f))
    o = j["outcome"]
    m = {k.split(".", 1)[-1]: v["value"] for k, v in o.get("metrics", {}).items()}
    def g(*keys):
        for k in keys:
            if k in m:
                v = m[k]
                return f"{v:.3f}" if isinstance(v, float) and not v.is_integer() else f"{v:g}"
        return "–"
    placed = g("items_placed_by_robot", "placed")
    failed = g("placements_failed", "plan_failures")
    pauses = g("pauses", "operator_stops")
    sep = g("min_separation_tracked", "min_arm_operator_distance", "min_separation")
    rows.append([name, str(o["completed"]).lower(), o.get("failure") or "", o["final_task_state"], placed, failed,
                 pauses, sep, hr(o.get("min_human_robot_distance_m")),
                 str(o.get("human_robot_contacts", 0)), str(len(j.get("events", [])))])
head = ["scenario", "completed", "failure", "end state", "placed", "failed", "pauses/stops", "min separation (m)",
        "min human–robot (m)", "contacts", "events"]
print("| " + " | ".join(head) + " |")
print("|" + "---|" * len(head))
for r in rows:
    print("| " + " | ".join(r) + " |")
PY
}

if [ "${1:-}" = "--table" ]; then table "$2"; exit 0; fi
if [ "${1:-}" = "--diff" ]; then
  table "$2" >/tmp/outcomes_before.md
  table "$3" >/tmp/outcomes_after.md
  echo "## before ($2)"; cat /tmp/outcomes_before.md
  echo "## after ($3)"; cat /tmp/outcomes_after.md
  echo "## rows that differ"
  diff /tmp/outcomes_before.md /tmp/outcomes_after.md && echo "(none)"
  exit 0
fi

out=${1:?usage: outcomes.sh OUTDIR [scenario.yaml …]}
shift
mkdir -p "$out"
if [ $# -eq 0 ]; then set -- "$root"/scenarios/*.yaml; fi
for s in "$@"; do
  name=$(basename "$s" .yaml)
  start=$(date +%s)
  if "$cellmate" run "$s" --out "$out/$name" --quiet --no-report --no-log; then rc=0; else rc=$?; fi
  echo "$name: exit $rc, $(($(date +%s) - start)) s" >&2
done
table "$out" | tee "$out/outcomes.md"
