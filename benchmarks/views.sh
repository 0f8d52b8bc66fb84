#!/usr/bin/env bash
# Augmented RGB-D views/s per core at 224x224: in memory, and out of pair caches built from
# synthetic NTU at deflate levels 1 (the default) and 0, so HDF5 reads and decompression are
# included; plus torchvision's MoCo v3 recipe (RGB only) when python3-torchvision is installed.
set -euo pipefail
build=${TIMCLR_BUILD_DIR:-build}
timclr="$build/tools/timclr"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
"$timclr" synth ntu --out "$work/ntu" --samples 12 --frames 120 --size 640x360 >/dev/null 2>&1
for level in 1 0; do
  "$timclr" pairs build --root "$work/ntu" --out "$work/cache$level" --pairs-per-video 8 --size 256 \
    --deflate "$level" >/dev/null 2>&1
  echo "-- cache at deflate level $level: $(du -b "$work/cache$level" | cut -f1) bytes for 96 pairs"
  "$build/benchmarks/bench_views" --pairs 1000 --cache "$work/cache$level" | { [ "$level" = 1 ] && cat || grep '^cache'; }
done
if /usr/bin/python3 -c 'import torchvision' 2>/dev/null; then
  echo "-- torchvision MoCo v3 recipe (RGB only, PIL), same size"
  /usr/bin/python3 "$(dirname "$0")/views_torchvision.py" 1000
else
  echo "-- torchvision comparison skipped (apt-get install python3-torchvision)"
fi
