#!/usr/bin/env bash
#SBATCH --job-name=gasvdb-frames
#SBATCH --cpus-per-task=1
#SBATCH --output=gasvdb-frames.%A_%a.log
# One task of a job array baking a frame range of a preset's animation: task T (from
# SLURM_ARRAY_TASK_ID, 1-based) bakes the T-th chunk of CHUNK frames of FRAMES into
# OUT/NAME.####.vdb, skipping frames already there (a resubmitted array resumes).
#
#   sbatch --array=1-M bake-frames.sbatch PRESET OUT FRAMES [CHUNK] [RESOLUTION]
#
# or the same as environment variables PRESET, OUT, FRAMES (A-B), CHUNK (default 1),
# RESOLUTION (default: the preset's), GASVDB (the binary; default `gasvdb` on PATH) and
# GASVDB_ARGS (more `gasvdb bake` options, e.g. "--up z"). tools/slurm/submit.sh computes M.
# OUT must be on a file system every node sees; each frame is written atomically, so a
# task killed mid-frame leaves no partial file.
set -euo pipefail
PRESET="${1:-${PRESET:?PRESET (a preset name or file) is needed}}"
OUT="${2:-${OUT:?OUT (the output folder) is needed}}"
FRAMES="${3:-${FRAMES:?FRAMES (A-B) is needed}}"
CHUNK="${4:-${CHUNK:-1}}"
RESOLUTION="${5:-${RESOLUTION:-}}"
GASVDB="${GASVDB:-gasvdb}"
task="${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=1-M)}"
first="${FRAMES%-*}"; last="${FRAMES#*-}"
a=$(( first + (task - 1) * CHUNK ))
b=$(( a + CHUNK - 1 )); [ "$b" -le "$last" ] || b=$last
if [ "$a" -gt "$last" ]; then
  echo "task $task: no frames left in $FRAMES (chunk $CHUNK)"
  exit 0
fi
name=$(basename "${PRESET%.toml}")
mkdir -p "$OUT"
args=(bake "$PRESET" --frames "$a-$b" --skip-existing -q -o "$OUT/$name.####.vdb")
[ -z "$RESOLUTION" ] || args+=(--resolution "$RESOLUTION")
# shellcheck disable=SC2206
[ -z "${GASVDB_ARGS:-}" ] || args+=(${GASVDB_ARGS})
echo "task $task on $(hostname): gasvdb ${args[*]}"
exec "$GASVDB" "${args[@]}" --threads "${SLURM_CPUS_PER_TASK:-1}"
