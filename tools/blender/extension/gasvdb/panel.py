"""The sidebar's "gasvdb" tab: the active gas object's properties, grouped as its preset is
(model, object and noise space, animation, envelope, vessel or path, flow and its
obstacles, render, grid), its
preview and its final bake;
and Add › Volume › Procedural Gas."""
import bpy

from . import cache, properties


def draw_section(layout, obj, section):
    """The box of `section`'s fields, titled as the messages name it (`properties.TITLES`)."""
    group = getattr(obj.gasvdb, properties.group_attribute(section))
    box = layout.box()
    box.label(text=properties.TITLES[section.split(".", 1)[0]])
    placed = properties.placed_keys(obj, section)
    for k in properties.keys_of(section):
        if k["name"] in placed:
            continue
        if k["name"] == "max_density" and hasattr(group, "peak_density"):
            # Its root acts unevenly: the panel sets it through the density it gives.
            box.prop(group, "peak_density")
            continue
        if k["optional"]:
            # The switch says what it sets; the value beside it needs no label of its own.
            row = box.row(align=True)
            row.prop(group, "use_" + k["name"], text=group.bl_rna.properties[k["name"]].name)
            sub = row.row()
            sub.enabled = getattr(group, "use_" + k["name"])
            sub.prop(group, k["name"], text="")
        else:
            box.prop(group, k["name"])


class GASVDB_PT_gas(bpy.types.Panel):
    bl_label = "Procedural Gas"
    bl_idname = "GASVDB_PT_gas"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "gasvdb"

    def draw(self, context):
        layout = self.layout
        obj = context.active_object
        if obj is None or not obj.gasvdb.is_gas:
            layout.operator_menu_enum("gasvdb.add_gas", "preset", text="Add Procedural Gas", icon="OUTLINER_OB_VOLUME")
            layout.operator("gasvdb.bake_import", text="Bake and Import a Preset…")
            return
        g = obj.gasvdb
        row = layout.row()
        row.label(text=f"{g.preset} ({g.model})", icon="OUTLINER_OB_VOLUME")
        row.operator_menu_enum("gasvdb.switch_preset", "preset", text="Switch")
        row = layout.row()
        row.prop(g, "live")
        row.prop(g, "follow_frame")
        layout.prop(g, "preview_resolution")
        layout.operator("gasvdb.refresh", text="Refresh Preview", icon="FILE_REFRESH")
        if g.status:
            layout.label(text=g.status)
        draw_section(layout, obj, f"model.{g.model}")
        draw_section(layout, obj, "object")
        draw_section(layout, obj, "animation")
        box = layout.box()
        box.prop(g, "use_shape")
        if g.use_shape:
            box.prop(g, "shape_object")
            draw_section(box, obj, "shape")
        if properties.rises_from_vessel(g):
            box = layout.box()
            box.prop(g, "use_vessel")
            if g.use_vessel:
                box.prop(g, "vessel_object")
                draw_section(box, obj, "vessel")
        if g.model == "smoke_column":
            layout.prop(g, "path_object")
        box = layout.box()
        box.prop(g, "use_flow")
        if g.use_flow:
            draw_section(box, obj, "flow")
            box.label(text="Obstacles the flow goes around")
            for i, o in enumerate(g.obstacles):
                row = box.row(align=True)
                row.prop(o, "object", text="")
                row.prop(o, "influence")
                row.prop(o, "surface")
                op = row.operator("gasvdb.remove_obstacle", text="", icon="X")
                op.index = i
            box.operator("gasvdb.add_obstacle", icon="ADD")
        for section in ("emission", "color"):
            box = layout.box()
            box.prop(g, "use_" + section)
            if getattr(g, "use_" + section):
                draw_section(box, obj, section)
        draw_section(layout, obj, "render")
        draw_light(layout, context.scene)
        # The grid's resolution is the final bake's (one control: the preview has its own).
        box = layout.box()
        box.label(text="Final bake")
        box.prop(g, "resolution")
        box.prop(g, "max_memory_gib")
        box.prop(g, "cache_folder")
        box.prop(g, "set_scene")
        box.label(text=f"Bakes go to {bake_folder(obj)}")
        baked = bool(g.baked_pattern)
        if baked:
            first, last = g.baked_frames
            row = box.row()
            row.alert = g.bake_outdated
            row.label(
                text=f"Baked {first}–{last}" + (" (outdated)" if g.bake_outdated else ""),
                icon="ERROR" if g.bake_outdated else "CHECKMARK",
            )
            box.label(text=f"Files: {g.baked_pattern}")
            box.prop(g, "show_preview")
        row = box.row(align=True)
        row.operator("gasvdb.bake_final", text="Bake Frames", icon="RENDER_ANIMATION")
        if baked:
            row.operator("gasvdb.free_bake", text="Free Bake", icon="TRASH")
        box.operator("gasvdb.save_preset", text="Save as Preset…", icon="FILE_TICK")


def draw_light(layout, scene):
    """The scene's light (`properties.apply_light`), and the volume bounces Cycles has."""
    box = layout.box()
    box.label(text="Scene light (Cycles)")
    box.prop(scene.gasvdb, "light")
    if scene.gasvdb.light == "MULTIPLE":
        box.prop(scene.gasvdb, "volume_bounces")
    cycles = getattr(scene, "cycles", None)
    if cycles is not None:
        box.label(text=f"Cycles: volume bounces {cycles.volume_bounces}, total {cycles.max_bounces}")


def bake_folder(obj):
    """Where the gas's next bake goes, or why it cannot."""
    try:
        f = cache.folder(obj)
    except ValueError as e:
        return str(e)
    return "(save the .blend first)" if f is None else bpy.path.relpath(f)


def menu_add(self, context):
    self.layout.separator()
    self.layout.operator_menu_enum("gasvdb.add_gas", "preset", text="Procedural Gas", icon="OUTLINER_OB_VOLUME")


def menu_import(self, context):
    self.layout.operator("gasvdb.bake_import", text="Procedural gas (gasvdb)")
    self.layout.operator("gasvdb.import_bake", text="gasvdb bake (.vdb, with its glow)")
    self.layout.operator("gasvdb.import_stage", text="gasvdb USD stage (.usda)")


def register():
    bpy.utils.register_class(GASVDB_PT_gas)
    bpy.types.VIEW3D_MT_volume_add.append(menu_add)
    bpy.types.TOPBAR_MT_file_import.append(menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(menu_import)
    bpy.types.VIEW3D_MT_volume_add.remove(menu_add)
    bpy.utils.unregister_class(GASVDB_PT_gas)
