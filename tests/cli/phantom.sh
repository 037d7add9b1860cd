#!/usr/bin/env bash
# vcnav-cli phantom: .mha and DICOM outputs with their flight paths, determinism, --help, and bad
# arguments (exit 2 with one line on stderr).
set -euo pipefail
CLI=${VCNAV_CLI:?set VCNAV_CLI to the vcnav-cli executable}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT

fail() {
    echo "FAIL: $*" >&2
    exit 1
}
# run WANT_RC CMD...: runs CMD with stdout in $T/out and stderr in $T/err, checks the exit code.
run() {
    local want=$1
    shift
    local rc=0
    "$@" >"$T/out" 2>"$T/err" || rc=$?
    [ "$rc" -eq "$want" ] || fail "expected exit $want, got $rc: $* -- $(cat "$T/err")"
}
header() { # header FILE KEY: the value of a MetaImage header line
    grep -a -m1 "^$2 = " "$1" | sed "s/^$2 = //"
}
frames() { # number of frames in a path file
    grep -o '"eye"' "$1" | wc -l | tr -d ' '
}

# --help
run 0 "$CLI" phantom --help
grep -q "usage: vcnav-cli phantom pipe|colon|floating" "$T/out" || fail "--help prints no usage"

# Floating objects to .mha, path beside it.
run 0 "$CLI" phantom floating -o "$T/float.mha"
[ "$(header "$T/float.mha" DimSize)" = "101 101 201" ] || fail "floating DimSize: $(header "$T/float.mha" DimSize)"
[ "$(header "$T/float.mha" ElementSpacing)" = "1 1 1" ] || fail "floating spacing"
[ "$(header "$T/float.mha" Offset)" = "-50 -50 -100" ] || fail "floating origin: $(header "$T/float.mha" Offset)"
[ "$(header "$T/float.mha" ElementType)" = "MET_SHORT" ] || fail "floating element type"
[ -f "$T/float.path.json" ] || fail "no float.path.json beside the volume"
grep -q '"format": *"vcnav-path"' "$T/float.path.json" || fail "path file format"
[ "$(frames "$T/float.path.json")" = 105 ] || fail "floating path frames: $(frames "$T/float.path.json")"
grep -q "path: $T/float.path.json" "$T/out" || fail "stdout does not say where the path went"

# Pipe, downscaled (same geometry, 2 mm voxels), with the lumen mask.
run 0 "$CLI" phantom pipe -o "$T/pipe.mha" --scale 0.25 --lumen-out "$T/pipe_lumen.mha" --path-out "$T/p.json"
[ "$(header "$T/pipe.mha" DimSize)" = "128 128 27" ] || fail "pipe DimSize: $(header "$T/pipe.mha" DimSize)"
[ "$(header "$T/pipe.mha" ElementSpacing)" = "2 2 2" ] || fail "pipe spacing: $(header "$T/pipe.mha" ElementSpacing)"
[ "$(header "$T/pipe_lumen.mha" ElementType)" = "MET_UCHAR" ] || fail "lumen mask type"
[ "$(frames "$T/p.json")" = 232 ] || fail "pipe path frames"
[ ! -e "$T/pipe.path.json" ] || fail "--path-out was not honoured"

# Colon: deterministic for a seed, different for another seed; options reach the generator.
run 0 "$CLI" phantom colon -o "$T/c1.mha" --scale 0.4 --seed 5 --fluid --no-path
run 0 "$CLI" phantom colon -o "$T/c2.mha" --scale 0.4 --seed 5 --fluid --no-path
run 0 "$CLI" phantom colon -o "$T/c3.mha" --scale 0.4 --seed 6 --fluid --no-path
cmp -s "$T/c1.mha" "$T/c2.mha" || fail "same seed gave different volumes"
! cmp -s "$T/c1.mha" "$T/c3.mha" || fail "different seeds gave the same volume"
[ ! -e "$T/c1.path.json" ] || fail "--no-path wrote a path"
grep -q "tagged-fluid pools" "$T/out" || fail "--fluid not reported"
run 0 "$CLI" phantom colon -o "$T/ca.mha" --scale 0.4 --anisotropic --seed 5
[ "$(header "$T/ca.mha" ElementSpacing)" = "1.75 1.75 2.5" ] || fail "anisotropic spacing: $(header "$T/ca.mha" ElementSpacing)"

# DICOM series into a folder, the path inside it.
run_dicom() {
    local rc=0
    "$CLI" phantom floating -o "$T/dcm" --seed 3 >"$T/out" 2>"$T/err" || rc=$?
    if [ "$rc" -ne 0 ] && grep -q "not implemented" "$T/err"; then
        echo "SKIP: the DICOM writer is not in this build ($(cat "$T/err"))"
        return
    fi
    [ "$rc" -eq 0 ] || fail "DICOM output: exit $rc -- $(cat "$T/err")"
    [ -f "$T/dcm/path.json" ] || fail "no path.json in the DICOM folder"
    local n
    n=$(find "$T/dcm" -type f ! -name path.json | wc -l | tr -d ' ')
    [ "$n" = 201 ] || fail "DICOM folder holds $n slice files, expected 201"
    # Reading it back (when 'info' is in this build) gives the phantom's geometry.
    local irc=0
    "$CLI" info "$T/dcm" >"$T/info" 2>&1 || irc=$?
    if [ "$irc" -eq 0 ]; then
        grep -q "101" "$T/info" && grep -q "201" "$T/info" || fail "info on the DICOM phantom: $(cat "$T/info")"
    fi
    # A second series into the same (now non-empty) folder is refused.
    run 2 "$CLI" phantom floating -o "$T/dcm"
}
run_dicom

# Bad arguments: exit 2, one line on stderr.
bad() {
    run 2 "$CLI" phantom "$@"
    [ "$(wc -l <"$T/err")" -eq 1 ] || fail "expected one stderr line for: $* -- $(cat "$T/err")"
}
bad
bad colon
bad blob -o "$T/x.mha"
bad colon -o "$T/x.nii"
bad colon -o "$T/x.mha" --format nrrd
bad colon -o "$T/x.mha" --format dicom
bad colon -o "$T/xdir" --format mha
bad colon -o "$T/x.mha" --seed abc
bad colon -o "$T/x.mha" --seed -1
bad colon -o "$T/x.mha" --seed 99999999999999999999999
bad colon -o "$T/x.mha" --scale 0.1
bad colon -o "$T/x.mha" --scale nan
bad pipe -o "$T/x.mha" --scale 100
bad pipe -o "$T/x.mha" --fluid
bad floating -o "$T/x.mha" --anisotropic
bad floating -o "$T/x.mha" --scale 0.5
bad colon -o "$T/x.mha" --bogus
bad colon -o "$T/x.mha" --lumen-out "$T/l.nrrd"
bad colon -o "$T/x.mha" --no-path --path-out "$T/p.json"
bad floating -o "$T/float.mha/sub"
bad floating -o /nonexistent-vcnav-dir/x.mha
[ ! -e "$T/x.mha" ] || fail "a refused command wrote output"

# Outputs are checked before the generation and put in place together at the end.
. "$(dirname "$0")/lib/full_disk.sh"
mkdir "$T/isdir.mha"
bad colon --scale 0.3 -o "$T/x.mha" --lumen-out "$T/isdir.mha"
bad colon --scale 0.3 -o "$T/x.mha" --lumen-out "$T/none/l.mha"
bad colon --scale 0.3 -o "$T/x.mha" --path-out "$T/x.mha"
bad colon --scale 0.3 -o "$T/x.mha" --lumen-out "$T/./x.mha"
bad colon --scale 0.3 -o "$T/x.mha" --path-out "$T/none/p.json"
[ ! -e "$T/x.mha" ] && [ ! -e "$T/x.path.json" ] || fail "a refused command wrote output"
# A full disk: in the first DICOM slice (GDCM asserted there), then after every slice (in the
# path file): exit 2 with one line, and no folder, slice or temporary left behind.
for kib in 4 40; do
    rc=0
    full_disk "$kib" "$CLI" phantom colon --scale 0.3 -o "$T/full" >"$T/out" 2>"$T/err" || rc=$?
    [ "$rc" -eq 2 ] || fail "DICOM on a full disk ($kib KiB): exit $rc -- $(head -c 300 "$T/err")"
    [ "$(wc -l <"$T/err")" -eq 1 ] || fail "DICOM on a full disk: more than one line: $(cat "$T/err")"
    [ ! -e "$T/full" ] || fail "DICOM on a full disk ($kib KiB) left $(ls "$T/full" | wc -l) files in the folder"
    no_temporaries "$T"
done
grep -q "cannot write $T/full/path.json" "$T/err" || fail "the error does not name the path file: $(cat "$T/err")"
echo "phantom CLI: all checks passed"
