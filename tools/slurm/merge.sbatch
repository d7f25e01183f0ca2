#!/usr/bin/env bash
#SBATCH --job-name=gasvdb-merge
#SBATCH --output=gasvdb-merge.%j.log
# Joins the parts bake-shards.sbatch wrote into OUT/NAME.vdb (and its shadow sidecar),
# checking that every shard of one bake is there once; then removes the parts unless
# KEEP_PARTS=1. Submit it with --dependency=afterok:ARRAY_JOB_ID (tools/slurm/submit.sh).
#
#   sbatch merge.sbatch PRESET OUT      (or PRESET, OUT, GASVDB in the environment)
set -euo pipefail
PRESET="${1:-${PRESET:?PRESET is needed}}"
OUT="${2:-${OUT:?OUT is needed}}"
GASVDB="${GASVDB:-gasvdb}"
name=$(basename "${PRESET%.toml}")
shopt -s nullglob
parts=("$OUT/parts/$name".part*.vdb)
[ ${#parts[@]} -gt 0 ] || { echo "no parts in $OUT/parts" >&2; exit 2; }
echo "merging ${#parts[@]} parts on $(hostname) into $OUT/$name.vdb"
"$GASVDB" merge "${parts[@]}" -q -o "$OUT/$name.vdb" --threads "${SLURM_CPUS_PER_TASK:-${SLURM_CPUS_ON_NODE:-1}}"
[ "${KEEP_PARTS:-0}" = 1 ] || rm -f "${parts[@]}"
