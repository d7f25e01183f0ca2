#!/usr/bin/env bash
# Cross-render comparison: bakes PRESET, renders it with gasvdb, Mitsuba 3 and Blender's
# Cycles on the same camera, lights and medium (single scattering, gas only: no ambient
# term, no background, no surfaces), optionally with OpenVDB's vdb_render, and prints one
# table: each renderer's time and threads, and each pair's RMSE, PSNR and mean ratio, plain
# and 4×4-binned. --bounces N compares multiple scattering instead: gasvdb's `--bounces N`,
# Mitsuba's volpath at max_depth N + 2 and Cycles' N volume bounces. Images and difference
# images go into OUT_DIR (default crosscheck/PRESET,
# in the folder it is run in); --update-docs also copies the PNGs into docs/images/crosscheck/PRESET.
#
#   tools/crosscheck.sh PRESET [--size WxH] [--spp N] [--ref-spp N] [--bounces N] [--out DIR] [--vdb-render] [--shadows table|traced] [--surfaces] [--update-docs]
#
# gasvdb's shadow tables (the default, the chapter's method) darken dense gas slightly (the
# optical path is interpolated before the exponential); --shadows traced compares its exact mode.
#
# Needs the Python of .ci/run's venv (bpy 5.0.1 and mitsuba 3.9.1), or PYTHON=... .
set -euo pipefail
# OUT_DIR is taken from the folder the script is run in; the script itself works from the
# repository's folder.
caller="$PWD"
cd "$(dirname "$0")/.."
preset="${1:?usage: tools/crosscheck.sh PRESET [--size WxH] [--spp N] [--ref-spp N] [--out DIR] [--vdb-render]}"
shift
size=320x240; spp=16; ref_spp=256; out=""; with_vdb_render=0; shadows=table; update_docs=0; surfaces=0; bounces=0
while [ $# -gt 0 ]; do
  case "$1" in
    --size) size=$2; shift 2 ;;
    --spp) spp=$2; shift 2 ;;
    --ref-spp) ref_spp=$2; shift 2 ;;
    --bounces) bounces=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --vdb-render) with_vdb_render=1; shift ;;
    --shadows) shadows=$2; shift 2 ;;
    --surfaces) surfaces=1; shift ;;
    --update-docs) update_docs=1; shift ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
w=${size%x*}; h=${size#*x}
# --surfaces: the whole scene, the preset's surfaces as meshes in Mitsuba and Cycles (their
# surface shading differs from gasvdb's Lambert + Blinn-Phong: compare shapes and gas, not
# the surfaces' exact brightness).
ours_surf=(--no-surfaces); mts_surf=(); cyc_surf=()
if [ "$surfaces" = 1 ]; then ours_surf=(); mts_surf=(--surfaces); cyc_surf=(--surfaces); fi
out="${out:-crosscheck/$preset}"
case "$out" in /*) ;; *) out="$caller/$out" ;; esac
mkdir -p "$out"
py="${PYTHON:-${GASVDB_BPY_PYTHON:-$HOME/.cache/gasvdb/venv-py311/bin/python}}"
cargo build --release -q
bin=$PWD/target/release/gasvdb
threads=$(nproc)
now() { date +%s.%N; }
elapsed() { echo "$(now) - $1" | bc -l; }

# Raw density: vdb_render below takes the coefficients, τ · voxel size, separately.
"$bin" bake "$preset" -q --raw-density -o "$out/$preset.vdb"
"$bin" bake "$preset" -q --up z -o "$out/$preset-zup.vdb"

t=$(now)
"$bin" render "$out/$preset.vdb" -q --width "$w" --height "$h" --spp "$spp" --shadows "$shadows" --bounces "$bounces" \
  --ambient 0,0,0 --background 0,0,0 "${ours_surf[@]}" -o "$out/gasvdb.exr" -o "$out/gasvdb.png"
t_gasvdb=$(elapsed "$t")

"$bin" export mitsuba "$out/$preset.vdb" --width "$w" --height "$h" --spp "$ref_spp" --bounces "$bounces" "${mts_surf[@]}" -o "$out/mitsuba" > /dev/null
t=$(now)
"$py" tools/mitsuba/render.py "$out/mitsuba/scene.xml" -o "$out/mitsuba.exr" > /dev/null
t_mitsuba=$(elapsed "$t")

t=$(now)
cycles_line=$(GASVDB="$bin" "$py" tools/blender/import_gas.py "$out/$preset-zup.vdb" "${cyc_surf[@]}" --blend "$out/$preset.blend" \
  --render "$out/cycles.exr" --width "$w" --height "$h" --samples "$ref_spp" --bounces "$bounces" 2>/dev/null | grep 'GASVDB cycles' || true)
t_cycles=$(elapsed "$t")
cycles_threads=$(echo "$cycles_line" | sed -n 's/.* \([0-9]*\) threads.*/\1/p')

renderers="gasvdb mitsuba cycles"
printf '\n%-12s %9s %8s\n' renderer seconds threads
printf '%-12s %9.2f %8s\n' gasvdb "$t_gasvdb" "$threads" mitsuba "$t_mitsuba" "$threads" cycles "$t_cycles" "${cycles_threads:-?}"
if [ "$with_vdb_render" = 1 ] && command -v vdb_render > /dev/null; then
  # vdb_render: coefficients per voxel (index space), no phase function; -gain 0 is single scattering.
  read -r cam look fov dir tau vsz < <("$py" - "$out/$preset.vdb" "$bin" <<'PY'
import sys, math, tomllib, json, subprocess
info = json.loads(subprocess.run([sys.argv[2], "info", "--json", sys.argv[1]], check=True, capture_output=True).stdout)
g = next(g for g in info["grids"] if g["name"] == "density")
m = g["metadata"]; p = tomllib.loads(m["gasvdb:parameters"])
c = p["camera"]; w, h = c.get("width", 640), c.get("height", 480)
hfov = 2 * math.degrees(math.atan(math.tan(math.radians(c.get("fov_deg", 40)) / 2) * w / h))
d = p["light"][0]["direction"]; n = math.sqrt(sum(x * x for x in d))
f = lambda v: ",".join(f"{x:g}" for x in v)
print(f(c["position"]), f(c["look_at"]), f"{hfov:.4f}", f([-x / n for x in d]), p["render"]["extinction"], g["voxel_size"][0])
PY
)
  sc=$(echo "$tau * $vsz" | bc -l)
  t=$(now)
  vdb_render "$out/$preset.vdb" "$out/vdb_render.exr" -name density -res "${w}x${h}" -step 1 -shadowstep 3 \
    -translate "$cam" -lookat "$look" -fov "$fov" -light "$dir,1,1,1" -scatter "$sc,$sc,$sc" -absorb 0,0,0 -gain 0 -cpus 0 > /dev/null 2>&1
  printf '%-12s %9.2f %8s   (no phase function: expect a constant ratio, not agreement)\n' vdb_render "$(elapsed "$t")" "$threads"
  renderers="$renderers vdb_render"
fi
# PNG copies of the references, to look at.
"$py" - "$out" $renderers <<'PY'
import sys, os
import mitsuba as mi
mi.set_variant("scalar_rgb")
out = sys.argv[1]
for name in sys.argv[2:]:
    exr = os.path.join(out, f"{name}.exr")
    if os.path.exists(exr) and name != "gasvdb":
        b = mi.Bitmap(exr).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True)
        b.write(os.path.join(out, f"{name}.png"))
PY
printf '\n%-22s %10s %9s %8s %12s %11s %10s\n' pair RMSE PSNR ratio binned_RMSE binned_PSNR bin_ratio
set -- $renderers
for a in "$@"; do
  for b in "$@"; do
    [[ "$a" < "$b" ]] || continue
    "$bin" compare "$out/$a.exr" "$out/$b.exr" --diff "$out/diff-$a-$b.png" --json > "$out/compare.json"
    "$py" - "$out/compare.json" "$a vs $b" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
p, q = r["pixels"], r["bins"]
f = lambda v, spec: "inf" if v is None else format(v, spec)
print(f"{sys.argv[2]:<22} {p['rmse']:>10.6f} {f(p['psnr'], '>9.2f')} {f(p['mean_ratio'], '>8.4f')} "
      f"{q['rmse']:>12.6f} {f(q['psnr'], '>11.2f')} {f(q['mean_ratio'], '>10.4f')}")
PY
  done
done
if [ "$update_docs" = 1 ]; then
  docs="docs/images/crosscheck/$preset"
  mkdir -p "$docs"
  cp "$out"/*.png "$docs"/
  echo "updated: $docs"
fi
echo "images: $out"
