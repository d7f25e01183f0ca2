#!/usr/bin/env bash
# Renders the thumbnail of every embedded preset that the Blender extension's preset lists
# show (Add Procedural Gas, Switch Preset): gasvdb's own render at 128×96, 4 samples, into
# tools/blender/extension/gasvdb/thumbnails/NAME.png.   tools/blender/render_thumbnails.sh
# tests/docs.rs checks that every embedded preset has one.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release -q
out=tools/blender/extension/gasvdb/thumbnails
mkdir -p "$out"
presets=$(target/release/gasvdb presets --json | python3 -c 'import json, sys; print(" ".join(p["name"] for p in json.load(sys.stdin)))')
for preset in $presets; do
  target/release/gasvdb render "$preset" --width 128 --height 96 --spp 4 -q -o "$out/$preset.png"
  echo "$out/$preset.png"
done
