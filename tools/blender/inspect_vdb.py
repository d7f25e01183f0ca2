"""Blender's view of a .vdb file: import it as a volume object, load its grids, and print
a JSON line with the grid names, whether they loaded, and the object's world bounds.

    python inspect_vdb.py FILE.vdb            (Python 3.11 with bpy==5.0.1)
    blender -b -P inspect_vdb.py -- FILE.vdb

The gasvdb interop tests run it to check that Blender loads what gasvdb writes.
"""
import json
import sys

import bpy
from mathutils import Vector


def main(argv):
    if "--" in argv:
        argv = argv[argv.index("--") + 1 :]
    else:
        argv = argv[1:]
    if len(argv) != 1:
        sys.exit(__doc__)
    path = argv[0]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.object.volume_import(filepath=path)
    obj = bpy.context.active_object or bpy.context.selected_objects[0]
    volume = obj.data
    volume.grids.load()
    grids = [g.name for g in volume.grids]
    loaded = bool(volume.grids.is_loaded)
    bpy.context.view_layer.update()
    corners = [obj.matrix_world @ Vector(c) for c in obj.bound_box]
    lo = [min(c[i] for c in corners) for i in range(3)]
    hi = [max(c[i] for c in corners) for i in range(3)]
    error = volume.grids.error_message
    print("GASVDB_JSON " + json.dumps({"grids": grids, "loaded": loaded, "min": lo, "max": hi, "error": error}))


main(sys.argv)
