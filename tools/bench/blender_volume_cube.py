"""Blender 5's Geometry Nodes Volume Cube filled by a Noise Texture (detail 6: 7 octaves), the
peer of gasvdb's bake in tools/bench/speed.sh: prints the best of three evaluations.

    python tools/bench/blender_volume_cube.py -- RES      (the venv's Python with bpy 5.0.1)
"""
import sys, time, bpy
res = int(sys.argv[sys.argv.index("--") + 1]) if "--" in sys.argv else 128
bpy.ops.wm.read_factory_settings(use_empty=True)
ng = bpy.data.node_groups.new("cube", "GeometryNodeTree")
ng.interface.new_socket(name="Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
out = ng.nodes.new("NodeGroupOutput")
cube = ng.nodes.new("GeometryNodeVolumeCube")
noise = ng.nodes.new("ShaderNodeTexNoise")
noise.inputs["Detail"].default_value = 6.0
noise.inputs["Scale"].default_value = 4.0
ng.links.new(noise.outputs["Fac"], cube.inputs["Density"])
ng.links.new(cube.outputs["Volume"], out.inputs["Geometry"])
for a in "XYZ":
    cube.inputs[f"Resolution {a}"].default_value = res
mesh = bpy.data.meshes.new("m")
obj = bpy.data.objects.new("o", mesh)
bpy.context.scene.collection.objects.link(obj)
mod = obj.modifiers.new("gn", "NODES")
mod.node_group = ng
best = None
for trial in range(3):
    noise.inputs["Roughness"].default_value = 0.5 + trial * 1e-4  # a change, so it evaluates again
    t = time.perf_counter()
    dg = bpy.context.evaluated_depsgraph_get()
    dg.update()
    ev = obj.evaluated_get(dg)
    t = time.perf_counter() - t
    best = t if best is None else min(best, t)
print(f"blender_volume_cube res {res} seconds {best:.4f} voxels_per_second {res**3 / best:.0f} threads {bpy.app.version_string}")
