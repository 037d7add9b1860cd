#!/usr/bin/env bash
# LEAP on a real CT with jerky flights: the chest CT in ../shared/data (an air-filled tube, the
# trachea and bronchi, 0.76 x 0.76 mm pixels, anisotropic slices) flown by the autopilot, then
# benchmarked with the view turned by 15 and 20 degrees between frames (below the coherence
# fallback's 20: LEAP renders these frames). With the default options and with the hole check
# on, LEAP must equal PRC: no missed first hit, no wrong pixel. The hole check as the paper has
# it (the rejected cell dropped, its pixels left to farther cells) missed 37 and 55 first hits
# on frame 2 of these runs; renderer_leap.cpp casts a rejected cell's pixels from the volume
# entry instead. Then the chest flight played backwards (objects entering the view: the
# new-object detection), and the abdomen CT (3 mm voxels) flown retrograde, 30 frames at 15
# degrees.
# Skips (exit 0, saying why) when the data is absent.
set -euo pipefail
CLI=${VCNAV_CLI:?VCNAV_CLI must point to vcnav-cli}
command -v jq >/dev/null || { echo "leap_real_ct.sh: jq is required (scripts/install-deps.sh installs it)"; exit 1; }
CHEST=${VCNAV_SHARED_DATA:-}/chest-ct-lungfcp
if [ -z "${VCNAV_SHARED_DATA:-}" ] || [ ! -d "$CHEST" ]; then
    echo "skip: $CHEST absent (the real CT lives beside the project, in ../shared/data)"
    exit 0
fi
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$CLI" fly "$CHEST" -o "$TMP/path.json" --speed 40 --fps 15 >"$TMP/fly.txt" || fail "fly: $(tail -1 "$TMP/fly.txt")"
frames=$(jq '.frames | length' "$TMP/path.json")
[ "$frames" -ge 8 ] || fail "the flight has only $frames frames"

VOL=$CHEST PATHFILE=$TMP/path.json FRAMES=0:8
# The first frame and turns beyond the fallback's 20 degrees (the autopilot's own turn adds to
# the jerk) go to DFB; LEAP must render most of the others (MAXFELL, 4 by default).
source "$(dirname "$0")/lib/leap_check.sh"
# Under the sanitizers (VCNAV_SANITIZED, tests/CMakeLists.txt) one run per volume and flight:
# the other options' runs take the same code paths on the same data, three minutes more there,
# and the Release stage runs them all.
variants() { [ -z "${VCNAV_SANITIZED:-}" ]; }
variants || echo "note: sanitizer build: one option set per flight (the Release stage runs every one)"
leap_check 15 hole-check=0
if variants; then
    leap_check 20 hole-check=0
    leap_check 15 hole-check=1
    leap_check 20 hole-check=1
    leap_check 15 mesh=1
fi

# The paper's sec. 6 case on real data: the same flight played backwards (the camera backs
# down the airway looking forward, so walls and branches enter the view from behind and from
# the sides). Frames 30-49 are where they do: with the detection off LEAP misses first hits
# there (measured: 148 to 2694 per frame on frames 34-57), with the defaults it must miss none.
jq '.frames as $f | .frames = [range(0; $f | length) as $i | ($f[($f | length) - 1 - $i] | .t = $f[$i].t)]' \
    "$TMP/path.json" >"$TMP/backwards.json"
PATHFILE=$TMP/backwards.json FRAMES=30:50
leap_check 0 new-objects=1
json="$TMP/bench-0-new-objects=0.json"
"$CLI" bench "$CHEST" --path "$PATHFILE" --size 256x256 --threads 2 --modes prc,leap --frames "$FRAMES" \
    --leap new-objects=0 --json "$json" >"$TMP/bench.txt" || fail "bench --leap new-objects=0: $(tail -1 "$TMP/bench.txt")"
missed=$(jq '.modes.leap.missed_first_hits' "$json")
echo "backwards, --leap new-objects=0: missed first hits $missed (the detection is what keeps them at 0)"
[ "$missed" -gt 0 ] || fail "backwards without new-object detection missed nothing: the case no longer tests the detection"
PATHFILE=$TMP/path.json FRAMES=0:8

# Other anatomy and spacing: the abdomen CT (3 mm voxels, six steps each, bowel gas), flown
# retrograde, 30 frames with 15 degree turns; also with the sub-cell depth on, which only
# acts on voxels of two steps or more.
ABDOMEN=$VCNAV_SHARED_DATA/abdomen-ct-totalseg/example_ct.nii.gz
if [ -f "$ABDOMEN" ]; then
    "$CLI" fly "$ABDOMEN" -o "$TMP/abdomen.json" --direction retrograde --speed 40 --fps 15 --continue-segments \
        >"$TMP/fly.txt" || fail "fly (abdomen): $(tail -1 "$TMP/fly.txt")"
    VOL=$ABDOMEN PATHFILE=$TMP/abdomen.json FRAMES=0:30
    leap_check 15 hole-check=0
    if variants; then
        leap_check 15 hole-check=1
        leap_check 15 sub-depth=1
        leap_check 15 mesh=1
    fi
    # The hit mesh's widening (README "The hit mesh"): frames 255-264 of the antegrade flight
    # hold a pixel that mesh-px=2 missed (frame 262, measured); the default (3) must miss none.
    variants || { echo "leap_real_ct: ok"; exit 0; }
    "$CLI" fly "$ABDOMEN" -o "$TMP/abdomen-ante.json" --speed 40 --fps 15 --continue-segments \
        >"$TMP/fly.txt" || fail "fly (abdomen, antegrade): $(tail -1 "$TMP/fly.txt")"
    PATHFILE=$TMP/abdomen-ante.json FRAMES=255:265
    leap_check 0 mesh=1
else
    echo "note: $ABDOMEN absent, the abdomen runs skipped"
fi
echo "leap_real_ct: ok"
