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
import os
import shutil
import tempfile
import threading
import time

import bpy
import gasvdb

from . import gas_scene, properties, sources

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
    scene = bpy.context.scene
    return scene.frame_current if obj.gasvdb.follow_frame else None


def request(obj, force=False):
    """Asks for a preview of `obj` with its current properties (on the main thread)."""
    global _worker
    g = obj.gasvdb
    if _held or not g.is_gas or not (g.live or force):
        return
    frame = _frame(obj)
    try:
        arrays = sources.arrays(obj)
    except Exception as e:  # an object that cannot be evaluated: say so, bake nothing
        g.status = f"cannot read the linked objects: {e}"
        return
    job = {
        "uid": g.uid,
        "object": obj.name,
        "preset": g.preset,
        "set": properties.params(obj),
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
        show(obj, job["path"], job["summary"])
        g.preview_seconds = time.perf_counter() - job["asked"]
        g.status = f"preview {g.preview_resolution}³ in {g.preview_seconds:.2f} s"
        loaded += 1
    return loaded


def show(obj, path, summary=None):
    """Points the object's volume at `path` (a single file), loads it, wires `vel` and sets
    the material's σt factor; an older preview file of the object is removed."""
    volume = obj.data
    old = bpy.path.abspath(volume.filepath) if volume.filepath else ""
    volume.is_sequence = False
    volume.filepath = path
    volume.grids.load()
    gas_scene.use_velocity(volume, bpy.context.scene, motion_blur=bpy.context.scene.render.use_motion_blur)
    sync_material(obj)
    if old and old != path and old.startswith(preview_root()) and os.path.exists(old):
        os.remove(old)


def sync_material(obj):
    """The material's albedo follows `obj.gasvdb.render.albedo` (σt is in the file)."""
    albedo = float(obj.gasvdb.render.albedo)
    for mat in obj.data.materials:
        for n in mat.node_tree.nodes if mat and mat.node_tree else []:
            if n.bl_idname == "ShaderNodeVolumePrincipled":
                n.inputs["Color"].default_value = (albedo, albedo, albedo, 1.0)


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
        if g is not None and g.is_gas and g.live and g.follow_frame:
            request(obj)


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


def register():
    global _stopping
    _stopping = False
    atexit.register(stop)
    if _on_frame not in bpy.app.handlers.frame_change_post:
        bpy.app.handlers.frame_change_post.append(_on_frame)
    if not bpy.app.background and not bpy.app.timers.is_registered(_tick):
        bpy.app.timers.register(_tick, first_interval=0.1, persistent=True)


def unregister():
    stop()
    atexit.unregister(stop)
    if _on_frame in bpy.app.handlers.frame_change_post:
        bpy.app.handlers.frame_change_post.remove(_on_frame)
    if bpy.app.timers.is_registered(_tick):
        bpy.app.timers.unregister(_tick)
    shutil.rmtree(preview_root(), ignore_errors=True)
