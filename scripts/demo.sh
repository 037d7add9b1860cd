#!/usr/bin/env bash
# The README's demo command: install dependencies, build, then the main job on the built-in
# colon phantom.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
BUILD_DIR=${VCNAV_BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)"
CLI="$BUILD_DIR/app/vcnav-cli"
OUT=${VCNAV_DEMO_OUT:-demo-out}
mkdir -p "$OUT"
"$CLI" phantom colon -o "$OUT/colon.mha"
"$CLI" info "$OUT/colon.mha"
echo "demo: phantom written to $OUT/colon.mha"
