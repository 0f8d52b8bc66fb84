#!/usr/bin/env bash
# Makes the seed corpus of every fuzz target (tests/fuzz/corpus/<target>/) from the project's own
# generators and the hostile campaigns' cases, then scripts/fuzz --keep minimises it (-merge=1).
#   TIMCLR=build/tools/timclr tests/fuzz/make_corpus.sh
# Each seed is a real input of its parser: the fuzzer starts from files the verbs read, so that it
# reaches deep code in its first seconds.
set -euo pipefail
cd "$(dirname "$0")/../.."
timclr=${TIMCLR:-build/tools/timclr}
py=/usr/bin/python3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=tests/fuzz/corpus
split=$'\n#--split--#\n'
seed() {  # TARGET NAME < bytes
  mkdir -p "$out/$1"
  cat >"$out/$1/seed-$2"
}
both() {  # TARGET NAME FILE_A FILE_B: two files as one input
  { cat "$3"; printf '%s' "$split"; cat "$4"; } | seed "$1" "$2"
}

# NTU: skeletons, catalog, registration, pair cache.
"$timclr" synth ntu --out "$work/ntu" --samples 2 --frames 60 --size 160x90 --depth masked >/dev/null 2>&1
"$timclr" ntu index --root "$work/ntu" --out "$work/catalog.json" >/dev/null 2>&1
"$timclr" ntu register --catalog "$work/catalog.json" --out "$work/registration.json" >/dev/null 2>&1
"$timclr" pairs build --root "$work/ntu" --catalog "$work/catalog.json" --registration "$work/registration.json" \
  --out "$work/cache" --size 32 --delta-t 20 --pairs-per-video 2 --shard-pairs 4 >/dev/null 2>&1
k=0
for f in "$work"/ntu/nturgb+d_skeletons/*.skeleton; do
  head -c 20000 "$f" | seed fuzz_skeleton "$k.skeleton"
  k=$((k + 1))
done
both fuzz_pair_shards cache.json "$work/cache/manifest.json" "$work/cache/shard-00000.h5"
{ printf '\x00'; cat "$work/catalog.json"; } | seed fuzz_json_files ntu-catalog.json
{ printf '\x01'; cat "$work/registration.json"; } | seed fuzz_json_files registration.json
{ printf '\x06'; cat "$work/cache/manifest.json"; } | seed fuzz_json_files pair-manifest.json

# Sequences (frames and TUM), a sequences catalog.
"$timclr" synth sequences --out "$work/tum" --layout tum --sequences 1 --frames 12 --size 64x36 >/dev/null
tum=$(dirname "$(find "$work/tum" -name rgb.txt | head -1)")
both fuzz_tum_lists tum.txt "$tum/rgb.txt" "$tum/depth.txt"
"$timclr" synth sequences --out "$work/seqs" --sequences 2 --frames 12 --size 64x36 >/dev/null
"$timclr" sequences index --root "$work/seqs" --registered --out "$work/seqs.json" >/dev/null
{ printf '\x02'; cat "$work/seqs.json"; } | seed fuzz_json_files sequences.json

# Annotation formats, each from its generator; a dataset.json, COCO ground truth and results.
for format in ma iod voc yolo coco; do
  "$timclr" synth "$format" --out "$work/$format" --images 3 >/dev/null
done
cp "$work/coco/annotations.json" "$work/coco.json"
seed fuzz_import_coco annotations.json <"$work/coco.json"
for f in "$work"/voc/Annotations/*.xml; do
  list=$(find "$work/voc/ImageSets" -name '*.txt' | head -1)
  both fuzz_import_voc "$(basename "$f")" "$f" "${list:-/dev/null}"
done
classes=$(find "$work/yolo" -name classes.txt | head -1)
for f in "$work"/yolo/labels/*.txt; do both fuzz_import_yolo "$(basename "$f")" "$classes" "$f"; done
list=$(find "$work/ma/ImageSets" -name '*.txt' | head -1)
for f in "$work"/ma/Annotations_RGB/*.yml; do both fuzz_import_ma "$(basename "$f")" "$f" "${list:-/dev/null}"; done
list=$(find "$work/iod/ImageSets" -name '*.txt' | head -1)
for f in "$(find "$work/iod" -path '*Annotations*' -name '*.yml' | head -3)"; do
  for g in $f; do both fuzz_import_iod "$(basename "$g")" "$g" "${list:-/dev/null}"; done
done
"$timclr" labels import --format coco --root "$work/coco" --out "$work/dataset.json" >/dev/null
{ printf '\x03'; cat "$work/dataset.json"; } | seed fuzz_json_files dataset.json
{ printf '\x04'; cat "$work/coco.json"; } | seed fuzz_json_files coco-gt.json
printf '\x05[{"image_id": 1, "category_id": 4, "bbox": [10, 20, 30, 40], "score": 0.9}]' |
  seed fuzz_json_files coco-results.json

# Detection shards and image headers.
"$timclr" synth people --out "$work/people" --images 4 --size 160x90 >/dev/null
"$timclr" labels import --format ma --root "$work/people" --out "$work/people.json" >/dev/null
"$timclr" labels shards "$work/people.json" --size 32 --images-per-shard 4 --out "$work/det" >/dev/null
both fuzz_detection_shards det.json "$work/det/manifest.json" "$work/det/det-00000.h5"
"$py" - "$out/fuzz_image_header" <<'PY'
import os, sys, cv2, numpy as np
os.makedirs(sys.argv[1], exist_ok=True)
img = np.zeros((9, 13, 3), np.uint8)
for ext in (".png", ".jpg", ".bmp"):
    open(os.path.join(sys.argv[1], "seed" + ext), "wb").write(cv2.imencode(ext, img)[1].tobytes())
open(os.path.join(sys.argv[1], "seed-depth.png"), "wb").write(cv2.imencode(".png", np.zeros((9, 13), np.uint16))[1].tobytes())
PY

# torch.save files: a state dict, nested metadata, and the learner campaign's hostile cases.
"$py" - "$out/fuzz_state_dict" <<'PY'
import os, sys, torch
d = sys.argv[1]
os.makedirs(d, exist_ok=True)
torch.save({"conv.weight": torch.arange(12.0).reshape(3, 4), "bn.num_batches_tracked": torch.tensor(3)},
           os.path.join(d, "seed-state.pt"))
torch.save({"state_dict": {"fc.weight": torch.ones(2, 2)}, "meta": {"width": 0.25, "names": ["a", "b"], "ok": True}},
           os.path.join(d, "seed-nested.pt"))
torch.save({"half": torch.zeros(3, dtype=torch.float16), "long": torch.ones(2, dtype=torch.int64)},
           os.path.join(d, "seed-dtypes.pt"))
PY
mkdir -p "$work/hostile"
"$py" tests/learn/hostile_pickles.py "$work/hostile" >/dev/null
if [ -d "$work/hostile" ]; then
  for f in "$work"/hostile/*; do [ "$(stat -c %s "$f")" -lt 65536 ] && cp "$f" "$out/fuzz_state_dict/hostile-$(basename "$f")"; done
fi

# A run's config.json: a one-step pretraining run on the cache (needs timclr-learn), and by hand.
if "$timclr" pretrain --help >/dev/null 2>&1; then
  "$timclr" pretrain --shards "$work/cache" --out "$work/run" --size 32 --batch 2 --width 0.125 --max-steps 1 \
    --holdout 0 --threads 1 --quiet >/dev/null 2>&1 && seed fuzz_run_config pretrain-config.json <"$work/run/config.json"
fi
printf '{"size": 416, "mosaic": 0.5, "flip": 0.5, "hsv-h": 0.015, "crop-min": 0.2, "learner": "timclr"}' |
  seed fuzz_run_config by-hand.json

# Study files: the repository's and the tests' own.
for f in studies/*.json tests/data/study/*.json; do
  printf '%s' "$(cat "$f")" | seed fuzz_study "$(basename "$f")"
done
{ cat tests/data/study/tiny.json; printf '%s' "$split"; printf 'pretrain.max-steps=5\narms.rgb.finetune.lr=0.02\n'; } |
  seed fuzz_study tiny-overrides.json
echo "seeds: $(find "$out" -type f | wc -l) files, $(du -sh "$out" | cut -f1)"
