#!/usr/bin/python3
"""`timclr eval coco` against an independent reference of pycocotools' box AP/AR rules
(schemas/source-formats.md), written here with numpy alone, on a large random case: 500 images,
5 categories (one without ground truth), crowds, area fields unlike w*h, boxes on the area
borders, duplicates, score ties, images without ground truth, images with > 100 detections.
All 12 numbers must agree to 1e-6, for all images and for a subset (--image-ids).

The reference is organised differently from the C++ on purpose: the greedy match of one
detection is solved for all ten thresholds at once ("the last best IoU >= t among the free
non-ignored ground truth, else among the ignored"), and accumulation is vectorised.
benchmarks/coco_eval_vs_python.py imports `make_case` and `evaluate` from this file."""
import json
import os
import subprocess
import sys
import tempfile
from collections import defaultdict

import numpy as np

TIMCLR = os.environ.get("TIMCLR", "timclr")
IOU_T = np.linspace(0.5, 0.95, 10)
REC_T = np.linspace(0.0, 1.0, 101)
AREAS = [(0.0, 1e10), (0.0, 32.0**2), (32.0**2, 96.0**2), (96.0**2, 1e10)]
MAX_DETS = [1, 10, 100]


def iou_matrix(d, g, crowd):
    """IoU of every detection (rows) with every ground truth box; a crowd's union is the
    detection's area."""
    if len(d) == 0 or len(g) == 0:
        return np.zeros((len(d), len(g)))
    iw = np.minimum(d[:, None, 0] + d[:, None, 2], g[None, :, 0] + g[None, :, 2]) - np.maximum(d[:, None, 0], g[None, :, 0])
    ih = np.minimum(d[:, None, 1] + d[:, None, 3], g[None, :, 1] + g[None, :, 3]) - np.maximum(d[:, None, 1], g[None, :, 1])
    inter = np.where((iw > 0) & (ih > 0), iw * ih, 0.0)
    da = (d[:, 2] * d[:, 3])[:, None]
    union = np.where(crowd[None, :], da, da + (g[:, 2] * g[:, 3])[None, :] - inter)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(inter > 0, inter / union, 0.0)


def last_argmax(values, mask):
    """Per row: index of the last maximum of values where mask holds, or -1."""
    v = np.where(mask, values, -np.inf)
    best = v.max(axis=1, initial=-np.inf)
    hit = mask & (v == best[:, None])
    rev = hit[:, ::-1]
    idx = values.shape[1] - 1 - rev.argmax(axis=1)
    return np.where(hit.any(axis=1), idx, -1)


def match_image(ious, g_ignored, crowd, d_area, lo, hi):
    """(matched[T, D], ignored[T, D], counted) for one image, category and area range;
    detections already in score order."""
    T, (D, G) = len(IOU_T), ious.shape
    matched = np.zeros((T, D), bool)
    ignored = np.zeros((T, D), bool)
    taken = np.zeros((T, G), bool)
    rows = np.arange(T)
    if G == 0:
        D = 0  # nothing to match: every detection stays unmatched
    for d in range(D):
        free = ~taken | crowd[None, :]
        good = free & (ious[d][None, :] >= IOU_T[:, None])
        vals = np.broadcast_to(ious[d], (T, G))
        pick = last_argmax(vals, good & ~g_ignored[None, :])
        fallback = last_argmax(vals, good & g_ignored[None, :])
        pick = np.where(pick >= 0, pick, fallback)
        hit = pick >= 0
        matched[hit, d] = True
        ignored[hit, d] = g_ignored[pick[hit]]
        taken[rows[hit], pick[hit]] = True
    out_of_range = (d_area < lo) | (d_area > hi)
    ignored |= ~matched & out_of_range[None, :]
    return matched, ignored, int((~g_ignored).sum())


def evaluate(gt, results, subset=None):
    """The 12 summary numbers for a COCO ground-truth dict and a results list."""
    images = sorted(set(subset) if subset else {im["id"] for im in gt["images"]})
    cats = sorted(c["id"] for c in gt["categories"])
    wanted = set(images)
    gts, dts = defaultdict(list), defaultdict(list)
    for a in gt["annotations"]:
        if a["image_id"] in wanted:
            gts[a["image_id"], a["category_id"]].append(a)
    for r in results:
        if r["image_id"] in wanted:
            dts[r["image_id"], r["category_id"]].append(r)
    K = len(cats)
    precision = -np.ones((10, 101, K, 4, 3))
    recall = -np.ones((10, K, 4, 3))
    for k, c in enumerate(cats):
        per_area = [[] for _ in AREAS]
        for img in images:
            g, d = gts[img, c], dts[img, c]
            if not g and not d:
                continue
            order = np.argsort([-x["score"] for x in d], kind="stable")[:100]
            d = [d[i] for i in order]
            db = np.array([x["bbox"] for x in d], float).reshape(-1, 4)
            gb = np.array([x["bbox"] for x in g], float).reshape(-1, 4)
            crowd = np.array([bool(x.get("iscrowd", 0)) for x in g], bool)
            g_area = np.array([x["area"] for x in g], float)
            scores = np.array([x["score"] for x in d], float)
            d_area = db[:, 2] * db[:, 3]
            for a, (lo, hi) in enumerate(AREAS):
                g_ignored = crowd | (g_area < lo) | (g_area > hi)
                perm = np.argsort(g_ignored, kind="stable")  # the order the greedy match walks
                ious = iou_matrix(db, gb[perm], crowd[perm])
                m, ig, n = match_image(ious, g_ignored[perm], crowd[perm], d_area, lo, hi)
                per_area[a].append((scores, m, ig, n))
        for a in range(len(AREAS)):
            entries = per_area[a]
            counted = sum(e[3] for e in entries)
            if not entries or counted == 0:
                continue
            for mi, md in enumerate(MAX_DETS):
                s = np.concatenate([e[0][:md] for e in entries])
                m = np.concatenate([e[1][:, :md] for e in entries], axis=1)
                ig = np.concatenate([e[2][:, :md] for e in entries], axis=1)
                o = np.argsort(-s, kind="stable")
                m, ig = m[:, o], ig[:, o]
                tp = np.cumsum(m & ~ig, axis=1).astype(float)
                fp = np.cumsum(~m & ~ig, axis=1).astype(float)
                for t in range(10):
                    n = tp.shape[1]
                    rc = tp[t] / counted
                    pr = tp[t] / (fp[t] + tp[t] + np.spacing(1))
                    recall[t, k, a, mi] = rc[-1] if n else 0.0
                    pr = np.maximum.accumulate(pr[::-1])[::-1] if n else pr
                    at = np.searchsorted(rc, REC_T, side="left")
                    q = np.zeros(101)
                    ok = at < n
                    q[ok] = pr[at[ok]]
                    precision[t, :, k, a, mi] = q

    def mean(x):
        x = x[x > -1]
        return float(np.mean(x)) if x.size else -1.0

    t50, t75 = np.where(IOU_T == 0.5)[0], np.where(IOU_T == 0.75)[0]
    ap = [mean(precision[:, :, :, 0, 2]), mean(precision[t50][:, :, :, 0, 2]), mean(precision[t75][:, :, :, 0, 2])]
    ap += [mean(precision[:, :, :, a, 2]) for a in (1, 2, 3)]
    ar = [mean(recall[:, :, 0, m]) for m in (0, 1, 2)] + [mean(recall[:, :, a, 2]) for a in (1, 2, 3)]
    return ap + ar


def make_case(n_images, boxes_per_image, seed):
    """A random COCO ground truth and results list with every hard case in it."""
    rng = np.random.default_rng(seed)
    cats = [{"id": c, "name": f"class{c}"} for c in (1, 2, 3, 4, 7)]  # 7: no ground truth
    images, anns, results = [], [], []
    for i in range(1, n_images + 1):
        images.append({"id": i * 3, "file_name": f"{i}.png", "width": 640, "height": 480})
    for im in images:
        if rng.random() < 0.1:  # no ground truth at all
            n_gt = 0
        else:
            n_gt = int(rng.integers(1, 2 * boxes_per_image))
        for _ in range(n_gt):
            r = rng.random()
            size = 32.0 if r < 0.1 else 96.0 if r < 0.2 else None  # exactly on the area borders
            if size is None:
                w, h = np.round(rng.uniform(4, 200, 2))
            else:
                w = h = size
            x, y = np.round(rng.uniform(0, 440, 2))
            crowd = int(rng.random() < 0.05)
            area = w * h if rng.random() < 0.6 else float(np.round(w * h * rng.uniform(0.4, 1.0), 2))
            anns.append({"id": len(anns) + 1, "image_id": im["id"], "category_id": int(rng.choice([1, 2, 3, 4])),
                         "bbox": [float(x), float(y), float(w), float(h)], "area": area, "iscrowd": crowd})
    for a in anns:  # detections near the ground truth, some duplicated, scores in 0.05 steps (ties)
        for _ in range(int(rng.choice([0, 1, 1, 1, 2]))):
            x, y, w, h = a["bbox"]
            jitter = rng.normal(0, 0.08, 4) * [w, h, w, h]
            box = [x + jitter[0], y + jitter[1], max(1.0, w + jitter[2]), max(1.0, h + jitter[3])]
            if rng.random() < 0.3:
                box = [float(np.round(v)) for v in box]
            results.append({"image_id": a["image_id"], "category_id": a["category_id"],
                            "bbox": [float(v) for v in box], "score": float(np.round(rng.uniform(0, 1) * 20) / 20)})
    for im in images:  # false positives, on every kind of image, some on the category without gt
        for _ in range(int(rng.integers(0, boxes_per_image))):
            w, h = rng.uniform(2, 150, 2)
            x, y = rng.uniform(0, 500, 2)
            results.append({"image_id": im["id"], "category_id": int(rng.choice([1, 2, 3, 4, 7])),
                            "bbox": [float(x), float(y), float(w), float(h)], "score": float(rng.uniform(0, 1))})
    for im in images[:: max(1, n_images // 5)]:  # > 100 detections on a few images
        for _ in range(130):
            x, y = rng.uniform(0, 400, 2)
            results.append({"image_id": im["id"], "category_id": 1, "bbox": [float(x), float(y), 40.0, 30.0],
                            "score": float(np.round(rng.uniform(0, 1), 1))})
    order = rng.permutation(len(results))
    results = [results[i] for i in order]
    return {"images": images, "categories": cats, "annotations": anns}, results


def run_timclr(gt_path, dt_path, out_path, *extra):
    r = subprocess.run([TIMCLR, "eval", "coco", "--gt", gt_path, "--dt", dt_path, "--out", out_path, *extra],
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"timclr eval coco failed ({r.returncode}):\n{r.stdout}{r.stderr}")
    with open(out_path) as f:
        return json.load(f)["pycocotools_stats"], r.stdout


NAMES = ["AP", "AP50", "AP75", "APs", "APm", "APl", "AR1", "AR10", "AR100", "ARs", "ARm", "ARl"]


def compare(label, got, want):
    bad = [f"{n}: timclr {g:.9f} reference {w:.9f}" for n, g, w in zip(NAMES, got, want) if abs(g - w) > 1e-6]
    if bad:
        sys.exit(f"{label}: disagrees with the reference:\n" + "\n".join(bad))
    print(f"{label}: all 12 numbers agree to 1e-6: " + " ".join(f"{n}={w:.4f}" for n, w in zip(NAMES, want)))


def main():
    gt, results = make_case(500, 8, seed=7)
    with tempfile.TemporaryDirectory(prefix="timclr-coco-eval-") as tmp:
        gt_path, dt_path = os.path.join(tmp, "gt.json"), os.path.join(tmp, "dt.json")
        with open(gt_path, "w") as f:
            json.dump(gt, f)
        with open(dt_path, "w") as f:
            json.dump(results, f)
        got, stdout = run_timclr(gt_path, dt_path, os.path.join(tmp, "m.json"))
        want = evaluate(gt, results)
        compare(f"{len(gt['images'])} images, {len(gt['annotations'])} gt, {len(results)} detections", got, want)
        if "Average Precision  (AP) @[ IoU=0.50:0.95 | area=   all | maxDets=100 ] = " not in stdout:
            sys.exit("the summary lacks pycocotools' first line:\n" + stdout)
        if any(not 0 <= v <= 1 for v in want[:6] if v != -1) or want[0] in (0, 1, -1):
            sys.exit(f"the random case is degenerate: {want}")
        subset = [im["id"] for im in gt["images"][::7]]
        got, _ = run_timclr(gt_path, dt_path, os.path.join(tmp, "s.json"), "--image-ids", ",".join(map(str, subset)))
        compare(f"subset of {len(subset)} images", got, evaluate(gt, results, subset))


if __name__ == "__main__":
    main()
