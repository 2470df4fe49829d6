#!/usr/bin/python3
"""Writes small seed files for the point-cloud fuzz targets (CI makes them; none are committed).

  point_cloud_seeds.py DIR    ->  DIR/ply/*, DIR/pcd/*, DIR/las/*
"""
import os
import struct
import sys

POINTS = [(1.5, -2.0, 3.25, 10.0, 2, 0x102030), (float("nan"), 0.0, 1.0, 5.0, 1, 0xffffff), (-7.0, 8.5, 0.0, 0.5, 7, 0)]


def ply(fmt):
    head = (f"ply\nformat {fmt} 1.0\ncomment seed\nelement vertex {len(POINTS)}\n"
            "property float x\nproperty float y\nproperty double z\nproperty float intensity\n"
            "property uint label\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n")
    if fmt == "ascii":
        body = "".join(f"{x} {y} {z} {i} {l} {c >> 16} {c >> 8 & 255} {c & 255}\n" for x, y, z, i, l, c in POINTS)
        return (head + body).encode()
    e = "<" if fmt == "binary_little_endian" else ">"
    return head.encode() + b"".join(
        struct.pack(e + "ffdfIBBB", x, y, z, i, l, c >> 16, c >> 8 & 255, c & 255) for x, y, z, i, l, c in POINTS)


def ply_faces(fmt, bad):
    """Vertices, then a face element after them (checked to the end of the file); `bad`: a negative list count."""
    head = (f"ply\nformat {fmt} 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 2\nproperty list char int vertex_indices\nend_header\n")
    counts = (3, -1 if bad else 3)
    if fmt == "ascii":
        body = "0 0 0\n1 0 0\n0 1 0\n" + "".join(f"{n} 0 1 2\n" for n in counts)
        return (head + body).encode()
    verts = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    return head.encode() + verts + b"".join(struct.pack("<b3i", n, 0, 1, 2) for n in counts)


def pcd(kind):
    head = (f"# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity label rgb\nSIZE 4 4 4 4 4 4\nTYPE F F F F U U\n"
            f"COUNT 1 1 1 1 1 1\nWIDTH {len(POINTS)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(POINTS)}\n"
            f"DATA {kind}\n").encode()
    if kind == "ascii":
        return head + "".join(f"{x} {y} {z} {i} {l} {c}\n" for x, y, z, i, l, c in POINTS).encode()
    if kind == "binary":
        return head + b"".join(struct.pack("<ffffII", *p) for p in POINTS)
    # binary_compressed: fields one after the other, as LZF literal runs (valid, if not small).
    cols = [b"".join(struct.pack("<" + t, p[k]) for p in POINTS) for k, t in enumerate("ffffII")]
    plain = b"".join(cols)
    packed = b"".join(bytes([len(plain[i:i + 32]) - 1]) + plain[i:i + 32] for i in range(0, len(plain), 32))
    return head + struct.pack("<II", len(packed), len(plain)) + packed


def las(fmt, minor):
    rec = {0: 20, 1: 28, 3: 34, 6: 30, 7: 36}[fmt]
    hsize = 375 if minor == 4 else 227
    h = bytearray(hsize)
    h[0:4] = b"LASF"
    h[24], h[25] = 1, minor
    struct.pack_into("<HIIBHI", h, 94, hsize, hsize, 0, fmt, rec, len(POINTS) if fmt < 6 else 0)
    struct.pack_into("<6d", h, 131, 0.01, 0.01, 0.01, 100.0, 200.0, 0.0)
    if minor == 4:
        struct.pack_into("<Q", h, 247, len(POINTS))
    body = b""
    for k, (x, y, z, i, l, c) in enumerate(POINTS):
        x = 0.0 if x != x else x
        p = bytearray(rec)
        struct.pack_into("<iiiH", p, 0, int(x * 100), int(y * 100), int(z * 100), int(i))
        if fmt < 6:
            p[14], p[15] = 1 | (1 << 3), l
            if fmt in (1, 3):
                struct.pack_into("<d", p, 20, 1000.0 + k)
            if fmt == 3:
                struct.pack_into("<HHH", p, 28, (c >> 16) * 257, (c >> 8 & 255) * 257, (c & 255) * 257)
        else:
            p[14], p[16] = 1 | (2 << 4), l
            struct.pack_into("<d", p, 22, 1000.0 + k)
            if fmt == 7:
                struct.pack_into("<HHH", p, 30, (c >> 16) * 257, (c >> 8 & 255) * 257, (c & 255) * 257)
        body += bytes(p)
    return bytes(h) + body


def main(out):
    seeds = {
        "ply": {**{f"{f}.ply": ply(f) for f in ("ascii", "binary_little_endian", "binary_big_endian")},
                **{f"{f}_faces{'_bad' if bad else ''}.ply": ply_faces(f, bad)
                   for f in ("ascii", "binary_little_endian") for bad in (False, True)}},
        "pcd": {f"{k}.pcd": pcd(k) for k in ("ascii", "binary", "binary_compressed")},
        "las": {f"fmt{f}_1{m}.las": las(f, m) for f, m in ((0, 2), (1, 2), (3, 3), (6, 4), (7, 4))},
    }
    for kind, files in seeds.items():
        os.makedirs(os.path.join(out, kind), exist_ok=True)
        for name, data in files.items():
            with open(os.path.join(out, kind, name), "wb") as f:
                f.write(data)


if __name__ == "__main__":
    main(sys.argv[1])
