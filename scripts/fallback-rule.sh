#!/usr/bin/env bash
# The measured rule behind LEAP's coherence fallback (LeapOptions::fallbackAngleDeg): LEAP with
# the fallback switched off against DFB on jerky versions of the phantoms' flights, the view
# turned by JERK degrees between consecutive frames. Where LEAP stops beating DFB (or starts to
# miss first hits), reprojection no longer pays and the frame should go to DFB. Then the
# parallax rule (LeapOptions::fallbackClearance): the phantoms' paths flown with every STRIDE-th
# frame, LEAP with the rule off (fallback-clear=0) and at its default, against DFB.
#
#   scripts/fallback-rule.sh [OUT_DIR]   (default out/fallback-rule)
#   VCNAV_CLI=build/app/vcnav-cli PHANTOMS="colon pipe" JERKS="0 10 20 30 45 60 90" SIZE=256x256 FRAMES=0:60 THREADS=1
#   STRIDES="1 2 3 4 6" (the parallax part, THREADS2=2 threads; STRIDES= skips it)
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
      --jerk "$j" --leap fallback-deg=180,fallback-mm=1000000,fallback-clear=0 --json "$OUT/$ph-jerk$j.json" >/dev/null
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

STRIDES=${STRIDES-1 2 3 4 6}
THREADS2=${THREADS2:-2}
[ -n "$STRIDES" ] || exit 0
TOOLS=scripts/leap_stress_tools.py
for ph in $PHANTOMS; do
  [ -f "$OUT/$ph.mha" ] || "$CLI" phantom "$ph" -o "$OUT/$ph.mha" >/dev/null
  for st in $STRIDES; do
    python3 "$TOOLS" flight "$OUT/$ph.path.json" "$OUT/$ph-stride$st.path.json" --frames 0:240 --stride "$st"
    for fc in 0 default; do
      leap=()
      [ "$fc" = 0 ] && leap=(--leap fallback-clear=0)
      "$CLI" bench "$OUT/$ph.mha" --path "$OUT/$ph-stride$st.path.json" --size "$SIZE" --threads "$THREADS2" \
        --modes prc,dfb,leap "${leap[@]}" --json "$OUT/$ph-stride$st-clear-$fc.json" >/dev/null
    done
  done
done
{
  echo "| phantom | every n-th frame | mm per frame | LEAP/DFB time, rule off -> default | missed first hits, off -> default | fallback frames (default) |"
  echo "|---|---|---|---|---|---|"
  for ph in $PHANTOMS; do
    for st in $STRIDES; do
      mm=$(python3 "$TOOLS" mm-per-frame "$OUT/$ph-stride$st.path.json")
      jq -rs --arg ph "$ph" --arg st "$st" --arg mm "$mm" '
        def r(x): (x * 100 | round / 100 | tostring);
        "| \($ph) | \($st) | \($mm) | \(r(.[0].modes.leap.median_ms / .[0].modes.dfb.median_ms)) -> \(r(.[1].modes.leap.median_ms / .[1].modes.dfb.median_ms)) | \(.[0].modes.leap.missed_first_hits) -> \(.[1].modes.leap.missed_first_hits) | \(.[1].modes.leap.fallback_frames) of \(.[1].modes.leap.frames) |"
      ' "$OUT/$ph-stride$st-clear-0.json" "$OUT/$ph-stride$st-clear-default.json"
    done
  done
} | tee "$OUT/parallax.md"
