#!/usr/bin/env bash
# Data-parallel MYOLOv4 finetuning, one task per GPU (NCCL), launched by srun:
#   export TRAIN=/scratch/det/train VAL=/scratch/det/test INIT=/scratch/runs/encoder.pt RUN=/scratch/runs/myolov4
#   sbatch --nodes=1 scripts/slurm/finetune.sbatch [more finetune flags, e.g. --epochs 26 --size 416]
# Each task reads SLURM_PROCID / SLURM_NTASKS / SLURM_LOCALID and takes the first node of
# SLURM_JOB_NODELIST as the rendezvous host (MASTER_ADDR overrides it; MASTER_PORT defaults to
# 29500 + the job id's last three digits). --batch is the global batch (each rank takes
# batch / ranks) and must divide by the number of tasks; --nominal-batch (64) stays the images
# per optimiser step. RUN must be on a filesystem every node sees: rank 0 writes it, and on
# --resume (requeue) every rank reads its checkpoint. The log (timclr-finetune-<job>.out) gets a
# progress line every --log-every seconds (30).
#SBATCH --job-name=timclr-finetune
#SBATCH --nodes=1
#SBATCH --ntasks-per-node=4
#SBATCH --gpus-per-task=1
#SBATCH --cpus-per-task=8
#SBATCH --mem=64G
#SBATCH --time=24:00:00
#SBATCH --requeue
#SBATCH --output=timclr-finetune-%j.out
set -euo pipefail
: "${TRAIN:?set TRAIN to the training detection shards}" "${RUN:?set RUN to the run directory}"
export MASTER_PORT=${MASTER_PORT:-$((29500 + ${SLURM_JOB_ID:-0} % 1000))}
args=(--data "$TRAIN" --out "$RUN" --device "${DEVICE:-cuda}" --data-threads "${SLURM_CPUS_PER_TASK:-4}")
[ -n "${VAL:-}" ] && args+=(--val "$VAL")
if [ -f "$RUN/checkpoint.pt" ]; then
  args+=(--resume)  # a requeued job continues where it stopped
elif [ -n "${INIT:-}" ]; then
  args+=(--init "$INIT")
fi
srun --kill-on-bad-exit=1 "${TIMCLR:-timclr}" finetune "${args[@]}" "$@"
