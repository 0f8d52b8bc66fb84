#!/usr/bin/env bash
# Catalog speed: `timclr ntu index` on synthetic 1920x1080 samples, fresh and incremental, and the
# projection to NTU120's 114,480 samples. Prints numbers only.
#   SAMPLES=16 FRAMES=100 THREADS=1 benchmarks/index.sh
set -euo pipefail
timclr=${TIMCLR:-build/tools/timclr}
samples=${SAMPLES:-16}
frames=${FRAMES:-100}
threads=${THREADS:-1}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$timclr" synth ntu --out "$work/ntu" --samples "$samples" --frames "$frames" --size 1920x1080 >/dev/null 2>&1
now() { date +%s.%N; }
for mode in packets decode; do
  t0=$(now)
  "$timclr" ntu index --root "$work/ntu" --out "$work/c-$mode.json" --count-by "$mode" --threads "$threads" >/dev/null 2>&1
  t1=$(now)
  "$timclr" ntu index --root "$work/ntu" --out "$work/c-$mode.json" --count-by "$mode" --threads "$threads" >/dev/null 2>&1
  t2=$(now)
  awk -v n="$samples" -v a="$t0" -v b="$t1" -v c="$t2" -v m="$mode" -v th="$threads" 'BEGIN {
    fresh = (b - a) / n; again = (c - b) / n;
    printf "index --count-by %-7s %d samples x %d threads: fresh %.1f ms/sample, incremental %.2f ms/sample; 114,480 samples: fresh %.1f h, incremental %.1f min (per %d threads)\n",
      m, n, th, 1000 * fresh, 1000 * again, fresh * 114480 / 3600, again * 114480 / 60, th }'
done
