#!/usr/bin/env bash
# `cellmate params` and the declaration checks of `cellmate check`: the generated reference pages are current, bad
# cells and misconfigured scenarios are refused with exit 2 and file:line:column.
# Usage: params_test.sh <cellmate> <repo root>
set -uo pipefail
cellmate=$1
root=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fails=0
pass() { echo "ok: $1"; }
fail() { echo "FAIL: $1"; fails=$((fails + 1)); }

cells=$("$cellmate" params --json | python3 -c 'import json,sys; print(" ".join(c["cell"] for c in json.load(sys.stdin)))')
[ "$cells" = "box_filling occlusion_pick team_carry ssm_cycle rzeppa_assembly demo" ] && pass "params --json lists the cells" || fail "cells: $cells"
for c in $cells; do
  if "$cellmate" params "$c" --markdown | diff -u "$root/docs/params/$c.md" - > "$work/diff"; then
    pass "docs/params/$c.md is current"
  else
    fail "docs/params/$c.md is stale (run scripts/gen_docs.sh):"; head -20 "$work/diff"
  fi
  "$cellmate" params "$c" > "$work/text" && grep -q "parameters (under" "$work/text" && pass "params $c (text)" \
    || fail "params $c (text)"
done
if "$cellmate" params --scenario-reference | diff -u "$root/docs/scenario_reference.md" - > "$work/diff"; then
  pass "docs/scenario_reference.md is current"
else
  fail "docs/scenario_reference.md is stale (run scripts/gen_docs.sh):"; head -20 "$work/diff"
fi
"$cellmate" params demo --scenario-reference > /dev/null 2>&1; rc=$?
[ $rc -ne 0 ] && pass "--scenario-reference excludes CELL" || fail "params demo --scenario-reference exit $rc"
"$cellmate" params box_filing 2> "$work/err"; rc=$?
[ $rc -eq 2 ] && grep -q "unknown cell 'box_filing' (did you mean 'box_filling'?)" "$work/err" \
  && [ "$(wc -l < "$work/err")" -eq 1 ] && pass "unknown cell: exit 2, one line" || { fail "unknown cell (rc $rc)"; cat "$work/err"; }

# A mistyped parameter and a quoted number (the issue's example): both refused, each at its place.
sed -e 's/^  k_high: 1400/  k_hihg: 1400/' -e 's/^  k_low: 200 /  k_low: "50"/' "$root/scenarios/box_filling.yaml" \
  > "$work/typo.yaml"
"$cellmate" check "$work/typo.yaml" 2> "$work/err"; rc=$?
line=$(grep -n "k_hihg" "$work/typo.yaml" | cut -d: -f1)
[ $rc -eq 2 ] && grep -q "typo.yaml:$line:3: unknown parameter 'k_hihg' for cell box_filling (did you mean 'k_high'?)" \
  "$work/err" && grep -q "parameter 'k_low' must be a number" "$work/err" && pass "check: typo and type" \
  || { fail "check typo (rc $rc)"; cat "$work/err"; }
# A cell that is not implemented yet.
printf 'name: r\ncell: labor_fuselage\nduration: 5\n' > "$work/rz.yaml"
"$cellmate" check "$work/rz.yaml" 2> "$work/err"; rc=$?
[ $rc -eq 2 ] && grep -q "rz.yaml:2:7: cell 'labor_fuselage' has no implementation yet" "$work/err" \
  && pass "check: unimplemented cell" || { fail "unimplemented cell (rc $rc)"; cat "$work/err"; }
# A renamed camera with a dangling binding.
sed -e 's/id: top_depth/id: cam_depth/' -e 's/synced_with: top_depth/synced_with: cam_depth/' \
  "$root/scenarios/box_filling.yaml" > "$work/renamed.yaml"
"$cellmate" check "$work/renamed.yaml" 2> "$work/err"; rc=$?
[ $rc -eq 2 ] && grep -q "role 'box_depth' is bound to 'top_depth', which the scenario does not have (the one candidate: cam_depth)" \
  "$work/err" && pass "check: dangling binding" || { fail "dangling binding (rc $rc)"; cat "$work/err"; }
# Every shipped scenario passes.
for f in "$root"/scenarios/*.yaml; do
  "$cellmate" check "$f" > /dev/null 2> "$work/err" || { fail "check $(basename "$f")"; cat "$work/err"; }
done
pass "shipped scenarios checked"

echo "params_test: $fails failed"
[ $fails -eq 0 ]
