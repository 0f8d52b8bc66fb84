#!/usr/bin/python3
"""Times `timclr eval coco` (whole command: JSON reading, evaluation, summary) against the
independent numpy reference of tests/scripts/test_coco_eval_reference.py (evaluation only, the
JSON already in memory) on 5,000 images x 10 ground-truth boxes and 10 detections each, and
checks that both give the same 12 numbers. Prints seconds; never a verdict on speed.
  coco_eval_vs_python.py [IMAGES] [BOXES]"""
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location(
    "reference", os.path.join(here, "..", "tests", "scripts", "test_coco_eval_reference.py"))
reference = importlib.util.module_from_spec(spec)
spec.loader.exec_module(reference)
TIMCLR = os.environ.get("TIMCLR", "timclr")


def make(n_images, boxes, seed=0):
    rng = np.random.default_rng(seed)
    images = [{"id": i, "file_name": f"{i}.png", "width": 640, "height": 480} for i in range(1, n_images + 1)]
    cats = [{"id": c, "name": f"class{c}"} for c in range(1, 4)]
    anns, dets = [], []
    for im in images:
        for _ in range(boxes):
            w, h = rng.uniform(8, 200, 2)
            x, y = rng.uniform(0, 440, 2)
            c = int(rng.integers(1, 4))
            anns.append({"id": len(anns) + 1, "image_id": im["id"], "category_id": c, "bbox": [x, y, w, h],
                         "area": w * h, "iscrowd": int(rng.random() < 0.03)})
            if rng.random() < 0.7:  # a detection near it, else a false positive
                j = rng.normal(0, 0.1, 4) * [w, h, w, h]
                box = [x + j[0], y + j[1], max(1.0, w + j[2]), max(1.0, h + j[3])]
            else:
                box = [*rng.uniform(0, 440, 2), *rng.uniform(8, 200, 2)]
            dets.append({"image_id": im["id"], "category_id": c, "bbox": [float(v) for v in box],
                         "score": float(rng.random())})
    for a in anns:
        a["bbox"] = [float(v) for v in a["bbox"]]
        a["area"] = float(a["area"])
    return {"images": images, "categories": cats, "annotations": anns}, dets


def main():
    n_images = int(sys.argv[1]) if len(sys.argv) > 1 else 5000
    boxes = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    gt, dets = make(n_images, boxes)
    with tempfile.TemporaryDirectory(prefix="timclr-coco-bench-") as tmp:
        gt_path, dt_path, out = (os.path.join(tmp, n) for n in ("gt.json", "dt.json", "m.json"))
        with open(gt_path, "w") as f:
            json.dump(gt, f)
        with open(dt_path, "w") as f:
            json.dump(dets, f)
        best = None
        for _ in range(3):
            t = time.perf_counter()
            subprocess.run([TIMCLR, "eval", "coco", "--gt", gt_path, "--dt", dt_path, "--out", out], check=True,
                           capture_output=True)
            best = min(best or 1e9, time.perf_counter() - t)
        with open(out) as f:
            got = json.load(f)["pycocotools_stats"]
    t = time.perf_counter()
    want = reference.evaluate(gt, dets)
    python_s = time.perf_counter() - t
    worst = max(abs(a - b) for a, b in zip(got, want))
    print(f"{n_images} images, {len(gt['annotations'])} gt boxes, {len(dets)} detections, 3 categories")
    print(f"timclr eval coco (JSON in + evaluate + summary, best of 3): {best:.3f} s")
    print(f"numpy reference (evaluate only):                          {python_s:.3f} s")
    print(f"speed-up {python_s / best:.1f}x; largest difference over the 12 numbers {worst:.2e}; AP {got[0]:.4f}")


if __name__ == "__main__":
    main()
