#!/usr/bin/env bash
# Builds the gasvdb Python package as one abi3 wheel for CPython >= 3.11:
#   tools/python/build_wheel.sh [OUT_DIR] [TARGET]      (default target/wheels, Linux x86-64)
# TARGET is a Rust target triple: x86_64-unknown-linux-gnu (the default: manylinux_2_28, through
# zig, so it loads on the glibc of Blender's own Linux builds), x86_64-pc-windows-msvc (needs
# the MSVC runtime, which maturin downloads), x86_64-pc-windows-gnu (MinGW, through zig),
# aarch64-apple-darwin or x86_64-apple-darwin (through zig). A target whose Rust standard library is not
# installed (and cannot be: `rustup target add` fails) is refused in one line, exit 3.
# Prints the wheel's path. Builds with maturin and zig from a Python that has them:
# $GASVDB_WHEEL_PYTHON, else the venv `bash .ci/run` makes (~/.cache/gasvdb/venv-wheel), else
# a venv of its own, target/venv-build, made the first time by tools/python/make_venv.sh (no
# root, no apt: a Python 3.11 or later and PyPI are enough). Builds in target/wheel-build, a
# target folder of its own, so it can run while another cargo holds target/.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
out="${1:-$root/target/wheels}"
target="${2:-x86_64-unknown-linux-gnu}"
has_tools() { "$1" -c 'import maturin, ziglang' >/dev/null 2>&1; }
py="${GASVDB_WHEEL_PYTHON:-}"
if [ -n "$py" ]; then
  if ! has_tools "$py"; then
    echo "build_wheel.sh: GASVDB_WHEEL_PYTHON=$py has no maturin and ziglang (pip install maturin==1.16.0 ziglang==0.17.1)" >&2
    exit 2
  fi
elif has_tools "$HOME/.cache/gasvdb/venv-wheel/bin/python"; then
  py="$HOME/.cache/gasvdb/venv-wheel/bin/python"
else
  py="$root/target/venv-build/bin/python"
  if ! has_tools "$py"; then
    echo "build_wheel.sh: making target/venv-build with maturin and zig (once)" >&2
    "$root/tools/python/make_venv.sh" "$root/target/venv-build" maturin==1.16.0 ziglang==0.17.1 >/dev/null
  fi
fi
case "$target" in
  x86_64-unknown-linux-gnu) pattern="manylinux_2_28_x86_64"; extra=(--zig --compatibility manylinux_2_28) ;;
  x86_64-pc-windows-msvc) pattern="win_amd64"; extra=() ;;
  x86_64-pc-windows-gnu) pattern="win_amd64"; extra=(--zig) ;;
  aarch64-apple-darwin) pattern="macosx_*_arm64"; extra=(--zig) ;;
  x86_64-apple-darwin) pattern="macosx_*_x86_64"; extra=(--zig) ;;
  *) echo "build_wheel.sh: unknown target $target (x86_64-unknown-linux-gnu, x86_64-pc-windows-msvc, x86_64-pc-windows-gnu, aarch64-apple-darwin, x86_64-apple-darwin)" >&2; exit 2 ;;
esac
# (Without rustup, a Rust installed otherwise, cargo itself says what it lacks.)
if command -v rustup >/dev/null 2>&1 && ! rustup target list --installed 2>/dev/null | grep -qx "$target"; then
  if ! timeout 120 rustup target add "$target" >/dev/null 2>&1; then
    echo "build_wheel.sh: the Rust standard library for $target is not installed and cannot be here (rustup target add $target failed): no wheel for it" >&2
    exit 3
  fi
fi
mkdir -p "$out"
out="$(cd "$out" && pwd)"
bin="$(dirname "$py")"
cd "$root/python"
# maturin finds zig on PATH (the venv's bin holds `python -m ziglang`'s wrapper).
log="$(mktemp)"
if ! PATH="$bin:$PATH" CARGO_TARGET_DIR="$root/target/wheel-build" \
  "$py" -m maturin build --release --target "$target" "${extra[@]}" -i "$py" --out "$out" --quiet >"$log" 2>&1; then
  # A cross build that needs what this machine cannot fetch (the MSVC runtime for Windows,
  # a macOS SDK) says so in one line.
  reason="$(grep -E '^error' "$log" | head -n 1)"
  [ -n "$reason" ] || reason="$(grep -E 'Caused by' "$log" | tail -n 1 | sed 's/^ *//')"
  echo "build_wheel.sh: no wheel for $target here: ${reason:0:240}" >&2
  rm -f "$log"
  exit 3
fi
rm -f "$log"
# shellcheck disable=SC2086
ls -t "$out"/gasvdb-*-cp311-abi3-$pattern.whl | head -n 1
