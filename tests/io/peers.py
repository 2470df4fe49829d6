#!/usr/bin/python3
"""Independent readers and writers for the point-cloud tests (tests/io/peers_test.cpp).

  peers.py o3d-read FILE OUT.npy     Open3D reads FILE; OUT = n x 6 float64 (x y z r g b, colours 0-255)
  peers.py o3d-write DIR             Open3D writes o3d.{ply,ascii.ply,pcd,ascii.pcd,compressed.pcd} + o3d.npy
  peers.py las-read FILE OUT.npy     laspy reads FILE; OUT = n x 10 float64
                                     (x y z intensity classification return_number number_of_returns gps_time rgb)
  peers.py las-write DIR             laspy writes laspy_fmt{0,1,2,3,6,7,8}.las + the same .npy next to each

Exit status 3 when the peer's module is not installed (the test then skips, or fails under
UMWELT_REQUIRE_PEERS=1).
"""
import os
import sys

import numpy as np


def need(module):
    try:
        return __import__(module)
    except ImportError as e:
        print(f"peers.py: {e}", file=sys.stderr)
        sys.exit(3)


def o3d_read(path, out):
    o3d = need("open3d")
    pc = o3d.io.read_point_cloud(path)
    pts = np.asarray(pc.points, dtype=np.float64)
    cols = np.asarray(pc.colors, dtype=np.float64) * 255.0 if pc.has_colors() else np.zeros_like(pts)
    np.save(out, np.hstack([pts, cols]))


def o3d_write(d):
    o3d = need("open3d")
    rng = np.random.default_rng(5)
    pts = rng.uniform(-100, 100, (500, 3))
    cols = rng.integers(0, 256, (500, 3)).astype(np.float64)
    pc = o3d.geometry.PointCloud()
    pc.points = o3d.utility.Vector3dVector(pts)
    pc.colors = o3d.utility.Vector3dVector(cols / 255.0)
    ok = [
        o3d.io.write_point_cloud(os.path.join(d, "o3d.ply"), pc, write_ascii=False),
        o3d.io.write_point_cloud(os.path.join(d, "o3d.ascii.ply"), pc, write_ascii=True),
        o3d.io.write_point_cloud(os.path.join(d, "o3d.pcd"), pc, write_ascii=False),
        o3d.io.write_point_cloud(os.path.join(d, "o3d.ascii.pcd"), pc, write_ascii=True),
        o3d.io.write_point_cloud(os.path.join(d, "o3d.compressed.pcd"), pc, write_ascii=False, compressed=True),
    ]
    assert all(ok), ok
    np.save(os.path.join(d, "o3d.npy"), np.hstack([pts, cols]))


def las_columns(las):
    n = len(las.points)
    dims = set(las.point_format.dimension_names)
    rgb = np.zeros(n)
    if "red" in dims:
        r, g, b = (np.asarray(las[c], dtype=np.uint32) >> 8 for c in ("red", "green", "blue"))
        rgb = (r << 16 | g << 8 | b).astype(np.float64)
    t = np.asarray(las.gps_time, dtype=np.float64) if "gps_time" in dims else np.zeros(n)
    return np.column_stack([
        np.asarray(las.x, dtype=np.float64), np.asarray(las.y, dtype=np.float64), np.asarray(las.z, dtype=np.float64),
        np.asarray(las.intensity, dtype=np.float64), np.asarray(las.classification, dtype=np.float64),
        np.asarray(las.return_number, dtype=np.float64), np.asarray(las.number_of_returns, dtype=np.float64),
        t, rgb])


def las_read(path, out):
    laspy = need("laspy")
    np.save(out, las_columns(laspy.read(path)))


def las_write(d):
    laspy = need("laspy")
    rng = np.random.default_rng(9)
    n = 700
    for fmt in (0, 1, 2, 3, 6, 7, 8):
        header = laspy.LasHeader(point_format=fmt, version="1.2" if fmt < 6 else "1.4")
        header.scales = np.array([0.01, 0.001, 0.0001])
        header.offsets = np.array([1000.0, -50.0, 10.0])
        las = laspy.LasData(header)
        las.x = rng.uniform(900, 1100, n)
        las.y = rng.uniform(-100, 0, n)
        las.z = rng.uniform(0, 20, n)
        las.intensity = rng.integers(0, 65536, n)
        las.classification = rng.integers(0, 32, n)
        nr = rng.integers(1, 6, n)
        las.number_of_returns = nr
        las.return_number = np.minimum(rng.integers(1, 6, n), nr)
        if "gps_time" in las.point_format.dimension_names:
            las.gps_time = rng.uniform(0, 1e6, n)
        if "red" in las.point_format.dimension_names:
            for c in ("red", "green", "blue"):
                las[c] = rng.integers(0, 65536, n)
        path = os.path.join(d, f"laspy_fmt{fmt}.las")
        las.write(path)
        np.save(path[:-4] + ".npy", las_columns(laspy.read(path)))


if __name__ == "__main__":
    cmd, args = sys.argv[1], sys.argv[2:]
    {"o3d-read": o3d_read, "o3d-write": o3d_write, "las-read": las_read, "las-write": las_write}[cmd](*args)
