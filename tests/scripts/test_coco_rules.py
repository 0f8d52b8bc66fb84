#!/usr/bin/env python3
"""COCO export follows pycocotools' rules, checked with json alone (pycocotools is not needed):
ids from 1 and unique (1..N for these sets, which were not imported from COCO; an imported
COCO set keeps its own ids: tests/data/annotations_import_test.cpp), area = w*h, iscrowd 0, categories from 1, every reference resolves,
boxes inside their image. Runs the real CLI: synth -> import -> relabel -> split -> export."""
import json
import os
import subprocess
import sys
import tempfile

TIMCLR = os.environ.get("TIMCLR", "timclr")


def run(*args):
    result = subprocess.run([TIMCLR, *args], capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"timclr {' '.join(args)} failed ({result.returncode}):\n{result.stdout}{result.stderr}")
    return result.stdout


def check(coco, label):
    problems = []
    images = {i["id"]: i for i in coco["images"]}
    categories = {c["id"] for c in coco["categories"]}
    if sorted(images) != list(range(1, len(images) + 1)):
        problems.append("image ids are not 1..N")
    if sorted(categories) != list(range(1, len(categories) + 1)):
        problems.append("category ids are not 1..K")
    ids = [a["id"] for a in coco["annotations"]]
    if min(ids) < 1 or len(set(ids)) != len(ids):
        problems.append("annotation ids must be unique and >= 1 (0 means unmatched to pycocotools)")
    for a in coco["annotations"]:
        x, y, w, h = a["bbox"]
        if abs(a["area"] - w * h) > 1e-6:
            problems.append(f"annotation {a['id']}: area {a['area']} != w*h {w * h}")
        if a["iscrowd"] != 0:
            problems.append(f"annotation {a['id']}: iscrowd {a['iscrowd']}")
        if a["image_id"] not in images:
            problems.append(f"annotation {a['id']}: no image {a['image_id']}")
        if a["category_id"] not in categories:
            problems.append(f"annotation {a['id']}: no category {a['category_id']}")
        im = images.get(a["image_id"])
        if w <= 0 or h <= 0 or (im and (x < 0 or y < 0 or x + w > im["width"] or y + h > im["height"])):
            problems.append(f"annotation {a['id']}: box {a['bbox']} not inside its image")
    for key in ("file_name", "width", "height"):
        if any(key not in i for i in coco["images"]):
            problems.append(f"an image lacks {key}")
    if problems:
        sys.exit(f"{label}: " + "\n".join(problems[:20]))
    print(f"{label}: {len(images)} images, {len(ids)} annotations, {len(categories)} categories: ok")


def main():
    with tempfile.TemporaryDirectory(prefix="timclr-coco-rules-") as tmp:
        for fmt, preset in (("ma", "ma-person"), ("voc", "usar-body-parts")):
            root = os.path.join(tmp, fmt)
            run("synth", fmt, "--out", root, "--images", "14")
            run("labels", "import", "--format", fmt, "--root", root, "--out", f"{root}.json")
            run("labels", "relabel", f"{root}.json", "--preset", preset, "--out", f"{root}-r.json")
            run("labels", "split", f"{root}-r.json", "--ratios", "train=0.65,test=0.35", "--out", f"{root}-s.json")
            for split in ("train", "test"):
                out = os.path.join(tmp, f"{fmt}-{split}")
                run("labels", "export", f"{root}-s.json", "--format", "coco", "--split", split, "--out", out)
                with open(os.path.join(out, "annotations.json")) as f:
                    check(json.load(f), f"{fmt} {split}")


if __name__ == "__main__":
    main()
