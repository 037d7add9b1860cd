#!/usr/bin/env bash
# The artificial-hole check (paper sec. 3.3, `--leap hole-check=1`) without ../shared: on the
# floating-objects phantom with 10 degree turns between frames, frame 59 has cell pairs whose
# order flips. The paper drops the farther cell of such a pair; its pixels stayed covered by
# farther cells' footprints and started behind the surface: 82 missed first hits on that
# frame (wrong-pixel fraction 9.2e-4), measured with a temporary switch to the paper's version
# at commit 4cae38a. vcnav casts a rejected cell's footprint from the volume entry instead
# (renderer_leap.cpp), which must miss nothing. The chest CT's case is tests/cli/leap_real_ct.sh.
set -euo pipefail
CLI=${VCNAV_CLI:?VCNAV_CLI must point to vcnav-cli}
command -v jq >/dev/null || { echo "leap_hole_check.sh: jq is required (scripts/install-deps.sh installs it)"; exit 1; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
for hc in 1 0; do
    "$CLI" bench phantom:floating --size 256x256 --threads 2 --modes prc,leap --frames 58:60 --jerk 10 \
        --leap hole-check=$hc --json "$TMP/b.json" >"$TMP/out.txt" || fail "bench: $(tail -1 "$TMP/out.txt")"
    missed=$(jq '.modes.leap.missed_first_hits' "$TMP/b.json")
    wrong=$(jq '.modes.leap.wrong_pixel_fraction' "$TMP/b.json")
    fell=$(jq '.modes.leap.fallback_frames' "$TMP/b.json")
    echo "hole-check=$hc: missed first hits $missed, wrong-pixel fraction $wrong, fallback frames $fell"
    [ "$fell" -eq 1 ] || fail "frame 59 must be rendered by LEAP (fallback frames $fell)"
    [ "$missed" -eq 0 ] || fail "hole-check=$hc: $missed missed first hits"
    [ "$(jq '.modes.leap.wrong_pixel_fraction == 0' "$TMP/b.json")" = true ] || fail "hole-check=$hc: wrong-pixel fraction $wrong"
done
echo "leap_hole_check: ok"
