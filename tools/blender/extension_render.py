"""Renders what the gasvdb extension makes by default: installs the zip into a fresh user
folder, bakes and imports a preset with `bpy.ops.gasvdb.bake_import` (its defaults: a
Principled Volume, the surfaces as meshes, the preset's lights and camera) and renders it
with Cycles to a PNG — the README's "In Blender" picture.

    HOME=$(mktemp -d) python extension_render.py ZIP GASVDB DIR PRESET OUT.png [W H SAMPLES]
"""
import sys

import bpy


def main(argv):
    zip_path, exe, directory, preset, out = argv[1:6]
    w, h, samples = (int(a) for a in (argv[6:9] if len(argv) >= 9 else (320, 240, 64)))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    bpy.ops.gasvdb.bake_import(preset=preset, executable=exe, directory=directory)
    scene = bpy.context.scene
    world = bpy.data.worlds.new("dim")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.05
    scene.world = world
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.render.resolution_x, scene.render.resolution_y = w, h
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = out
    bpy.ops.render.render(write_still=True)
    print(f"GASVDB rendered {out}")


main(sys.argv)
