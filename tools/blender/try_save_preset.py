"""Presets an artist keeps, headless: installs the extension zip into a fresh Blender user
folder, then for four gases shaped by Blender objects — a patchy fog in a torus object whose
falloff is keyed, a smoke column bent along a curve object, the teacup's steam rising from
the embedded mug imported as an object, and a plume flowing around a marked cube — bakes
frame 5 with Bake Frames and saves the gas there with Save as Preset. Then switches the
fog to its saved file and to the teacup's steam (Switch Preset). Prints, as a JSON line,
each saved file, its mesh files and the digest of the frame Bake Frames wrote, and what each
switch left; the interop test bakes each saved file with `gasvdb bake` and compares.

    HOME=$(mktemp -d) python try_save_preset.py ZIP DIR MUG
"""
import json
import os
import sys

import bpy
from mathutils import Vector

FRAME = 5


def refresh():
    bpy.context.view_layer.update()
    bpy.ops.gasvdb.refresh(wait=True)


def add_gas(preset):
    bpy.ops.gasvdb.add_gas(preset=preset)
    obj = bpy.context.active_object
    obj.gasvdb.preview_resolution = 32
    obj.gasvdb.resolution = 40
    return obj


def torus_fog():
    fog = add_gas("patchy-fog")
    s = fog.scale[0]
    bpy.ops.mesh.primitive_torus_add(
        major_radius=1.0 * s, minor_radius=0.3 * s, major_segments=48, minor_segments=16,
        location=(fog.location.x, fog.location.y, fog.location.z + 0.5 * s),
    )
    torus = bpy.context.active_object
    g = fog.gasvdb
    g.use_shape = True
    g.shape_object = torus
    # Keyed: the value at frame 5 is neither key's.
    g.shape.falloff = 0.02
    g.shape.keyframe_insert("falloff", frame=1)
    g.shape.falloff = 0.12
    g.shape.keyframe_insert("falloff", frame=9)
    return fog


def bent_smoke():
    smoke = add_gas("smoke-column")
    s = smoke.scale[0]
    curve = bpy.data.curves.new("smoke path", "CURVE")
    curve.dimensions = "3D"
    spline = curve.splines.new("POLY")
    points = [(0.0, -0.88), (0.0, -0.5), (0.15, -0.1), (0.35, 0.2), (0.6, 0.45)]
    spline.points.add(len(points) - 1)
    for p, (x, y) in zip(spline.points, points):
        p.co = (smoke.location.x + x * s, smoke.location.y, smoke.location.z + y * s, 1.0)
    obj = bpy.data.objects.new("smoke path", curve)
    bpy.context.scene.collection.objects.link(obj)
    smoke.gasvdb.path_object = obj
    return smoke


def mug_steam(mug):
    steam = add_gas("steam-teacup")
    s = steam.scale[0]
    bpy.ops.wm.obj_import(filepath=mug)
    cup = bpy.context.selected_objects[0]
    cup.scale = (s, s, s)
    cup.location = steam.location
    # Loose vertices, as a modelled mesh may have: the saved mesh holds the faces' only.
    cup.data.vertices.add(2)
    cup.data.vertices[-1].co = (3.0, 0.0, 0.0)
    cup.data.vertices[-2].co = (0.0, 3.0, 0.0)
    bpy.context.view_layer.update()
    g = steam.gasvdb
    g.use_vessel = True
    g.vessel_object = cup
    return steam


def plume_around_cube():
    gas = add_gas("smoke-around-sphere")
    s = gas.scale[0]
    here = gas.matrix_world @ Vector((0.0, 0.0, 1.75))
    bpy.ops.mesh.primitive_cube_add(size=0.4 * s, location=here)
    cube = bpy.context.active_object
    bpy.context.view_layer.objects.active = gas
    bpy.ops.gasvdb.add_obstacle(object=gas.name, obstacle=cube.name)
    gas.gasvdb.obstacles[0].influence = 0.15
    gas.gasvdb.obstacles[0].surface = 0.05
    return gas


def main(argv):
    zip_path, directory, mug = argv[1:4]
    os.makedirs(directory, exist_ok=True)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    report = {"cases": []}
    result = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    report["install"] = sorted(result)
    import gasvdb

    bpy.ops.wm.save_as_mainfile(filepath=os.path.join(directory, "saved.blend"))
    for name, make in (
        ("torus-fog", torus_fog), ("bent-smoke", bent_smoke),
        ("mug-steam", lambda: mug_steam(mug)), ("plume-around-cube", plume_around_cube),
    ):
        bpy.context.scene.frame_set(FRAME)
        gas = make()
        refresh()
        baked = sorted(bpy.ops.gasvdb.bake_final(frame_start=FRAME, frame_end=FRAME, object=gas.name, wait=True))
        frame_file = bpy.path.abspath(gas.gasvdb.baked_pattern).replace("####", f"{FRAME:04d}")
        info = gasvdb.info(frame_file)
        density = next(g for g in info["grids"] if g["name"] == "density")
        saved_path = os.path.join(directory, f"{name}.toml")
        bpy.context.view_layer.objects.active = gas
        saved = sorted(bpy.ops.gasvdb.save_preset(filepath=saved_path, object=gas.name))
        meshes = sorted(p for p in os.listdir(directory) if p.startswith(name + ".") and p.endswith(".obj"))
        report["cases"].append({
            "name": name, "bake_final": baked, "save": saved, "frame": FRAME, "file": frame_file,
            "digest": density["metadata"]["gasvdb:digest"], "status": gas.gasvdb.status,
            "saved": saved_path, "meshes": meshes, "falloff_now": round(gas.gasvdb.shape.falloff, 6),
            "object": gas.name,
        })
    # The switcher: the fog starts again from its saved file, then from the teacup's steam,
    # which has no [shape]: the envelope's switch goes off with it.
    fog = bpy.data.objects[report["cases"][0]["object"]]
    g = fog.gasvdb
    g.shape.falloff = 0.5
    report["switch_file"] = sorted(bpy.ops.gasvdb.switch_preset(object=fog.name, filepath=report["cases"][0]["saved"]))
    report["switched_file"] = {
        "preset": g.preset, "model": g.model, "falloff": round(g.shape.falloff, 6), "use_shape": g.use_shape,
    }
    report["switch_steam"] = sorted(bpy.ops.gasvdb.switch_preset(object=fog.name, preset="steam-teacup"))
    refresh()
    report["switched_steam"] = {"preset": g.preset, "model": g.model, "use_shape": g.use_shape, "status": g.status}
    # Peak density: the powered models' density control, whose steps are density's.
    from bl_ext.user_default.gasvdb import properties

    bpy.ops.gasvdb.add_gas(preset="basic-gas-pow3")
    m = bpy.context.active_object.gasvdb.basic_gas
    peak = {"start": [m.max_density, m.exponent, m.peak_density]}
    m.peak_density = 0.125
    peak["set"] = [m.max_density, m.peak_density,
                   properties.params(bpy.context.active_object)["model.basic_gas.max_density"]]
    peak["flame_has_none"] = not hasattr(bpy.context.active_object.gasvdb.flame, "peak_density")
    report["peak"] = peak
    # The preset lists show gasvdb's thumbnails.
    from bl_ext.user_default.gasvdb import operators

    thumbs = operators.thumbnails()
    report["thumbnails"] = {
        item[0]: {"icon": item[0] in thumbs and item[3] == thumbs[item[0]].icon_id,
                  "size": list(thumbs[item[0]].image_size) if item[0] in thumbs else None}
        for item in operators.preset_items(None, bpy.context)
    }
    print("GASVDB_JSON " + json.dumps(report))


main(sys.argv)
