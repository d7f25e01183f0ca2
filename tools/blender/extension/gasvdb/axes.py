"""The one mapping between a preset's Y-up frame (the chapter's, in which gasvdb's keys are
written) and Blender's Z-up frame, for the gas object's properties: what the panel shows and
keys is in Blender's axes — heights along Z, velocities and positions as Blender's — while
`gasvdb.bake(set=…)` still gets the preset's keys (`properties.params` turns them back).

A point or direction (x, y, z) of the preset is (x, −z, y) in Blender, the turn a Z-up bake
makes (`gasvdb bake --up z`); a size per axis is (x, z, y); a box's corners turn into the
corners of the turned box (the min's Blender y is −max.z). Rotations (`rotation_deg`) stay in
the preset's axes, and say so.
"""

# Keys holding a point, a direction or an offset along the axes.
POINTS = {
    "model.steam.center",
    "object.noise_translation",
    "animation.velocity",
    "shape.position",
    "vessel.position",
    "emission.center",
    "model.flame.center",
    "flow.up",
    "flow.axis",
}
# Keys holding a size (or a scale) per axis.
SIZES = {"object.noise_scale", "shape.half_extents"}
# A box's corners: min → max.
BOXES = {"object.bounds_min": "object.bounds_max"}
PARTNER = {**BOXES, **{v: k for k, v in BOXES.items()}}
# Labels of scalar keys named after the preset's axes.
LABELS = {
    "bottom_y": "Bottom (height, Z)",
    "rotation_deg": "Rotation (preset axes, Y up)",
}


def turned(key):
    """Whether `key` is shown in Blender's axes."""
    return key in POINTS or key in SIZES or key in PARTNER


def to_blender(key, v, partner=None):
    """The Blender value of `key`'s preset value `v` (`partner`: the other corner of a box)."""
    x, y, z = (float(c) for c in v)
    if key in POINTS:
        return (x, -z, y)
    if key in SIZES:
        return (x, z, y)
    if key in PARTNER:  # a corner: its Blender y is the other corner's −z
        return (x, -float(partner[2]), y)
    return (x, y, z)


def to_preset(key, v, partner=None):
    """The preset value of `key`'s Blender value `v` (the inverse of `to_blender`)."""
    x, y, z = (float(c) for c in v)
    if key in POINTS:
        return [x, z, -y]
    if key in SIZES:
        return [x, z, y]
    if key in PARTNER:
        return [x, z, -float(partner[1])]
    return [x, y, z]
