#!/usr/bin/env bash
# The measured rule behind LEAP's coherence fallback (LeapOptions::fallbackAngleDeg): LEAP with
# the fallback switched off against DFB on jerky versions of the phantoms' flights, the view
# turned by JERK degrees between consecutive frames. Where LEAP stops beating DFB (or starts to
# miss first hits), reprojection no longer pays and the frame should go to DFB.
#
#   scripts/fallback-rule.sh [OUT_DIR]   (default out/fallback-rule)
#   VCNAV_CLI=build/app/vcnav-cli PHANTOMS="colon pipe" JERKS="0 10 20 30 45 60 90" SIZE=256x256 FRAMES=0:60 THREADS=1
set -euo pipefail
cd "$(dirname "$0")/.."
CLI=${VCNAV_CLI:-build/app/vcnav-cli}
OUT=${1:-out/fallback-rule}
PHANTOMS=${PHANTOMS:-colon pipe}
JERKS=${JERKS:-0 10 20 30 45 60 90}
SIZE=${SIZE:-256x256}
FRAMES=${FRAMES:-0:60}
THREADS=${THREADS:-1}
mkdir -p "$OUT"
for ph in $PHANTOMS; do
  for j in $JERKS; do
    "$CLI" bench "phantom:$ph" --size "$SIZE" --threads "$THREADS" --frames "$FRAMES" --modes prc,dfb,leap \
      --jerk "$j" --leap fallback-deg=180,fallback-mm=1000000 --json "$OUT/$ph-jerk$j.json" >/dev/null
  done
done
{
  echo "| phantom | turn between frames (deg) | DFB ms | LEAP ms (no fallback) | DFB/LEAP | LEAP missed first hits | LEAP wrong px | load avg |"
  echo "|---|---|---|---|---|---|---|---|"
  for ph in $PHANTOMS; do
    for j in $JERKS; do
      jq -r --arg ph "$ph" --arg j "$j" '
        def f(x): if x == null then "-" else (x * 100 | round / 100 | tostring) end;
        .modes as $m |
        "| \($ph) | \($j) | \(f($m.dfb.median_ms)) | \(f($m.leap.median_ms)) | \(f($m.dfb.median_ms / $m.leap.median_ms)) | \($m.leap.missed_first_hits) | \($m.leap.wrong_pixel_fraction) | \(f(.load_average_1m.start)) |"
      ' "$OUT/$ph-jerk$j.json"
    done
  done
} | tee "$OUT/table.md"
