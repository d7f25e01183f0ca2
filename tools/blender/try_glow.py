"""A glowing gas in the extension, headless: installs the extension zip into a fresh Blender
user folder, adds fire-column and coloured-fog as gas objects and checks that their
materials glow and colour as the grids say (a Principled Volume's blackbody on the
`temperature` attribute; the `color` attribute), that [emission]'s and [color]'s properties
are live (the intensity reaches the material; switching the glow off and on rebuilds it in
the same material, and the preview's grids follow), that a vessel object moves the flame
onto its opening, and that Bake Frames writes `flame` and `temperature` per frame. Prints a JSON line.

    HOME=$(mktemp -d) python try_glow.py ZIP DIR
"""
import json
import os
import sys

import bpy
from mathutils import Vector


def principled(obj):
    """The Principled Volume nodes of the gas's material: (density, blackbody intensity,
    temperature socket, temperature attribute, colour attribute) each."""
    out = []
    mat = obj.data.materials[0]
    for n in mat.node_tree.nodes:
        if n.bl_idname == "ShaderNodeVolumePrincipled":
            out.append([
                round(float(n.inputs["Density"].default_value), 6),
                round(float(n.inputs["Blackbody Intensity"].default_value), 6),
                round(float(n.inputs["Temperature"].default_value), 3),
                n.inputs["Temperature Attribute"].default_value,
                n.inputs["Color Attribute"].default_value,
            ])
    return out


def grids(gasvdb, obj):
    path = bpy.path.abspath(obj.data.grids.frame_filepath or obj.data.filepath)
    return [g["name"] for g in gasvdb.info(path)["grids"]]


def flame_box(gasvdb, obj):
    """The world box of the preview's `flame` grid (the gas object's local space: the
    preview is baked Z-up)."""
    path = bpy.path.abspath(obj.data.grids.frame_filepath or obj.data.filepath)
    return next(g["world_bbox"] for g in gasvdb.info(path)["grids"] if g["name"] == "flame")


def vessel(gasvdb, fire, report):
    """A cylinder beside the fire as its vessel: the flame moves onto the cylinder's top (its
    centre, in the gas's local space, reported beside the flame's box), and back when the
    vessel is switched off."""
    bpy.ops.mesh.primitive_cylinder_add(radius=0.15, depth=0.3, location=fire.matrix_world @ Vector((0.2, -0.1, 0.15)))
    cup = bpy.context.active_object
    bpy.context.view_layer.objects.active = fire
    bpy.context.view_layer.update()
    g = fire.gasvdb
    g.use_vessel = True
    g.vessel_object = cup
    g.vessel.spread = 0.8
    bpy.ops.gasvdb.refresh(wait=True)
    top = fire.matrix_world.inverted() @ cup.matrix_world @ Vector((0.0, 0.0, 0.15))
    report["vessel"] = {"status": g.status, "top": list(top), "flame": flame_box(gasvdb, fire)}
    g.use_vessel = False
    bpy.ops.gasvdb.refresh(wait=True)
    report["no_vessel"] = {"flame": flame_box(gasvdb, fire)}
    bpy.data.objects.remove(cup)
    bpy.context.view_layer.objects.active = fire
    bpy.ops.gasvdb.refresh(wait=True)


def main(argv):
    zip_path, directory = argv[1:3]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    result = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    report = {"install": sorted(result)}
    import gasvdb

    bpy.ops.wm.save_as_mainfile(filepath=os.path.join(directory, "glow.blend"))
    bpy.ops.gasvdb.add_gas(preset="fire-column")
    fire = bpy.context.active_object
    bpy.ops.gasvdb.refresh(wait=True)
    mat = fire.data.materials[0]
    report["fire"] = {
        "use_emission": fire.gasvdb.use_emission,
        "nodes": principled(fire),
        "grids": grids(gasvdb, fire),
        "material": mat.name,
    }
    fire.gasvdb.emission.intensity = 7.5
    bpy.ops.gasvdb.refresh(wait=True)
    report["fire"]["after_intensity"] = principled(fire)
    fire.gasvdb.use_emission = False
    bpy.ops.gasvdb.refresh(wait=True)
    report["fire"]["off"] = {"nodes": principled(fire), "grids": grids(gasvdb, fire), "material": fire.data.materials[0].name}
    fire.gasvdb.use_emission = True
    bpy.ops.gasvdb.refresh(wait=True)
    report["fire"]["on_again"] = {"nodes": principled(fire), "grids": grids(gasvdb, fire)}
    vessel(gasvdb, fire, report["fire"])
    fire.gasvdb.resolution = 48
    report["bake_final"] = sorted(bpy.ops.gasvdb.bake_final("INVOKE_DEFAULT", frame_start=1, frame_end=2, wait=True))
    folder = os.path.dirname(bpy.path.abspath(fire.gasvdb.baked_pattern))
    report["baked_grids"] = [
        [g["name"] for g in gasvdb.info(os.path.join(folder, f"{fire.name}.{f:04d}.vdb"))["grids"]]
        for f in (1, 2)
    ]
    bpy.ops.gasvdb.add_gas(preset="coloured-fog")
    fog = bpy.context.active_object
    bpy.ops.gasvdb.refresh(wait=True)
    report["fog"] = {"use_color": fog.gasvdb.use_color, "nodes": principled(fog), "grids": grids(gasvdb, fog)}
    fog.gasvdb.use_color = False
    bpy.ops.gasvdb.refresh(wait=True)
    report["fog"]["off"] = {"nodes": principled(fog), "grids": grids(gasvdb, fog)}
    print("GASVDB_JSON " + json.dumps(report))


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") :] if "--" in sys.argv else sys.argv)
