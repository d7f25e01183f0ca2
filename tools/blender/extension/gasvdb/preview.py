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

from . import baking, cache, gas_scene, properties, sources

_lock = threading.Condition()
_pending = {}  # uid -> the newest job not started
_latest = {}  # uid -> the newest generation asked for
_running = set()  # uids being baked
_results = []  # finished jobs, for the main thread
_worker = None
_held = 0
_stopping = False
# A render is on: it bakes what it needs itself (`render_guard.py`), no preview is asked.
_rendering = False


def rendering(on):
    """Says a render started (True) or ended (False)."""
    global _rendering
    _rendering = bool(on)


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
    return bool(obj.gasvdb.baked_pattern)


def baked_file(obj, frame):
    """The absolute path of the baked file scene frame `frame` shows (the nearest baked
    frame outside the bake's range)."""
    g = obj.gasvdb
    first, last = g.baked_frames
    f = min(max(frame, first), last)
    return gasvdb.frame_path(cache.absolute(g.baked_pattern), baking.file_number(f, first))


def show_bake(obj, scene):
    """Points the volume at the baked sequence (the scene's frames pick its files)."""
    g = obj.gasvdb
    first, last = g.baked_frames
    volume = obj.data
    shift = baking.file_number(first, first) - first
    volume.filepath = gasvdb.frame_path(g.baked_pattern, first + shift)
    volume.is_sequence = last > first
    volume.frame_start = first
    volume.frame_duration = last - first + 1
    # The file of scene frame f is numbered f − frame_start + 1 + frame_offset: f + shift.
    volume.frame_offset = first - 1 + shift
    volume.sequence_mode = "EXTEND"
    volume.grids.load()
    gas_scene.use_velocity(volume, scene, motion_blur=scene.render.use_motion_blur)
    sync_material(obj, bpy.path.abspath(volume.filepath))


# What each gas's newest preview was asked with (uid → its keys' values): a depsgraph
# update whose values differ (a driver's source moved, a keyframe edited) asks again.
_asked = {}


def signature(obj):
    """The values a preview of `obj` bakes from that no property update reports: its keys
    as the scene evaluated them (drivers, edited keyframes) and the frame."""
    return repr((sorted(properties.params(obj).items()), _frame(obj)))


def request(obj, force=False):
    """Asks for a preview of `obj` with its current properties (on the main thread). A baked
    gas keeps showing its bake: an edit marks the bake outdated instead (unless
    `show_preview` is on), and `force` (Refresh) leaves the bake in place."""
    global _worker
    g = obj.gasvdb
    if _held or _rendering or not g.is_gas or not (g.live or force):
        return
    if is_baked(obj) and not g.show_preview:
        if not force and not g.bake_outdated:
            g.bake_outdated = True
            g.status = f"bake outdated (frames {g.baked_frames[0]}–{g.baked_frames[1]}): Bake Frames again, Free Bake, or Show preview"
        return
    frame = _frame(obj)
    _asked[g.uid] = signature(obj)
    try:
        values = baking.frame_job(obj, g.preview_resolution, final=False)
    except Exception as e:  # an object that cannot be evaluated: say so, bake nothing
        with _lock:  # a preview asked for before is no longer what the gas is
            _latest[g.uid] = _latest.get(g.uid, 0) + 1
        g.status = f"cannot read the linked objects: {e}"
        return
    job = {
        "uid": g.uid,
        "object": obj.name,
        "preset": g.preset,
        "values": values,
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
            summary = baking.bake_frame(job["preset"], job["values"], out, frame, progress=keep_going)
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
            if "cancelled" not in job["error"]:
                g.status = properties.panel_words(obj, job["error"])
            continue
        if is_baked(obj) and not g.show_preview:
            # Baked while this preview was on its way: the bake is what is shown.
            if os.path.exists(job["path"]):
                os.remove(job["path"])
            continue
        show(obj, job["path"], job["summary"])
        g.preview_seconds = time.perf_counter() - job["asked"]
        res = job["values"]["resolution"] or g.preview_resolution
        grown = f" (the grown domain's, for its voxel size; {g.preview_resolution} asked)" if res != g.preview_resolution else ""
        g.status = f"preview {res}³{grown} in {g.preview_seconds:.2f} s" + summary_note(job["summary"])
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
            g.baked_abs = ""
            g.bake_outdated = False
        request(obj, force=True)
        return True
    # Renamed: the bake stays where it was baked (its pattern names it); the next bake goes
    # into the new name's folder.
    g.owner = obj.name
    return True


@bpy.app.handlers.persistent
def _on_depsgraph(scene, depsgraph):
    for obj in list(scene.objects):
        g = getattr(obj, "gasvdb", None)
        if g is not None and g.is_gas:
            ensure_own(obj)
            # A linked object deleted: it stops shaping the gas (the preview is baked again).
            ptrs = (g.shape_object, g.vessel_object, g.path_object) + tuple(o.object for o in g.obstacles)
            gone = ",".join(o.name for o in ptrs if o is not None and not o.users_scene)
            if gone != g.unlinked:
                g.unlinked = gone
                request(obj)
            elif g.live and not _held and not (is_baked(obj) and not g.show_preview):
                # What no update callback reports: a driver's source moved, a keyframe's
                # value edited (the evaluated values flushed to the properties differ).
                asked = _asked.get(g.uid)
                if asked is not None and asked != signature(obj):
                    request(obj)


def check_bake(obj):
    """Whether baked gas `obj`'s files are there: where its pattern says; else at its absolute
    path (a .blend moved without its bake folder: the pattern is pointed there); else the
    panel stops claiming the bake and says which files are gone (`bake_missing`, which a
    render says too). Returns whether the bake can be shown."""
    g = obj.gasvdb
    if not is_baked(obj):
        return False
    first, last = g.baked_frames
    if os.path.exists(baked_file(obj, first)):
        g.bake_missing = ""
        return True
    moved = g.baked_abs
    if moved and os.path.exists(gasvdb.frame_path(moved, baking.file_number(first, first))):
        g.baked_pattern = cache.relative_to(moved, bpy.data.filepath) if bpy.data.filepath else moved
        g.bake_missing = ""
        g.status = f"baked frames {first}–{last} (in {moved}: the .blend moved without them)"
        return True
    g.bake_missing = g.baked_pattern
    g.status = (f"the bake of frames {first}–{last} is gone ({g.baked_pattern}): "
                "showing the live preview; a render bakes each frame first; Bake Frames again")
    g.baked_pattern = ""
    g.baked_abs = ""
    g.baked_frames = (0, 0)
    return False


def gases():
    """Every gas object of the file."""
    return [o for o in bpy.data.objects if getattr(o, "gasvdb", None) is not None and o.gasvdb.is_gas]


@bpy.app.handlers.persistent
def _on_load(*args):
    """A .blend opened: each gas shows its bake if its files are there (or found where they
    were, `check_bake`), else its preview is baked again (the last session's temporary
    preview is gone); headless, at once."""
    scene = bpy.context.scene
    asked = False
    _asked.clear()
    for obj in gases():
        g = obj.gasvdb
        g.owner = g.owner or obj.name
        if check_bake(obj):
            if not g.bake_missing and not g.status.startswith("baked"):
                g.status = f"baked frames {g.baked_frames[0]}–{g.baked_frames[1]}"
            if not g.show_preview:
                show_bake(obj, scene)
                continue
        request(obj, force=True)
        if g.bake_missing:
            g.status = f"the bake is gone ({g.bake_missing}): baking the preview…"
        asked = True
    if asked and bpy.app.background:
        wait()


# A Save As to another name or folder: what each baked gas's pattern was, to put back when
# it was only a copy (`save_as_mainfile(copy=True)` leaves the open file where it was).
_before_save = {}


@bpy.app.handlers.persistent
def _on_save_pre(filepath="", *args):
    """Before a save: a .blend saved to another name or folder takes its gases' bakes into
    its own cache root (hard links, or copies across file systems: `cache.carry`), so that
    it reopens on them and the first file's versions stay its own."""
    _before_save.clear()
    target = filepath if isinstance(filepath, str) and filepath else bpy.data.filepath
    if not target or not bpy.data.filepath or cache.root(target) == cache.root():
        return
    for obj in gases():
        g = obj.gasvdb
        if not is_baked(obj):
            continue
        old = cache.absolute(g.baked_pattern)
        try:
            new = cache.carry(obj, old, target)
        except OSError as e:
            print(f"gasvdb: warning: {obj.name}: cannot carry its bake into the new file's folder ({e}); it stays at {old}")
            new = None
        _before_save[obj.name] = (g.baked_pattern, g.baked_abs)
        g.baked_abs = new or old
        g.baked_pattern = cache.relative_to(new or old, target)


@bpy.app.handlers.persistent
def _on_save_post(filepath="", *args):
    """After a save: a copy's patterns are put back; a real save removes the versions no gas
    of the saved file names any more (`cache.collect`: freed bakes, bakes undone)."""
    saved = filepath if isinstance(filepath, str) and filepath else bpy.data.filepath
    if saved and os.path.realpath(bpy.path.abspath(saved)) != os.path.realpath(bpy.data.filepath or ""):
        for name, (pattern, absolute) in _before_save.items():
            obj = bpy.data.objects.get(name)
            if obj is not None:
                obj.gasvdb.baked_pattern, obj.gasvdb.baked_abs = pattern, absolute
        _before_save.clear()
        return
    _before_save.clear()
    for obj in gases():
        if is_baked(obj):
            show_bake(obj, bpy.context.scene)
    try:
        cache.collect(gases())
    except (OSError, ValueError) as e:
        print(f"gasvdb: warning: cannot remove the unused bakes: {e}")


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
        (h.save_pre, _on_save_pre),
        (h.save_post, _on_save_post),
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
    """Undo and redo restore properties but not files or grids: a baked gas is shown on the
    version its restored state names (undoing Free Bake or Bake Frames goes back to files
    still on disk), or, when that version is gone, stops claiming it (`check_bake`); an
    unbaked gas's preview is baked again."""
    scene = bpy.context.scene
    for obj in scene.objects:
        g = getattr(obj, "gasvdb", None)
        if g is None or not g.is_gas:
            continue
        if check_bake(obj) and not g.show_preview:
            show_bake(obj, scene)
            g.status = f"baked frames {g.baked_frames[0]}–{g.baked_frames[1]}"
        elif g.live or g.bake_missing:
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
