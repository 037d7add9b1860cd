#!/usr/bin/env bash
# vcnav's depth maps against an independent renderer (tests/cli/lib/depth_reference.py: pure
# Python after DESIGN.md sec. 2 and 3, its own MetaImage reader, camera, box entry and trilinear
# sampling, no code shared with vcnav) on a grid that no other test uses: 46 x 40 x 30 voxels of
# 0.9 x 1.2 x 1.6 mm turned 27 degrees about an oblique axis (a non-identity TransformMatrix),
# an air-filled box with balls and a bar inside. Every pixel's first hit must agree (one step
# apart only where the disputed sample's HU is within 1e-3 of the transfer function's zero
# edge): PRC from outside the grid (rays that enter the box late or miss it), DFB, and LEAP
# with reprojection (frames flown from 0, about 1 mm a frame: frames 3 and 5 come after turns of
# 17 degrees, frame 8 after 1; holes and new-object pixels among them); then the same on a
# DICOM series written by hand with a rectilinear z axis (below).
set -euo pipefail
CLI=${VCNAV_CLI:?VCNAV_CLI must point to vcnav-cli}
command -v python3 >/dev/null || { echo "depth_reference.sh: python3 is required (scripts/install-deps.sh installs it)"; exit 1; }
REF=$(dirname "$0")/lib/depth_reference.py
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

python3 "$REF" scene "$T"
# check VOLUME REFVOL DIR PATH FRAME MODE [reprojected]: vcnav renders VOLUME, the reference
# samples REFVOL (the .mha itself, or the series' truth.json); DIR holds tf.json and PATH.
check() {
    local vol=$1 ref=$2 dir=$3 path=$4 frame=$5 mode=$6
    "$CLI" render "$vol" --path "$dir/$path" --frame "$frame" --mode "$mode" --size 96x72 \
        --tf "$dir/tf.json" --step 0.4 -o "$T/img.png" --depth-out "$T/depth.mha" >"$T/out.txt" ||
        fail "render $vol, $path frame $frame $mode: $(cat "$T/out.txt")"
    if [ "${7:-}" = reprojected ]; then
        grep -q "fell back no" "$T/out.txt" || fail "LEAP fell back on frame $frame of $vol (the test wants it reprojected): $(cat "$T/out.txt")"
    fi
    echo -n "$(basename "$vol") $mode: "
    python3 "$REF" compare "$ref" "$dir/tf.json" "$dir/$path" "$frame" 0.4 "$T/depth.mha" ||
        fail "$mode frame $frame of $path on $vol disagrees with the independent renderer"
}
M=("$T/vol.mha" "$T/vol.mha" "$T")
check "${M[@]}" outside.json 0 prc
check "${M[@]}" path.json 4 dfb
check "${M[@]}" path.json 3 leap reprojected   # when written: 660 hole pixels, 60 new-object pixels
check "${M[@]}" path.json 5 leap reprojected   # 920 hole pixels, 23 new-object pixels
check "${M[@]}" path.json 8 leap reprojected

# A DICOM series written by hand (depth_reference.py scene-dicom: no DICOM library): pixel
# spacing 0.8 mm between rows and 1.1 between columns (a swap of PixelSpacing's two values would
# show), uneven slice gaps (a rectilinear z axis), an oblique ImageOrientationPatient, files
# shuffled. The reference samples its own copy of the grid, not the files read back.
python3 "$REF" scene-dicom "$T/d"
"$CLI" info "$T/d/dicom" >"$T/info.txt" || fail "info on the hand-written series: $(cat "$T/info.txt")"
grep -q "^grid: *rectilinear" "$T/info.txt" || fail "the uneven series is not read as rectilinear: $(cat "$T/info.txt")"
D=("$T/d/dicom" "$T/d/truth.json" "$T/d")
check "${D[@]}" path.json 0 prc
check "${D[@]}" path.json 5 leap reprojected   # when written: 520 hole pixels, 2 new-object pixels
check "${D[@]}" path.json 7 leap reprojected   # 396 hole pixels, 238 new-object pixels
echo "OK"
