#!/bin/sh
# A sample that breaks after indexing (its depth frames deleted, its video overwritten) is recorded
# in the manifest's defect report and skipped: the build still succeeds and verifies. The broken
# video is the first sample's, the one the frame size would be probed from.
set -eu
T=${TIMCLR:-timclr}
tmp=$(mktemp -d /tmp/timclr-defects-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$T" synth ntu --out "$tmp/ntu" --samples 4 --frames 60 --size 320x180 >/dev/null 2>&1
"$T" ntu index --root "$tmp/ntu" --out "$tmp/catalog.json" >/dev/null 2>&1
depth=$(ls -d "$tmp"/ntu/nturgb+d_depth_masked/* | tail -1)
rm -f "$depth"/*.png
video=$(ls "$tmp"/ntu/nturgb+d_rgb/*.avi | head -1)
head -c 4096 /dev/urandom > "$video"

out=$("$T" pairs build --root "$tmp/ntu" --catalog "$tmp/catalog.json" --out "$tmp/cache" --size 64 \
  --delta-t 20 --pairs-per-video 2 --threads 2 2>&1) || fail "the build failed on defective samples: $out"
echo "$out" | grep -q "4 pairs of 8 planned" || fail "expected 4 of 8 pairs: $out"
python3 - "$tmp/cache/manifest.json" "$(basename "$depth")" "$(basename "$video" _rgb.avi)" <<'PY' || fail "defect report"
import json, sys
m = json.load(open(sys.argv[1]))
load = {d["sample"]: d for d in m["defects"] if d["stage"] == "load"}
assert set(load) == {sys.argv[2], sys.argv[3]}, load
assert all(d["pairs_lost"] == 2 and d["reason"] for d in load.values()), load
PY
"$T" shards verify "$tmp/cache" >/dev/null || fail "verify rejects a cache with defects"
"$T" shards inspect "$tmp/cache" | grep -q "2 at load" || fail "inspect does not show the defects"
echo ok
