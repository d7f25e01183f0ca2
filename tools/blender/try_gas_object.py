"""The gas object as an artist uses it, headless: installs the extension zip into a fresh
Blender user folder (no gasvdb program anywhere), adds a procedural gas, changes a property
and waits for the preview, moves and scales the object, saves the .blend, bakes frames with
`bake_final` and renders one of them with Cycles. Prints what it saw as a JSON line (the
interop tests' check), and with --latency the preview latency of every embedded preset.

    HOME=$(mktemp -d) python try_gas_object.py ZIP DIR [--render FRAME OUT.exr W H SAMPLES] [--latency]
"""
import json
import os
import sys
import time

import bpy
from cycles_setup import use_cycles
from mathutils import Vector


def world_bounds(obj):
    """The gas's world box from its evaluated bounds and its matrix."""
    bpy.context.view_layer.update()
    ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    corners = [obj.matrix_world @ Vector(c) for c in ev.bound_box]
    lo = [min(c[i] for c in corners) for i in range(3)]
    hi = [max(c[i] for c in corners) for i in range(3)]
    return lo, hi


def grid_max(gasvdb, obj):
    info = gasvdb.info(bpy.path.abspath(obj.data.grids.frame_filepath or obj.data.filepath))
    return next(g["max"] for g in info["grids"] if g["name"] == "density")


def latency(report):
    """Preview latency at 64³ of every embedded preset: a model property changed → the grid
    reloaded (the mean of three changes after a first preview)."""
    import gasvdb

    out = {}
    for p in gasvdb.presets():
        bpy.ops.wm.read_homefile(use_empty=True)
        bpy.ops.gasvdb.add_gas(preset=p["name"])
        obj = bpy.context.active_object
        bpy.ops.gasvdb.refresh(wait=True)
        group = getattr(obj.gasvdb, obj.gasvdb.model)
        key = "density_scale" if obj.gasvdb.model == "smoke_column" else "max_density"
        times = []
        for factor in (0.9, 1.1, 1.0):
            start = time.perf_counter()
            setattr(group, key, getattr(group, key) * factor)
            bpy.ops.gasvdb.refresh(wait=True)
            times.append(time.perf_counter() - start)
        out[p["name"]] = {
            "seconds": sum(times) / len(times),
            "reported": obj.gasvdb.preview_seconds,
            "voxels": obj.gasvdb.preview_resolution,
        }
    report["latency"] = out


def main(argv):
    zip_path, directory = argv[1:3]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    report = {"online": bpy.app.online_access}
    result = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    report["install"] = sorted(result)
    report["enabled"] = "bl_ext.user_default.gasvdb" in bpy.context.preferences.addons
    import gasvdb

    report["package"] = os.path.dirname(gasvdb.__file__)
    bpy.ops.gasvdb.add_gas(preset="smoke-column", lights=True, camera=True, exact_phase=True)
    obj = bpy.context.active_object
    bpy.ops.gasvdb.refresh(wait=True)
    before = grid_max(gasvdb, obj)
    report["default_density_scale"] = obj.gasvdb.smoke_column.density_scale
    start = time.perf_counter()
    obj.gasvdb.smoke_column.density_scale = 0.3
    bpy.ops.gasvdb.refresh(wait=True)
    report["latency_seconds"] = time.perf_counter() - start
    after = grid_max(gasvdb, obj)
    report["max_before"], report["max_after"] = before, after
    report["objects"] = sorted(o.name for o in bpy.data.objects if o.type == "VOLUME")
    report["volumes"] = len(bpy.data.volumes)
    report["materials"] = sorted(m.name for m in bpy.data.materials)
    report["collections"] = sorted(c.name for c in bpy.data.collections)
    report["status"] = obj.gasvdb.status
    report["grids"] = [g.name for g in obj.data.grids]
    # The object's transform places and sizes the gas.
    lo, hi = world_bounds(obj)
    report["bounds"] = [lo, hi]
    obj.location = obj.location + Vector((1.0, 2.0, 3.0))
    report["bounds_moved"] = world_bounds(obj)
    obj.location = obj.location - Vector((1.0, 2.0, 3.0))
    obj.scale = obj.scale * 2.0
    report["bounds_scaled"] = world_bounds(obj)
    obj.scale = obj.scale / 2.0
    report["scale"] = list(obj.scale)
    # Unsaved: a clear refusal, no temporary folder.
    try:
        bpy.ops.gasvdb.bake_final(frame_start=1, frame_end=3)
        report["unsaved"] = None
    except RuntimeError as e:
        report["unsaved"] = str(e)
    os.makedirs(directory, exist_ok=True)
    blend = os.path.join(directory, "gas.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    obj.gasvdb.resolution = 96
    start = time.perf_counter()
    # The artist asks for the scene to play the bake (`set_scene`; off, the scene is theirs).
    report["bake_final"] = sorted(bpy.ops.gasvdb.bake_final(frame_start=1, frame_end=3, set_scene=True))
    report["bake_seconds"] = time.perf_counter() - start
    folder = os.path.dirname(bpy.path.abspath(obj.gasvdb.baked_pattern))
    report["files"] = sorted(f for f in os.listdir(folder) if f.endswith(".vdb"))
    scene = bpy.context.scene
    report["scene_frames"] = [scene.frame_start, scene.frame_end]
    report["fps"] = scene.render.fps
    report["motion_blur"] = scene.render.use_motion_blur
    v = obj.data
    report["sequence"] = {"is_sequence": v.is_sequence, "frame_start": v.frame_start, "frame_duration": v.frame_duration, "mode": v.sequence_mode}
    scene.frame_set(2)
    v.grids.load()
    report["frame_2_file"] = os.path.basename(v.grids.frame_filepath)
    report["velocity_grid"] = v.velocity_grid
    if "--render" in argv:
        i = argv.index("--render")
        frame, out, w, h, samples = argv[i + 1 : i + 6]
        scene.frame_set(int(frame))
        use_cycles(scene, w, h, samples, max_bounces=1)
        obj.data.render.precision = "FULL"
        scene.render.filepath = out
        bpy.ops.render.render(write_still=True)
        report["rendered"] = out
    if "--latency" in argv:
        latency(report)
    print("GASVDB_JSON " + json.dumps(report))


main(sys.argv)
