"""Procedural gas (gasvdb): bake one of Ebert's gases with the `gasvdb` program and import
it as a volume object, with a Principled Volume material (the files are render-ready: their
density is the extinction σt = τ·ρ, so the material's Density stays 1).

File › Import › Procedural gas (gasvdb), or the sidebar's "gasvdb" tab in the 3D view. Scripts
and tests: `bpy.ops.gasvdb.bake_import(preset=…, resolution=…, frame_start=…, frame_end=…,
executable=…, directory=…)`.
"""
import json
import os
import shutil
import tempfile

import bpy
from bpy.props import BoolProperty, IntProperty, StringProperty

from . import gas_scene
from .gas_scene import run_gasvdb


def addon_prefs(context):
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon else None


def find_executable(context, given=""):
    """The gasvdb program: the operator's, the preferences', then PATH."""
    prefs = addon_prefs(context)
    for candidate in (given, prefs.executable if prefs else "", shutil.which("gasvdb") or ""):
        path = bpy.path.abspath(candidate) if candidate else ""
        if path and os.path.isfile(path) and os.access(path, os.X_OK):
            return path
    return None


_PRESETS = []


def preset_names(exe):
    global _PRESETS
    if not _PRESETS and exe:
        try:
            _PRESETS = json.loads(run_gasvdb(exe, ["presets", "--json"]))
        except (RuntimeError, OSError, ValueError):
            _PRESETS = []
    return _PRESETS


class GASVDB_Preferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    executable: StringProperty(
        name="gasvdb program",
        description="Path of the gasvdb executable (empty: found on PATH)",
        subtype="FILE_PATH",
        default="",
    )

    def draw(self, context):
        self.layout.prop(self, "executable")


class GASVDB_OT_bake_import(bpy.types.Operator):
    """Bake a procedural gas with gasvdb and import it as a volume"""

    bl_idname = "gasvdb.bake_import"
    bl_label = "Procedural gas (gasvdb)"
    bl_options = {"REGISTER", "UNDO"}

    preset: StringProperty(
        name="Preset",
        description="An embedded preset's name (see `gasvdb presets`) or a preset file",
        default="steam-teacup",
    )
    resolution: IntProperty(
        name="Resolution",
        description="Voxels along the longest axis (0: the preset's own)",
        default=0,
        min=0,
        max=16384,
    )
    frame_start: IntProperty(name="First frame", default=1, min=1, max=99999)
    frame_end: IntProperty(name="Last frame", default=1, min=1, max=99999)
    executable: StringProperty(name="gasvdb program", description="Overrides the preferences", default="", subtype="FILE_PATH")
    directory: StringProperty(
        name="Folder",
        description="Where the .vdb files go (empty: a gasvdb folder beside the .blend, or a temporary folder)",
        default="",
        subtype="DIR_PATH",
    )
    lights: BoolProperty(name="Lights", description="Add the preset's lights", default=True)
    camera: BoolProperty(name="Camera", description="Add the preset's camera", default=True)
    surfaces: BoolProperty(
        name="Surfaces",
        description="Add the preset's surfaces (the teacup…) as meshes with their colours",
        default=True,
    )
    multi_lobe: BoolProperty(
        name="Exact phase",
        description="The preset's exact sum of Henyey-Greenstein lobes instead of a Principled Volume",
        default=False,
    )

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self)

    def folder(self):
        if self.directory:
            return bpy.path.abspath(self.directory)
        if bpy.data.filepath:
            return os.path.join(os.path.dirname(bpy.data.filepath), "gasvdb")
        return tempfile.mkdtemp(prefix="gasvdb-")

    def execute(self, context):
        exe = find_executable(context, self.executable)
        if not exe:
            self.report({"ERROR"}, "gasvdb not found: set its path in the add-on's preferences or put it on PATH")
            return {"CANCELLED"}
        if self.frame_end < self.frame_start:
            self.report({"ERROR"}, "the last frame comes before the first")
            return {"CANCELLED"}
        name = os.path.splitext(os.path.basename(self.preset))[0]
        folder = self.folder()
        os.makedirs(folder, exist_ok=True)
        frames = self.frame_end - self.frame_start + 1
        sequence = frames > 1 or self.frame_start != 1
        pattern = os.path.join(folder, f"{name}.####.vdb" if sequence else f"{name}.vdb")
        args = ["bake", self.preset, "--up", "z", "-q", "-o", pattern]
        if self.resolution > 0:
            args += ["--resolution", str(self.resolution)]
        if sequence:
            args += ["--frames", f"{self.frame_start}-{self.frame_end}"]
        files = [gas_scene.frame_path(pattern, self.frame_start + i) for i in range(frames)]
        try:
            run_gasvdb(exe, args)
            facts, _ = gas_scene.file_facts(exe, files[0])
        except (RuntimeError, OSError, ValueError) as e:
            self.report({"ERROR"}, f"gasvdb: {e}")
            return {"CANCELLED"}
        if facts is None:
            self.report({"ERROR"}, f"gasvdb: {files[0]} holds no gas baked by gasvdb")
            return {"CANCELLED"}
        before = set(bpy.data.objects)
        bpy.ops.object.volume_import(
            filepath=files[0],
            directory=folder,
            files=[{"name": os.path.basename(f)} for f in files],
            use_sequence_detection=frames > 1,
        )
        new = [o for o in bpy.data.objects if o not in before]
        if not new:
            self.report({"ERROR"}, "Blender did not import the volume")
            return {"CANCELLED"}
        obj = new[0]
        obj.name = name
        collection = bpy.data.collections.new(f"gasvdb {name}")
        context.scene.collection.children.link(collection)
        for c in list(obj.users_collection):
            c.objects.unlink(obj)
        collection.objects.link(obj)
        volume = obj.data
        scene = context.scene
        if frames > 1:
            volume.frame_start = self.frame_start
            volume.sequence_mode = "EXTEND"
            scene.frame_start, scene.frame_end = self.frame_start, self.frame_end
            scene.render.fps = max(1, round(float(facts["fps"])))
        volume.grids.load()
        gas_scene.use_velocity(volume, scene)
        mode = "lobes" if self.multi_lobe else "principled"
        volume.materials.append(gas_scene.gas_material(f"gasvdb {name}", facts, mode))
        if self.surfaces and facts["surfaces"]:
            obj_path = os.path.join(folder, f"{name}.surfaces.obj")
            try:
                run_gasvdb(exe, ["export", "obj", files[0], "-o", obj_path])
            except (RuntimeError, OSError) as e:
                self.report({"ERROR"}, f"gasvdb: {e}")
                return {"CANCELLED"}
            before_meshes = set(bpy.data.objects)
            bpy.ops.wm.obj_import(filepath=obj_path, forward_axis="NEGATIVE_Z", up_axis="Y")
            for o in set(bpy.data.objects) - before_meshes:
                for c in list(o.users_collection):
                    c.objects.unlink(o)
                collection.objects.link(o)
        if self.lights:
            gas_scene.add_lights(facts, collection)
        if self.camera:
            gas_scene.add_camera(facts, collection, scene, name=f"{name} camera")
        gas_scene.ensure_world(scene)
        self.report({"INFO"}, f"gasvdb: imported {name} ({frames} frame{'s' if frames > 1 else ''}) from {folder}")
        return {"FINISHED"}


class GASVDB_PT_panel(bpy.types.Panel):
    bl_label = "Procedural gas"
    bl_idname = "GASVDB_PT_panel"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "gasvdb"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.gasvdb
        exe = find_executable(context)
        if exe is None:
            layout.label(text="gasvdb not found (see the add-on's preferences)", icon="ERROR")
        names = [p["name"] for p in preset_names(exe)]
        layout.prop(settings, "preset")
        if names:
            layout.label(text="Presets: " + ", ".join(names))
        layout.prop(settings, "resolution")
        row = layout.row()
        row.prop(settings, "frame_start")
        row.prop(settings, "frame_end")
        op = layout.operator(GASVDB_OT_bake_import.bl_idname, text="Bake")
        op.preset = settings.preset
        op.resolution = settings.resolution
        op.frame_start = settings.frame_start
        op.frame_end = settings.frame_end


class GASVDB_Settings(bpy.types.PropertyGroup):
    preset: StringProperty(name="Preset", default="steam-teacup")
    resolution: IntProperty(name="Resolution", description="Voxels along the longest axis (0: the preset's own)", default=0, min=0, max=16384)
    frame_start: IntProperty(name="First frame", default=1, min=1, max=99999)
    frame_end: IntProperty(name="Last frame", default=1, min=1, max=99999)


def menu_import(self, context):
    self.layout.operator(GASVDB_OT_bake_import.bl_idname, text="Procedural gas (gasvdb)")


CLASSES = (GASVDB_Preferences, GASVDB_Settings, GASVDB_OT_bake_import, GASVDB_PT_panel)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.Scene.gasvdb = bpy.props.PointerProperty(type=GASVDB_Settings)
    bpy.types.TOPBAR_MT_file_import.append(menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(menu_import)
    del bpy.types.Scene.gasvdb
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
