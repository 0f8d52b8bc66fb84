#!/usr/bin/env bash
# Does each learner learn? Trains every learner for the same budget on one cache and prints
# first/last loss and `pretrain eval` retrieval (trained vs random encoder) side by side.
#   benchmarks/pretrain_learners.sh CACHE [STEPS=1000] [OUT=out/bench-learners]
# A cache with many held-out videos and few pairs each (pair top-1 is then unambiguous), e.g.
#   timclr synth ntu --samples 400 --frames 80 --size 320x180 --out ntu400
#   timclr pairs build --root ntu400 --delta-t 50 --pairs-per-video 2 --size 96 --out cache400
# Every learner trains on the natural pairs alone (frame t1 against frame t2, no augmentation):
# the temporal signal TimCLR is built on, and one that a 64 px, width-1/4 network learns from in a
# few minutes on two cores. With the augmentations of --pairs combined the same budget is too
# short at this size (the loss falls, retrieval barely moves).
set -euo pipefail
timclr=${TIMCLR:-build/tools/timclr}
cache=$1
steps=${2:-1000}
out=${3:-out/bench-learners}
common="--shards $cache --size 64 --batch 16 --width 0.25 --epochs 1000 --max-steps $steps
        --warmup-epochs 2 --holdout 0.25 --threads 2 --data-threads 1 --quiet --checkpoint-every $steps
        --optimizer adamw --lr 0.002 --wd 0.01 --pairs natural-only"
heads="--mlp-hidden 256 --proj-dim 64"
for spec in "timclr $heads" "mocov3 --modality rgb $heads" "simclr --modality rgb $heads" \
  "barlowtwins --modality rgb --mlp-hidden 512 --proj-dim 512"; do
  name=${spec%% *}
  rm -rf "$out/$name"
  start=$(date +%s.%N)
  # shellcheck disable=SC2086
  "$timclr" pretrain --learner $spec $common --out "$out/$name" | tail -1
  end=$(date +%s.%N)
  python3 - "$out/$name/metrics.jsonl" "$name" "$(echo "$end - $start" | bc)" <<'PY'
import json, sys
r = [json.loads(l) for l in open(sys.argv[1])]
k = max(1, len(r) // 10)
first = sum(x["loss"] for x in r[:k]) / k
last = sum(x["loss"] for x in r[-k:]) / k
print(f"{sys.argv[2]}: {len(r)} steps in {float(sys.argv[3]):.0f} s, mean loss first 10 % {first:.4f} -> last 10 % {last:.4f}")
PY
  "$timclr" pretrain eval "$out/$name" --out "$out/$name/eval.json"
done
