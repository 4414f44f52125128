#!/usr/bin/env bash
# Regenerates the reference pages made from the code's own declarations (a test fails when they are stale):
#   docs/params/CELL.md          from `cellmate params CELL --markdown`
#   docs/scenario_reference.md   from `cellmate params --scenario-reference`
# Usage: scripts/gen_docs.sh [path/to/cellmate]   (default: build/release/cellmate)
set -euo pipefail
cd "$(dirname "$0")/.."
cellmate="${1:-build/release/cellmate}"
mkdir -p docs/params
for cell in $("$cellmate" params --json | python3 -c 'import json,sys; print(" ".join(c["cell"] for c in json.load(sys.stdin)))'); do
  "$cellmate" params "$cell" --markdown > "docs/params/$cell.md"
  echo "docs/params/$cell.md"
done
"$cellmate" params --scenario-reference > docs/scenario_reference.md
echo "docs/scenario_reference.md"
