#!/usr/bin/env bash
# Every test on a fresh machine: set up, build (Release and ASan+UBSan), run all tests under both,
# check formatting, install and build a consumer project against the installed package.
# Release runs every test; ASan+UBSan runs the unit, sim, fuzz and cli labels (tests/CMakeLists.txt lists them).
# At the end it prints how long each stage took.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

# Stage clock: `stage NAME` ends the running stage and starts NAME; the table is printed on exit, also on failure.
stage_names=()
stage_secs=()
stage_now=""
stage_t0=$SECONDS
test_t0=$SECONDS
stage() {
  if [ -n "$stage_now" ]; then
    stage_names+=("$stage_now")
    stage_secs+=($((SECONDS - stage_t0)))
  fi
  stage_now="${1:-}"
  stage_t0=$SECONDS
}
stage_report() {
  local rc=$? i
  stage
  echo "== stage times (test.sh, exit $rc)"
  for i in "${!stage_names[@]}"; do
    printf '  %-22s %4d:%02d\n' "${stage_names[$i]}" $((stage_secs[i] / 60)) $((stage_secs[i] % 60))
  done
  local total=$((SECONDS - test_t0))
  printf '  %-22s %4d:%02d\n' total $((total / 60)) $((total % 60))
}
trap stage_report EXIT

# One npm cache for every front-end step (the report bundle in both build trees, the browser and MCAP interop
# tests); --prefer-offline makes a second `npm ci` of the same lock file a copy from it, not a download.
export npm_config_cache="${npm_config_cache:-$HOME/.npm}"
export npm_config_prefer_offline=true

stage setup
bash scripts/setup.sh

stage "format check"
echo "== format check (clang-format)"
files=$(git ls-files '*.cpp' '*.hpp' 2>/dev/null || find cellmate apps tests bench examples -name '*.[ch]pp')
clang-format --dry-run -Werror $files

echo "== release build and tests"
stage "release build"
bash scripts/build.sh release
stage "release tests"
ctest --preset release

echo "== ASan + UBSan build and tests (labels unit, sim, fuzz, cli)"
stage "asan build"
bash scripts/build.sh asan
stage "asan tests"
ctest --preset asan

stage "install and consumer"
echo "== install and consumer project"
prefix=$(mktemp -d)
cmake --install build/release --prefix "$prefix" >/dev/null
# The package exports a library for every installed header directory, and no build-only target.
exported=$(find "$prefix" -name cellmateTargets.cmake)
for dir in "$prefix"/include/cellmate/*/; do
  layer=$(basename "$dir")
  if compgen -G "$dir*.hpp" >/dev/null && ! grep -q "add_library(cellmate::$layer " "$exported"; then
    echo "install: headers of cellmate/$layer are installed but cellmate::$layer is not exported" >&2
    exit 1
  fi
done
if grep -q cellmate_warnings "$exported"; then
  echo "install: the build-only target cellmate_warnings leaks into $exported" >&2
  exit 1
fi
consumer=$(mktemp -d)
cmake -S examples/consumer -B "$consumer" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$consumer" -j "$(nproc)" >/dev/null
"$consumer/consumer"
# The README's "API in one screen" program, extracted from README.md, built and run against the same package.
bash scripts/readme_api.sh "$prefix" "$consumer/readme_api"
"$prefix/bin/cellmate" --version
rm -rf "$prefix" "$consumer"

stage
echo "== all checks passed"
