#!/usr/bin/env bash
# Renders the glowing presets as gasvdb and as Cycles (Blender 5.0.1, the extension's
# material through tools/blender/import_gas.py) see the same Z-up file, side by side in the
# README: docs/images/PRESET.glow.png and PRESET.cycles.png, on a black world with no
# ambient term (Cycles has none).
#   tools/render_glow_figures.sh [CYCLES_SAMPLES]
set -euo pipefail
cd "$(dirname "$0")/.."
samples="${1:-128}"
py="${GASVDB_BPY_PYTHON:-$HOME/.cache/gasvdb/venv-py311/bin/python}"
cargo build --release -q
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
g=target/release/gasvdb
for spec in "fire-column 240 320 6" "candle 240 320 6" "coloured-fog 320 240 0"; do
  read -r preset w h frame <<<"$spec"
  if [ "$frame" -gt 0 ]; then
    $g bake "$preset" --frames "$frame-$frame" --up z -q -o "$work/$preset.####.vdb"
    file=$(printf "%s/%s.%04d.vdb" "$work" "$preset" "$frame")
  else
    $g bake "$preset" --up z -q -o "$work/$preset.vdb"
    file="$work/$preset.vdb"
  fi
  # The preset's surfaces (the candle's wax, the fog's ground) in both.
  surfaces=--surfaces
  [ "$preset" = fire-column ] && surfaces=--no-motion-blur
  $g render "$file" --width "$w" --height "$h" --spp 16 --ambient 0,0,0 --background 0,0,0 \
    -q -o "docs/images/$preset.glow.png"
  GASVDB="$g" "$py" tools/blender/import_gas.py "$file" --width "$w" --height "$h" \
    --samples "$samples" --no-motion-blur "$surfaces" \
    --blend "$work/$preset.blend" --render "$PWD/docs/images/$preset.cycles.png" >/dev/null
  echo "docs/images/$preset.glow.png docs/images/$preset.cycles.png"
done
