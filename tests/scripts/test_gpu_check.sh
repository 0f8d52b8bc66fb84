#!/usr/bin/env bash
# scripts/gpu-check on the CPU (GPU_CHECK_DEVICE=cpu, this build as it is, small sizes): the
# script a GPU machine runs once when one is lent must itself work, and print every line a GPU
# user asks for (item 5 of issue 38): the reference backbone, TimCLR and finetune runs at fp32
# and at the default precision, bench detector at batch 1 and 8, and the two GPU-only lines
# saying there is no CUDA device.
set -euo pipefail
: "${TIMCLR_SOURCE_DIR:?}" "${TIMCLR_BUILD_DIR:?}"
if [ ! -x "$TIMCLR_BUILD_DIR/tools/timclr-learn" ]; then
  echo "skipped: this build has no learner commands"
  exit 0
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$TIMCLR_SOURCE_DIR"
GPU_CHECK_DEVICE=cpu GPU_CHECK_PREBUILT=1 GPU_CHECK_SMALL=1 GPU_CHECK_STEPS=3 GPU_CHECK_PRETRAIN="64 8" \
  GPU_CHECK_FINETUNE="96 4" GPU_CHECK_WORK="$work/scratch" scripts/gpu-check "$TIMCLR_BUILD_DIR" >"$work/out" 2>&1 ||
  { cat "$work/out"; exit 1; }
cat "$work/out"
fail() { echo "test_gpu_check: $*"; exit 1; }
! grep -q "FAILED" "$work/out" || fail "a step failed"
grep -q "^gpu-check: reference backbone on cpu .*: ok$" "$work/out" || fail "no reference backbone line"
[ "$(grep -c '^gpu-check: timclr 3 steps, 64 px, batch 8, precision fp32: [0-9.]* pairs/s' "$work/out")" = 2 ] ||
  fail "not two TimCLR lines (fp32 and the default, fp32 on a CPU)"
[ "$(grep -c '^gpu-check: finetune 3 steps, 96 px, batch 4, precision fp32: [0-9.]* images/s' "$work/out")" = 2 ] ||
  fail "not two finetune lines"
grep -q "0 steps skipped" "$work/out" || fail "no count of skipped steps"
for precision in fp32 auto; do
  [ "$(grep -c "^gpu-check: bench detector cpu 96 px --precision $precision: .*batch [18]" "$work/out")" -ge 2 ] ||
    fail "no bench detector lines at --precision $precision"
done
grep -q "^gpu-check: pretrain step beside PyTorch: no CUDA device" "$work/out" || fail "no PyTorch-step line"
grep -q "^gpu-check: 2-rank NCCL smoke test: no CUDA device" "$work/out" || fail "no NCCL line"
echo "test_gpu_check: ok"
