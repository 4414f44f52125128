#!/usr/bin/env bash
# Builds and runs the README's "The API in one screen" program against an installed cellmate, so that the README
# cannot drift from the API. Usage: scripts/readme_api.sh PREFIX [BUILD_DIR]   (PREFIX: a `cmake --install` prefix)
# The section's ```cpp blocks, in order, are the program; it links the layers it includes.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
prefix="${1:?usage: scripts/readme_api.sh PREFIX [BUILD_DIR]}"
work="${2:-$(mktemp -d)}"
mkdir -p "$work/src"
awk '/^## The API in one screen/ { in_section = 1; next }
     /^## / { in_section = 0 }
     in_section && /^```cpp/ { in_code = 1; next }
     in_section && in_code && /^```/ { in_code = 0; next }
     in_section && in_code' "$root/README.md" >"$work/src/main.cpp"
if ! grep -q 'int main' "$work/src/main.cpp"; then
  echo "readme_api: no program in README.md's section 'The API in one screen'" >&2
  exit 1
fi
cat >"$work/src/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.25)
project(cellmate_readme_api LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(cellmate 0.1 REQUIRED)
add_executable(readme_api main.cpp)
target_compile_options(readme_api PRIVATE -Wall -Wextra -Werror)
target_link_libraries(readme_api PRIVATE cellmate::robot cellmate::ik cellmate::control cellmate::planning)
CMAKE
cmake -S "$work/src" -B "$work/build" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/build" -j "$(nproc)" >/dev/null
"$work/build/readme_api"
