"""Objects marked as obstacles of a flowing gas, headless: installs the extension zip into a
fresh Blender user folder, adds smoke-around-sphere (a plume with a [flow]), and
- previews it before and after a cube in the plume is marked as an obstacle, and after the
  cube is moved (the live preview follows it);
- keys the cube at two places on frames 12 and 13 and bakes both frames (Bake Frames
  reads it as keyed).
Copies each preview's file into DIR and prints, as a JSON line, the files and the cube's
box in each file's frame (the gas object's own: the interop test reads the voxels).

    HOME=$(mktemp -d) python try_obstacles.py ZIP DIR
"""
import json
import os
import shutil
import sys

import bpy
from mathutils import Vector


def refresh():
    bpy.context.view_layer.update()
    bpy.ops.gasvdb.refresh(wait=True)


def cube_box(gas, cube):
    """The cube's box in the gas object's local frame (the baked file's, Z up)."""
    to_gas = gas.matrix_world.inverted() @ cube.matrix_world
    corners = [to_gas @ Vector(c) for c in cube.bound_box]
    return [[min(c[k] for c in corners) for k in range(3)], [max(c[k] for c in corners) for k in range(3)]]


def keep(gas, directory, name):
    """A copy of the gas's current preview file."""
    path = os.path.join(directory, name)
    shutil.copyfile(bpy.path.abspath(gas.data.filepath), path)
    return path


def main(argv):
    zip_path, directory = argv[1:3]
    os.makedirs(directory, exist_ok=True)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    report = {}
    result = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    report["install"] = sorted(result)
    bpy.ops.wm.save_as_mainfile(filepath=os.path.join(directory, "obstacles.blend"))
    bpy.context.scene.frame_set(12)
    bpy.ops.gasvdb.add_gas(preset="smoke-around-sphere")
    gas = bpy.context.active_object
    g = gas.gasvdb
    g.preview_resolution = 48
    refresh()
    report["flow_on"] = g.use_flow
    s = gas.scale[0]
    # A cube in the plume above the ball: the preset's (0, 1.75, 0), Z up in Blender.
    here = gas.matrix_world @ Vector((0.0, 0.0, 1.75))
    bpy.ops.mesh.primitive_cube_add(size=0.4 * s, location=here)
    cube = bpy.context.active_object
    bpy.context.view_layer.objects.active = gas
    refresh()
    report["before"] = {"file": keep(gas, directory, "before.vdb"), "box": cube_box(gas, cube)}
    bpy.ops.gasvdb.add_obstacle(object=gas.name, obstacle=cube.name)
    g.obstacles[0].influence = 0.15
    g.obstacles[0].surface = 0.05
    refresh()
    report["status"] = g.status
    report["marked"] = {"file": keep(gas, directory, "marked.vdb"), "box": cube_box(gas, cube)}
    # Moved: the preview follows (the depsgraph handler asks for it).
    cube.location.x += 0.45 * s
    refresh()
    report["moved"] = {"file": keep(gas, directory, "moved.vdb"), "box": cube_box(gas, cube)}
    # Keyed at two places: each baked frame goes around the cube where it was then.
    cube.location = here
    cube.keyframe_insert("location", frame=12)
    cube.location = here + Vector((-0.45 * s, 0.0, 0.0))
    cube.keyframe_insert("location", frame=13)
    g.resolution = 48
    report["bake_final"] = sorted(bpy.ops.gasvdb.bake_final(frame_start=12, frame_end=13, object=gas.name, wait=True))
    report["baked"] = []
    for f in (12, 13):
        bpy.context.scene.frame_set(f)
        path = bpy.path.abspath(g.baked_pattern).replace("####", f"{f:04d}")
        report["baked"].append({"file": path, "box": cube_box(gas, cube)})
    print("GASVDB_JSON " + json.dumps(report))


main(sys.argv)
