#!/bin/sh
# timclr shards preview end to end: a synthetic NTU tree -> a small pair cache -> a contact-sheet
# PNG; bad arguments are clear errors with a non-zero exit status.
set -eu
: "${TIMCLR:?path of the timclr binary}"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$TIMCLR" synth ntu --out "$work/ntu" --samples 2 --frames 70 --size 320x180 >/dev/null
"$TIMCLR" pairs build --root "$work/ntu" --out "$work/pairs" --pairs-per-video 2 --size 128 >/dev/null

"$TIMCLR" shards preview "$work/pairs" --pairs 3 --out "$work/sheet.png" --seed 5 >"$work/out.txt"
grep -q "3 pairs of 4" "$work/out.txt" || { echo "unexpected output:"; cat "$work/out.txt"; exit 1; }
# PNG signature: \211 P N G
[ "$(head -c 4 "$work/sheet.png" | od -An -c | tr -d ' ')" = "211PNG" ] || { echo "not a PNG"; exit 1; }

# The same seed gives the same sheet; another seed another one.
"$TIMCLR" shards preview "$work/pairs" --pairs 3 --out "$work/again.png" --seed 5 >/dev/null
cmp -s "$work/sheet.png" "$work/again.png" || { echo "same seed, different sheet"; exit 1; }
"$TIMCLR" shards preview "$work/pairs" --pairs 3 --out "$work/other.png" --seed 6 >/dev/null
if cmp -s "$work/sheet.png" "$work/other.png"; then echo "seed ignored"; exit 1; fi

if "$TIMCLR" shards preview "$work/pairs" --pairs 0 --out "$work/bad.png" 2>"$work/err.txt"; then
  echo "--pairs 0 accepted"; exit 1
fi
grep -q -- "--pairs" "$work/err.txt" || { echo "unclear error:"; cat "$work/err.txt"; exit 1; }
if "$TIMCLR" shards preview "$work/nowhere" --out "$work/bad.png" 2>"$work/err.txt"; then
  echo "missing cache accepted"; exit 1
fi
grep -q "nowhere" "$work/err.txt" || { echo "error does not name the cache:"; cat "$work/err.txt"; exit 1; }
echo ok
