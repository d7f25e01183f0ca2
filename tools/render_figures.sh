#!/usr/bin/env bash
# Renders every chapter preset at the chapter's 640×480 into docs/images/, the pictures the
# README shows:  tools/render_figures.sh [SPP]
# The glowing presets (fire-column, candle, coloured-fog) have their pictures from
# tools/render_glow_figures.sh (NAME.glow.png beside Cycles' NAME.cycles.png): they are
# left out here, so that no untracked NAME.png is left in docs/images/.
set -euo pipefail
cd "$(dirname "$0")/.."
spp="${1:-4}"
cargo build --release -q
mkdir -p docs/images
presets=$(target/release/gasvdb presets --json | python3 -c 'import json, sys; print(" ".join(p["name"] for p in json.load(sys.stdin)))')
for preset in $presets; do
  case "$preset" in fire-column|candle|coloured-fog) continue ;; esac
  target/release/gasvdb render "$preset" --spp "$spp" -q -o "docs/images/$preset.png"
  echo "docs/images/$preset.png"
done
# docs/bounces.md: single scattering beside 4 bounces, 320×240 at 64 samples.
for preset in steam-teacup patchy-fog; do
  target/release/gasvdb render "$preset" --width 320 --height 240 --spp 64 -q -o "docs/images/$preset.single-320.png"
  target/release/gasvdb render "$preset" --width 320 --height 240 --spp 64 --bounces 4 -q -o "docs/images/$preset.bounces.png"
  echo "docs/images/$preset.single-320.png docs/images/$preset.bounces.png"
done
# docs/command-line.md: a lamp inside a dense puff, traced shadows, 320×240 at 4 samples,
# with the lamps sampled as before (--no-equiangular) and as now.
for how in march equiangular; do
  flag=$([ "$how" = march ] && echo --no-equiangular || true)
  target/release/gasvdb render tools/figures/lamp-in-puff.toml --shadows traced --width 320 --height 240 --exposure 4 $flag -q -o "docs/images/lamp-in-puff.$how.png"
  echo "docs/images/lamp-in-puff.$how.png"
done
