#!/usr/bin/env bash
# Builds the Blender extension zip (manifest at the top level), installable offline:
#   tools/blender/build_extension.sh [OUT.zip]     (default target/gasvdb_import.zip)
# then in Blender: Edit › Preferences › Get Extensions › Install from Disk, or
#   bpy.ops.extensions.package_install_files(filepath=ZIP, repo='user_default', enable_on_install=True)
set -euo pipefail
cd "$(dirname "$0")/extension/gasvdb_import"
out="${1:-../../../../target/gasvdb_import.zip}"
mkdir -p "$(dirname "$out")"
out="$(cd "$(dirname "$out")" && pwd)/$(basename "$out")"
rm -f "$out"
python3 - "$out" <<'PY'
import sys, zipfile, os
with zipfile.ZipFile(sys.argv[1], "w", zipfile.ZIP_DEFLATED) as z:
    for name in sorted(os.listdir(".")):
        if name.endswith((".py", ".toml")):
            z.write(name, name)
PY
echo "$out"
