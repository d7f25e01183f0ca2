"""Renders never use a stale grid.

A render (F12, an animation, `blender -b file.blend -a` or `-f N` on a farm) renders each
gas from a grid that holds that frame's gas at the final resolution:

- a baked gas whose bake covers the frame renders its baked file (an *outdated* bake is
  said at render-init: it is the artist's bake, rendered as baked);
- any other gas — never baked, its bake freed or gone, or a frame outside the baked range —
  is baked for that frame first, synchronously, at its final resolution, from that frame's
  values, and the render-init says so, naming the gas.

That frame's values: Blender does not evaluate the file's own data at each frame of a
render, so the properties still hold the frame the file was opened on. Headless (a farm
render: Blender's main thread renders), the scene is moved to the frame (`frame_set`:
fcurves, drivers, NLA and the linked objects' geometry all evaluated) before it is read. In
the interface the render runs in a thread of its own, which must not evaluate the scene:
there the gas's own keyed properties are read from their fcurves at the frame; a driver or
a linked object's animation is as the interface shows it.

The render's files go to the session's preview folder (a farm node writes nothing beside
the .blend); the same values and frame are baked once.
"""
import hashlib
import json
import os
import threading

import bpy
import gasvdb

from . import baking, preview

# (uid, values digest) → the file baked for them.
_baked = {}
# The gases whose volume a render pointed at its own files (restored after it).
_changed = set()


def gas_objects(scene):
    """The scene's gas objects that render."""
    return [o for o in scene.objects if getattr(o, "gasvdb", None) is not None and o.gasvdb.is_gas and not o.hide_render]


def covered(obj, frame):
    """Whether `obj`'s bake holds `frame` with its files on disk."""
    g = obj.gasvdb
    if not preview.is_baked(obj) or g.show_preview:
        return False
    first, last = g.baked_frames
    return first <= frame <= last and os.path.exists(preview.baked_file(obj, frame))


def _fcurves(obj):
    """The fcurves animating `obj`'s own properties (its action's, Blender 4.2 to 5.x)."""
    ad = obj.animation_data
    if ad is None or ad.action is None:
        return []
    action = ad.action
    try:
        from bpy_extras import anim_utils

        bag = anim_utils.action_get_channelbag_for_slot(action, ad.action_slot)
        return list(bag.fcurves) if bag is not None else []
    except (ImportError, AttributeError):
        return list(getattr(action, "fcurves", []))


def keyed_at(obj, frame):
    """Sets `obj`'s keyed gas properties to their fcurves' values at `frame` (the render
    thread's reading of a frame: no scene evaluation)."""
    for fc in _fcurves(obj):
        path = fc.data_path
        if not path.startswith("gasvdb.") or fc.mute:
            continue
        owner_path, _, name = path.rpartition(".")
        try:
            owner = obj.path_resolve(owner_path)
            value = fc.evaluate(frame)
            current = getattr(owner, name)
            if hasattr(current, "__len__") and not isinstance(current, str):
                items = list(current)
                items[fc.array_index] = type(items[fc.array_index])(value)
                setattr(owner, name, items)
            else:
                setattr(owner, name, type(current)(value) if not isinstance(current, bool) else value >= 0.5)
        except (ValueError, AttributeError, TypeError, IndexError):
            continue


def bake_now(obj, scene, frame):
    """Bakes `obj`'s frame `frame` at the final resolution from its values now; the file."""
    g = obj.gasvdb
    job = baking.frame_job(obj, g.resolution or None, final=True)
    digest = hashlib.sha1(json.dumps([g.preset, job["set"], repr(job["arrays"]), job["resolution"], frame], sort_keys=True, default=str).encode()).hexdigest()[:16]
    key = (g.uid, digest)
    path = _baked.get(key)
    if path and os.path.exists(path):
        return path, None
    folder = os.path.join(preview.preview_root(), g.uid)
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, f"render.{digest}.vdb")
    summary = baking.bake_frame(
        g.preset, job, path, baking.gas_frame(frame), max_memory=int(g.max_memory_gib * (1 << 30)),
    )
    _baked[key] = path
    warnings = list(dict.fromkeys((summary.get("frames") or [summary])[0].get("warnings", [])))
    return path, "; ".join(warnings) or None


def point_at(obj, path):
    """Points the volume at one file for this frame of the render."""
    v = obj.data
    v.is_sequence = False
    v.filepath = path
    _changed.add(obj.name)


@bpy.app.handlers.persistent
def _on_render_init(scene, *args):
    """Before a render: each gas that will not render from its bake is said, naming it and
    why, and what the render does instead."""
    preview.rendering(True)
    for obj in gas_objects(scene):
        g = obj.gasvdb
        res = g.resolution or baking.preset_resolution(g.preset)
        if g.bake_missing:
            print(f"gasvdb: warning: {obj.name}: its bake is gone ({g.bake_missing}): each frame is baked at render time at resolution {res}")
        elif not preview.is_baked(obj) or g.show_preview:
            print(f"gasvdb: {obj.name} is not baked: each frame is baked at render time at resolution {res} (Bake Frames bakes them once)")
        else:
            first, last = g.baked_frames
            if g.bake_outdated:
                print(f"gasvdb: warning: {obj.name}: its bake of frames {first}–{last} is outdated (edited since): it renders as baked")
            print(f"gasvdb: {obj.name} renders its bake of frames {first}–{last}; frames outside it are baked at render time")


@bpy.app.handlers.persistent
def _on_render_pre(scene, *args):
    """Before each frame renders: every gas without its bake of this frame is baked now."""
    frame = scene.frame_current
    todo = [o for o in gas_objects(scene) if not covered(o, frame)]
    for obj in gas_objects(scene):
        if obj not in todo and obj.name in _changed:
            preview.show_bake(obj, scene)
            _changed.discard(obj.name)
    if not todo:
        return
    main = threading.current_thread() is threading.main_thread()
    with preview.held():
        if main:
            scene.frame_set(frame, subframe=scene.frame_subframe)
        for obj in todo:
            if not main:
                keyed_at(obj, frame)
            try:
                path, note = bake_now(obj, scene, frame)
            except (gasvdb.GasvdbError, ValueError) as e:
                print(f"gasvdb: error: {obj.name}: frame {frame} cannot be baked for the render ({e}): it renders empty")
                point_at(obj, "")
                continue
            point_at(obj, path)
            print(f"gasvdb: {obj.name}: frame {frame} baked for the render" + (f" ({note})" if note else ""))


@bpy.app.handlers.persistent
def _on_render_done(scene, *args):
    """After a render: the gases it pointed at its own files show their bake or preview again."""
    preview.rendering(False)
    if threading.current_thread() is not threading.main_thread():
        return  # the interface's render thread: the next edit or frame change refreshes them
    for name in list(_changed):
        obj = bpy.data.objects.get(name)
        _changed.discard(name)
        if obj is None:
            continue
        if preview.is_baked(obj) and not obj.gasvdb.show_preview:
            preview.show_bake(obj, scene)
        elif not bpy.app.background:
            preview.request(obj, force=True)


def _handlers():
    h = bpy.app.handlers
    return [
        (h.render_init, _on_render_init),
        (h.render_pre, _on_render_pre),
        (h.render_complete, _on_render_done),
        (h.render_cancel, _on_render_done),
    ]


def register():
    for handlers, f in _handlers():
        if f not in handlers:
            handlers.append(f)


def unregister():
    for handlers, f in _handlers():
        if f in handlers:
            handlers.remove(f)
