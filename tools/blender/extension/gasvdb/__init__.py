"""Procedural Gas (gasvdb): David Ebert's fog, steam and smoke as volume objects whose every
parameter is a live, keyframable property, baked by the bundled `gasvdb` Python package (its
Rust library: no program to install).

- Add › Volume › Procedural Gas, or `bpy.ops.gasvdb.add_gas(preset="smoke-column")`: a volume
  object whose `obj.gasvdb` holds its preset's parameters (`obj.gasvdb.smoke_column.density_scale`,
  `obj.gasvdb.object.noise_scale`, `obj.gasvdb.animation.evolution` …); its transform places and
  sizes the gas; a change re-bakes a preview in the background and reloads the same volume.
- `obj.gasvdb.shape_object` (a mesh: the envelope the gas fills), `obj.gasvdb.vessel_object`
  (the cup the steam rises from), `obj.gasvdb.path_object` (a curve the smoke follows): their
  evaluated geometry, in the gas object's space; editing them re-bakes the preview.
- `bpy.ops.gasvdb.refresh(wait=True)`: waits for the pending preview (scripts, tests).
- `bpy.ops.gasvdb.bake_final(frame_start=…, frame_end=…)`: the frames (default: the scene's
  range; 0 and negative frames too) at the final resolution into a new version of
  //gasvdb/<blend>/<object>/ beside the saved .blend; the scene is left as it is unless
  `set_scene=True`. Undo returns to the earlier version; Free Bake's files stay until the
  .blend is saved.
- A render (F12, `blender -b file.blend -a` or `-f N`) bakes first, at the final
  resolution, every frame a gas has no bake of (`render_guard.py`).
- File › Import › gasvdb bake, or `bpy.ops.gasvdb.import_bake(filepath=…)`: a .vdb gasvdb
  baked (or its sequence) with the material its metadata asks for, glow and colour included.
- File › Import › Procedural gas, or `bpy.ops.gasvdb.bake_import(preset=…)`: a preset baked and
  imported as it is.
"""
from . import operators, panel, preview, properties, render_guard

# Registered in this order (`sources` has nothing to register: `preview` watches the
# linked objects; `render_guard` bakes what a render needs first).
MODULES = (properties, operators, panel, preview, render_guard)


def register():
    for m in MODULES:
        m.register()


def unregister():
    for m in reversed(MODULES):
        m.unregister()
