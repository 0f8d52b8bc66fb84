#!/usr/bin/env bash
# Learner threads on a busy machine: `timclr bench detector` (MYOLOv4 forward + decode + NMS,
# batch 1) quiet and with CPU hogs beside it, at 1 / 2 / the default threads, under libgomp's own
# wait policy (TIMCLR_OMP_WAIT=default: workers spin ~300 000 iterations before they sleep, the
# state before issue 41) and under the passive policy timclr now sets (tools/omp_wait.hpp).
#   benchmarks/threads_under_load.sh [SIZE=416] [HOGS="0 1"] [ITERATIONS=15] [ROUNDS=2]
# A hog is one CPU-bound shell loop at the same priority. Each cell is the median p50 latency
# over the rounds, arms interleaved within a round; the last columns are the slowdown against
# the quiet machine at the same policy and threads.
set -euo pipefail
size=${1:-416} hogs=${2:-"0 1"} iterations=${3:-15} rounds=${4:-2}
timclr=${TIMCLR:-build/tools/timclr}
work=$(mktemp -d)
pids=()
stop_hogs() {
  for p in "${pids[@]:-}"; do [ -n "$p" ] && kill "$p" 2>/dev/null || true; done
  pids=()
}
trap 'stop_hogs; rm -rf "$work"' EXIT
start_hogs() {
  for ((k = 0; k < $1; ++k)); do
    sh -c 'while :; do :; done' &
    pids+=($!)
  done
  sleep 1  # let the hogs take their cores
}
p50() {  # POLICY THREADS -> p50 ms
  local policy=$1 threads=$2 env=()
  [ "$policy" = libgomp ] && env=(TIMCLR_OMP_WAIT=default)
  env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT -u TIMCLR_OMP_WAIT_SET "${env[@]}" "$timclr" bench detector \
    --size "$size" --batch 1 --iterations "$iterations" --warmup 3 --threads "$threads" 2>/dev/null |
    sed -n 's/.*latency p50 \([0-9.]*\) ms.*/\1/p'
}
median() { sort -g | awk '{v[NR]=$1} END {print (NR%2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
cores=$(nproc)
echo "MYOLOv4 rgbd width 1, ${size} px, batch 1, $cores cores, $rounds rounds x $iterations passes; p50 ms"
arms=()
for policy in libgomp passive; do
  for threads in 1 2 0; do arms+=("$policy:$threads"); done
done
for hog in $hogs; do
  start_hogs "$hog"
  for ((r = 0; r < rounds; ++r)); do
    for arm in "${arms[@]}"; do
      p50 "${arm%%:*}" "${arm##*:}" >>"$work/$hog-${arm/:/-}"
    done
  done
  stop_hogs
done
printf '%-8s %-11s' "policy" "threads"
for hog in $hogs; do printf ' %12s' "$hog hogs"; done
for hog in $hogs; do [ "$hog" = 0 ] || printf ' %12s' "x at $hog"; done
echo
for arm in "${arms[@]}"; do
  t=${arm##*:}
  [ "$t" = 0 ] && t="default($cores)"
  printf '%-8s %-11s' "${arm%%:*}" "$t"
  declare -A cell=()
  for hog in $hogs; do
    cell[$hog]=$(median <"$work/$hog-${arm/:/-}")
    printf ' %12s' "${cell[$hog]}"
  done
  for hog in $hogs; do
    [ "$hog" = 0 ] || printf ' %12s' "$(awk -v a="${cell[$hog]}" -v b="${cell[0]:-${cell[$hog]}}" 'BEGIN{printf "%.2f", a/b}')"
  done
  echo
  unset cell
done
