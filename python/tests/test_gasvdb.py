"""The Python package against the command line: the same presets, schema, files, summaries,
refusals and file descriptions. Run with `python -m pytest python/tests` in a Python that has
the wheel installed, with GASVDB set to the gasvdb binary (tests/python.rs does both)."""
import json
import os
import subprocess
import threading
import time

import pytest

import gasvdb

GASVDB = os.environ.get("GASVDB", "gasvdb")


def cli(*args, check=True):
    out = subprocess.run([GASVDB, *args], capture_output=True, text=True)
    if check:
        assert out.returncode == 0, out.stderr
    return out


def test_presets_are_the_command_lines():
    ours = gasvdb.presets()
    theirs = json.loads(cli("presets", "--json").stdout)
    assert [(p["name"], p["model"], p["description"]) for p in ours] == [
        (p["name"], p["model"], p["description"]) for p in theirs
    ]


def test_schema_describes_every_key_of_every_preset():
    schema = gasvdb.schema()
    keys = {k["key"] for k in schema}
    assert {"model.smoke_column.density_scale", "object.noise_scale", "animation.evolution", "grid.resolution"} <= keys
    smoke = next(k for k in schema if k["key"] == "model.smoke_column.density_scale")
    assert smoke["type"] == "float" and smoke["min"] == 0.0 and smoke["default"] == 0.93
    fov = next(k for k in schema if k["key"] == "camera.fov_deg")
    assert (fov["min"], fov["max"], fov["min_exclusive"], fov["max_exclusive"]) == (0.0, 180.0, True, True)
    assert fov["unit"] == "degrees" and fov["doc"]
    for p in gasvdb.presets():
        preset = gasvdb.load(p["name"])
        model = next(iter(preset["model"]))
        for k in preset["model"][model]:
            assert f"model.{model}.{k}" in keys, (p["name"], k)
        for section in ("object", "camera", "render"):
            for k in preset[section]:
                assert f"{section}.{k}" in keys, (p["name"], section, k)


def test_a_bake_is_the_command_lines_file_and_summary(tmp_path):
    a, b = tmp_path / "py.vdb", tmp_path / "cli.vdb"
    ours = gasvdb.bake("steam-teacup", a, resolution=24, set={"model.steam.exponent": 4.0})
    theirs = json.loads(cli("bake", "steam-teacup", "--resolution", "24", "--set", "model.steam.exponent=4.0", "--json", "-o", str(b)).stdout)
    assert a.read_bytes() == b.read_bytes()
    assert (tmp_path / "py.shadows.vdb").read_bytes() == (tmp_path / "cli.shadows.vdb").read_bytes()
    assert set(ours) == set(theirs)
    for k in ("active_voxels", "leaves", "tiles", "evaluated_voxels", "shadow_tables", "shadow_resolution", "file_bytes", "sidecar_bytes", "voxel_size", "pixel_size"):
        assert ours[k] == theirs[k], k


def test_bad_values_are_refused_with_the_command_lines_words(tmp_path):
    with pytest.raises(gasvdb.GasvdbError) as e:
        gasvdb.bake("smoke-column", tmp_path / "x.vdb", set={"model.smoke_column.density_scale": -1.0})
    theirs = cli("bake", "smoke-column", "--set", "model.smoke_column.density_scale=-1.0", "-o", str(tmp_path / "y.vdb"), check=False)
    assert theirs.returncode == 2
    core = str(e.value).split("key `", 1)[1]
    assert core == theirs.stderr.strip().split("key `", 1)[1]
    assert not (tmp_path / "x.vdb").exists()
    with pytest.raises(gasvdb.GasvdbError, match="unknown preset"):
        gasvdb.bake("no-such-gas", tmp_path / "x.vdb")
    with pytest.raises(gasvdb.GasvdbError, match="grid.resolution"):
        gasvdb.bake("smoke-column", tmp_path / "x.vdb", resolution=0)
    with pytest.raises(TypeError):
        gasvdb.bake("smoke-column", tmp_path / "x.vdb", set={"model.smoke_column.density_scale": object()})


def test_arguments_are_checked_as_the_command_line_checks_them(tmp_path):
    out = tmp_path / "x.vdb"
    # A bool is not a whole number (True would bake at 1).
    for name in ("resolution", "threads", "max_memory"):
        with pytest.raises(gasvdb.GasvdbError, match=name):
            gasvdb.bake("smoke-column", out, **{name: True})
    for threads in (0, 257, -1):
        with pytest.raises(gasvdb.GasvdbError, match="threads"):
            gasvdb.bake("smoke-column", out, resolution=16, threads=threads)
    for memory in (-1, 2**70, 1.5, "big"):
        with pytest.raises(gasvdb.GasvdbError, match="max_memory"):
            gasvdb.bake("smoke-column", out, resolution=16, max_memory=memory)
    assert not out.exists()
    # None in `set` removes the key: the preset's own value, not an error or a no-op.
    removed = gasvdb.bake("smoke-column", out, set={"grid.resolution": None, "grid.voxel_size": 0.05})
    assert removed["voxel_size"] == pytest.approx(0.05)
    # None on what no preset has is a misspelt key, refused; None on a list's element
    # takes that element out (the second of smoke-column's lights is gone).
    with pytest.raises(gasvdb.GasvdbError, match="render.nosuch"):
        gasvdb.bake("smoke-column", out, set={"render.nosuch": None})
    lights = len(gasvdb.load("smoke-column")["light"])
    assert len(gasvdb.load("smoke-column", set={"light[0]": None})["light"]) == lights - 1
    # A whole number past 64 bits is bad input, in gasvdb's words, naming the key.
    with pytest.raises(gasvdb.GasvdbError, match="grid.resolution.*64-bit"):
        gasvdb.bake("smoke-column", out, set={"grid.resolution": 10**30})
    gasvdb.bake("smoke-column", out, resolution=16, threads=1, max_memory=2**31)
    assert out.exists()


def test_frames_up_and_shadows(tmp_path):
    r = gasvdb.bake("smoke-column", tmp_path / "s.####.vdb", resolution=24, frames=(1, 3), up="z", shadows=False)
    assert [f["frame"] for f in r["frames"]] == [1, 2, 3] and r["skipped"] == 0
    for f in (1, 2, 3):
        assert (tmp_path / f"s.{f:04d}.vdb").exists()
    assert not list(tmp_path.glob("*.shadows.vdb"))
    info = gasvdb.info(tmp_path / "s.0002.vdb")
    assert [g["name"] for g in info["grids"]] == ["density", "vel"]
    assert info["grids"][0]["gasvdb"]["up"] == "z" and info["grids"][0]["gasvdb"]["frame"] == 2
    one = gasvdb.bake("smoke-column", tmp_path / "one.####.vdb", resolution=24, frames=6)
    assert [f["frame"] for f in one["frames"]] == [6]
    with pytest.raises(gasvdb.GasvdbError, match="#"):
        gasvdb.bake("smoke-column", tmp_path / "plain.vdb", resolution=24, frames=(1, 2))
    assert gasvdb.frame_path("a/s.####.vdb", 7) == "a/s.0007.vdb"


def test_grids_chooses_the_glowing_grids(tmp_path):
    r = gasvdb.bake("fire-column", tmp_path / "f.####.vdb", resolution=32, frames=2, shadows=False)
    assert r["frames"][0]["frame"] == 2
    names = [g["name"] for g in gasvdb.info(tmp_path / "f.0002.vdb")["grids"]]
    assert names == ["density", "vel", "flame", "temperature"]
    facts = gasvdb.info(tmp_path / "f.0002.vdb")["grids"][0]["gasvdb"]
    assert facts["emission"]["temperature_scale"] == 1000 and facts["color"] is False
    out = tmp_path / "t.vdb"
    gasvdb.bake("fire-column", out, resolution=32, shadows=False, grids=["density", "temperature"])
    assert [g["name"] for g in gasvdb.info(out)["grids"]] == ["density", "temperature"]
    gasvdb.bake("coloured-fog", out, resolution=24, shadows=False, grids=["density", "color"])
    assert [g["name"] for g in gasvdb.info(out)["grids"]] == ["density", "color"]
    for bad, says in [(["temperature"], "density"), (["density", "flame"], "emission"), (["density", "x"], "unknown")]:
        with pytest.raises(gasvdb.GasvdbError, match=says):
            gasvdb.bake("coloured-fog" if "flame" in bad else "fire-column", tmp_path / "x.vdb", resolution=16, grids=bad)
    with pytest.raises(TypeError):
        gasvdb.bake("fire-column", tmp_path / "x.vdb", resolution=16, grids="density")
    assert not (tmp_path / "x.vdb").exists()


def test_info_is_the_command_lines(tmp_path):
    p = tmp_path / "i.vdb"
    gasvdb.bake("patchy-fog", p, resolution=16)
    ours = gasvdb.info(p)
    theirs = json.loads(cli("info", "--json", str(p)).stdout)
    assert json.loads(json.dumps(ours)) == theirs


def test_progress_is_reported_and_false_cancels(tmp_path):
    seen = []
    gasvdb.bake("smoke-column", tmp_path / "p.vdb", resolution=96, progress=lambda f: seen.append(f))
    assert seen and seen[-1] == 1.0 and seen == sorted(seen)
    with pytest.raises(gasvdb.GasvdbError, match="cancelled"):
        gasvdb.bake("smoke-column", tmp_path / "c.vdb", resolution=96, progress=lambda f: False)
    assert not (tmp_path / "c.vdb").exists()

    def boom(f):
        raise ValueError("from the callback")

    with pytest.raises(ValueError, match="from the callback"):
        gasvdb.bake("smoke-column", tmp_path / "e.vdb", resolution=48, progress=boom)


def test_the_work_releases_the_gil(tmp_path):
    ticks = 0
    stop = False

    def spin():
        nonlocal ticks
        while not stop:
            ticks += 1

    t = threading.Thread(target=spin)
    t.start()
    start = time.perf_counter()
    gasvdb.bake("smoke-column", tmp_path / "g.vdb", resolution=128, shadows=False)
    seconds = time.perf_counter() - start
    stop = True
    t.join()
    assert ticks > 1000, f"the Python thread ran {ticks} times in {seconds:.2f} s"


def read_obj(path):
    """The vertices and 0-based triangles of a triangulated OBJ file."""
    vertices, triangles = [], []
    for line in open(path):
        words = line.split()
        if words and words[0] == "v":
            vertices.append(tuple(float(w) for w in words[1:4]))
        elif words and words[0] == "f":
            triangles.append(tuple(int(w.split("/")[0]) - 1 for w in words[1:4]))
    return vertices, triangles


MUG = os.path.join(os.path.dirname(__file__), "..", "..", "presets", "meshes", "mug.obj")


def test_a_mesh_given_as_arrays_bakes_as_the_file_does(tmp_path):
    # The same envelope, once as the preset's own file, once as arrays.
    preset = tmp_path / "in-mug.toml"
    preset.write_text(
        '[model.basic_gas]\n[shape]\nkind = "mesh"\nmesh = "%s"\nfalloff = 0.03\nturbulence = 0.02\n'
        "[object]\nbounds_min = [-0.6, -0.1, -0.6]\nbounds_max = [0.6, 1.1, 0.6]\n[grid]\nresolution = 32\n"
        % os.path.abspath(MUG)
    )
    bare = tmp_path / "bare.toml"
    bare.write_text(
        "[model.basic_gas]\n[shape]\nkind = \"mesh\"\nfalloff = 0.03\nturbulence = 0.02\n"
        "[object]\nbounds_min = [-0.6, -0.1, -0.6]\nbounds_max = [0.6, 1.1, 0.6]\n[grid]\nresolution = 32\n"
    )
    vertices, triangles = read_obj(MUG)
    a, b = tmp_path / "file.vdb", tmp_path / "arrays.vdb"
    ours = gasvdb.bake(str(preset), a, shadows=False)
    theirs = gasvdb.bake(str(bare), b, shadows=False, shape_mesh=(vertices, triangles))
    assert ours["active_voxels"] == theirs["active_voxels"] > 1000
    # Flat arrays (what Blender's foreach_get gives) are the same mesh.
    flat = ([c for v in vertices for c in v], [i for t in triangles for i in t])
    again = gasvdb.bake(str(bare), tmp_path / "flat.vdb", shadows=False, shape_mesh=flat)
    assert again["active_voxels"] == theirs["active_voxels"]
    assert (tmp_path / "flat.vdb").read_bytes() == b.read_bytes()
    density = lambda f: next(g for g in gasvdb.info(str(f))["grids"] if g["name"] == "density")
    assert density(a)["metadata"]["gasvdb:digest"] == density(b)["metadata"]["gasvdb:digest"]


def test_a_saved_preset_bakes_what_its_arrays_baked(tmp_path):
    # The mug as Blender may give it: vertices reversed, two loose ones, flat arrays.
    vertices, triangles = read_obj(MUG)
    n = len(vertices)
    vertices = list(reversed(vertices)) + [(5.0, 5.0, 5.0), (-5.0, 0.0, 1.0)]
    triangles = [tuple(n - 1 - i for i in t) for t in triangles]
    keys = {"model.steam.max_density": 0.37, "object.noise_scale": [3.0, 2.5, 3.0]}
    baked = gasvdb.bake("steam-mug", tmp_path / "blender.####.vdb", set=keys, resolution=40, frames=3,
                        up="z", shadows=False, vessel_mesh=(vertices, triangles))
    saved = gasvdb.save_preset("steam-mug", tmp_path / "kept" / "my steam.toml", set=keys, resolution=40,
                               vessel_mesh=(vertices, triangles))
    assert saved["preset"] == str(tmp_path / "kept" / "my steam.toml")
    assert saved["meshes"] == [str(tmp_path / "kept" / "my steam.vessel.obj")]
    text = open(saved["preset"]).read()
    assert 'mesh = "my steam.vessel.obj"' in text and "mesh_digest" in text and "max_density = 0.37" in text
    cli("bake", saved["preset"], "--up", "z", "--no-shadows", "--frames", "3", "-q", "-o", str(tmp_path / "kept.####.vdb"))
    digest = lambda f: next(g for g in gasvdb.info(str(f))["grids"] if g["name"] == "density")["metadata"]["gasvdb:digest"]
    assert digest(tmp_path / "kept.0003.vdb") == digest(tmp_path / "blender.0003.vdb")
    assert baked["frames"][0]["active_voxels"] > 100
    # Its output may not be its input, and a bad key is the command line's message.
    with pytest.raises(gasvdb.GasvdbError, match="the preset"):
        gasvdb.save_preset(saved["preset"], saved["preset"])
    with pytest.raises(gasvdb.GasvdbError, match="max_density"):
        gasvdb.save_preset("steam-mug", tmp_path / "bad.toml", set={"model.steam.max_density": -1})
    assert not (tmp_path / "bad.toml").exists()


def test_a_path_given_as_points_bends_the_smoke(tmp_path):
    points = [(0.0, -0.88, 0.0), (0.0, -0.5, 0.0), (0.2, 0.0, 0.0), (0.0, 0.5, 0.0)]
    preset = gasvdb.load("smoke-column", path=points)
    assert preset["model"]["smoke_column"]["path"] == [list(p) for p in points]
    ours = gasvdb.bake("smoke-column", tmp_path / "py.vdb", resolution=96, shadows=False, path=points)
    text = "[" + ", ".join("[%s, %s, %s]" % p for p in points) + "]"
    theirs = json.loads(cli("bake", "smoke-column", "--resolution", "96", "--no-shadows", "--json",
                            "--set", "model.smoke_column.path=" + text, "-o", str(tmp_path / "cli.vdb")).stdout)
    assert (tmp_path / "py.vdb").read_bytes() == (tmp_path / "cli.vdb").read_bytes()
    assert ours["active_voxels"] == theirs["active_voxels"] > 100
    with pytest.raises(gasvdb.GasvdbError, match="path"):
        gasvdb.load("smoke-column", path=[(0.0, 0.0, 0.0)])


def test_bad_meshes_are_refused_before_they_are_read():
    # 10⁸ triangles: refused by their count, before a value is copied.
    class Huge:
        def __len__(self):
            return 100_000_000

        def __getitem__(self, i):
            if i >= 100_000_000:
                raise IndexError(i)
            return (0, 1, 2)

    with pytest.raises(gasvdb.GasvdbError, match="100000000 triangles"):
        gasvdb.load("fog-knot", shape_mesh=([(0, 0, 0), (1, 0, 0), (0, 1, 0)], Huge()))
    with pytest.raises(gasvdb.GasvdbError, match="no triangles"):
        gasvdb.load("fog-knot", shape_mesh=([(0, 0, 0)], []))
    with pytest.raises(gasvdb.GasvdbError, match="vertex 1"):
        gasvdb.load("fog-knot", shape_mesh=([(0, 0, 0), (float("nan"), 0, 0), (0, 1, 0)], [(0, 1, 2)]))


def box_mesh(center, half):
    """A closed box as (vertices, triangles), its faces wound outward."""
    cx, cy, cz = center
    hx, hy, hz = half
    v = [(cx + sx * hx, cy + sy * hy, cz + sz * hz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return v, [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]


FLOWING = (
    "[model.basic_gas]\nmax_density = 1.6\n[shape]\nkind = \"cylinder\"\nposition = [0.0, -1.0, 0.0]\n"
    "radius = 0.4\nheight = 3.0\nfalloff = 0.1\n"
    "[object]\nbounds_min = [-0.8, 0.0, -0.8]\nbounds_max = [0.8, 1.6, 0.8]\n[grid]\nresolution = 32\n"
    "[flow]\nrise = 0.6\n[animation]\nframes = [1, 24]\n"
)


def test_obstacle_meshes_given_as_arrays_bake_as_the_file_does(tmp_path):
    vertices, triangles = box_mesh((0.0, 0.8, 0.0), (0.25, 0.15, 0.25))
    obj = tmp_path / "box.obj"
    obj.write_text("".join("v %r %r %r\n" % v for v in vertices) + "".join("f %d %d %d\n" % (a + 1, b + 1, c + 1) for a, b, c in triangles))
    own = tmp_path / "own.toml"
    own.write_text(FLOWING + '[[flow.obstacle]]\ntype = "mesh"\nmesh = "%s"\ninfluence = 0.2\n' % obj)
    bare = tmp_path / "bare.toml"
    bare.write_text(FLOWING + '[[flow.obstacle]]\ntype = "mesh"\ninfluence = 0.2\n')
    a = gasvdb.bake(str(own), tmp_path / "a.####.vdb", frames=(12, 12), shadows=False)
    b = gasvdb.bake(str(bare), tmp_path / "b.####.vdb", frames=(12, 12), shadows=False,
                    obstacles=[{"mesh": (vertices, triangles)}])
    def digest(path):
        # A mesh is stored by its digest, however it was given, and the digest leaves the
        # preset's name out: the file's bake and the arrays' have one density digest.
        grids = {g["name"]: g for g in gasvdb.info(str(path))["grids"]}
        return grids["density"]["metadata"]["gasvdb:digest"], grids["vel"]["metadata"]["gasvdb:digest"]

    assert digest(tmp_path / "a.0012.vdb") == digest(tmp_path / "b.0012.vdb")
    # The same box added to a [flow] without obstacles: the same gas as the file's.
    plain = tmp_path / "plain.toml"
    plain.write_text(FLOWING)
    gasvdb.bake(str(plain), tmp_path / "c.####.vdb", frames=(12, 12), shadows=False,
                obstacles=[{"mesh": (vertices, triangles), "influence": 0.2}])
    assert digest(tmp_path / "c.0012.vdb") == digest(tmp_path / "a.0012.vdb")
    # Without it the gas fills the box.
    gasvdb.bake(str(plain), tmp_path / "d.####.vdb", frames=(12, 12), shadows=False)
    assert digest(tmp_path / "d.0012.vdb") != digest(tmp_path / "a.0012.vdb")
    loaded = gasvdb.load(str(plain), obstacles=[{"mesh": (vertices, triangles), "influence": 0.2, "surface": 0.05}])
    assert [(o["type"], o["influence"], o["surface"]) for o in loaded["flow"]["obstacle"]] == [("mesh", 0.2, 0.05)]
    assert gasvdb.info(str(tmp_path / "a.0012.vdb"))["grids"][0]["active_voxels"] > 1000


def test_obstacles_are_refused_with_what_is_wrong(tmp_path):
    box = box_mesh((0.0, 0.8, 0.0), (0.2, 0.2, 0.2))
    with pytest.raises(gasvdb.GasvdbError, match=r"no \[flow\]"):
        gasvdb.load("steam-teacup", obstacles=[{"mesh": box, "influence": 0.2}])
    with pytest.raises(gasvdb.GasvdbError, match="no influence"):
        gasvdb.load("smoke-around-sphere", obstacles=[{"mesh": box, "surface": 0.1}])
    with pytest.raises(gasvdb.GasvdbError, match="unknown key `radius`"):
        gasvdb.load("smoke-around-sphere", obstacles=[{"mesh": box, "radius": 0.1}])
    with pytest.raises(gasvdb.GasvdbError, match="0 mesh obstacles"):
        gasvdb.load("smoke-around-sphere", obstacles=[{"mesh": box}])
    with pytest.raises(gasvdb.GasvdbError, match="influence"):
        gasvdb.load("smoke-around-sphere", obstacles=[{"mesh": box, "influence": -1.0}])
