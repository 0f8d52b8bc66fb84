#!/usr/bin/env bash
# One TimCLR training step, C++ (bench_pretrain_step) beside the same step in PyTorch from Python
# (pretrain_step.py), same library, same sizes, same thread count, run back to back.
#   benchmarks/pretrain_step.sh [SIZE=224] [BATCH=32] [THREADS=2] [STEPS=5] [DEVICE=cpu]
set -euo pipefail
size=${1:-224} batch=${2:-32} threads=${3:-2} steps=${4:-5} device=${5:-cpu}
bench=${TIMCLR_BUILD_DIR:-build}/benchmarks/bench_pretrain_step
here=$(dirname "$0")
"$bench" --size "$size" --batch "$batch" --threads "$threads" --steps "$steps" --warmup 2 --device "$device"
/usr/bin/python3 "$here/pretrain_step.py" --size "$size" --batch "$batch" --threads "$threads" --steps "$steps" \
  --warmup 2 --device "$device"
