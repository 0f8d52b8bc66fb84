#!/bin/sh
# One run, all figures: pairs/s of `timclr pairs build` on 1 and 2 threads for 1920x1080 synthetic
# NTU videos (4 pairs/video, delta_t 50, height 256), the ffmpeg full-decode floor over the same
# videos, the Python baseline, peak RSS, shard bytes per pair and the deflate-level table.
# usage: benchmarks/pairs_vs_python.sh BUILD_DIR [SAMPLES=16] [FRAMES=120]
set -eu
build=${1:?usage: pairs_vs_python.sh BUILD_DIR [SAMPLES] [FRAMES]}
samples=${2:-16}
frames=${3:-120}
here=$(cd "$(dirname "$0")" && pwd)
T="$build/tools/timclr"
work=$(mktemp -d /tmp/timclr-bench-pairs-XXXXXX)
trap 'rm -rf "$work"' EXIT
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"

"$T" synth ntu --out "$work/ntu" --samples "$samples" --frames "$frames" --size 1920x1080 >/dev/null 2>&1
"$T" ntu index --root "$work/ntu" --out "$work/catalog.json" >/dev/null 2>&1
pairs=$((samples * 4))

# ffmpeg decode floor: every frame of every video, one thread.
start=$(date +%s.%N)
for v in "$work"/ntu/nturgb+d_rgb/*.avi; do ffmpeg -v error -threads 1 -i "$v" -f null - ; done
floor=$(echo "$(date +%s.%N) - $start" | bc)
echo "ffmpeg -threads 1 full decode of $samples videos: ${floor} s = $(echo "scale=2; $pairs / $floor" | bc) pairs/s floor"

for threads in 1 2; do
  /usr/bin/time -v -o "$work/time$threads" "$T" pairs build --root "$work/ntu" --catalog "$work/catalog.json" \
    --out "$work/cache$threads" --pairs-per-video 4 --delta-t 50 --size 256 --threads "$threads" 2>&1 | grep -v '^ntu index'
  wall=$(grep 'Elapsed (wall' "$work/time$threads" | awk '{print $NF}')
  rss=$(grep 'Maximum resident' "$work/time$threads" | awk '{print $NF}')
  cpu=$(grep 'Percent of CPU' "$work/time$threads" | awk '{print $NF}')
  # CPU share shows whether other load kept the threads from running (2 threads should get ~200%).
  echo "threads $threads: wall $wall, CPU $cpu, peak RSS $((rss / 1024)) MiB"
done
cmp_digests=$(python3 -c 'import json,sys; a,b=(json.load(open(p))["shards"] for p in sys.argv[1:]); print(all(x["xxh128"]==y["xxh128"] for x,y in zip(a,b)))' \
  "$work/cache1/manifest.json" "$work/cache2/manifest.json")
echo "1-thread and 2-thread shards identical: $cmp_digests"
"$T" shards inspect "$work/cache1" | grep '^total'

/usr/bin/time -v -o "$work/timepy" /usr/bin/python3 "$here/pairs_python_baseline.py" "$work/catalog.json" \
  "$work/cache1" "$work/python.h5" 1
echo "python peak RSS $(($(grep 'Maximum resident' "$work/timepy" | awk '{print $NF}') / 1024)) MiB"

echo "deflate levels (shuffle + zlib) on these pairs:"
"$build/benchmarks/bench_pairs" "$work/cache1" "$pairs"
