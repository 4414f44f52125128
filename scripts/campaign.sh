#!/usr/bin/env bash
# The end-to-end scenario runs that CI does not run (ctest label campaign: the box-filling cell's slip, Fig. 10,
# moved box, snatched item, new layer, overload, set-aside, stiff and reorganize runs), on the Release build.
# CI keeps three per cell (label e2e); the transitions these runs exercise are unit tests in tests/cells (synthetic
# inputs), and this script runs the whole episodes (before a release, after a change to a cell).
# Usage: scripts/campaign.sh [ctest args...]   (the nine runs took 331 s at -j2 on a 2-core machine, after the build)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh release
ctest --preset campaign "$@"
