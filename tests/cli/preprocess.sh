#!/usr/bin/env bash
# vcnav-cli preprocess: the five outputs on a small colon phantom (with tagged fluid), the
# report's fields, seeds, --no-cleansing, --help, and bad input (exit 2, one line on stderr).
set -euo pipefail
CLI=${VCNAV_CLI:?set VCNAV_CLI to the vcnav-cli executable}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT

fail() {
    echo "FAIL: $*" >&2
    exit 1
}
run() { # run WANT_RC CMD...
    local want=$1
    shift
    local rc=0
    "$@" >"$T/out" 2>"$T/err" || rc=$?
    [ "$rc" -eq "$want" ] || fail "expected exit $want, got $rc: $* -- $(cat "$T/err")"
}
one_line() { [ "$(wc -l <"$T/err")" -eq 1 ] || fail "expected one stderr line, got: $(cat "$T/err")"; }
header() { grep -a -m1 "^$2 = " "$1" | sed "s/^$2 = //"; }

run 0 "$CLI" preprocess --help
grep -q "usage: vcnav-cli preprocess VOLUME -o DIR" "$T/out" || fail "--help prints no usage"

run 0 "$CLI" phantom colon -o "$T/colon.mha" --scale 0.4 --fluid --no-path
run 0 "$CLI" preprocess "$T/colon.mha" -o "$T/pre"
for f in lumen.mha empty.mha distance.mha centerline.json report.json; do
    [ -s "$T/pre/$f" ] || fail "missing output $f"
done
ls "$T/pre" | grep -q -v -E '^(lumen|empty|distance)\.mha$|^(centerline|report)\.json$' && fail "stray files: $(ls "$T/pre")"
[ "$(header "$T/pre/distance.mha" ElementType)" = MET_FLOAT ] || fail "distance.mha is not float32"
[ "$(header "$T/pre/lumen.mha" ElementType)" = MET_UCHAR ] || fail "lumen.mha is not uint8"
[ "$(header "$T/pre/empty.mha" DimSize)" = "$(header "$T/colon.mha" DimSize)" ] || fail "empty.mha has other dims"
grep -q '"format": "vcnav-path"' "$T/pre/centerline.json" || fail "centerline.json is not a path file"
[ "$(grep -o '"eye"' "$T/pre/centerline.json" | wc -l)" -gt 100 ] || fail "centerline too short"
# A phantom spec as VOLUME (as render, fly and bench take it): the same outputs as its file.
run 0 "$CLI" preprocess "phantom:colon:scale=0.4,tagged=1" -o "$T/pre-spec"
for f in lumen.mha empty.mha distance.mha centerline.json; do
    cmp -s "$T/pre/$f" "$T/pre-spec/$f" || fail "preprocess of the phantom spec: $f differs from the file's"
done
for key in timings_s peak_memory_bytes lumen_volume_ml centerline_length_mm lumen_components '"segmentation"' \
    '"render field"' '"navigation field"' '"centerline"'; do
    grep -q "$key" "$T/pre/report.json" || fail "report.json lacks $key"
done
grep -q '"lumen_components": 1,' "$T/pre/report.json" || fail "expected one lumen component"
fluid=$(grep -o '"fluid_voxels": [0-9]*' "$T/pre/report.json" | grep -o '[0-9]*$')
[ "$fluid" -gt 1000 ] || fail "tagged fluid not cleansed ($fluid voxels)"

# --no-cleansing: no fluid in the lumen; a seed in the lumen (the first centerline point).
# Its input has a file name that is not UTF-8 (a Latin-1 e-acute): report.json stays valid JSON,
# the byte written as U+FFFD (it was copied raw, which JSON readers refuse).
latin1="$T/col$(printf '\351').mha"
cp "$T/colon.mha" "$latin1"
run 0 "$CLI" preprocess "$latin1" -o "$T/nc" --no-cleansing
grep -q '"fluid_voxels": 0,' "$T/nc/report.json" || fail "--no-cleansing still cleansed"
[ "$(jq -r .input "$T/nc/report.json")" = "$T/col$(printf '\357\277\275').mha" ] ||
    fail "report.json's input: $(jq -r .input "$T/nc/report.json" 2>&1 | head -c 200)"
seed=$(grep -o '"eye": \[[^]]*\]' "$T/pre/centerline.json" | sed -n 1p | sed 's/.*\[//; s/\]//; s/ //g')
run 0 "$CLI" preprocess "$T/colon.mha" -o "$T/seeded" --seed "$seed"
grep -q '"reason": "seed 1"' "$T/seeded/report.json" || fail "the seed did not select the component"

# Bad input: exit 2 with one line.
run 2 "$CLI" preprocess "$T/missing.mha" -o "$T/x"
one_line
run 2 "$CLI" preprocess "$T/colon.mha"
one_line
run 2 "$CLI" preprocess "$T/colon.mha" -o "$T/y" --seed 1,2
one_line
run 2 "$CLI" preprocess "$T/colon.mha" -o "$T/y" --seed 9999,9999,9999
one_line
echo '{"format": "vcnav-tf"}' >"$T/bad_tf.json"
run 2 "$CLI" preprocess "$T/colon.mha" -o "$T/y" --tf "$T/bad_tf.json"
one_line

# A full disk midway: lumen.mha and empty.mha fit, distance.mha (float32, four times their size)
# does not. DIR keeps its earlier files, all of them; a new DIR is not created.
. "$(dirname "$0")/lib/full_disk.sh"
! cmp -s "$T/pre/lumen.mha" "$T/nc/lumen.mha" || fail "--no-cleansing gave the same lumen: the next check would be blind"
cp -r "$T/pre" "$T/pre.before"
kib=$(( $(stat -c %s "$T/pre/lumen.mha") * 2 / 1024 ))
for dir in "$T/pre" "$T/new"; do
    rc=0
    full_disk "$kib" "$CLI" preprocess "$T/colon.mha" -o "$dir" --no-cleansing >"$T/out" 2>"$T/err" || rc=$?
    [ "$rc" -eq 2 ] || fail "preprocess on a full disk: exit $rc -- $(head -c 300 "$T/err")"
    one_line
    grep -q "cannot write $dir/distance.mha" "$T/err" || fail "the error does not name distance.mha: $(cat "$T/err")"
done
diff -r "$T/pre" "$T/pre.before" >/dev/null || fail "a failed preprocess changed files in DIR: $(diff -rq "$T/pre" "$T/pre.before")"
[ ! -e "$T/new" ] || fail "a failed preprocess left the folder new: $(ls -A "$T/new")"
no_temporaries "$T"
# An existing DIR keeps files that are not outputs; a DIR that is a file is refused.
echo mine >"$T/pre/notes.txt"
run 0 "$CLI" preprocess "$T/colon.mha" -o "$T/pre" --no-cleansing
cmp -s "$T/pre/lumen.mha" "$T/nc/lumen.mha" || fail "the rerun did not replace lumen.mha"
[ "$(cat "$T/pre/notes.txt")" = mine ] || fail "the rerun removed a file that is not an output"
run 2 "$CLI" preprocess "$T/colon.mha" -o "$T/pre/notes.txt"
one_line
run 2 "$CLI" preprocess "$T/colon.mha" -o "$T/none/pre"
one_line
no_temporaries "$T"

# No lumen (all soft tissue; all air, which has no body around it): exit 2 with one line and
# nothing written, instead of a centerline without frames that fly, render and bench refuse.
python3 - "$T" <<'PY'
import json, struct, sys
for name, hu in (("tissue", 40), ("air", -1000)):
    open(f"{sys.argv[1]}/{name}.raw", "wb").write(struct.pack("<%dh" % 20 ** 3, *([hu] * 20 ** 3)))
    json.dump({"dims": [20, 20, 20], "spacing": [1, 1, 1], "type": "int16", "byte_order": "little"},
              open(f"{sys.argv[1]}/{name}.raw.json", "w"))
PY
for v in tissue air; do
    run 2 "$CLI" preprocess "$T/$v.raw" -o "$T/pre-$v"
    one_line
    grep -q "$v.raw: no lumen found" "$T/err" || fail "$v: $(cat "$T/err")"
    [ ! -e "$T/pre-$v" ] || fail "$v: a preprocess without a lumen wrote $(ls -A "$T/pre-$v")"
done
rm -rf "$T/pre.before" && cp -r "$T/pre" "$T/pre.before"
run 2 "$CLI" preprocess "$T/tissue.raw" -o "$T/pre"
diff -r "$T/pre" "$T/pre.before" >/dev/null || fail "a preprocess without a lumen changed DIR"
no_temporaries "$T"

# A lumen everywhere narrower than the camera's clearance (an air tube of radius 1.8 mm in 1 mm
# voxels): preprocess and fly say so, where they said "gives no centerline; give a --seed" and
# "no lumen to fly through" (found by an audit).
python3 - "$T/narrow.raw" <<'PY'
import json, struct, sys
nx, ny, nz = 64, 64, 100
out = bytearray()
for k in range(nz):
    for j in range(ny):
        for i in range(nx):
            r2 = (i - 31.5) ** 2 + (j - 31.5) ** 2
            out += struct.pack("<h", -1000 if r2 >= 28 * 28 or (5 <= k < 95 and r2 < 1.8 * 1.8) else 40)
open(sys.argv[1], "wb").write(out)
json.dump({"dims": [nx, ny, nz], "spacing": [1, 1, 1], "type": "int16", "byte_order": "little"},
          open(sys.argv[1] + ".json", "w"))
PY
# The patient's position (cleansing: tagged fluid lies below the air). A prone phantom as a DICOM
# series says so (Patient Position HFP): its pools, anterior, are cleansed; taken as supine they
# are not. The report says which position was used and why; a misspelt one is a usage error.
run 0 "$CLI" phantom colon -o "$T/prone-dcm" --scale 0.4 --fluid --prone --no-path
run 0 "$CLI" info "$T/prone-dcm"
grep -q "^position:  HFP (head first, prone)" "$T/out" || fail "info shows no prone position: $(cat "$T/out")"
run 0 "$CLI" preprocess "$T/prone-dcm" -o "$T/prone-pre"
report="$T/prone-pre/report.json"
[ "$(jq -r .patient_position "$report")" = HFP ] && [ "$(jq -r .patient_position_from "$report")" = "the volume" ] ||
    fail "prone report: $(jq -c '{patient_position, patient_position_from, up_world}' "$report")"
[ "$(jq -c .up_world "$report")" = "[0,1,0]" ] || fail "prone up_world: $(jq -c .up_world "$report")"
prone_fluid=$(jq .fluid_voxels "$report")
[ "$prone_fluid" -gt 300 ] || fail "the prone pools were not cleansed: $prone_fluid fluid voxels"
run 0 "$CLI" preprocess "$T/prone-dcm" -o "$T/prone-as-supine" --position supine
[ "$(jq .fluid_voxels "$T/prone-as-supine/report.json")" -lt $((prone_fluid / 10)) ] ||
    fail "taken as supine, the prone pools were cleansed anyway"
[ "$(jq -r .patient_position_from "$T/prone-as-supine/report.json")" = "--position" ] || fail "--position not reported"
# The phantom spec carries its position too; a MetaImage does not (supine unless told).
run 0 "$CLI" preprocess "phantom:colon:scale=0.4,tagged=1,prone=1" -o "$T/prone-spec"
[ "$(jq .fluid_voxels "$T/prone-spec/report.json")" -gt 300 ] || fail "prone phantom spec not cleansed"
[ "$(jq -r .patient_position_from "$T/pre/report.json")" = "default: none in the volume" ] ||
    fail "a .mha's position: $(jq -r .patient_position_from "$T/pre/report.json")"
# Converting the prone series to MetaImage loses the position, and says so.
run 0 "$CLI" convert "$T/prone-dcm" -o "$T/prone.mha"
grep -q "note: the .mha keeps no patient position (the series' is HFP): give --position HFP to preprocess or vcnav" "$T/out" ||
    fail "convert of a prone series: $(cat "$T/out")"
run 2 "$CLI" preprocess "$T/prone-dcm" -o "$T/bad-position" --position sideways
one_line
grep -q -- "--position: 'sideways' is not a patient position (HFS," "$T/err" || fail "bad --position: $(cat "$T/err")"
[ ! -e "$T/bad-position" ] || fail "a refused --position wrote its output"

run 2 "$CLI" preprocess "$T/narrow.raw" -o "$T/narrow-pre"
one_line
grep -q "narrower than the clearance" "$T/err" || fail "narrow lumen, preprocess: $(cat "$T/err")"
run 2 "$CLI" fly "$T/narrow.raw" -o "$T/narrow.json"
one_line
grep -q "narrower than the clearance" "$T/err" || fail "narrow lumen, fly: $(cat "$T/err")"
[ ! -e "$T/narrow-pre" ] && [ ! -e "$T/narrow.json" ] || fail "a refused run wrote its output"
echo OK
