"""Installs the gasvdb extension zip into a fresh Blender user folder and bakes a preset
through its import operator (the bundled Python package, no gasvdb program), then prints
what was imported as a JSON line (the interop tests' check that the extension works as an
artist would use it).

    HOME=$(mktemp -d) python try_extension.py ZIP DIR PRESET RES FIRST LAST
"""
import json
import sys

import bpy


def main(argv):
    zip_path, directory, preset, res, first, last = argv[1:7]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    result = bpy.ops.extensions.package_install_files(
        filepath=zip_path, repo="user_default", enable_on_install=True
    )
    done = bpy.ops.gasvdb.bake_import(
        preset=preset,
        resolution=int(res),
        frame_start=int(first),
        frame_end=int(last),
        directory=directory,
    )
    vols = [o for o in bpy.data.objects if o.type == "VOLUME"]
    report = {"install": sorted(result), "operator": sorted(done), "volumes": []}
    for o in vols:
        v = o.data
        v.grids.load()
        nodes = [n.bl_idname for m in v.materials for n in m.node_tree.nodes]
        report["volumes"].append(
            {
                "name": o.name,
                "collection": [c.name for c in o.users_collection],
                "is_sequence": bool(v.is_sequence),
                "frame_duration": v.frame_duration,
                "grids": [g.name for g in v.grids],
                "velocity_grid": v.velocity_grid,
                "nodes": nodes,
            }
        )
    # A misspelt preset: gasvdb's own message reaches Blender's report.
    try:
        bpy.ops.gasvdb.bake_import(preset=preset[:2] + preset[3:], directory=directory)
        report["error"] = None
    except RuntimeError as e:
        report["error"] = str(e)
    report["meshes"] = len([o for o in bpy.data.objects if o.type == "MESH"])
    report["lights"] = sorted(o.name for o in bpy.data.objects if o.type == "LIGHT")
    report["camera"] = bpy.context.scene.camera.name if bpy.context.scene.camera else None
    scene = bpy.context.scene
    report["scene"] = {
        "frames": [scene.frame_start, scene.frame_end],
        "fps": scene.render.fps,
        "motion_blur": scene.render.use_motion_blur,
        "world": scene.world is not None,
    }
    print("GASVDB_JSON " + json.dumps(report))


main(sys.argv)
