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
- `bpy.ops.gasvdb.bake_final(frame_start=…, frame_end=…)`: the frames at the final resolution into
  //gasvdb/<object>/ beside the saved .blend, the scene set to play them with motion blur.
- File › Import › Procedural gas, or `bpy.ops.gasvdb.bake_import(preset=…)`: a preset baked and
  imported as it is.
"""
from . import operators, panel, preview, properties

# Registered in this order (`sources` has nothing to register: `preview` watches the
# linked objects).
MODULES = (properties, operators, panel, preview)


def register():
    for m in MODULES:
        m.register()


def unregister():
    for m in reversed(MODULES):
        m.unregister()
