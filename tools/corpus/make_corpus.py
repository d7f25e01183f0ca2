#!/usr/bin/python3
"""Writes tests/corpus/: inputs that once made gasvdb fail (issue 29's hostile inputs), each
in a folder of its own with a `case` file saying the command and what it must do.

    /usr/bin/python3 tools/corpus/make_corpus.py target/release/gasvdb

Needs pyopenvdb (Debian's python3-openvdb, for Debian's /usr/bin/python3) for the foreign
grids. tests/corpus.rs replays every case; a new failing input is added here, run once, and
committed with its folder. A `case` file has three lines:

    args: ARGUMENTS ({in} is the case's folder, copied; {out} an empty folder)
    status: EXIT STATUS
    stderr: TEXT THE ERROR OR WARNING HOLDS
"""
import os
import shutil
import subprocess
import sys

import pyopenvdb as vdb

GASVDB = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "target/release/gasvdb")
ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests", "corpus")
TETRA = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


def case(name, args, status, stderr, files):
    d = os.path.join(ROOT, name)
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    for fname, data in files.items():
        mode = "wb" if isinstance(data, bytes) else "w"
        with open(os.path.join(d, fname), mode) as f:
            f.write(data)
    with open(os.path.join(d, "case"), "w") as f:
        f.write(f"args: {args}\nstatus: {status}\nstderr: {stderr}\n")


def baked(*args):
    """The bytes of a small bake (`gasvdb bake ARGS -o x.vdb`) and of its sidecar if any."""
    tmp = os.path.join(ROOT, ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    subprocess.run([GASVDB, "bake", *args, "-q", "-o", os.path.join(tmp, "x.vdb")], check=True)
    with open(os.path.join(tmp, "x.vdb"), "rb") as f:
        data = f.read()
    shutil.rmtree(tmp)
    return data


def grid_file(make):
    tmp = os.path.join(ROOT, ".grid.vdb")
    vdb.write(tmp, grids=[make()])
    with open(tmp, "rb") as f:
        data = f.read()
    os.remove(tmp)
    return data


def knot_preset(mesh, resolution=24):
    return f"""[model.patchy_fog]
max_density = 0.5
exponent = 3.0
[shape]
kind = "mesh"
mesh = "{mesh}"
mode = "inside"
falloff = 0.04
[object]
bounds_min = [-0.2, -0.2, -0.2]
bounds_max = [1.2, 1.2, 1.2]
[grid]
resolution = {resolution}
"""


def main():
    os.makedirs(ROOT, exist_ok=True)
    # Presets: a fixed-length array with more elements than it holds (once ignored).
    case("preset-extra-elements", "bake {in}/p.toml -o {out}/p.vdb", 2,
         "expected an array of 3 elements, found 4",
         {"p.toml": "[model.basic_gas]\n[object]\nbounds_min = [-1, -1, -1, \"x\"]\nbounds_max = [1, 1, 1]\n"})
    case("preset-short-array", "bake {in}/p.toml -o {out}/p.vdb", 2, "bounds_max",
         {"p.toml": "[model.basic_gas]\n[object]\nbounds_min = [-1, -1, -1]\nbounds_max = [1, 1]\n"})
    # Meshes: wound inside out (once: an empty grid), truncated (once: silently open).
    inverted = "".join(
        (f"f {l.split()[1]} {l.split()[3]} {l.split()[2]}\n" if l.startswith("f ") else l + "\n")
        for l in TETRA.splitlines())
    case("mesh-inside-out", "bake {in}/p.toml -o {out}/p.vdb --no-shadows", 0, "inside out",
         {"p.toml": knot_preset("inside-out.obj"), "inside-out.obj": inverted})
    case("mesh-truncated", "bake {in}/p.toml -o {out}/p.vdb --no-shadows", 0, "not closed",
         {"p.toml": knot_preset("truncated.obj"), "truncated.obj": TETRA[: TETRA.index("f 2 3 4")]})
    quad = "v 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\nf 1 2 3 4\n"
    case("vessel-without-opening", "bake {in}/p.toml -o {out}/p.vdb --no-shadows", 2, "no opening found",
         {"p.toml": "[model.steam]\n[vessel]\nkind = \"mesh\"\nmesh = \"flat.obj\"\n[object]\n"
                    "bounds_min = [-1, 0, -1]\nbounds_max = [1, 2, 1]\n[grid]\nresolution = 16\n",
          "flat.obj": quad})
    # NanoVDB files without a grid (once: "0 grids", exit 0).
    case("nvdb-empty", "info {in}/empty.nvdb", 2, "too short", {"empty.nvdb": b""})
    case("nvdb-header-only", "info {in}/h.nvdb", 2, "past the end",
         {"h.nvdb": bytes.fromhex("4e616e6f56444230") + (32 << 21 | 4 << 10 | 2).to_bytes(4, "little")
                    + (1).to_bytes(2, "little") + (0).to_bytes(2, "little")})
    # A density with one bit of one value flipped (once: read as other content, silently).
    good = bytearray(baked("steam-teacup", "--resolution", "16", "--no-shadows", "--compression", "none"))
    # The lowest bit of a byte of the leaf values, found from the end: the first flip that
    # still parses and that gasvdb reports (a flip in a mask byte or a value it rounds to
    # may read as the same content).
    probe = os.path.join(ROOT, ".probe.vdb")
    at = len(good) - 2048
    while True:
        flipped = bytearray(good)
        flipped[at] ^= 0x01
        with open(probe, "wb") as f:
            f.write(flipped)
        r = subprocess.run([GASVDB, "info", probe], capture_output=True, text=True)
        if r.returncode == 0 and "does not match the digest" in r.stderr:
            break
        at += 1
    os.remove(probe)
    case("vdb-flipped-value", "info {in}/d.vdb", 0, "does not match the digest", {"d.vdb": bytes(flipped)})
    # Foreign grids: a level set rendered as density (once: pixels of 2 502), a NaN
    # background (once: an all-NaN image), values of 3e38 (once: NaN pixels).
    def level_set():
        g = vdb.createLevelSetSphere(radius=1.0, voxelSize=0.1)
        g.name = "surface"
        return g

    case("render-level-set", "render {in}/sphere.vdb --grid surface -o {out}/s.png --width 32 --height 24", 2,
         "level set", {"sphere.vdb": grid_file(level_set)})

    def nan_background():
        g = vdb.FloatGrid(background=float("nan"))
        g.name = "density"
        g.transform = vdb.createLinearTransform(voxelSize=0.1)
        g.fill((0, 0, 0), (7, 7, 7), 1.0)
        return g

    case("render-nan-background", "render {in}/nan.vdb -o {out}/n.exr --width 32 --height 24", 0,
         "background of NaN", {"nan.vdb": grid_file(nan_background)})

    def huge():
        g = vdb.FloatGrid()
        g.name = "density"
        g.transform = vdb.createLinearTransform(voxelSize=0.1)
        g.fill((0, 0, 0), (7, 7, 7), 3e38)
        return g

    case("render-huge-values", "render {in}/huge.vdb -o {out}/h.exr --width 32 --height 24", 0,
         "largest density", {"huge.vdb": grid_file(huge)})
    # A shard part whose metadata key was damaged (once: merged into a file without a preset).
    parts = []
    tmp = os.path.join(ROOT, ".parts")
    shutil.rmtree(tmp, ignore_errors=True)
    os.makedirs(tmp)
    for k in (1, 2):
        out = os.path.join(tmp, f"part{k}.vdb")
        subprocess.run([GASVDB, "bake", "steam-teacup", "--resolution", "16", "--shard", f"{k}/2", "-q", "-o", out],
                       check=True)
        with open(out, "rb") as f:
            parts.append(f.read())
    shutil.rmtree(tmp)
    damaged = parts[0].replace(b"gasvdb:preset", b"gasvdb:prXset", 1)
    assert damaged != parts[0]
    case("merge-damaged-key", "merge {in}/part1.vdb {in}/part2.vdb -o {out}/m.vdb", 2,
         "does not match the digest", {"part1.vdb": damaged, "part2.vdb": parts[1]})

    # Issue 42's findings. A key given twice (once: "duplicate key", the key not named).
    case("preset-duplicate-key", "bake {in}/p.toml -o {out}/p.vdb", 2, "key `radius`: given twice",
         {"p.toml": "[model.flame]\n[emission]\nradius = 0.1\nradius = 0.2\n[object]\n"
                    "bounds_min = [-1, 0, -1]\nbounds_max = [1, 2, 1]\n[grid]\nresolution = 16\n"})
    # A wrong-typed colour index (once: "expected a model table such as [model.steam]").
    case("color-index-wrong-type", "bake {in}/p.toml -o {out}/p.vdb", 2,
         "key `color.index`: expected one of turbulence, height, density",
         {"p.toml": "[model.patchy_fog]\n[color]\nindex = 3\n[object]\nbounds_min = [-1, 0, -1]\n"
                    "bounds_max = [1, 1, 1]\n[grid]\nresolution = 16\n"})
    # `[[emission]]` for the one `[emission]` (once: "expected an array of 3").
    case("emission-as-a-list", "bake {in}/p.toml -o {out}/p.vdb", 2, "write `[emission]`",
         {"p.toml": "[model.flame]\n[[emission]]\nradius = 0.1\n[object]\nbounds_min = [-1, 0, -1]\n"
                    "bounds_max = [1, 2, 1]\n[grid]\nresolution = 16\n"})
    # A tip hotter than the core (once: accepted without a word).
    case("emission-tip-hotter-than-core", "bake {in}/p.toml -o {out}/p.vdb", 2, "tip_temperature",
         {"p.toml": "[model.flame]\n[emission]\ncore_temperature = 1000.0\ntip_temperature = 2000.0\n"
                    "[object]\nbounds_min = [-1, 0, -1]\nbounds_max = [1, 2, 1]\n[grid]\nresolution = 16\n"})
    # A fire whose temperature grid has one value's bit flipped (once: a darker render, rc 0,
    # no word): the flip is made in a value of the grid's data, found as for the density.
    fire = bytearray(baked("fire-column", "--resolution", "24", "--no-shadows", "--compression", "none"))
    needle = len(b"temperature").to_bytes(4, "little") + b"temperature"
    at = next(i for i in range(len(fire)) if fire.startswith(needle, i)
              and fire[i + len(needle) + 4:i + len(needle) + 9] == b"Tree_")
    p = at + len(needle)
    for _ in range(2):
        p += 4 + int.from_bytes(fire[p:p + 4], "little")
    end = int.from_bytes(fire[p + 16:p + 24], "little")
    at = end - 2048
    while True:
        flipped = bytearray(fire)
        flipped[at] ^= 0x10
        with open(probe, "wb") as f:
            f.write(flipped)
        r = subprocess.run([GASVDB, "render", probe, "-o", os.path.join(ROOT, ".probe.png"), "-q",
                            "--width", "16", "--height", "12"], capture_output=True, text=True)
        if r.returncode == 0 and "temperature" in r.stderr and "digest" in r.stderr:
            break
        at += 1
    for f in (probe, os.path.join(ROOT, ".probe.png")):
        if os.path.exists(f):
            os.remove(f)
    case("glow-flipped-temperature", "render {in}/fire.vdb -o {out}/f.png --width 16 --height 12", 0,
         "temperature", {"fire.vdb": bytes(flipped)})


main()
