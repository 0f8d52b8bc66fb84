#!/usr/bin/env bash
# The README's Quickstart, end to end, on data laid out as a newcomer's own (issue 41): RGB-D
# recordings whose frame numbers start at 120 with depth at half the RGB's size, and a COCO set
# with ids from 9001, one category of id 7 under supercategory "human", box ids from 501 and
# file names that carry their folder. Each step's own check is what that user met wrongly once:
# the resized depth is said, the folder in file_name gets a hint, the supercategory survives,
# eval without --split warns, detect writes back the user's ids and file names.
set -euo pipefail
: "${TIMCLR:?}"
if ! "$TIMCLR" pretrain --help >/dev/null 2>&1; then
  echo "skipped: this timclr has no learner commands (a TIMCLR_BUILD_LEARN=OFF build)"
  exit 0
fi
py=/usr/bin/python3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
say() { echo "== $*"; }
has() {  # FILE TEXT
  grep -qF -- "$2" "$1" || { echo "no '$2' in $1:"; cat "$1"; exit 1; }
}

say "own recordings: frame numbers from 120, depth at half size"
"$TIMCLR" synth sequences --out rec --sequences 3 --frames 80 --size 320x180 --depth-size 160x90 >/dev/null
"$py" - rec <<'PY'
import os, re, sys
for seq in os.listdir(sys.argv[1]):
    for kind in ("rgb", "depth"):
        folder = os.path.join(sys.argv[1], seq, kind)
        for name in sorted(os.listdir(folder), reverse=True):
            n = int(re.search(r"(\d+)", name).group(1))
            os.rename(os.path.join(folder, name), os.path.join(folder, "%s_%05d.png" % (kind, n + 120)))
PY
"$TIMCLR" sequences index --root rec --registered --out seqs.json >index.log
has index.log "depth 160x90 is resized x2 (nearest neighbour) onto the RGB's 320x180 grid"
"$TIMCLR" pairs build --sequences seqs.json --out cache --size 64 --delta-t 50 --pairs-per-video 6 >/dev/null 2>&1
"$TIMCLR" pretrain --shards cache --out pre --size 32 --batch 8 --width 0.125 --epochs 50 --max-steps 4 \
  --holdout 0.34 --threads 1 --quiet >/dev/null 2>&1
"$TIMCLR" pretrain eval pre --threads 1 >eval-pre.log
has eval-pre.log "pair retrieval on"
"$TIMCLR" pretrain export pre --out encoder.pt >/dev/null

say "own COCO set: ids from 9001, category 7 under 'human', box ids from 501, file_name with its folder"
"$TIMCLR" synth coco --out coco --images 40 >/dev/null
"$py" - coco/annotations.json <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
ids = {im["id"]: 9001 + k for k, im in enumerate(d["images"])}
for im in d["images"]:
    im["id"] = ids[im["id"]]
    im["depth_file"] = "depth/" + im["depth_file"]
    im["file_name"] = "images/" + im["file_name"]
for k, a in enumerate(d["annotations"]):
    a["image_id"], a["category_id"], a["id"] = ids[a["image_id"]], 7, 501 + k
d["categories"] = [{"id": 7, "name": "person", "supercategory": "human"}]
json.dump(d, open(sys.argv[1], "w"))
PY
"$TIMCLR" labels import --format coco --root coco --out first.json >import1.log 2>&1 || true
has import1.log "give --rgb-dir ."
"$TIMCLR" labels import --format coco --root coco --rgb-dir . --depth-dir . --out set.json >import2.log
"$py" - set.json <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert len(d["images"]) == 40, len(d["images"])
assert d["categories"][0]["source_supercategory"] == "human", d["categories"]
assert d["images"][0]["file_name"].startswith("images/"), d["images"][0]
PY
"$TIMCLR" labels split set.json --ratios train=0.75,test=0.25 --out split.json >/dev/null
"$TIMCLR" labels shards split.json --split train --size 64 --out train >/dev/null
"$TIMCLR" labels shards split.json --split test --size 64 --out test >/dev/null
"$TIMCLR" finetune --data train --val test --init encoder.pt --out det --size 64 --batch 4 --nominal-batch 4 \
  --width 0.125 --max-steps 3 --threads 1 --quiet >/dev/null 2>&1

say "eval: without --split it says it scores every part"
"$TIMCLR" eval --model det --data split.json --threads 1 >whole.log 2>&1
has whole.log "warning: no --split: scoring all 40 images"
"$TIMCLR" eval --model det --data split.json --split test --results results.json --threads 1 >test.log 2>&1
if grep -q "warning: no --split" test.log; then echo "warned with --split"; exit 1; fi

say "detect: the user's ids and file names come back"
"$TIMCLR" detect --model det --rgb coco/images --depth coco/depth --coco coco/annotations.json --score 0.0001 \
  --json dets.json --threads 1 >detect.log 2>&1
"$py" - dets.json dets.images.json <<'PY'
import json, sys
dets, images = (json.load(open(f)) for f in sys.argv[1:3])
assert len(images) == 40, len(images)
assert all(9001 <= im["id"] <= 9040 and im["file_name"].startswith("images/") for im in images), images[0]
assert all(9001 <= d["image_id"] <= 9040 and d["file_name"].startswith("images/") for d in dets), dets[:1]
PY
"$TIMCLR" labels export split.json --format coco --out back >/dev/null
"$py" -c "import json,sys; c=json.load(open('back/annotations.json'))['categories']; assert c[0]['supercategory']=='human', c"
echo "quickstart on own-layout data: ok"
