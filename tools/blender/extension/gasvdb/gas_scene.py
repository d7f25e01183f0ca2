"""The Blender side of a gasvdb file, shared by tools/blender/import_gas.py and the
extension: its material, lights, camera and world, built from the facts `gasvdb info --json`
derives for the file (the density grid's `gasvdb` object: τ per file unit and the factor
from the grid's values to σt, the albedo and lobes, the lights and camera in file units and
axes). No gasvdb default and no unit arithmetic is repeated here.

Blender is Z-up. A Z-up file (`bake --up z`) is placed as it is; a Y-up file's volume object
is turned +90° about X, and the facts' points (x, y, z) become (x, −z, y) the same way.
"""
import json
import math
import os
import re
import subprocess

# bpy and mathutils are imported where they are used, so the file-reading half of this
# module works in any Python (import_gas.py checks its input before Blender starts).


def run_gasvdb(exe, args):
    """Runs gasvdb; returns stdout, or raises RuntimeError with gasvdb's own message."""
    try:
        out = subprocess.run([exe, *args], capture_output=True, text=True)
    except OSError as e:
        raise RuntimeError(f"cannot run {exe}: {e.strerror or e}") from None
    if out.returncode != 0:
        message = out.stderr.strip().removeprefix("gasvdb: error: ")
        raise RuntimeError(message or f"gasvdb exited with status {out.returncode}")
    return out.stdout


def frame_path(pattern, frame):
    """The file of `frame` in `pattern`: each run of # is the frame number, zero-padded to
    the run's length (gasvdb's own rule, `FramePattern`)."""
    return re.sub(r"#+", lambda m: f"{frame:0{len(m.group(0))}d}", pattern)


def sequence_files(pattern):
    """The frames of NAME.####.vdb that exist, as (frame number, path), in order."""
    directory, name = os.path.split(os.path.abspath(pattern))
    parts = re.split(r"(#+)", name)
    regex = "".join(f"(\\d{{{len(p)},}})" if p.startswith("#") else re.escape(p) for p in parts)
    found = []
    for entry in sorted(os.listdir(directory or ".")):
        m = re.fullmatch(regex, entry)
        if m:
            found.append((int(m.group(1)), os.path.join(directory, entry)))
    return found


def facts_of(info, grid="density"):
    """The facts of `grid` in the parsed output of `gasvdb info --json` (None for a file
    gasvdb did not bake), and the grid's entry."""
    for g in info.get("grids", []):
        if g.get("name") == grid:
            return g.get("gasvdb"), g
    return None, None


def file_facts(exe, path, grid="density"):
    """`facts_of` for the file at `path`, read by gasvdb."""
    return facts_of(json.loads(run_gasvdb(exe, ["info", "--json", path])), grid)


def to_blender(v, facts):
    """A point or direction of the file (its units and axes) in Blender's frame."""
    from mathutils import Vector

    if facts and facts.get("up") == "z":
        return Vector(v)
    return Vector((v[0], -v[2], v[1]))


def place_volume(obj, facts):
    """Turns a Y-up file's volume object +90° about X (a Z-up file stays as it is)."""
    if not (facts and facts.get("up") == "z"):
        obj.rotation_euler = (math.pi / 2, 0.0, 0.0)


def new_material(name):
    """A material with an empty node tree and its output (Blender 4.2's `materials.new`
    makes none: `use_nodes` does)."""
    import bpy

    mat = bpy.data.materials.new(name)
    return cleared(mat)


def cleared(mat):
    """`mat`'s node tree emptied but for a new output node: (mat, nodes, links, output)."""
    if mat.node_tree is None:
        mat.use_nodes = True
    nodes = mat.node_tree.nodes
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    return mat, nodes, mat.node_tree.links, out


def rebuild_material(mat, facts, mode="principled"):
    """`mat`'s nodes made anew as `gas_material` makes them (the same datablock: a live
    preview makes no new material when the gas starts or stops glowing)."""
    return build_material(cleared(mat), facts, mode)


def gas_material(name, facts, mode="principled"):
    """The gas's material.

    - `principled`: a Principled Volume per lobe of Density value_to_extinction (1 for a
      render-ready file), Color the albedo, the lobe's anisotropy, no absorption colour, one
      picked at each point by the lobes' weights (`pick_lobes`: the exact sum of lobes);
    - `lobes`: the exact medium, one Volume Scatter (Colour 1) per lobe of density
      a·wᵢ·σt and a Volume Absorption of density (1 − a)·σt, σt the grid's values times
      value_to_extinction: σt = τρ, σs = aτρ (before Blender 4.3, whose Cycles sums lobes
      unweighted, the lobes are picked by weight instead, each of density a·σt:
      `SUMS_LOBES`);
    - `untouched`: a Principled Volume as Blender makes it (what a plain import renders).

    A glowing gas (the facts' `emission`) also emits: the Principled Volume's blackbody at
    Blackbody Intensity `emission.intensity`, Temperature `emission.temperature_scale` ×
    the `temperature` attribute (in `lobes`, a Principled Volume of Density 0 added to the
    lobes: emission only). A gas with a colour (the facts' `color`) scatters with the
    `color` attribute times the albedo (Principled: its Color Attribute; lobes: each
    Volume Scatter's Color, and a Volume Absorption of density σt, Color a·c, absorbing
    (1 − a·c)·σt), so the extinction stays σt.
    """
    return build_material(new_material(name), facts, mode)


def build_material(made, facts, mode):
    """The nodes of `gas_material` into `made` (a cleared material, `cleared`'s tuple)."""
    mat, nodes, links, out = made
    mat["gasvdb_glow"] = glow_state(facts)
    if mode == "untouched" or not facts:
        pv = nodes.new("ShaderNodeVolumePrincipled")
        links.new(pv.outputs[0], out.inputs["Volume"])
        return mat
    albedo = float(facts["albedo"])
    lobes = facts["phase"]
    to_sigma = float(facts["value_to_extinction"])
    emission = facts.get("emission")
    colored = bool(facts.get("color"))
    if mode == "principled":
        # One Principled Volume per lobe (Colour the albedo, Density the σt factor, the
        # lobe's anisotropy), one of them picked at each shading point by the lobes' weights
        # (`pick_lobes`): the exact sum of lobes, as Principled Volumes an artist can edit.
        made = []
        for lobe in lobes:
            pv = nodes.new("ShaderNodeVolumePrincipled")
            pv.inputs["Color"].default_value = (albedo, albedo, albedo, 1.0)
            pv.inputs["Density"].default_value = to_sigma
            pv.inputs["Anisotropy"].default_value = float(lobe["g"])
            pv.inputs["Absorption Color"].default_value = (0.0, 0.0, 0.0, 1.0)
            if colored:
                pv.inputs["Color Attribute"].default_value = "color"
            if emission:
                set_blackbody(pv, emission)
            made.append(pv)
        links.new(pick_lobes(nodes, links, made, [float(l["weight"]) for l in lobes]), out.inputs["Volume"])
        return mat
    attr = nodes.new("ShaderNodeAttribute")
    attr.attribute_name = "density"
    color = None
    if colored:
        color = nodes.new("ShaderNodeAttribute")
        color.attribute_name = "color"
    parts = [(albedo * float(l["weight"]), float(l["g"]), True) for l in lobes]
    if colored:
        parts.append((1.0, 0.0, False))
    elif albedo < 1.0:
        parts.append((1.0 - albedo, 0.0, False))
    total = None

    def add(shader):
        nonlocal total
        if total is None:
            total = shader
        else:
            node = nodes.new("ShaderNodeAddShader")
            links.new(total.outputs[0], node.inputs[0])
            links.new(shader.outputs[0], node.inputs[1])
            total = node

    scatters, absorbs = [], []
    for weight, g, scatter in parts:
        mul = nodes.new("ShaderNodeMath")
        mul.operation = "MULTIPLY"
        # Picked one at a time (`SUMS_LOBES` false), each lobe scatters with the whole σs.
        picked = scatter and not SUMS_LOBES() and len(lobes) > 1
        mul.inputs[1].default_value = to_sigma * (albedo if picked else weight)
        links.new(attr.outputs["Fac"], mul.inputs[0])
        if scatter:
            sh = nodes.new("ShaderNodeVolumeScatter")
            sh.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
            sh.inputs["Anisotropy"].default_value = g
            if color is not None:
                links.new(color.outputs["Color"], sh.inputs["Color"])
            scatters.append(sh)
        else:
            sh = nodes.new("ShaderNodeVolumeAbsorption")
            sh.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
            if color is not None:
                # Absorbs (1 − a·c)·σt: with the lobes' a·c·σt the extinction is σt.
                scaled = nodes.new("ShaderNodeVectorMath")
                scaled.operation = "SCALE"
                links.new(color.outputs["Vector"], scaled.inputs[0])
                scaled.inputs["Scale"].default_value = albedo
                links.new(scaled.outputs["Vector"], sh.inputs["Color"])
            absorbs.append(sh)
        links.new(mul.outputs[0], sh.inputs["Density"])
    if SUMS_LOBES() or len(scatters) == 1:
        for sh in scatters:
            add(sh)
    else:
        add(pick_lobes(nodes, links, scatters, [float(l["weight"]) for l in lobes]).node)
    for sh in absorbs:
        add(sh)
    if emission:
        glow = nodes.new("ShaderNodeVolumePrincipled")
        glow.inputs["Density"].default_value = 0.0
        glow.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        set_blackbody(glow, emission)
        add(glow)
    links.new(total.outputs[0], out.inputs["Volume"])
    return mat


def SUMS_LOBES():
    """Whether this Blender's Cycles sums a shader's Volume Scatter lobes by their weights.
    Cycles before 4.3 adds each lobe's phase unweighted in its light sampling (fixed in
    4.3, "overlapping volumes with different phase functions"): there a sum of lobes
    renders up to N times too bright, so the lobes are picked one at a time instead."""
    import bpy

    return bpy.app.version >= (4, 3, 0)


def pick_lobes(nodes, links, shaders, weights):
    """The output socket of one of `shaders` picked at each shading point with probability
    `weights` (summing to 1): a white noise of the point compared with the weights' running
    sums drives a chain of Mix Shaders whose factors are 0 or 1, so only the picked shader's
    closure is made (Cycles skips closures of weight 0). Each shader then carries the whole
    density: the mixture's expectation is the weighted sum of lobes, the extinction the
    same whichever is picked. One shader: its own output."""
    if len(shaders) == 1:
        return shaders[0].outputs[0]
    geometry = nodes.new("ShaderNodeNewGeometry")
    noise = nodes.new("ShaderNodeTexWhiteNoise")
    noise.noise_dimensions = "3D"
    links.new(geometry.outputs["Position"], noise.inputs["Vector"])
    total = sum(weights) or 1.0
    rest = shaders[-1].outputs[0]
    running = [sum(weights[: i + 1]) / total for i in range(len(weights))]
    for i in range(len(shaders) - 2, -1, -1):
        cut = nodes.new("ShaderNodeMath")
        cut.operation = "GREATER_THAN"
        links.new(noise.outputs["Value"], cut.inputs[0])
        cut.inputs[1].default_value = running[i]
        mix = nodes.new("ShaderNodeMixShader")
        links.new(cut.outputs[0], mix.inputs["Fac"])
        links.new(shaders[i].outputs[0], mix.inputs[1])
        links.new(rest, mix.inputs[2])
        rest = mix.outputs[0]
    return rest


def set_fps(scene, fps):
    """Sets the scene's frame rate to `fps` frames per second, fractional rates as Blender
    keeps them (29.97: 30 / 1.001)."""
    whole = max(1, math.ceil(fps - 1e-6))
    scene.render.fps = whole
    scene.render.fps_base = whole / fps


def glow_state(facts):
    """What of a gas's glow its material was made for: its emission and colour."""
    facts = facts or {}
    e = facts.get("emission")
    return json.dumps({"emission": bool(e), "color": bool(facts.get("color"))})


def set_blackbody(pv, emission):
    """A Principled Volume's blackbody as gasvdb renders it: Blackbody Intensity, the
    Temperature socket (kelvin per unit of the grid) and the temperature attribute."""
    pv.inputs["Blackbody Intensity"].default_value = float(emission["intensity"])
    pv.inputs["Temperature"].default_value = float(emission["temperature_scale"])
    pv.inputs["Temperature Attribute"].default_value = emission["temperature_grid"]


def add_lights(facts, collection, prefix=""):
    """The preset's lights: a sun of strength max(E), colour E / max(E), angle 0; a point
    light of power 4π·max(I) W, radius 0 (I already in file units). Returns the objects."""
    import bpy

    made = []
    for spec in facts["lights"]:
        intensity = spec["intensity"]
        peak = max(max(intensity), 1e-12)
        name = prefix + spec["name"]
        if spec["type"] == "sun":
            data = bpy.data.lights.new(name, "SUN")
            data.energy = peak
            data.angle = 0.0
            lamp = bpy.data.objects.new(name, data)
            d = to_blender(spec["direction"], facts).normalized()
            lamp.rotation_euler = d.to_track_quat("-Z", "Y").to_euler()
        else:
            data = bpy.data.lights.new(name, "POINT")
            data.energy = 4.0 * math.pi * peak
            data.shadow_soft_size = 0.0
            lamp = bpy.data.objects.new(name, data)
            lamp.location = to_blender(spec["position"], facts)
        data.color = tuple(c / peak for c in intensity)
        collection.objects.link(lamp)
        made.append(lamp)
    return made


def add_camera(facts, collection, scene, name="camera"):
    """The preset's pinhole camera (vertical field of view) as the scene's camera, and its
    image size as the render's."""
    import bpy

    c = facts["camera"]
    data = bpy.data.cameras.new(name)
    data.sensor_fit = "VERTICAL"
    data.angle = math.radians(float(c["fov_deg"]))
    cam = bpy.data.objects.new(name, data)
    pos = to_blender(c["position"], facts)
    target = to_blender(c["look_at"], facts)
    cam.location = pos
    cam.rotation_euler = (target - pos).to_track_quat("-Z", "Y").to_euler()
    collection.objects.link(cam)
    scene.camera = cam
    scene.render.resolution_x = int(c["width"])
    scene.render.resolution_y = int(c["height"])
    scene.render.resolution_percentage = 100
    return cam


def ensure_world(scene, color=(0.0, 0.0, 0.0), replace=False):
    """A world for the scene when it has none, or always with `replace` (Cycles renders no
    volume without one): a background of `color`, strength 1 (0 for black)."""
    import bpy

    if scene.world is not None and not replace:
        return scene.world
    world = bpy.data.worlds.new("gasvdb world")
    if world.node_tree is None:
        world.use_nodes = True
    bg = world.node_tree.nodes.get("Background")
    if bg is not None:
        bg.inputs["Color"].default_value = (*color, 1.0)
        bg.inputs["Strength"].default_value = 1.0 if any(color) else 0.0
    scene.world = world
    return world


def use_velocity(volume, scene, motion_blur=True):
    """A loaded volume's `vel` grid (world units per second) as its velocity, with motion
    blur on. False when there is none."""
    if "vel" not in [g.name for g in volume.grids]:
        return False
    volume.velocity_grid = "vel"
    volume.velocity_unit = "SECOND"
    volume.velocity_scale = 1.0
    scene.render.use_motion_blur = motion_blur
    return True
