#!/usr/bin/python3
"""A careful single-process Python baseline of `timclr pairs build`, for pairs_vs_python.sh.

For each sample of a C++-built cache it builds the same pairs (sample, t1, t2 read from the
cache's shards) the straightforward way: cv2.VideoCapture read sequentially up to the last
needed frame, cv2.resize + cvtColor of the needed frames, cv2.imread of the depth PNGs resized
with nearest neighbour (no registration warp: the baseline is given that for free), and h5py
with the same layout (one pair per chunk, shuffle + gzip at the same level). Prints pairs/s.

usage: pairs_python_baseline.py CATALOG_JSON CACHE_DIR OUT_H5 [DEFLATE_LEVEL]
"""
import json
import os
import sys
import time
from collections import OrderedDict

import cv2
import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
import pair_cache  # noqa: E402


def read_frames(video, wanted, size):
    cap = cv2.VideoCapture(video)
    frames, index, last = {}, 0, max(wanted)
    while index <= last:
        ok, bgr = cap.read()
        if not ok:
            raise RuntimeError(f"{video}: frame {index}: cannot read")
        if index in wanted:
            frames[index] = cv2.cvtColor(cv2.resize(bgr, size, interpolation=cv2.INTER_AREA), cv2.COLOR_BGR2RGB)
        index += 1
    cap.release()
    return frames


def main():
    catalog_path, cache, out = sys.argv[1:4]
    level = int(sys.argv[4]) if len(sys.argv) > 4 else 1
    with open(catalog_path) as f:
        catalog = json.load(f)
    root = catalog["root"]
    entries = {e["id"]: e for e in catalog["samples"]}
    parameters = pair_cache.manifest(cache)["parameters"]
    height, width = parameters["height"], parameters["width"]
    pairs = list(pair_cache.pairs(cache))
    by_sample = OrderedDict()
    for p in pairs:
        by_sample.setdefault(p[0], []).append(p)

    start = time.perf_counter()
    with h5py.File(out, "w") as h5:
        n = len(pairs)
        rgb = h5.create_dataset("rgb", (n, 2, height, width, 3), np.uint8, chunks=(1, 2, height, width, 3),
                                shuffle=True, compression="gzip", compression_opts=level)
        depth = h5.create_dataset("depth", (n, 2, height, width), np.uint16, chunks=(1, 2, height, width),
                                  shuffle=True, compression="gzip", compression_opts=level)
        row = 0
        for sample, sample_pairs in by_sample.items():
            e = entries[sample]
            wanted = sorted({t for _, a, b in sample_pairs for t in (a, b)})
            frames = read_frames(os.path.join(root, e["rgb"]), set(wanted), (width, height))
            depths = {}
            for t in wanted:
                png = os.path.join(root, e["depth_dir"], e["depth_pattern"] % (t + 1))
                d = cv2.imread(png, cv2.IMREAD_UNCHANGED)
                depths[t] = cv2.resize(d, (width, height), interpolation=cv2.INTER_NEAREST)
            for _, a, b in sample_pairs:
                rgb[row] = np.stack([frames[a], frames[b]])
                depth[row] = np.stack([depths[a], depths[b]])
                row += 1
    seconds = time.perf_counter() - start
    print(f"python baseline: {len(pairs)} pairs in {seconds:.2f} s = {len(pairs) / seconds:.2f} pairs/s "
          f"({os.path.getsize(out) / len(pairs):.0f} bytes/pair)")


if __name__ == "__main__":
    main()
