#!/usr/bin/env bash
# run.sh — the report.browser test: a short demo run with cellmate, its report.html opened in headless Chromium.
#   bash run.sh <path/to/cellmate> <scenario.yaml> <workdir> [<box_filling.yaml> [<rzeppa.yaml>]]
# With the box_filling scenario, also a run long enough for its first placing iteration (the overlay comes at
# about 10 s), its page remade with --compare against the first run: iteration panels and the comparison. With the
# rzeppa scenario, a 2 s run whose page has the cell's "xy" figures (seed 004 Fig. 6) and safety marks.
# playwright-core is installed with `npm ci` (package-lock.json) into <workdir>, never into the source tree; the
# browser is Debian's chromium (scripts/setup.sh installs it), never one playwright downloads.
set -euo pipefail
cellmate=$1
scenario=$2
work=$3
box_scenario=${4:-}
xy_scenario=${5:-}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)

for tool in node npm; do
  command -v "$tool" >/dev/null 2>&1 || { echo "report.browser: FAIL: '$tool' not on PATH" >&2; exit 1; }
done
[ -x /usr/bin/chromium ] || [ -n "${CHROMIUM:-}" ] || { echo "report.browser: FAIL: /usr/bin/chromium missing (scripts/setup.sh installs it)" >&2; exit 1; }

mkdir -p "$work"
if [ ! -d "$work/node_modules" ] || ! cmp -s "$here/package-lock.json" "$work/package-lock.json"; then
  cp "$here/package.json" "$here/package-lock.json" "$work/"
  rm -rf "$work/node_modules"
  (cd "$work" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error)
fi
cp "$here/check_report.mjs" "$work/"

rm -rf "$work/run"
"$cellmate" run "$scenario" --out "$work/run" --duration 4 --quiet
[ -s "$work/run/report.html" ] || { echo "report.browser: FAIL: cellmate run wrote no report.html" >&2; exit 1; }
node "$work/check_report.mjs" "$work/run/report.html" "$work/report_screenshot.png" 5

# `cellmate report DIR` remakes the page from the log alone: same checks on the remade page.
mv "$work/run/report.html" "$work/run/report_from_run.html"
"$cellmate" report "$work/run" >/dev/null
node "$work/check_report.mjs" "$work/run/report.html" "$work/report_screenshot_remade.png" 5

if [ -n "$box_scenario" ]; then
  rm -rf "$work/box"
  "$cellmate" run "$box_scenario" --out "$work/box" --duration 11 --quiet --no-report
  "$cellmate" report "$work/box" --compare "$work/run" >/dev/null
  node "$work/check_report.mjs" "$work/box/report.html" "$work/report_screenshot_box.png" 3 iterations,comparison
fi

if [ -n "$xy_scenario" ]; then
  rm -rf "$work/xy"
  # 2 s of a 140 s assembly: the run reports the cell could not do its job (exit 3) and still writes its report.
  rc=0
  "$cellmate" run "$xy_scenario" --out "$work/xy" --duration 2 --quiet 2>/dev/null || rc=$?
  [ "$rc" -eq 0 ] || [ "$rc" -eq 3 ] || { echo "report.browser: FAIL: cellmate run $xy_scenario exited $rc" >&2; exit 1; }
  node "$work/check_report.mjs" "$work/xy/report.html" "$work/report_screenshot_xy.png" 3 xy
fi
