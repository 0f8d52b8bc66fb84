#!/bin/sh
# Reliability (issue 12) end to end: write failures at many points end in a clear error and
# status 1 (never a crash) and a rerun finishes byte-identical; a second writer fails at once
# naming the holder; `shards inspect` says a shard is missing; a bad skeleton's reason is kept;
# files whose headers or sizes claim more than any real one are refused at bounded memory.
set -eu
T=${TIMCLR:-timclr}
tmp=$(mktemp -d /tmp/timclr-reliability-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

build() { "$T" pairs build --root "$tmp/ntu" --catalog "$tmp/catalog.json" --size 64 --delta-t 20 \
  --pairs-per-video 3 --shard-pairs 4 --threads 2 "$@"; }
digests() { python3 -c 'import json,sys; print(" ".join(s["xxh128"] for s in json.load(open(sys.argv[1]))["shards"]))' "$1/manifest.json"; }
# A file size limit between two shards' sizes: the first commits and a later, larger one fails
# (item 3 below). Empty when no shard is larger than every one before it.
growing_limit() {
  python3 - "$1" <<'PY'
import json, math, os, sys
d = sys.argv[1]
sizes = [os.path.getsize(os.path.join(d, s["file"])) for s in json.load(open(os.path.join(d, "manifest.json")))["shards"]]
for j in range(1, len(sizes)):
    blocks = math.ceil(max(sizes[:j]) / 1024)
    if sizes[j] > blocks * 1024:
        print(blocks)
        break
PY
}
# The first seed whose shards grow, which the file-size-limit case needs (the sizes follow the
# generator, so the seed is searched rather than fixed).
for seed in 0 1 2 3 4 5 6 7 8 9 10 11; do
  rm -rf "$tmp/ntu" "$tmp/clean" "$tmp/catalog.json"
  "$T" synth ntu --out "$tmp/ntu" --samples 4 --frames 70 --size 320x180 --seed "$seed" >/dev/null 2>&1
  "$T" ntu index --root "$tmp/ntu" --out "$tmp/catalog.json" >/dev/null 2>&1
  build --out "$tmp/clean" >/dev/null 2>&1
  [ -n "$(growing_limit "$tmp/clean")" ] && break
done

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

# timclr ignores SIGXFSZ itself: without the caller's `trap '' XFSZ` a file size limit is still a
# write error with status 1 (not death by signal, 153), and no partial file is left.
set +e
out=$(bash -c "ulimit -f 8; exec \"\$0\" pairs build --root '$tmp/ntu' --catalog '$tmp/catalog.json' \
  --size 64 --delta-t 20 --pairs-per-video 3 --shard-pairs 4 --threads 2 --out '$tmp/no-trap'" "$T" 2>&1)
status=$?
set -e
[ "$status" -eq 1 ] || fail "file size limit without a trap: status $status (killed by SIGXFSZ?): $out"
echo "$out" | grep -q "timclr: error:" || fail "file size limit without a trap: no clear error: $out"
! ls "$tmp/no-trap" | grep -q partial || fail "file size limit without a trap left a partial file"

# Item 3 (HDF5's own writes): HDF5 writes a shard through its own file driver, not through the
# WriteEnv seam, but only ever to `shard-K.h5.partial-PID`; the final name appears through the
# seam's fsync + rename once H5Fclose succeeded, and the manifest (also through the seam) lists
# only such shards. So an HDF5 write that fails mid-build must leave: the shards committed before
# it byte-identical to a clean build's and listed with their digests, no partial file, nothing
# else. The file size limit is set between two shards' sizes, so that the first shard commits and
# a later, larger one fails inside HDF5.
limit=$(growing_limit "$tmp/clean")
[ -n "$limit" ] || fail "no seed of 0-11 gives shards that grow: no file size limit lets one commit and fail a later one"
set +e
out=$(bash -c "trap '' XFSZ; ulimit -f $limit; exec \"\$0\" pairs build --root '$tmp/ntu' --catalog '$tmp/catalog.json' \
  --size 64 --delta-t 20 --pairs-per-video 3 --shard-pairs 4 --threads 1 --out '$tmp/hdf5-fail'" "$T" 2>&1)
status=$?
set -e
[ "$status" -eq 1 ] || fail "HDF5 write failure (limit $limit KiB): status $status, expected 1: $out"
echo "$out" | grep -q "HDF5" || fail "HDF5 write failure: the error does not come from HDF5's write: $out"
python3 - "$tmp/hdf5-fail" "$tmp/clean" <<'PY' || fail "HDF5 write failure left a damaged or unlisted file"
import filecmp, json, os, sys
got, clean = sys.argv[1], sys.argv[2]
listed = {s["file"]: s for s in json.load(open(os.path.join(got, "manifest.json")))["shards"]}
ref = {s["file"]: s for s in json.load(open(os.path.join(clean, "manifest.json")))["shards"]}
assert listed, "no shard committed before the failure"
for f, s in listed.items():
    assert s["xxh128"] == ref[f]["xxh128"], f
    assert filecmp.cmp(os.path.join(got, f), os.path.join(clean, f), shallow=False), f
extra = sorted(set(os.listdir(got)) - set(listed) - {"manifest.json"})
assert not extra, extra
PY
out=$(build --out "$tmp/hdf5-fail" 2>&1) || fail "HDF5 write failure: rerun failed: $out"
[ "$(digests "$tmp/hdf5-fail")" = "$(digests "$tmp/clean")" ] || fail "HDF5 write failure: rerun differs from a clean build"
"$T" shards verify "$tmp/hdf5-fail" >/dev/null || fail "HDF5 write failure: verify rejects the rerun"
echo "HDF5 write failure at $limit KiB: committed shards intact, rerun identical"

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
# Item 4 for files' own headers and sizes: a small or sparse file that claims a huge size is
# refused naming the file, at bounded peak RSS (measured with /usr/bin/time -v when present).
forge_png() {  # path width height: valid signature and IHDR (CRC right), no pixel data
  python3 - "$@" <<'PY'
import struct, sys, zlib
def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
ihdr = struct.pack(">IIBBBBB", int(sys.argv[2]), int(sys.argv[3]), 8, 2, 0, 0, 0)
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", b"") + chunk(b"IEND", b""))
PY
}
peak_kb() {  # command...: runs it, prints "STATUS PEAK_KB" (peak 0 without /usr/bin/time)
  if [ -x /usr/bin/time ]; then
    set +e; /usr/bin/time -v -o "$tmp/time.txt" "$@" >"$tmp/out.txt" 2>&1; s=$?; set -e
    echo "$s $(sed -n 's/.*Maximum resident set size (kbytes): //p' "$tmp/time.txt")"
  else
    set +e; "$@" >"$tmp/out.txt" 2>&1; s=$?; set -e; echo "$s 0"
  fi
}
max_kb=${TIMCLR_HOSTILE_MAX_KB:-307200}  # 300 MB (a sanitizer build needs ~170): half the 600 MB claimed
check_hostile() {  # name status_and_peak expected_text
  set -- "$1" $2 "$3"
  [ "$2" -le 1 ] || fail "$1: status $2 (crash?): $(cat "$tmp/out.txt")"
  grep -q "$4" "$tmp/out.txt" || fail "$1: no message '$4': $(cat "$tmp/out.txt")"
  [ "$3" -le "$max_kb" ] || fail "$1: peak RSS $3 kB (more than $max_kb)"
  echo "hostile $1: refused, peak RSS $3 kB"
}
mkdir -p "$tmp/yolo/images" "$tmp/yolo/labels"
echo person > "$tmp/yolo/classes.txt"
echo "0 0.5 0.5 0.2 0.2" > "$tmp/yolo/labels/a.txt"
forge_png "$tmp/yolo/images/a.png" 30000 30000
check_hostile "PNG header 30000x30000 (labels import)" \
  "$(peak_kb "$T" labels import --format yolo --root "$tmp/yolo" --out "$tmp/yolo.json")" "a.png claims 30000x30000"
# The dataset says 64x48 (imported from a real image), the file then claims 30000x30000.
python3 -c 'import struct,sys,zlib
def chunk(t,d): return struct.pack(">I",len(d))+t+d+struct.pack(">I",zlib.crc32(t+d))
raw=b"".join(b"\0"+b"\x07"*64*3 for _ in range(48))
open(sys.argv[1],"wb").write(b"\x89PNG\r\n\x1a\n"+chunk(b"IHDR",struct.pack(">IIBBBBB",64,48,8,2,0,0,0))+chunk(b"IDAT",zlib.compress(raw))+chunk(b"IEND",b""))' \
  "$tmp/yolo/images/a.png"
"$T" labels import --format yolo --root "$tmp/yolo" --out "$tmp/yolo.json" --no-check-images >/dev/null 2>&1 \
  || fail "import of a good YOLO image failed"
forge_png "$tmp/yolo/images/a.png" 30000 30000
check_hostile "PNG header 30000x30000 (labels shards)" \
  "$(peak_kb "$T" labels shards "$tmp/yolo.json" --size 64 --out "$tmp/yolo-shards")" "a.png claims 30000x30000"
truncate -s 600M "$tmp/yolo/labels/a.txt"
check_hostile "600 MB sparse YOLO label" \
  "$(peak_kb "$T" labels import --format yolo --root "$tmp/yolo" --out "$tmp/yolo.json" --no-check-images)" \
  "more than a YOLO label file can be"
mkdir -p "$tmp/coco"
truncate -s 600M "$tmp/coco/annotations.json"
check_hostile "600 MB sparse COCO JSON" \
  "$(peak_kb "$T" labels import --format coco --root "$tmp/coco" --out "$tmp/coco.json" --no-check-images)" \
  "more than a COCO annotation file can be"
cp -r "$tmp/ntu" "$tmp/ntu-hostile"
skeleton=$(find "$tmp/ntu-hostile" -name '*.skeleton' | head -n 1)
truncate -s 600M "$skeleton"
check_hostile "600 MB sparse .skeleton (ntu index)" \
  "$(peak_kb "$T" ntu index --root "$tmp/ntu-hostile" --out "$tmp/catalog-hostile.json")" "unreadable-skeleton"
python3 - "$tmp/catalog-hostile.json" <<'PY' || fail "the skeleton's reason is not recorded"
import json, sys
reasons = [s.get("skeleton_error", "") for s in json.load(open(sys.argv[1]))["samples"]]
assert any("more than a .skeleton file can be" in r for r in reasons), reasons
PY
echo ok
