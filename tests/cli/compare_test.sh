#!/usr/bin/env bash
# `cellmate compare` and `cellmate report --compare`: the outcome table of several runs (DIR/summary.json),
# printed, written as Markdown and JSON, and put in a report; bad input is one line `FILE: message`, exit 2.
#   bash compare_test.sh <path/to/cellmate> <scenarios/demo.yaml>
set -u
bin="$1"
scenario="$2"
fails=0
pass=0
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL $1"; fails=$((fails + 1)); }
# expect_bad NAME NEEDLE CMD...: exit 2, exactly one stderr line, containing NEEDLE, nothing like a crash.
expect_bad() {
  local name="$1" needle="$2"
  shift 2
  "$@" >/dev/null 2>"$work/err"
  local rc=$?
  local err
  err=$(cat "$work/err")
  if [ "$rc" = 2 ] && [ "$(wc -l <"$work/err")" = 1 ] && printf '%s' "$err" | grep -qF -- "$needle" &&
    ! printf '%s' "$err" | grep -qiE 'terminate|abort|segmentation|what\(\)'; then
    ok
  else
    bad "$name: exit $rc, stderr: $err (want exit 2, one line with '$needle')"
  fi
}

# A real (short) run, and a second summary written by hand as another run would leave it.
"$bin" run "$scenario" --duration 0.5 --seed 3 --quiet --out "$work/a" || bad "run"
mkdir -p "$work/b"
cat >"$work/b/summary.json" <<'JSON'
{"scenario": "stiff_variant", "seed": 3, "simulated_time_s": 0.5, "wall_time_s": 1.25,
 "outcome": {"completed": false, "metrics": {"placements_failed": {"value": 2, "unit": ""}},
             "min_human_robot_distance_m": 0.42, "refused_commands": 1},
 "safety_events": [], "items": {"counts": {"in_box:box": 1}}}
JSON

out=$("$bin" compare "$work/a" "$work/b" 2>"$work/err")
rc=$?
[ "$rc" = 0 ] && ok || bad "compare: exit $rc: $(cat "$work/err")"
printf '%s\n' "$out" | head -1 | grep -qE '^\| \| demo \| stiff_variant \|$' && ok || bad "compare header: $out"
printf '%s\n' "$out" | grep -qE '^\| placements_failed \| — \| 2 \|$' && ok || bad "compare missing metric as —: $out"
printf '%s\n' "$out" | grep -qE '^\| wall time \[s\] \| [0-9.]+ \| 1\.25 \|$' && ok || bad "compare wall time: $out"
printf '%s\n' "$out" | grep -qE '^\| completed \| yes \| no \|$' && ok || bad "compare completed: $out"
# Every metric of the real run is a row.
python3 - "$work/a/summary.json" "$out" <<'PY' && ok || bad "compare rows for every metric"
import json, sys
metrics = json.load(open(sys.argv[1]))["outcome"]["metrics"]
rows = [l.split("|")[1].strip().split(" [")[0] for l in sys.argv[2].splitlines()[2:]]
missing = [m for m in metrics if m not in rows]
assert metrics and not missing, missing
PY

"$bin" compare "$work/a" "$work/b" --out "$work/t.md" --json "$work/t.json" >"$work/stdout" || bad "compare --out"
[ -s "$work/t.md" ] && [ ! -s "$work/stdout" ] && cmp -s "$work/t.md" <(printf '%s\n' "$out") && ok || bad "compare --out file"
python3 - "$work/t.json" <<'PY' && ok || bad "compare --json"
import json, sys
j = json.load(open(sys.argv[1]))
assert [r["label"] for r in j["runs"]] == ["demo", "stiff_variant"], j["runs"]
row = {r["name"]: r for r in j["rows"]}
assert row["placements_failed"]["values"] == [None, 2], row["placements_failed"]
assert row["refused commands"]["values"][1] == 1
PY

# `cellmate report DIR --compare OTHER`: the same table in DIR's page.
"$bin" report "$work/a" --compare "$work/b" >/dev/null 2>"$work/err" || bad "report --compare: $(cat "$work/err")"
python3 - "$work/a/report.html" <<'PY' && ok || bad "report --compare section"
import json, sys
page = open(sys.argv[1], encoding="utf-8").read()
tag = '<script id="cellmate-data" type="application/json">'
a = page.index(tag) + len(tag)
d = json.loads(page[a:page.index("</script>", a)])
assert [r["label"] for r in d["comparison"]["runs"]] == ["demo", "stiff_variant"], d["comparison"]
assert 'id="comparison-section"' in page
PY

# Bad input.
printf '{\n  "outcome": {,\n}\n' >"$work/broken.json"
printf '[1, 2]\n' >"$work/array.json"
expect_bad compare-missing-dir "$work/none: no such run directory" "$bin" compare "$work/a" "$work/none"
mkdir -p "$work/empty"
expect_bad compare-no-summary "$work/empty/summary.json: no such file" "$bin" compare "$work/a" "$work/empty"
expect_bad compare-syntax "$work/broken.json:2:15: " "$bin" compare "$work/a" "$work/broken.json"
expect_bad compare-not-summary "$work/array.json: not a cellmate run summary" "$bin" compare "$work/a" "$work/array.json"
expect_bad compare-one-dir "At least 2 required" "$bin" compare "$work/a"
expect_bad report-compare-missing "$work/none: no such run directory" "$bin" report "$work/a" --compare "$work/none"
expect_bad report-compare-syntax "$work/broken.json:2:15: " "$bin" report "$work/a" --compare "$work/broken.json"

echo "cli.compare: $pass passed, $fails failed"
[ "$fails" = 0 ]
