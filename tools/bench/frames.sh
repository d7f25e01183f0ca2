#!/usr/bin/env bash
# Frames per second of sequences, beside a still: 120 frames of the smoke column at its
# preset resolution and of the steam at 256, baked (density, vel, shadow tables, file) and
# rendered from the baked files at 320×240, each against the same work for one still.
#
#   tools/bench/frames.sh [OUT_DIR] [FRAMES]      (default /tmp/gasvdb-bench-frames, 120)
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-/tmp/gasvdb-bench-frames}"
# A folder of its own given as $1 is kept; the default one goes when the script ends.
[ -n "${1:-}" ] || trap 'rm -rf "$out"' EXIT
mkdir -p "$out"
cargo build --release -q
# GASVDB_BENCH_QUICK=1 runs every step at toy sizes, for the tests that run the benchmarks'
# commands as docs/benchmarks.md types them (tests/snippets.rs): the figures then mean nothing.
q() { if [ "${GASVDB_BENCH_QUICK:-0}" = 1 ]; then echo "$2"; else echo "$1"; fi; }
bin=target/release/gasvdb
json() { python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$@"; }
now() { date +%s.%N; }

printf '%-13s %5s %14s %14s %12s %14s %14s %12s\n' preset res still_bake_s bake_s/frame bake_fps still_render_s render_s/frame render_fps
frames="${2:-$(q 120 3)}"
for spec in $(q "smoke-column:384 steam-teacup:256" "smoke-column:32 steam-teacup:32"); do
  preset=${spec%:*}; res=${spec#*:}
  rm -rf "$out/$preset" && mkdir -p "$out/$preset"
  t=$(now); "$bin" bake "$preset" --resolution "$res" -q -o "$out/$preset/still.vdb"; still_bake=$(echo "$(now) - $t" | bc -l)
  "$bin" bake "$preset" --resolution "$res" --frames "1-$frames" -o "$out/$preset/f.####.vdb" --json > "$out/$preset/bake.json"
  bake_fps=$(json "$out/$preset/bake.json" frames_per_second)
  t=$(now); "$bin" render "$out/$preset/still.vdb" --width 320 --height 240 -q -o "$out/$preset/still.png"; still_render=$(echo "$(now) - $t" | bc -l)
  "$bin" render "$out/$preset/f.####.vdb" --frames "1-$frames" --width 320 --height 240 -o "$out/$preset/r.####.png" --json > "$out/$preset/render.json"
  render_fps=$(json "$out/$preset/render.json" frames_per_second)
  printf '%-13s %5s %14.3f %14.3f %12.2f %14.3f %14.3f %12.2f\n' "$preset" "$res" "$still_bake" \
    "$(echo "1 / $bake_fps" | bc -l)" "$bake_fps" "$still_render" "$(echo "1 / $render_fps" | bc -l)" "$render_fps"
done
