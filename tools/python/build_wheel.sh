#!/usr/bin/env bash
# Builds the gasvdb Python package as one abi3 wheel for CPython >= 3.11 on Linux x86-64
# (manylinux_2_28, through zig, so it loads on the glibc of Blender's own Linux builds):
#   tools/python/build_wheel.sh [OUT_DIR]          (default target/wheels)
# Prints the wheel's path. Needs a Python with maturin and ziglang: $GASVDB_WHEEL_PYTHON, else
# the venv `bash .ci/run` makes (~/.cache/gasvdb/venv-wheel). Builds in target/wheel-build, a
# target folder of its own, so it can run while another cargo holds target/.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
out="${1:-$root/target/wheels}"
py="${GASVDB_WHEEL_PYTHON:-$HOME/.cache/gasvdb/venv-wheel/bin/python}"
if ! "$py" -c 'import maturin, ziglang' >/dev/null 2>&1; then
  echo "build_wheel.sh: $py has no maturin and ziglang: run bash .ci/run, or pip install maturin==1.16.0 ziglang" >&2
  exit 2
fi
mkdir -p "$out"
out="$(cd "$out" && pwd)"
bin="$(dirname "$py")"
cd "$root/python"
# maturin finds zig on PATH (the venv's bin holds `python -m ziglang`'s wrapper).
PATH="$bin:$PATH" CARGO_TARGET_DIR="$root/target/wheel-build" \
  "$py" -m maturin build --release --zig --compatibility manylinux_2_28 -i "$py" --out "$out" --quiet >&2
ls -t "$out"/gasvdb-*-cp311-abi3-manylinux_2_28_x86_64.whl | head -n 1
