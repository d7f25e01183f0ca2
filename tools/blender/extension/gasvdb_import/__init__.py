"""Procedural gas (gasvdb): bake one of Ebert's gases with the `gasvdb` program and import
it as a volume object, with a Principled Volume material (the files are render-ready: their
density is the extinction σt = τ·ρ, so the material's Density stays 1).

File › Import › Procedural gas (gasvdb), or the sidebar's "gasvdb" tab in the 3D view. Scripts
and tests: `bpy.ops.gasvdb.bake_import(preset=…, resolution=…, frame_start=…, frame_end=…,
executable=…, directory=…)`.
"""
import json
import math
import os
import shutil
import subprocess
import tempfile
import tomllib

import bpy
from bpy.props import BoolProperty, IntProperty, StringProperty


def addon_prefs(context):
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon else None


def find_executable(context, given=""):
    """The gasvdb program: the operator's, the preferences', then PATH."""
    prefs = addon_prefs(context)
    for candidate in (given, prefs.executable if prefs else "", shutil.which("gasvdb") or ""):
        if candidate and os.path.exists(bpy.path.abspath(candidate)):
            return bpy.path.abspath(candidate)
    return None


def run_gasvdb(exe, args):
    """Runs gasvdb; returns stdout, or raises RuntimeError with gasvdb's own message."""
    out = subprocess.run([exe, *args], capture_output=True, text=True)
    if out.returncode != 0:
        message = out.stderr.strip().removeprefix("gasvdb: error: ")
        raise RuntimeError(message or f"gasvdb exited with status {out.returncode}")
    return out.stdout


_PRESETS = []


def preset_names(exe):
    global _PRESETS
    if not _PRESETS and exe:
        try:
            _PRESETS = json.loads(run_gasvdb(exe, ["presets", "--json"]))
        except (RuntimeError, OSError, ValueError):
            _PRESETS = []
    return _PRESETS


def yup_to_blender(v):
    return (v[0], -v[2], v[1])


def gas_material(name, render, multi_lobe):
    """A Principled Volume (Density 1: the file holds σt; Color the albedo; anisotropy of the
    dominant lobe), or the exact sum of Henyey-Greenstein lobes."""
    albedo = float(render.get("albedo", 1.0))
    lobes = render.get("phase", [{"weight": 1.0, "g": 0.0}])
    mat = bpy.data.materials.new(name)
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    if not multi_lobe:
        pv = nodes.new("ShaderNodeVolumePrincipled")
        pv.inputs["Color"].default_value = (albedo, albedo, albedo, 1.0)
        pv.inputs["Density"].default_value = 1.0
        pv.inputs["Anisotropy"].default_value = float(max(lobes, key=lambda l: l["weight"])["g"])
        pv.inputs["Absorption Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        links.new(pv.outputs[0], out.inputs["Volume"])
        return mat
    attr = nodes.new("ShaderNodeAttribute")
    attr.attribute_name = "density"
    parts = [(albedo * float(l["weight"]), float(l["g"]), True) for l in lobes]
    if albedo < 1.0:
        parts.append((1.0 - albedo, 0.0, False))
    total = None
    for weight, g, scatter in parts:
        mul = nodes.new("ShaderNodeMath")
        mul.operation = "MULTIPLY"
        mul.inputs[1].default_value = weight
        links.new(attr.outputs["Fac"], mul.inputs[0])
        sh = nodes.new("ShaderNodeVolumeScatter" if scatter else "ShaderNodeVolumeAbsorption")
        if scatter:
            sh.inputs["Anisotropy"].default_value = g
        links.new(mul.outputs[0], sh.inputs["Density"])
        if total is None:
            total = sh
        else:
            add = nodes.new("ShaderNodeAddShader")
            links.new(total.outputs[0], add.inputs[0])
            links.new(sh.outputs[0], add.inputs[1])
            total = add
    links.new(total.outputs[0], out.inputs["Volume"])
    return mat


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
    resolution: IntProperty(name="Resolution", description="Voxels along the longest axis", default=128, min=1, max=16384)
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
        pattern = os.path.join(folder, f"{name}.####.vdb" if frames > 1 else f"{name}.vdb")
        args = ["bake", self.preset, "--resolution", str(self.resolution), "--up", "z", "-q", "-o", pattern]
        if frames > 1:
            args += ["--frames", f"{self.frame_start}-{self.frame_end}"]
        try:
            run_gasvdb(exe, args)
            info = json.loads(run_gasvdb(exe, ["info", "--json", first_file(pattern, self.frame_start, frames)]))
        except (RuntimeError, OSError, ValueError) as e:
            self.report({"ERROR"}, f"gasvdb: {e}")
            return {"CANCELLED"}
        density = next(g for g in info["grids"] if g["name"] == "density")
        preset = tomllib.loads(density["metadata"].get("gasvdb:parameters", ""))
        files = [first_file(pattern, self.frame_start + i, frames) for i in range(frames)]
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
        if frames > 1:
            volume.frame_start = self.frame_start
        volume.grids.load()
        if "vel" in [g.name for g in volume.grids]:
            volume.velocity_grid = "vel"
            volume.velocity_unit = "SECOND"
        volume.materials.append(gas_material(f"gasvdb {name}", preset.get("render", {}), self.multi_lobe))
        if self.surfaces and preset.get("surface"):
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
            for spec in preset.get("light", []):
                intensity = spec.get("intensity", [1.0, 1.0, 1.0])
                peak = max(max(intensity), 1e-12)
                if spec["type"] == "sun":
                    data = bpy.data.lights.new(spec["name"], "SUN")
                    data.energy = peak
                    data.angle = 0.0
                    lamp = bpy.data.objects.new(spec["name"], data)
                    from mathutils import Vector

                    d = Vector(yup_to_blender(spec["direction"])).normalized()
                    lamp.rotation_euler = d.to_track_quat("-Z", "Y").to_euler()
                else:
                    data = bpy.data.lights.new(spec["name"], "POINT")
                    data.energy = 4.0 * math.pi * peak
                    data.shadow_soft_size = 0.0
                    lamp = bpy.data.objects.new(spec["name"], data)
                    lamp.location = yup_to_blender(spec["position"])
                data.color = tuple(c / peak for c in intensity)
                collection.objects.link(lamp)
        if self.camera and "camera" in preset:
            from mathutils import Vector

            c = preset["camera"]
            cam_data = bpy.data.cameras.new(f"{name} camera")
            cam_data.sensor_fit = "VERTICAL"
            cam_data.angle = math.radians(float(c.get("fov_deg", 40.0)))
            cam = bpy.data.objects.new(f"{name} camera", cam_data)
            pos = Vector(yup_to_blender(c.get("position", [0.0, 0.0, 5.0])))
            target = Vector(yup_to_blender(c.get("look_at", [0.0, 0.0, 0.0])))
            cam.location = pos
            cam.rotation_euler = (target - pos).to_track_quat("-Z", "Y").to_euler()
            collection.objects.link(cam)
            context.scene.camera = cam
        self.report({"INFO"}, f"gasvdb: imported {name} ({frames} frame{'s' if frames > 1 else ''}) from {folder}")
        return {"FINISHED"}


def first_file(pattern, frame, frames):
    if frames == 1:
        return pattern
    return pattern.replace("####", f"{frame:04d}")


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
    resolution: IntProperty(name="Resolution", default=128, min=1, max=16384)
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
