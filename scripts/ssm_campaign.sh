#!/usr/bin/env bash
# ssm_campaign.sh — seed 001's SSM in a closed loop over seeds (issue 21 §5): scenarios/ssm_campaign.yaml (cell
# ssm_cycle, adaptive S(t) of eq. (2)) and the same scenario with `adaptive: false` (the constant S of eq. (1)), each
# run with seeds 1..N. A seed changes the sensor noise, the simulated detector's misses and false boxes, and the
# co-worker (timing, path points, walking speeds up to 1.6 m/s, pauses, reach targets: the scenario's randomize
# ranges). The robot sees people only through the detection pipeline (two depth cameras, one thermal camera).
# Not in CI (N = 50 takes ~10 min on one core).
#   scripts/ssm_campaign.sh N [--cellmate PATH] [--out DIR] [--jobs J] [--duration S] [--report-only]
# Writes DIR/campaign.md and DIR/campaign.json (per seed, per variant, and the paired difference adaptive − constant;
# each run's summary.json is under DIR/runs/). Per run, from the cell's metrics (cellmate/cells/ssm_cycle.hpp):
#   min(d − S) while the robot moves (d: the ground-truth avatar–robot distance), the moments (episodes) and steps with
#   d < S while it moves, time stopped / reduced, cycle time and cycles, the co-worker's touches (the runner's
#   human–robot contacts), the PFL contact samples and violations (the runner's ISO/TS 15066 Table A.2 check of those
#   contacts: summary.json "pfl", cellmate/sim/pfl_contacts.hpp), detection precision / recall per frame, the
#   closest-distance error, and the latency from the true k leaving 1 to the perceived k leaving 1.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cellmate="$root/build/release/cellmate"
out="$root/runs/ssm_campaign"
runs=""
jobs=1
duration=""
report_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --cellmate) cellmate=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --report-only) report_only=1; shift ;;
    -*) echo "ssm_campaign.sh: unknown argument '$1'" >&2; exit 2 ;;
    *) [ -z "$runs" ] || { echo "ssm_campaign.sh: one N only (got '$runs' and '$1')" >&2; exit 2; }
       runs=$1; shift ;;
  esac
done
[ -n "$runs" ] || { echo "usage: ssm_campaign.sh N [--jobs J] [--out DIR] [--duration S] [--report-only]" >&2; exit 2; }
case "$runs$duration$jobs" in *[!0-9.]*) echo "ssm_campaign.sh: N, --jobs and --duration take numbers" >&2; exit 2 ;; esac
[ -x "$cellmate" ] || { echo "ssm_campaign.sh: no cellmate executable at $cellmate" >&2; exit 2; }
mkdir -p "$out/runs"
# The constant-S twin: the same file but `adaptive: false` (one source of truth for everything else).
sed 's/^  adaptive: true$/  adaptive: false/' "$root/scenarios/ssm_campaign.yaml" > "$out/ssm_campaign_constant.yaml"
grep -q '^  adaptive: false$' "$out/ssm_campaign_constant.yaml" ||
  { echo "ssm_campaign.sh: scenarios/ssm_campaign.yaml has no 'adaptive: true' line to turn off" >&2; exit 2; }
cp "$root/scenarios/ssm_campaign.yaml" "$out/ssm_campaign_adaptive.yaml"
jobs_file="$out/jobs.txt"
: > "$jobs_file"
for seed in $(seq 1 "$runs"); do
  for m in adaptive constant; do echo "$m $seed" >> "$jobs_file"; done
done
export cellmate out duration
if [ "$report_only" = 0 ]; then
  start=$(date +%s)
  xargs -P "$jobs" -L 1 bash -c '
    d="$out/runs/$0_$1"
    extra=(); [ -z "$duration" ] || extra=(--duration "$duration")
    "$cellmate" run "$out/ssm_campaign_$0.yaml" --seed "$1" "${extra[@]}" --out "$d" --quiet --no-log \
      --no-report > "$d.log" 2>&1 || echo "run $0 $1 failed (see $d.log)" >&2' < "$jobs_file"
  echo "ssm_campaign.sh: $(wc -l < "$jobs_file") runs in $(( $(date +%s) - start )) s wall" >&2
fi
python3 "$root/scripts/ssm_campaign.py" "$out" "$runs"
