#!/usr/bin/env bash
# Bake benchmark: for the smoke-column and steam-teacup presets at 256 and 512 voxels along
# the longest axis, gasvdb's bake time, rate, peak memory and file size per compression,
# and beside them, in the same run, OpenVDB 10 writing the same tree (pyopenvdb's blosc
# default, and zlib through vdb_tool) and vdb_print's memory figure.
#
#   tools/bench/bake.sh [OUT_DIR]        (needs vdb_tool, vdb_print, /usr/bin/python3 with pyopenvdb)
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-/tmp/gasvdb-bench-bake}"
# A folder of its own given as $1 is kept; the default one goes when the script ends.
[ -n "${1:-}" ] || trap 'rm -rf "$out"' EXIT
mkdir -p "$out"
cargo build --release -q
# GASVDB_BENCH_QUICK=1 runs every step at toy sizes, for the tests that run the benchmarks'
# commands as docs/benchmarks.md types them (tests/snippets.rs): the figures then mean nothing.
q() { if [ "${GASVDB_BENCH_QUICK:-0}" = 1 ]; then echo "$2"; else echo "$1"; fi; }
bin=target/release/gasvdb
py=/usr/bin/python3

rss() { sed -n 's/.*Maximum resident set size (kbytes): //p' "$1"; }
wall() { sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$1"; }
size() { stat -c %s "$1"; }

printf '%-13s %4s %-16s %8s %8s %8s %8s %11s %10s %9s\n' preset res variant bake_s write_s wall MB_rss file_bytes active_vox voxels/s
for preset in smoke-column steam-teacup; do
  for res in $(q "256 512" "32"); do
    for variant in zip blosc none zip-half; do
      codec=${variant%-half}; half=(); [ "$variant" = zip-half ] && half=(--half)
      f="$out/$preset-$res-$variant.vdb"
      /usr/bin/time -v "$bin" bake "$preset" --resolution "$res" --raw-density --shadows-in-file --compression "$codec" "${half[@]}" -o "$f" --json \
        > "$out/summary.json" 2> "$out/time.txt"
      read -r secs rate act wsecs < <("$py" -c 'import json, sys; r = json.load(open(sys.argv[1]))
print("%.2f %.1f %d %.2f" % (r["seconds"], r["voxels_per_second"] / 1e6, r["active_voxels"], r["write_seconds"]))' "$out/summary.json")
      printf '%-13s %4s %-16s %8s %8s %8s %8.1f %11s %10s %8sM\n' "$preset" "$res" "gasvdb-$variant" "$secs" "$wsecs" \
        "$(wall "$out/time.txt")" "$(echo "$(rss "$out/time.txt") / 1024" | bc -l)" "$(size "$f")" "$act" "$rate"
    done
    # OpenVDB writing the same tree: pyopenvdb's default (blosc), then zlib via vdb_tool.
    # OpenVDB's writer drops zlib for fog volumes, so the zlib copy is written as class "unknown".
    src="$out/$preset-$res-zip.vdb"
    "$py" - "$src" "$out" "$preset-$res" <<'PY'
import sys, time, pyopenvdb as vdb
src, out, tag = sys.argv[1:]
grids, meta = vdb.readAll(src)
t = time.perf_counter(); vdb.write(f"{out}/{tag}-openvdb-blosc.vdb", grids=grids); t = time.perf_counter() - t
print(f"{tag.rsplit('-', 1)[0]:13s} {tag.rsplit('-', 1)[1]:>4s} {'openvdb-blosc':16s} {'-':>8s} {t:8.2f}")
for g in grids:
    g.gridClass = vdb.GridClass.UNKNOWN
vdb.write(f"{out}/{tag}-unknown.vdb", grids=grids)
PY
    printf '%-13s %4s %-16s %8s %8s %8s %8s %11s\n' "$preset" "$res" "openvdb-blosc" - - - - "$(size "$out/$preset-$res-openvdb-blosc.vdb")"
    /usr/bin/time -v vdb_tool -read "$out/$preset-$res-unknown.vdb" -write codec=zip "$out/$preset-$res-openvdb-zip.vdb" \
      > /dev/null 2> "$out/time.txt"
    printf '%-13s %4s %-16s %8s %8s %8s %8.1f %11s\n' "$preset" "$res" "openvdb-zip(tool)" - - "$(wall "$out/time.txt")" \
      "$(echo "$(rss "$out/time.txt") / 1024" | bc -l)" "$(size "$out/$preset-$res-openvdb-zip.vdb")"
    ratio=$(echo "$(size "$out/$preset-$res-zip.vdb") / $(size "$out/$preset-$res-openvdb-zip.vdb")" | bc -l)
    printf '%-13s %4s gasvdb-zip / openvdb-zip file size = %.4f\n' "$preset" "$res" "$ratio"
    printf '%-13s %4s vdb_print memory: %s\n' "$preset" "$res" "$(vdb_print -l "$src" 2>/dev/null | sed -n "s/.*Actual: *//p" | head -1)"
  done
done
