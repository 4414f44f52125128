#!/usr/bin/env bash
# Installs every Debian 12 package cellmate needs to build, test and run. Idempotent: installs only
# what is missing, with at most one `apt-get update`. Run as root (or with sudo available).
set -euo pipefail

PACKAGES=(
  # toolchain
  g++ cmake make python3 clang-format
  # fuzzing (libFuzzer)
  clang libclang-rt-14-dev
  # libraries (see ARCHITECTURE.md, Dependencies)
  libeigen3-dev liborocos-kdl-dev liburdfdom-dev libtinyxml2-dev
  libcli11-dev nlohmann-json3-dev libyaml-cpp-dev libmujoco-dev
  # episode-log chunk compression (MCAP "zstd" and "lz4" chunks)
  libzstd-dev liblz4-dev
  # mujocoConfig.cmake finds OpenGL (GL, GLX, OpenGL libraries and headers); a minimal Debian 12 has none of them
  libgl-dev libopengl-dev
  # vision: OpenCV with contrib (ArUco) and AprilTag (simulated-camera marker tests, perception)
  libopencv-dev libopencv-contrib-dev libapriltag-dev
  # planning: sampling-based planners and collision checking
  libompl-dev libfcl-dev
  # planning: nonlinear least squares of the taught-arc identification (seed 004 eq. (7))
  libceres-dev
  # safety: Mamdani inference of the SSM risk factor (seed 001 P03/P08)
  libfuzzylite-dev
  # the k-d tree peer of the closest-pair benchmark (bench/bench_safety.cpp; header-only)
  libnanoflann-dev
  # omplConfig.cmake links these by path; libompl-dev does not depend on their -dev packages (a fresh Debian 12
  # image without them fails at link time: "No rule to make target …/libboost_serialization.so")
  libboost-serialization-dev libboost-filesystem-dev libboost-system-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # report front end (npm packages bundled at build time) and its browser test (headless Chromium)
  nodejs chromium
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
# npm: part of NodeSource's nodejs package; Debian ships it separately (and it conflicts with NodeSource's).
if ! command -v npm >/dev/null 2>&1; then missing+=(npm); fi
# PyYAML: the scenario test scripts merge overlay scenarios with it (tests/cells/lib.sh). Debian's package serves
# Debian's python3 (/usr/bin/python3); a python3 of its own (pyenv, conda) needs PyYAML installed there.
if ! python3 -c 'import yaml' >/dev/null 2>&1; then missing+=(python3-yaml); fi

# The report's browser test (playwright-core) and the MCAP interop check (zlib.crc32) need Node.js 20 or newer;
# Debian 12's own nodejs is 18 (measured: both tests fail with it). Said here, once, instead of two test failures.
node_check() {
  local major
  major=$(node --version 2>/dev/null | sed -E 's/^v([0-9]+).*/\1/')
  if [ -n "$major" ] && [ "$major" -lt 20 ]; then
    echo "setup: warning: Node.js $(node --version) is older than 20; report.browser and io.mcap_interop need >= 20" >&2
  fi
}

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  node_check
  exit 0
fi

SUDO=""
if [ "$(id -u)" != 0 ]; then
  if command -v sudo >/dev/null; then SUDO=sudo; else
    echo "setup: missing packages (${missing[*]}) and not root; run as root" >&2
    exit 2
  fi
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# --force-unsafe-io: dpkg skips its fsync per unpacked file (as Debian's own image builds do); measured in
# docs/testing.md, Decisions.
$SUDO apt-get install -y -qq --no-install-recommends -o Dpkg::Options::=--force-unsafe-io "${missing[@]}"
node_check
