"""What one frame of a gas bakes from, and the bake of frames into files: shared by Bake
Frames (`operators.py`), the render's own bakes (`render_guard.py`) and the preview.

- `frame_job(obj, resolution)`: the gas's values as the scene shows them now (its
  properties, its linked objects' evaluated geometry), its domain grown to hold them
  (`sources.grow_bounds`) at the gas's own voxel size (`keep_voxel_size`).
- `file_number(frame, first)`: the file of scene frame `frame` in a bake starting at `first`:
  the frame itself, or, for a range reaching frame 0 or below (a pre-roll), the frame moved
  up so the first file is 1 (gasvdb numbers files from 1). A frame ≤ 0 holds the gas as at
  frame 1 (gasvdb's time starts there), as the preview shows it.
- `bake_frame(job, path, frame, …)`: one frame into one file; refused for memory, it is
  baked coarser until it fits, and the summary's warnings say by how much.
"""
import math

import gasvdb

from . import axes, properties, sources

# Each retry after a memory refusal makes the voxels this much larger.
COARSER = 1.25


def file_number(frame, first):
    """The file number of scene frame `frame` in a bake whose first frame is `first`."""
    return frame + max(0, 1 - first)


def gas_frame(frame):
    """gasvdb's frame (its time) of scene frame `frame`: frames ≤ 0 are frame 1's gas."""
    return max(1, frame)


def longest(set_):
    """The longest side of `set_`'s box (None without one)."""
    lo, hi = set_.get("object.bounds_min"), set_.get("object.bounds_max")
    if lo is None or hi is None:
        return None
    return max(float(h) - float(l) for l, h in zip(lo, hi))


def keep_voxel_size(resolution, before, after):
    """The resolution that keeps a voxel of a box whose longest side was `before` the same
    size in a box whose longest side is `after` (voxels along the longest side)."""
    if not resolution or not before or not after or after <= before:
        return resolution
    return int(math.ceil(resolution * after / before - 1e-9))


def source_center(obj):
    """The preset-frame point the gas rises from (the steam's, the soot's or the flame's
    centre), which a vessel replaces; None when the gas has none."""
    g = obj.gasvdb
    for section in ("model.steam", "model.flame", "emission"):
        if section == "emission" and not g.use_emission:
            continue
        if section.startswith("model.") and section != f"model.{g.model}":
            continue
        group = getattr(g, properties.group_attribute(section))
        return axes.to_preset(f"{section}.center", tuple(group.center))
    return None


def frame_job(obj, resolution, final):
    """The values one frame of `obj` bakes from, read now (the scene at that frame): the
    `set` of preset keys, the linked objects' `arrays`, and the resolution that keeps the
    gas's voxel size in its grown domain (`resolution`: voxels along the longest side of
    the gas's own box; None: the preset's)."""
    set_ = properties.params(obj, final=final)
    if final and resolution:
        set_.pop("grid.resolution", None)
    own = longest(set_)
    arrays = sources.arrays(obj)
    sources.grow_bounds(set_, arrays, source_center(obj))
    wanted = resolution or (set_.get("grid.resolution") if final else None) or preset_resolution(obj.gasvdb.preset)
    kept = keep_voxel_size(wanted, own, longest(set_))
    if final:
        set_.pop("grid.resolution", None)
    return {"set": set_, "arrays": arrays, "resolution": kept, "asked": wanted}


_preset_resolution = {}


def preset_resolution(preset):
    """The preset's own `grid.resolution`."""
    if preset not in _preset_resolution:
        _preset_resolution[preset] = int(gasvdb.load(preset).get("grid", {}).get("resolution", 128))
    return _preset_resolution[preset]


def bake_frame(preset, job, output, frames, max_memory=None, progress=None):
    """Bakes `job` (`frame_job`'s) into `output` for gasvdb `frames` (a frame or a range);
    refused for memory, baked coarser until it fits, with a warning that says by how much.
    Returns gasvdb's summary."""
    resolution = job["resolution"]
    note = None
    while True:
        try:
            kwargs = {} if max_memory is None else {"max_memory": max_memory}
            summary = gasvdb.bake(
                preset, output, set=job["set"], resolution=resolution, frames=frames, up="z",
                shadows=False, progress=progress, **kwargs, **job["arrays"],
            )
            break
        except gasvdb.GasvdbError as e:
            floor = job.get("asked") or 0
            if "memory" not in str(e) or not resolution or resolution <= max(8, floor):
                raise
            smaller = max(8, floor, int(resolution / COARSER))
            note = f"the grown domain would pass the memory limit at {resolution} voxels: baked at {smaller}"
            resolution = smaller
    if resolution and job["resolution"] and resolution < job["resolution"]:
        ratio = job["resolution"] / resolution
        note = (f"the domain grew to hold the linked objects and the memory limit coarsened its voxels "
                f"{ratio:.2f}× (resolution {resolution} instead of {job['resolution']})")
    if note:
        for s in summary.get("frames", [summary]):
            s.setdefault("warnings", []).append(note)
    return summary
