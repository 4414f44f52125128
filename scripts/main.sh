#!/usr/bin/env bash
# The main job on a fresh machine: set up, build, run the simulated cell.
# Until the box-filling cell exists (issue 5) it runs the demo cell of scenarios/demo.yaml.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh release cellmate
bin=build/release/cellmate
echo
echo "\$ cellmate check scenarios/demo.yaml"
"$bin" check scenarios/demo.yaml
echo
echo "\$ cellmate run scenarios/demo.yaml --out runs/demo"
"$bin" run scenarios/demo.yaml --out runs/demo
echo
echo "summary: runs/demo/summary.json"
echo "report:  runs/demo/report.html (open it in a browser; it needs no network)"
