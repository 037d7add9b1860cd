#!/usr/bin/env bash
# vcnav-cli info / convert: good inputs give exact geometry through convert; every broken input
# gives exit code 2 and exactly one line on stderr, within seconds.
set -u
CLI=${VCNAV_CLI:?VCNAV_CLI not set}
DATA=${VCNAV_SHARED_DATA:-}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail=0
say() { echo "$*"; }
bad() { say "FAIL: $*"; fail=1; }

# expect_error NAME ARGS...: exit 2, one stderr line, under 20 s.
expect_error() {
    local name=$1; shift
    local start=$SECONDS
    timeout 20 "$CLI" "$@" >"$T/out" 2>"$T/err"
    local rc=$?
    local lines
    lines=$(wc -l <"$T/err")
    if [ $rc -ne 2 ]; then bad "$name: exit code $rc (want 2): $(head -c 300 "$T/err")"; return; fi
    if [ "$lines" -ne 1 ]; then bad "$name: $lines stderr lines (want 1): $(head -c 300 "$T/err")"; return; fi
    say "ok   $name ($((SECONDS - start)) s): $(cat "$T/err")"
}
# geometry lines of `info` (everything but source/format/notes)
geom() { "$CLI" info "$@" | grep -E '^(dims|grid|spacing|origin|direction|HU range|[xyz] coordinates|  +[-0-9])'; }

# --- help and usage ---------------------------------------------------------------------------
grep -q "usage: vcnav-cli info" <<<"$("$CLI" info --help)" || bad "info --help"
grep -q "usage: vcnav-cli convert" <<<"$("$CLI" convert --help)" || bad "convert --help"
expect_error "info without a volume" info
expect_error "an unknown subcommand" bogus-subcommand
grep -q "unknown command 'bogus-subcommand'; run 'vcnav-cli --help' for the list of commands" "$T/err" ||
    bad "an unknown subcommand: $(cat "$T/err")"
grep -q "^  render " <<<"$("$CLI" --help)" || bad "vcnav-cli --help does not list the commands"
expect_error "info with an unknown option" info x.mha --bogus
expect_error "convert without -o" convert x.mha
expect_error "convert to a non-mha name" convert x.mha -o out.png

# --- a raw volume with a sidecar, converted and read back --------------------------------------
head -c $((6 * 5 * 4 * 2)) /dev/zero >"$T/v.raw"
cat >"$T/v.raw.json" <<'J'
{ "dims": [6, 5, 4], "spacing": [0.5, 0.75, 2.5], "origin": [-10, 20.25, 30],
  "direction": [[0, 1, 0], [1, 0, 0], [0, 0, -1]], "type": "int16", "byte_order": "little",
  "rescale_intercept": -1000 }
J
"$CLI" info "$T/v.raw" >"$T/info.txt" 2>&1 || bad "info raw: $(cat "$T/info.txt")"
grep -q "dims:      6 x 5 x 4" "$T/info.txt" || bad "info raw dims: $(cat "$T/info.txt")"
grep -q "HU range:  -1000 .. -1000" "$T/info.txt" || bad "info raw HU range"
"$CLI" convert "$T/v.raw" -o "$T/v.mha" >/dev/null || bad "convert raw"
[ "$(geom "$T/v.raw")" = "$(geom "$T/v.mha")" ] || bad "raw -> mha geometry differs"
"$CLI" info "$T/v.mha" --json | grep -q '"grid": "regular"' || bad "info --json"
[ -z "$(ls -A "$T" | grep '^\.')" ] || bad "temporary files left behind"

# --- broken inputs -----------------------------------------------------------------------------
expect_error "missing file" info "$T/nope.mha"
: >"$T/empty.mha"
expect_error "zero-length mha" info "$T/empty.mha"
head -c 200 "$T/v.mha" >"$T/trunc.mha"
expect_error "truncated mha" info "$T/trunc.mha"
head -c 80 "$T/v.mha" >"$T/trunc_header.mha"
expect_error "truncated mha header" info "$T/trunc_header.mha"
sed 's/^DimSize = .*/DimSize = 600 500 400/' "$T/v.mha" >"$T/lie.mha"
expect_error "mha header that lies about dims" info "$T/lie.mha"
sed 's/^DimSize = .*/DimSize = 4294967296 4294967296 4294967296/' "$T/v.mha" >"$T/overflow.mha"
expect_error "mha with overflowing dims" info "$T/overflow.mha"
sed 's/^ElementSpacing = .*/ElementSpacing = nan 1 1/' "$T/v.mha" >"$T/nan.mha"
expect_error "mha with NaN spacing" info "$T/nan.mha"
sed 's/^ElementType = .*/ElementType = MET_DOUBLE/' "$T/v.mha" >"$T/type.mha"
expect_error "mha whose type lies" info "$T/type.mha"
printf 'NRRD0004\ntype: short\ndimension: 3\nsizes: 100 100 100\nencoding: raw\nendian: little\n\n1234' >"$T/short.nrrd"
expect_error "truncated nrrd" info "$T/short.nrrd"
# teem's chain of callers' complaints is cut to the innermost one (it ran to 300+ characters).
grep -q "cannot read the voxels: NRRD: fread got only 2 2-sized things, not 1000000" "$T/err" || bad "truncated nrrd: $(cat "$T/err")"
head -c 348 /dev/urandom >"$T/junk.nii"
expect_error "junk nifti" info "$T/junk.nii"
printf 'junk' | gzip >"$T/junk.nii.gz"
expect_error "junk nii.gz" info "$T/junk.nii.gz"
cp "$T/v.raw" "$T/w.raw"
echo '{ "dims": [6, 5, 5], "spacing": [1, 1, 1], "type": "int16", "byte_order": "little" }' >"$T/w.raw.json"
expect_error "sidecar dims larger than the file" info "$T/w.raw"
echo '{ "dims": [6, 5, 4], "spacing": [1, 1, 1], "type": "float64", "byte_order": "little" }' >"$T/w.raw.json"
expect_error "sidecar type larger than the file" info "$T/w.raw"
echo '{ "dims": [6, 5, 4], "spacing": [1, -1, 1], "type": "int16", "byte_order": "little" }' >"$T/w.raw.json"
expect_error "sidecar negative spacing" info "$T/w.raw"
echo '{ "dims": [6, 5, 4], "spacing": [1, 1, 1], "type": "int16", "byte_order": "little"' >"$T/w.raw.json"
expect_error "broken sidecar JSON" info "$T/w.raw"
echo '{ "dims": [99999999999, 99999999999, 99999999999], "spacing": [1, 1, 1], "type": "int16", "byte_order": "little" }' >"$T/w.raw.json"
expect_error "sidecar with absurd dims" info "$T/w.raw"
printf '%.0s[' $(seq 1 5000) >"$T/w.raw.json"
expect_error "sidecar nested deeply" info "$T/w.raw"
echo "hello" >"$T/x.dat"
expect_error "unknown format" info "$T/x.dat"
mkdir -p "$T/junkdir" && echo "not dicom" >"$T/junkdir/a" && head -c 5000 /dev/urandom >"$T/junkdir/b"
expect_error "folder without DICOM" info "$T/junkdir"
expect_error "convert into a missing folder" convert "$T/v.mha" -o "$T/missing/dir/out.mha"
# A file name that is not UTF-8: info --json prints valid JSON (it failed with an internal error).
cp "$T/v.mha" "$T/v$(printf '\377\376').mha"
"$CLI" info "$T/v$(printf '\377\376').mha" --json >"$T/latin.json" || bad "info --json of a non-UTF-8 name exited $?"
[ "$(jq -r .source "$T/latin.json")" = "$T/v$(printf '\357\277\275\357\277\275').mha" ] || bad "info --json: $(head -c 200 "$T/latin.json")"
# A phantom spec as VOLUME (as render, fly and bench take it): info names it, convert writes the
# file `phantom` writes.
"$CLI" info "phantom:colon:scale=0.3" >"$T/spec.txt" || bad "info of a phantom spec"
grep -q "^format:    phantom" "$T/spec.txt" || bad "info of a phantom spec: $(head -3 "$T/spec.txt")"
"$CLI" phantom colon --scale 0.3 --no-path -o "$T/ph.mha" >/dev/null || bad "phantom colon"
"$CLI" convert "phantom:colon:scale=0.3" -o "$T/ph-spec.mha" >/dev/null || bad "convert of a phantom spec"
cmp -s "$T/ph.mha" "$T/ph-spec.mha" || bad "convert of a phantom spec differs from the phantom's file"
expect_error "--series on a phantom" info phantom:pipe --series 1.2.3
expect_error "an unknown phantom" info phantom:torus
# A FIFO of no known extension: refused before its DICOM magic is read (the read blocked for good).
mkfifo "$T/fifo.vol"
expect_error "a FIFO as the volume" info "$T/fifo.vol"
grep -q "not a regular file" "$T/err" || bad "a FIFO as the volume: $(cat "$T/err")"
# --series names a DICOM folder's series: on another format it is refused, not ignored.
expect_error "--series on a MetaImage volume" info "$T/v.mha" --series 1.2.3
grep -q 'not DICOM' "$T/err" || bad "--series on .mha: $(cat "$T/err")"
expect_error "--series on a MetaImage volume (convert)" convert "$T/v.mha" --series 1.2.3 -o "$T/series.nrrd"
[ ! -e "$T/series.nrrd" ] || bad "a refused convert wrote its output"
cp "$T/v.mha" "$T/v.before"
expect_error "convert onto its input" convert "$T/v.mha" -o "$T/./v.mha"
cmp -s "$T/v.mha" "$T/v.before" || bad "a refused convert changed its input"

# --- real DICOM series -------------------------------------------------------------------------
CHEST="$DATA/chest-ct-lungfcp"
if [ -n "$DATA" ] && [ -d "$CHEST" ]; then
    "$CLI" info "$CHEST" >"$T/chest.txt" || bad "info chest"
    grep -q "dims:      512 x 512 x 98" "$T/chest.txt" || bad "chest dims: $(cat "$T/chest.txt")"
    "$CLI" convert "$CHEST" -o "$T/chest.mha" >/dev/null || bad "convert chest"
    [ "$(geom "$CHEST")" = "$(geom "$T/chest.mha")" ] || bad "chest: convert -> info geometry differs"
    # Broken copies of the real series: a duplicated slice, a truncated slice, mixed series.
    mkdir "$T/dup" && cp "$CHEST"/1-00[1-5].dcm "$T/dup/" && cp "$CHEST/1-003.dcm" "$T/dup/copy-of-3"
    expect_error "real series with a duplicate slice" info "$T/dup"
    mkdir "$T/cut" && cp "$CHEST"/1-00[1-5].dcm "$T/cut/" && head -c 300000 "$CHEST/1-004.dcm" >"$T/cut/1-004.dcm"
    expect_error "real series with a truncated slice" info "$T/cut"
    mkdir "$T/hdr" && cp "$CHEST"/1-00[1-3].dcm "$T/hdr/" && head -c 1000 "$CHEST/1-004.dcm" >"$T/hdr/1-004.dcm"
    expect_error "real series with a slice cut inside its header" info "$T/hdr"
    expect_error "unknown series UID" info "$CHEST" --series 1.2.3.4
else
    say "skip: $CHEST absent"
fi
J2K="$DATA/abdomen-ct-totalseg/dicom-j2k"
if [ -n "$DATA" ] && [ -d "$J2K" ]; then
    "$CLI" info "$J2K" >"$T/j2k.txt" || bad "info j2k"
    grep -q "dims:      512 x 512 x 20" "$T/j2k.txt" || bad "j2k dims: $(cat "$T/j2k.txt")"
    grep -q "HU range:  -1024" "$T/j2k.txt" || bad "j2k HU range: $(cat "$T/j2k.txt")"
    "$CLI" convert "$J2K" -o "$T/j2k.mha" >/dev/null || bad "convert j2k"
    [ "$(geom "$J2K")" = "$(geom "$T/j2k.mha")" ] || bad "j2k: convert -> info geometry differs"
else
    say "skip: $J2K absent"
fi

[ $fail -eq 0 ] && say "all passed"
exit $fail
