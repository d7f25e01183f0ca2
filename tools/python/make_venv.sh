#!/usr/bin/env bash
# Makes a Python venv without root or apt, and installs packages into it:
#   tools/python/make_venv.sh DIR [PACKAGE_OR_WHEEL ...]
# The Python is $GASVDB_PYTHON, else the first of python3.13, python3.12, python3.11, python3
# on PATH that is 3.11 or later (the gasvdb wheel is abi3 for CPython >= 3.11). Debian's Python
# makes venvs with pip only when its python3-venv package is installed (ensurepip); without it
# the venv is made without pip and pip is installed into it from its wheel on PyPI (the pip
# wheel runs itself: `python pip.whl/pip install pip.whl`). An existing venv at DIR is reused.
# GASVDB_VENV_WITHOUT_ENSUREPIP=1 takes that second way even where ensurepip works (the tests
# use it). Prints DIR/bin/python.
set -euo pipefail
dir="${1:?usage: make_venv.sh DIR [PACKAGE_OR_WHEEL ...]}"
shift
say() { echo "make_venv.sh: $*" >&2; }
if [ ! -x "$dir/bin/python" ]; then
  py="${GASVDB_PYTHON:-}"
  if [ -z "$py" ]; then
    for c in python3.13 python3.12 python3.11 python3; do
      if command -v "$c" >/dev/null 2>&1 && "$c" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
        py="$c"
        break
      fi
    done
  fi
  if [ -z "$py" ]; then
    say "no Python 3.11 or later on PATH (set GASVDB_PYTHON to one)"
    exit 2
  fi
  if ! "$py" -c 'import venv' 2>/dev/null; then
    say "$py has no venv module"
    exit 2
  fi
  mkdir -p "$(dirname "$dir")"
  made=0
  if [ "${GASVDB_VENV_WITHOUT_ENSUREPIP:-0}" != 1 ] && "$py" -c 'import ensurepip' 2>/dev/null; then
    "$py" -m venv "$dir" && made=1
  fi
  if [ "$made" = 0 ]; then
    rm -rf "$dir"
    "$py" -m venv --without-pip "$dir"
    say "no ensurepip in $py: installing pip into $dir from its wheel on PyPI"
    wheel_dir="$(mktemp -d)"
    trap 'rm -rf "$wheel_dir"' EXIT
    "$dir/bin/python" - "$wheel_dir" <<'PY'
import json, os, sys, urllib.parse, urllib.request
out = sys.argv[1]
api = "https://pypi.org/pypi/pip/json"
index = json.load(urllib.request.urlopen(api, timeout=60))
wheel = next(u for u in index["urls"] if u["packagetype"] == "bdist_wheel")
path = os.path.join(out, wheel["filename"])
# A mirror in front of PyPI may give the file's address relative to the API's.
url = urllib.parse.urljoin(api, wheel["url"])
with urllib.request.urlopen(url, timeout=120) as r, open(path, "wb") as f:
    f.write(r.read())
PY
    pip_wheel="$(ls "$wheel_dir"/pip-*.whl)"
    "$dir/bin/python" "$pip_wheel/pip" install --quiet --no-index "$pip_wheel"
  fi
fi
if [ "$#" -gt 0 ]; then
  "$dir/bin/python" -m pip install --quiet --disable-pip-version-check "$@"
fi
echo "$dir/bin/python"
