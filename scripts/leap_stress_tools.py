#!/usr/bin/env python3
"""Volumes and flights for scripts/leap-stress.sh (no third-party modules).

  leap_stress_tools.py thin IN.mha OUT.mha SX SY SZ
      keep every S-th voxel per axis of an uncompressed int16 MetaImage (the spacing is
      multiplied, the origin kept: the same anatomy on thicker slices)
  leap_stress_tools.py flight IN.json OUT.json [--frames A:B] [--stride N] [--reverse]
                       [--look-back] [--roll DEG]
      a flight made from a path file: frames A..B-1, every N-th, played backwards (the times
      kept increasing), looking the opposite way, the up vector rolled about the view axis by a
      further DEG every frame
  leap_stress_tools.py mm-per-frame PATH.json
      the eye's mean move between consecutive frames of a path file, in mm (2 decimals)
"""
import json
import math
import re
import sys


def thin(src, dst, sx, sy, sz):
    raw = open(src, "rb").read()
    key = b"ElementDataFile = LOCAL\n"
    i = raw.index(key) + len(key)
    hdr, data = raw[:i].decode(), raw[i:]
    if "MET_SHORT" not in hdr or "CompressedData = True" in hdr:
        sys.exit(f"thin: {src}: only uncompressed MET_SHORT MetaImages are supported")
    nx, ny, nz = map(int, re.search(r"DimSize = (.*)", hdr).group(1).split())
    sp = list(map(float, re.search(r"ElementSpacing = (.*)", hdr).group(1).split()))
    out = bytearray()
    for z in range(0, nz, sz):
        for y in range(0, ny, sy):
            row = data[2 * nx * (y + ny * z):2 * nx * (y + ny * z + 1)]
            out += row if sx == 1 else b"".join(row[2 * x:2 * x + 2] for x in range(0, nx, sx))
    dims = (len(range(0, nx, sx)), len(range(0, ny, sy)), len(range(0, nz, sz)))
    hdr = re.sub(r"DimSize = .*", "DimSize = %d %d %d" % dims, hdr)
    hdr = re.sub(r"ElementSpacing = .*", "ElementSpacing = %g %g %g" % (sp[0] * sx, sp[1] * sy, sp[2] * sz), hdr)
    with open(dst, "wb") as f:
        f.write(hdr.encode() + out)


def rotate(v, k, angle):  # Rodrigues: v about the unit axis k
    c, s = math.cos(angle), math.sin(angle)
    kv = sum(a * b for a, b in zip(k, v))
    cr = [k[1] * v[2] - k[2] * v[1], k[2] * v[0] - k[0] * v[2], k[0] * v[1] - k[1] * v[0]]
    return [v[i] * c + cr[i] * s + k[i] * kv * (1 - c) for i in range(3)]


def flight(src, dst, args):
    d = json.load(open(src))
    fr = d["frames"]
    opt = lambda name: args[args.index(name) + 1] if name in args else None
    if opt("--frames"):
        a, b = opt("--frames").split(":")
        fr = fr[int(a or 0):int(b) if b else None]
    if opt("--stride"):
        fr = fr[::int(opt("--stride"))]
    if "--reverse" in args:
        times = [f["t"] for f in fr]
        fr = fr[::-1]
        for f, t in zip(fr, times):
            f["t"] = t
    if "--look-back" in args:
        for f in fr:
            f["forward"] = [-x for x in f["forward"]]
    roll = float(opt("--roll") or 0.0)
    for n, f in enumerate(fr):
        norm = math.sqrt(sum(x * x for x in f["forward"]))
        axis = [x / norm for x in f["forward"]]
        f["up"] = rotate(f["up"], axis, math.radians(roll * n))
    if not fr:
        sys.exit(f"flight: {src}: no frames selected")
    d["frames"] = fr
    with open(dst, "w") as f:
        json.dump(d, f)


def mm_per_frame(src):
    fr = json.load(open(src))["frames"]
    moves = [math.dist(fr[i]["eye"], fr[i - 1]["eye"]) for i in range(1, len(fr))]
    print(round(sum(moves) / max(1, len(moves)), 2))


if __name__ == "__main__":
    if len(sys.argv) >= 7 and sys.argv[1] == "thin":
        thin(sys.argv[2], sys.argv[3], *map(int, sys.argv[4:7]))
    elif len(sys.argv) >= 4 and sys.argv[1] == "flight":
        flight(sys.argv[2], sys.argv[3], sys.argv[4:])
    elif len(sys.argv) == 3 and sys.argv[1] == "mm-per-frame":
        mm_per_frame(sys.argv[2])
    else:
        sys.exit(__doc__)
