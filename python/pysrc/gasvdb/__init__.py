"""gasvdb: David Ebert's procedural gases (fog, steam, smoke) baked into OpenVDB files.

A thin layer over the Rust library, as the `gasvdb` command line is: the same rules, the same
files, the same messages.

    import gasvdb
    gasvdb.presets()                        # [{"name": "steam-teacup", "model": "steam", ...}, ...]
    gasvdb.schema()                         # every preset key: type, default, range, unit, doc
    gasvdb.load("smoke-column")             # the resolved preset as a dict
    gasvdb.bake("smoke-column", "smoke.vdb", set={"model.smoke_column.density_scale": 0.5})
    gasvdb.bake("smoke-column", "s/smoke.####.vdb", frames=(1, 48), up="z",
                progress=lambda f: print(f"{f:.0%}"))
    gasvdb.info("smoke.vdb")                # what `gasvdb info --json` prints
    gasvdb.save_preset("fog-knot", "knot.toml", set={"object.noise_scale": [2, 2, 2]})   # a preset to keep
    gasvdb.export_obj("steam-teacup", "cup.obj", plane_size=6.0)   # the surfaces as meshes

Errors raise `gasvdb.GasvdbError` with the command line's message. The work runs with the GIL
released; `progress(fraction)` is called from worker threads, and returning False cancels.
"""
from gasvdb._native import (
    GasvdbError, __version__, bake, export_obj, frame_path, info, load, presets, save_preset, schema,
)

__all__ = ["GasvdbError", "__version__", "bake", "export_obj", "frame_path", "info", "load", "presets", "save_preset", "schema"]
