#!/usr/bin/env bash
# Every test on a fresh machine: set up, build (Release and ASan+UBSan), run all tests under both,
# check formatting, install and build a consumer project against the installed package.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
bash scripts/setup.sh

echo "== format check (clang-format)"
files=$(git ls-files '*.cpp' '*.hpp' 2>/dev/null || find cellmate apps tests bench examples -name '*.[ch]pp')
clang-format --dry-run -Werror $files

echo "== release build and tests"
bash scripts/build.sh release
ctest --preset release

echo "== ASan + UBSan build and tests"
bash scripts/build.sh asan
ctest --preset asan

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

echo "== all checks passed"
