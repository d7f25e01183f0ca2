"""The live preview: a change of a gas object's properties (or of the frame) asks for a bake
at `obj.gasvdb.preview_resolution`; one worker thread bakes it with `gasvdb.bake` (the GIL
released) while Blender goes on, a newer request for the same object drops the pending one
and cancels the running one, and the main thread reloads the *same* volume datablock with
the result: no new object, material or collection, ever.

Blender keeps a file's grids cached by its path for the whole session, so every preview is a
new file (`<temp>/gasvdb-preview/<uid>/g<N>.<frame>.vdb`); the previous one is removed once
the new one is loaded. In the interface a timer applies results as they come; headless
(tests, scripts) `wait()` (`bpy.ops.gasvdb.refresh(wait=True)`) does.
"""
import atexit
import contextlib
import json
import os
import shutil
import tempfile
import threading
import time

import bpy
import gasvdb

from . import cache, gas_scene, properties, sources

_lock = threading.Condition()
_pending = {}  # uid -> the newest job not started
_latest = {}  # uid -> the newest generation asked for
_running = set()  # uids being baked
_results = []  # finished jobs, for the main thread
_worker = None
_held = 0
_stopping = False


def preview_root():
    """The folder of this session's previews."""
    return os.path.join(tempfile.gettempdir(), f"gasvdb-preview-{os.getpid()}")


@contextlib.contextmanager
def held():
    """No previews are asked for while properties are set in bulk."""
    global _held
    _held += 1
    try:
        yield
    finally:
        _held -= 1


def _frame(obj):
    """The gasvdb frame the preview shows: the scene's (frames ≤ 0, a pre-roll, show frame
    1, the gas's first frame: gasvdb numbers frames from 1), or none (the still)."""
    scene = bpy.context.scene
    return max(1, scene.frame_current) if obj.gasvdb.follow_frame else None


def is_baked(obj):
    """Whether `obj` has baked frames (Bake Frames ran and the bake was not freed)."""
    g = obj.gasvdb
    return tuple(g.baked_frames) != (0, 0) and bool(g.baked_pattern)


def show_bake(obj, scene):
    """Points the volume at the baked sequence (the scene's frames pick its files)."""
    g = obj.gasvdb
    first, last = g.baked_frames
    volume = obj.data
    volume.filepath = g.baked_pattern.replace("####", f"{first:04d}")
    volume.is_sequence = last > first
    volume.frame_start = first
    volume.frame_duration = last - first + 1
    # The file of scene frame f is numbered f − frame_start + 1 + frame_offset.
    volume.frame_offset = first - 1
    volume.sequence_mode = "EXTEND"
    volume.grids.load()
    gas_scene.use_velocity(volume, scene, motion_blur=scene.render.use_motion_blur)
    sync_material(obj, bpy.path.abspath(volume.filepath))


def request(obj, force=False):
    """Asks for a preview of `obj` with its current properties (on the main thread). A baked
    gas keeps showing its bake: an edit marks the bake outdated instead (unless
    `show_preview` is on), and `force` (Refresh) leaves the bake in place."""
    global _worker
    g = obj.gasvdb
    if _held or not g.is_gas or not (g.live or force):
        return
    if is_baked(obj) and not g.show_preview:
        if not force and not g.bake_outdated:
            g.bake_outdated = True
            g.status = f"bake outdated (frames {g.baked_frames[0]}–{g.baked_frames[1]}): Bake Frames again, Free Bake, or Show preview"
        return
    frame = _frame(obj)
    try:
        arrays = sources.arrays(obj)
    except Exception as e:  # an object that cannot be evaluated: say so, bake nothing
        with _lock:  # a preview asked for before is no longer what the gas is
            _latest[g.uid] = _latest.get(g.uid, 0) + 1
        g.status = f"cannot read the linked objects: {e}"
        return
    set_ = properties.params(obj)
    sources.grow_bounds(set_, arrays)
    job = {
        "uid": g.uid,
        "object": obj.name,
        "preset": g.preset,
        "set": set_,
        "arrays": arrays,
        "resolution": g.preview_resolution,
        "frame": frame,
        "asked": time.perf_counter(),
    }
    with _lock:
        job["generation"] = _latest.get(g.uid, 0) + 1
        _latest[g.uid] = job["generation"]
        _pending[g.uid] = job
        if _worker is None or not _worker.is_alive():
            _worker = threading.Thread(target=_work, name="gasvdb preview", daemon=True)
            _worker.start()
        _lock.notify_all()
    g.status = "baking preview…"


def _work():
    while True:
        with _lock:
            while not _pending:
                if _stopping:
                    return
                if not _lock.wait(timeout=30.0) and not _pending:
                    return
            uid, job = next(iter(_pending.items()))
            del _pending[uid]
            _running.add(uid)
        folder = os.path.join(preview_root(), uid)
        frame = job["frame"]
        name = f"g{job['generation']}.####.vdb" if frame is not None else f"g{job['generation']}.vdb"
        out = os.path.join(folder, name)

        def keep_going(_fraction, uid=uid, generation=job["generation"]):
            return _latest.get(uid) == generation

        try:
            summary = gasvdb.bake(
                job["preset"], out, set=job["set"], resolution=job["resolution"],
                frames=frame, up="z", shadows=False, progress=keep_going, **job["arrays"],
            )
            path = summary["frames"][0]["output"] if frame is not None else summary["output"]
            job.update(path=path, error=None, summary=summary)
        except gasvdb.GasvdbError as e:
            job.update(path=None, error=str(e))
        except Exception as e:  # the bake must never kill the worker
            job.update(path=None, error=f"{type(e).__name__}: {e}")
        job["baked"] = time.perf_counter()
        with _lock:
            _running.discard(uid)
            _results.append(job)
            _lock.notify_all()


def _object(uid, name):
    obj = bpy.data.objects.get(name)
    if obj is not None and obj.gasvdb.uid == uid:
        return obj
    return next((o for o in bpy.data.objects if o.gasvdb.uid == uid), None)


def apply():
    """Loads the finished previews that are the newest of their object (main thread).
    Returns how many were loaded."""
    with _lock:
        done, _results[:] = list(_results), []
    loaded = 0
    for job in done:
        stale = _latest.get(job["uid"]) != job["generation"]
        obj = _object(job["uid"], job["object"])
        if stale or obj is None:
            if job.get("path") and os.path.exists(job["path"]):
                os.remove(job["path"])
            continue
        g = obj.gasvdb
        if job["error"]:
            g.status = job["error"] if "cancelled" not in job["error"] else g.status
            continue
        if is_baked(obj) and not g.show_preview:
            # Baked while this preview was on its way: the bake is what is shown.
            if os.path.exists(job["path"]):
                os.remove(job["path"])
            continue
        show(obj, job["path"], job["summary"])
        g.preview_seconds = time.perf_counter() - job["asked"]
        g.status = f"preview {g.preview_resolution}³ in {g.preview_seconds:.2f} s" + summary_note(job["summary"])
        loaded += 1
    return loaded


def summary_note(summary):
    """What a bake's summary says beyond success: an empty grid, its warnings."""
    frames = summary.get("frames") if isinstance(summary, dict) else None
    one = frames[0] if frames else summary or {}
    notes = list(dict.fromkeys(one.get("warnings", [])))
    if one.get("active_voxels", 1) == 0 and not any("empty" in n for n in notes):
        notes.insert(0, "the grid is empty")
    return "".join(f"; warning: {n}" for n in notes)


def show(obj, path, summary=None):
    """Points the object's volume at `path` (a single file), loads it, wires `vel` and sets
    the material's σt factor; an older preview file of the object is removed."""
    volume = obj.data
    old = bpy.path.abspath(volume.filepath) if volume.filepath else ""
    volume.is_sequence = False
    volume.filepath = path
    volume.grids.load()
    gas_scene.use_velocity(volume, bpy.context.scene, motion_blur=bpy.context.scene.render.use_motion_blur)
    sync_material(obj, path)
    # Only this object's own previews (a duplicate's volume still names the original's).
    own = os.path.join(preview_root(), obj.gasvdb.uid) + os.sep
    if old and old != path and old.startswith(own) and os.path.exists(old):
        os.remove(old)


def sync_material(obj, path=None):
    """The material follows the gas's properties (σt is in the file): its albedo follows
    `obj.gasvdb.render.albedo`, its Blackbody Intensity `obj.gasvdb.emission.intensity`;
    when the gas starts or stops glowing or having a colour (`use_emission`,
    `use_color`), its nodes are made anew from the facts of the file at `path`."""
    g = obj.gasvdb
    albedo = float(g.render.albedo)
    for mat in obj.data.materials:
        if not (mat and mat.node_tree):
            continue
        if path and mat.get("gasvdb_glow") is not None:
            want = json.dumps({"emission": bool(g.use_emission), "color": bool(g.use_color)})
            if mat.get("gasvdb_glow") != want:
                try:
                    facts, _ = gas_scene.facts_of(gasvdb.info(path))
                except gasvdb.GasvdbError:
                    facts = None
                if facts:
                    gas_scene.rebuild_material(mat, facts, "lobes" if g.exact_phase else "principled")
        for n in mat.node_tree.nodes:
            if n.bl_idname != "ShaderNodeVolumePrincipled":
                continue
            if float(n.inputs["Density"].default_value) > 0.0:
                n.inputs["Color"].default_value = (albedo, albedo, albedo, 1.0)
            if g.use_emission and float(n.inputs["Blackbody Intensity"].default_value) > 0.0:
                n.inputs["Blackbody Intensity"].default_value = float(g.emission.intensity)


def busy():
    """Whether a preview is pending or being baked."""
    with _lock:
        return bool(_pending or _running)


def wait(timeout=600.0):
    """Waits until no preview is pending or being baked, then applies the results."""
    end = time.monotonic() + timeout
    with _lock:
        while (_pending or _running) and time.monotonic() < end:
            _lock.wait(timeout=0.05)
    return apply()


def _tick():
    apply()
    return 0.1


@bpy.app.handlers.persistent
def _on_frame(scene, *args):
    for obj in scene.objects:
        g = getattr(obj, "gasvdb", None)
        if g is None or not g.is_gas or not g.live or not g.follow_frame:
            continue
        if is_baked(obj) and not g.show_preview:
            continue  # the baked sequence follows the frame by itself
        request(obj)


def ensure_own(obj):
    """Gives a duplicated gas (Shift+D, Alt+D: the same id as another object) an id, a volume
    datablock and a material of its own, drops the bake it copied (those files are the
    original's) and asks for its preview; a renamed gas's baked files move with its name.
    Returns whether it changed anything."""
    import uuid

    g = obj.gasvdb
    if not g.is_gas:
        return False
    if not g.owner:
        g.owner = obj.name
        return False
    if g.owner == obj.name:
        return False
    twin = bpy.data.objects.get(g.owner)
    if twin is not None and twin != obj and twin.gasvdb.uid == g.uid:
        with held():
            g.uid = uuid.uuid4().hex[:12]
            g.owner = obj.name
            if obj.data.users > 1:
                obj.data = obj.data.copy()
            mats = obj.data.materials
            for i, m in enumerate(mats):
                if m is not None and m.users > 1:
                    mats[i] = m.copy()
                    mats[i].name = f"gasvdb {obj.name}"
            g.baked_frames = (0, 0)
            g.baked_pattern = ""
            g.bake_outdated = False
        request(obj, force=True)
        return True
    # Renamed: the baked files follow the name.
    old = g.owner
    g.owner = obj.name
    if is_baked(obj):
        moved = move_bake(obj, old)
        if moved:
            g.baked_pattern = moved
            show_bake(obj, bpy.context.scene)
    return True


def move_bake(obj, old):
    """Moves `//gasvdb/OLD/OLD.####.vdb` (and sidecars) to the object's own name; the new
    pattern (relative), or None when nothing moved."""
    g = obj.gasvdb
    old, new = cache.safe_name(old), cache.safe_name(obj.name)
    src_dir = os.path.dirname(bpy.path.abspath(g.baked_pattern))
    if os.path.basename(src_dir) != old or not os.path.isdir(src_dir):
        return None
    top = cache.root()
    dst_dir = os.path.join(os.path.dirname(src_dir), new)
    if os.path.exists(dst_dir) or top is None:
        return None
    os.rename(cache.checked(src_dir, top), cache.checked(dst_dir, top))
    for f in os.listdir(dst_dir):
        if f.startswith(old + "."):
            os.rename(os.path.join(dst_dir, f), cache.checked(os.path.join(dst_dir, new + f[len(old):]), top))
    return bpy.path.relpath(os.path.join(dst_dir, new + ".####.vdb"))


@bpy.app.handlers.persistent
def _on_depsgraph(scene, depsgraph):
    for obj in list(scene.objects):
        g = getattr(obj, "gasvdb", None)
        if g is not None and g.is_gas:
            ensure_own(obj)
            # A linked object deleted: it stops shaping the gas (the preview is baked again).
            ptrs = (g.shape_object, g.vessel_object, g.path_object)
            gone = ",".join(o.name for o in ptrs if o is not None and not o.users_scene)
            if gone != g.unlinked:
                g.unlinked = gone
                request(obj)


@bpy.app.handlers.persistent
def _on_load(*args):
    """A .blend opened: each gas shows its bake if its files are there, else its preview is
    baked again (the last session's temporary preview is gone); headless, at once."""
    scene = bpy.context.scene
    asked = False
    for obj in bpy.data.objects:
        g = getattr(obj, "gasvdb", None)
        if g is None or not g.is_gas:
            continue
        g.owner = g.owner or obj.name
        first = g.baked_pattern.replace("####", f"{g.baked_frames[0]:04d}") if is_baked(obj) else ""
        if first and os.path.exists(bpy.path.abspath(first)):
            g.status = f"baked frames {g.baked_frames[0]}–{g.baked_frames[1]}"
            if not g.show_preview:
                show_bake(obj, scene)
                continue
        elif is_baked(obj):
            g.status = f"the baked files are missing ({first}): showing the preview; bake the frames again"
            g.baked_frames = (0, 0)
        g.status = "baking preview…"
        request(obj, force=True)
        asked = True
    if asked and bpy.app.background:
        wait()


@bpy.app.handlers.persistent
def _on_render_init(scene, *args):
    """Before a render: a gas whose grid file is missing or empty is said, once each."""
    for obj in scene.objects:
        g = getattr(obj, "gasvdb", None)
        if g is None or not g.is_gas or obj.hide_render:
            continue
        v = obj.data
        path = bpy.path.abspath(v.grids.frame_filepath or v.filepath) if v.filepath else ""
        if not path or not os.path.exists(path):
            print(f"gasvdb: warning: {obj.name} has no grid file ({path or 'none'}): it renders empty; refresh its preview or bake its frames")


def stop():
    """Lets the worker finish its bake and end (before Python or Blender shuts down: a
    thread still waiting then would outlive the interpreter)."""
    global _stopping
    with _lock:
        _stopping = True
        _pending.clear()
        _lock.notify_all()
    if _worker is not None and _worker.is_alive():
        _worker.join(timeout=60.0)


def _HANDLERS():
    h = bpy.app.handlers
    return [
        (h.frame_change_post, _on_frame),
        (h.depsgraph_update_post, _on_depsgraph),
        (h.depsgraph_update_post, _on_linked_update),
        (h.load_post, _on_load),
        (h.render_init, _on_render_init),
        (h.undo_post, _on_undo),
        (h.redo_post, _on_undo),
    ]


def _property_changed(obj):
    """A property of gas `obj` was edited: its preview is baked again."""
    request(obj)


def _show_preview_switched(obj):
    """*Show preview* on: the live preview replaces the baked frames; off: the baked frames
    are shown again."""
    if obj.gasvdb.show_preview or not is_baked(obj):
        request(obj, force=True)
    else:
        show_bake(obj, bpy.context.scene)


@bpy.app.handlers.persistent
def _on_linked_update(scene, depsgraph):
    """A linked object's geometry or transform changed (or a gas object with linked objects
    moved): that gas's preview is baked again."""
    changed = set()
    for u in depsgraph.updates:
        if isinstance(u.id, bpy.types.Object) and (u.is_updated_geometry or u.is_updated_transform):
            changed.add(u.id.original.name)
    if not changed:
        return
    for obj in scene.objects:
        g = getattr(obj, "gasvdb", None)
        if g is None or not g.is_gas or not g.live:
            continue
        names = {o.name for o in sources.linked(obj)}
        if names & changed or (names and obj.name in changed and sources.moved(obj, depsgraph)):
            request(obj)


@bpy.app.handlers.persistent
def _on_undo(*args):
    """Undo and redo restore properties but not the grid: bake the preview again."""
    for obj in bpy.context.scene.objects:
        g = getattr(obj, "gasvdb", None)
        if g is not None and g.is_gas and g.live and not (is_baked(obj) and not g.show_preview):
            request(obj, force=True)


def register():
    global _stopping
    _stopping = False
    properties.HOOKS["changed"] = _property_changed
    properties.HOOKS["show_preview"] = _show_preview_switched
    atexit.register(stop)
    for handlers, f in _HANDLERS():
        if f not in handlers:
            handlers.append(f)
    if not bpy.app.background and not bpy.app.timers.is_registered(_tick):
        bpy.app.timers.register(_tick, first_interval=0.1, persistent=True)


def unregister():
    stop()
    atexit.unregister(stop)
    for handlers, f in _HANDLERS():
        if f in handlers:
            handlers.remove(f)
    if bpy.app.timers.is_registered(_tick):
        bpy.app.timers.unregister(_tick)
    shutil.rmtree(preview_root(), ignore_errors=True)
