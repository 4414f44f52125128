#!/usr/bin/env bash
# The end-to-end scenario runs that CI does not run (ctest label campaign: the box-filling cell's slip, Fig. 10,
# moved box, snatched item, new layer, overload, set-aside, stiff and reorganize runs), on the Release build.
# CI keeps three per cell (label e2e); these stay runnable until unit tests of the cells' transitions replace them.
# Usage: scripts/campaign.sh [ctest args...]   (about 15 minutes on a 2-core machine)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh release
ctest --preset campaign "$@"
