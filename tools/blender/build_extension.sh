#!/usr/bin/env bash
# Builds the Blender extension zip, with the gasvdb Python package (one abi3 wheel, built by
# tools/python/build_wheel.sh) bundled: nothing else to install. Installable offline:
#   tools/blender/build_extension.sh [OUT.zip]     (default target/gasvdb-extension.zip)
# then in Blender: Edit › Preferences › Get Extensions › Install from Disk, or
#   bpy.ops.extensions.package_install_files(filepath=ZIP, repo='user_default', enable_on_install=True)
# The extension is staged in target/extension/gasvdb first (Blender's validator checks it:
#   python .../bl_pkg/cli/blender_ext.py validate target/extension/gasvdb). Prints the zip.
# Wheels of other platforms (tools/python/build_wheel.sh target/wheels TARGET) found beside
# the Linux one are bundled, and the staged manifest's `platforms` and `wheels` list them.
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
# Every other platform's wheel of this version that tools/python/build_wheel.sh DIR TARGET
# left in target/wheels is bundled too, and the manifest's `platforms` derived from them.
version="$(basename "$wheel" | cut -d- -f2)"
wheels=("$wheel")
for w in "$root/target/wheels"/gasvdb-"$version"-cp311-abi3-*.whl; do
  [ "$w" = "$wheel" ] || [ ! -f "$w" ] || wheels+=("$w")
done
stage="$root/target/extension/gasvdb"
rm -rf "$stage"
mkdir -p "$stage/wheels"
cp "$src"/*.py "$stage/"
# The preset lists' thumbnails (gasvdb's renders, tools/blender/render_thumbnails.sh).
cp -r "$src/thumbnails" "$stage/"
cp "${wheels[@]}" "$stage/wheels/"
python3 - "$src/blender_manifest.toml" "$stage/blender_manifest.toml" "${wheels[@]}" <<'PY'
import os, re, sys
src, dst, *wheels = sys.argv[1:]
def platform(name):
    tag = name.rsplit("-", 1)[1].removesuffix(".whl")
    if tag.startswith("manylinux") and tag.endswith("x86_64"):
        return "linux-x64"
    if tag == "win_amd64":
        return "windows-x64"
    if tag.startswith("macosx") and tag.endswith("arm64"):
        return "macos-arm64"
    if tag.startswith("macosx") and tag.endswith("x86_64"):
        return "macos-x64"
    raise SystemExit(f"build_extension.sh: no Blender platform for the wheel {name}")
names = [os.path.basename(w) for w in wheels]
platforms = sorted({platform(n) for n in names})
text = open(src).read()
text = re.sub(r"^platforms = .*$", "platforms = [" + ", ".join(f'"{p}"' for p in platforms) + "]", text, flags=re.M)
text = re.sub(r"^wheels = .*$", "wheels = [" + ", ".join(f'"./wheels/{n}"' for n in names) + "]", text, flags=re.M)
open(dst, "w").write(text)
print("build_extension.sh: platforms " + ", ".join(platforms), file=sys.stderr)
PY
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
