"""The gas object's properties, `obj.gasvdb`, built from `gasvdb.schema()`: one property group
per section of a preset, named as the preset's TOML names it, with the schema's defaults,
ranges, units and docs (the tables gasvdb's own validation checks against):

    obj.gasvdb.smoke_column.density_scale      model.smoke_column.density_scale
    obj.gasvdb.object.noise_scale              object.noise_scale
    obj.gasvdb.animation.evolution             animation.evolution
    obj.gasvdb.render.extinction               render.extinction
    obj.gasvdb.grid.resolution                 grid.resolution (the final bake's)

Lengths (the schema's "world units": the gas's own units, which the object's scale makes
Blender's — a length of 0.5 on a gas scaled 2 is 1 m in the scene) are `unit='LENGTH'`,
speeds `unit='VELOCITY'`, and angles (the `_deg` keys) Blender's angles (`subtype='ANGLE'`,
or `'EULER'` for a rotation), which hold radians as every Blender angle does: the panel shows
degrees, a script sets radians, and the preset gets degrees back (`to_preset_value`).

A key the preset may leave out (`object.pixel_size`, `animation.velocity` …) has a switch
`use_<key>` beside it: off, gasvdb derives the value (one voxel, the model's own motion).
Changing any of them re-bakes the preview (`preview.request`).

The envelope (`obj.gasvdb.shape`, on with `use_shape`) and the steam's or flame's vessel
(`obj.gasvdb.vessel`, `use_vessel`) are sections too; their mesh may be another object
(`shape_object`, `vessel_object`), and the smoke's path a curve object (`path_object`), whose
geometry `sources.py` hands to the bake.

The flow (`obj.gasvdb.flow`, on with `use_flow`: `[flow]`'s rise and its phases; the
preset's own octaves and obstacles are kept) carries the gas around the obstacles marked in
`obj.gasvdb.obstacles`: mesh objects, each with its influence and tangent band, whose
evaluated meshes `sources.py` hands to the bake as `[[flow.obstacle]]`s of their own.

The scene's light, `scene.gasvdb.light`, is a named choice: "Single scattering (the
chapter)" sets Cycles' volume bounces to 0, "Multiple scattering" to
`scene.gasvdb.volume_bounces` (64 unless changed; Cycles' total bounces raised to at least
that), as gasvdb's `render --bounces N` and Mitsuba's `max_depth` N + 2 do
(docs/bounces.md).
"""
import math
import re

import bpy
import gasvdb

from . import axes
from bpy.props import (
    BoolProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    IntVectorProperty,
    PointerProperty,
    StringProperty,
)

# The sections of a preset the gas object holds, beside its model's.
SECTIONS = ("object", "animation", "grid", "render", "shape", "vessel", "emission", "color", "flow")
# Sections a preset may not have: each has a switch `use_<section>` on the gas object.
OPTIONAL_SECTIONS = ("shape", "vessel", "emission", "color", "flow")
# The keys of a section an object's mesh replaces (its placement and sizes are the object's).
# They are taken out of the preset (`None`): the object's mesh is already in the gas's frame.
PLACED = {
    "shape": ("kind", "mesh", "position", "rotation_deg", "scale", "radius", "half_extents", "height", "major_radius", "minor_radius"),
    "vessel": ("kind", "mesh", "position", "rotation_deg", "scale", "radius"),
}
# Render keys that change the baked file (the rest are gasvdb's own renderer's settings).
RENDER_KEYS = ("extinction", "albedo")
# The models whose density is (turbulence × max density)^exponent (the chapter's
# basic_gas and the models built on it), whose panel shows Peak density; the flame's soot
# is max density × turbulence^exponent, linear in it already.
POWERED = ("model.basic_gas", "model.patchy_fog", "model.steam")
# Labels where two sections of one gas share a key's name: a fire's soot and its flame
# rise from one source disk to one flame height (the flame's own are switches, off: the
# soot's) and each has a wander, and the panel says whose is whose.
KEY_LABELS = {
    "model.flame.center": "Source center",
    "model.flame.radius": "Source radius",
    "model.flame.wander": "Soot wander",
    "emission.center": "Flame's own center",
    "emission.radius": "Flame's own radius",
    "emission.height": "Flame's own height",
    "emission.wander": "Flame wander",
}
# Property names Blender keeps for itself.
RESERVED = {"name", "rna_type", "bl_rna"}

_schema = None
_classes = []


def schema():
    """`gasvdb.schema()`, once."""
    global _schema
    if _schema is None:
        _schema = gasvdb.schema()
    return _schema


def models():
    """The model sections (`basic_gas`, `steam`, …)."""
    return [s.split(".", 1)[1] for s in dict.fromkeys(k["section"] for k in schema()) if s.startswith("model.")]


def keys_of(section):
    """The schema's keys of `section` (`model.steam`, `object`, …) that become properties."""
    out = []
    for k in schema():
        if k["section"] != section or k["name"] in RESERVED:
            continue
        if k["type"] in ("lobes", "points", "text"):
            continue
        if section == "render" and k["name"] not in RENDER_KEYS:
            continue
        if section == "grid" and k["name"] != "resolution":
            continue
        out.append(k)
    return out


# What a property's update does, set by `preview.register` (so that this module, which
# `preview` reads, does not import it back): `changed(obj)` after an edit,
# `show_preview(obj)` after *Show preview* is switched.
HOOKS = {"changed": None, "show_preview": None}


def changed(self, context):
    """Every property's update: the preview of the object that owns it is baked again."""
    obj = self.id_data
    if isinstance(obj, bpy.types.Object) and obj.gasvdb.is_gas and HOOKS["changed"]:
        HOOKS["changed"](obj)


def _show_preview_changed(self, context):
    """Show preview on: the live preview replaces the baked frames in the view; off: the
    baked frames are shown again."""
    obj = self.id_data
    if isinstance(obj, bpy.types.Object) and obj.gasvdb.is_gas and HOOKS["show_preview"]:
        HOOKS["show_preview"](obj)


def _bounds(k):
    """Hard min and max of a number (an excluded bound nudged inside)."""
    lo, hi = k["min"], k["max"]
    eps = lambda x: 1e-6 * max(1.0, abs(x))
    if lo is not None and k["min_exclusive"]:
        lo += eps(lo)
    if hi is not None and k["max_exclusive"]:
        hi -= eps(hi)
    return lo, hi


# The schema's units that Blender has units for: (unit, a float's subtype, a vector's).
UNITS = {
    "world units": ("LENGTH", "DISTANCE", "XYZ"),
    "world units/s": ("VELOCITY", "NONE", "XYZ"),
    "degrees": ("ROTATION", "ANGLE", "EULER"),
}


def is_angle(k):
    """Whether the key `k` is an angle (held in radians by its Blender property)."""
    return k["unit"] == "degrees"


def to_preset_value(k, v):
    """The preset's value of key `k` from its property's (`python_value`'s) value: degrees
    from Blender's radians."""
    if not is_angle(k):
        return v
    if isinstance(v, list):
        return [math.degrees(x) for x in v]
    return math.degrees(v)


def to_blender_value(k, v):
    """The property's value of key `k` from the preset's: radians from degrees."""
    if not is_angle(k):
        return v
    if isinstance(v, (list, tuple)):
        return [math.radians(float(x)) for x in v]
    return math.radians(float(v))


def tooltip(k):
    """A key's tooltip: its words, its unit and range, then the chapter's `parms[n]` last
    ("maximum density of the gas (parms[1]; Figure 7.1 uses 0.57)" → "maximum density of
    the gas; Figure 7.1 uses 0.57; ≥ 0 — the chapter's parms[1]")."""
    doc, ref = k["doc"], ""
    m = re.search(r" \((parms\[\d+\])(?:; ([^)]*))?\)", doc)
    if m:
        rest = f"; {m.group(2)}" if m.group(2) else ""
        doc, ref = doc[: m.start()] + rest + doc[m.end():], f" — the chapter's {m.group(1)}"
    unit = f" ({k['unit']})" if k["unit"] else ""
    limits = f"; {k['range']}" if k["range"] else ""
    return doc + unit + limits + ref


def make_property(k, partner=None):
    """The bpy property of one schema key (`partner`: the other corner of a box), in
    Blender's axes where the key is a point, a size or a box (`axes.py`)."""
    doc = tooltip(k)
    label = KEY_LABELS.get(k["key"]) or axes.LABELS.get(k["name"], k["name"].replace("_", " ").capitalize())
    if axes.turned(k["key"]):
        doc += " — in Blender's axes, Z up (the preset's own are Y up)"
    if axes.turned(k["key"]) and k["default"] is not None:
        k = dict(k, default=list(axes.to_blender(k["key"], k["default"], partner and partner["default"])))
    common = {"name": label, "description": doc, "update": changed}
    unit = UNITS.get(k["unit"])
    if unit is not None and k["type"] in ("float", "vec3", "vec2"):
        common["unit"] = unit[0]
    if is_angle(k):
        # Blender's angles are radians: the default and the bounds too.
        k = dict(k, default=to_blender_value(k, k["default"]) if k["default"] is not None else None)
        k["min"] = math.radians(k["min"]) if k["min"] is not None else None
        k["max"] = math.radians(k["max"]) if k["max"] is not None else None
        for end in ("soft_min", "soft_max"):
            if k.get(end) is not None:
                k[end] = math.radians(k[end])
    lo, hi = _bounds(k)
    limits = {}
    if lo is not None:
        limits["min"] = lo
    if hi is not None:
        limits["max"] = hi
    # The useful range the library gives (the schema's soft_min, soft_max): what a slider
    # spans; a value typed beyond it is kept.
    for end in ("soft_min", "soft_max"):
        if k.get(end) is not None:
            limits[end] = min(max(k[end], lo if lo is not None else k[end]), hi if hi is not None else k[end])
    # A default outside the useful range widens it (a preset's own value stays on the slider).
    values = k["default"] if isinstance(k["default"], (list, tuple)) else [k["default"]]
    numbers = [float(v) for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
    if numbers and "soft_min" in limits:
        limits["soft_min"] = min([limits["soft_min"], *numbers])
    if numbers and "soft_max" in limits:
        limits["soft_max"] = max([limits["soft_max"], *numbers])
    default = k["default"]
    t = k["type"]
    if t == "float":
        if unit is not None:
            common["subtype"] = unit[1]
        return FloatProperty(default=float(default if default is not None else max(lo or 0.0, 0.0)), precision=4, **limits, **common)
    if t == "int":
        ilimits = {key: int(round(v)) for key, v in limits.items()}
        return IntProperty(default=int(default if default is not None else (lo or 0)), **ilimits, **common)
    if t == "bool":
        return BoolProperty(default=bool(default), **common)
    if t == "choice":
        items = [(c, c.replace("_", " ").capitalize(), c) for c in k["choices"]]
        return EnumProperty(items=items, default=default if default in k["choices"] else k["choices"][0], **common)
    if t in ("vec3", "color", "vec2"):
        size = 2 if t == "vec2" else 3
        value = tuple(float(x) for x in default) if default is not None else (0.0,) * size
        subtype = "COLOR" if t == "color" else (unit[2] if unit is not None else "XYZ")
        return FloatVectorProperty(size=size, default=value, subtype=subtype, **limits, **common)
    if t == "frames":
        value = tuple(int(x) for x in default) if default is not None else (1, 48)
        return IntVectorProperty(size=2, default=value, min=1, **common)
    raise ValueError(f"no Blender property for {k['key']} of type {t}")


def section_class(section):
    """A PropertyGroup class with one property per key of `section`."""
    annotations = {}
    keys = {k["key"]: k for k in keys_of(section)}
    for k in keys.values():
        annotations[k["name"]] = make_property(k, keys.get(axes.PARTNER.get(k["key"])))
        if k["optional"]:
            annotations["use_" + k["name"]] = BoolProperty(
                name=f"Set {k['name'].replace('_', ' ')}",
                description=f"Give {k['key']} (off: gasvdb derives it)",
                default=False,
                update=changed,
            )
    if section in POWERED:
        annotations["peak_density"] = peak_density_property()
    name = "GASVDB_PG_" + section.replace(".", "_")
    return type(name, (bpy.types.PropertyGroup,), {"__annotations__": annotations, "__doc__": f"gasvdb: {section}"})


def peak_density_property():
    """The panel's control of a powered model's density (basic gas, patchy fog, steam): the
    chapter's density is (turbulence × max density)^exponent, so Max density acts as its
    exponent-th root and a slider of it moves the gas unevenly (a sixth power for steam of
    exponent 6). *Peak density* is max density^exponent, the density where the turbulence is
    1: setting it sets Max density to its exponent-th root, so equal steps of the slider are
    equal steps of density."""

    def get(self):
        return float(self.max_density) ** float(self.exponent)

    def set_(self, value):
        self.max_density = max(float(value), 0.0) ** (1.0 / float(self.exponent))

    return FloatProperty(
        name="Peak density",
        description=(
            "The densest the gas gets, where the turbulence is 1: max density^exponent; "
            "setting it sets Max density (the chapter's parms[1]) to its exponent-th root"
        ),
        get=get, set=set_, min=0.0, soft_max=2.0, precision=4, step=1, options=set(),
    )


def group_attribute(section):
    """The attribute of `obj.gasvdb` that holds `section`: the model's name for a model."""
    return section.split(".", 1)[1] if section.startswith("model.") else section


class GASVDB_PG_obstacle(bpy.types.PropertyGroup):
    """An object the gas's flow goes around (`[[flow.obstacle]]`, type mesh)."""

    object: PointerProperty(
        name="Obstacle",
        description="A mesh object the flow goes around: its evaluated mesh, as the scene shows it at each frame",
        type=bpy.types.Object, poll=lambda self, o: o.type == "MESH", update=changed, options=set(),
    )
    influence: FloatProperty(
        name="Influence",
        description="How far from the obstacle's surface the flow bends around it (d0, in the gas's own units)",
        default=0.2, min=1e-4, soft_max=2.0, update=changed, options=set(),
    )
    surface: FloatProperty(
        name="Band",
        description="A band outside the obstacle's surface where the flow is exactly tangent (at least 3 voxels, in the gas's own units)",
        default=0.05, min=0.0, soft_max=1.0, update=changed, options=set(),
    )


def root_class(children):
    """`obj.gasvdb`: what the gas is and one group per section."""
    annotations = {
        "is_gas": BoolProperty(name="Procedural gas", default=False, options=set()),
        "preset": StringProperty(name="Preset", description="The preset the gas started from (an embedded name or a file)", options=set()),
        "model": StringProperty(name="Model", description="The gas's model (basic_gas, patchy_fog, steam, smoke_column, flame)", options=set()),
        "uid": StringProperty(name="Id", description="The gas's own id (names its preview files)", options=set()),
        "preview_resolution": IntProperty(
            name="Preview resolution",
            description="Voxels along the longest axis of the live preview",
            default=64, min=8, max=512, update=changed, options=set(),
        ),
        "resolution": IntProperty(
            name="Final resolution",
            description="Voxels along the longest axis of the final bake (0: the preset's)",
            default=0, min=0, max=16384, options=set(),
        ),
        "max_memory_gib": FloatProperty(
            name="Memory limit",
            description="Refuse a final bake whose estimated memory (grid and tables) exceeds this many GiB (gasvdb's --max-memory)",
            default=4.0, min=0.25, max=1024.0, options=set(),
        ),
        "live": BoolProperty(
            name="Live preview",
            description="Bake a preview whenever a property or the frame changes",
            default=True, update=changed, options=set(),
        ),
        "follow_frame": BoolProperty(
            name="Follow the frame",
            description="Preview the scene's current frame (the gas in motion)",
            default=True, update=changed, options=set(),
        ),
        "exact_phase": BoolProperty(
            name="Exact phase",
            description="The preset's exact sum of Henyey-Greenstein lobes instead of a Principled Volume",
            default=False, options=set(),
        ),
        "use_shape": BoolProperty(
            name="Envelope",
            description="Multiply the gas by an envelope ([shape]): a mesh object, a primitive, or the preset's own mesh",
            default=False, update=changed, options=set(),
        ),
        "shape_object": PointerProperty(
            name="Shape object",
            description="A mesh object whose evaluated mesh is the envelope (in the gas object's space)",
            type=bpy.types.Object, poll=lambda self, o: o.type == "MESH", update=changed, options=set(),
        ),
        "use_vessel": BoolProperty(
            name="Vessel",
            description="The steam, soot or flame rises from a vessel's opening ([vessel]) instead of its own centre and radius",
            default=False, update=changed, options=set(),
        ),
        "use_emission": BoolProperty(
            name="Glow",
            description="The gas glows ([emission]): a flame whose temperature emits as a blackbody (the temperature and flame grids)",
            default=False, update=changed, options=set(),
        ),
        "use_flow": BoolProperty(
            name="Flow",
            description="A curl-noise flow ([flow]) carries the gas: it rises and goes around the obstacles",
            default=False, update=changed, options=set(),
        ),
        "obstacles": bpy.props.CollectionProperty(type=GASVDB_PG_obstacle, options=set()),
        "use_color": BoolProperty(
            name="Colour",
            description="A colour solid space ([color]): the gas's scattering colour per voxel (the color grid)",
            default=False, update=changed, options=set(),
        ),
        "vessel_object": PointerProperty(
            name="Vessel object",
            description="A mesh object (Z up) whose opening the steam, soot or flame rises from",
            type=bpy.types.Object, poll=lambda self, o: o.type == "MESH", update=changed, options=set(),
        ),
        "path_object": PointerProperty(
            name="Path object",
            description="A curve object the smoke follows instead of its vertical axis",
            type=bpy.types.Object, poll=lambda self, o: o.type == "CURVE", update=changed, options=set(),
        ),
        "status": StringProperty(name="Status", options=set()),
        "preview_seconds": FloatProperty(name="Preview latency", description="Seconds from the last change to the reloaded grid", options=set()),
        "baked_frames": IntVectorProperty(name="Baked frames", size=2, default=(0, 0), options=set()),
        "baked_pattern": StringProperty(name="Baked files", description="The baked frames' files (//gasvdb/<blend>/<object>/vNNN/<object>.####.vdb)", options=set()),
        "baked_abs": StringProperty(
            name="Baked files (absolute)",
            description="The baked frames' files as an absolute path: found again when the .blend moves without them",
            options=set(),
        ),
        "bake_missing": StringProperty(
            name="Missing bake",
            description="The baked files this gas named and that are gone (said in the panel and by a render)",
            options=set(),
        ),
        "set_scene": BoolProperty(
            name="Set the scene",
            description="Bake Frames also sets the scene's frame range and frame rate to the bake's and turns motion blur on (off: the scene stays as the artist set it)",
            default=False, options=set(),
        ),
        "cache_folder": StringProperty(
            name="Cache folder",
            description="Where Bake Frames writes this gas's versions (empty: //gasvdb/<blend name>/<gas>/ beside the .blend)",
            subtype="DIR_PATH", options=set(),
        ),
        "bake_outdated": BoolProperty(
            name="Bake outdated",
            description="A property or a linked object changed since the frames were baked: bake them again, or free the bake",
            default=False, options=set(),
        ),
        "show_preview": BoolProperty(
            name="Show preview",
            description="Show the live preview instead of the baked frames (the bake stays on disk)",
            default=False, update=_show_preview_changed, options=set(),
        ),
        "unlinked": StringProperty(name="Deleted linked objects", description="Linked objects deleted from the scene (they no longer shape the gas)", options=set()),
        "owner": StringProperty(name="Owner", description="The object the id belongs to (a duplicate gets an id of its own)", options=set()),
    }
    for section, cls in children.items():
        annotations[group_attribute(section)] = PointerProperty(type=cls)
    return type("GASVDB_PG_gas", (bpy.types.PropertyGroup,), {"__annotations__": annotations, "__doc__": "gasvdb: a procedural gas"})


# The scene's light: what Cycles' volume bounces are set to for each choice.
LIGHT_CHOICES = (
    ("SINGLE", "Single scattering (the chapter)",
     "Light scattered once on its way to the eye, as Ebert's chapter renders it (gasvdb's "
     "default): Cycles' volume bounces 0"),
    ("MULTIPLE", "Multiple scattering",
     "Light that bounces within the gas, as a path tracer follows it: steam and fog are "
     "brighter and softer. Cycles' volume bounces set to Volume bounces (gasvdb's "
     "render --bounces, Mitsuba's max_depth 2 more)"),
)


def apply_light(scene):
    """Sets Cycles' volume bounces (and its total bounces, at least as many) for the scene's
    choice; a scene without Cycles is left as it is."""
    cycles = getattr(scene, "cycles", None)
    if cycles is None:
        return
    s = scene.gasvdb
    if s.light == "SINGLE":
        cycles.volume_bounces = 0
    else:
        cycles.volume_bounces = s.volume_bounces
        cycles.max_bounces = max(cycles.max_bounces, s.volume_bounces)


class GASVDB_PG_scene(bpy.types.PropertyGroup):
    """The scene's light for the gas: single or multiple scattering (`apply_light`)."""

    light: EnumProperty(
        name="Light", items=LIGHT_CHOICES, default="SINGLE",
        description="How light scatters in the gas when Cycles renders the scene",
        update=lambda self, _context: apply_light(self.id_data),
    )
    volume_bounces: IntProperty(
        name="Volume bounces", default=64, min=1, max=1024, soft_max=128,
        description="Scatterings a path may make in the gas with multiple scattering "
        "(Cycles' volume bounces; gasvdb's render --bounces)",
        update=lambda self, _context: apply_light(self.id_data),
    )


def register():
    bpy.utils.register_class(GASVDB_PG_scene)
    _classes.append(GASVDB_PG_scene)
    bpy.types.Scene.gasvdb = PointerProperty(type=GASVDB_PG_scene)
    bpy.utils.register_class(GASVDB_PG_obstacle)
    _classes.append(GASVDB_PG_obstacle)
    children = {}
    for section in [f"model.{m}" for m in models()] + list(SECTIONS):
        cls = section_class(section)
        bpy.utils.register_class(cls)
        _classes.append(cls)
        children[section] = cls
    root = root_class(children)
    bpy.utils.register_class(root)
    _classes.append(root)
    bpy.types.Object.gasvdb = PointerProperty(type=root)


def unregister():
    del bpy.types.Object.gasvdb
    del bpy.types.Scene.gasvdb
    for cls in reversed(_classes):
        bpy.utils.unregister_class(cls)
    _classes.clear()


# The panel's words for gasvdb's messages.

# The title of each section's box in the panel (`panel.py` draws them; messages name them).
TITLES = {
    "model": "Model", "object": "Object and noise space", "animation": "Animation",
    "shape": "Envelope", "vessel": "Vessel", "emission": "Flame and temperature",
    "color": "Colour solid space", "render": "Render", "flow": "Flow", "grid": "Final bake",
}
# Keys an object stands for in the panel, and what to do about them.
LINKED = {
    "shape.mesh": "Envelope › Shape object (choose a mesh object, or a kind other than mesh)",
    "vessel.mesh": "Vessel › Vessel object (choose a mesh object, or a disk vessel)",
    "grid.resolution": "Final bake › Final resolution (or Preview resolution)",
    "grid.voxel_size": "Final bake › Final resolution",
}


def field_name(obj, key):
    """The panel's name of the preset key `key` (`shape.falloff` → "Envelope › Falloff"), or
    None when the panel has no field for it."""
    if key in LINKED:
        return LINKED[key]
    section, _, name = key.rpartition(".")
    name = name.split("[", 1)[0]
    if not section:
        return None
    group = getattr(obj.gasvdb, group_attribute(section), None) if obj is not None else None
    if group is None or name not in group.bl_rna.properties:
        return None
    title = TITLES.get(section.split(".", 1)[0], section)
    return f"{title} › {group.bl_rna.properties[name].name}"


def panel_words(obj, message):
    """gasvdb's message in the panel's words: each key it names (`` key `shape.mesh` ``,
    `shape.falloff:`) given the field's name beside it, and the command line's memory
    option given the panel's *Memory limit*."""
    def named(m):
        key = m.group(2)
        field = field_name(obj, key)
        if field is None:
            return m.group(0)
        lead = "" if m.group(1) == "key " else m.group(1)
        return f"{lead}{field} (`{key}`)"

    out = re.sub(r"(key |^|: )`?([a-z_]+(?:\.[a-z_]+)+(?:\[\d+\])?)`?(?=[:,;) ]|$)", named, message)
    return out.replace(
        "(the `max_memory` option, `--max-memory` on the command line)",
        "(Final bake › Memory limit)",
    )


# Reading and writing the values.

def python_value(v, t):
    """A property's value as `gasvdb.bake`'s `set` takes it."""
    if t in ("vec3", "color", "vec2"):
        return [float(x) for x in v]
    if t == "frames":
        return [int(x) for x in v]
    if t == "float":
        return float(v)
    if t == "int":
        return int(v)
    return v


def sections_of(obj):
    """The sections the gas object holds: its model's, then the others."""
    return [f"model.{obj.gasvdb.model}"] + list(SECTIONS)


def rises_from_vessel(g):
    """True when the gas `g` (an object's `gasvdb`) can take its source from a `[vessel]`:
    steam, the flame model's soot, or any gas with a flame (`[emission]`)."""
    return g.model in ("steam", "flame") or g.use_emission


def placed_keys(obj, section):
    """The keys of `section` the gas object's linked object stands for (not shown, not
    passed): a shape's or vessel's placement and sizes, the steam's, the soot's and the
    flame's centre and radius under a vessel."""
    g = obj.gasvdb
    linked = getattr(g, section + "_object", None) if section in PLACED else None
    if linked is not None and linked.users_scene:  # a deleted object shapes nothing
        return PLACED[section]
    if section in ("model.steam", "model.flame", "emission") and g.use_vessel and rises_from_vessel(g):
        return ("center", "radius")
    return ()


def params(obj, final=False):
    """The object's properties as `gasvdb.bake(set=…)` (the grid's resolution only for the
    final bake: the preview has its own). A section switched off is taken out of the preset
    (`None`); one whose mesh is an object has its placement, sizes and file taken out (the
    object's mesh is passed as arrays in the gas's frame), as have the steam's, the soot's
    and the flame's centre and radius under a vessel."""
    g = obj.gasvdb
    out = {}
    for section in sections_of(obj):
        if section == "grid" and not final:
            continue
        if section in OPTIONAL_SECTIONS:
            if section == "vessel" and not rises_from_vessel(g):
                continue
            if not getattr(g, "use_" + section):
                out[section] = None
                continue
            gone = getattr(g, section + "_object", None)
            if gone is not None and not gone.users_scene:
                # Its object was deleted: the gas is no longer shaped by it.
                out[section] = None
                continue
        placed = placed_keys(obj, section)
        for name in placed:
            if name != "kind":
                out[f"{section}.{name}"] = None
        group = getattr(g, group_attribute(section))
        for k in keys_of(section):
            if k["name"] in placed:
                continue
            if k["optional"] and not getattr(group, "use_" + k["name"]):
                continue
            value = to_preset_value(k, python_value(getattr(group, k["name"]), k["type"]))
            if axes.turned(k["key"]):
                partner = axes.PARTNER.get(k["key"])
                other = getattr(group, partner.rsplit(".", 1)[1]) if partner else None
                value = axes.to_preset(k["key"], value, other)
            out[k["key"]] = value
    return out


def load_preset(obj, preset):
    """Sets the object's properties to `preset`'s values (`gasvdb.load`): every key the preset
    gives, and the model's own motion for the animation; an optional key it leaves out is
    switched off (a gas switched to another preset keeps none of the last one's)."""
    values = gasvdb.load(preset)
    model = next(iter(values["model"]))
    g = obj.gasvdb
    g.preset, g.model = preset, model
    tables = {f"model.{model}": values["model"][model], **{s: values.get(s, {}) for s in SECTIONS}}
    for section in OPTIONAL_SECTIONS:
        setattr(g, "use_" + section, section in values)
    for section, table in tables.items():
        group = getattr(g, group_attribute(section))
        for k in keys_of(section):
            if k["name"] not in table:
                if k["optional"]:
                    setattr(group, "use_" + k["name"], False)
                continue
            v = table[k["name"]]
            if axes.turned(k["key"]):
                partner = axes.PARTNER.get(k["key"])
                v = axes.to_blender(k["key"], v, table.get(partner.rsplit(".", 1)[1]) if partner else None)
            v = to_blender_value(k, v)
            setattr(group, k["name"], tuple(v) if isinstance(v, (list, tuple)) else v)
            if k["optional"]:
                setattr(group, "use_" + k["name"], True)
    return values
