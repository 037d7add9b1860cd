#!/usr/bin/env bash
# vcnav-cli fly: argument errors (exit 2, one line), and the colon phantom (scaled down) flown
# end to end in both directions: the report's lines, a path file with frames at 1/fps, written
# atomically (no temporary file left). The clearance of every frame is checked independently in
# tests/camera/test_cli_fly.cpp (CliFly.ColonPhantomEndToEndBothWays).
set -euo pipefail
CLI=${VCNAV_CLI:?VCNAV_CLI must point to vcnav-cli}
command -v jq >/dev/null || { echo "fly.sh: jq is required (scripts/install-deps.sh installs it)"; exit 1; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

expect_usage_error() {
    local rc=0
    "$CLI" fly "$@" >"$TMP/out" 2>"$TMP/err" || rc=$?
    [ "$rc" -eq 2 ] || fail "fly $* exited $rc, expected 2"
    [ "$(wc -l <"$TMP/err")" -eq 1 ] || fail "fly $* printed more than one error line: $(cat "$TMP/err")"
}

grep -q -- "--continue-segments" <<<"$("$CLI" fly --help)" || fail "--help does not list the options"
expect_usage_error
expect_usage_error phantom:colon:scale=0.3
expect_usage_error phantom:colon:scale=0.3 -o "$TMP/p.json" --direction up
expect_usage_error phantom:colon:scale=0.3 -o "$TMP/p.json" --speed 0
expect_usage_error phantom:colon:scale=0.3 -o "$TMP/p.json" --speed 1e6
expect_usage_error phantom:colon:scale=0.3 -o "$TMP/p.json" --fps -2
expect_usage_error "$TMP/does-not-exist.mha" -o "$TMP/p.json"
[ ! -e "$TMP/p.json" ] || fail "a failed run wrote a path"

for dir in antegrade retrograde; do
    out="$TMP/$dir.json"
    "$CLI" fly phantom:colon:scale=0.4 -o "$out" --direction "$dir" --speed 60 --fps 10 >"$TMP/log"
    grep -q "^flew [0-9.]* mm" "$TMP/log" || fail "$dir: no length flown: $(cat "$TMP/log")"
    grep -q "^minimum clearance .* voxel widths" "$TMP/log" || fail "$dir: no clearance line"
    grep -q "^arrived at the" "$TMP/log" || fail "$dir: did not fly end to end: $(cat "$TMP/log")"
    [ "$(jq -r .format "$out")" = vcnav-path ] || fail "$dir: not a path file"
    n=$(jq '.frames | length' "$out")
    [ "$n" -gt 20 ] || fail "$dir: only $n frames"
    # Frames at 1/fps.
    jq -e '[.frames | to_entries[] | (.value.t - .key / 10) | fabs] | max < 1e-6' "$out" >/dev/null ||
        fail "$dir: frame times are not k / fps"
    # Voxel widths reported >= 2.
    vw=$(sed -n 's/^minimum clearance .* = \([0-9.]*\) voxel widths.*/\1/p' "$TMP/log")
    awk -v v="$vw" 'BEGIN { exit !(v >= 2.0) }' || fail "$dir: minimum clearance $vw voxel widths"
done
ls -A "$TMP" | grep -v -E '^(antegrade|retrograde)\.json$|^(out|err|log)$' && fail "temporary files left behind"

# A full disk in the middle of the flight: the copies written while flying go to PATH.json.partial,
# so an earlier PATH.json is kept; exit 2 with one line that says where the copy is.
. "$(dirname "$0")/lib/full_disk.sh"
echo '{"format": "vcnav-path", "earlier": true}' >"$TMP/f.json"
cp "$TMP/f.json" "$TMP/f.before"
frame_bytes=$(( $(stat -c %s "$TMP/antegrade.json") / $(jq '.frames | length' "$TMP/antegrade.json") ))
kib=$(( frame_bytes * 30 / 1024 )) # room for about 3 s of the 10 frames per second, not for the flight
rc=0
full_disk "$kib" "$CLI" fly phantom:colon:scale=0.4 -o "$TMP/f.json" --speed 60 --fps 10 >"$TMP/out" 2>"$TMP/err" || rc=$?
[ "$rc" -eq 2 ] || fail "fly on a full disk: exit $rc -- $(head -c 300 "$TMP/err")"
[ "$(wc -l <"$TMP/err")" -eq 1 ] || fail "fly on a full disk: more than one line: $(cat "$TMP/err")"
cmp -s "$TMP/f.json" "$TMP/f.before" || fail "a failed flight replaced the earlier f.json"
grep -q "the last recovery copy of the flight is in $TMP/f.json.partial" "$TMP/err" || fail "no recovery copy named: $(cat "$TMP/err")"
n=$(jq '.frames | length' "$TMP/f.json.partial")
[ "$n" -ge 10 ] || fail "the recovery copy holds $n frames"
# A successful run removes the recovery copy; an output that cannot be written is refused before flying.
"$CLI" fly phantom:colon:scale=0.4 -o "$TMP/f.json" --speed 60 --fps 10 >"$TMP/log"
[ "$(jq '.frames | length' "$TMP/f.json")" -gt "$n" ] || fail "the rerun did not write the whole flight"
[ ! -e "$TMP/f.json.partial" ] || fail "a successful flight left its recovery copy"
expect_usage_error phantom:colon:scale=0.3 -o "$TMP/none/p.json"
expect_usage_error phantom:colon:scale=0.3 -o "$TMP"
expect_usage_error phantom:colon:scale=0.3 -o "$TMP/p.mha"
# The slowest speed flies the whole colon too: at 1 mm/s the pull back to the centerline once
# outweighed the motion along it in a bend, and the flight stopped at 138 of 780 mm ("no
# progress possible"); the pull is now capped at the set speed (found by an audit).
"$CLI" fly phantom:colon:scale=0.3 -o "$TMP/slow.json" --speed 1 --fps 5 >"$TMP/log" || fail "fly at 1 mm/s exited $?"
grep -q "arrived at the end" "$TMP/log" || fail "fly at 1 mm/s did not arrive: $(cat "$TMP/log")"

# A preprocess folder: fly reads its lumen.mha and centerline.json. An -o onto one of them is
# refused (the file kept); a folder that lacks one of them says so (not "no DICOM images").
"$CLI" phantom colon --scale 0.3 -o "$TMP/c.mha" >/dev/null || fail "phantom colon exited $?"
"$CLI" preprocess "$TMP/c.mha" -o "$TMP/pp" >/dev/null || fail "preprocess exited $?"
cp "$TMP/pp/centerline.json" "$TMP/centerline.before"
expect_usage_error "$TMP/pp" -o "$TMP/pp/centerline.json"
grep -q "is the preprocess folder's $TMP/pp/centerline.json, which this command reads" "$TMP/err" ||
    fail "-o onto the centerline: $(cat "$TMP/err")"
cmp -s "$TMP/pp/centerline.json" "$TMP/centerline.before" || fail "a refused fly changed the folder's centerline"
mkdir "$TMP/pA" && cp "$TMP/pp/lumen.mha" "$TMP/pA/"
expect_usage_error "$TMP/pA" -o "$TMP/pa.json"
grep -q "a preprocess folder without centerline.json" "$TMP/err" || fail "incomplete folder: $(cat "$TMP/err")"
"$CLI" fly "$TMP/pp" -o "$TMP/pp/flight.json" --speed 60 --fps 10 >"$TMP/log" || fail "fly of a preprocess folder exited $?"
[ -s "$TMP/pp/flight.json" ] || fail "no flight from the preprocess folder"
echo "fly.sh: ok"
