#!/bin/sh
# Sequential decode of a 1920x1080 video: timclr's VideoReader (bench_decode) against the ffmpeg CLI, best of 3
# interleaved rounds (BENCH_RUNS to change), wall-clock and CPU seconds.
#
#   usage: benchmarks/decode_vs_ffmpeg.sh [VIDEO...]      (env BENCH_DECODE = path of the bench_decode binary)
#
# Without VIDEO it generates two 300-frame 1920x1080 clips from ffmpeg's testsrc2 (libx264 in MP4, mpeg4 in AVI).
# What each side does:
#   library      demux + decode (1 libavcodec thread) + sws_scale yuv420p -> RGB24 into a cv::Mat, per frame
#   ffmpeg null  demux + decode (-threads 1), frames handed to the null muxer as they are (yuv420p, no conversion)
#   ffmpeg rgb24 the same plus the filter graph's yuv420p -> rgb24 conversion (-filter_threads 1): like the library
# The goal is library / ffmpeg-null <= 1.1; library / ffmpeg-rgb24 is the like-for-like ratio.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
bench=${BENCH_DECODE:-}
if [ -z "$bench" ]; then
  for candidate in "$here"/../build*/benchmarks/bench_decode; do
    [ -x "$candidate" ] && bench=$candidate && break
  done
fi
[ -x "${bench:-}" ] || { echo "decode_vs_ffmpeg: set BENCH_DECODE to the bench_decode binary" >&2; exit 2; }

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [ "$#" -eq 0 ]; then
  ffmpeg -v error -f lavfi -i testsrc2=size=1920x1080:rate=30 -frames:v 300 -c:v libx264 -preset fast \
    "$work/hd_h264.mp4"
  ffmpeg -v error -f lavfi -i testsrc2=size=1920x1080:rate=30 -frames:v 300 -c:v mpeg4 -q:v 3 "$work/hd_mpeg4.avi"
  set -- "$work/hd_h264.mp4" "$work/hd_mpeg4.avi"
fi

# One run of a command: "wall cpu" seconds (cpu = user + system, less disturbed by a busy machine than wall).
timed() {
  /usr/bin/time -f "%e %U %S" -o "$work/time" "$@" >/dev/null 2>&1
  awk '{printf "%s %.3f\n", $1, $2 + $3}' "$work/time"
}

runs=${BENCH_RUNS:-3}
for video in "$@"; do
  frames=$("$bench" "$video" --threads 1 | awk '/^frames/ {print $2}')
  : >"$work/results"
  # Interleaved rounds, so that a burst of load elsewhere hits every side alike; the best of each side is kept.
  for _ in $(seq "$runs"); do
    echo "lib $(timed "$bench" "$video" --threads 1)" >>"$work/results"
    echo "null $(timed ffmpeg -v error -nostdin -threads 1 -i "$video" -map 0:v:0 -f null -)" >>"$work/results"
    echo "rgb $(timed ffmpeg -v error -nostdin -threads 1 -filter_threads 1 -i "$video" -map 0:v:0 -pix_fmt rgb24 \
      -f null -)" >>"$work/results"
  done
  echo "$video: $frames frames, best of $runs (wall s / cpu s)"
  awk -v frames="$frames" '
    { if (!($1 in wall) || $2 < wall[$1]) wall[$1] = $2; if (!($1 in cpu) || $3 < cpu[$1]) cpu[$1] = $3 }
    END {
      printf "  library      %.3f / %.3f (%.1f fps wall)\n", wall["lib"], cpu["lib"], frames / wall["lib"]
      printf "  ffmpeg null  %.3f / %.3f\n", wall["null"], cpu["null"]
      printf "  ffmpeg rgb24 %.3f / %.3f\n", wall["rgb"], cpu["rgb"]
      printf "  ratio library/ffmpeg-null  %.2f wall, %.2f cpu\n", wall["lib"] / wall["null"], cpu["lib"] / cpu["null"]
      printf "  ratio library/ffmpeg-rgb24 %.2f wall, %.2f cpu\n", wall["lib"] / wall["rgb"], cpu["lib"] / cpu["rgb"]
    }' "$work/results"
done
