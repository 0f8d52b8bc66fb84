#!/usr/bin/env bash
# What a `synth ntu` tree holds for TimCLR to learn from (benchmarks/synth_ntu_stats.py prints the
# measures), and what a 400-video set costs to generate. With --old BINARY (a timclr built from an
# earlier commit) the same measures and the same timing run for it too, in the same run.
#
#   benchmarks/synth_ntu_stats.sh [--timclr build/tools/timclr] [--old /path/to/old/timclr]
#                                 [--videos 48] [--frames 80] [--cost-videos 400] [--no-cost]
#
# Stats: --videos videos at 320x180, --frames frames (seed 0, 2 threads). Cost: --cost-videos videos
# at 320x180 x 110 frames, 2 threads, wall time of `synth ntu` alone. Prints markdown tables.
set -euo pipefail
cd "$(dirname "$0")/.."
timclr=build/tools/timclr
old=""
videos=48
frames=80
cost_videos=400
cost=1
while [ $# -gt 0 ]; do
  case "$1" in
    --timclr) timclr=$2; shift 2 ;;
    --old) old=$2; shift 2 ;;
    --videos) videos=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --cost-videos) cost_videos=$2; shift 2 ;;
    --no-cost) cost=0; shift ;;
    *) echo "synth_ntu_stats.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -x "$timclr" ] || { echo "synth_ntu_stats.sh: $timclr is not built (scripts/build)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
py=/usr/bin/python3

stats() {  # label binary
  "$2" synth ntu --out "$tmp/$1" --samples "$videos" --frames "$frames" --size 320x180 --seed 0 --threads 2 >/dev/null
  "$py" benchmarks/synth_ntu_stats.py "$tmp/$1" --label "$1" --json "$tmp/$1.json" >/dev/null
  rm -rf "${tmp:?}/$1"
}
stats new "$timclr"
labels=(new)
if [ -n "$old" ]; then
  stats old "$old"
  labels=(old new)
fi
"$py" - "$tmp" "${labels[@]}" <<'PY'
import json, sys
tmp, labels = sys.argv[1], sys.argv[2:]
runs = [json.load(open(f"{tmp}/{l}.json")) for l in labels]
print("| measure (%d videos, 320x180) | %s |" % (int(runs[0]["rows"]["videos"]), " | ".join(labels)))
print("|---|" + "---|" * len(labels))
for key in runs[0]["rows"]:
    cells = []
    for r in runs:
        v = r["rows"].get(key, float("nan"))
        v = v + 0.0  # no "-0.000"
        cells.append("n/a" if v != v else ("%.3f" % v if abs(v) < 100 else "%.0f" % v))
    print("| %s | %s |" % (key, " | ".join(cells)))
PY

if [ "$cost" -eq 1 ]; then
  echo
  echo "| generator | videos | frames | size | threads | wall s | videos/s |"
  echo "|---|---|---|---|---|---|---|"
  for label in "${labels[@]}"; do
    bin=$timclr
    [ "$label" = old ] && bin=$old
    start=$(date +%s.%N)
    "$bin" synth ntu --out "$tmp/cost-$label" --samples "$cost_videos" --frames 110 --size 320x180 --threads 2 >/dev/null
    end=$(date +%s.%N)
    wall=$(echo "$end - $start" | bc -l)
    printf '| %s | %d | 110 | 320x180 | 2 | %.1f | %.2f |\n' "$label" "$cost_videos" "$wall" "$(echo "$cost_videos / $wall" | bc -l)"
    rm -rf "${tmp:?}/cost-$label"
  done
fi
