#!/usr/bin/env python3
"""An independent first-hit depth renderer after DESIGN.md sec. 2 and 3, sharing no code with
vcnav: its own MetaImage reader and writer, transfer-function reader, camera, box entry and
trilinear sampling, in double precision, pure Python (no numpy).

  depth_reference.py scene OUT_DIR        writes OUT_DIR/vol.mha (an oblique, anisotropic grid
                                          with objects in an air-filled box), tf.json, path.json
  depth_reference.py scene-dicom OUT_DIR  writes OUT_DIR/dicom/ (a series written by hand, uneven
                                          slice gaps), truth.json + truth.raw (the grid as the
                                          reference samples it), tf.json, path.json
  depth_reference.py compare VOL TF PATH FRAME STEP DEPTH.mha [FOV]   (VOL: .mha or truth.json)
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
    coords = [[i * sp[a] for i in range(dims[a])] for a in range(nd)]
    return dims, coords, off, axes, vals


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


def dicom_element(group, elem, vr, value):
    """One data element, explicit VR little endian; strings padded to even length."""
    if isinstance(value, str):
        value = value.encode()
        value += (b"\0" if vr == "UI" else b" ") * (len(value) % 2)
    head = struct.pack("<HH", group, elem) + vr.encode()
    if vr in ("OB", "OW", "OF", "SQ", "UT", "UN"):
        return head + b"\0\0" + struct.pack("<I", len(value)) + value
    return head + struct.pack("<H", len(value)) + value


def write_dicom_slice(path, sop_uid, series_uid, number, ipp, iop, ps, rows, cols, pixels):
    ds = lambda *v: "\\".join("%.10g" % x for x in v)
    meta = (dicom_element(0x0002, 0x0001, "OB", b"\0\1") +
            dicom_element(0x0002, 0x0002, "UI", "1.2.840.10008.5.1.4.1.1.2") +
            dicom_element(0x0002, 0x0003, "UI", sop_uid) +
            dicom_element(0x0002, 0x0010, "UI", "1.2.840.10008.1.2.1") +
            dicom_element(0x0002, 0x0012, "UI", "1.2.826.0.1.3680043.9.7433.1"))
    body = b"".join([
        dicom_element(0x0008, 0x0016, "UI", "1.2.840.10008.5.1.4.1.1.2"),
        dicom_element(0x0008, 0x0018, "UI", sop_uid),
        dicom_element(0x0008, 0x0060, "CS", "CT"),
        dicom_element(0x0018, 0x0050, "DS", "1.5"),
        dicom_element(0x0018, 0x5100, "CS", "HFS"),
        dicom_element(0x0020, 0x000D, "UI", series_uid + ".9"),
        dicom_element(0x0020, 0x000E, "UI", series_uid),
        dicom_element(0x0020, 0x0013, "IS", str(number)),
        dicom_element(0x0020, 0x0032, "DS", ds(*ipp)),
        dicom_element(0x0020, 0x0037, "DS", ds(*iop)),
        dicom_element(0x0028, 0x0002, "US", struct.pack("<H", 1)),
        dicom_element(0x0028, 0x0004, "CS", "MONOCHROME2"),
        dicom_element(0x0028, 0x0010, "US", struct.pack("<H", rows)),
        dicom_element(0x0028, 0x0011, "US", struct.pack("<H", cols)),
        dicom_element(0x0028, 0x0030, "DS", ds(*ps)),
        dicom_element(0x0028, 0x0100, "US", struct.pack("<H", 16)),
        dicom_element(0x0028, 0x0101, "US", struct.pack("<H", 16)),
        dicom_element(0x0028, 0x0102, "US", struct.pack("<H", 15)),
        dicom_element(0x0028, 0x0103, "US", struct.pack("<H", 1)),
        dicom_element(0x0028, 0x1052, "DS", "0"),
        dicom_element(0x0028, 0x1053, "DS", "1"),
        dicom_element(0x7FE0, 0x0010, "OW", struct.pack("<%dh" % len(pixels), *pixels)),
    ])
    with open(path, "wb") as f:
        f.write(b"\0" * 128 + b"DICM" + dicom_element(0x0002, 0x0000, "UL", struct.pack("<I", len(meta))) + meta + body)


def scene_dicom(out):
    """A DICOM series written by hand (explicit VR little endian, no library): 40 columns x 34
    rows, pixel spacing 0.8 mm between rows and 1.1 mm between columns (PixelSpacing lists the
    row spacing first), 24 slices with uneven gaps (1.2, 2.0, 1.5 mm in turn: a rectilinear
    axis), an oblique ImageOrientationPatient, files in shuffled order. The same kind of
    scene as `scene`; truth.json and truth.raw hold the grid as the reference reads it (its
    own geometry, not parsed back from the files), and path.json a flight through it. Instance
    numbers run against the slices' order in space."""
    os.makedirs(os.path.join(out, "dicom"), exist_ok=True)
    cols, rows, nz = 40, 34, 24
    ps_row, ps_col = 0.8, 1.1
    gaps = [1.2, 2.0, 1.5]
    zc = [0.0]
    for k in range(nz - 1):
        zc.append(zc[-1] + gaps[k % 3])
    rot = rotation([0.2, 0.9, -0.4], 23.0)
    r_dir, c_dir = rot([1.0, 0.0, 0.0]), rot([0.0, 1.0, 0.0])
    n_dir = cross(r_dir, c_dir)
    origin = [-20.0, 14.0, -60.0]
    coords = [[i * ps_col for i in range(cols)], [j * ps_row for j in range(rows)], zc]
    ext = [c[-1] for c in coords]
    balls = [([12.0, 10.0, 12.0], 4.5), ([28.0, 17.0, 27.0], 5.0), ([20.0, 8.0, 30.0], 3.0)]
    rng = random.Random(11)
    vals = []
    for k in range(nz):
        for j in range(rows):
            for i in range(cols):
                p = [coords[0][i], coords[1][j], coords[2][k]]
                wall = min(min(p[q], ext[q] - p[q]) for q in range(3)) < 3.5
                inside = any(sum((p[q] - c[q]) ** 2 for q in range(3)) < r * r for c, r in balls)
                hu = 40 if (wall or inside) else -1000
                vals.append(int(hu + rng.randint(-15, 15)))
    series = "1.2.826.0.1.3680043.9.7433.%d" % rng.randint(10 ** 8, 10 ** 9)
    order = list(range(nz))
    rng.shuffle(order)
    for n, k in enumerate(order):
        ipp = [origin[q] + zc[k] * n_dir[q] for q in range(3)]
        # Instance numbers run against the slices' order in space: a reader must sort by the
        # position along the normal, not by InstanceNumber (nor by file name).
        write_dicom_slice(os.path.join(out, "dicom", "IM%04d" % n), "%s.%d" % (series, k + 1), series, nz - k,
                          ipp, r_dir + c_dir, [ps_row, ps_col], rows, cols, vals[k * rows * cols:(k + 1) * rows * cols])
    json.dump({"dims": [cols, rows, nz], "coords": coords, "origin": origin, "axes": [r_dir, c_dir, n_dir]},
              open(os.path.join(out, "truth.json"), "w"))
    open(os.path.join(out, "truth.raw"), "wb").write(struct.pack("<%dh" % len(vals), *vals))
    json.dump({"format": "vcnav-tf", "version": 1, "opacity_unit_mm": 1.0,
               "opacity": [[-1024, 0.0], [-600, 0.0], [-250, 0.7], [3071, 0.7]],
               "color": [[-1024, [0.9, 0.5, 0.4]], [3071, [1.0, 0.9, 0.8]]]},
              open(os.path.join(out, "tf.json"), "w"))
    world = lambda g: [origin[q] + r_dir[q] * g[0] + c_dir[q] * g[1] + n_dir[q] * g[2] for q in range(3)]
    wdir = lambda g: [r_dir[q] * g[0] + c_dir[q] * g[1] + n_dir[q] * g[2] for q in range(3)]
    frames = []
    for n in range(8):
        eye = [10.0 + 0.4 * n, 18.5, 10.0 + 0.45 * n]  # 0.6 mm a frame
        yaw = math.radians(20 + 8 * n + (4 if n % 2 else -4))  # turns of 0 and 16 degrees
        fwd = [math.cos(yaw), -0.3 * math.sin(yaw), math.sin(yaw) + 0.2]
        frames.append({"t": n / 10, "eye": world(eye), "forward": wdir(fwd), "up": wdir([0.0, 1.0, 0.1])})
    json.dump({"format": "vcnav-path", "version": 1, "space": "world-mm", "fov_deg": 75.0,
               "frames": frames}, open(os.path.join(out, "path.json"), "w"))


def read_truth(path):
    t = json.load(open(path))
    n = t["dims"][0] * t["dims"][1] * t["dims"][2]
    raw = open(os.path.join(os.path.dirname(path), "truth.raw"), "rb").read()
    return t["dims"], t["coords"], t["origin"], t["axes"], struct.unpack("<%dh" % n, raw)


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
    """Local space (DESIGN.md sec. 2): mm along the grid's axes from the origin, local =
    A^T (world - origin); grid line i of axis a at coords[a][i] - coords[a][0]; the box is
    [0, extent] per axis; trilinear interpolation is linear in each axis's coordinate between
    its two neighbouring grid lines (a rectilinear axis included)."""
    dims, coords, off, axes, vals = vol
    alpha, last_zero = opacity_fn(tf)
    nx, ny = dims[0], dims[1]
    loc = [[c - cs[0] for c in cs] for cs in coords]
    ext = [l[-1] for l in loc]
    def cell(a, x):  # index of the cell holding local coordinate x on axis a, and the fraction
        l = loc[a]
        lo, hi = 0, len(l) - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if l[mid] <= x:
                lo = mid
            else:
                hi = mid
        return lo, (x - l[lo]) / (l[lo + 1] - l[lo])
    def hu_at(g):  # g in local mm, inside [0, extent]
        (i0, fx), (j0, fy), (k0, fz) = cell(0, g[0]), cell(1, g[1]), cell(2, g[2])
        acc = 0.0
        for dz in (0, 1):
            for dy in (0, 1):
                for dx in (0, 1):
                    w = (fx if dx else 1 - fx) * (fy if dy else 1 - fy) * (fz if dz else 1 - fz)
                    acc += w * vals[(k0 + dz) * nx * ny + (j0 + dy) * nx + i0 + dx]
        return acc
    E = frame["eye"]
    F = norm(frame["forward"])
    U0 = frame["up"]
    U = norm([U0[q] - dot(U0, F) * F[q] for q in range(3)])
    R = cross(F, U)
    f = (H / 2) / math.tan(math.radians(fov) / 2)
    def to_local(p, point):
        v = [p[q] - off[q] for q in range(3)] if point else p
        return [dot(axes[a], v) for a in range(3)]
    e_loc = to_local(E, True)
    depth, hus = [], []
    for y in range(H):
        for x in range(W):
            a, b = ((x + 0.5) - W / 2) / f, ((y + 0.5) - H / 2) / f
            d = norm([F[q] + a * R[q] - b * U[q] for q in range(3)])
            d_loc = to_local(d, False)
            t_in, t_out = -math.inf, math.inf
            for q in range(3):
                if d_loc[q] == 0.0:
                    if not (0.0 <= e_loc[q] <= ext[q]):
                        t_in, t_out = 1.0, 0.0
                    continue
                t1, t2 = (0.0 - e_loc[q]) / d_loc[q], (ext[q] - e_loc[q]) / d_loc[q]
                t_in, t_out = max(t_in, min(t1, t2)), min(t_out, max(t1, t2))
            t0 = max(0.0, t_in)
            hit, trail = -1.0, []
            if t_in <= t_out and t_out >= 0.0:
                k = 0
                while True:
                    t = t0 + k * step
                    if t > t_out:
                        break
                    g = [min(max(e_loc[q] + t * d_loc[q], 0.0), ext[q]) for q in range(3)]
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
    vol = read_truth(vol_path) if vol_path.endswith(".json") else read_mha(vol_path)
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
        # Agreement: the depth map is float32 (a relative ulp of 6e-8) and the two computations
        # round differently in double, so 1e-4 mm plus 1e-6 relative; measured differences were
        # 4e-6 mm at most, while a t0 or sample-grid error of a few hundredths of a mm (a box
        # entry computed wrongly) shows.
        if abs(r - o) <= 1e-4 + 1e-6 * abs(r):
            continue
        # A tie: one step apart and the disputed sample's HU at the zero-opacity edge.
        if r >= 0 and o >= 0 and abs(abs(r - o) - step) <= 1e-4 + 1e-6 * abs(r):
            near = [h for t, h in trails[p] if abs(t - min(r, o)) <= 1e-4 + 1e-6 * abs(t)]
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
    elif sys.argv[1] == "scene-dicom":
        scene_dicom(sys.argv[2])
    elif sys.argv[1] == "compare":
        sys.exit(compare(sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5]), float(sys.argv[6]),
                         sys.argv[7], *(sys.argv[8:9])))
    else:
        sys.exit("usage: depth_reference.py scene OUT | compare VOL TF PATH FRAME STEP DEPTH.mha [FOV]")
