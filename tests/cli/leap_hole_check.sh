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
# Frame 58 is the first (DFB), frame 59 must be rendered by LEAP.
VOL=phantom:floating PATHFILE= FRAMES=58:60 MAXFELL=1
source "$(dirname "$0")/lib/leap_check.sh"
leap_check 10 hole-check=1
leap_check 10 hole-check=0
echo "leap_hole_check: ok"
