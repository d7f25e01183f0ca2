#!/usr/bin/env bash
# Builds the Blender extension zip, with the gasvdb Python package (one abi3 wheel, built by
# tools/python/build_wheel.sh) bundled: nothing else to install. Installable offline:
#   tools/blender/build_extension.sh [OUT.zip]     (default target/gasvdb-extension.zip)
# then in Blender: Edit › Preferences › Get Extensions › Install from Disk, or
#   bpy.ops.extensions.package_install_files(filepath=ZIP, repo='user_default', enable_on_install=True)
# The extension is staged in target/extension/gasvdb first (Blender's validator checks it:
#   python .../bl_pkg/cli/blender_ext.py validate target/extension/gasvdb). Prints the zip.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
src="$root/tools/blender/extension/gasvdb"
out="${1:-$root/target/gasvdb-extension.zip}"
mkdir -p "$(dirname "$out")"
out="$(cd "$(dirname "$out")" && pwd)/$(basename "$out")"
wheel="$("$root/tools/python/build_wheel.sh" "$root/target/wheels")"
want="$(sed -n 's|^wheels = \["\./wheels/\(.*\)"\]$|\1|p' "$src/blender_manifest.toml")"
if [ "$(basename "$wheel")" != "$want" ]; then
  echo "build_extension.sh: built $(basename "$wheel"), but the manifest names $want" >&2
  exit 1
fi
stage="$root/target/extension/gasvdb"
rm -rf "$stage"
mkdir -p "$stage/wheels"
cp "$src"/*.py "$src"/blender_manifest.toml "$stage/"
cp "$wheel" "$stage/wheels/"
rm -f "$out"
python3 - "$stage" "$out" <<'PY'
import os, sys, zipfile
stage, out = sys.argv[1:3]
with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
    for d, _, files in sorted(os.walk(stage)):
        for name in sorted(files):
            path = os.path.join(d, name)
            z.write(path, os.path.relpath(path, stage))
PY
echo "$out"
