#!/usr/bin/env python3
"""Writes the embedded meshes of gasvdb's presets (presets/meshes/*.obj), procedurally.

- torus-knot.obj: a (2, 3) torus knot (the trefoil) as a closed tube, lying in the xz plane
  about the origin: ring radius 1.0, knot radius 0.4, tube radius 0.22. The fog-knot preset
  fills it with fog.
- mug.obj: a mug that is not the built-in teacup: a thick-walled cylinder (outer radius
  0.45, inner 0.40, height 0.95, floor 0.08 thick, bevelled) and a handle swept along an arc
  whose ends are buried in the wall. Its base is at y = 0; every part is closed. The
  steam-mug preset's steam rises from its opening.

Both are counter-clockwise seen from outside, in the presets' world units, Y up. Run it from
anywhere: `python3 tools/meshes/make_meshes.py` (the output is deterministic).
"""

import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "..", "presets", "meshes")


class Mesh:
    def __init__(self):
        self.v = []
        self.f = []

    def vertex(self, p):
        self.v.append(p)
        return len(self.v)  # OBJ indices are 1-based

    def tri(self, a, b, c):
        self.f.append((a, b, c))

    def write(self, path, comment):
        with open(path, "w") as out:
            out.write(f"# {comment}\n# written by tools/meshes/make_meshes.py\n")
            for p in self.v:
                out.write("v %.5f %.5f %.5f\n" % tuple(0.0 if abs(c) < 5e-6 else c for c in p))
            for f in self.f:
                out.write("f %d %d %d\n" % f)


def add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def scale(a, s):
    return tuple(x * s for x in a)


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def normalize(a):
    n = math.sqrt(dot(a, a))
    return scale(a, 1.0 / n)


def tube(mesh, centre, frames, radius, around, closed_loop):
    """A tube of `radius` about the points `centre` with frames (n, b); ring k joins ring
    k + 1 (and the last the first for a closed loop; else the ends are capped by fans)."""
    rings = []
    for c, (n, b) in zip(centre, frames):
        ring = []
        for j in range(around):
            a = 2.0 * math.pi * j / around
            ring.append(mesh.vertex(add(c, add(scale(n, radius * math.cos(a)), scale(b, radius * math.sin(a))))))
        rings.append(ring)
    count = len(rings) if closed_loop else len(rings) - 1
    for k in range(count):
        r0, r1 = rings[k], rings[(k + 1) % len(rings)]
        for j in range(around):
            j1 = (j + 1) % around
            # Counter-clockwise seen from outside: the ring runs n → b, the tube along t = n × b.
            mesh.tri(r0[j], r0[j1], r1[j1])
            mesh.tri(r0[j], r1[j1], r1[j])
    if not closed_loop:
        start = mesh.vertex(centre[0])
        end = mesh.vertex(centre[-1])
        for j in range(around):
            j1 = (j + 1) % around
            mesh.tri(start, rings[0][j1], rings[0][j])
            mesh.tri(end, rings[-1][j], rings[-1][j1])


def torus_knot(p=2, q=3, ring=1.0, knot=0.4, radius=0.22, along=288, around=20):
    def point(phi):
        r = ring + knot * math.cos(q * phi)
        return (r * math.cos(p * phi), -knot * math.sin(q * phi), r * math.sin(p * phi))

    h = 1e-4
    centre, frames = [], []
    for k in range(along):
        phi = 2.0 * math.pi * k / along
        c = point(phi)
        d1 = scale(sub(point(phi + h), point(phi - h)), 0.5 / h)
        d2 = scale(add(sub(point(phi + h), scale(c, 2.0)), point(phi - h)), 1.0 / (h * h))
        t = normalize(d1)
        n = normalize(sub(d2, scale(t, dot(d2, t))))  # Frenet: periodic, never degenerate here
        b = cross(t, n)
        centre.append(c)
        frames.append((n, b))
    m = Mesh()
    tube(m, centre, frames, radius, around, True)
    return m


def lathe(mesh, profile, segments):
    """Revolves `profile` [(r, y)] about the y axis; a point with r = 0 is one vertex (a pole).
    The profile runs so that the surface's outside is on its left in the (r, y) plane."""
    rows = []
    for r, y in profile:
        if r == 0.0:
            rows.append([mesh.vertex((0.0, y, 0.0))] * segments)
        else:
            rows.append([mesh.vertex((r * math.cos(2 * math.pi * j / segments), y,
                                      -r * math.sin(2 * math.pi * j / segments))) for j in range(segments)])
    for k in range(len(rows) - 1):
        a, b = rows[k], rows[k + 1]
        for j in range(segments):
            j1 = (j + 1) % segments
            if a[j] != a[j1]:
                mesh.tri(a[j], a[j1], b[j1] if b[j] != b[j1] else b[j])
            if b[j] != b[j1]:
                mesh.tri(a[j], b[j1], b[j])


def mug():
    m = Mesh()
    ro, ri, h, floor, bevel = 0.45, 0.40, 0.95, 0.08, 0.02
    profile = [
        (0.0, 0.0),
        (ro - bevel, 0.0),
        (ro, bevel),
        (ro, h),
        (ri, h),
        (ri, floor + bevel),
        (ri - bevel, floor),
        (0.0, floor),
    ]
    lathe(m, profile, 96)
    # The handle: an arc in the xy plane right of the cup, its ends continued straight into
    # the wall.
    cx, cy, major, minor = 0.40, 0.50, 0.24, 0.038
    spine = []
    span = math.radians(72.0)
    steps = 40
    for k in range(steps + 1):
        a = -span + 2.0 * span * k / steps
        spine.append((cx + major * math.cos(a), cy + major * math.sin(a), 0.0))
    # Straight ends into the wall (inward along the arc's end tangents).
    def extend(p, q, length):
        d = normalize(sub(p, q))
        return add(p, scale(d, length))
    spine.insert(0, extend(spine[0], spine[1], 0.035))
    spine.append(extend(spine[-1], spine[-2], 0.035))
    centre, frames = [], []
    for k, c in enumerate(spine):
        a = spine[max(k - 1, 0)]
        b = spine[min(k + 1, len(spine) - 1)]
        t = normalize(sub(b, a))
        n = (0.0, 0.0, 1.0)
        bb = cross(t, n)
        centre.append(c)
        frames.append((n, bb))
    tube(m, centre, frames, minor, 16, False)
    return m


def main():
    os.makedirs(OUT, exist_ok=True)
    torus_knot().write(os.path.join(OUT, "torus-knot.obj"),
                       "a (2, 3) torus knot: ring 1.0, knot 0.4, tube 0.22, in the xz plane")
    mug().write(os.path.join(OUT, "mug.obj"),
                "a mug: outer radius 0.45, inner 0.40, height 0.95, base at y = 0, with a handle")


if __name__ == "__main__":
    main()
