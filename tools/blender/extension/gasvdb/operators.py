"""The operators: add a gas object (`gasvdb.add_gas`), wait for its preview
(`gasvdb.refresh`), bake its frames for the render (`gasvdb.bake_final`), and bake a preset and
import it as it is (`gasvdb.bake_import`).

A gas object's local space is its preset's world, Z up: the preset's bounds are its box,
and its transform places and sizes the gas. `add_gas` sets a real-world scale for the
preset's scene (table below), and, with lights, camera and surfaces on, puts the preset's
scene around it at that scale (a finite table, a World when the scene has none):

    model            metres per preset unit   so that
    steam            0.08 / 1.2               the teacup (1.2 units across) is 8 cm
    smoke_column     0.5                      the column (1.6 units) is 80 cm tall
    basic_gas, fog   2.0                      the slab (2 units) is 4 m across
"""
import os
import re
import time
import uuid

import bpy
import bpy.utils.previews
import gasvdb
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from . import baking, cache, gas_scene, preview, properties, sources

# Metres per preset unit of each model's scene (the table above).
REAL_SCALE = {"steam": 0.08 / 1.2, "smoke_column": 0.5, "basic_gas": 2.0, "patchy_fog": 2.0}
# An infinite plane (the teacup's table) becomes a square of this many times the largest
# other surface's half extent.
TABLE_SIZE = 6.0


def thumbnails():
    """The presets' thumbnails (gasvdb's own renders, `tools/blender/render_thumbnails.sh`),
    loaded once into a preview collection: name → preview."""
    global _THUMBNAILS
    if _THUMBNAILS is None:
        _THUMBNAILS = bpy.utils.previews.new()
        folder = os.path.join(os.path.dirname(__file__), "thumbnails")
        for f in sorted(os.listdir(folder)) if os.path.isdir(folder) else []:
            if f.endswith(".png"):
                _THUMBNAILS.load(f[:-4], os.path.join(folder, f), "IMAGE")
    return _THUMBNAILS


def preset_items(self, context):
    """The embedded presets for a list, each with its thumbnail."""
    global _PRESET_ITEMS, _PRESETS
    if _PRESETS is None:
        _PRESETS = gasvdb.presets()
    thumbs = thumbnails()
    icons = [thumbs[p["name"]].icon_id if p["name"] in thumbs else 0 for p in _PRESETS]
    # Kept between calls (Blender reads the strings later); made again when an icon's id
    # is given (a background Blender has none until a window asks).
    if [item[3] for item in _PRESET_ITEMS] != icons:
        _PRESET_ITEMS = [(p["name"], p["name"], p["description"], icon, i) for i, (p, icon) in enumerate(zip(_PRESETS, icons))]
    return _PRESET_ITEMS


_PRESET_ITEMS = []
_PRESETS = None
_THUMBNAILS = None


def gas_objects(context):
    return [o for o in context.scene.objects if o.gasvdb.is_gas]


def chosen(op, context):
    """The gas object operator `op` works on (`target` of its `object`), or None with the
    error reported."""
    obj = target(context, op.object)
    if obj is None:
        op.report({"ERROR"}, "select a procedural gas object")
    return obj


def target(context, name=""):
    """The gas object named `name`, else the active one, else the only one."""
    if name:
        obj = bpy.data.objects.get(name)
        return obj if obj is not None and obj.gasvdb.is_gas else None
    obj = context.active_object
    if obj is not None and obj.gasvdb.is_gas:
        return obj
    gases = gas_objects(context)
    return gases[0] if len(gases) == 1 else None


def gas_material(obj, facts, exact):
    """The gas's one material: a Principled Volume (Colour the albedo: 1 for the presets), or
    the exact lobes (Volume Scatter Colour 1). Cycles takes a volume's density in its
    object's space, so scaling the gas object keeps its look: nothing to compensate."""
    obj.gasvdb.exact_phase = exact
    return gas_scene.gas_material(f"gasvdb {obj.name}", facts, "lobes" if exact else "principled")


class GASVDB_OT_add_gas(bpy.types.Operator):
    """Add a procedural gas: a volume object whose properties are the preset's, previewed live"""

    bl_idname = "gasvdb.add_gas"
    bl_label = "Procedural Gas"
    bl_options = {"REGISTER", "UNDO"}

    preset: EnumProperty(name="Preset", description="The gas to start from", items=preset_items)
    lights: BoolProperty(name="Lights", description="Add the preset's lights", default=False)
    camera: BoolProperty(name="Camera", description="Add the preset's camera and image size", default=False)
    surfaces: BoolProperty(name="Surfaces", description="Add the preset's surfaces (the teacup…) as meshes", default=False)
    world: BoolProperty(name="World", description="Add a black World when the scene has none (Cycles shows no volume without one)", default=True)
    scale: FloatProperty(
        name="Scale",
        description="Metres per preset unit (0: the real-world scale of the preset's scene)",
        default=0.0, min=0.0,
    )
    exact_phase: BoolProperty(name="Exact phase", description="The preset's exact lobes instead of a Principled Volume", default=False)

    def execute(self, context):
        try:
            return self.add(context)
        except gasvdb.GasvdbError as e:
            self.report({"ERROR"}, f"gasvdb: {e}")
            return {"CANCELLED"}

    def add(self, context):
        scene = context.scene
        name = self.preset
        volume = bpy.data.volumes.new(name)
        obj = bpy.data.objects.new(name, volume)
        collection = bpy.data.collections.new(f"gasvdb {name}")
        scene.collection.children.link(collection)
        collection.objects.link(obj)
        with preview.held():
            g = obj.gasvdb
            g.is_gas = True
            g.uid = uuid.uuid4().hex[:12]
            g.owner = obj.name
            values = properties.load_preset(obj, self.preset)
        model = g.model
        s = self.scale or REAL_SCALE.get(model, 1.0)
        obj.scale = (s, s, s)
        obj.location = scene.cursor.location
        volume.render.precision = "FULL"
        volume.render.clipping = 0.0
        # The facts (σt factor, lights, camera) of this preset: from a small bake of it.
        facts = preset_facts(self.preset)
        volume.materials.append(gas_material(obj, facts, self.exact_phase))
        if self.world:
            gas_scene.ensure_world(scene)
        if self.surfaces and facts["surfaces"]:
            add_surfaces(obj, collection, facts)
        # The preset's lights and camera stand where the gas object puts the preset's world
        # (a point light's power scaled by s², its light falling with the squared distance).
        world = obj.matrix_basis.copy()
        placed = []
        if self.lights:
            for lamp in gas_scene.add_lights(facts, collection, prefix=f"{name} "):
                if lamp.data.type == "POINT":
                    lamp.data.energy *= s * s
                placed.append(lamp)
        if self.camera:
            placed.append(gas_scene.add_camera(facts, collection, scene, name=f"{name} camera"))
        for o in placed:
            o.matrix_world = world @ o.matrix_basis
            o.scale = (1.0, 1.0, 1.0)
        # The artist's scene keeps its frame rate: the gas takes the scene's instead
        # (its frame f is (f − 1) / fps seconds in).
        g.animation.use_fps = True
        g.animation.fps = scene.render.fps / scene.render.fps_base
        for o in context.view_layer.objects:
            o.select_set(False)
        obj.select_set(True)
        context.view_layer.objects.active = obj
        preview.request(obj, force=True)
        self.report({"INFO"}, f"gasvdb: added {name}")
        return {"FINISHED"}


def preset_facts(preset):
    """The importer facts of a preset (τ factor, lights, camera …): a 1-voxel Z-up bake's."""
    folder = os.path.join(preview.preview_root(), "facts")
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, f"{abs(hash(preset))}.vdb")
    import warnings

    with warnings.catch_warnings():  # a 1-voxel probe may well be empty: not the artist's gas
        warnings.simplefilter("ignore")
        gasvdb.bake(preset, path, resolution=1, up="z", shadows=False)
    facts, _ = gas_scene.facts_of(gasvdb.info(path))
    return facts


def import_surfaces(source, preset, path, collection, parent=None):
    """The surfaces of `source` (a preset or one of our files) as meshes (`gasvdb.export_obj`
    to `path`, the table a square TABLE_SIZE times the cup's size), turned Z-up by the OBJ
    importer, in `collection`, children of `parent` when given."""
    gasvdb.export_obj(source, path, plane_size=TABLE_SIZE * surface_extent(preset))
    before = set(bpy.data.objects)
    bpy.ops.wm.obj_import(filepath=path, forward_axis="NEGATIVE_Z", up_axis="Y")
    for o in set(bpy.data.objects) - before:
        for c in list(o.users_collection):
            c.objects.unlink(o)
        collection.objects.link(o)
        o.parent = parent


def add_surfaces(obj, collection, facts):
    """The preset's surfaces, parented to the gas object so that they stand with it in its
    (preset) space."""
    folder = os.path.join(preview.preview_root(), obj.gasvdb.uid)
    os.makedirs(folder, exist_ok=True)
    import_surfaces(obj.gasvdb.preset, obj.gasvdb.preset, os.path.join(folder, "surfaces.obj"), collection, obj)


def surface_extent(preset):
    """The largest half extent of the preset's finite surfaces (the cup's radius)."""
    surfaces = gasvdb.load(preset).get("surface", [])
    sizes = [max(s.get("radius", 0.0), s.get("saucer_radius", 0.0)) * s.get("scale", 1.0) for s in surfaces]
    return max(sizes + [0.0]) or 1.0


class GASVDB_OT_refresh(bpy.types.Operator):
    """Bake the selected gas's preview again now (or wait for the one being baked)"""

    bl_idname = "gasvdb.refresh"
    bl_label = "Refresh Gas Preview"

    wait: BoolProperty(name="Wait", description="Wait for the preview and load it (scripts, tests)", default=False)
    object: StringProperty(name="Object", description="The gas object (default: the active one)", default="")

    def execute(self, context):
        obj = target(context, self.object)
        if obj is not None and not preview.busy():
            preview.request(obj, force=True)
        if self.wait:
            preview.wait()
        return {"FINISHED"}


class GASVDB_OT_bake_final(bpy.types.Operator):
    """Bake the gas's frames at its final resolution into a new version of its cache folder
    (//gasvdb/<blend>/<gas>/vNNN/), leaving the scene as it is"""

    bl_idname = "gasvdb.bake_final"
    bl_label = "Bake Gas"
    bl_options = {"REGISTER", "UNDO"}

    frame_start: IntProperty(
        name="First frame", description="First frame (default: the scene's first); 0 and negative frames bake too",
        default=1, min=-1048574, max=1048574,
    )
    frame_end: IntProperty(
        name="Last frame", description="Last frame (default: the scene's last, or the first frame when only it is given)",
        default=1, min=-1048574, max=1048574,
    )
    object: StringProperty(name="Object", description="The gas object (default: the active one)", default="")
    set_scene: BoolProperty(
        name="Set the scene",
        description="Also set the scene's frame range and frame rate to the bake's and turn motion blur on (off: the scene stays as the artist set it)",
        default=False,
    )
    wait: BoolProperty(
        name="Wait",
        description="Return when every frame is written (scripts; without a window the bake always waits)",
        default=False,
        options={"SKIP_SAVE"},
    )

    _thread = None
    _timer = None

    def frames(self, context):
        """The frames to bake: those given, else the scene's range."""
        scene = context.scene
        given = self.properties.is_property_set
        first = self.frame_start if given("frame_start") else scene.frame_start
        if given("frame_end"):
            last = self.frame_end
        else:
            last = first if given("frame_start") else scene.frame_end
        return first, max(first, last)

    def prepare(self, context):
        obj = target(context, self.object)
        if obj is None:
            return None, "select a procedural gas object"
        if not bpy.data.filepath:
            return None, "save the .blend first: the bake goes into a gasvdb folder beside it"
        first, last = self.frames(context)
        # What is keyed is what is baked: every frame's properties (fcurves, drivers, NLA)
        # and its linked objects' evaluated geometry, read with the scene at that frame.
        scene = context.scene
        here, sub = scene.frame_current, scene.frame_subframe
        frames = []
        resolution = obj.gasvdb.resolution or None
        try:
            with preview.held():
                for f in range(first, last + 1):
                    scene.frame_set(f)
                    frames.append(dict(baking.frame_job(obj, resolution, final=True), frame=f))
        except Exception as e:  # a linked object that cannot be evaluated
            return None, f"cannot read the gas's linked objects: {e}"
        finally:
            with preview.held():
                scene.frame_set(here, subframe=sub)
        # A new version of the gas's folder: older bakes stay for undo until the .blend is saved.
        try:
            pattern = cache.new_version(obj)
        except (ValueError, OSError) as e:
            return None, f"cannot write the bake's folder: {getattr(e, 'strerror', None) or e}"
        job = {
            "preset": obj.gasvdb.preset, "pattern": pattern,
            "frames": (first, last), "per_frame": frames,
            "max_memory": int(obj.gasvdb.max_memory_gib * (1 << 30)),
            "progress": 0.0, "cancel": False, "error": None, "summaries": [], "object": obj.name,
            "set_scene": self.set_scene or obj.gasvdb.set_scene,
        }
        return job, None

    @staticmethod
    def run(job):
        """Bakes the frames: one sequence when nothing changes from frame to frame (the
        solid space's own motion is the library's) and no frame is ≤ 0, else frame by frame
        with each frame's values, each into its file (`baking.file_number`)."""
        per = job["per_frame"]
        first, last = job["frames"]
        keys = ("set", "arrays", "resolution")
        same = first >= 1 and all(all(p[k] == per[0][k] for k in keys) for p in per)
        if same:
            runs = [(job["pattern"], (first, last), per[0])]
        else:
            runs = [
                (gasvdb.frame_path(job["pattern"], baking.file_number(p["frame"], first)), baking.gas_frame(p["frame"]), p)
                for p in per
            ]
        try:
            for i, (output, frames, p) in enumerate(runs):

                def progress(fraction, i=i):
                    job["progress"] = (i + fraction) / len(runs)
                    return not job["cancel"]

                job["summaries"].append(baking.bake_frame(
                    job["preset"], p, output, frames, max_memory=job["max_memory"], progress=progress,
                ))
                if job["cancel"]:
                    raise gasvdb.GasvdbError("cancelled")
        except gasvdb.GasvdbError as e:
            job["error"] = str(e)
        except Exception as e:  # the bake must never leave a traceback in the artist's face
            job["error"] = f"{type(e).__name__}: {e}"

    def execute(self, context):
        job, problem = self.prepare(context)
        if problem:
            self.report({"ERROR"}, problem)
            return {"CANCELLED"}
        self.run(job)
        return self.finish(context, job)

    def invoke(self, context, event):
        if self.wait or context.window is None:
            return self.execute(context)
        job, problem = self.prepare(context)
        if problem:
            self.report({"ERROR"}, problem)
            return {"CANCELLED"}
        import threading

        self._job = job
        self._thread = threading.Thread(target=self.run, args=(job,), daemon=True)
        self._thread.start()
        wm = context.window_manager
        wm.progress_begin(0, 100)
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        wm = context.window_manager
        if event.type == "ESC":
            self._job["cancel"] = True
        if event.type == "TIMER":
            wm.progress_update(int(100 * self._job["progress"]))
            if not self._thread.is_alive():
                wm.event_timer_remove(self._timer)
                wm.progress_end()
                return self.finish(context, self._job)
        return {"PASS_THROUGH"}

    def finish(self, context, job):
        if job["error"]:
            # A cancelled or failed bake leaves no partial version behind.
            folder = os.path.dirname(job["pattern"])
            cache.remove_version(folder, os.path.dirname(folder))
            self.report({"ERROR"}, f"gasvdb: {job['error']}")
            return {"CANCELLED"}
        obj = bpy.data.objects[job["object"]]
        first, last = job["frames"]
        scene = context.scene
        g = obj.gasvdb
        g.baked_pattern = cache.relative_to(job["pattern"], bpy.data.filepath)
        g.baked_abs = job["pattern"]
        g.baked_frames = (first, last)
        g.bake_outdated = False
        g.show_preview = False
        if job["set_scene"]:
            # Only when the artist asks: the scene plays the bake.
            scene.frame_start, scene.frame_end = first, last
            gas_scene.set_fps(scene, float(g.animation.fps))
            scene.render.use_motion_blur = True
        preview.show_bake(obj, scene)
        # The sequence's current file is chosen when the scene evaluates its frame.
        with preview.held():
            scene.frame_set(scene.frame_current, subframe=scene.frame_subframe)
        obj.data.grids.load()
        summaries = []
        for s in job["summaries"]:
            summaries.extend(s.get("frames", [s]))
        empty = [first + i for i, s in enumerate(summaries) if s.get("active_voxels", 1) == 0]
        warnings = list(dict.fromkeys(w for s in summaries for w in s.get("warnings", [])))
        g.status = f"baked frames {first}–{last}" + "".join(f"; warning: {w}" for w in warnings)
        for w in warnings:
            self.report({"WARNING"}, f"gasvdb: {w}")
        if empty:
            self.report({"WARNING"}, f"gasvdb: {obj.name}: frames {empty} hold no gas")
            g.status += f"; frames {empty} hold no gas"
        self.report({"INFO"}, f"gasvdb: baked {obj.name}, frames {first}–{last} into {os.path.dirname(job['pattern'])}")
        return {"FINISHED"}


class GASVDB_OT_switch_preset(bpy.types.Operator):
    """Start the gas again from another preset (an embedded one, or a preset file such as one
    Save as Preset wrote): its values replace the gas's; the object, its place, its scale and
    its linked objects stay"""

    bl_idname = "gasvdb.switch_preset"
    bl_label = "Switch Preset"
    bl_options = {"REGISTER", "UNDO"}

    preset: EnumProperty(name="Preset", description="The gas to start from again", items=preset_items)
    filepath: StringProperty(
        name="File", description="A preset file to start from instead (.toml; empty: the preset above)",
        subtype="FILE_PATH", default="",
    )
    object: StringProperty(name="Object", description="The gas object (default: the active one)", default="")

    def execute(self, context):
        obj = chosen(self, context)
        if obj is None:
            return {"CANCELLED"}
        preset = bpy.path.abspath(self.filepath) if self.filepath else self.preset
        try:
            gasvdb.load(preset)  # refused before anything of the gas changes
            facts = preset_facts(preset)
        except gasvdb.GasvdbError as e:
            self.report({"ERROR"}, f"gasvdb: {e}")
            return {"CANCELLED"}
        with preview.held():
            properties.load_preset(obj, preset)
            material = gas_material(obj, facts, obj.gasvdb.exact_phase)
            if obj.data.materials:
                obj.data.materials[0] = material
            else:
                obj.data.materials.append(material)
        preview.request(obj, force=True)
        self.report({"INFO"}, f"gasvdb: {obj.name} starts from {preset} now")
        return {"FINISHED"}


class GASVDB_OT_save_preset(bpy.types.Operator):
    """Save the gas as a preset file to keep: its values at this frame (keyed ones as they are
    now) and its shape objects' meshes beside it as .obj files; `gasvdb bake` of the file bakes
    what Bake Frames bakes at this frame"""

    bl_idname = "gasvdb.save_preset"
    bl_label = "Save as Preset"

    filepath: StringProperty(name="File", description="The preset file to write (.toml)", subtype="FILE_PATH")
    filter_glob: StringProperty(default="*.toml", options={"HIDDEN"})
    object: StringProperty(name="Object", description="The gas object (default: the active one)", default="")

    def invoke(self, context, event):
        obj = chosen(self, context)
        if obj is None:
            return {"CANCELLED"}
        if not self.filepath:
            folder = os.path.dirname(bpy.data.filepath) if bpy.data.filepath else os.getcwd()
            self.filepath = os.path.join(folder, f"{bpy.path.clean_name(obj.name)}.toml")
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        obj = chosen(self, context)
        if obj is None:
            return {"CANCELLED"}
        if not self.filepath:
            self.report({"ERROR"}, "gasvdb: choose the preset file to write")
            return {"CANCELLED"}
        path = bpy.path.abspath(self.filepath)
        if not path.lower().endswith(".toml"):
            path += ".toml"
        try:
            job = baking.frame_job(obj, obj.gasvdb.resolution or None, final=True)
            saved = gasvdb.save_preset(
                obj.gasvdb.preset, path, set=job["set"], resolution=job["resolution"], **job["arrays"],
            )
        except gasvdb.GasvdbError as e:
            self.report({"ERROR"}, f"gasvdb: {e}")
            return {"CANCELLED"}
        except Exception as e:  # a linked object that cannot be evaluated
            self.report({"ERROR"}, f"gasvdb: cannot read the gas's linked objects: {e}")
            return {"CANCELLED"}
        frame = baking.gas_frame(context.scene.frame_current)
        meshes = ", ".join(os.path.basename(m) for m in saved["meshes"])
        self.report(
            {"INFO"},
            f"gasvdb: saved {obj.name} as {saved['preset']}" + (f" with {meshes}" if meshes else "")
            + f"; `gasvdb bake {os.path.basename(path)} --up z --no-shadows --frames {frame}` bakes this frame's file",
        )
        return {"FINISHED"}


class GASVDB_OT_import_stage(bpy.types.Operator):
    """Import a USD stage gasvdb wrote (export usd, bake --usd) and finish what Blender's USD
    importer leaves undone: the volume's material, the lights' radiometric values and the
    active camera"""

    bl_idname = "gasvdb.import_stage"
    bl_label = "gasvdb USD stage (.usda)"
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(name="File", description="The .usda stage", subtype="FILE_PATH")
    filter_glob: StringProperty(default="*.usda", options={"HIDDEN"})
    exact_phase: BoolProperty(name="Exact phase", description="The bake's exact lobes instead of a Principled Volume", default=True)

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        if not self.filepath or not os.path.isfile(self.filepath):
            self.report({"ERROR"}, f"gasvdb: no stage at {self.filepath or '(none)'}")
            return {"CANCELLED"}
        before = set(bpy.data.objects)
        result = bpy.ops.wm.usd_import(filepath=self.filepath)
        if "FINISHED" not in result:
            self.report({"ERROR"}, f"gasvdb: Blender could not import {self.filepath}")
            return {"CANCELLED"}
        scene = context.scene
        new = [o for o in bpy.data.objects if o not in before]
        fixed = []
        for obj in new:
            if obj.type == "VOLUME":
                # The importer binds no material to a volume (it reads UsdPreviewSurface
                # only): the bake's own, from its facts.
                v = obj.data
                v.grids.load()
                path = bpy.path.abspath(v.grids.frame_filepath or v.filepath)
                try:
                    facts, _ = gas_scene.facts_of(gasvdb.info(path))
                except gasvdb.GasvdbError as e:
                    self.report({"WARNING"}, f"gasvdb: {obj.name}: {e}")
                    continue
                if facts is None:
                    continue
                v.render.precision = "FULL"
                v.render.clipping = 0.0
                v.materials.clear()
                mode = "lobes" if self.exact_phase else "principled"
                v.materials.append(gas_scene.gas_material(f"gasvdb {obj.name}", facts, mode))
                gas_scene.use_velocity(v, scene, motion_blur=scene.render.use_motion_blur)
                if facts.get("camera"):
                    cam = facts["camera"]
                    scene.render.resolution_x = int(cam.get("width", scene.render.resolution_x))
                    scene.render.resolution_y = int(cam.get("height", scene.render.resolution_y))
                fixed.append(obj.name)
            elif obj.type == "LIGHT":
                # Blender's importer makes a DistantLight's intensity a sun of 4× it and a
                # SphereLight's a point lamp of π× it; the stage holds irradiance E and radiant
                # intensity I: a sun of strength E, a point of power 4π·I.
                light = obj.data
                if light.type == "SUN":
                    light.energy = light.energy / 4.0
                elif light.type == "POINT":
                    light.energy = light.energy * 4.0
                if hasattr(light, "normalize"):
                    light.normalize = True
            elif obj.type == "CAMERA":
                scene.camera = obj  # the importer makes none active
        gas_scene.ensure_world(scene)
        self.report({"INFO"}, f"gasvdb: imported {os.path.basename(self.filepath)}: {len(new)} objects, {len(fixed)} gas volumes")
        return {"FINISHED"}


class GASVDB_OT_free_bake(bpy.types.Operator):
    """Free the gas's baked frames and return to the live preview (undo brings the bake back:
    its files stay until the .blend is saved without it)"""

    bl_idname = "gasvdb.free_bake"
    bl_label = "Free Bake"
    bl_options = {"REGISTER", "UNDO"}

    object: StringProperty(name="Object", description="The gas object (default: the active one)", default="")

    def execute(self, context):
        obj = chosen(self, context)
        if obj is None:
            return {"CANCELLED"}
        g = obj.gasvdb
        g.baked_frames = (0, 0)
        g.baked_pattern = ""
        g.baked_abs = ""
        g.bake_outdated = False
        obj.data.is_sequence = False
        g.status = "bake freed (its files are removed when the .blend is saved)"
        preview.request(obj, force=True)
        return {"FINISHED"}


class GASVDB_OT_bake_import(bpy.types.Operator):
    """Bake a preset with gasvdb and import it as a volume (no live properties)"""

    bl_idname = "gasvdb.bake_import"
    bl_label = "Procedural gas (gasvdb)"
    bl_options = {"REGISTER", "UNDO"}

    preset: StringProperty(name="Preset", description="An embedded preset's name or a preset file", default="steam-teacup")
    resolution: IntProperty(name="Resolution", description="Voxels along the longest axis (0: the preset's own)", default=0, min=0, max=16384)
    frame_start: IntProperty(name="First frame", default=1, min=1, max=99999)
    frame_end: IntProperty(name="Last frame", default=1, min=1, max=99999)
    directory: StringProperty(
        name="Folder", description="Where the .vdb files go (empty: a gasvdb folder beside the saved .blend)",
        default="", subtype="DIR_PATH",
    )
    lights: BoolProperty(name="Lights", description="Add the preset's lights", default=True)
    camera: BoolProperty(name="Camera", description="Add the preset's camera", default=True)
    surfaces: BoolProperty(name="Surfaces", description="Add the preset's surfaces (the teacup…) as meshes", default=True)
    multi_lobe: BoolProperty(name="Exact phase", description="The preset's exact lobes instead of a Principled Volume", default=False)

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        if self.frame_end < self.frame_start:
            self.report({"ERROR"}, "the last frame comes before the first")
            return {"CANCELLED"}
        if self.directory:
            folder = bpy.path.abspath(self.directory)
        elif bpy.data.filepath:
            folder = os.path.join(os.path.dirname(bpy.data.filepath), "gasvdb")
        else:
            self.report({"ERROR"}, "save the .blend first, or give a folder: the bake goes beside the .blend")
            return {"CANCELLED"}
        name = os.path.splitext(os.path.basename(self.preset))[0]
        frames = self.frame_end - self.frame_start + 1
        sequence = frames > 1 or self.frame_start != 1
        pattern = os.path.join(folder, f"{name}.####.vdb" if sequence else f"{name}.vdb")
        files = [gasvdb.frame_path(pattern, self.frame_start + i) for i in range(frames)]
        try:
            gasvdb.bake(
                self.preset, pattern, resolution=self.resolution or None, up="z",
                frames=(self.frame_start, self.frame_end) if sequence else None,
            )
            facts, _ = gas_scene.facts_of(gasvdb.info(files[0]))
        except gasvdb.GasvdbError as e:
            self.report({"ERROR"}, f"gasvdb: {e}")
            return {"CANCELLED"}
        try:
            obj, collection = import_volume(context, files, name, facts, "lobes" if self.multi_lobe else "principled", motion_blur=True)
        except RuntimeError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        scene = context.scene
        if sequence:
            obj.data.frame_start = self.frame_start
            obj.data.frame_offset = self.frame_start - 1
            scene.frame_start, scene.frame_end = self.frame_start, self.frame_end
            gas_scene.set_fps(scene, float(facts["fps"]))
        if self.surfaces and facts["surfaces"]:
            import_surfaces(files[0], self.preset, os.path.join(folder, f"{name}.surfaces.obj"), collection)
        if self.lights:
            gas_scene.add_lights(facts, collection)
        if self.camera:
            gas_scene.add_camera(facts, collection, scene, name=f"{name} camera")
        gas_scene.ensure_world(scene)
        self.report({"INFO"}, f"gasvdb: imported {name} ({frames} frame{'s' if frames > 1 else ''}) from {folder}")
        return {"FINISHED"}


def import_volume(context, files, name, facts, mode, motion_blur=None):
    """Imports the gasvdb bake `files` (one file, or a sequence's files in order) as a volume
    object `name` in a collection of its own, with the material its facts ask for (`mode`:
    `principled` or `lobes`, `gas_scene.gas_material`): its density, blackbody glow and
    colour as gasvdb renders them; a `vel` grid is its velocity (motion blur turned on only
    with `motion_blur`). Returns (object, collection)."""
    folder = os.path.dirname(files[0])
    sequence = len(files) > 1
    before = set(bpy.data.objects)
    bpy.ops.object.volume_import(
        filepath=files[0], directory=folder,
        files=[{"name": os.path.basename(f)} for f in files],
        use_sequence_detection=sequence,
    )
    new = [o for o in bpy.data.objects if o not in before]
    if not new:
        raise RuntimeError("Blender did not import the volume")
    obj = new[0]
    obj.name = name
    collection = bpy.data.collections.new(f"gasvdb {name}")
    context.scene.collection.children.link(collection)
    for c in list(obj.users_collection):
        c.objects.unlink(obj)
    collection.objects.link(obj)
    volume = obj.data
    if sequence:
        volume.sequence_mode = "EXTEND"
    volume.render.precision = "FULL"
    volume.render.clipping = 0.0
    volume.grids.load()
    scene = context.scene
    gas_scene.use_velocity(volume, scene, motion_blur=scene.render.use_motion_blur if motion_blur is None else motion_blur)
    gas_scene.place_volume(obj, facts)
    volume.materials.clear()
    volume.materials.append(gas_scene.gas_material(f"gasvdb {name}", facts, mode))
    return obj, collection


class GASVDB_OT_import_bake(bpy.types.Operator):
    """Import a .vdb file (or its whole frame sequence) that gasvdb baked, with the material
    its metadata asks for: the density's extinction, the blackbody glow of its temperature
    and the colour of its color grid (Blender's own OpenVDB importer shows none of these)"""

    bl_idname = "gasvdb.import_bake"
    bl_label = "gasvdb bake (.vdb)"
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(name="File", description="A .vdb file gasvdb baked (a frame of a sequence imports the sequence)", subtype="FILE_PATH")
    filter_glob: StringProperty(default="*.vdb", options={"HIDDEN"})
    sequence: BoolProperty(name="Sequence", description="Import every frame of the file's sequence (NAME.####.vdb beside it)", default=True)
    exact_phase: BoolProperty(
        name="Exact phase",
        description="The bake's exact sum of Henyey-Greenstein lobes (off: a Principled Volume of its main lobe)",
        default=True,
    )

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        path = bpy.path.abspath(self.filepath)
        if not path or not os.path.isfile(path):
            self.report({"ERROR"}, f"gasvdb: no file at {self.filepath or '(none)'}")
            return {"CANCELLED"}
        try:
            facts, _ = gas_scene.facts_of(gasvdb.info(path))
        except gasvdb.GasvdbError as e:
            self.report({"ERROR"}, f"gasvdb: {e}")
            return {"CANCELLED"}
        if facts is None:
            self.report({"ERROR"}, f"gasvdb: {os.path.basename(path)} is not a gasvdb bake (no density grid with gasvdb's metadata): use File › Import › OpenVDB")
            return {"CANCELLED"}
        files = [path]
        stem = re.fullmatch(r"(.*?)(\d+)\.vdb", os.path.basename(path))
        if self.sequence and stem:
            pattern = os.path.join(os.path.dirname(path), stem.group(1) + "#" * len(stem.group(2)) + ".vdb")
            found = gas_scene.sequence_files(pattern)
            if len(found) > 1:
                files = [p for _, p in found]
        name = re.sub(r"[._]?\d*$", "", os.path.splitext(os.path.basename(files[0]))[0]) or "gas"
        try:
            obj, _ = import_volume(context, files, name, facts, "lobes" if self.exact_phase else "principled")
        except RuntimeError as e:
            self.report({"ERROR"}, f"gasvdb: {e}")
            return {"CANCELLED"}
        if len(files) > 1:
            first = int(re.search(r"(\d+)\.vdb$", files[0]).group(1))
            obj.data.frame_start = first
            obj.data.frame_offset = first - 1
        gas_scene.ensure_world(context.scene)
        self.report({"INFO"}, f"gasvdb: imported {name} ({len(files)} file{'s' if len(files) > 1 else ''}) with its material")
        return {"FINISHED"}


class GASVDB_OT_add_obstacle(bpy.types.Operator):
    """Mark a mesh object as an obstacle the gas's flow goes around (the selected mesh, if
    one other than the gas is selected): the flow is switched on"""

    bl_idname = "gasvdb.add_obstacle"
    bl_label = "Add Obstacle"
    bl_options = {"REGISTER", "UNDO"}

    object: StringProperty(name="Object", description="The gas object (default: the active one)", default="")
    obstacle: StringProperty(name="Obstacle", description="The mesh object to mark (default: a selected one)", default="")

    def execute(self, context):
        obj = target(context, self.object)
        if obj is None:
            self.report({"ERROR"}, "gasvdb: no gas object to add an obstacle to")
            return {"CANCELLED"}
        g = obj.gasvdb
        if self.obstacle:
            pick = bpy.data.objects.get(self.obstacle)
        else:
            pick = next((o for o in context.selected_objects if o != obj and o.type == "MESH"), None)
        if pick is not None and (pick.type != "MESH" or pick == obj):
            self.report({"ERROR"}, f"gasvdb: {pick.name} is not a mesh object other than the gas")
            return {"CANCELLED"}
        if pick is not None and any(o.object == pick for o in g.obstacles):
            self.report({"WARNING"}, f"gasvdb: {pick.name} is an obstacle already")
            return {"CANCELLED"}
        item = g.obstacles.add()
        item.object = pick
        g.use_flow = True  # nothing carries the gas around an obstacle without a flow
        preview.request(obj)
        return {"FINISHED"}


class GASVDB_OT_remove_obstacle(bpy.types.Operator):
    """Unmark an obstacle: the flow no longer goes around it"""

    bl_idname = "gasvdb.remove_obstacle"
    bl_label = "Remove Obstacle"
    bl_options = {"REGISTER", "UNDO"}

    object: StringProperty(name="Object", description="The gas object (default: the active one)", default="")
    index: IntProperty(name="Index", description="Which obstacle of the gas's list", default=0, min=0)

    def execute(self, context):
        obj = target(context, self.object)
        if obj is None or self.index >= len(obj.gasvdb.obstacles):
            return {"CANCELLED"}
        obj.gasvdb.obstacles.remove(self.index)
        preview.request(obj)
        return {"FINISHED"}


CLASSES = (
    GASVDB_OT_add_gas, GASVDB_OT_refresh, GASVDB_OT_bake_final, GASVDB_OT_free_bake, GASVDB_OT_switch_preset, GASVDB_OT_save_preset,
    GASVDB_OT_import_stage,
    GASVDB_OT_bake_import, GASVDB_OT_import_bake, GASVDB_OT_add_obstacle, GASVDB_OT_remove_obstacle,
)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)


def unregister():
    global _THUMBNAILS, _PRESET_ITEMS
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
    if _THUMBNAILS is not None:
        bpy.utils.previews.remove(_THUMBNAILS)
        _THUMBNAILS, _PRESET_ITEMS = None, []
