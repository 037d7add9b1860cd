#!/usr/bin/env python3
"""Input mutation campaign (the README, "Reliability"): every volume format vcnav reads, and a
DICOM series, damaged at random and opened with `vcnav-cli info` under a memory cap (6 GB of
address space) and a timeout (60 s). A run passes when vcnav exits 0 (the damage left a valid
file) or 2 with one line on stderr; anything else (a signal, a hang, exit 1, several lines) is
printed and the mutant kept in OUT/bad.

  scripts/input-mutation.py [--cli build/app/vcnav-cli] [--n 300] [--seed 1] [--dicom FOLDER] [--out DIR]

Volume files (9 x 7 x 5 voxels, written here): MetaImage, NRRD raw and gzip, NIfTI and
NIfTI.gz; per format N mutants: a header value replaced by an absurd one (0, -1, 1e30, nan, inf,
2^32+1, 65536^3, empty, junk), header bytes garbled, a line dropped, 16/32-bit fields set to
extremes, truncation. --dicom: N mutants of the folder's series, one slice damaged at a time
(bytes and fields in its first 4 KiB, a truncation, bytes anywhere). Exit 1 if any run failed.
"""
import argparse, gzip, os, random, shutil, struct, subprocess, sys, tempfile

RNG = random.Random(1)

NX, NY, NZ = 9, 7, 5
vox = b"".join(struct.pack("<h", (-1000 if (x + y + z) % 3 else 40)) for z in range(NZ) for y in range(NY) for x in range(NX))

def mha():
    h = ("ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
         "CompressedData = False\nTransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = -4 -3 -2\n"
         "CenterOfRotation = 0 0 0\nAnatomicalOrientation = RAI\nElementSpacing = 0.7 0.7 1.5\n"
         f"DimSize = {NX} {NY} {NZ}\nElementType = MET_SHORT\nElementDataFile = LOCAL\n")
    return h.encode() + vox

def nrrd(enc="raw"):
    data = vox if enc == "raw" else gzip.compress(vox)
    h = ("NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\n"
         f"sizes: {NX} {NY} {NZ}\nspace directions: (0.7,0,0) (0,0.7,0) (0,0,1.5)\n"
         f"kinds: domain domain domain\nendian: little\nencoding: {enc}\nspace origin: (-4,-3,-2)\n\n")
    return h.encode() + data

def nifti(gz=False):
    hdr = bytearray(348)
    struct.pack_into("<i", hdr, 0, 348)
    struct.pack_into("<8h", hdr, 40, 3, NX, NY, NZ, 1, 1, 1, 1)
    struct.pack_into("<h", hdr, 70, 4)      # datatype int16
    struct.pack_into("<h", hdr, 72, 16)     # bitpix
    struct.pack_into("<8f", hdr, 76, 1, 0.7, 0.7, 1.5, 0, 0, 0, 0)
    struct.pack_into("<f", hdr, 108, 352.0)  # vox_offset
    struct.pack_into("<f", hdr, 112, 1.0)   # scl_slope
    struct.pack_into("<b", hdr, 123, 10)    # xyzt_units mm
    struct.pack_into("<h", hdr, 252, 1)     # qform_code
    struct.pack_into("<h", hdr, 254, 1)     # sform_code
    struct.pack_into("<3f", hdr, 256, 0, 0, 0)  # quatern b c d
    struct.pack_into("<3f", hdr, 268, 4, 3, -2)  # qoffset
    struct.pack_into("<4f", hdr, 280, -0.7, 0, 0, 4)
    struct.pack_into("<4f", hdr, 296, 0, -0.7, 0, 3)
    struct.pack_into("<4f", hdr, 312, 0, 0, 1.5, -2)
    hdr[344:348] = b"n+1\0"
    data = bytes(hdr) + b"\0\0\0\0" + vox
    return gzip.compress(data) if gz else data

BASES = {"a.mha": mha(), "b.nrrd": nrrd(), "c.nrrd": nrrd("gzip"), "d.nii": nifti(), "e.nii.gz": nifti(True)}
ABSURD = [b"0", b"-1", b"1e30", b"nan", b"inf", b"-inf", b"4294967297", b"99999999", b"1e-30", b"", b"x", b"3000000000",
          b"2147483647", b"65536 65536 65536", b"1 1", b"9 7 5 3", b"-0"]

def mutate_text(data):
    """Replace one numeric token in the header (before the first blank line / binary)."""
    end = data.find(b"\n\n")
    if end < 0:
        end = data.find(b"ElementDataFile")
    head, tail = data[:end], data[end:]
    lines = head.split(b"\n")
    i = RNG.randrange(len(lines))
    line = lines[i]
    k = max(line.find(b"="), line.find(b":"))
    if k >= 0 and RNG.random() < 0.7:
        toks = line[k + 1:].split()
        if toks:
            j = RNG.randrange(len(toks))
            toks[j] = RNG.choice(ABSURD)
            line = line[:k + 1] + b" " + b" ".join(toks)
    else:
        line = bytes(RNG.randrange(256) if RNG.random() < 0.2 else c for c in line)
    lines[i] = line
    if RNG.random() < 0.1:
        del lines[RNG.randrange(len(lines))]
    return b"\n".join(lines) + tail

def mutate_bin(data, hdr_len):
    b = bytearray(data)
    for _ in range(RNG.randint(1, 4)):
        p = RNG.randrange(min(len(b), hdr_len))
        if RNG.random() < 0.5:
            b[p] = RNG.randrange(256)
        else:  # an absurd 32-bit value at a 2- or 4-aligned place
            p &= ~1
            v = RNG.choice([0, 0xFFFF, 0x7FFF, 0x8000, 0x7FFFFFFF, 0xFFFFFFFF, 0x7FC00000, 0x7F800000, 0xFF800000])
            b[p:p + 4] = struct.pack("<I", v)[: len(b[p:p + 4])]
    return bytes(b)

def mutants(name, data, n_each):
    for _ in range(n_each):
        kind = RNG.random()
        if name.endswith(".nii.gz"):
            raw = gzip.decompress(data)
            m = mutate_bin(raw, 352) if kind < 0.8 else raw[: RNG.randrange(len(raw))]
            yield (gzip.compress(m) if RNG.random() < 0.9 else gzip.compress(m)[: RNG.randrange(1, 200)])
        elif name.endswith(".nii"):
            yield mutate_bin(data, 352) if kind < 0.8 else data[: RNG.randrange(len(data))]
        else:
            if kind < 0.7:
                yield mutate_text(data)
            elif kind < 0.85:
                yield mutate_bin(data, len(data))
            else:
                yield data[: RNG.randrange(len(data))]


def run_info(cli, target, want_ok=False):
    """(problem or None, stderr lines) for `vcnav-cli info target`; want_ok: only exit 0 passes.
    Lines are split at newlines only (vcnav quotes damaged header values, which may hold other
    control characters). Exit 125: the memory cap could not be set (a lower hard limit)."""
    try:
        r = subprocess.run(["bash", "-c", 'ulimit -v 6000000 2>/dev/null || exit 125; exec "$0" info "$1"', cli, target],
                           capture_output=True, timeout=60)
        rc, err = r.returncode, r.stderr.decode(errors="replace").strip("\n").split("\n")
        err = [] if err == [""] else err
    except subprocess.TimeoutExpired:
        return "hung (over 60 s)", []
    if rc == 125:
        sys.exit("cannot set the 6 GB address-space cap (ulimit -v): a lower hard limit?")
    if want_ok and rc != 0:
        return "exit %d for an undamaged input" % rc, err
    if rc < 0:
        return "killed by signal %d" % -rc, err
    if rc not in (0, 2):
        return "exit %d" % rc, err
    if rc == 2 and len(err) != 1:
        return "%d stderr lines" % len(err), err
    return None, err


def dicom_mutants(folder, n):
    """(file name, damaged bytes, original bytes) for n damages of one slice each."""
    files = sorted(f for f in os.listdir(folder) if os.path.isfile(os.path.join(folder, f)))
    for _ in range(n):
        name = RNG.choice(files)
        orig = open(os.path.join(folder, name), "rb").read()
        b = bytearray(orig)
        k = RNG.random()
        if k < 0.6:
            for _ in range(RNG.randint(1, 6)):
                p = RNG.randrange(min(len(b), 4096))
                if RNG.random() < 0.5:
                    b[p] = RNG.randrange(256)
                else:
                    v = RNG.choice([0, 0xFFFF, 0x7FFF, 0x8000, 0xFFFFFFFF, 0x7FFFFFFF, 0x80000000, 0xFFFFFFFE])
                    b[p:p + 4] = struct.pack("<I", v)[:len(b[p:p + 4])]
        elif k < 0.8:
            b = b[:RNG.randrange(len(b))]
        else:
            for _ in range(RNG.randint(1, 20)):
                p = RNG.randrange(len(b))
                b[p] = RNG.randrange(256)
        yield name, bytes(b), orig


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", default="build/app/vcnav-cli")
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--dicom")
    ap.add_argument("--out")
    a = ap.parse_args()
    RNG.seed(a.seed)
    cli = os.path.realpath(a.cli)
    out = a.out or tempfile.mkdtemp(prefix="vcnav-mutation-")
    work, badd = os.path.join(out, "work"), os.path.join(out, "bad")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    os.makedirs(badd, exist_ok=True)
    total = bad = 0
    def judge(label, target, keep_name, data):
        nonlocal total, bad
        total += 1
        problem, err = run_info(cli, target)
        if problem:
            bad += 1
            open(os.path.join(badd, keep_name), "wb").write(data)
            print("%s: %s: %s" % (label, problem, " | ".join(err)[:300]), flush=True)
    if a.dicom:
        series = os.path.join(work, "series")
        os.makedirs(series)
        for f in os.listdir(a.dicom):  # the folder's files (a series' slices), not its subfolders
            if os.path.isfile(os.path.join(a.dicom, f)):
                shutil.copy2(os.path.join(a.dicom, f), series)
        problem, err = run_info(cli, series, want_ok=True)
        if problem:
            sys.exit("the undamaged series %s fails: %s: %s" % (a.dicom, problem, " ".join(err)))
        for i, (name, data, orig) in enumerate(dicom_mutants(series, a.n)):
            open(os.path.join(series, name), "wb").write(data)
            judge("%s #%d (%s)" % (a.dicom, i, name), series, "%d-%s" % (i, name), data)
            open(os.path.join(series, name), "wb").write(orig)
    else:
        for name, data in BASES.items():
            path = os.path.join(work, name)
            open(path, "wb").write(data)
            problem, err = run_info(cli, path, want_ok=True)
            if problem:
                sys.exit("the undamaged %s fails: %s: %s" % (name, problem, " ".join(err)))
            for i, m in enumerate(mutants(name, data, a.n)):
                open(path, "wb").write(m)
                judge("%s #%d" % (name, i), path, "%d-%s" % (i, name), m)
    print("%d mutants, %d failed (%s)" % (total, bad, out))
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
