"""Import a gasvdb .vdb into Blender, set it up to match gasvdb's render, save a .blend,
and optionally render it with Cycles on the CPU.

    ~/.cache/gasvdb/venv-py311/bin/python tools/blender/import_gas.py FILE.vdb [options]
    ~/.cache/gasvdb/venv-py311/bin/python tools/blender/import_gas.py 'NAME.####.vdb' [options]
    blender -b -P tools/blender/import_gas.py -- FILE.vdb [options]

(The Python is the 3.11 of `.ci/run`'s venv, which holds bpy 5.0.1; `bash .ci/run` makes it.)

A name with a run of # is a sequence (`gasvdb bake PRESET --frames A-B -o NAME.####.vdb`):
every existing frame file is imported as one volume with Blender's sequence detection, the
scene's frame range and fps set to the files', and --frame picks the frame to render.

What is mapped comes from `gasvdb info --json` (the `gasvdb` facts of the density grid: no
default of gasvdb's is repeated here); the material, lights and camera are built by
`gas_scene.py`, the module the Blender extension uses too:
    σt per file unit        the grid's values times value_to_extinction (τ / K)
    albedo a, HG lobes      one Volume Scatter per lobe, density a·wᵢ·σt, anisotropy gᵢ, and
                            a Volume Absorption of density (1 − a)·σt (or --principled)
    sun (irradiance E)      Sun lamp, strength max(E), colour E/max(E), angle 0
    point light (I, W/sr)   Point lamp, power 4π·max(I) W, radius 0
    camera                  position, look-at, vertical field of view, image size
    axes                    a Z-up file is placed as it is; a Y-up file's object is turned
                            +90° about X and the preset's points (x, y, z) become (x, −z, y)
The volume's render precision is full and its clipping 0; the world is black; shadow grids
(`shadow.*`) are ignored.
"""
import argparse
import importlib.util
import json
import os
import shutil
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def gasvdb_binary(given=None):
    """The gasvdb command: --gasvdb, $GASVDB, gasvdb on PATH, or this checkout's release build."""
    here = os.path.join(HERE, "..", "..", "target", "release", "gasvdb")
    for candidate in (given, os.environ.get("GASVDB"), shutil.which("gasvdb"), here):
        if candidate and os.path.isfile(candidate):
            return candidate
    sys.exit("import_gas.py: error: gasvdb not found: pass --gasvdb PATH, set GASVDB, or build it (cargo build --release)")


def gas_scene():
    """The extension's shared module (tools/blender/extension/gasvdb/gas_scene.py)."""
    path = os.path.join(HERE, "extension", "gasvdb", "gas_scene.py")
    spec = importlib.util.spec_from_file_location("gas_scene", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def parser():
    p = argparse.ArgumentParser(
        prog="import_gas.py",
        description="Import a gasvdb .vdb (or a NAME.####.vdb sequence) into Blender as gasvdb renders it.",
    )
    p.add_argument("file", help="FILE.vdb, or NAME.####.vdb for a sequence")
    p.add_argument("--blend", help="save the scene here (default: FILE.blend beside the .vdb)")
    p.add_argument("--render", metavar="OUT.exr", help="render with Cycles (CPU) to a linear RGBA EXR (OUT.png: an 8-bit sRGB PNG through the Standard view, on the black world)")
    p.add_argument("--width", type=int, help="image width (default: the preset's camera)")
    p.add_argument("--height", type=int, help="image height (default: the preset's camera)")
    p.add_argument("--samples", type=int, default=64, help="Cycles samples per pixel (default 64)")
    p.add_argument("--bounces", type=int, default=0, help="volume bounces: 0 is single scattering (default 0)")
    p.add_argument("--seed", type=int, default=0, help="Cycles seed (default 0)")
    p.add_argument("--frame", type=int, help="the scene frame to render a sequence at (default: its first)")
    p.add_argument(
        "--frame-offset", type=int, default=0,
        help="the sequence's frame offset (Blender's frame_offset: which file plays at its first frame)",
    )
    p.add_argument(
        "--surfaces", action="store_true",
        help="also import the preset's surfaces (the teacup…) as meshes, from `gasvdb export obj`",
    )
    p.add_argument(
        "--principled", action="store_true",
        help="an untouched Principled Volume instead of the exact lobes (what a plain import of a render-ready file renders with)",
    )
    p.add_argument(
        "--no-motion-blur", action="store_true",
        help="leave motion blur off (it is on when the file has a `vel` grid, which becomes the volume's velocity, per second)",
    )
    p.add_argument(
        "--material", choices=("lobes", "principled", "untouched"), default="lobes",
        help="the gas's material: lobes (the exact medium, the default), principled (the extension's default: a Principled Volume per lobe, picked by weight) or untouched (as --principled)",
    )
    p.add_argument("--gasvdb", help="the gasvdb command (default: $GASVDB, gasvdb on PATH, or target/release/gasvdb)")
    return p


def main(argv):
    argv = argv[argv.index("--") + 1 :] if "--" in argv else argv[1:]
    p = parser()
    opts = p.parse_args(argv)
    scene_mod = gas_scene()
    frames = scene_mod.sequence_files(opts.file) if "#" in opts.file else None
    if frames == []:
        p.error(f"no files match {opts.file}")
    path = os.path.abspath(frames[0][1] if frames else opts.file)
    exe = gasvdb_binary(opts.gasvdb)
    try:
        facts, _ = scene_mod.file_facts(exe, path)
    except RuntimeError as e:
        sys.exit(f"import_gas.py: error: {e}")
    if facts is None:
        sys.exit(f"import_gas.py: error: {path} has no density grid baked by gasvdb (its `gasvdb` facts are missing)")

    try:
        import bpy
    except ImportError:
        sys.exit("import_gas.py: error: this Python has no bpy: use ~/.cache/gasvdb/venv-py311/bin/python (bash .ci/run makes it)")

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    if frames:
        bpy.ops.object.volume_import(
            filepath=path,
            directory=os.path.dirname(path),
            files=[{"name": os.path.basename(f)} for _, f in frames],
            use_sequence_detection=True,
        )
    else:
        bpy.ops.object.volume_import(filepath=path)
    obj = bpy.context.active_object or bpy.context.selected_objects[0]
    volume = obj.data
    if frames:
        first, last = frames[0][0], frames[-1][0]
        volume.frame_start = first
        volume.frame_offset = opts.frame_offset
        volume.sequence_mode = "EXTEND"
        scene.frame_start, scene.frame_end = first, last
        scene.render.fps = max(1, round(float(facts["fps"])))
        scene.frame_set(opts.frame or first)
    scene_mod.place_volume(obj, facts)
    volume.render.precision = "FULL"
    volume.render.clipping = 0.0
    mode = "untouched" if opts.principled else opts.material
    volume.materials.append(scene_mod.gas_material("gasvdb", facts, mode))

    # Surfaces: gasvdb's meshes (in the preset's units, Y up), turned Z-up by the OBJ importer
    # as the preset's points are, then scaled to the file's units.
    if opts.surfaces:
        obj_path = os.path.splitext(path)[0] + ".surfaces.obj"
        try:
            scene_mod.run_gasvdb(exe, ["export", "obj", path, "-o", obj_path])
        except RuntimeError as e:
            sys.exit(f"import_gas.py: error: {e}")
        before = set(bpy.data.objects)
        bpy.ops.wm.obj_import(filepath=obj_path, forward_axis="NEGATIVE_Z", up_axis="Y")
        s = float(facts["scale"])
        for o in set(bpy.data.objects) - before:
            o.scale = (s, s, s)
            o.location = [s * c for c in o.location]

    scene_mod.add_lights(facts, scene.collection)
    scene_mod.add_camera(facts, scene.collection, scene)
    scene_mod.ensure_world(scene, replace=True)

    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = opts.samples
    scene.cycles.use_denoising = False
    scene.cycles.seed = opts.seed
    scene.cycles.max_bounces = max(opts.bounces, 1)
    scene.cycles.volume_bounces = opts.bounces
    scene.cycles.diffuse_bounces = 0
    scene.cycles.glossy_bounces = 0
    scene.cycles.transparent_max_bounces = 64
    scene.cycles.pixel_filter_type = "BOX"
    scene.cycles.filter_width = 1.0
    scene.render.film_transparent = True
    if opts.width:
        scene.render.resolution_x = opts.width
    if opts.height:
        scene.render.resolution_y = opts.height
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0

    volume.grids.load()
    names = [g.name for g in volume.grids]
    scene_mod.use_velocity(volume, scene, motion_blur=not opts.no_motion_blur)
    print("GASVDB_JSON " + json.dumps({
        "is_sequence": bool(volume.is_sequence),
        "frame_start": volume.frame_start,
        "frame_duration": volume.frame_duration,
        "scene_frames": [scene.frame_start, scene.frame_end, scene.frame_current],
        "fps": scene.render.fps,
        "grids": names,
        "velocity_grid": volume.velocity_grid,
        "velocity_unit": volume.velocity_unit,
        "motion_blur": scene.render.use_motion_blur,
    }))
    blend = opts.blend or os.path.splitext(path)[0] + ".blend"
    bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(blend))
    print(f"GASVDB saved {blend}")
    if opts.render:
        import time

        settings = scene.render.image_settings
        if opts.render.lower().endswith(".png"):
            scene.render.film_transparent = False
            settings.file_format = "PNG"
            settings.color_mode = "RGB"
            settings.color_depth = "8"
        else:
            settings.file_format = "OPEN_EXR"
            settings.color_mode = "RGBA"
            settings.color_depth = "32"
        scene.render.filepath = os.path.abspath(opts.render)
        start = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        print(f"GASVDB cycles: {time.perf_counter() - start:.2f} s, {scene.render.threads} threads -> {opts.render}")


if __name__ == "__main__":
    main(sys.argv)
