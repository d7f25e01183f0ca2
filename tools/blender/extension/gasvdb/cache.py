"""Where a gas's baked files live, and the rule that no file the extension writes, moves or
removes lies outside that place.

A Blender name may hold `/`, `\\`, `..`, control characters and up to 63 characters (more in
a .blend from elsewhere), and a .blend carries the names its author gave. So a gas's folder
and file names are never its name as it is: `safe_name` keeps the letters, digits, `-`, `_`,
`.` and spaces of it (a leading `.` dropped), at most 48 characters, and adds a short digest
of the whole name when anything was changed, so that two names that clean to the same text
keep folders of their own. Every path is then checked to lie inside the cache root
(`//gasvdb/` beside the .blend) before it is written, renamed or removed (`inside`,
`checked`).
"""
import hashlib
import os
import re

import bpy

MAX_NAME = 48


def safe_name(name):
    """A file-name part for gas `name` that no name can turn into another folder."""
    kept = re.sub(r"[^A-Za-z0-9._\- ]", "_", name).strip().lstrip(".")
    kept = re.sub(r"\.{2,}", "_", kept)[:MAX_NAME].strip()
    if kept == name and kept:
        return kept
    digest = hashlib.sha1(name.encode("utf-8", "surrogatepass")).hexdigest()[:8]
    return f"{kept or 'gas'}-{digest}"


def root():
    """The cache root of the saved .blend: `//gasvdb/` beside it (None when unsaved)."""
    if not bpy.data.filepath:
        return None
    return os.path.join(os.path.dirname(bpy.path.abspath(bpy.data.filepath)), "gasvdb")


def inside(path, top):
    """Whether `path` (resolved, symlinks and `..` followed) lies inside folder `top`."""
    top = os.path.realpath(top)
    p = os.path.realpath(path)
    return p != top and os.path.commonpath([p, top]) == top


def checked(path, top=None):
    """`path` when it lies inside the cache root (`top`), else a ValueError naming both."""
    top = top or root()
    if top is None or not inside(path, top):
        raise ValueError(f"gasvdb refuses to touch {path}: it is not inside the bake folder {top}")
    return path


def folder(obj):
    """The folder of gas `obj`'s baked frames: `//gasvdb/<safe name>/`."""
    top = root()
    return None if top is None else checked(os.path.join(top, safe_name(obj.name)), top)


def pattern(obj):
    """The file pattern of gas `obj`'s baked frames, `<folder>/<safe name>.####.vdb`."""
    f = folder(obj)
    return None if f is None else os.path.join(f, safe_name(obj.name) + ".####.vdb")
