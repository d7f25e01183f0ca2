#!/usr/bin/env bash
# Render benchmark: 640×480, 1 spp, for the smoke-column and steam-teacup presets baked to
# .vdb: gasvdb's marcher with shadow tables, with traced shadows (step 1 voxel and 3 voxels)
# and without shadows (gas only: --no-surfaces, as vdb_render has no surfaces); beside them, in the same run, OpenVDB's vdb_render on the same file
# at the same resolution and step (-step 1 -shadowstep 3, -gain 0: single scattering).
# Images go to OUT_DIR so they can be looked at.
#
#   tools/bench/render.sh [OUT_DIR]       (needs vdb_render)
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-/tmp/gasvdb-bench-render}"
# A folder of its own given as $1 is kept; the default one goes when the script ends.
[ -n "${1:-}" ] || trap 'rm -rf "$out"' EXIT
mkdir -p "$out"
cargo build --release -q
# GASVDB_BENCH_QUICK=1 runs every step at toy sizes, for the tests that run the benchmarks'
# commands as docs/benchmarks.md types them (tests/snippets.rs): the figures then mean nothing.
q() { if [ "${GASVDB_BENCH_QUICK:-0}" = 1 ]; then echo "$2"; else echo "$1"; fi; }
bin=$PWD/target/release/gasvdb

secs() { local s e; s=$(date +%s.%N); "$@" > /dev/null 2>&1; e=$(date +%s.%N); echo "$e - $s" | bc -l; }

printf '%-13s %-26s %8s %8s\n' preset renderer seconds vs_table
for preset in smoke-column steam-teacup; do
  vdb="$out/$preset.vdb"
  "$bin" bake "$preset" $(q "" "--resolution 32") -q --raw-density -o "$vdb"   # vdb_render gets τ · voxel size
  # Camera, light and τ from the preset, for vdb_render.
  read -r cam look fov dir tau < <(python3 - "$preset" <<'PY'
import sys, tomllib, math, pathlib
p = tomllib.loads(pathlib.Path(f"presets/{sys.argv[1]}.toml").read_text())
c = p["camera"]; w, h = c.get("width", 640), c.get("height", 480)
hfov = 2 * math.degrees(math.atan(math.tan(math.radians(c.get("fov_deg", 40)) / 2) * w / h))
d = p["light"][0]["direction"]; n = math.sqrt(sum(x * x for x in d))
fmt = lambda v: ",".join(f"{x:g}" for x in v)
print(fmt(c["position"]), fmt(c["look_at"]), f"{hfov:.4f}", fmt([-x / n for x in d]), p["render"]["extinction"])
PY
)
  size=($(q "" "--width 64 --height 48")); res=$(q 640x480 64x48)
  t_table=$(secs "$bin" render "$vdb" "${size[@]}" -q --no-surfaces --shadows table -o "$out/$preset-table.png" -o "$out/$preset-table.exr")
  t_traced=$(secs "$bin" render "$vdb" "${size[@]}" -q --no-surfaces --shadows traced -o "$out/$preset-traced.png")
  vs=$("$bin" info "$vdb" --json | python3 -c 'import json, sys; print(next(g for g in json.load(sys.stdin)["grids"] if g["name"] == "density")["voxel_size"][0])')
  t_traced3=$(secs "$bin" render "$vdb" "${size[@]}" -q --no-surfaces --shadows traced --shadow-step "$(echo "3 * $vs" | bc -l)" -o "$out/$preset-traced3.png")
  t_off=$(secs "$bin" render "$vdb" "${size[@]}" -q --no-surfaces --shadows off -o "$out/$preset-off.png")
  # vdb_render integrates in index space: its coefficients are per voxel, so scatter = τ · voxel size.
  sc=$(echo "$tau * $vs" | bc -l)
  t_vdb=$(secs vdb_render "$vdb" "$out/$preset-vdb_render.exr" -name density -res "$res" -step 1 -shadowstep 3 \
    -translate "$cam" -lookat "$look" -fov "$fov" -light "$dir,1,1,1" -scatter "$sc,$sc,$sc" -absorb 0,0,0 -gain 0 -cpus 0)
  vdb_render "$vdb" "$out/$preset-vdb_render.png" -name density -res "$res" -step 1 -shadowstep 3 \
    -translate "$cam" -lookat "$look" -fov "$fov" -light "$dir,1,1,1" -scatter "$sc,$sc,$sc" -absorb 0,0,0 -gain 0 > /dev/null 2>&1 || true
  for row in "gasvdb table:$t_table" "gasvdb traced (1 voxel):$t_traced" "gasvdb traced (3 voxels):$t_traced3" \
             "gasvdb no shadows:$t_off" "vdb_render -step 1 -shadowstep 3:$t_vdb"; do
    printf '%-13s %-26s %8.3f %7.2f×\n' "$preset" "${row%%:*}" "${row##*:}" "$(echo "${row##*:} / $t_table" | bc -l)"
  done
done
echo "(times include reading the .vdb and, for tables, loading the stored shadow grids; images in $out)"
