#!/usr/bin/env bash
# Data-parallel TimCLR on this machine: 1 process beside 2 processes (scripts/launch-local, Gloo
# over loopback), 1 libtorch thread each, the same global batch and steps, run back to back.
# Prints steps/s, the all-reduce wait per step (what the backward pass did not hide) and the
# bytes each rank all-reduces per step, then the gradient bytes of the full-width (ResNet-18)
# TimCLR step, which is what a real cluster moves per step and per rank. SyncBatchNorm makes two
# blocking all-reduces per BN layer and forward pass (about 370 per TimCLR step), so the Gloo
# latency of this machine weighs on it; the --sync-bn false line shows that part.
#   benchmarks/distributed.sh [SIZE=64] [BATCH=32] [WIDTH=0.25] [STEPS=20]
set -euo pipefail
size=${1:-64} batch=${2:-32} width=${3:-0.25} steps=${4:-20}
timclr=${TIMCLR:-timclr}
src=${TIMCLR_SOURCE_DIR:-$(cd "$(dirname "$0")/.." && pwd)}
work=$(mktemp -d /tmp/timclr-bench-dist.XXXXXX)
trap 'rm -rf "$work"' EXIT
"$timclr" synth ntu --out "$work/ntu" --samples 12 --frames 80 --size 320x180 --seed 1 >/dev/null 2>&1
"$timclr" pairs build --root "$work/ntu" --out "$work/cache" --delta-t 20 --pairs-per-video 8 --size "$size" \
  >/dev/null 2>&1
common=(pretrain --quiet --shards "$work/cache" --size "$size" --width "$width" --batch "$batch" --epochs 1000
  --max-steps "$steps" --threads 1 --data-threads 1 --optimizer adamw --lr 0.001 --checkpoint-every 100000
  --mlp-hidden 512 --proj-dim 128 --verify false)
steps_per_s() {  # from metrics.jsonl, skipping the first 2 steps (warm-up)
  /usr/bin/python3 - "$1" "$batch" <<'PY'
import json, sys
recs = [json.loads(l) for l in open(sys.argv[1] + "/metrics.jsonl")][2:]
b = float(sys.argv[2])
t = sum(b / r["pairs_per_s"] for r in recs)
comm = sum(r.get("comm_wait", 0) * b / r["pairs_per_s"] for r in recs)
print(f"{len(recs) / t:.3f} steps/s, all-reduce wait {1000 * comm / len(recs):.1f} ms/step")
PY
}
echo "TimCLR, width $width, ${size}px views, global batch $batch, $steps steps, 1 thread per process"
"$timclr" "${common[@]}" --out "$work/one" | sed 's/^/  1 process:   /'
echo "  1 process:   $(steps_per_s "$work/one")"
"$src/scripts/launch-local" 2 -- "$timclr" "${common[@]}" --out "$work/two" | sed 's/^/  2 processes: /'
echo "  2 processes: $(steps_per_s "$work/two")"
"$src/scripts/launch-local" 2 -- "$timclr" "${common[@]}" --sync-bn false --out "$work/two-local-bn" |
  sed 's/^/  2 processes, --sync-bn false: /'
echo "  2 processes, --sync-bn false: $(steps_per_s "$work/two-local-bn")"
echo "full-width TimCLR (ResNet-18 trunks, MLP heads 4096/256), all-reduce volume per step:"
"$src/scripts/launch-local" 2 -- "$timclr" pretrain --quiet --shards "$work/cache" --size 32 --width 1 --batch 4 \
  --max-steps 2 --epochs 1000 --threads 1 --optimizer adamw --checkpoint-every 100000 --verify false \
  --out "$work/full" | sed 's/^/  /'
