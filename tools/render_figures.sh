#!/usr/bin/env bash
# Renders every chapter preset at the chapter's 640×480 into docs/images/, the pictures the
# README shows:  tools/render_figures.sh [SPP]
set -euo pipefail
cd "$(dirname "$0")/.."
spp="${1:-4}"
cargo build --release -q
mkdir -p docs/images
for preset in basic-gas-pow1 basic-gas-pow2 basic-gas-pow3 basic-gas-sine patchy-fog \
              steam-plain steam-spherical steam-teacup smoke-column; do
  target/release/gasvdb render "$preset" --spp "$spp" -q -o "docs/images/$preset.png"
  echo "docs/images/$preset.png"
done
