"""Renders the gas object the gasvdb extension makes: installs the zip into a fresh user
folder, adds a procedural gas with its preset's lights, camera and surfaces at their
real-world scale (`bpy.ops.gasvdb.add_gas`), waits for its live preview, bakes its final
frame and renders it with Cycles to a PNG — the README's "In Blender" picture.

    HOME=$(mktemp -d) python extension_render.py ZIP DIR PRESET OUT.png [W H SAMPLES]
"""
import os
import sys

import bpy


def main(argv):
    zip_path, directory, preset, out = argv[1:5]
    w, h, samples = (int(a) for a in (argv[5:8] if len(argv) >= 8 else (320, 240, 64)))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    bpy.ops.gasvdb.add_gas(preset=preset, lights=True, camera=True, surfaces=True)
    obj = bpy.context.active_object
    bpy.ops.gasvdb.refresh(wait=True)
    os.makedirs(directory, exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=os.path.join(directory, "gas.blend"))
    bpy.ops.gasvdb.bake_final(frame_start=1, frame_end=1)
    scene = bpy.context.scene
    scene.world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.05
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.render.resolution_x, scene.render.resolution_y = w, h
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = out
    bpy.ops.render.render(write_still=True)
    print(f"GASVDB rendered {out} ({obj.name}, scale {obj.scale[0]:.4f} m per unit)")


main(sys.argv)
