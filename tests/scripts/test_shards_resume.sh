#!/bin/sh
# kill -9 in the middle of `pairs build`, re-run the same command: the shards end up
# byte-identical to an uninterrupted build. Also: 3 workers + merge verify, and a changed
# parameter on an existing cache is refused by name.
set -eu
T=${TIMCLR:-timclr}
tmp=$(mktemp -d /tmp/timclr-resume-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$T" synth ntu --out "$tmp/ntu" --samples 6 --frames 70 --size 320x180 >/dev/null
"$T" ntu index --root "$tmp/ntu" --out "$tmp/catalog.json" >/dev/null 2>&1
build() { "$T" pairs build --root "$tmp/ntu" --catalog "$tmp/catalog.json" --size 64 --delta-t 20 \
  --pairs-per-video 3 --shard-pairs 4 --threads 2 "$@"; }
digests() { python3 -c 'import json,sys; print(" ".join(s["xxh128"] for s in json.load(open(sys.argv[1]))["shards"]))' "$1/manifest.json"; }

build --out "$tmp/clean" >/dev/null 2>&1

# The hook raises SIGKILL inside the writer after 6 pairs: one shard done, one half written.
set +e
build --out "$tmp/killed" --kill-after-pairs 6 >/dev/null 2>&1
status=$?
set -e
[ "$status" -ne 0 ] || fail "the killed build exited 0"
ls "$tmp/killed" | grep -q partial || fail "expected a partial shard left by the killed build"
[ "$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["complete"])' "$tmp/killed/manifest.json")" = False ] \
  || fail "the killed build's manifest says complete"

out=$(build --out "$tmp/killed" 2>&1) || fail "resume failed: $out"
echo "$out" | grep -q "1 kept" || fail "resume did not keep the complete shard: $out"
[ "$(digests "$tmp/killed")" = "$(digests "$tmp/clean")" ] || fail "resumed shards differ from the clean build"
ls "$tmp/killed" | grep -q partial && fail "partial files left after resume"
"$T" shards verify "$tmp/killed" >/dev/null || fail "verify rejects the resumed cache"

# Workers + merge.
for w in 0 1 2; do build --out "$tmp/w$w" --worker $w --workers 3 >/dev/null 2>&1; done
"$T" pairs merge "$tmp/w2" "$tmp/w0" "$tmp/w1" --out "$tmp/merged" >/dev/null
"$T" shards verify "$tmp/merged" >/dev/null || fail "verify rejects the merged cache"
for i in 0 7 17; do
  "$T" pairs dump "$tmp/clean" --pair $i --out "$tmp/d1" >/dev/null
  "$T" pairs dump "$tmp/merged" --pair $i --out "$tmp/d2" >/dev/null
  cmp -s "$tmp/d1/rgb.u8" "$tmp/d2/rgb.u8" && cmp -s "$tmp/d1/depth.u16" "$tmp/d2/depth.u16" \
    || fail "pair $i differs between the merged and the one-worker cache"
done

# The manifests match their JSON Schema. Debian's python3 (python3-jsonschema, from
# scripts/setup) validates; a missing module fails the test instead of skipping the check.
/usr/bin/python3 -c 'import jsonschema' 2>/dev/null \
  || fail "python3-jsonschema is missing (scripts/setup installs it): the manifests cannot be validated"
for c in clean killed merged w1; do
  /usr/bin/python3 -c 'import json,sys,jsonschema; jsonschema.validate(json.load(open(sys.argv[1])), json.load(open(sys.argv[2])))' \
    "$tmp/$c/manifest.json" "${TIMCLR_SOURCE_DIR:-.}/schemas/pair-cache-manifest.schema.json" \
    || fail "$c/manifest.json does not match schemas/pair-cache-manifest.schema.json"
done

# Refusals and bad arguments.
out=$(build --out "$tmp/clean" --seed 3 2>&1) && fail "a changed seed was accepted"
echo "$out" | grep -q "seed" || fail "refusal does not name the parameter: $out"
out=$("$T" pairs build --root "$tmp/ntu" --out "$tmp/x" --mode both 2>&1) && fail "--mode both accepted"
echo "$out" | grep -q "augment-only" || fail "bad --mode message does not list the modes: $out"
out=$("$T" pairs build --root "$tmp/ntu" --out "$tmp/x" --worker 3 --workers 3 2>&1) && fail "--worker 3 of 3 accepted"
echo "$out" | grep -q "worker" || fail "bad --worker message: $out"
"$T" pairs build --root "$tmp/ntu" 2>/dev/null && fail "missing --out accepted"
echo "$("$T" shards verify "$tmp/nothing" 2>&1)" | grep -q "manifest" || fail "verify of a missing cache unclear"
"$T" shards verify "$tmp/nothing" >/dev/null 2>&1 && fail "verify of a missing cache exited 0"
echo ok
