#!/usr/bin/env bash
#SBATCH --job-name=gasvdb-shards
#SBATCH --cpus-per-task=1
#SBATCH --output=gasvdb-shards.%A_%a.log
# One task of a job array baking shard K of N of one frame (or of the still): K is
# SLURM_ARRAY_TASK_ID, N the array's size (SLURM_ARRAY_TASK_COUNT), the part goes to
# OUT/parts/NAME.partK.vdb. merge.sbatch, submitted with --dependency=afterok on this
# array, joins the parts into OUT/NAME.vdb, byte for byte one bake.
#
#   sbatch --array=1-N bake-shards.sbatch PRESET OUT [RESOLUTION] [FRAME]
#
# or as environment variables PRESET, OUT, RESOLUTION, FRAME, GASVDB, GASVDB_ARGS (as in
# bake-frames.sbatch). Every task and the merge must be given the same options.
set -euo pipefail
PRESET="${1:-${PRESET:?PRESET (a preset name or file) is needed}}"
OUT="${2:-${OUT:?OUT (the output folder) is needed}}"
RESOLUTION="${3:-${RESOLUTION:-}}"
FRAME="${4:-${FRAME:-}}"
GASVDB="${GASVDB:-gasvdb}"
k="${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=1-N)}"
n="${SHARDS:-${SLURM_ARRAY_TASK_COUNT:?run as a job array (sbatch --array=1-N)}}"
name=$(basename "${PRESET%.toml}")
mkdir -p "$OUT/parts"
args=(bake "$PRESET" --shard "$k/$n" -q -o "$OUT/parts/$name.part$k.vdb")
[ -z "$RESOLUTION" ] || args+=(--resolution "$RESOLUTION")
[ -z "$FRAME" ] || args+=(--frames "$FRAME")
# shellcheck disable=SC2206
[ -z "${GASVDB_ARGS:-}" ] || args+=(${GASVDB_ARGS})
echo "shard $k/$n on $(hostname): gasvdb ${args[*]}"
exec "$GASVDB" "${args[@]}" --threads "${SLURM_CPUS_PER_TASK:-1}"
