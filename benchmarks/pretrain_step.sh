#!/usr/bin/env bash
# One TimCLR training step, C++ (bench_pretrain_step) beside the same step in PyTorch from Python
# (pretrain_step.py), same library, same sizes, same thread count.
#   benchmarks/pretrain_step.sh [SIZE=224] [BATCH=32] [THREADS=2] [STEPS=5] [DEVICE=cpu] [ROUNDS=2]
# UNIMODAL_AT=c5 in the environment times the --unimodal-at c5 layout (whole ResNet-18 backbones)
# on both sides; the default is the paper's (C1-C3 backbones at fusion c3). PRECISION=bf16|fp16
# times both under autocast (fp16 with loss scaling: GradScaler in Python, the runner's in C++).
# On a shared machine one process can run 15 % faster than the next one for reasons of its own,
# so the two run in ABBA order, ROUNDS times (C++, Python, Python, C++, ...), and the ratio is
# taken between the medians of their seconds per step.
set -euo pipefail
size=${1:-224} batch=${2:-32} threads=${3:-2} steps=${4:-5} device=${5:-cpu} rounds=${6:-2}
unimodal=${UNIMODAL_AT:-fusion}
precision=${PRECISION:-fp32}
bench=${TIMCLR_BUILD_DIR:-build}/benchmarks/bench_pretrain_step
here=$(dirname "$0")
log=$(mktemp)
trap 'rm -f "$log"' EXIT
cpp() {
  "$bench" --size "$size" --batch "$batch" --threads "$threads" --steps "$steps" --warmup 2 --device "$device" \
    --unimodal-at "$unimodal" --precision "$precision" | tee -a "$log"
}
py() {
  /usr/bin/python3 "$here/pretrain_step.py" --size "$size" --batch "$batch" --threads "$threads" --steps "$steps" \
    --warmup 2 --device "$device" --unimodal-at "$unimodal" --precision "$precision" | tee -a "$log"
}
for ((r = 0; r < rounds; r++)); do
  if ((r % 2 == 0)); then
    cpp
    py
  else
    py
    cpp
  fi
done
/usr/bin/python3 - "$log" <<'PY'
import re, statistics, sys
t = {"cpp": [], "py": []}
for line in open(sys.argv[1]):
    m = re.search(r"([\d.]+) s/step", line)
    if m:
        t["cpp" if line.startswith("bench_pretrain_step") else "py"].append(float(m.group(1)))
c, p = statistics.median(t["cpp"]), statistics.median(t["py"])
print(f"median s/step: C++ {c:.3f}, Python {p:.3f}; C++ speed / Python speed = {p / c:.2f}x "
      f"(C++ runs {', '.join(f'{x:.2f}' for x in t['cpp'])}; Python runs {', '.join(f'{x:.2f}' for x in t['py'])})")
PY
