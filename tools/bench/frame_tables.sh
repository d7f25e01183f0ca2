#!/usr/bin/env bash
# Every frame of smoke-column 1-48 at its own resolution: the table size each frame got (one
# size for the whole animation, src/pipeline/table_size.rs) and its render with the tables
# against traced shadows, mean ratio (issue 22 asks within 0.25 %).
#
#   tools/bench/frame_tables.sh [OUT_DIR] [FIRST-LAST]
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-/tmp/gasvdb-bench-frame-tables}"
# A folder of its own given as $1 is kept; the default one goes when the script ends.
[ -n "${1:-}" ] || trap 'rm -rf "$out"' EXIT
frames="${2:-1-48}"
mkdir -p "$out"
cargo build --release -q
bin=$PWD/target/release/gasvdb
"$bin" bake smoke-column --frames "$frames" -o "$out/s.####.vdb" -q --force --json |
  python3 -c 'import json,sys; d=json.load(sys.stdin); print("table sizes:", sorted({f["shadow_resolution"] for f in d["frames"]}))'
worst=0
for f in $(seq "${frames%-*}" "${frames#*-}"); do
  n=$(printf '%04d' "$f")
  "$bin" render "$out/s.$n.vdb" --shadows table --width 96 --height 72 -q --force -o "$out/t.exr"
  "$bin" render "$out/s.$n.vdb" --shadows traced --width 96 --height 72 -q --force -o "$out/r.exr"
  r=$("$bin" compare "$out/t.exr" "$out/r.exr" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["pixels"]["mean_ratio"])')
  printf 'frame %2d  tables / traced %.5f\n' "$f" "$r"
done | tee "$out/ratios.txt"
python3 - "$out/ratios.txt" <<'PY'
import sys
r = [float(l.split()[-1]) for l in open(sys.argv[1])]
off = [abs(x - 1) for x in r]
print(f"{len(r)} frames: worst {max(off) * 100:.3f} %, mean {sum(off) / len(off) * 100:.3f} %, within 0.25 %: {sum(o <= 0.0025 for o in off)}")
PY
