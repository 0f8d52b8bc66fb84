#!/usr/bin/env bash
# The deploy API's backends side by side, same weights, same thread count, in one run:
# `timclr bench detector --model FILE --backend torch|torchscript|opencv` times Detector::detect_batch as a
# robot program calls it (a 640x480 RGB-D frame in: letterbox, normalisation, forward, decode,
# NMS out), beside eager PyTorch on the same network (benchmarks/detector_python.py: forward,
# decode and NMS on a tensor already letterboxed, so it does less than the API call).
#   benchmarks/deploy_backends.sh [SIZES="416 128"] [THREADS=2] [ITERATIONS=20] [ROUNDS=2]
# Random weights (their values do not change the cost) at width 1, RGB-D, batch 1; the ONNX
# graph is scripts/export-onnx's (opset 11, BN folded), the TorchScript graph
# scripts/export-torchscript's (frozen; --optimize auto picks mkldnn or none by timing). Arms run in ABBA order over the rounds;
# the summary gives each arm's median p50 / p99 over the rounds and its speed against the
# fastest arm. ONNX Runtime is not in Debian 12, so it is not an arm here (the README says where
# its figure comes from).
set -euo pipefail
sizes=${1:-"416 128"} threads=${2:-2} iterations=${3:-20} rounds=${4:-2}
timclr=${TIMCLR:-build/tools/timclr}
here=$(dirname "$0")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
log=$work/log
arm() {  # NAME SIZE COMMAND...
  local name=$1 size=$2
  shift 2
  echo "== $name at $size px" | tee -a "$log"
  "$@" | sed "s/^/[$name@$size] /" | tee -a "$log"
}
for size in $sizes; do
  "$timclr" bench detector --size "$size" --batch 1 --iterations 1 --warmup 0 --save-weights "$work/w$size.pt" \
    >/dev/null
  /usr/bin/python3 "$here/../scripts/export-onnx" "$work/w$size.pt" --out "$work/w$size.onnx" --size "$size" \
    --batch 1 >/dev/null
  /usr/bin/python3 "$here/../scripts/export-torchscript" "$work/w$size.pt" --out "$work/w$size.torchscript" \
    --size "$size" --threads "$threads" | sed "s/^/[export@$size] /" | tee -a "$log"
  torch_arm() {
    arm "torch" "$size" "$timclr" bench detector --model "$work/w$size.pt" --backend torch --batch 1 \
      --threads "$threads" --iterations "$iterations"
  }
  torchscript_arm() {
    arm "torchscript" "$size" "$timclr" bench detector --model "$work/w$size.torchscript" --backend torchscript \
      --batch 1 --threads "$threads" --iterations "$iterations"
  }
  opencv_arm() {
    arm "opencv" "$size" "$timclr" bench detector --model "$work/w$size.onnx" --backend opencv --batch 1 \
      --threads "$threads" --iterations "$iterations"
  }
  python_arm() {
    arm "eager PyTorch" "$size" /usr/bin/python3 "$here/detector_python.py" --weights "$work/w$size.pt" \
      --size "$size" --batch 1 --threads "$threads" --iterations "$iterations"
  }
  for ((r = 0; r < rounds; r++)); do
    if ((r % 2 == 0)); then
      torch_arm; torchscript_arm; opencv_arm; python_arm
    else
      python_arm; opencv_arm; torchscript_arm; torch_arm
    fi
  done
done
echo
echo "== summary (batch 1, $threads threads; median over $rounds rounds of each arm's p50 / p99 ms)"
/usr/bin/python3 - "$log" <<'PY'
import re, statistics, sys
rows = {}
for line in open(sys.argv[1]):
    m = re.match(r"\[([^@]+)@(\d+)\] batch 1: .*latency p50 ([\d.]+) ms, p99 ([\d.]+) ms", line)
    if m:
        rows.setdefault((int(m.group(2)), m.group(1)), []).append((float(m.group(3)), float(m.group(4))))
for size in sorted({s for s, _ in rows}, reverse=True):
    arms = {a: v for (s, a), v in rows.items() if s == size}
    p50 = {a: statistics.median(x for x, _ in v) for a, v in arms.items()}
    best = min(p50.values())
    for a in sorted(arms, key=p50.get):
        p99 = statistics.median(y for _, y in arms[a])
        print(f"{size} px  {a:14s} p50 {p50[a]:7.1f} ms  p99 {p99:7.1f} ms  {1000 / p50[a]:6.1f} FPS  "
              f"{best / p50[a]:.2f}x the fastest")
PY
