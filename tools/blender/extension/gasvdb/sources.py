"""The objects a gas object takes its shape from: `obj.gasvdb.shape_object` (a mesh: the
envelope the gas fills, `[shape]`), `obj.gasvdb.vessel_object` (a mesh: the cup the steam
rises from or the bowl a flame burns in, `[vessel]`) and `obj.gasvdb.path_object` (a curve: the smoke's path). Each is
evaluated as the scene shows it (modifiers, shape keys, animation) and carried into the gas's
own frame — Blender's world, then the gas object's local space (its transform places and
sizes the gas), then the preset's Y-up world: (x, y, z) → (x, z, −y), the inverse of the
Z-up bake's turn — and handed to `gasvdb.bake` as arrays (`shape_mesh`, `vessel_mesh`,
`path`). A change of any of them (or of the gas object's transform) bakes the preview again.
The objects marked as obstacles (`obj.gasvdb.obstacles`) are handed over the same way, as
`obstacles=[{"mesh": …, "influence": …, "surface": …}]`, when the gas flows (`use_flow`).
"""
import contextlib

import bpy

from . import properties


def _to_gas(gas, obj):
    """The matrix from `obj`'s local space to the gas object's local space."""
    return gas.matrix_world.inverted() @ obj.matrix_world


def _points(coords, matrix):
    """Flat `[x, y, z, …]` Blender coordinates through `matrix`, as the preset's Y-up points."""
    from mathutils import Vector

    out = []
    for i in range(0, len(coords), 3):
        p = matrix @ Vector((coords[i], coords[i + 1], coords[i + 2]))
        out.extend((p.x, p.z, -p.y))
    return out


@contextlib.contextmanager
def evaluated_mesh(obj, depsgraph):
    """`obj` as the scene evaluates it, as a temporary mesh (a curve: its sampled points),
    and its vertices' coordinates, flat."""
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    if mesh is None:
        evaluated.to_mesh_clear()
        raise ValueError(f"{obj.name!r} has no geometry to follow (a curve without splines?)")
    try:
        coords = [0.0] * (3 * len(mesh.vertices))
        mesh.vertices.foreach_get("co", coords)
        yield mesh, coords
    finally:
        evaluated.to_mesh_clear()


def mesh_arrays(gas, obj, depsgraph):
    """`obj`'s evaluated mesh as `(vertices, triangles)`, flat, in the gas's preset frame."""
    with evaluated_mesh(obj, depsgraph) as (mesh, coords):
        mesh.calc_loop_triangles()
        triangles = [0] * (3 * len(mesh.loop_triangles))
        mesh.loop_triangles.foreach_get("vertices", triangles)
    # A mirrored transform turns the triangles inside out: keep them counter-clockwise.
    matrix = _to_gas(gas, obj)
    if matrix.to_3x3().determinant() < 0.0:
        for i in range(0, len(triangles), 3):
            triangles[i + 1], triangles[i + 2] = triangles[i + 2], triangles[i + 1]
    return _points(coords, matrix), triangles


def path_points(gas, obj, depsgraph):
    """`obj`'s evaluated curve (its first spline, as Blender samples it) as points in the
    gas's preset frame."""
    with evaluated_mesh(obj, depsgraph) as (mesh, coords):
        # The first spline's vertices: the ones joined by edges to the first.
        edges = [0] * (2 * len(mesh.edges))
        mesh.edges.foreach_get("vertices", edges)
    order = _first_chain(len(coords) // 3, edges)
    if len(order) < 2:
        raise ValueError(f"the curve {obj.name!r} has no spline with two points or more (no splines?) to follow")
    flat = _points([c for i in order for c in coords[3 * i : 3 * i + 3]], _to_gas(gas, obj))
    return [tuple(flat[i : i + 3]) for i in range(0, len(flat), 3)]


def _first_chain(count, edges):
    """The vertices of the chain of edges through vertex 0, in order (a curve's first spline;
    a cyclic one is opened where it started)."""
    if count == 0:
        return []
    links = {}
    for i in range(0, len(edges), 2):
        a, b = edges[i], edges[i + 1]
        links.setdefault(a, []).append(b)
        links.setdefault(b, []).append(a)
    # Walk back to an end of the chain, then forward along it.
    start, previous = 0, None
    seen = {0}
    while True:
        nexts = [n for n in links.get(start, []) if n != previous and n not in seen]
        if not nexts:
            break
        previous, start = start, nexts[0]
        seen.add(start)
    order, previous, current = [start], None, start
    seen = {start}
    while True:
        nexts = [n for n in links.get(current, []) if n != previous and n not in seen]
        if not nexts:
            break
        previous, current = current, nexts[0]
        seen.add(current)
        order.append(current)
    return order


def _in_scene(obj):
    """`obj` when it is still an object of a scene (a deleted object lingers in the pointer
    until the file is saved: it shapes nothing)."""
    if obj is None or not obj.users_scene:
        return None
    return obj


def obstacles(gas):
    """The obstacle entries of `gas` whose object is set and not deleted (those that count:
    the gas flows)."""
    g = gas.gasvdb
    if not g.use_flow:
        return []
    return [o for o in g.obstacles if _in_scene(o.object) is not None]


def linked(gas):
    """The objects `gas` takes its shape, vessel, path and obstacles from (those set and not
    deleted)."""
    g = gas.gasvdb
    own = [o for o in map(_in_scene, (g.shape_object, g.vessel_object, g.path_object)) if o is not None]
    return own + [o.object for o in obstacles(gas)]


def arrays(gas, depsgraph=None):
    """`gasvdb.bake`'s `shape_mesh`, `vessel_mesh` and `path` of `gas` (those its objects
    give): what its preview and its final bake pass."""
    g = gas.gasvdb
    depsgraph = depsgraph or bpy.context.evaluated_depsgraph_get()
    out = {}
    shape, vessel, path = map(_in_scene, (g.shape_object, g.vessel_object, g.path_object))
    if g.use_shape and shape is not None:
        out["shape_mesh"] = mesh_arrays(gas, shape, depsgraph)
    if properties.rises_from_vessel(g) and g.use_vessel and vessel is not None:
        out["vessel_mesh"] = mesh_arrays(gas, vessel, depsgraph)
    if g.model == "smoke_column" and path is not None:
        out["path"] = path_points(gas, path, depsgraph)
    marked = [
        {"mesh": mesh_arrays(gas, o.object, depsgraph), "influence": o.influence, "surface": o.surface}
        for o in obstacles(gas)
    ]
    if marked:
        out["obstacles"] = marked
    return out


def grow_bounds(set_, arrays, source=None):
    """The domain follows the gas: `object.bounds_min`/`bounds_max` of `set_` (the preset's
    Y-up box) made to hold the linked objects' geometry (`arrays`): an envelope's own box
    with its edge's reach; under a vessel, the gas's box carried with its source (`source`,
    the preset point the gas rose from, moved to the vessel's opening: the top of its box,
    centred), so that moving the vessel moves the domain instead of growing it; a vessel's
    or a path's box with a tenth of the box as margin joined to it — so that an envelope,
    vessel or path moved out of the preset's box is baked, not clipped."""
    lo, hi = set_.get("object.bounds_min"), set_.get("object.bounds_max")
    if lo is None or hi is None or not arrays:
        return set_
    if "shape_mesh" in arrays:
        # An envelope holds all the gas there is (inside it, or in a shell about it): the
        # box is the envelope's, with the reach of its edge, wherever it stands — so the
        # grid's voxels go where the gas is.
        flat = arrays["shape_mesh"][0]
        pts = [flat[i : i + 3] for i in range(0, len(flat), 3)]
        reach = sum(float(set_.get(f"shape.{k}") or 0.0) for k in ("falloff", "turbulence", "thickness"))
        s_lo = [min(p[k] for p in pts) for k in range(3)]
        s_hi = [max(p[k] for p in pts) for k in range(3)]
        margin = reach + 0.02 * max(h - l for l, h in zip(s_lo, s_hi))
        set_["object.bounds_min"] = [v - margin for v in s_lo]
        set_["object.bounds_max"] = [v + margin for v in s_hi]
        return set_
    lo, hi = [float(v) for v in lo], [float(v) for v in hi]
    points = []
    for key in ("shape_mesh", "vessel_mesh"):
        if key in arrays:
            flat = arrays[key][0]
            points.extend(flat[i : i + 3] for i in range(0, len(flat), 3))
    points.extend(list(p) for p in arrays.get("path", []))
    if not points:
        return set_
    size = max(h - l for l, h in zip(lo, hi))
    reach = float(set_.get("shape.falloff") or 0.0) + float(set_.get("shape.turbulence") or 0.0)
    margin = max(reach, 0.1 * size)
    if "vessel_mesh" in arrays and source is not None:
        flat = arrays["vessel_mesh"][0]
        v_lo = [min(flat[k::3]) for k in range(3)]
        v_hi = [max(flat[k::3]) for k in range(3)]
        opening = ((v_lo[0] + v_hi[0]) / 2, v_hi[1], (v_lo[2] + v_hi[2]) / 2)
        shift = [o - float(s) for o, s in zip(opening, source)]
        lo = [v + d for v, d in zip(lo, shift)]
        hi = [v + d for v, d in zip(hi, shift)]
    new_lo = [min(lo[k], min(p[k] for p in points) - margin) for k in range(3)]
    new_hi = [max(hi[k], max(p[k] for p in points) + margin) for k in range(3)]
    set_["object.bounds_min"], set_["object.bounds_max"] = new_lo, new_hi
    return set_


def moved(obj, depsgraph):
    """Whether the gas object's own transform is among the updates."""
    return any(
        isinstance(u.id, bpy.types.Object) and u.id.original == obj and u.is_updated_transform
        for u in depsgraph.updates
    )
