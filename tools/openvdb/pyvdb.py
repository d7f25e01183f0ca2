#!/usr/bin/python3
"""OpenVDB 10's own view of .vdb files, through pyopenvdb (Debian's /usr/bin/python3).

    pyvdb.py dump FILE.vdb OUT.bin     every active value of every float grid, as OpenVDB reads it
    pyvdb.py make DIR                  write test files with OpenVDB's own writer into DIR
    pyvdb.py rewrite IN.vdb OUT.vdb [--half]   read with OpenVDB, write again (blosc, its default)
    pyvdb.py dumpvec FILE.vdb OUT.bin  every active value of every vec3s grid
    pyvdb.py makevec DIR               write vec3s test files with OpenVDB's own writer

The dump is little-endian binary, per float grid:
    u32 name length, name bytes, u64 record count, records of
    (i32 x0, y0, z0, x1, y1, z1, f32 value)   -- x0..x1 inclusive; a voxel has x0 == x1
A vector dump is the same with records of (6 × i32, 3 × f32 x, y, z).
The gasvdb interop tests compare these with gasvdb's own reader.
"""
import struct
import sys

import pyopenvdb as vdb


def dump(path, out):
    grids, _ = vdb.readAll(path)
    with open(out, "wb") as f:
        for g in grids:
            if g.valueTypeName != "float":
                continue
            name = g.name.encode()
            records = []
            for item in g.iterOnValues():
                (x0, y0, z0), (x1, y1, z1) = item["min"], item["max"]
                records.append(struct.pack("<6if", x0, y0, z0, x1, y1, z1, item["value"]))
            f.write(struct.pack("<I", len(name)) + name + struct.pack("<Q", len(records)))
            f.write(b"".join(records))


def dumpvec(path, out):
    grids, _ = vdb.readAll(path)
    with open(out, "wb") as f:
        for g in grids:
            if g.valueTypeName != "vec3s":
                continue
            name = g.name.encode()
            records = []
            for item in g.iterOnValues():
                (x0, y0, z0), (x1, y1, z1) = item["min"], item["max"]
                records.append(struct.pack("<6i3f", x0, y0, z0, x1, y1, z1, *item["value"]))
            f.write(struct.pack("<I", len(name)) + name + struct.pack("<Q", len(records)))
            f.write(b"".join(records))


def makevec(d):
    """Vec3s files OpenVDB writes itself: leaves with varied vectors and inactive values
    (selection codes), tiles at every level, blosc and half."""
    g = vdb.Vec3SGrid()
    g.name = "vel"
    acc = g.getAccessor()
    for i in range(-12, 12):
        for j in range(0, 20):
            for k in range(-4, 9):
                if (i + j + k) % 3 == 0:
                    acc.setValueOn((i, j, k), (0.1 * i, 0.05 * j, -0.2 * k))
                elif (i * j) % 7 == 1:
                    acc.setValueOff((i, j, k), (-0.5, 0.25, 1.0))
    g.fill((256, 0, 0), (263, 7, 7), (1.0, 2.0, 3.0), True)
    g.fill((512, 0, 0), (639, 127, 127), (0.0, -1.0, 0.5), True)
    g.fill((-4096, 0, 0), (-1, 4095, 4095), (4.0, 0.0, -4.0), True)
    g.transform = vdb.createLinearTransform(voxelSize=0.05)
    vdb.write(d + "/vel_blosc.vdb", grids=[g])
    g.saveFloatAsHalf = True
    vdb.write(d + "/vel_half_blosc.vdb", grids=[g])


def field(i, j, k):
    return 0.25 + 0.5 * ((i * 7 + j * 3 + k * 5) % 17) / 17.0


def make(d):
    """Files OpenVDB writes itself: leaves, tiles at every level, several transforms, half."""
    # Leaves with varied values and an inactive-value pattern, blosc (OpenVDB's default).
    g = vdb.FloatGrid()
    g.name = "density"
    g.gridClass = vdb.GridClass.FOG_VOLUME
    acc = g.getAccessor()
    for i in range(-20, 20):
        for j in range(0, 30):
            for k in range(-5, 12):
                if (i * i + (j - 15) ** 2 + k * k) < 300:
                    acc.setValueOn((i, j, k), field(i, j, k))
    g.transform = vdb.createLinearTransform(voxelSize=0.05)
    vdb.write(d + "/leaves_blosc.vdb", grids=[g])
    g.saveFloatAsHalf = True
    vdb.write(d + "/leaves_half_blosc.vdb", grids=[g])

    # Tiles: an 8^3 tile, a 128^3 tile and a 4096^3 root tile, plus leaves.
    t = vdb.FloatGrid()
    t.name = "tiles"
    t.fill((0, 0, 0), (7, 7, 7), 0.5, True)
    t.fill((128, 0, 0), (255, 127, 127), 0.25, True)
    t.fill((-4096, 0, 0), (-1, 4095, 4095), 2.0, True)
    ta = t.getAccessor()
    for i in range(20):
        ta.setValueOn((300 + i, 3, 4), i * 0.125)
    # Non-uniform voxels with a translation: OpenVDB simplifies this to a ScaleTranslateMap.
    t.transform = vdb.createLinearTransform(
        [[0.1, 0, 0, 0], [0, 0.2, 0, 0], [0, 0, 0.05, 0], [1.0, -2.0, 3.0, 1]]
    )
    # A rotated transform (AffineMap) on a second grid of the same file.
    r = vdb.FloatGrid()
    r.name = "rotated"
    r.getAccessor().setValueOn((1, 2, 3), 0.75)
    r.getAccessor().setValueOn((-9, 2, 30), 0.5)
    c, s = 0.8, 0.6
    r.transform = vdb.createLinearTransform(
        [[c * 0.1, s * 0.1, 0, 0], [-s * 0.1, c * 0.1, 0, 0], [0, 0, 0.1, 0], [0.5, 0.25, 0, 1]]
    )
    vdb.write(d + "/tiles_and_affine.vdb", grids=[t, r])


def rewrite(src, dst, half):
    grids, meta = vdb.readAll(src)
    for g in grids:
        g.saveFloatAsHalf = half
    vdb.write(dst, grids=grids, metadata=meta)


if __name__ == "__main__":
    cmd = sys.argv[1] if len(sys.argv) > 1 else ""
    if cmd == "dump" and len(sys.argv) == 4:
        dump(sys.argv[2], sys.argv[3])
    elif cmd == "make" and len(sys.argv) == 3:
        make(sys.argv[2])
    elif cmd == "dumpvec" and len(sys.argv) == 4:
        dumpvec(sys.argv[2], sys.argv[3])
    elif cmd == "makevec" and len(sys.argv) == 3:
        makevec(sys.argv[2])
    elif cmd == "rewrite" and len(sys.argv) >= 4:
        rewrite(sys.argv[2], sys.argv[3], "--half" in sys.argv[4:])
    else:
        sys.exit(__doc__)
