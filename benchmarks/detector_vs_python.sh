#!/usr/bin/env bash
# MYOLOv4 inference and a training step: `timclr bench detector` beside the same network in plain
# PyTorch (benchmarks/detector_python.py over scripts/timclr_detector.py), same weights (the C++
# side writes them), same libtorch, same thread count, in one run.
#   benchmarks/detector_vs_python.sh [SIZES="416 128"] [BATCHES=1,8] [THREADS=2] [ITERATIONS=10] [ROUNDS=2]
# 128 px is the demo's side. Arms, each run ROUNDS times in ABBA order against Python:
#   C++ as shipped   folded BN, channels-last, freed memory kept (the timclr-learn default)
#   C++ unfolded     channels-last, BN as trained
#   C++ eager        NCHW, BN unfolded: the same work as eager PyTorch
#   C++ eager, system malloc  the eager arm under TIMCLR_MALLOC=system (the state before issue 23)
#   Python           eager PyTorch, torch.no_grad, as a user would run it
#   Python, same malloc       Python under the allocator setting timclr-learn makes itself
# then the training step (forward + stand-in loss + backward, TRAIN_BATCH=4 at the first size).
# Ratios are speed ratios (Python's p50 latency / the arm's) between medians over the rounds.
set -euo pipefail
sizes=${1:-"416 128"} batches=${2:-1,8} threads=${3:-2} iterations=${4:-10} rounds=${5:-2}
train_batch=${TRAIN_BATCH:-4}
timclr=${TIMCLR:-build/tools/timclr}
here=$(dirname "$0")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
log=$work/log
same_malloc="glibc.malloc.mmap_max=0:glibc.malloc.trim_threshold=1073741824"
arm() {  # NAME SIZE COMMAND...
  local name=$1 size=$2
  shift 2
  echo "== $name at $size px" | tee -a "$log"
  "$@" | sed "s/^/[$name@$size] /" | tee -a "$log"
}
cpp() {  # SIZE [FLAGS...]
  local size=$1
  shift
  "$timclr" bench detector --size "$size" --batch "$batches" --threads "$threads" --iterations "$iterations" "$@"
}
py() {  # SIZE [FLAGS...]
  local size=$1
  shift
  /usr/bin/python3 "$here/detector_python.py" --weights "$work/w$size.pt" --size "$size" --batch "$batches" \
    --threads "$threads" --iterations "$iterations" "$@"
}
for size in $sizes; do
  "$timclr" bench detector --size "$size" --batch 1 --iterations 1 --warmup 0 --save-weights "$work/w$size.pt" \
    >/dev/null
  for ((r = 0; r < rounds; r++)); do
    cpp_arms() {
      arm "C++ as shipped" "$size" cpp "$size"
      arm "C++ unfolded" "$size" cpp "$size" --fold-bn false
      arm "C++ eager" "$size" cpp "$size" --fold-bn false --channels-last false
      arm "C++ eager, system malloc" "$size" env TIMCLR_MALLOC=system "$timclr" bench detector --size "$size" \
        --batch "$batches" --threads "$threads" --iterations "$iterations" --fold-bn false --channels-last false
    }
    py_arms() {
      arm "Python" "$size" py "$size"
      arm "Python, same malloc" "$size" env GLIBC_TUNABLES="$same_malloc" /usr/bin/python3 "$here/detector_python.py" \
        --weights "$work/w$size.pt" --size "$size" --batch "$batches" --threads "$threads" --iterations "$iterations"
    }
    if ((r % 2 == 0)); then cpp_arms; py_arms; else py_arms; cpp_arms; fi
  done
done
first=${sizes%% *}
for ((r = 0; r < rounds; r++)); do
  c() { arm "C++ train step" "$first" "$timclr" bench detector --size "$first" --batch "$train_batch" \
    --threads "$threads" --iterations 4 --warmup 1 --train-step; }
  p() { arm "Python train step" "$first" /usr/bin/python3 "$here/detector_python.py" --weights "$work/w$first.pt" \
    --size "$first" --batch "$train_batch" --threads "$threads" --iterations 4 --warmup 1 --train-step; }
  if ((r % 2 == 0)); then c; p; else p; c; fi
done
/usr/bin/python3 - "$log" <<'PY'
import collections, re, statistics, sys
p50 = collections.defaultdict(list)
for line in open(sys.argv[1]):
    m = re.match(r"\[(.+)@(\d+)\] batch (\d+): .* p50 ([\d.]+) ms", line)
    if m:
        p50[(m.group(1), int(m.group(2)), int(m.group(3)))].append(float(m.group(4)))
med = {k: statistics.median(v) for k, v in p50.items()}
print("\nmedian p50 latency per batch (ms) and speed relative to eager PyTorch (Python p50 / arm p50):")
for (name, size, batch), v in sorted(med.items(), key=lambda kv: (-kv[0][1], kv[0][2], kv[0][0])):
    base = med.get(("Python train step" if "train" in name else "Python", size, batch))
    ratio = f"{base / v:.2f}x" if base else "-"
    runs = ", ".join(f"{x:.1f}" for x in p50[(name, size, batch)])
    print(f"  {size:4d} px batch {batch}: {name:26s} {v:8.1f} ms  {ratio:>6s}  (runs {runs})")
PY
