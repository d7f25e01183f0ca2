#!/usr/bin/env bash
# Issues 14's and 22's ratios in one run, side by side with the peers on this machine:
#  1. bake rate of a dense cube of basic_gas (7 octaves: pixel size 0.01, 4 lattice cells
#     across) against Blender 5.0.1's Geometry Nodes Volume Cube + Noise Texture (detail 6),
#     and on one thread against simdnoise 3.1.6's fbm_3d (benches/peer_noise.rs)
#  2. render of the same 129³ cube, 320×240, step and shadow step one voxel: gasvdb with
#     traced shadows and with tables against OpenVDB's vdb_render (single scattering)
#  3. writing the 256³ cube: gasvdb against pyopenvdb, blosc and zip, time and size
#  4. shadow tables against the density for every preset's default bake (and the whole
#     bake against --no-shadows, the sidecar against the density file), the 24-frame
#     smoke-column both ways, and steam-teacup's at 128 and 256 points
#  5. peak memory of steam-teacup at 768 against its grid's memory
#  6. evaluated / active voxels for every preset
#  7. shadow lookups traced instead of read from the tables, every preset
#  8. a flowing gas (smoke-around-sphere) against the same preset without [flow]
#
#   tools/bench/speed.sh [OUT_DIR]   (needs vdb_render, /usr/bin/python3 with pyopenvdb, and
#                                     PYTHON=the venv's Python with bpy for Blender)
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-/tmp/gasvdb-bench-speed}"
# A folder of its own given as $1 is kept; the default one goes when the script ends.
[ -n "${1:-}" ] || trap 'rm -rf "$out"' EXIT
mkdir -p "$out"
cargo build --release -q
# GASVDB_BENCH_QUICK=1 runs every step at toy sizes, for the tests that run the benchmarks'
# commands as docs/benchmarks.md types them (tests/snippets.rs): the figures then mean nothing.
q() { if [ "${GASVDB_BENCH_QUICK:-0}" = 1 ]; then echo "$2"; else echo "$1"; fi; }
bin=$PWD/target/release/gasvdb
py=/usr/bin/python3
bpy_py="${PYTHON:-$HOME/.cache/gasvdb/venv-py311/bin/python}"
json() { python3 -c "import json,sys; d=json.load(sys.stdin); print($1)"; }
secs() { local s e; s=$(date +%s.%N); "$@" > /dev/null 2>&1; e=$(date +%s.%N); echo "$e - $s" | bc -l; }
ratio() { echo "$1 / $2" | bc -l | xargs printf '%.2f'; }

cp tools/bench/cube.toml "$out/cube.toml"   # the cube benches/peer_noise.rs bakes too

echo "== 1. bake rate (dense cube, 7 octaves)"
for res in $(q "128 256" "24 32"); do
  for t in 1 2; do
    r=$("$bin" bake "$out/cube.toml" --resolution $res --no-shadows --threads $t --json -o "$out/cube$res.vdb" | json 'd["voxels_per_second"]')
    printf 'gasvdb %3s³ %d thread%s  %6.1f M voxels/s\n' $res $t "$([ $t = 1 ] && echo ' ' || echo s)" "$(echo "$r / 1000000" | bc -l)"
    [ $res = "$(q 256 32)" ] && [ $t = 2 ] && ours256=$r
  done
done
if "$bpy_py" -c 'import bpy' 2>/dev/null; then
  b=$("$bpy_py" tools/bench/blender_volume_cube.py -- "$(q 256 32)" 2>/dev/null | sed -n 's/.*voxels_per_second \([0-9]*\).*/\1/p')
  printf 'Blender Volume Cube 256³      %6.1f M voxels/s\n' "$(echo "$b / 1000000" | bc -l)"
  echo "ratio gasvdb (2 threads) / Blender at 256³: $(ratio "$ours256" "$b")×"
fi
cargo bench -q --bench peer_noise 2>/dev/null | grep -E 'M voxels/s|ratio'

echo "== 2. render, 129³ cube, 320×240, step and shadow step 1 voxel"
cube=$(q 129 33)
"$bin" bake "$out/cube.toml" --resolution "$cube" --raw-density -q -o "$out/cube129.vdb"
vs=$(echo "2 / ($cube - 1)" | bc -l)
t_table=$(secs "$bin" render "$out/cube129.vdb" $(q "" "--width 32 --height 24") -q --shadows table -o "$out/r-table.exr")
t_traced=$(secs "$bin" render "$out/cube129.vdb" $(q "" "--width 32 --height 24") -q --shadows traced --shadow-step "$vs" -o "$out/r-traced.exr")
sc=$(echo "2 * $vs" | bc -l)
t_vdb=$(secs vdb_render "$out/cube129.vdb" "$out/r-vdb_render.exr" -name density -res "$(q 320x240 32x24)" -step 1 -shadowstep 1 \
  -translate 0,0.5,4.5 -lookat 0,0,0 -fov 51.2 -light 0.5,-0.6,0.6,1,1,1 -scatter "$sc,$sc,$sc" -absorb 0,0,0 -gain 0 -cpus 0)
printf 'gasvdb tables %.3f s, traced %.3f s, vdb_render %.3f s\n' "$t_table" "$t_traced" "$t_vdb"
echo "ratio vdb_render / gasvdb traced: $(ratio "$t_vdb" "$t_traced")×, vdb_render / gasvdb tables: $(ratio "$t_vdb" "$t_table")×"

echo "== 3. writing the 256³ cube"
for codec in blosc zip; do
  # Best of three, as for pyopenvdb.
  w=$(for _ in $(q "1 2 3" 1); do "$bin" bake "$out/cube.toml" --resolution "$(q 256 32)" --no-shadows --compression $codec --json -o "$out/w-$codec.vdb" | json 'd["write_seconds"]'; done | sort -g | head -1)
  read -r tw size < <("$py" - "$out/w-$codec.vdb" "$out/ov-$codec.vdb" $codec <<'PY'
import sys, time, os, pyopenvdb as vdb
src, dst, codec = sys.argv[1:]
grids, meta = vdb.readAll(src)
for g in grids:
    g.gridClass = vdb.GridClass.UNKNOWN   # OpenVDB writes fog volumes with blosc only
best = None
for _ in range(3):
    t = time.perf_counter(); vdb.write(dst, grids=grids); t = time.perf_counter() - t
    best = t if best is None else min(best, t)
print(f"{best:.3f} {os.path.getsize(dst)}")
PY
)
  # pyopenvdb writes blosc by default; for zip, vdb_tool's codec=zip on the same grid.
  [ $codec = blosc ] && py_blosc=$tw
  if [ $codec = zip ]; then
    tw=$(secs vdb_tool -read "$out/ov-blosc.vdb" -write codec=zip "$out/ov-zip.vdb"); size=$(stat -c %s "$out/ov-zip.vdb")
    peer="vdb_tool (read+write)"
  else
    peer=pyopenvdb
  fi
  printf '%-5s gasvdb %.3f s %9d B   %s %.3f s %9d B   time ratio %s, size ratio %s\n' $codec "$w" \
    "$(stat -c %s "$out/w-$codec.vdb")" "$peer" "$tw" "$size" "$(ratio "$w" "$tw")" "$(ratio "$(stat -c %s "$out/w-$codec.vdb")" "$size")"
done

# The whole bake (density and writing, blosc), wall time, best of three, against pyopenvdb's
# write alone of the same grid (its time from the blosc line above).
whole=$(for _ in $(q "1 2 3" 1); do secs "$bin" bake "$out/cube.toml" --resolution "$(q 256 32)" --no-shadows -q -o "$out/whole.vdb"; done | sort -g | head -1)
printf 'whole bake of the 256³ cube (blosc) %.3f s, pyopenvdb write alone %.3f s: %s× its time\n' "$whole" "$py_blosc" "$(ratio "$whole" "$py_blosc")"
echo "== 4. shadow tables against the density, every preset's default bake (issue 28)"
# Whole process (wall time, best of three) with tables against --no-shadows, and the
# sidecar's bytes against the density file's.
for p in $("$bin" presets --json | json '" ".join(x["name"] for x in d)'); do
  small=($(q "" "--resolution 32"))
  "$bin" bake "$p" "${small[@]}" --json -o "$out/t.vdb" > "$out/t.json"
  with=$(for _ in $(q "1 2 3" 1); do secs "$bin" bake "$p" "${small[@]}" -q -o "$out/t.vdb"; done | sort -g | head -1)
  without=$(for _ in $(q "1 2 3" 1); do secs "$bin" bake "$p" "${small[@]}" -q --no-shadows -o "$out/n.vdb"; done | sort -g | head -1)
  json '"%-16s density %.3f s, tables %.3f s (%.1f× the density, cells of %.2f voxels, %d points)" % ("'"$p"'", d["seconds"], d["shadow_seconds"], d["shadow_seconds"] / d["seconds"], d["shadow_cell_voxels"], d["shadow_points"])' < "$out/t.json"
  printf '%-16s whole bake %.3f s vs --no-shadows %.3f s: %s×; sidecar %d B vs density %d B: %s×\n' "$p" "$with" "$without" \
    "$(ratio "$with" "$without")" "$(stat -c %s "$out/t.shadows.vdb")" "$(stat -c %s "$out/t.vdb")" \
    "$(ratio "$(stat -c %s "$out/t.shadows.vdb")" "$(stat -c %s "$out/t.vdb")")"
done
echo "== 4a. the 24-frame smoke-column sequence, with tables and with --no-shadows"
rm -rf "$out/seq" && mkdir -p "$out/seq"
t_with=$(secs "$bin" bake smoke-column --frames "1-$(q 24 3)" -q -o "$out/seq/w.####.vdb")
t_without=$(secs "$bin" bake smoke-column --frames "1-$(q 24 3)" --no-shadows -q -o "$out/seq/n.####.vdb")
b_with=$(du -cb "$out"/seq/w.* | tail -1 | cut -f1); b_without=$(du -cb "$out"/seq/n.* | tail -1 | cut -f1)
printf 'with tables %.2f s %d B, --no-shadows %.2f s %d B: %s× the time, %s× the bytes\n' "$t_with" "$b_with" "$t_without" "$b_without" \
  "$(ratio "$t_with" "$t_without")" "$(ratio "$b_with" "$b_without")"
rm -rf "$out/seq"
echo "== 4b. shadow tables against the density (steam-teacup)"
for r in "" "--shadow-resolution 128" "--shadow-resolution 256"; do
  "$bin" bake steam-teacup $(q "" "--resolution 32") $r --json -o "$out/steam.vdb" | json '"%-24s density %.3f s, tables %.3f s (%.1f× the density)" % ("'"${r:-default (sized by accuracy)}"'", d["seconds"], d["shadow_seconds"], d["shadow_seconds"] / d["seconds"])'
done

echo "== 4c. every preset at 512: the bake with tables against --no-shadows (one run each), the sidecar against the density file"
res512=$(q 512 32)
for p in $("$bin" presets --json | json '" ".join(x["name"] for x in d)'); do
  with=$(secs "$bin" bake "$p" --resolution "$res512" -q -o "$out/t.vdb")
  without=$(secs "$bin" bake "$p" --resolution "$res512" -q --no-shadows -o "$out/n.vdb")
  printf '%-16s %s: whole bake %.3f s vs --no-shadows %.3f s: %s×; sidecar %d B vs density %d B: %s×\n' "$p" "$res512" "$with" "$without" \
    "$(ratio "$with" "$without")" "$(stat -c %s "$out/t.shadows.vdb")" "$(stat -c %s "$out/t.vdb")" \
    "$(ratio "$(stat -c %s "$out/t.shadows.vdb")" "$(stat -c %s "$out/t.vdb")")"
done
rm -f "$out"/t.* "$out"/n.*

echo "== 5. peak memory, steam-teacup --resolution 768"
/usr/bin/time -v "$bin" bake steam-teacup --resolution "$(q 768 48)" --json -o "$out/steam768.vdb" > "$out/s768.json" 2> "$out/s768.time"
rss=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$out/s768.time")
grid=$(json 'd["grid_memory_bytes"]' < "$out/s768.json")
echo "peak RSS $(echo "$rss / 1024" | bc) MiB, grid $(echo "$grid / 1048576" | bc) MiB: $(ratio "$rss * 1024" "$grid")× the grid"
rm -f "$out"/steam768*

echo "== 6. evaluated / active voxels"
for p in $("$bin" presets --json | json '" ".join(x["name"] for x in d)'); do
  "$bin" bake "$p" $(q "" "--resolution 32") --no-shadows --json -o "$out/e.vdb" | json '"%-16s evaluated %10d active %10d ratio %6.1f" % ("'"$p"'", d["evaluated_voxels"], d["active_voxels"], d["evaluated_voxels"] / max(d["active_voxels"], 1))'
done
"$bin" bake smoke-column --resolution "$(q 512 48)" --no-shadows --json -o "$out/e.vdb" | json '"%-16s evaluated %10d active %10d ratio %6.1f" % ("smoke-column 512", d["evaluated_voxels"], d["active_voxels"], d["evaluated_voxels"] / max(d["active_voxels"], 1))'

echo "== 7. shadow lookups traced instead of read from the tables (trust marks), every preset's default, 320×240"
for p in $("$bin" presets --json | json '" ".join(x["name"] for x in d)'); do
  "$bin" render "$p" $(q "" "--resolution 32") --width "$(q 320 32)" --height "$(q 240 24)" --json -q -o "$out/l.png" \
    | json '"%-16s lookups %10d traced %10d: %5.1f %%" % ("'"$p"'", d["shadow_lookups"], d["shadow_lookups_traced"], 100.0 * d["shadow_lookups_traced"] / max(d["shadow_lookups"], 1))'
done

echo "== 8. a flowing gas against the same preset without [flow] (smoke-around-sphere, 4 frames at 64, 96, 128)"
cp presets/smoke-around-sphere.toml "$out/flow.toml"
python3 - "$out/flow.toml" "$out/still.toml" <<'PY'
import sys
s = open(sys.argv[1]).read()
a, b = s.index("\n[flow]"), s.index("[[surface]]")
open(sys.argv[2], "w").write(s[:a] + "\n" + s[b:])
PY
for res in $(q "64 96 128" 24); do
  frames=(--frames "$(q 12-48 2-2)" --frame-step 12 --resolution "$res")
  # Interleaved, best of each: the machine's noise falls on both alike.
  times=$(for _ in $(q "1 2 3 4 5" 1); do
    printf 'f %s\n' "$(secs "$bin" bake "$out/flow.toml" "${frames[@]}" -q -o "$out/f.####.vdb")"
    printf 's %s\n' "$(secs "$bin" bake "$out/still.toml" "${frames[@]}" -q -o "$out/s.####.vdb")"
  done)
  t_flow=$(echo "$times" | awk '$1 == "f" {print $2}' | sort -g | head -1)
  t_still=$(echo "$times" | awk '$1 == "s" {print $2}' | sort -g | head -1)
  printf 'resolution %4s: with [flow] %.3f s, without %.3f s: %s×\n' "$res" "$t_flow" "$t_still" "$(ratio "$t_flow" "$t_still")"
done
rm -f "$out"/f.* "$out"/s.* "$out"/flow.toml "$out"/still.toml
