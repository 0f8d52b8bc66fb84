#!/usr/bin/env bash
# `cmake --install` of the build tree, then a separate project finds it with find_package(timclr).
set -euo pipefail
: "${TIMCLR_BUILD_DIR:?}" "${TIMCLR_SOURCE_DIR:?}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$TIMCLR_BUILD_DIR" --prefix "$work/prefix" >/dev/null
test -x "$work/prefix/bin/timclr"
test -f "$work/prefix/include/libdata/ntu/sample_id.hpp"
test -f "$work/prefix/lib/cmake/timclr/timclrConfig.cmake" || test -f "$work/prefix/lib/x86_64-linux-gnu/cmake/timclr/timclrConfig.cmake"
cmake -S "$TIMCLR_SOURCE_DIR/tests/scripts/consumer" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/build" >/dev/null
out=$("$work/build/consumer")
echo "$out"
[ "$out" = "timclr 0.1.0 S001C002 960.0 540.0" ]

# The detector in a robot's program (a build with liblearn: the sanitizer suite's data build has
# neither timclr-learn nor timclr::deploy): tests/consumer (find_package(timclr COMPONENTS deploy))
# built against the installed tree; its camera loop on frames gives the boxes `timclr detect`
# gives on the same images, with the OpenCV DNN backend on an ONNX export and with libtorch on
# the .pt.
if [ ! -x "$work/prefix/bin/timclr-learn" ]; then
  echo "(no timclr-learn in this build: the deploy consumer is left to the full build's run of this test)"
  exit 0
fi
cmake -S "$TIMCLR_SOURCE_DIR/tests/consumer" -B "$work/deploy-build" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/deploy-build" >/dev/null
timclr="$work/prefix/bin/timclr"
"$timclr" bench detector --size 64 --width 0.125 --batch 1 --iterations 1 --warmup 0 \
  --save-weights "$work/det.pt" >/dev/null
/usr/bin/python3 "$TIMCLR_SOURCE_DIR/scripts/export-onnx" "$work/det.pt" --out "$work/det.onnx" >/dev/null
mkdir -p "$work/frames/rgb" "$work/frames/depth"
/usr/bin/python3 - "$work/frames" <<'PY'
import sys, cv2, numpy as np
rng = np.random.default_rng(7)
for k in range(3):
    rgb = rng.integers(0, 256, (48 + 8 * k, 80, 3), dtype=np.uint8)
    depth = rng.integers(0, 8000, rgb.shape[:2], dtype=np.uint16)
    cv2.imwrite(f"{sys.argv[1]}/rgb/f{k}.png", rgb)
    cv2.imwrite(f"{sys.argv[1]}/depth/f{k}.png", depth)
PY
for model in det.onnx det.pt; do
  loop=$("$work/deploy-build/rgbd_loop" --model "$work/$model" --rgb "$work/frames/rgb" \
    --depth "$work/frames/depth" --score 0.05 --print)
  echo "$loop" | tail -1
  "$timclr" detect --model "$work/$model" --rgb "$work/frames/rgb" --depth "$work/frames/depth" --score 0.05 \
    --json "$work/$model.json" >/dev/null
  /usr/bin/python3 - "$work/$model.json" <<PY
import json, sys
loop = """$loop""".splitlines()
frames, at = [], -1
for line in loop:
    if line.startswith("frame "):
        frames.append([])
    elif line.startswith("  "):
        name, score, *box = line.split()
        frames[-1].append((float(score), [float(v) for v in box]))
assert len(frames) == 3, loop
detect = json.load(open(sys.argv[1]))
for k, found in enumerate(frames):
    mine = sorted((d["score"], d["bbox"]) for d in detect if d["image_id"] == k + 1)
    assert len(mine) == len(found), (k, len(mine), len(found))
    left = [(s, [b[0], b[1], b[0] + b[2], b[1] + b[3]]) for s, b in mine]
    for s1, b1 in found:  # printed to 4 decimals in score, 2 in pixels
        hit = next((i for i, (s2, b2) in enumerate(left)
                    if abs(s1 - s2) < 1e-4 and max(abs(a - b) for a, b in zip(b1, b2)) < 0.006), None)
        assert hit is not None, (k, s1, b1)
        left.pop(hit)
print("$model: rgbd_loop and timclr detect agree on", sum(map(len, frames)), "detections in 3 frames")
PY
done
