"""A glowing gas in the extension, headless: installs the extension zip into a fresh Blender
user folder, adds fire-column and coloured-fog as gas objects and checks that their
materials glow and colour as the grids say (a Principled Volume's blackbody on the
`temperature` attribute; the `color` attribute), that [emission]'s and [color]'s properties
are live (the intensity reaches the material; switching the glow off and on rebuilds it in
the same material, and the preview's grids follow), and that Bake Frames writes `flame` and
`temperature` per frame. Prints a JSON line.

    HOME=$(mktemp -d) python try_glow.py ZIP DIR
"""
import json
import os
import sys

import bpy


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
    fire.gasvdb.resolution = 48
    report["bake_final"] = sorted(bpy.ops.gasvdb.bake_final("INVOKE_DEFAULT", frame_start=1, frame_end=2, wait=True))
    folder = os.path.join(directory, "gasvdb", fire.name)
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
