"""Import a gasvdb .vdb into Blender, set it up to match gasvdb's render, save a .blend,
and optionally render it with Cycles on the CPU.

    python tools/blender/import_gas.py FILE.vdb [options]          (Python 3.11, bpy==5.0.1)
    python tools/blender/import_gas.py NAME.####.vdb [options]     (a frame sequence)
    blender -b -P tools/blender/import_gas.py -- FILE.vdb [options]

A name with a run of # is a sequence (`gasvdb bake PRESET --frames A-B -o NAME.####.vdb`):
every existing frame file is imported as one volume with Blender's sequence detection, the
scene's frame range set to the files', and --frame picks the frame to render.

Options:
    --blend OUT.blend      save the scene (default: FILE.blend beside the .vdb)
    --render OUT.exr       render with Cycles (CPU) to a linear RGBA EXR
    --width W --height H   image size (default: the preset's camera)
    --samples N            Cycles samples per pixel (default 64)
    --bounces N            volume bounces: 0 is single scattering (default 0)
    --seed N               Cycles seed (default 0)
    --frame N              the scene frame to render a sequence at (default: its first)
    --frame-offset N       the sequence's frame offset (Blender's `frame_offset`: which file
                           plays at its first frame)
    --surfaces             also import the preset's surfaces (the teacup…) as meshes, from
                           `gasvdb export obj`, with their diffuse colours
    --principled           an untouched Principled Volume instead of the exact lobes (what a
                           plain import of a render-ready file renders with)
    --no-motion-blur       leave motion blur off (it is on when the file has a `vel` grid:
                           gasvdb's frames do; it becomes the volume's velocity grid, per second)
    --gasvdb PATH          the gasvdb command that reads the file's metadata (default:
                           $GASVDB, gasvdb on PATH, or this checkout's target/release/gasvdb)

What is mapped, from the grid's gasvdb metadata (the preset it was baked from):
    density grid ρ          Attribute "density" (grids are imported with their names)
    τ, albedo a, HG lobes   one Volume Scatter per lobe, density τ·a·w_i·ρ, anisotropy g_i,
                            plus Volume Absorption of density τ·(1−a)·ρ: σt = τρ, σs = aτρ
    sun (irradiance E)      Sun lamp, strength max(E), colour E/max(E), angle 0
    point light (I, W/sr)   Point lamp, power 4π·max(I) W, radius 0
    camera                  position, look-at and vertical field of view
    axes                    gasvdb scenes are Y-up; Blender is Z-up. A grid baked with
                            `--up z` is placed as it is; the preset's positions and
                            directions (x, y, z) become (x, −z, y). A Y-up grid gets the
                            same rotation on its object, +90° about X.
The volume's render precision is full and its clipping 0; the world is black; shadow grids
(`shadow.*`) are ignored.
"""
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tomllib


def gasvdb_binary(given=None):
    """The gasvdb command: --gasvdb, $GASVDB, gasvdb on PATH, or this checkout's release build."""
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "target", "release", "gasvdb")
    for candidate in (given, os.environ.get("GASVDB"), shutil.which("gasvdb"), here):
        if candidate and os.path.exists(candidate):
            return candidate
    sys.exit("gasvdb not found: pass --gasvdb PATH, set GASVDB, or build it (cargo build --release)")


def grid_metadata(path, grid="density", binary=None):
    """The metadata of one grid of a .vdb file, as `gasvdb info --json` reads it (gasvdb's
    own reader and schema: no second parser of the format here)."""
    out = subprocess.run([gasvdb_binary(binary), "info", "--json", path], check=True, capture_output=True)
    for g in json.loads(out.stdout)["grids"]:
        if g["name"] == grid:
            return g.get("metadata", {})
    return {}


def yup_to_blender(v):
    """A Y-up point or direction in Blender's Z-up frame."""
    return (v[0], -v[2], v[1])


def args_of(argv):
    argv = argv[argv.index("--") + 1 :] if "--" in argv else argv[1:]
    opts = {"gasvdb": None, "frame": None, "frame_offset": 0, "blend": None, "render": None, "width": None, "height": None, "samples": 64, "bounces": 0, "seed": 0}
    files = []
    opts["no_motion_blur"] = False
    opts["principled"] = False
    opts["surfaces"] = False
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "--no-motion-blur":
            opts["no_motion_blur"] = True
            i += 1
        elif a == "--principled":
            opts["principled"] = True
            i += 1
        elif a == "--surfaces":
            opts["surfaces"] = True
            i += 1
        elif a.startswith("--") and a[2:].replace("-", "_") in opts:
            opts[a[2:].replace("-", "_")] = argv[i + 1]
            i += 2
        elif a in ("-h", "--help"):
            sys.exit(__doc__)
        else:
            files.append(a)
            i += 1
    if len(files) != 1:
        sys.exit(__doc__)
    return files[0], opts


def sequence_files(pattern):
    """The frames of NAME.####.vdb that exist, as (frame number, path), in order."""
    directory, name = os.path.split(os.path.abspath(pattern))
    regex = re.compile("^" + re.sub(r"#+", lambda m: r"(\d{%d,})" % len(m.group(0)), re.escape(name).replace(r"\#", "#")) + "$")
    found = []
    for entry in sorted(os.listdir(directory or ".")):
        m = regex.match(entry)
        if m:
            found.append((int(m.group(1)), os.path.join(directory, entry)))
    if not found:
        sys.exit(f"no files match {pattern}")
    return found


def main(argv):
    path, opts = args_of(argv)
    frames = sequence_files(path) if "#" in path else None
    path = os.path.abspath(frames[0][1] if frames else path)
    meta = grid_metadata(path, binary=opts["gasvdb"])
    preset = tomllib.loads(meta.get("gasvdb:parameters", "")) if "gasvdb:parameters" in meta else {}
    z_up = meta.get("gasvdb:up", "y") == "z"
    camera = preset.get("camera", {})
    render = preset.get("render", {})
    lights = preset.get("light", [])

    import bpy
    from mathutils import Vector

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    if frames:
        bpy.ops.object.volume_import(
            filepath=path,
            directory=os.path.dirname(path),
            files=[{"name": os.path.basename(f)} for _, f in frames],
            use_sequence_detection=True,
        )
    else:
        bpy.ops.object.volume_import(filepath=path)
    obj = bpy.context.active_object or bpy.context.selected_objects[0]
    if frames:
        first, last = frames[0][0], frames[-1][0]
        obj.data.frame_start = first
        obj.data.frame_offset = int(opts["frame_offset"])
        scene.frame_start, scene.frame_end = first, last
        scene.render.fps = round(float(meta.get("gasvdb:fps", 24)))
        scene.frame_set(int(opts["frame"] or first))
    if not z_up:
        obj.rotation_euler = (math.pi / 2, 0.0, 0.0)
    volume = obj.data
    volume.render.precision = "FULL"
    volume.render.clipping = 0.0

    # The medium: σt = τρ, σs = aτρ, a sum of Henyey-Greenstein lobes.
    # The file's density is K·ρ (K = gasvdb:density_scale: τ for gasvdb's render-ready
    # default, 1 for --raw-density); the medium needs σt = τ·ρ, so the attribute is scaled
    # by τ / K.
    # A file baked with --scale S is in file units (S per world unit): the extinction per
    # file unit is τ / S, positions are S times the preset's, and a point light's power S²
    # times (its irradiance falls with the squared distance).
    scale = float(meta.get("gasvdb:scale", 1.0))
    tau = float(render.get("extinction", 10.0)) / scale / float(meta.get("gasvdb:density_scale", 1.0))
    albedo = float(render.get("albedo", 1.0))
    lobes = render.get("phase", [{"weight": 1.0, "g": 0.0}])
    if opts["principled"]:
        # A plain import: an untouched Principled Volume (Density 1, Color 0.5, anisotropy 0)
        # over the file's render-ready density.
        mat = bpy.data.materials.new("gasvdb")
        nodes = mat.node_tree.nodes
        nodes.clear()
        pv = nodes.new("ShaderNodeVolumePrincipled")
        out = nodes.new("ShaderNodeOutputMaterial")
        mat.node_tree.links.new(pv.outputs[0], out.inputs["Volume"])
    else:
        mat = bpy.data.materials.new("gasvdb")
        mat.use_nodes = True
        nodes, links = mat.node_tree.nodes, mat.node_tree.links
        nodes.clear()
        out = nodes.new("ShaderNodeOutputMaterial")
        attr = nodes.new("ShaderNodeAttribute")
        attr.attribute_name = "density"
        shaders = []
        parts = [(albedo * float(l["weight"]), float(l["g"]), "scatter") for l in lobes]
        if albedo < 1.0:
            parts.append((1.0 - albedo, 0.0, "absorb"))
        for weight, g, kind in parts:
            mul = nodes.new("ShaderNodeMath")
            mul.operation = "MULTIPLY"
            mul.inputs[1].default_value = tau * weight
            links.new(attr.outputs["Fac"], mul.inputs[0])
            if kind == "scatter":
                sh = nodes.new("ShaderNodeVolumeScatter")
                sh.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
                sh.inputs["Anisotropy"].default_value = g
            else:
                sh = nodes.new("ShaderNodeVolumeAbsorption")
                sh.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
            links.new(mul.outputs[0], sh.inputs["Density"])
            shaders.append(sh)
        total = shaders[0]
        for sh in shaders[1:]:
            add = nodes.new("ShaderNodeAddShader")
            links.new(total.outputs[0], add.inputs[0])
            links.new(sh.outputs[0], add.inputs[1])
            total = add
        links.new(total.outputs[0], out.inputs["Volume"])
    volume.materials.append(mat)

    # Surfaces: gasvdb's meshes (Y up, world units), turned Z-up by the OBJ importer exactly
    # as the preset's points are: (x, y, z) -> (x, -z, y).
    if opts["surfaces"]:
        obj_path = os.path.splitext(path)[0] + ".surfaces.obj"
        subprocess.run([gasvdb_binary(opts["gasvdb"]), "export", "obj", path, "-o", obj_path], check=True, capture_output=True)
        before = set(bpy.data.objects)
        bpy.ops.wm.obj_import(filepath=obj_path, forward_axis="NEGATIVE_Z", up_axis="Y")
        for o in set(bpy.data.objects) - before:
            o.scale = (scale, scale, scale)
            o.location = [scale * c for c in o.location]

    # Lights.
    for spec in lights:
        intensity = spec.get("intensity", [1.0, 1.0, 1.0])
        peak = max(max(intensity), 1e-12)
        if spec["type"] == "sun":
            data = bpy.data.lights.new(spec["name"], "SUN")
            data.energy = peak
            data.angle = 0.0
            lamp = bpy.data.objects.new(spec["name"], data)
            d = Vector(yup_to_blender(spec["direction"])).normalized()
            lamp.rotation_euler = d.to_track_quat("-Z", "Y").to_euler()
        else:
            data = bpy.data.lights.new(spec["name"], "POINT")
            data.energy = 4.0 * math.pi * peak * scale * scale
            data.shadow_soft_size = 0.0
            lamp = bpy.data.objects.new(spec["name"], data)
            lamp.location = [scale * c for c in yup_to_blender(spec["position"])]
        data.color = tuple(c / peak for c in intensity)
        scene.collection.objects.link(lamp)

    # Camera.
    cam_data = bpy.data.cameras.new("camera")
    cam_data.sensor_fit = "VERTICAL"
    cam_data.angle = math.radians(float(camera.get("fov_deg", 40.0)))
    cam = bpy.data.objects.new("camera", cam_data)
    pos = Vector(yup_to_blender(camera.get("position", [0.0, 0.0, 5.0]))) * scale
    target = Vector(yup_to_blender(camera.get("look_at", [0.0, 0.0, 0.0]))) * scale
    cam.location = pos
    cam.rotation_euler = (target - pos).to_track_quat("-Z", "Y").to_euler()
    scene.collection.objects.link(cam)
    scene.camera = cam

    # A black world, Cycles on the CPU, single scattering unless asked.
    world = bpy.data.worlds.new("black")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = int(opts["samples"])
    scene.cycles.use_denoising = False
    scene.cycles.seed = int(opts["seed"])
    bounces = int(opts["bounces"])
    scene.cycles.max_bounces = max(bounces, 1)
    scene.cycles.volume_bounces = bounces
    scene.cycles.diffuse_bounces = 0
    scene.cycles.glossy_bounces = 0
    scene.cycles.transparent_max_bounces = 64
    scene.cycles.pixel_filter_type = "BOX"
    scene.cycles.filter_width = 1.0
    scene.render.film_transparent = True
    scene.render.resolution_x = int(opts["width"] or camera.get("width", 640))
    scene.render.resolution_y = int(opts["height"] or camera.get("height", 480))
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0

    volume.grids.load()
    names = [g.name for g in volume.grids]
    if "vel" in names:
        # gasvdb's frames carry `vel` in world units per second.
        volume.velocity_grid = "vel"
        volume.velocity_unit = "SECOND"
        volume.velocity_scale = 1.0
        scene.render.use_motion_blur = not opts["no_motion_blur"]
    print("GASVDB_JSON " + json.dumps({
        "is_sequence": bool(volume.is_sequence),
        "frame_start": volume.frame_start,
        "frame_duration": volume.frame_duration,
        "scene_frames": [scene.frame_start, scene.frame_end, scene.frame_current],
        "grids": names,
        "velocity_grid": volume.velocity_grid,
        "velocity_unit": volume.velocity_unit,
        "motion_blur": scene.render.use_motion_blur,
    }))
    blend = opts["blend"] or os.path.splitext(path)[0] + ".blend"
    bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(blend))
    print(f"GASVDB saved {blend}")
    if opts["render"]:
        import time

        settings = scene.render.image_settings
        settings.file_format = "OPEN_EXR"
        settings.color_mode = "RGBA"
        settings.color_depth = "32"
        scene.render.filepath = os.path.abspath(opts["render"])
        start = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        print(f"GASVDB cycles: {time.perf_counter() - start:.2f} s, {scene.render.threads} threads -> {opts['render']}")


if __name__ == "__main__":
    main(sys.argv)
