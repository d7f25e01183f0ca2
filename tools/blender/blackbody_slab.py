import bpy, sys, json
import numpy as np
bpy.ops.wm.read_factory_settings(use_empty=True)
sc = bpy.context.scene
bpy.ops.mesh.primitive_cube_add(size=1.0)
cube = bpy.context.active_object
mat = bpy.data.materials.new("m")
if mat.node_tree is None: mat.use_nodes = True
nt = mat.node_tree; nt.nodes.clear()
out = nt.nodes.new("ShaderNodeOutputMaterial")
pv = nt.nodes.new("ShaderNodeVolumePrincipled")
pv.inputs["Density"].default_value = 0.0
pv.inputs["Blackbody Intensity"].default_value = 1.0
nt.links.new(pv.outputs[0], out.inputs["Volume"])
cube.data.materials.append(mat)
cam = bpy.data.cameras.new("c"); cam.type = "ORTHO"; cam.ortho_scale = 0.5
co = bpy.data.objects.new("c", cam); co.location = (0, 0, 5); sc.collection.objects.link(co); sc.camera = co
w = bpy.data.worlds.new("w"); sc.world = w
if w.node_tree is None: w.use_nodes = True
w.node_tree.nodes["Background"].inputs["Strength"].default_value = 0
sc.render.engine = "CYCLES"; sc.cycles.device = "CPU"; sc.cycles.samples = 16; sc.cycles.use_denoising = False
sc.render.resolution_x = sc.render.resolution_y = 16
sc.view_settings.view_transform = "Standard"
s = sc.render.image_settings; s.file_format = "OPEN_EXR"; s.color_depth = "32"
print("working space", getattr(sc, "display_settings", None) and sc.display_settings.display_device, bpy.context.preferences.view.__class__)
try:
    print("scene linear:", sc.view_settings.__class__, bpy.data.scenes[0].sequencer_colorspace_settings.name)
except Exception as e: print(e)
res = {}
for T in [900, 1200, 1500, 2000, 3000, 6500]:
    pv.inputs["Temperature"].default_value = T
    sc.render.filepath = f"/tmp/bb/slab{T}.exr"
    bpy.ops.render.render(write_still=True)
    img = bpy.data.images.load(f"/tmp/bb/slab{T}.exr")
    px = np.array(img.pixels[:]).reshape(-1, 4)
    res[T] = px[:, :3].mean(0).tolist()
print("GASVDB_JSON " + json.dumps(res))
