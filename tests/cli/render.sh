#!/usr/bin/env bash
# vcnav-cli render: every mode on a small generated volume, --depth-out, --path with leap, and
# bad input (exit 2 with one line on stderr).
set -u
CLI=${VCNAV_CLI:?VCNAV_CLI must point at vcnav-cli}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# 24x16x16 voxels of 1 mm: air (-1000 HU) for x < 12, soft tissue (40 HU) for x >= 12.
for i in $(seq 12); do printf '\030\374'; done > "$T/row"   # -1000 little endian
for i in $(seq 12); do printf '\050\000'; done >> "$T/row"  # 40
for i in $(seq 16); do cat "$T/row"; done > "$T/slice"
{
  printf 'ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n'
  printf 'TransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = -500 -20 30\nElementSpacing = 1 1 1\n'
  printf 'DimSize = 24 16 16\nElementType = MET_SHORT\nElementDataFile = LOCAL\n'
  for i in $(seq 16); do cat "$T/slice"; done
} > "$T/vol.mha" || fail "could not write the test volume"
[ "$(stat -c %s "$T/vol.mha")" -gt 12288 ] || fail "test volume too small"

CAM="--eye -496,-12.5,37.5 --forward 1,0,0 --up 0,0,1"
for m in prc dfb leap oracle; do
  "$CLI" render "$T/vol.mha" $CAM --size 32x24 --mode $m -o "$T/$m.png" --depth-out "$T/$m.mha" > "$T/$m.txt" ||
    fail "render --mode $m exited $?"
  [ -s "$T/$m.png" ] || fail "no PNG for $m"
  [ -s "$T/$m.mha" ] || fail "no depth map for $m"
  grep -q "samples/ray" "$T/$m.txt" || fail "no statistics for $m"
done
cmp -s "$T/prc.png" "$T/dfb.png" || fail "DFB image differs from PRC"
cmp -s "$T/prc.png" "$T/oracle.png" || fail "ORACLE image differs from PRC"
cmp -s "$T/prc.mha" "$T/dfb.mha" || fail "DFB depth differs from PRC"

# A path flown with leap up to frame 2.
cat > "$T/path.json" <<'JSON'
{ "format": "vcnav-path", "version": 1, "space": "world-mm", "fov_deg": 70.0,
  "frames": [ { "t": 0.0, "eye": [-496, -12.5, 37.5], "forward": [1, 0, 0], "up": [0, 0, 1] },
              { "t": 0.1, "eye": [-495.5, -12.5, 37.5], "forward": [1, 0.02, 0], "up": [0, 0, 1] },
              { "t": 0.2, "eye": [-495, -12.4, 37.5], "forward": [1, 0.04, 0], "up": [0, 0, 1] } ] }
JSON
"$CLI" render "$T/vol.mha" --path "$T/path.json" --frame 2 --mode leap --size 64x48 -o "$T/leap2.png" > "$T/leap2.txt" ||
  fail "render --path --mode leap exited $?"
grep -q "fell back no" "$T/leap2.txt" || fail "leap over a path did not use its history: $(cat "$T/leap2.txt")"
"$CLI" render "$T/vol.mha" --path "$T/path.json" --frame 2 --mode prc --size 64x48 -o "$T/prc2.png" > /dev/null ||
  fail "render --path prc exited $?"

grep -q "usage: vcnav-cli render" <<<"$("$CLI" render --help)" || fail "--help"
expect2() {
  local what=$1; shift
  "$CLI" render "$@" > /dev/null 2> "$T/err.txt"
  local rc=$?
  [ $rc -eq 2 ] || fail "$what: exit $rc, expected 2"
  [ "$(wc -l < "$T/err.txt")" -eq 1 ] || fail "$what: expected one stderr line, got: $(cat "$T/err.txt")"
}
expect2 "no output" "$T/vol.mha" $CAM
expect2 "bad size" "$T/vol.mha" $CAM --size 0x10 -o "$T/x.png"
expect2 "bad mode" "$T/vol.mha" $CAM --mode fast -o "$T/x.png"
expect2 "bad step" "$T/vol.mha" $CAM --step -1 -o "$T/x.png"
expect2 "bad fov" "$T/vol.mha" $CAM --fov 180 -o "$T/x.png"
expect2 "frame out of range" "$T/vol.mha" --path "$T/path.json" --frame 3 -o "$T/x.png"
expect2 "path and eye" "$T/vol.mha" --path "$T/path.json" --frame 0 $CAM -o "$T/x.png"
expect2 "missing up" "$T/vol.mha" --eye 0,0,0 --forward 1,0,0 -o "$T/x.png"
expect2 "missing volume" "$T/none.mha" $CAM -o "$T/x.png"
expect2 "no volume" $CAM -o "$T/x.png"
expect2 "a value left out" "$T/vol.mha" $CAM --size -o "$T/x.png"
grep -q "option --size needs a value before -o" "$T/err.txt" || fail "value left out: $(cat "$T/err.txt")"
expect2 "three sizes" "$T/vol.mha" $CAM --size 64x64x64 -o "$T/x.png"
grep -q "expected WxH, got '64x64x64'" "$T/err.txt" || fail "three sizes: $(cat "$T/err.txt")"
expect2 "--series on a phantom" phantom:pipe $CAM --series 1.2.3 -o "$T/x.png"
grep -q "a phantom has none" "$T/err.txt" || fail "--series on a phantom: $(cat "$T/err.txt")"
expect2 "--series on a MetaImage volume" "$T/vol.mha" $CAM --series 1.2.3 -o "$T/x.png"
grep -q "not DICOM" "$T/err.txt" || fail "--series on .mha: $(cat "$T/err.txt")"
# A subnormal component is a number (the camera's vectors keep their direction however short).
"$CLI" render "$T/vol.mha" --eye -496,-12.5,37.5 --forward 1,1e-320,0 --up 0,0,1 --size 8x8 -o "$T/sub.png" >/dev/null ||
  fail "a subnormal --forward component was refused"

# Outputs (DESIGN.md sec. 6). A full disk in the middle of the PNG: exit 2, the earlier file kept.
. "$(dirname "$0")/lib/full_disk.sh"
BIG="--size 256x256 $CAM"
"$CLI" render "$T/vol.mha" $BIG -o "$T/r.png" > /dev/null || fail "render 256x256 exited $?"
cp "$T/r.png" "$T/r.before"
png_kib=$(( $(stat -c %s "$T/r.png") / 1024 ))
full_disk_render() { # full_disk_render WHAT KIB ARGS...: exit 2 with one line, r.png as before
  local what=$1 kib=$2; shift 2
  full_disk "$kib" "$CLI" render "$T/vol.mha" $BIG "$@" > /dev/null 2> "$T/err"
  local rc=$?
  [ $rc -eq 2 ] || fail "$what: exit $rc, expected 2 ($(head -c 300 "$T/err"))"
  [ "$(wc -l < "$T/err")" -eq 1 ] || fail "$what: expected one stderr line, got: $(cat "$T/err")"
  cmp -s "$T/r.png" "$T/r.before" || fail "$what: r.png was changed"
  no_temporaries "$T"
}
[ "$png_kib" -ge 2 ] || fail "the 256x256 PNG is too small ($png_kib KiB) to fill a disk in its middle"
full_disk_render "disk full in the PNG" $((png_kib / 2)) -o "$T/r.png"
grep -q "cannot write $T/r.png: File too large" "$T/err" || fail "the error does not name r.png: $(cat "$T/err")"
full_disk_render "disk full in a new PNG" $((png_kib / 2)) -o "$T/new.png"
[ ! -e "$T/new.png" ] || fail "a failed render left new.png"
# The depth map fails after the PNG was written: neither is put in place.
full_disk_render "disk full in the depth map" $((png_kib + 8)) -o "$T/r.png" --depth-out "$T/d.mha"
[ ! -e "$T/d.mha" ] || fail "a failed render left d.mha"
# Every output is checked before the work: nothing written when one cannot be.
mkdir "$T/isdir.mha"
expect2 "depth map in a missing folder" "$T/vol.mha" $CAM -o "$T/r.png" --depth-out "$T/none/d.mha"
expect2 "depth map onto a folder" "$T/vol.mha" $CAM -o "$T/r.png" --depth-out "$T/isdir.mha"
expect2 "depth map named .png" "$T/vol.mha" $CAM -o "$T/r.png" --depth-out "$T/d.png"
expect2 "same path twice" "$T/vol.mha" $CAM -o "$T/r.png" --depth-out "$T/r.png"
expect2 "image named .jpg" "$T/vol.mha" $CAM -o "$T/x.jpg"
expect2 "image named .mha" "$T/vol.mha" $CAM -o "$T/x.mha"
# An output that is a file the command reads: refused, the file kept (also through a link).
cp "$T/vol.mha" "$T/vol.before"
ln -s vol.mha "$T/link.mha"
ln "$T/path.json" "$T/hard.json"
expect2 "depth map onto the volume" "$T/vol.mha" $CAM -o "$T/r.png" --depth-out "$T/vol.mha"
grep -q "is the volume $T/vol.mha, which this command reads" "$T/err.txt" || fail "volume as output: $(cat "$T/err.txt")"
expect2 "depth map onto a link to the volume" "$T/vol.mha" $CAM -o "$T/r.png" --depth-out "$T/link.mha"
expect2 "depth map onto the volume, another spelling" "$T/./vol.mha" $CAM -o "$T/r.png" --depth-out "$T/../$(basename "$T")/vol.mha"
cp "$T/path.json" "$T/path.before"
mv "$T/path.json" "$T/path.png" && expect2 "image onto the --path file" "$T/vol.mha" --path "$T/path.png" --frame 0 -o "$T/path.png"
mv "$T/path.png" "$T/path.json"
rm "$T/hard.json" && ln "$T/path.json" "$T/hard.png" # a hard link: another name, the same file
expect2 "image onto a hard link to the --path file" "$T/vol.mha" --path "$T/path.json" --frame 0 -o "$T/hard.png"
grep -q "is the --path file" "$T/err.txt" || fail "hard link: $(cat "$T/err.txt")"
cmp -s "$T/vol.mha" "$T/vol.before" && cmp -s "$T/path.json" "$T/path.before" || fail "a refused render changed an input"
cmp -s "$T/r.png" "$T/r.before" || fail "a refused render changed r.png"
[ ! -e "$T/d.png" ] && [ ! -e "$T/x.jpg" ] && [ ! -e "$T/x.mha" ] || fail "a refused render wrote a file"
no_temporaries "$T"

# A FIFO given as a path or transfer function is refused at once, not read forever.
mkfifo "$T/fifo.json"
for opt in "--path $T/fifo.json --frame 0" "$CAM --tf $T/fifo.json"; do
  timeout 10 "$CLI" render "$T/vol.mha" $opt -o "$T/f.png" > /dev/null 2> "$T/err"
  rc=$?
  [ $rc -eq 2 ] || fail "render $opt (a FIFO): exit $rc, expected 2 (124: it blocked)"
  grep -q "fifo.json: not a regular file" "$T/err" || fail "FIFO: $(cat "$T/err")"
  [ "$(wc -l < "$T/err")" -eq 1 ] || fail "FIFO: more than one stderr line"
done
# Camera vectors whose length overflows or underflows keep their direction (a forward of
# (1e300, 1e300, 0) once fell back to +z without a word), and a path's own fov_deg is taken as
# the path reader allows it, (0, 180), where render once refused it as if --fov had been given.
"$CLI" render "$T/vol.mha" --eye 10,10,10 --forward 1,1,0.5 --up 0,0,1 --size 24x20 -o "$T/v1.png" > /dev/null || fail "plain vectors"
for f in 1e300,1e300,5e299 1e-160,1e-160,5e-161; do
  "$CLI" render "$T/vol.mha" --eye 10,10,10 --forward $f --up 0,0,1e300 --size 24x20 -o "$T/v2.png" > /dev/null || fail "--forward $f"
  cmp -s "$T/v1.png" "$T/v2.png" || fail "--forward $f renders another view than 1,1,0.5"
  rm "$T/v2.png"
done
python3 - "$T/fov.json" <<'PY'
import json, sys
json.dump({"format": "vcnav-path", "version": 1, "fov_deg": 0.5, "frames": [
    {"t": 0, "eye": [10, 10, 10], "forward": [1e-160, 0, 0], "up": [0, 0, 1]}]}, open(sys.argv[1], "w"))
PY
"$CLI" render "$T/vol.mha" --path "$T/fov.json" --frame 0 --size 24x20 -o "$T/v3.png" > "$T/out" 2>&1 || fail "a path with fov_deg 0.5: $(cat "$T/out")"
grep -q "fov 0.5" "$T/out" || fail "the path's fov was not used: $(cat "$T/out")"
echo "render CLI tests passed"
