#!/usr/bin/env bash
# The main job on a fresh machine: set up, build, run the simulated box-filling cell (seed 000) of
# scenarios/box_filling.yaml — a Panda fills a box with motor shells from a conveyor beside a co-worker who adds
# items and moves the box — and write its summary and report. About 4–8 minutes of simulation on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh release cellmate
bin=build/release/cellmate
echo
echo "\$ cellmate check scenarios/box_filling.yaml"
"$bin" check scenarios/box_filling.yaml
echo
echo "\$ cellmate run scenarios/box_filling.yaml --out runs/box_filling"
"$bin" run scenarios/box_filling.yaml --out runs/box_filling
echo
echo "summary: runs/box_filling/summary.json (items placed by the robot and the co-worker, fill ratio, forces, pauses)"
echo "report:  runs/box_filling/report.html (open it in a browser; it needs no network)"
echo "compare with the stiff controller (seed 000 Fig. 10):"
echo "  $bin run scenarios/box_filling_stiff.yaml --out runs/box_filling_stiff"
echo "  $bin compare runs/box_filling runs/box_filling_stiff"
