#!/bin/sh
# Reliability (issue 12) end to end: write failures at many points end in a clear error and
# status 1 (never a crash) and a rerun finishes byte-identical; a second writer fails at once
# naming the holder; `shards inspect` says a shard is missing; a bad skeleton's reason is kept.
set -eu
T=${TIMCLR:-timclr}
tmp=$(mktemp -d /tmp/timclr-reliability-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$T" synth ntu --out "$tmp/ntu" --samples 4 --frames 70 --size 320x180 >/dev/null
"$T" ntu index --root "$tmp/ntu" --out "$tmp/catalog.json" >/dev/null 2>&1
build() { "$T" pairs build --root "$tmp/ntu" --catalog "$tmp/catalog.json" --size 64 --delta-t 20 \
  --pairs-per-video 3 --shard-pairs 4 --threads 2 "$@"; }
digests() { python3 -c 'import json,sys; print(" ".join(s["xxh128"] for s in json.load(open(sys.argv[1]))["shards"]))' "$1/manifest.json"; }
build --out "$tmp/clean" >/dev/null 2>&1

# Item 2: the file size limit makes HDF5's writes fail at a different point for each limit.
failed=0
for blocks in 8 40 90 200; do
  set +e
  out=$(bash -c "trap '' XFSZ; ulimit -f $blocks; exec \"\$0\" pairs build --root '$tmp/ntu' --catalog '$tmp/catalog.json' \
    --size 64 --delta-t 20 --pairs-per-video 3 --shard-pairs 4 --threads 2 --out '$tmp/full-$blocks'" "$T" 2>&1)
  status=$?
  set -e
  [ "$status" -eq 0 ] || [ "$status" -eq 1 ] || fail "limit $blocks KiB: status $status (crash?): $out"
  if [ "$status" -eq 1 ]; then
    failed=$((failed + 1))
    echo "$out" | grep -q "timclr: error:" || fail "limit $blocks KiB: no clear error: $out"
  fi
  out=$(build --out "$tmp/full-$blocks" 2>&1) || fail "limit $blocks KiB: rerun failed: $out"
  [ "$(digests "$tmp/full-$blocks")" = "$(digests "$tmp/clean")" ] || fail "limit $blocks KiB: rerun differs from a clean build"
  "$T" shards verify "$tmp/full-$blocks" >/dev/null || fail "limit $blocks KiB: verify rejects the rerun"
done
[ "$failed" -ge 2 ] || fail "only $failed of the size limits made the build fail: the limits are too generous"

# Item 1: a second writer fails at once, naming the holder's PID and host. The first build is
# made long (256 px, 64 pairs: seconds) so that the second one starts while it runs.
big() { "$T" pairs build --root "$tmp/ntu" --catalog "$tmp/catalog.json" --size 256 --delta-t 20 \
  --pairs-per-video 16 --shard-pairs 8 --threads 1 "$@"; }
"$T" pairs build --root "$tmp/ntu" --catalog "$tmp/catalog.json" --size 256 --delta-t 20 \
  --pairs-per-video 16 --shard-pairs 8 --threads 1 --out "$tmp/busy" >/dev/null 2>&1 &
first=$!  # timclr itself (not a subshell): the PID the refusal must name
i=0
while [ ! -e "$tmp/busy/.timclr.lock" ] && [ $i -lt 500 ]; do sleep 0.01; i=$((i + 1)); done
[ -e "$tmp/busy/.timclr.lock" ] || fail "the first build took no lock"
out=$(big --out "$tmp/busy" --seed 5 --overwrite 2>&1) && fail "a second writer was accepted: $out"
echo "$out" | grep -q "held by PID $first on host $(hostname)" || fail "the refusal does not name the holder: $out"
wait $first || fail "the first build failed"
"$T" shards verify "$tmp/busy" >/dev/null || fail "the first build's cache was disturbed"
python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))["parameters"]["seed"] == 0' "$tmp/busy/manifest.json" \
  || fail "the second writer's seed reached the manifest"
[ ! -e "$tmp/busy/.timclr.lock" ] || fail "the lock file outlived the build"

# Item 9: a deleted shard is named by inspect, which exits non-zero.
cp -r "$tmp/clean" "$tmp/deleted"
rm "$tmp/deleted/shard-00001.h5"
out=$("$T" shards inspect "$tmp/deleted" 2>&1) && fail "inspect of a cache with a deleted shard exited 0"
echo "$out" | grep -q "shard-00001.h5: missing" || fail "inspect does not name the missing shard: $out"
"$T" shards inspect "$tmp/clean" >/dev/null || fail "inspect rejects a good cache"

# Item 9: an unreadable skeleton's reason and line are recorded, not only its code.
skeleton=$(find "$tmp/ntu" -name '*.skeleton' | head -n 1)
printf '2\n1\nnot-a-body-line\n' > "$skeleton"
"$T" ntu index --root "$tmp/ntu" --out "$tmp/catalog2.json" >/dev/null 2>&1
python3 - "$tmp/catalog2.json" "$(basename "$skeleton")" <<'PY' || fail "skeleton_error missing or without file and line"
import json, sys
samples = [s for s in json.load(open(sys.argv[1]))["samples"] if "unreadable-skeleton" in s["defects"]]
assert len(samples) == 1, samples
reason = samples[0].get("skeleton_error", "")
assert sys.argv[2] + ":3:" in reason, reason
PY
echo ok
