#!/usr/bin/env bash
# vcnav-cli bench: argument errors, the JSON report's fields and sanity (PRC vs PRC and the
# lossless DFB error zero, ORACLE's saving 1), the sweep's files, and the vtk peer (under
# xvfb-run when there is no display). Small: a scaled colon phantom at 64x64, a few frames.
set -euo pipefail
CLI=${VCNAV_CLI:?VCNAV_CLI must point to vcnav-cli}
command -v jq >/dev/null || { echo "bench.sh: jq is required (scripts/install-deps.sh installs it)"; exit 1; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# Exit code 2 and exactly one line on stderr.
expect_usage_error() {
    local rc=0
    "$CLI" bench "$@" >"$TMP/out" 2>"$TMP/err" || rc=$?
    [ "$rc" -eq 2 ] || fail "bench $* exited $rc, expected 2"
    [ "$(wc -l <"$TMP/err")" -eq 1 ] || fail "bench $* printed more than one error line: $(cat "$TMP/err")"
}

"$CLI" bench --help >"$TMP/help.txt" # (to a file: grep -q on a pipe may close it before the help is written)
grep -q "missed_first_hits" "$TMP/help.txt" || fail "--help does not describe the fields"
expect_usage_error
expect_usage_error phantom:colon --modes prc,fast
expect_usage_error phantom:colon --modes ""
grep -q "no mode given" "$TMP/err" || fail "--modes '': $(cat "$TMP/err")"
expect_usage_error phantom:colon --frames 0:2147483648
grep -q "out of range" "$TMP/err" || fail "--frames 0:2147483648: $(cat "$TMP/err")"
expect_usage_error phantom:colon --frames 5:2
expect_usage_error phantom:colon:scale=0.3 --frames 0:100000
expect_usage_error phantom:colon --size 0x10
expect_usage_error phantom:colon --step -1
expect_usage_error phantom:nothing
expect_usage_error phantom:colon:scale=abc
expect_usage_error phantom:colon --sweep
expect_usage_error phantom:colon --leap square=maybe
expect_usage_error "$TMP/does-not-exist.mha" --path "$TMP/p.json"
expect_usage_error phantom:colon --path "$TMP/missing-path.json"

SRC="phantom:colon:scale=0.3"
"$CLI" bench "$SRC" --size 64x64 --frames 0:4 --modes prc,dfb,leap,oracle --threads 2 \
    --json "$TMP/bench.json" --save-frames "$TMP/frames" >"$TMP/table.txt"
grep -q "^leap " "$TMP/table.txt" || fail "no leap row in the table"
grep -q "load average" "$TMP/table.txt" || fail "the table does not report the load average"
J="$TMP/bench.json"
[ "$(jq -r .format "$J")" = vcnav-bench ] || fail "format"
ls -A "$TMP" | grep -q '\.tmp' && fail "a temporary file was left behind"

for m in prc dfb leap oracle; do
    for f in median_ms p95_ms mean_ms samples_per_ray jumps_per_ray wrong_pixel_fraction max_abs_diff \
             psnr_db missed_first_hits saving speedup_vs_prc; do
        jq -e ".modes.$m | has(\"$f\")" "$J" >/dev/null || fail "modes.$m.$f missing"
    done
    jq -e ".modes.$m.frames == 4" "$J" >/dev/null || fail "$m: frames != 4"
    jq -e ".modes.$m.median_ms > 0 and .modes.$m.p95_ms >= .modes.$m.median_ms" "$J" >/dev/null ||
        fail "$m: times not sane: $(jq -c ".modes.$m | {median_ms, p95_ms}" "$J")"
    jq -e ".modes.$m.samples_per_ray > 0 and .modes.$m.samples_per_ray <= .modes.prc.samples_per_ray" "$J" \
        >/dev/null || fail "$m: samples_per_ray not in (0, PRC's]"
    jq -e ".modes.$m.frame_ms | length == 4" "$J" >/dev/null || fail "$m: frame_ms"
    [ -s "$TMP/frames/$m.png" ] || fail "--save-frames wrote no $m.png"
done
for f in hole_pixels reprojected_cells new_object_pixels; do
    jq -e ".modes.leap.$f >= 0" "$J" >/dev/null || fail "modes.leap.$f missing or negative"
done
# PRC against itself, and DFB (lossless by DESIGN.md sec. 3), have no error at all.
for m in prc dfb; do
    jq -e ".modes.$m.wrong_pixel_fraction == 0 and .modes.$m.max_abs_diff == 0 and .modes.$m.psnr_db == null
           and .modes.$m.missed_first_hits == 0" "$J" >/dev/null ||
        fail "$m differs from PRC: $(jq -c ".modes.$m | {wrong_pixel_fraction, max_abs_diff, psnr_db, missed_first_hits}" "$J")"
done
# saving = (PRC - mode) / (PRC - ORACLE) from the medians; undefined (null) when PRC was not
# slower than ORACLE, which timing noise on a tiny loaded run can cause.
jq -e '.modes as $m | if $m.prc.median_ms > $m.oracle.median_ms
       then $m.prc.saving == 0 and $m.oracle.saving == 1 and
            ($m.dfb.saving - ($m.prc.median_ms - $m.dfb.median_ms) / ($m.prc.median_ms - $m.oracle.median_ms)
             | fabs < 1e-6)
       else $m.prc.saving == null and $m.oracle.saving == null end' "$J" >/dev/null || fail "saving of PRC/ORACLE/DFB"
jq -e '.modes.prc.jumps_per_ray == 0 and .modes.dfb.jumps_per_ray > 0' "$J" >/dev/null || fail "jumps_per_ray"
# Paired ratios: the median over frames of the two modes' times of one frame (a mode against
# itself is exactly 1), recomputed here from frame_ms.
jq -e '.modes as $m | $m.leap.paired_vs_leap == 1 and $m.oracle.paired_vs_oracle == 1 and
       ([$m.dfb.frame_ms, $m.oracle.frame_ms] | transpose | map(.[0] / .[1]) | sort | (.[1] + .[2]) / 2) as $q |
       ($m.dfb.paired_vs_oracle - $q | fabs) < 1e-6 * $q' "$J" >/dev/null ||
    fail "paired ratios: $(jq -c '.modes | map_values({paired_vs_oracle, paired_vs_leap})' "$J")"
grep -q "^per-frame time ratios .*leap/oracle [0-9.]* .*dfb/leap [0-9.]*" "$TMP/table.txt" ||
    fail "the table does not print the per-frame ratios"
jq -e '.modes.oracle.samples_per_ray < .modes.dfb.samples_per_ray' "$J" >/dev/null ||
    fail "ORACLE visits no fewer samples than DFB"

# A volume file with a path file: a raw tube along z (perl writes the int16 voxels), 3 frames.
perl -e 'for $k (0..31) { for $j (0..31) { for $i (0..31) {
    print pack("s<", (($i-15.5)**2 + ($j-15.5)**2 < 100) ? -1000 : 40) } } }' >"$TMP/tube.raw"
echo '{"dims": [32, 32, 32], "spacing": [1, 1, 1], "type": "int16", "byte_order": "little", "origin": [-300, 20, 5]}' \
    >"$TMP/tube.raw.json"
cat >"$TMP/tube-path.json" <<'EOF_PATH'
{ "format": "vcnav-path", "version": 1, "space": "world-mm", "fov_deg": 70.0,
  "frames": [ { "t": 0.0, "eye": [-284.5, 35.5, 9], "forward": [0, 0, 1], "up": [0, -1, 0] },
              { "t": 0.1, "eye": [-284.5, 35.5, 10], "forward": [0.05, 0, 1], "up": [0, -1, 0] },
              { "t": 0.2, "eye": [-284.4, 35.5, 11], "forward": [0.1, 0, 1], "up": [0, -1, 0] } ] }
EOF_PATH
"$CLI" bench "$TMP/tube.raw" --path "$TMP/tube-path.json" --size 40x30 --json "$TMP/tube.json" >/dev/null
jq -e '.modes.prc.frames == 3 and .context.path.fov_deg == 70 and .context.settings.width == 40
       and .modes.dfb.missed_first_hits == 0 and .modes.prc.samples_per_ray > 0' "$TMP/tube.json" >/dev/null ||
    fail "bench on a volume file with a path file"
expect_usage_error "$TMP/tube.raw"   # a volume file brings no path

# The sweep: a coarse step must show error against the fine reference, none against PRC at its
# own settings when the mode is PRC; plot and table written next to --json.
"$CLI" bench "$SRC" --size 32x32 --frames 0:2 --modes prc --json "$TMP/s.json" --sweep \
    --sweep-steps 0.5,2 --sweep-et 0.9,1 >"$TMP/sweep-out.txt"
S="$TMP/s.sweep.json"
[ -s "$TMP/s.sweep.svg" ] && [ -s "$TMP/s.sweep.txt" ] && [ -s "$S" ] || fail "sweep files missing"
grep -q "</svg>" "$TMP/s.sweep.svg" || fail "sweep.svg incomplete"
if command -v xmllint >/dev/null; then xmllint --noout "$TMP/s.sweep.svg" || fail "sweep.svg is not well-formed"; fi
jq -e '[.configs[] | select(.mode == "prc" and .step_mm == 2)][0].vs_reference.wrong_pixel_fraction > 0' "$S" \
    >/dev/null || fail "a 2 mm step shows no error against the fine reference"
jq -e '[.configs[] | select(.mode == "prc")] | all(.vs_prc_same_settings.wrong_pixel_fraction == 0)' "$S" \
    >/dev/null || fail "PRC differs from itself in the sweep"
jq -e '[.configs[] | select(.mode == "leap")] | length >= 7' "$S" >/dev/null || fail "LEAP option configs missing"
jq -e '.reference.step_mm == 0.125' "$S" >/dev/null || fail "reference step is not a quarter of the smallest"

# Outputs are checked before the work and put in place together at the end. A full disk in the
# middle of --save-frames (the PNG fits, the depth map does not): no frame, no --json report, and
# a new folder is not created; an existing one keeps its earlier frames.
. "$(dirname "$0")/lib/full_disk.sh"
png=$(stat -c %s "$TMP/frames/prc.png")
depth=$(stat -c %s "$TMP/frames/prc-depth.mha")
kib=$(( (png + depth) / 2048 ))
[ $((kib * 1024)) -gt "$png" ] && [ $((kib * 1024)) -lt "$depth" ] || fail "no limit between the PNG and the depth map"
cp -r "$TMP/frames" "$TMP/frames.before"
for dir in "$TMP/frames2" "$TMP/frames"; do
    rc=0
    full_disk "$kib" "$CLI" bench "$SRC" --size 64x64 --frames 0:1 --modes prc,dfb --threads 2 --json "$TMP/b2.json" \
        --save-frames "$dir" >"$TMP/out" 2>"$TMP/err" || rc=$?
    [ "$rc" -eq 2 ] || fail "bench on a full disk: exit $rc -- $(head -c 300 "$TMP/err")"
    [ "$(wc -l <"$TMP/err")" -eq 1 ] || fail "bench on a full disk: more than one line: $(cat "$TMP/err")"
    grep -q "cannot write $dir/prc-depth.mha" "$TMP/err" || fail "the error does not name the depth map: $(cat "$TMP/err")"
done
[ ! -e "$TMP/frames2" ] || fail "a failed bench left $(ls "$TMP/frames2") in a new --save-frames folder"
[ ! -e "$TMP/b2.json" ] || fail "a failed bench wrote its --json report"
diff -r "$TMP/frames" "$TMP/frames.before" >/dev/null || fail "a failed bench changed the earlier frames"
no_temporaries "$TMP"
mkdir "$TMP/sw"
expect_usage_error "$SRC" --json "$TMP/b.txt"
expect_usage_error "$SRC" --json "$TMP/none/b.json"
expect_usage_error "$SRC" --save-frames "$TMP/none/frames"
expect_usage_error "$SRC" --save-frames "$TMP/bench.json"
expect_usage_error "$SRC" --sweep --sweep-out "$TMP/sw" --json "$TMP/sw/./sweep.json"
[ ! -e "$TMP/b.txt" ] && [ -z "$(ls -A "$TMP/sw")" ] || fail "a refused bench wrote a file"
# A report onto a file the command reads (the path, the transfer function): refused, the file kept.
echo '{"format":"vcnav-path","version":1,"frames":[{"t":0,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]}]}' >"$TMP/p.json"
cp "$TMP/p.json" "$TMP/p.before"
expect_usage_error "$SRC" --path "$TMP/p.json" --json "$TMP/p.json"
grep -q "is the --path file" "$TMP/err" || fail "--json onto --path: $(cat "$TMP/err")"
cmp -s "$TMP/p.json" "$TMP/p.before" || fail "a refused bench changed its --path file"

# A SIGTERM (timeout, kill) or a SIGHUP (a closed terminal) in the middle of the work: the
# process ends by that signal and leaves none of its temporaries (the staged --save-frames folder
# is made before the work; it was left behind, found by an audit). (Not SIGINT here: a script's
# background job starts with SIGINT ignored, and vcnav-cli keeps an ignored signal ignored.)
for sig in TERM HUP; do
    mkdir "$TMP/sig" && cd "$TMP/sig" || fail "mkdir sig"
    "$CLI" bench "$SRC" --modes prc --frames 0:200 --size 128x128 --threads 1 --save-frames frames --json b.json \
        >out 2>err &
    pid=$!
    for _ in $(seq 200); do [ -n "$(find . -maxdepth 1 -name '.frames.tmp*')" ] && break; sleep 0.05; done
    [ -n "$(find . -maxdepth 1 -name '.frames.tmp*')" ] || fail "SIG$sig: no staged folder appeared: $(cat err)"
    kill -"$sig" "$pid"
    rc=0
    wait "$pid" || rc=$?
    [ "$rc" -eq $((128 + $(kill -l "$sig"))) ] || fail "SIG$sig: exit $rc"
    [ -z "$(ls -A | grep -v -x -e out -e err)" ] || fail "SIG$sig left: $(ls -A)"
    cd "$TMP" && rm -rf "$TMP/sig"
done
# SIGINT (Ctrl+C) too, for a command started with SIGINT at its default (a script's background
# job has it ignored: the wrapper restores it, as an interactive shell's foreground job has it).
if command -v python3 >/dev/null; then
    mkdir "$TMP/sig" && cd "$TMP/sig" || fail "mkdir sig"
    python3 -c 'import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); os.execv(sys.argv[1], sys.argv[1:])' \
        "$CLI" bench "$SRC" --modes prc --frames 0:200 --size 128x128 --threads 1 --save-frames frames >out 2>err &
    pid=$!
    for _ in $(seq 200); do [ -n "$(find . -maxdepth 1 -name '.frames.tmp*')" ] && break; sleep 0.05; done
    [ -n "$(find . -maxdepth 1 -name '.frames.tmp*')" ] || fail "SIGINT: no staged folder appeared: $(cat err)"
    kill -INT "$pid"
    rc=0
    wait "$pid" || rc=$?
    [ "$rc" -eq 130 ] || fail "SIGINT: exit $rc"
    [ -z "$(ls -A | grep -v -x -e out -e err)" ] || fail "SIGINT left: $(ls -A)"
    cd "$TMP" && rm -rf "$TMP/sig"
else
    echo "bench.sh: SIGINT case skipped: no python3 to start the command with SIGINT at its default"
fi

# The VTK peer: needs an X display; without one it is a clear error.
rc=0
env -u DISPLAY "$CLI" bench "$SRC" --size 32x32 --frames 0:1 --modes vtk >/dev/null 2>"$TMP/err" || rc=$?
if [ "$rc" -eq 2 ] && grep -q "has no VTK" "$TMP/err"; then
    echo "bench.sh: this build has no VTK peer, vtk mode not tested"
elif [ "$rc" -eq 2 ]; then
    grep -q "xvfb-run" "$TMP/err" || fail "the vtk error does not say how to run it"
    if command -v xvfb-run >/dev/null; then
        xvfb-run -a "$CLI" bench "$SRC" --size 64x64 --frames 0:3 --modes vtk --threads 1 --json "$TMP/v.json" >/dev/null
        jq -e '.modes.vtk.median_ms > 0 and (.modes.vtk.frame_ms | length == 3)' "$TMP/v.json" >/dev/null ||
            fail "vtk timing missing"
    else
        echo "bench.sh: no xvfb-run, vtk run not tested"
    fi
elif [ "$rc" -ne 0 ]; then
    fail "vtk mode exited $rc: $(cat "$TMP/err")"
fi
# A coarse image (32x32 at 90 degrees: 3.6 degrees per centre pixel) is rendered by DFB
# (fallback-px-deg, 2.5 by default): reprojected, LEAP skipped whole floating objects there
# (18 missed first hits on this flight, found by an audit); DFB is exact.
"$CLI" bench phantom:floating --size 32x32 --modes prc,leap --jerk 10 --frames 0:40 --json "$TMP/c.json" >/dev/null ||
    fail "coarse image bench"
jq -e '.modes.leap.missed_first_hits == 0 and .modes.leap.wrong_pixel_fraction == 0 and
       .modes.leap.fallback_frames == 40 and .context.settings.leap.fallback_pixel_deg == 2.5' "$TMP/c.json" >/dev/null ||
    fail "coarse image: $(jq -c '.modes.leap | {missed_first_hits, fallback_frames}' "$TMP/c.json")"
"$CLI" bench phantom:floating --size 48x48 --modes prc,leap --frames 0:10 --json "$TMP/c.json" >/dev/null || fail "48x48 bench"
jq -e '.modes.leap.fallback_frames == 1' "$TMP/c.json" >/dev/null || fail "48x48 (2.4 degrees per pixel) fell back"
# A narrow-band transfer function (opacity only in a tent of +-50 HU around -500): the visible
# shells are thinner than a step. LEAP records the first visible cell of a ray that went
# through such a shell (passages, on by default): no missed first hit; without it, 196 on the
# whole flight, 107 in these 60 frames (checked below that there are some).
cat >"$TMP/tent.json" <<'TF'
{"format": "vcnav-tf", "version": 1, "opacity_unit_mm": 1.0,
 "opacity": [[-1024, 0], [-550, 0], [-500, 1], [-450, 0], [3071, 0]],
 "color": [[-1024, [0.85, 0.45, 0.4]], [3071, [0.95, 0.8, 0.75]]]}
TF
for p in 1 0; do
    "$CLI" bench phantom:floating --size 64x64 --modes prc,leap --frames 0:60 --tf "$TMP/tent.json" \
        --leap passages=$p --json "$TMP/t$p.json" >/dev/null || fail "narrow-band bench passages=$p"
done
jq -e '.modes.leap.missed_first_hits == 0 and .modes.leap.wrong_pixel_fraction == 0 and
       .modes.leap.passage_rays > 0 and .context.settings.leap.record_passages == true' "$TMP/t1.json" >/dev/null ||
    fail "narrow band with passages: $(jq -c '.modes.leap | {missed_first_hits, passage_rays}' "$TMP/t1.json")"
jq -e '.modes.leap.missed_first_hits > 0 and .modes.leap.passage_rays == 0' "$TMP/t0.json" >/dev/null ||
    fail "narrow band without passages: $(jq -c '.modes.leap | {missed_first_hits, passage_rays}' "$TMP/t0.json")"
echo "bench.sh: ok"
