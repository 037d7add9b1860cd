#!/usr/bin/env bash
# The README's demo command: install dependencies, build, then fly through the built-in colon
# phantom. With a display the application opens with the autopilot flying (Space stops it, F1
# lists the keys). Without one ($DISPLAY unset) the same flight runs headless under xvfb-run and
# writes screenshots and the frame rate into $VCNAV_DEMO_OUT (default demo-out/).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
BUILD_DIR=${VCNAV_BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)"
CLI="$BUILD_DIR/app/vcnav-cli"
GUI="$BUILD_DIR/app/gui/vcnav"
OUT=${VCNAV_DEMO_OUT:-demo-out}
mkdir -p "$OUT"
"$CLI" phantom colon -o "$OUT/colon.mha"
"$CLI" info "$OUT/colon.mha"
echo "demo: phantom written to $OUT/colon.mha"

if [ ! -x "$GUI" ]; then
  echo "demo: the GUI was not built (VCNAV_BUILD_GUI=OFF?); done"
  exit 0
fi
if [ -n "${DISPLAY:-}" ]; then
  echo "demo: opening vcnav on the built-in colon phantom with the autopilot flying"
  echo "      (Space: start/stop, W/S/arrows: fly, drag: look, R: record, F1: keys and mouse)"
  exec "$GUI" --autopilot antegrade
fi

# Headless: the same flight under a virtual display. The first run preprocesses the phantom
# (cached on disk), the later ones open it from the cache. Each run prints its frame rate.
run() { xvfb-run -a -s "-screen 0 1600x1000x24" "$GUI" "$@"; }
for n in 30 120 240; do
  run --autopilot antegrade --frames "$n" --size 640x480 --overwrite --quit \
      --screenshot "$OUT/flight-$n.png" --window-screenshot "$OUT/window-$n.png" | tee "$OUT/flight-$n.txt"
done
# The same 240 frames with the slice and overview docks hidden. Under xvfb those views and Qt's
# OpenGL composition of the window are drawn by Mesa's software rasteriser on the same cores as
# the ray caster; this run shows what the ray caster gives alone in the application.
run --autopilot antegrade --frames 240 --size 640x480 --endo-only --overwrite --quit \
    --screenshot "$OUT/flight-240-endo-only.png" | tee "$OUT/flight-240-endo-only.txt"
echo "demo: screenshots in $OUT/flight-*.png (endoluminal view) and $OUT/window-*.png (whole window);"
echo "      frame rates in $OUT/flight-*.txt (flight-240-endo-only.txt: the docks hidden)"
