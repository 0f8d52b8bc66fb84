#!/usr/bin/env bash
# `timclr study run` on a tiny study (tests/data/study/tiny.json, about a minute): killed with
# kill -9 at random points and rerun until it finishes, it gives the same report.json (timings
# apart) as an uninterrupted run; a finished study reruns nothing; a changed finetune setting
# recomputes exactly the finetune and eval steps; a failing step is recorded and named.
set -euo pipefail
: "${TIMCLR:?}" "${TIMCLR_SOURCE_DIR:?}"
# `timclr study` needs no libtorch, but its training steps run in timclr-learn.
if ! "$TIMCLR" learn options >/dev/null 2>&1; then
  echo "skipped: this timclr has no learner commands (a TIMCLR_BUILD_LEARN=OFF build)"
  exit 0
fi
study="$TIMCLR_SOURCE_DIR/tests/data/study/tiny.json"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
py=/usr/bin/python3
same_scores() {  # report.json without its timings
  "$py" - "$1" "$2" <<'PY'
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
for r in (a, b):
    r.pop("timings", None)
if a != b:
    for k in a:
        if a.get(k) != b.get(k):
            print("differs:", k, json.dumps(a.get(k))[:400], json.dumps(b.get(k))[:400])
    sys.exit(1)
PY
}

# 1. Uninterrupted.
start=$SECONDS
"$TIMCLR" study run "$study" --out "$work/clean" --threads 1 --bootstrap 50 > "$work/clean.log" 2>&1 ||
  { cat "$work/clean.log"; exit 1; }
echo "uninterrupted run: $((SECONDS - start)) s"
for f in report.json report.md ap.png factors.png plan.json; do test -s "$work/clean/$f"; done
grep -q '^| TimCLR + MYOLOv4 | 2/2 |' "$work/clean/report.md"
grep -q 'Kruskal' "$work/clean/report.md"
# Intervals with seed variance beside the images-only ones, paired per-seed differences (scratch
# and timclr finetune with the same seeds), and the retrieval matchers that learned nothing.
grep -q '^## ΔAP vs scratch: intervals and paired seeds' "$work/clean/report.md"
grep -q '| thumbnail top-1 | histogram top-1 |' "$work/clean/report.md"
"$py" - "$work/clean/report.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
t = next(a for a in r["arms"] if a["name"] == "timclr")
d = t["vs_baseline"]["AP"]
assert "ci95" in d and "ci95_images_only" in d, d
assert d["paired_seeds"]["n"] == 2, d
assert abs(d["paired_seeds"]["mean"] - d["difference"]) < 1e-9, d  # same seeds: the means' difference
assert "thumbnail_top1" in t["retrieval"][0]["scores"][0], t["retrieval"]
PY

# 2. Killed at random points (every kill lands while some step runs), then resumed to the end.
kills=0
for attempt in $(seq 1 12); do
  "$TIMCLR" study run "$study" --out "$work/killed" --threads 1 --bootstrap 50 >> "$work/killed.log" 2>&1 &
  pid=$!
  sleep "$("$py" -c "import random; random.seed($attempt); print(round(random.uniform(1.5, 6), 2))")"
  if kill -0 "$pid" 2>/dev/null; then
    kill -9 "$pid"
    wait "$pid" 2>/dev/null || true
    kills=$((kills + 1))
    # No child may outlive the runner (PR_SET_PDEATHSIG), or it would write into a resumed step.
    sleep 0.3
    if "$py" - "$work/killed/steps" <<'PY'; then echo "a step's command outlived the runner"; exit 1; fi
import os, sys
me = str(os.getpid())
for pid in filter(str.isdigit, os.listdir("/proc")):
    try:
        args = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")
    except OSError:
        continue
    if pid != me and any(a.startswith(sys.argv[1].encode()) for a in args):
        sys.exit(0)
sys.exit(1)
PY
  else
    wait "$pid" || { tail -30 "$work/killed.log"; exit 1; }
    break
  fi
done
echo "killed $kills times"
test "$kills" -ge 3
"$TIMCLR" study run "$study" --out "$work/killed" --threads 1 --bootstrap 50 >> "$work/killed.log" 2>&1 ||
  { tail -30 "$work/killed.log"; exit 1; }
same_scores "$work/clean/report.json" "$work/killed/report.json"

# 3. Done is done: nothing reruns.
"$TIMCLR" study run "$study" --out "$work/clean" --threads 1 --bootstrap 50 > "$work/again.log" 2>&1
grep -q '^study: 0 steps run' "$work/again.log"

# 4. A changed finetune setting: only the finetune and eval steps are new (6 runs -> 12 steps).
"$TIMCLR" study run "$study" --out "$work/clean" --set finetune.max-steps=5 --dry-run > "$work/dry.log"
test "$(grep -c '^new ' "$work/dry.log")" -eq 12
test "$(grep -c '^new .*finetune-' "$work/dry.log")" -eq 6
test "$(grep -c '^done .*pretrain-' "$work/dry.log")" -eq 1

# 5. A setting its verb refuses fails when the study is planned, before any step runs
# (test_study_plan_check.sh has more); a step that fails when it runs is named with its log, and
# the others still run.
if "$TIMCLR" study run "$study" --out "$work/refused" --threads 1 --set arms.rgb.finetune.modality=infrared \
  > "$work/refused.log" 2>&1; then
  echo "a refused setting did not fail the study"; exit 1
fi
grep -q 'infrared is out of range' "$work/refused.log"
test ! -e "$work/refused/steps"
if "$TIMCLR" study run "$study" --out "$work/bad" --threads 1 --set arms.rgb.finetune.anchors=bogus \
  > "$work/bad.log" 2>&1; then
  echo "a failing step did not fail the study"; exit 1
fi
grep -q 'FAILED rgb p0 f0: finetune' "$work/bad.log"
grep -q 'bogus' "$work/bad/steps/finetune-"*/log.txt
test "$(ls "$work"/bad/steps/eval-*/done.json | wc -l)" -eq 4  # scratch and timclr: 2 runs each
echo ok
