#!/usr/bin/env bash
# One worker of a partitioned pair-cache build per Slurm array task; pairs-merge.sbatch joins them.
#   export NTU=/data/nturgbd OUT=/scratch/timclr-cache PAIRS_ARGS="--delta-t 50 --size 256"
#   jid=$(sbatch --parsable --array=0-15 scripts/slurm/pairs-array.sbatch)
#   sbatch --dependency=afterok:$jid --export=ALL,WORKERS=16 scripts/slurm/pairs-merge.sbatch
# Environment: NTU (release root, required), OUT (output folder, required; workers write
# OUT/worker-I, the merge writes OUT/cache), CATALOG / REGISTRATION (optional files from
# `timclr ntu index` / `ntu register`; without a catalog every worker indexes the root itself),
# PAIRS_ARGS (further `pairs build` flags, the same for every worker), TIMCLR (the binary).
# A killed or pre-empted task resumes its worker cache when requeued (complete shards are kept).
#SBATCH --job-name=timclr-pairs
#SBATCH --cpus-per-task=8
#SBATCH --mem=16G
#SBATCH --time=24:00:00
#SBATCH --requeue
#SBATCH --output=timclr-pairs-%A_%a.out
set -euo pipefail
: "${NTU:?set NTU to the NTU RGB+D root}" "${OUT:?set OUT to the output folder}"
: "${SLURM_ARRAY_TASK_ID:?run as an array job (sbatch --array=0-N)}"
worker=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))
workers=${WORKERS:-${SLURM_ARRAY_TASK_COUNT:?set WORKERS or run as an array job}}
args=(pairs build --root "$NTU" --out "$OUT/worker-$worker" --worker "$worker" --workers "$workers"
  --threads "${SLURM_CPUS_PER_TASK:-0}")
[ -n "${CATALOG:-}" ] && args+=(--catalog "$CATALOG")
[ -n "${REGISTRATION:-}" ] && args+=(--registration "$REGISTRATION")
# shellcheck disable=SC2206 # PAIRS_ARGS is a list of flags
args+=(${PAIRS_ARGS:-})
exec "${TIMCLR:-timclr}" "${args[@]}"
