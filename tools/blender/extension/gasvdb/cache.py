"""Where a gas's baked files live, and the rule that no file the extension writes, moves or
removes lies outside that place.

Bakes follow their .blend, as a Mantaflow domain's cache does: each .blend has a folder of
its own, `//gasvdb/<blend name>/`, and each gas a folder in it, `<gas>/` (or the folder the
artist gives in the panel, `obj.gasvdb.cache_folder`). Every Bake Frames writes a new
*version* there, `v001/`, `v002/`, … (`<gas>.####.vdb` inside, and a `.gasvdb-bake` mark),
and never touches an older one:

- versions saved side by side (v001.blend, v002.blend) have roots of their own, so one's
  re-bake leaves the other's files alone;
- undo and redo of Bake Frames or Free Bake only move the gas back to a version still on
  disk (Blender caches a grid file by its path, so a path never holds two bakes);
- the versions no saved state names are removed when the .blend is saved (`collect`), and
  a Save As to another name or folder links (or copies) the bakes into the new file's root
  first (`carry`), so the saved file reopens on its bake wherever it went.

A Blender name may hold `/`, `\\`, `..`, control characters and up to 63 characters (more in
a .blend from elsewhere), and a .blend carries the names its author gave. So a gas's folder
and file names are never its name as it is: `safe_name` keeps the letters, digits, `-`, `_`,
`.` and spaces of it (a leading `.` dropped), at most 48 characters, and adds a short digest
of the whole name when anything was changed, so that two names that clean to the same text
keep folders of their own. Every path is then checked to lie inside the gas's cache folder
before it is written, renamed or removed (`inside`, `checked`).
"""
import hashlib
import os
import re
import shutil

import bpy

MAX_NAME = 48
# The mark of a version folder gasvdb made (only such folders are ever removed).
MARK = ".gasvdb-bake"
VERSION = re.compile(r"v(\d{3,})")


def safe_name(name):
    """A file-name part for gas `name` that no name can turn into another folder."""
    kept = re.sub(r"[^A-Za-z0-9._\- ]", "_", name).strip().lstrip(".")
    kept = re.sub(r"\.{2,}", "_", kept)[:MAX_NAME].strip()
    if kept == name and kept:
        return kept
    digest = hashlib.sha1(name.encode("utf-8", "surrogatepass")).hexdigest()[:8]
    return f"{kept or 'gas'}-{digest}"


def blend_stem(blend):
    """The .blend's name without `.blend`, made safe (`safe_name`)."""
    return safe_name(os.path.splitext(os.path.basename(blend))[0] or "untitled")


def root(blend=None):
    """The cache root of the .blend at `blend` (default: the open one): `//gasvdb/<blend
    name>/` beside it (None when unsaved)."""
    blend = blend or bpy.data.filepath
    if not blend:
        return None
    blend = bpy.path.abspath(blend)
    return os.path.join(os.path.dirname(blend), "gasvdb", blend_stem(blend))


def inside(path, top):
    """Whether `path` (resolved, symlinks and `..` followed) lies inside folder `top`."""
    top = os.path.realpath(top)
    p = os.path.realpath(path)
    return p != top and os.path.commonpath([p, top]) == top


def checked(path, top):
    """`path` when it lies inside folder `top`, else a ValueError naming both."""
    if top is None or not inside(path, top):
        raise ValueError(f"gasvdb refuses to touch {path}: it is not inside the bake folder {top}")
    return path


def folder(obj, blend=None):
    """The folder of gas `obj`'s bakes: its `cache_folder` when the artist gave one, else
    `//gasvdb/<blend name>/<safe gas name>/` (None when the .blend is unsaved)."""
    custom = obj.gasvdb.cache_folder.strip()
    if custom:
        if custom.startswith("//") and not (blend or bpy.data.filepath):
            return None
        base = os.path.dirname(bpy.path.abspath(blend or bpy.data.filepath))
        return os.path.normpath(os.path.join(base, custom[2:]) if custom.startswith("//") else custom)
    top = root(blend)
    return None if top is None else checked(os.path.join(top, safe_name(obj.name)), top)


def versions(gas_folder):
    """The version folders gasvdb made in `gas_folder`, as (number, path), in order."""
    found = []
    if os.path.isdir(gas_folder):
        for entry in os.listdir(gas_folder):
            m = VERSION.fullmatch(entry)
            path = os.path.join(gas_folder, entry)
            if m and os.path.isfile(os.path.join(path, MARK)):
                found.append((int(m.group(1)), path))
    return sorted(found)


# Version numbers handed out in this session, per gas folder: a number freed and collected
# is never handed out again while Blender may still cache its files by path.
_issued = {}


def new_version(obj):
    """A new, empty version folder for a bake of `obj` and its file pattern
    (`<folder>/vNNN/<gas>.####.vdb`); the folder holds its mark."""
    gas_folder = folder(obj)
    if gas_folder is None:
        raise ValueError("save the .blend first: the bake goes into a gasvdb folder beside it")
    key = os.path.realpath(gas_folder)
    last = max([n for n, _ in versions(gas_folder)] + [_issued.get(key, 0)])
    while True:
        last += 1
        path = os.path.join(gas_folder, f"v{last:03d}")
        if not os.path.exists(path):
            break
    _issued[key] = last
    os.makedirs(path)
    with open(os.path.join(path, MARK), "w") as f:
        f.write(f"gasvdb bake of {obj.name!r}\n")
    return os.path.join(path, safe_name(obj.name) + ".####.vdb")


def version_of(pattern):
    """The version folder of a baked `pattern` (absolute), or None when it is not one."""
    d = os.path.dirname(pattern)
    return d if VERSION.fullmatch(os.path.basename(d)) and os.path.isfile(os.path.join(d, MARK)) else None


def remove_version(path, top):
    """Removes the version folder `path` (gasvdb's own: marked, inside `top`) and its files."""
    if version_of(os.path.join(path, "x")) is None:
        return False
    checked(path, top)
    shutil.rmtree(path)
    return True


def absolute(pattern):
    """A stored pattern (`//…` relative to the .blend, or absolute) as an absolute path."""
    return os.path.normpath(bpy.path.abspath(pattern)) if pattern else ""


def relative_to(path, blend):
    """`path` as Blender's `//…` relative to the .blend at `blend` (absolute when it cannot
    be: another drive)."""
    try:
        return "//" + os.path.relpath(path, os.path.dirname(bpy.path.abspath(blend))).replace(os.sep, "/")
    except ValueError:
        return path


def carry(obj, old_pattern, blend):
    """Links (or copies, across file systems) the version of `old_pattern` into gas `obj`'s
    folder for the .blend at `blend` as a new version; the new pattern (absolute), or None
    when there was nothing to carry."""
    src = version_of(old_pattern)
    dst_folder = folder(obj, blend)
    if src is None or dst_folder is None or os.path.realpath(os.path.dirname(src)) == os.path.realpath(dst_folder):
        return None
    last = max([n for n, _ in versions(dst_folder)] + [_issued.get(os.path.realpath(dst_folder), 0)])
    dst = os.path.join(dst_folder, f"v{last + 1:03d}")
    _issued[os.path.realpath(dst_folder)] = last + 1
    os.makedirs(dst)
    for entry in sorted(os.listdir(src)):
        a, b = os.path.join(src, entry), os.path.join(dst, entry)
        try:
            os.link(a, b)
        except OSError:
            shutil.copy2(a, b)
    return os.path.join(dst, os.path.basename(old_pattern))


def collect(gases, blend=None):
    """Removes the version folders under the .blend's root that no gas of `gases` names
    (after a save: the saved state is the one to keep). Returns the folders removed."""
    top = root(blend)
    if top is None or not os.path.isdir(top):
        return []
    kept = {os.path.realpath(version_of(absolute(g.gasvdb.baked_pattern)) or "") for g in gases if g.gasvdb.baked_pattern}
    removed = []
    for entry in sorted(os.listdir(top)):
        for _, path in versions(os.path.join(top, entry)):
            if os.path.realpath(path) not in kept and remove_version(path, top):
                removed.append(path)
    return removed
