#!/usr/bin/env bash
# Joins the worker caches of pairs-array.sbatch into OUT/cache (after every array task succeeded):
#   sbatch --dependency=afterok:$jid --export=ALL,WORKERS=16 scripts/slurm/pairs-merge.sbatch
# Environment: OUT and WORKERS (required), TIMCLR (the binary). The merged cache hard-links the
# workers' shards, so OUT/worker-* and OUT/cache must be on one filesystem.
#SBATCH --job-name=timclr-pairs-merge
#SBATCH --cpus-per-task=2
#SBATCH --mem=4G
#SBATCH --time=01:00:00
#SBATCH --output=timclr-pairs-merge-%j.out
set -euo pipefail
: "${OUT:?set OUT to the output folder of pairs-array.sbatch}" "${WORKERS:?set WORKERS to the array size}"
caches=()
for ((i = 0; i < WORKERS; i++)); do caches+=("$OUT/worker-$i"); done  # in worker order, not glob order
"${TIMCLR:-timclr}" pairs merge "${caches[@]}" --out "$OUT/cache"
exec "${TIMCLR:-timclr}" shards verify "$OUT/cache"
