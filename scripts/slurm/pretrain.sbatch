#!/usr/bin/env bash
# Data-parallel TimCLR pretraining, one task per GPU across nodes (NCCL), launched by srun:
#   export CACHE=/scratch/timclr-cache/cache RUN=/scratch/runs/timclr-r18
#   sbatch --nodes=2 scripts/slurm/pretrain.sbatch [more pretrain flags]
# Each task reads SLURM_PROCID / SLURM_NTASKS / SLURM_LOCALID and takes the first node of
# SLURM_JOB_NODELIST as the rendezvous host (MASTER_ADDR overrides it; MASTER_PORT defaults to
# 29500 + the job id's last three digits, so jobs sharing a node do not collide). --batch is the
# global batch (each rank takes batch / ranks). RUN must be on a filesystem every node sees:
# rank 0 writes it, and on --resume (requeue) every rank reads its checkpoint.
#SBATCH --job-name=timclr-pretrain
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=4
#SBATCH --gpus-per-task=1
#SBATCH --cpus-per-task=8
#SBATCH --mem=64G
#SBATCH --time=48:00:00
#SBATCH --requeue
#SBATCH --output=timclr-pretrain-%j.out
set -euo pipefail
: "${CACHE:?set CACHE to a pair cache}" "${RUN:?set RUN to the run directory}"
export MASTER_PORT=${MASTER_PORT:-$((29500 + ${SLURM_JOB_ID:-0} % 1000))}
resume=()
[ -f "$RUN/checkpoint.pt" ] && resume=(--resume)  # a requeued job continues where it stopped
srun --kill-on-bad-exit=1 "${TIMCLR:-timclr}" pretrain --shards "$CACHE" --out "$RUN" --device cuda \
  --data-threads "${SLURM_CPUS_PER_TASK:-4}" "${resume[@]}" "$@"
