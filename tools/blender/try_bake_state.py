"""What an artist must be able to trust, headless: installs the extension zip into a fresh
Blender user folder, then checks that Bake Frames bakes what is keyed (a smoke-column gas
with density_scale keyed 0.1 → 2.0 over frames 1–3), that a bake is a state (a frame change
and an edit leave the volume on the baked files, marked outdated; Free Bake returns to the
preview), that a saved unbaked gas reopens with a grid, that Shift+D makes an independent
twin, that a clipped envelope is reported, and that frames ≤ 0 preview. Prints a JSON line.

    HOME=$(mktemp -d) python try_bake_state.py ZIP DIR
"""
import json
import os
import sys

import bpy


def grid_max(gasvdb, path):
    info = gasvdb.info(path)
    return next(g["max"] for g in info["grids"] if g["name"] == "density")


def active_voxels(gasvdb, path):
    info = gasvdb.info(path)
    return next(g["active_voxels"] for g in info["grids"] if g["name"] == "density")


def current_file(obj):
    v = obj.data
    v.grids.load()
    return bpy.path.abspath(v.grids.frame_filepath or v.filepath)


def main(argv):
    zip_path, directory = argv[1:3]
    os.makedirs(directory, exist_ok=True)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    result = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    report = {"install": sorted(result), "blender": bpy.app.version_string}
    import gasvdb

    scene = bpy.context.scene
    # 0. Properties in Blender's axes (Z up), the preset's keys underneath.
    from bl_ext.user_default.gasvdb import properties

    bpy.ops.gasvdb.add_gas(preset="steam-teacup")
    tea = bpy.context.active_object
    loaded = gasvdb.load("steam-teacup")
    back = properties.params(tea)
    report["axes"] = {
        "center_blender": list(tea.gasvdb.steam.center),
        "center_preset": loaded["model"]["steam"]["center"],
        "center_back": back["model.steam.center"],
        "bounds_blender": [list(tea.gasvdb.object.bounds_min), list(tea.gasvdb.object.bounds_max)],
        "bounds_preset": [loaded["object"]["bounds_min"], loaded["object"]["bounds_max"]],
        "bounds_back": [back["object.bounds_min"], back["object.bounds_max"]],
    }
    tea.gasvdb.live = False
    tea.gasvdb.steam.center = (0.1, 0.2, 0.3)  # Blender's x, y, z: 0.3 up
    report["axes"]["set_back"] = properties.params(tea)["model.steam.center"]
    bpy.data.objects.remove(tea)
    # 0b. Units: every property of a schema length is a Blender length, every angle a
    # Blender angle (radians underneath, the preset's degrees given back).
    bpy.ops.gasvdb.add_gas(preset="smoke-column")
    smoke = bpy.context.active_object
    smoke.gasvdb.live = False
    units = {}
    for k in gasvdb.schema():
        section = k["section"]
        if not (section.startswith("model.") or section in properties.SECTIONS):
            continue
        group = getattr(smoke.gasvdb, properties.group_attribute(section), None)
        if group is None or k["name"] not in group.bl_rna.properties:
            continue
        prop = group.bl_rna.properties[k["name"]]
        if prop.type == "FLOAT":
            units[k["key"]] = {"schema": k["unit"], "unit": prop.unit, "subtype": prop.subtype,
                               "tooltip": prop.description, "soft": [prop.soft_min, prop.soft_max],
                               "hard": [prop.hard_min, prop.hard_max],
                               "schema_soft": [k["soft_min"], k["soft_max"]]}
    report["units"] = units
    swirl = gasvdb.load("smoke-column")["model"]["smoke_column"]["swirl_angle_deg"]
    report["angle"] = {
        "preset": swirl,
        "property": smoke.gasvdb.smoke_column.swirl_angle_deg,
        "back": properties.params(smoke)["model.smoke_column.swirl_angle_deg"],
    }
    bpy.data.objects.remove(smoke)
    # 0c. The panel as drawn for every preset with every section and switch on: which
    # fields it shows (a recording layout stands for the sidebar's).
    from bl_ext.user_default.gasvdb import panel

    class Layout:
        def __init__(self, log):
            self.log = log

        def prop(self, data, name, text=None, **kw):
            rna = data.bl_rna.properties[name]
            self.log.append({"owner": data.as_pointer(), "group": data.bl_rna.identifier,
                             "name": name, "type": rna.type,
                             "label": rna.name if text is None else text})

        def operator(self, *a, **kw):
            return type("Op", (), {})()

        def __getattr__(self, _name):
            return lambda *a, **kw: Layout(self.log)

    drawn = {}
    for p in gasvdb.presets():
        bpy.ops.gasvdb.add_gas(preset=p["name"])
        gas = bpy.context.active_object
        g = gas.gasvdb
        g.live = False
        for section in properties.OPTIONAL_SECTIONS:
            setattr(g, "use_" + section, True)
        log = []
        panel.GASVDB_PT_gas.draw(type("Panel", (), {"layout": Layout(log)})(), bpy.context)
        drawn[p["name"]] = log
        bpy.data.objects.remove(gas)
    report["panel"] = drawn
    # 0d. Messages in the panel's words: an envelope ticked without its object, a noise
    # scale of 0.
    bpy.ops.gasvdb.add_gas(preset="patchy-fog")
    fog = bpy.context.active_object
    fog.gasvdb.use_shape = True
    fog.gasvdb.shape.kind = "mesh"
    bpy.ops.gasvdb.refresh(wait=True)
    words = {"envelope": fog.gasvdb.status}
    fog.gasvdb.use_shape = False
    fog.gasvdb.object.noise_scale = (0.0, 1.0, 1.0)
    bpy.ops.gasvdb.refresh(wait=True)
    words["noise_scale"] = fog.gasvdb.status
    bpy.data.objects.remove(fog)
    # An impossible flame: tips hotter than its core.
    bpy.ops.gasvdb.add_gas(preset="fire-column")
    fire = bpy.context.active_object
    fire.gasvdb.emission.tip_temperature = fire.gasvdb.emission.core_temperature + 500.0
    bpy.ops.gasvdb.refresh(wait=True)
    words["flame"] = fire.gasvdb.status
    report["words"] = words
    bpy.data.objects.remove(fire)
    # 0e. The scene's light: a named choice that sets Cycles' volume bounces.
    scene = bpy.context.scene
    light = {"default": scene.gasvdb.light, "start": scene.cycles.volume_bounces}
    scene.gasvdb.light = "MULTIPLE"
    light["multiple"] = [scene.cycles.volume_bounces, scene.cycles.max_bounces]
    scene.gasvdb.volume_bounces = 100
    light["hundred"] = [scene.cycles.volume_bounces, scene.cycles.max_bounces]
    scene.gasvdb.light = "SINGLE"
    light["single"] = [scene.cycles.volume_bounces, scene.cycles.max_bounces]
    light["names"] = [i.name for i in scene.gasvdb.bl_rna.properties["light"].enum_items]
    report["light"] = light
    # 1. Keyed properties are baked frame by frame.
    bpy.ops.gasvdb.add_gas(preset="smoke-column")
    obj = bpy.context.active_object
    bpy.ops.gasvdb.refresh(wait=True)
    group = obj.gasvdb.smoke_column
    group.density_scale = 0.1
    group.keyframe_insert("density_scale", frame=1)
    group.density_scale = 2.0
    group.keyframe_insert("density_scale", frame=3)
    scene.frame_set(3)
    bpy.ops.gasvdb.refresh(wait=True)
    report["preview_max_3"] = grid_max(gasvdb, current_file(obj))
    blend = os.path.join(directory, "state.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    obj.gasvdb.resolution = 48
    report["bake_final"] = sorted(bpy.ops.gasvdb.bake_final("INVOKE_DEFAULT", frame_start=1, frame_end=3, wait=True))
    folder = os.path.dirname(bpy.path.abspath(obj.gasvdb.baked_pattern))
    report["files"] = sorted(f for f in os.listdir(folder) if f.endswith(".vdb") and not f.endswith(".shadows.vdb"))
    frames = [os.path.join(folder, f"{obj.name}.{f:04d}.vdb") for f in (1, 2, 3)]
    report["baked_max"] = [grid_max(gasvdb, f) for f in frames]
    # 2. A bake is a state: a frame change and an edit leave the baked sequence in place.
    scene.frame_set(2)
    bpy.ops.gasvdb.refresh(wait=True)
    report["after_frame_set"] = current_file(obj)
    obj.gasvdb.smoke_column.density_scale = 1.5
    bpy.ops.gasvdb.refresh(wait=True)
    report["after_edit"] = current_file(obj)
    report["outdated"] = obj.gasvdb.bake_outdated
    report["status_after_edit"] = obj.gasvdb.status
    bpy.ops.gasvdb.free_bake()
    bpy.ops.gasvdb.refresh(wait=True)
    report["after_free"] = current_file(obj)
    report["baked_after_free"] = list(obj.gasvdb.baked_frames)
    # 3. A saved unbaked gas reopens with a grid.
    bpy.ops.wm.save_as_mainfile(filepath=blend)
    bpy.ops.wm.open_mainfile(filepath=blend)
    bpy.ops.gasvdb.refresh(wait=True)
    obj = next(o for o in bpy.data.objects if o.gasvdb.is_gas)
    path = current_file(obj)
    report["reopened"] = {"file": path, "exists": os.path.exists(path)}
    report["reopened"]["active"] = active_voxels(gasvdb, path) if os.path.exists(path) else 0
    # 4. Shift+D: an independent twin (own id, volume, files).
    scene = bpy.context.scene
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.duplicate()
    twin = bpy.context.active_object
    bpy.ops.gasvdb.refresh(wait=True)
    original_file = current_file(obj)
    with open(original_file, "rb") as f:
        before = f.read()
    twin.gasvdb.smoke_column.density_scale = 0.05
    bpy.ops.gasvdb.refresh(wait=True, object=twin.name)
    bpy.ops.gasvdb.refresh(wait=True)
    with open(current_file(obj), "rb") as f:
        after = f.read()
    report["twin"] = {
        "uids": [obj.gasvdb.uid, twin.gasvdb.uid],
        "volumes": [obj.data.name, twin.data.name],
        "original_unchanged": before == after and current_file(obj) == original_file,
        "twin_file": current_file(twin),
        "status": twin.gasvdb.status,
    }
    # 5. An envelope moved out of the preset's box: the gas follows, or the clipping is said.
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.ops.gasvdb.add_gas(preset="patchy-fog")
    fog = bpy.context.active_object
    bpy.ops.gasvdb.refresh(wait=True, object=fog.name)
    report["fog_plain_active"] = active_voxels(gasvdb, current_file(fog))
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.5, location=(0.0, 0.0, 4.0))
    sphere = bpy.context.active_object
    fog.gasvdb.use_shape = True
    fog.gasvdb.shape_object = sphere
    bpy.ops.gasvdb.refresh(wait=True, object=fog.name)
    path = current_file(fog)
    report["moved_envelope"] = {
        "active": active_voxels(gasvdb, path) if os.path.exists(path) else 0,
        "status": fog.gasvdb.status,
    }
    # 6. Frames ≤ 0 (pre-roll) preview.
    bpy.context.scene.frame_set(0)
    bpy.ops.gasvdb.refresh(wait=True, object=fog.name)
    report["frame_0_status"] = fog.gasvdb.status
    bpy.context.scene.frame_set(-5)
    bpy.ops.gasvdb.refresh(wait=True, object=fog.name)
    report["frame_minus_5_status"] = fog.gasvdb.status
    # 7. The envelope object deleted (as the artist deletes it): it stops shaping the fog.
    bpy.ops.object.select_all(action="DESELECT")
    sphere.select_set(True)
    bpy.context.view_layer.objects.active = sphere
    bpy.ops.object.delete()
    bpy.ops.gasvdb.refresh(wait=True, object=fog.name)
    path = current_file(fog)
    report["deleted_envelope_active"] = active_voxels(gasvdb, path) if os.path.exists(path) else 0
    # 8. A curve without splines as the smoke's path: a message, no traceback.
    bpy.ops.gasvdb.add_gas(preset="smoke-column")
    smoke = bpy.context.active_object
    empty_curve = bpy.data.objects.new("no splines", bpy.data.curves.new("no splines", "CURVE"))
    bpy.context.scene.collection.objects.link(empty_curve)
    smoke.gasvdb.path_object = empty_curve
    bpy.ops.gasvdb.refresh(wait=True, object=smoke.name)
    report["empty_curve_status"] = smoke.gasvdb.status
    # 9. The memory limit is the artist's: a final bake past it is refused with gasvdb's reason.
    smoke.gasvdb.path_object = None
    bpy.ops.wm.save_as_mainfile(filepath=os.path.join(directory, "memory.blend"))
    smoke.gasvdb.resolution = 4096
    smoke.gasvdb.max_memory_gib = 0.25
    try:
        bpy.ops.gasvdb.bake_final(frame_start=1, frame_end=1, object=smoke.name)
        report["memory_refusal"] = None
    except RuntimeError as e:
        report["memory_refusal"] = str(e)
    # 10. Names never become paths: gases named to climb out of //gasvdb/ bake and free only
    # inside it, and nothing else under the work folder changes.
    names_dir = os.path.join(directory, "names", "deep")
    os.makedirs(names_dir, exist_ok=True)
    bystander = os.path.join(directory, "victim.0001.vdb")
    with open(bystander, "wb") as f:
        f.write(b"not gasvdb's")
    bpy.ops.wm.save_as_mainfile(filepath=os.path.join(names_dir, "names.blend"))
    cache_root = os.path.join(names_dir, "gasvdb")

    def tree():
        out = {}
        for top, _, files in os.walk(directory):
            for name in files:
                p = os.path.join(top, name)
                out[p] = os.path.getsize(p)
        return out

    before = {p: n for p, n in tree().items() if not p.endswith(".blend")}
    hostile = ["../../victim", "../x/../../victim", "a/b", "back\\slash", "ctl\x01\x7fname", "n" * 300, "..", "."]
    named = {"baked": [], "outside": [], "freed_left": [], "errors": []}
    for name in hostile:
        bpy.ops.gasvdb.add_gas(preset="smoke-column")
        gas = bpy.context.active_object
        gas.name = name
        gas.gasvdb.resolution = 16
        try:
            bpy.ops.gasvdb.bake_final(frame_start=1, frame_end=1, object=gas.name)
            named["baked"].append(gas.gasvdb.baked_pattern)
            bpy.ops.gasvdb.free_bake(object=gas.name)
        except RuntimeError as e:
            named["errors"].append(str(e))
    # Freed bakes stay for undo until the .blend is saved: then they are removed.
    bpy.ops.wm.save_mainfile()
    after = tree()
    for p in after:
        if p.endswith(".blend") or p.endswith(".blend1"):
            continue
        if p not in before and not os.path.realpath(p).startswith(os.path.realpath(cache_root) + os.sep):
            named["outside"].append(p)
    named["freed_left"] = [p for p in after if p.startswith(cache_root) and p.endswith(".vdb")]
    named["bystander_kept"] = os.path.exists(bystander) and open(bystander, "rb").read() == b"not gasvdb's"
    named["cache_root"] = cache_root
    report["hostile_names"] = named
    print("GASVDB_JSON " + json.dumps(report), flush=True)


main(sys.argv)
