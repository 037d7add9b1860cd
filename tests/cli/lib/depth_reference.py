#!/usr/bin/env python3
"""An independent first-hit depth renderer after DESIGN.md sec. 2 and 3, sharing no code with
vcnav: its own MetaImage reader and writer, transfer-function reader, camera, box entry and
trilinear sampling, in double precision, pure Python (no numpy).

  depth_reference.py scene OUT_DIR        writes OUT_DIR/vol.mha (an oblique, anisotropic grid
                                          with objects in an air-filled box), tf.json, path.json
  depth_reference.py compare VOL TF PATH FRAME STEP DEPTH.mha [FOV]
                                          renders FRAME's first-hit depth map at DEPTH.mha's size
                                          and compares it with DEPTH.mha (vcnav's); exit 1 on a
                                          disagreement that is not a tie (below)

Conventions (DESIGN.md): world = origin + Direction * (i*sx, j*sy, k*sz), the Direction's
columns the i, j, k axes (MetaImage's TransformMatrix lists them one after another, as ITK reads
it); focal length f = (H/2)/tan(fov/2); the ray of pixel (i,j) is normalize(F + ((i+0.5)-W/2)/f R
- ((j+0.5)-H/2)/f U) with U re-orthogonalised against F and R = F x U; samples at t_k = t0 +
k*step, t0 = max(0, the entry into the grid's box [0, n-1] per axis), to the box's exit; the
first hit is the first t_k whose trilinear HU has opacity > 0; depth -1 where none.

A tie: the first hits differ by one step and the sample between them lies within TIE_HU of the
transfer function's last zero-opacity HU (where float and double may classify it differently).
"""
import json, math, os, random, struct, sys

TIE_HU = 1e-3


def read_mha(path):
    data = open(path, "rb").read()
    hdr, pos = {}, 0
    while True:
        end = data.index(b"\n", pos)
        line = data[pos:end].decode()
        pos = end + 1
        key, _, val = line.partition("=")
        hdr[key.strip()] = val.strip()
        if key.strip() == "ElementDataFile":
            break
    assert hdr["ElementDataFile"] == "LOCAL" and hdr.get("CompressedData", "False") == "False"
    dims = [int(v) for v in hdr["DimSize"].split()]
    n = 1
    for d in dims:
        n *= d
    fmt = {"MET_SHORT": "h", "MET_FLOAT": "f"}[hdr["ElementType"]]
    vals = struct.unpack("<%d%s" % (n, fmt), data[pos:pos + n * struct.calcsize(fmt)])
    sp = [float(v) for v in hdr.get("ElementSpacing", " ".join(["1"] * len(dims))).split()]
    off = [float(v) for v in hdr.get("Offset", " ".join(["0"] * len(dims))).split()]
    tm = [float(v) for v in hdr.get("TransformMatrix", "1 0 0 0 1 0 0 0 1").split()]
    nd = len(dims)
    axes = [tm[a * nd:(a + 1) * nd] for a in range(nd)]  # axis a's direction
    return dims, sp, off, axes, vals


def write_mha(path, dims, sp, off, axes, vals):
    hdr = ("ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
           "CompressedData = False\nTransformMatrix = %s\nOffset = %s\nElementSpacing = %s\n"
           "DimSize = %s\nElementType = MET_SHORT\nElementDataFile = LOCAL\n") % (
        " ".join("%.17g" % c for a in axes for c in a), " ".join("%.17g" % v for v in off),
        " ".join("%.17g" % v for v in sp), " ".join(str(d) for d in dims))
    with open(path, "wb") as f:
        f.write(hdr.encode())
        f.write(struct.pack("<%dh" % len(vals), *vals))


def norm(v):
    l = math.sqrt(sum(c * c for c in v))
    return [c / l for c in v]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def rotation(axis, deg):
    k = norm(axis)
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    def rot(v):  # Rodrigues
        kv = cross(k, v)
        kd = dot(k, v)
        return [v[q] * c + kv[q] * s + k[q] * kd * (1 - c) for q in range(3)]
    return rot


def scene(out):
    """An oblique box of air (-1000 HU) in a soft-tissue shell (+40 HU), three balls and a bar
    inside, on a 46 x 40 x 30 grid of 0.9 x 1.2 x 1.6 mm voxels turned by 27 degrees about an
    oblique axis; a flight of 10 frames through it, turning by 1 and 17 degrees in turn."""
    os.makedirs(out, exist_ok=True)
    dims, sp = [46, 40, 30], [0.9, 1.2, 1.6]
    rot = rotation([0.3, -0.5, 0.8], 27.0)
    axes = [rot(e) for e in ([1, 0, 0], [0, 1, 0], [0, 0, 1])]
    off = [12.5, -31.25, 7.0]
    ext = [(d - 1) * s for d, s in zip(dims, sp)]  # grid-frame extent, mm
    balls = [([14.0, 17.0, 20.0], 5.0), ([27.0, 30.0, 28.0], 3.5), ([30.0, 12.0, 14.0], 6.0)]
    rng = random.Random(7)
    vals = []
    for k in range(dims[2]):
        for j in range(dims[1]):
            for i in range(dims[0]):
                p = [i * sp[0], j * sp[1], k * sp[2]]
                wall = min(min(p[q], ext[q] - p[q]) for q in range(3)) < 4.0
                inside = any(sum((p[q] - c[q]) ** 2 for q in range(3)) < r * r for c, r in balls)
                bar = abs(p[0] - 22.0) < 2.0 and abs(p[2] - 33.0) < 2.5
                hu = 40 if (wall or inside or bar) else -1000
                vals.append(int(hu + rng.randint(-15, 15)))
    write_mha(os.path.join(out, "vol.mha"), dims, sp, off, axes, vals)
    json.dump({"format": "vcnav-tf", "version": 1, "opacity_unit_mm": 1.0,
               "opacity": [[-1024, 0.0], [-600, 0.0], [-250, 0.7], [3071, 0.7]],
               "color": [[-1024, [0.9, 0.5, 0.4]], [3071, [1.0, 0.9, 0.8]]]},
              open(os.path.join(out, "tf.json"), "w"))
    def world(g):  # grid-frame mm to world
        return [off[q] + sum(axes[a][q] * g[a] for a in range(3)) for q in range(3)]
    def wdir(g):
        return [sum(axes[a][q] * g[a] for a in range(3)) for q in range(3)]
    frames = []
    for n in range(10):
        eye = [9.0 + 0.9 * n, 26.0 - 0.3 * n, 10.0 + 0.4 * n]  # 1 mm a frame
        yaw = math.radians(-30 + 9 * n + (4 if n % 2 else -4))  # turns of 1 and 17 degrees
        fwd = [math.cos(yaw), math.sin(yaw) * 0.6, math.sin(yaw) * 0.8 + 0.25]
        up = [0.1, -0.2, 1.0]
        frames.append({"t": n / 10, "eye": world(eye), "forward": wdir(fwd), "up": wdir(up)})
    json.dump({"format": "vcnav-path", "version": 1, "space": "world-mm", "fov_deg": 80.0,
               "frames": frames}, open(os.path.join(out, "path.json"), "w"))
    # From outside the grid's box, looking at a corner of it: rays enter the box at t0 > 0 or
    # miss it (depth -1).
    outside = [{"t": 0, "eye": world([-30.0, -25.0, 60.0]), "forward": wdir([1.0, 0.8, -0.9]),
                "up": wdir([0.0, 0.0, 1.0])}]
    json.dump({"format": "vcnav-path", "version": 1, "space": "world-mm", "fov_deg": 60.0,
               "frames": outside}, open(os.path.join(out, "outside.json"), "w"))


def opacity_fn(tf):
    pts = tf["opacity"]
    last_zero = max(h for h, a in pts if a == 0.0 and all(a2 == 0.0 for h2, a2 in pts if h2 <= h))
    def alpha(hu):
        if hu <= pts[0][0]:
            return pts[0][1]
        for (h0, a0), (h1, a1) in zip(pts, pts[1:]):
            if hu <= h1:
                return a0 + (a1 - a0) * (hu - h0) / (h1 - h0) if h1 > h0 else a1
        return pts[-1][1]
    return alpha, last_zero


def render_depth(vol, tf, frame, fov, W, H, step):
    dims, sp, off, axes, vals = vol
    alpha, last_zero = opacity_fn(tf)
    nx, ny = dims[0], dims[1]
    def hu_at(g):  # g in index coordinates, inside [0, n-1]
        i0 = [min(int(math.floor(g[q])), dims[q] - 2) for q in range(3)]
        fr = [g[q] - i0[q] for q in range(3)]
        acc = 0.0
        for dz in (0, 1):
            for dy in (0, 1):
                for dx in (0, 1):
                    w = (fr[0] if dx else 1 - fr[0]) * (fr[1] if dy else 1 - fr[1]) * (fr[2] if dz else 1 - fr[2])
                    acc += w * vals[(i0[2] + dz) * nx * ny + (i0[1] + dy) * nx + i0[0] + dx]
        return acc
    E = frame["eye"]
    F = norm(frame["forward"])
    U0 = frame["up"]
    U = norm([U0[q] - dot(U0, F) * F[q] for q in range(3)])
    R = cross(F, U)
    f = (H / 2) / math.tan(math.radians(fov) / 2)
    # the eye and directions in index coordinates: g = (A^T (p - origin)) / spacing
    def to_index(p, point):
        v = [p[q] - off[q] for q in range(3)] if point else p
        return [dot(axes[a], v) / sp[a] for a in range(3)]
    e_idx = to_index(E, True)
    depth, hus = [], []
    for y in range(H):
        for x in range(W):
            a, b = ((x + 0.5) - W / 2) / f, ((y + 0.5) - H / 2) / f
            d = norm([F[q] + a * R[q] - b * U[q] for q in range(3)])
            d_idx = to_index(d, False)
            t_in, t_out = -math.inf, math.inf
            for q in range(3):
                if d_idx[q] == 0.0:
                    if not (0.0 <= e_idx[q] <= dims[q] - 1):
                        t_in, t_out = 1.0, 0.0
                    continue
                t1, t2 = (0.0 - e_idx[q]) / d_idx[q], (dims[q] - 1 - e_idx[q]) / d_idx[q]
                t_in, t_out = max(t_in, min(t1, t2)), min(t_out, max(t1, t2))
            t0 = max(0.0, t_in)
            hit, trail = -1.0, []
            if t_in <= t_out and t_out >= 0.0:
                k = 0
                while True:
                    t = t0 + k * step
                    if t > t_out:
                        break
                    g = [min(max(e_idx[q] + t * d_idx[q], 0.0), dims[q] - 1.0) for q in range(3)]
                    h = hu_at(g)
                    trail.append((t, h))
                    if alpha(h) > 0.0:
                        hit = t
                        break
                    k += 1
            depth.append(hit)
            hus.append(trail[-3:])
    return depth, hus, last_zero


def compare(vol_path, tf_path, path_path, frame_no, step, depth_path, fov=None):
    vol = read_mha(vol_path)
    tf = json.load(open(tf_path))
    path = json.load(open(path_path))
    frame = path["frames"][frame_no]
    fov = float(fov) if fov is not None else float(path.get("fov_deg", 90.0))
    ddims, _, _, _, ours = read_mha(depth_path)
    W, H = ddims[0], ddims[1]
    ref, trails, last_zero = render_depth(vol, tf, frame, fov, W, H, step)
    hits = sum(1 for d in ref if d >= 0)
    bad, ties = [], 0
    for p, (r, o) in enumerate(zip(ref, ours)):
        if abs(r - o) <= 1e-3 * max(1.0, abs(r)):
            continue
        # A tie: one step apart and the disputed sample's HU at the zero-opacity edge.
        if r >= 0 and o >= 0 and abs(abs(r - o) - step) <= 1e-3:
            near = [h for t, h in trails[p] if abs(t - min(r, o)) <= 1e-3]
            if near and abs(near[0] - last_zero) <= TIE_HU:
                ties += 1
                continue
        bad.append((p % W, p // W, r, o))
    print("frame %d: %dx%d, %d of %d pixels hit, %d agree, %d ties, %d disagree" % (
        frame_no, W, H, hits, W * H, W * H - len(bad) - ties, ties, len(bad)))
    for x, y, r, o in bad[:10]:
        print("  pixel (%d,%d): reference %.4f mm, vcnav %.4f mm" % (x, y, r, o))
    if hits < W * H // 4:
        print("FAIL: the scene's frame hits too little to test anything")
        return 1
    return 1 if bad else 0


if __name__ == "__main__":
    if sys.argv[1] == "scene":
        scene(sys.argv[2])
    elif sys.argv[1] == "compare":
        sys.exit(compare(sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5]), float(sys.argv[6]),
                         sys.argv[7], *(sys.argv[8:9])))
    else:
        sys.exit("usage: depth_reference.py scene OUT | compare VOL TF PATH FRAME STEP DEPTH.mha [FOV]")
