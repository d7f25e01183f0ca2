#!/usr/bin/env bash
# The README's moving pictures: looping animated PNGs of the rising smoke column and of the
# steam over the cup, rendered with `gasvdb render --frames … --apng`, and a Cycles render
# of one frame with motion blur from the frame's `vel` grid beside gasvdb's render of it, and
# Cycles renders of what the Blender extension makes of a preset.
#
#   tools/animate.sh [OUT_DIR]        (default docs/images)
#
# Needs the Python of .ci/run's venv (bpy 5.0.1 and mitsuba 3.9.1) for the Cycles frame, or PYTHON=... .
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-docs/images}"
py="${PYTHON:-${GASVDB_BPY_PYTHON:-$HOME/.cache/gasvdb/venv-py311/bin/python}}"
cargo build --release -q
bin=$PWD/target/release/gasvdb
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$out/motion-blur"

# Two seconds of each at 12 frames a second (every other frame of the presets' 24 fps).
"$bin" render smoke-column --frames 1-48 --frame-step 2 --width 200 --height 300 --spp 2 -q \
  -o "$work/smoke.###.png" --apng "$out/smoke-column.anim.png"
"$bin" render steam-teacup --frames 1-48 --frame-step 2 --width 256 --height 192 --spp 2 -q \
  -o "$work/steam.###.png" --apng "$out/steam-teacup.anim.png"

# One frame of the smoke at 6 frames a second (so a frame's motion is large enough to see),
# Z-up for Blender, rendered by Cycles with motion blur from `vel`, and by gasvdb.
"$bin" bake smoke-column --frames 9 --set animation.fps=6 --up z -q -o "$work/blur.####.vdb"
"$bin" bake smoke-column --frames 9 --set animation.fps=6 -q -o "$work/ours.####.vdb"
GASVDB="$bin" "$py" tools/blender/import_gas.py "$work/blur.####.vdb" --frame 9 --width 200 \
  --height 300 --samples 128 --render "$work/cycles.exr" > /dev/null 2>&1
"$bin" render "$work/ours.0009.vdb" --width 200 --height 300 --spp 8 --ambient 0,0,0 \
  --background 0,0,0 --no-surfaces -q -o "$out/motion-blur/gasvdb.png"
"$py" - "$work/cycles.exr" "$out/motion-blur/cycles.png" <<'PY'
import sys
import mitsuba as mi
mi.set_variant("scalar_rgb")
bitmap = mi.Bitmap(sys.argv[1]).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True)
bitmap.write(sys.argv[2])
PY
# What the Blender extension makes by default: the steam over the cup, and the envelope, path
# and vessel presets (fog in a torus knot, smoke along an S, steam from a mug), in Cycles.
mkdir -p "$out/blender"
zip=$(tools/blender/build_extension.sh "$work/gasvdb-extension.zip")
for preset in steam-teacup fog-knot smoke-path steam-mug; do
  HOME="$work/home-$preset" "$py" tools/blender/extension_render.py "$zip" "$work/ext-$preset" \
    "$preset" "$PWD/$out/blender/$preset-cycles.png" 320 240 64 > /dev/null 2>&1
done
ls -la "$out"/*.anim.png "$out"/motion-blur/ "$out"/blender/
