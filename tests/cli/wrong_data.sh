#!/usr/bin/env bash
# Issue 8: preprocessing, flying and rendering the wrong kind of data (a volume of one value, a
# CT without air, a single slice, a single voxel) either does something sensible (exit 0 with a
# warning) or fails with one line and exit code 2; never a crash (exit >= 128) or a hang.
set -euo pipefail
CLI=${VCNAV_CLI:?VCNAV_CLI must point to vcnav-cli}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

python3 - "$TMP" <<'PY'
import json, struct, sys
d = sys.argv[1]
def raw(name, dims, vals):
    open(f"{d}/{name}.raw", "wb").write(struct.pack("<%dh" % len(vals), *vals))
    json.dump({"dims": dims, "spacing": [1, 1, 1], "type": "int16", "byte_order": "little"},
              open(f"{d}/{name}.raw.json", "w"))
n = 24 * 24 * 24
raw("soft", [24, 24, 24], [40] * n)      # one value, no air (e.g. an MR-like or padded volume)
raw("air", [24, 24, 24], [-1000] * n)    # nothing but air: no body, so no lumen
raw("slice", [48, 48, 1], [-1000 if (i % 48 - 24) ** 2 + (i // 48 - 24) ** 2 < 64 else 40
                           for i in range(48 * 48)])
raw("voxel", [1, 1, 1], [0])
PY
cat >"$TMP/path.json" <<'JSON'
{"format": "vcnav-path", "version": 1, "fov_deg": 90,
 "frames": [{"t": 0, "eye": [5, 5, 5], "forward": [0, 0, 1], "up": [0, 1, 0]},
            {"t": 0.1, "eye": [5, 5, 6], "forward": [0, 0.1, 1], "up": [0, 1, 0]}]}
JSON

# rc must be 0 or 2; with 2 exactly one stderr line.
check() {
    local what=$1; shift
    local rc=0
    timeout 120 "$CLI" "$@" >"$TMP/out" 2>"$TMP/err" || rc=$?
    case $rc in
        0) ;;
        2) [ "$(wc -l <"$TMP/err")" -eq 1 ] || fail "$what: more than one error line: $(cat "$TMP/err")" ;;
        *) fail "$what: exit code $rc: $(head -c 300 "$TMP/err")" ;;
    esac
    echo "ok: $what (exit $rc) $(head -c 120 "$TMP/err")"
}

for v in soft air slice voxel; do
    f="$TMP/$v.raw"
    check "$v preprocess" preprocess "$f" -o "$TMP/pre-$v"
    check "$v fly" fly "$f" -o "$TMP/$v.path.json"
    for m in prc dfb leap oracle; do
        check "$v render $m" render "$f" --eye 3,3,0 --forward 0,0,1 --up 0,1,0 --size 24x16 --mode $m -o "$TMP/$v-$m.png"
    done
    check "$v bench" bench "$f" --path "$TMP/path.json" --size 16x16 --modes prc,dfb,leap,oracle
done
# A path frame outside the volume and a frame index beyond the path.
check "render frame out of range" render "$TMP/soft.raw" --path "$TMP/path.json" --frame 7 -o "$TMP/x.png"
echo "wrong_data.sh: ok"
