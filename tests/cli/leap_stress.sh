#!/usr/bin/env bash
# scripts/leap-stress.sh (the README's stress campaign) on one of its runs, both ways: the
# retrograde flight on the colon phantom resampled to 1 x 1 x 3 mm, which equals PRC with the
# default LEAP options and misses 2 first hits beside a hole at the image border without the
# hole-border probes (README Reliability; Leap.HoleBordersCatchSurfacesEnteringBesideHoles is
# the engine's own test of the case). The script must pass the first, fail the second (exit 1,
# the misses in its table), fail, saying so, when bench rejects its LEAP options, and exit 2
# when ONLY picks no run.
set -euo pipefail
CLI=${VCNAV_CLI:?VCNAV_CLI must point to vcnav-cli}
SRC=${VCNAV_SOURCE_DIR:?VCNAV_SOURCE_DIR must point to the source tree}
for tool in jq python3; do
    command -v "$tool" >/dev/null || { echo "leap_stress.sh: $tool is required (scripts/install-deps.sh installs it)"; exit 1; }
done
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
stress() { # LEAP_OPTS [ONLY]: the script's output into $TMP/log, its exit code returned
    VCNAV_CLI=$CLI ONLY=${2:-^colon113-retro$} LEAP_OPTS=$1 bash "$SRC/scripts/leap-stress.sh" "$TMP/out" >"$TMP/log" 2>&1
}
field() { awk -v col="$1" '$1 == "colon113-retro" { print $col }' "$TMP/log"; }

stress "" || { cat "$TMP/log"; fail "defaults: leap-stress.sh exited non-zero"; }
[ "$(field 2)" = 0 ] || { cat "$TMP/log"; fail "defaults: missed first hits $(field 2), want 0"; }
[ "$(field 3)" = 0 ] || { cat "$TMP/log"; fail "defaults: wrong-pixel fraction $(field 3), want 0"; }
grep -q "1 run(s), every one met the error goals" "$TMP/log" || fail "defaults: no verdict line"

rc=0
stress hole-borders=0 || rc=$?
[ "$rc" = 1 ] || { cat "$TMP/log"; fail "hole-borders=0: exit code $rc, want 1"; }
missed=$(field 2)
[ -n "$missed" ] && [ "$missed" -gt 0 ] || { cat "$TMP/log"; fail "hole-borders=0: missed first hits '$missed', want > 0"; }
grep -q "1 run(s), some missed the error goals" "$TMP/log" || fail "hole-borders=0: no verdict line"

rc=0
stress no-such-option=1 || rc=$?
[ "$rc" = 1 ] || { cat "$TMP/log"; fail "bad LEAP option: exit code $rc, want 1"; }
grep -q "colon113-retro: bench failed:" "$TMP/log" || { cat "$TMP/log"; fail "bad LEAP option: no 'bench failed' line"; }
rc=0
stress "" '^no-such-run$' || rc=$?
[ "$rc" = 2 ] && grep -q "no run's name matches" "$TMP/log" || { cat "$TMP/log"; fail "ONLY matching nothing: exit code $rc, want 2"; }
echo "leap_stress: ok (defaults 0 missed; hole-borders=0 $missed missed, exit 1; a bad option reported)"
