"""A detector export through ONNX and OpenCV DNN gives `timclr detect`'s boxes.

    /usr/bin/python3 tests/scripts/onnx_vs_detect.py DETECTOR.pt LIST DETECT.json SCORE OUT_DIR

LIST is the `timclr detect --list` file ("RGB DEPTH" per line, relative to the list's folder),
DETECT.json what detect wrote for it with --score SCORE. This script exports the ONNX graph
(scripts/export-onnx), checks it with onnx.checker, runs it with cv2.dnn on every image after
the letterbox and normalisation the export's metadata describes, decodes and selects as the
metadata says (timclr_detector.decode / select), maps the boxes back to source pixels and
requires the same detections: every box of each side matched on the other with coordinates
within 0.5 px and scores within 1e-3 (a box whose score lies within 1e-3 of the threshold may
be on one side only). Exit 0 when they agree; prints the counts and the largest differences."""
import json
import os
import subprocess
import sys

import cv2
import numpy as np
import onnx
import torch

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.join(here, "..", "..")
sys.path.insert(0, os.path.join(root, "scripts"))
import timclr_detector as td  # noqa: E402


def letterbox(img, size, interpolation, fill):
    h, w = img.shape[:2]
    scale = min(size / w, size / h)
    rw, rh = int(round(w * scale)), int(round(h * scale))
    px, py = (size - rw) // 2, (size - rh) // 2
    out = np.full((size, size) + img.shape[2:], fill, dtype=img.dtype)
    out[py:py + rh, px:px + rw] = cv2.resize(img, (rw, rh), interpolation=interpolation)
    return out, scale, px, py


def main():
    weights, listing, detect_json, score, out_dir = sys.argv[1:6]
    score = float(score)
    onnx_file = os.path.join(out_dir, "detector.onnx")
    subprocess.run([sys.executable, os.path.join(root, "scripts", "export-onnx"), weights, "--out", onnx_file],
                   check=True)
    model = onnx.load(onnx_file)
    onnx.checker.check_model(model)
    meta = json.loads({p.key: p.value for p in model.metadata_props}["timclr"])
    size, spec = meta["onnx"]["size"], meta["input"]
    net = cv2.dnn.readNetFromONNX(onnx_file)
    base = os.path.dirname(listing)
    mine = []
    with open(listing) as f:
        items = [line.split() for line in f if line.strip()]
    for image_id, (rgb_file, depth_file) in enumerate(items, 1):
        rgb = cv2.cvtColor(cv2.imread(os.path.join(base, rgb_file), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
        depth = cv2.imread(os.path.join(base, depth_file), cv2.IMREAD_ANYDEPTH)
        lb_rgb, scale, px, py = letterbox(rgb, size, cv2.INTER_LINEAR, spec["rgb"]["pad"])
        lb_depth, _, _, _ = letterbox(depth, size, cv2.INTER_NEAREST, spec["depth"]["pad"])
        mean = np.array(spec["rgb"]["mean"], np.float32)
        std = np.array(spec["rgb"]["std"], np.float32)
        x_rgb = ((lb_rgb.astype(np.float32) / 255 - mean) / std).transpose(2, 0, 1)[None].copy()
        x_depth = np.minimum(lb_depth.astype(np.float32) / spec["depth"]["depth_scale_mm"], 1)[None, None].copy()
        net.setInput(x_rgb, "rgb")
        net.setInput(x_depth, "depth")
        raw = [torch.from_numpy(o) for o in net.forward(["p3", "p4"])]
        preset = td.nms_preset(meta, "detection")
        preset["score_threshold"] = score
        for x1, y1, x2, y2, s, c in td.select(td.decode(raw, meta)[0], **preset).tolist():
            h, w = rgb.shape[:2]
            x1, x2 = (min(max((v - px) / scale, 0), w) for v in (x1, x2))
            y1, y2 = (min(max((v - py) / scale, 0), h) for v in (y1, y2))
            if x2 > x1 and y2 > y1:
                mine.append({"image_id": image_id, "category_id": meta["categories"]["ids"][int(c)],
                             "bbox": [x1, y1, x2 - x1, y2 - y1], "score": s})
    with open(detect_json) as f:
        theirs = json.load(f)

    def unmatched(a, b):
        worst_xy, worst_s, missing = 0.0, 0.0, []
        for d in a:
            best = None
            for e in b:
                if e["image_id"] != d["image_id"] or e["category_id"] != d["category_id"]:
                    continue
                dxy = max(abs(p - q) for p, q in zip(d["bbox"], e["bbox"]))
                if dxy <= 0.5 and abs(d["score"] - e["score"]) <= 1e-3 and (best is None or dxy < best[0]):
                    best = (dxy, abs(d["score"] - e["score"]))
            if best is None:
                if d["score"] > score + 1e-3:
                    missing.append(d)
            else:
                worst_xy, worst_s = max(worst_xy, best[0]), max(worst_s, best[1])
        return missing, worst_xy, worst_s

    miss_a, wxy_a, ws_a = unmatched(theirs, mine)
    miss_b, wxy_b, ws_b = unmatched(mine, theirs)
    images = len({d["image_id"] for d in theirs})
    print(f"{len(items)} images: timclr detect {len(theirs)} detections on {images} of them, ONNX through OpenCV "
          f"DNN {len(mine)}; largest |coordinate difference| {max(wxy_a, wxy_b):.4f} px, |score difference| "
          f"{max(ws_a, ws_b):.2e}; unmatched: {len(miss_a)} of detect's, {len(miss_b)} of OpenCV's")
    for d in miss_a[:5] + miss_b[:5]:
        print("  unmatched:", d)
    ok = not miss_a and not miss_b and len(theirs) > 0 and len(items) >= 8
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
