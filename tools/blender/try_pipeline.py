"""A production pipeline that cannot fail silently, headless: installs the extension zip into
a fresh Blender user folder, then checks, as an artist and a render farm use it:

- farm renders of a saved, unbaked, keyed gas (`render` mode, in a fresh process, as
  `blender -b file.blend -a` and `-f 2` do): each frame renders that frame's own grid;
- the artist's scene is the artist's: Add and Bake Frames leave a 30 fps (and a 29.97 fps)
  scene's frame rate, its range 1001–1100, its current frame and its motion blur as they
  were, and Bake Frames bakes the scene's range; a 0–10 range bakes frame 0;
- bakes follow their .blend: v001 and v002 side by side keep their own files after one
  re-bakes; a Save As into another folder, and a .blend moved without its folder, reopen
  on their bake;
- undo of Free Bake and of Bake Frames leaves files and state in agreement;
- a steam vessel moved 50 cm keeps the voxel size, in the preview and the final bake;
- a driver's source moved, or a keyframe's value edited, re-bakes the preview.

Prints a JSON line.

    HOME=$(mktemp -d) python try_pipeline.py ZIP DIR
    HOME=$(mktemp -d) python try_pipeline.py ZIP DIR render BLEND anim|2    (the farm's side)
"""
import hashlib
import json
import os
import shutil
import subprocess
import sys

import bpy


def install(zip_path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)


def save_as(path):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=path)


def current_file(obj):
    v = obj.data
    v.grids.load()
    return bpy.path.abspath(v.grids.frame_filepath or v.filepath)


def density(gasvdb, path):
    info = gasvdb.info(path)
    return next(g for g in info["grids"] if g["name"] == "density")


def digest(folder):
    """Every file under `folder`, with its bytes' digest."""
    out = {}
    for top, _, files in os.walk(folder):
        for name in files:
            p = os.path.join(top, name)
            with open(p, "rb") as f:
                out[os.path.relpath(p, folder)] = hashlib.sha1(f.read()).hexdigest()
    return out


def tiny_render(scene, samples=1):
    scene.render.engine = "CYCLES"
    scene.cycles.samples = samples
    scene.cycles.device = "CPU"
    scene.render.resolution_x, scene.render.resolution_y = 24, 18
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "OPEN_EXR"


def image_mean(path):
    im = bpy.data.images.load(path)
    px = list(im.pixels)
    n = len(px) // 4
    mean = sum(px[0::4]) / n + sum(px[1::4]) / n + sum(px[2::4]) / n
    bpy.data.images.remove(im)
    return mean / 3.0


def farm(argv):
    """A fresh process, as a farm node: the saved .blend opened and rendered."""
    zip_path, directory, _, blend, what = argv[1:6]
    install(zip_path)
    import gasvdb

    bpy.ops.wm.open_mainfile(filepath=blend)
    scene = bpy.context.scene
    gas = next(o for o in scene.objects if o.gasvdb.is_gas)
    seen = []

    @bpy.app.handlers.persistent
    def after(scene, *args):
        path = current_file(gas)
        d = density(gasvdb, path) if os.path.exists(path) else {"max": None, "active_voxels": 0}
        seen.append({"frame": scene.frame_current, "file": path, "max": d["max"], "voxels": d["active_voxels"]})

    bpy.app.handlers.render_post.append(after)
    out = os.path.join(directory, f"farm-{what}", "f_")
    scene.render.filepath = out
    if what != "anim":  # `-f N`: an animation render of the one frame N
        scene.frame_start = scene.frame_end = int(what)
    bpy.ops.render.render(animation=True)
    images = sorted(os.listdir(os.path.dirname(out)))
    means = [image_mean(os.path.join(os.path.dirname(out), f)) for f in images]
    print("GASVDB_JSON " + json.dumps({"frames": seen, "images": images, "means": means}), flush=True)


def main(argv):
    zip_path, directory = argv[1:3]
    os.makedirs(directory, exist_ok=True)
    install(zip_path)
    import gasvdb
    from bl_ext.user_default.gasvdb import preview

    report = {"blender": bpy.app.version_string}

    # 1. A saved, unbaked gas keyed over frames 1–3, for the farm (rendered in fresh processes).
    scene = bpy.context.scene
    bpy.ops.gasvdb.add_gas(preset="smoke-column", camera=True, lights=True)
    gas = bpy.context.active_object
    gas.gasvdb.resolution = 48
    group = gas.gasvdb.smoke_column
    for frame, value in ((1, 0.1), (2, 1.0), (3, 2.0)):
        group.density_scale = value
        group.keyframe_insert("density_scale", frame=frame)
    scene.frame_start, scene.frame_end = 1, 3
    scene.frame_set(1)
    bpy.ops.gasvdb.refresh(wait=True)
    tiny_render(scene)
    report["farm_blend_preview"] = current_file(gas)
    farm_blend = os.path.join(directory, "farm", "shot.blend")
    os.makedirs(os.path.dirname(farm_blend), exist_ok=True)
    save_as(farm_blend)
    for what in ("anim", "2"):
        out = subprocess.run(
            [sys.executable, os.path.abspath(__file__), zip_path, directory, "render", farm_blend, what],
            capture_output=True, text=True, env=dict(os.environ),
        )
        line = next((l[len("GASVDB_JSON "):] for l in out.stdout.splitlines() if l.startswith("GASVDB_JSON ")), None)
        report[f"farm_{what}"] = json.loads(line) if line else {"error": (out.stdout + out.stderr)[-3000:]}
        report[f"farm_{what}_said"] = [l for l in out.stdout.splitlines() if l.startswith("gasvdb:")][:8]

    # 2. The artist's scene: 30 fps, frames 1001–1100, current 1050, motion blur off.
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 30, 1.0
    scene.frame_start, scene.frame_end = 1001, 1100
    scene.frame_set(1050)
    scene.render.use_motion_blur = False

    def scene_state():
        s = bpy.context.scene
        return {
            "fps": s.render.fps, "fps_base": round(s.render.fps_base, 6), "range": [s.frame_start, s.frame_end],
            "current": s.frame_current, "motion_blur": s.render.use_motion_blur,
        }

    before = scene_state()
    bpy.ops.gasvdb.add_gas(preset="smoke-column")
    gas = bpy.context.active_object
    after_add = scene_state()
    report["gas_fps"] = gas.gasvdb.animation.fps
    save_as(os.path.join(directory, "scene", "shot.blend"))
    gas.gasvdb.resolution = 12
    result = bpy.ops.gasvdb.bake_final()
    folder = os.path.dirname(preview.baked_file(gas, 1001))
    report["scene"] = {
        "before": before, "after_add": after_add, "after_bake": scene_state(), "result": sorted(result),
        "baked_frames": list(gas.gasvdb.baked_frames),
        "files": len([f for f in os.listdir(folder) if f.endswith(".vdb")]),
        "frame_1050_file": os.path.basename(current_file(gas)),
    }
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.context.scene.render.fps, bpy.context.scene.render.fps_base = 30, 1.001
    bpy.ops.gasvdb.add_gas(preset="steam-teacup")
    report["ntsc"] = {"after_add": scene_state(), "gas_fps": bpy.context.active_object.gasvdb.animation.fps}

    # 3. A 0–10 range bakes frame 0 (as frame 1's gas: gasvdb's time starts there).
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 0, 10
    bpy.ops.gasvdb.add_gas(preset="smoke-column")
    gas = bpy.context.active_object
    gas.gasvdb.resolution = 12
    save_as(os.path.join(directory, "zero", "zero.blend"))
    bpy.ops.gasvdb.bake_final()
    scene.frame_set(0)
    f0 = current_file(gas)
    scene.frame_set(10)
    f10 = current_file(gas)
    report["zero"] = {
        "baked_frames": list(gas.gasvdb.baked_frames),
        "files": sorted(f for f in os.listdir(os.path.dirname(f0)) if f.endswith(".vdb")),
        "frame_0": {"file": os.path.basename(f0), "voxels": density(gasvdb, f0)["active_voxels"]},
        "frame_10": {"file": os.path.basename(f10), "voxels": density(gasvdb, f10)["active_voxels"]},
        "range_after": [scene.frame_start, scene.frame_end],
    }

    # 4. v001 and v002 side by side; a Save As into another folder; a .blend moved alone.
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 3
    bpy.ops.gasvdb.add_gas(preset="smoke-column")
    gas = bpy.context.active_object
    gas.gasvdb.resolution = 16
    shots = os.path.join(directory, "shots")
    v001 = os.path.join(shots, "v001.blend")
    save_as(v001)
    bpy.ops.gasvdb.bake_final()
    bpy.ops.wm.save_mainfile()
    v001_files = digest(os.path.join(shots, "gasvdb", "v001"))
    v002 = os.path.join(shots, "v002.blend")
    save_as(v002)
    gas = next(o for o in bpy.data.objects if o.gasvdb.is_gas)
    v002_carried = gas.gasvdb.baked_pattern
    gas.gasvdb.smoke_column.density_scale = 0.25
    bpy.ops.gasvdb.bake_final()
    bpy.ops.wm.save_mainfile()
    v002_pattern = gas.gasvdb.baked_pattern
    v002_max = density(gasvdb, preview.baked_file(gas, 2))["max"]
    bpy.ops.wm.open_mainfile(filepath=v001)
    gas = next(o for o in bpy.data.objects if o.gasvdb.is_gas)
    report["versions"] = {
        "v001_unchanged": digest(os.path.join(shots, "gasvdb", "v001")) == v001_files,
        "v001_files": sorted(v001_files),
        "v001_pattern": gas.gasvdb.baked_pattern, "v001_status": gas.gasvdb.status,
        "v001_file": current_file(gas), "v001_max": density(gasvdb, current_file(gas))["max"],
        "v002_carried": v002_carried, "v002_pattern": v002_pattern, "v002_max": v002_max,
    }
    elsewhere = os.path.join(directory, "elsewhere", "deeper", "v003.blend")
    os.makedirs(os.path.dirname(elsewhere), exist_ok=True)
    save_as(elsewhere)
    bpy.ops.wm.open_mainfile(filepath=elsewhere)
    gas = next(o for o in bpy.data.objects if o.gasvdb.is_gas)
    path = current_file(gas)
    report["save_as_elsewhere"] = {
        "baked": preview.is_baked(gas), "file": path, "exists": os.path.exists(path),
        "inside_new_folder": os.path.realpath(path).startswith(os.path.realpath(os.path.dirname(elsewhere)) + os.sep),
        "status": gas.gasvdb.status,
    }
    lonely = os.path.join(directory, "lonely", "moved.blend")
    os.makedirs(os.path.dirname(lonely), exist_ok=True)
    shutil.copy(v001, lonely)  # the .blend alone, without its gasvdb folder
    bpy.ops.wm.open_mainfile(filepath=lonely)
    gas = next(o for o in bpy.data.objects if o.gasvdb.is_gas)
    path = current_file(gas)
    report["moved_alone"] = {"baked": preview.is_baked(gas), "exists": os.path.exists(path), "status": gas.gasvdb.status}

    # 5. Undo of Free Bake and of Bake Frames.
    bpy.ops.wm.open_mainfile(filepath=v001)
    gas = next(o for o in bpy.data.objects if o.gasvdb.is_gas)
    bpy.context.view_layer.objects.active = gas

    def agreement(g):
        claimed = preview.is_baked(g)
        there = claimed and os.path.exists(preview.baked_file(g, g.gasvdb.baked_frames[0]))
        return {"claims": claimed, "files": bool(there), "status": g.gasvdb.status, "pattern": g.gasvdb.baked_pattern}

    # Blender as a module has no window, so no undo stack (`ed.undo` cannot run): an undo
    # is reproduced as Blender's memfile undo makes it — the gas's properties put back as
    # they were before the step, then the `undo_post` handlers run.
    keys = ("baked_pattern", "baked_abs", "baked_frames", "bake_outdated", "show_preview", "status", "bake_missing")

    def snapshot(g):
        return {k: (tuple(getattr(g.gasvdb, k)) if k == "baked_frames" else getattr(g.gasvdb, k)) for k in keys}

    def undo(g, state):
        for k, v in state.items():
            setattr(g.gasvdb, k, v)
        for handler in bpy.app.handlers.undo_post:
            handler(bpy.context.scene)

    first_pattern = gas.gasvdb.baked_pattern
    start = snapshot(gas)
    bpy.ops.gasvdb.free_bake()
    freed = agreement(gas)
    undo(gas, start)
    undone_free = agreement(gas)
    gas.gasvdb.smoke_column.density_scale = 0.5
    edited = snapshot(gas)
    bpy.ops.gasvdb.bake_final()
    rebaked = agreement(gas)
    rebaked_max = density(gasvdb, preview.baked_file(gas, 2))["max"]
    undo(gas, edited)
    undone_bake = agreement(gas)
    undone_bake["same_as_first"] = gas.gasvdb.baked_pattern == first_pattern
    undone_bake["max"] = density(gasvdb, current_file(gas))["max"] if undone_bake["files"] else None
    undone_bake["rebaked_max"] = rebaked_max
    # Freed, saved (the freed version is removed), then undone: the claim goes with the files.
    before_free = snapshot(gas)
    bpy.ops.gasvdb.free_bake()
    bpy.ops.wm.save_mainfile()
    undo(gas, before_free)
    after_save = agreement(gas)
    report["undo"] = {
        "freed": freed, "undone_free": undone_free, "rebaked": rebaked, "undone_bake": undone_bake,
        "undone_after_save": after_save, "v001_max": report["versions"]["v001_max"],
    }

    # 6. A steam vessel moved 50 cm keeps the voxel size (preview and final bake).
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.gasvdb.add_gas(preset="steam-teacup")
    steam = bpy.context.active_object
    bpy.ops.mesh.primitive_cylinder_add(radius=0.04, depth=0.06, location=(0.0, 0.0, 0.03))
    cup = bpy.context.active_object
    steam.gasvdb.use_vessel = True
    steam.gasvdb.vessel_object = cup
    steam.gasvdb.resolution = 48
    save_as(os.path.join(directory, "vessel", "vessel.blend"))
    sizes = {}
    for where in ("here", "moved"):
        if where == "moved":
            cup.location.x += 0.5
            bpy.context.view_layer.update()
        bpy.ops.gasvdb.refresh(wait=True, object=steam.name)
        p = current_file(steam)
        d = density(gasvdb, p)
        bpy.ops.gasvdb.bake_final(frame_start=1, frame_end=1, object=steam.name)
        b = density(gasvdb, preview.baked_file(steam, 1))
        bpy.ops.gasvdb.free_bake(object=steam.name)
        sizes[where] = {
            "preview_voxel": d["voxel_size"], "final_voxel": b["voxel_size"], "voxels": d["active_voxels"],
            "bbox": d["world_bbox"], "status": steam.gasvdb.status,
        }
    sizes["scale"] = steam.scale.x
    report["vessel"] = sizes

    # 7. Previews follow a driver's source and an edited keyframe.
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.gasvdb.add_gas(preset="smoke-column")
    gas = bpy.context.active_object
    empty = bpy.data.objects.new("driver source", None)
    bpy.context.scene.collection.objects.link(empty)
    empty.location.x = 0.5
    fc = gas.driver_add("gasvdb.smoke_column.density_scale")
    var = fc.driver.variables.new()
    var.name = "x"
    var.type = "TRANSFORMS"
    var.targets[0].id = empty
    var.targets[0].transform_type = "LOC_X"
    fc.driver.expression = "x"
    bpy.context.view_layer.update()
    bpy.ops.gasvdb.refresh(wait=True)
    before_max = density(gasvdb, current_file(gas))["max"]
    empty.location.x = 1.5
    bpy.context.view_layer.update()
    preview.wait()
    driven_max = density(gasvdb, current_file(gas))["max"]
    # A keyframe's value edited in place (as the Graph Editor does).
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.gasvdb.add_gas(preset="smoke-column")
    gas = bpy.context.active_object
    gas.gasvdb.smoke_column.density_scale = 0.5
    gas.gasvdb.smoke_column.keyframe_insert("density_scale", frame=1)
    bpy.context.scene.frame_set(1)
    bpy.ops.gasvdb.refresh(wait=True)
    keyed_max = density(gasvdb, current_file(gas))["max"]
    from bl_ext.user_default.gasvdb import render_guard

    curve = next(c for c in render_guard._fcurves(gas) if c.data_path.endswith("density_scale"))
    curve.keyframe_points[0].co[1] = 1.5
    curve.keyframe_points[0].handle_left[1] = 1.5
    curve.keyframe_points[0].handle_right[1] = 1.5
    curve.update()
    gas.animation_data.action.update_tag() if hasattr(gas.animation_data.action, "update_tag") else None
    bpy.context.view_layer.update()
    preview.wait()
    edited_max = density(gasvdb, current_file(gas))["max"]
    report["follow"] = {
        "driver": [before_max, driven_max], "keyframe": [keyed_max, edited_max],
        "density_scale_after_edit": gas.gasvdb.smoke_column.density_scale,
    }
    # 8. A baked fire handed on: imported through the extension it glows as the live gas does;
    # through Blender's plain OpenVDB import it does not.
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    bpy.ops.gasvdb.add_gas(preset="fire-column", camera=True, lights=True)
    fire = bpy.context.active_object
    fire.gasvdb.resolution = 40
    tiny_render(scene, samples=32)
    scene.render.resolution_x, scene.render.resolution_y = 48, 64
    save_as(os.path.join(directory, "fire", "fire.blend"))
    scene.frame_set(6)

    def render_mean(name):
        scene.render.filepath = os.path.join(directory, "fire", name + ".exr")
        bpy.ops.render.render(write_still=True)
        return image_mean(scene.render.filepath)

    live = render_mean("live")
    bpy.ops.gasvdb.bake_final(frame_start=6, frame_end=6, object=fire.name)
    baked = preview.baked_file(fire, 6)
    fire.hide_render = True
    result = bpy.ops.gasvdb.import_bake(filepath=baked)
    imported = next(o for o in scene.objects if o.type == "VOLUME" and not o.gasvdb.is_gas)
    imported.matrix_world = fire.matrix_world
    through_extension = render_mean("imported")
    imported.hide_render = True
    before = set(bpy.data.objects)
    bpy.ops.object.volume_import(filepath=baked, directory=os.path.dirname(baked), files=[{"name": os.path.basename(baked)}])
    plain = next(o for o in bpy.data.objects if o not in before)
    plain.matrix_world = fire.matrix_world
    plain_mean = render_mean("plain")
    report["fire_import"] = {
        "result": sorted(result), "live": live, "imported": through_extension, "plain": plain_mean,
        "materials": [m.name for m in imported.data.materials],
    }
    print("GASVDB_JSON " + json.dumps(report), flush=True)


if len(sys.argv) > 3 and sys.argv[3] == "render":
    farm(sys.argv)
else:
    main(sys.argv)
