#!/usr/bin/env bash
# The README's test command: install dependencies, configure (Release), build with Ninja and
# run the whole CTest suite (GUI tests under xvfb-run when there is no display).
# Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh

BUILD_DIR=${VCNAV_BUILD_DIR:-build}
JOBS=${VCNAV_JOBS:-$(nproc)}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DVCNAV_BUILD_TESTS=ON
cmake --build "$BUILD_DIR" -j "$JOBS"

CTEST=(ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" "$@")
if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null 2>&1; then
  # One virtual display for the whole suite (GUI tests need it; others ignore it).
  xvfb-run -a -s "-screen 0 1600x1000x24" "${CTEST[@]}"
else
  "${CTEST[@]}"
fi
