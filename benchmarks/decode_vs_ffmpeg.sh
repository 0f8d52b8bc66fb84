#!/bin/sh
# Sequential decode of a 1920x1080 video: timclr's VideoReader (bench_decode) against the ffmpeg CLI, best of 3.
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

# Best wall-clock seconds of 3 runs of a command.
best_of_3() {
  best=
  for _ in 1 2 3; do
    start=$(date +%s.%N)
    "$@" >/dev/null 2>&1
    end=$(date +%s.%N)
    best=$(echo "$start $end ${best:-1e9}" | awk '{t = $2 - $1; print (t < $3) ? t : $3}')
  done
  echo "$best"
}

for video in "$@"; do
  frames=$("$bench" "$video" --threads 1 | awk '/^frames/ {print $2}')
  lib=$(best_of_3 "$bench" "$video" --threads 1)
  null=$(best_of_3 ffmpeg -v error -nostdin -threads 1 -i "$video" -map 0:v:0 -f null -)
  rgb=$(best_of_3 ffmpeg -v error -nostdin -threads 1 -filter_threads 1 -i "$video" -map 0:v:0 -pix_fmt rgb24 -f null -)
  echo "$video: $frames frames"
  echo "$lib $null $rgb" | awk '{printf "  library      %.3f s (%.1f fps)\n  ffmpeg null  %.3f s\n  ffmpeg rgb24 %.3f s\n  ratio library/ffmpeg-null  %.2f\n  ratio library/ffmpeg-rgb24 %.2f\n", $1, '"$frames"' / $1, $2, $3, $1 / $2, $1 / $3}'
done
