#!/usr/bin/python3
"""What a `synth ntu` tree holds for TimCLR to learn from, measured from its files alone.

Usage: synth_ntu_stats.py ROOT [--label NAME] [--delta-t 50] [--json OUT]

Reads the videos (OpenCV), the depth frames, the skeletons and synth_truth.json of ROOT and
prints one table row per measure:
  - thumbnail retrieval: the 8x8 RGB thumbnail of frame t of each video, matched against the
    t + delta-t frames of every video; top-1 = the nearest is its own video's (chance 1/videos).
    High means the pair's two frames are nearly the same picture.
  - silhouette IoU of the masked depth between t and t + delta-t within a video, and between two
    different videos at the same t.
  - pose change: mean joint displacement (m) between t and t + delta-t after removing the
    pelvis translation (skeletons, first body), over every t (step 5) a cache could draw.
  - valid-depth fraction of the unmasked depth (nturgb+d_depth) frames; n/a when not written.
  - subject distance: camera z of the pelvis at frame 0 (skeletons): min, max, std.
  - subject yaw to the camera: the angle of the shoulder line in the camera's x-z plane
    (skeletons), its spread across videos; camera yaws from the truth file where it has them.
  - appearance: an RGB histogram of the body's pixels (masked depth mapped to colour through
    the known depth->colour map) per video; L1 distance within one performer (videos of other
    setups or cameras) against across performers, and top-1 performer retrieval.
"""
import argparse
import glob
import json
import math
import os
import sys

import cv2
import numpy as np


def read_frames(path):
    cap = cv2.VideoCapture(path)
    frames = []
    while True:
        ok, f = cap.read()
        if not ok:
            break
        frames.append(f[:, :, ::-1])  # RGB
    return frames


def read_skeleton_first_body(path):
    """Joints (frames x 25 x 3, camera space) of the first body of each frame."""
    with open(path) as f:
        tokens = f.read().split("\n")
    i = 0
    n = int(tokens[i]); i += 1
    frames = []
    for _ in range(n):
        bodies = int(tokens[i]); i += 1
        joints = None
        for b in range(bodies):
            i += 1  # body info line
            count = int(tokens[i]); i += 1
            js = []
            for _ in range(count):
                js.append([float(v) for v in tokens[i].split()[:3]]); i += 1
            if b == 0:
                joints = js
        frames.append(joints)
    return frames


def thumb(img):
    return cv2.resize(img, (8, 8), interpolation=cv2.INTER_AREA).astype(np.float32).ravel()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("root")
    ap.add_argument("--label", default="")
    ap.add_argument("--delta-t", type=int, default=50)
    ap.add_argument("--json")
    a = ap.parse_args()
    root = a.root
    truth = json.load(open(os.path.join(root, "synth_truth.json")))
    scale = truth["rgb_size"][0] / 1920.0
    maps = {k: np.array(v) for k, v in truth["depth_to_color"].items()}
    samples = [s for s in truth["samples"] if not s["defects"]]
    dt = a.delta_t
    rows = {}
    vids = []
    for s in samples:
        sid = s["id"]
        frames = read_frames(os.path.join(root, "nturgb+d_rgb", sid + "_rgb.avi"))
        if len(frames) < dt + 2:
            continue
        t = (len(frames) - dt - 1) // 2
        masked_dir = os.path.join(root, "nturgb+d_depth_masked", sid)
        full_dir = os.path.join(root, "nturgb+d_depth", sid)

        def depth(k, masked=True):
            d = masked_dir if masked else full_dir
            name = ("MDepth-%08d.png" if masked else "Depth-%08d.png") % (k + 1)
            p = os.path.join(d, name)
            return cv2.imread(p, cv2.IMREAD_UNCHANGED) if os.path.exists(p) else None

        skel_path = os.path.join(root, "nturgb+d_skeletons", sid + ".skeleton")
        skel = read_skeleton_first_body(skel_path) if os.path.exists(skel_path) else None
        vids.append(dict(id=sid, performer=int(sid[9:12]), setup=int(sid[1:4]), camera=int(sid[5:8]),
                         rgb_t=frames[t], rgb_u=frames[t + dt], dm_t=depth(t), dm_u=depth(t + dt),
                         full_t=depth(t, False), skel=skel, t=t, map=maps[sid[:8]], truth=s))
    n = len(vids)
    if n < 2:
        sys.exit("synth_ntu_stats: fewer than 2 clean videos of %d+ frames in %s" % (dt + 2, root))
    # Thumbnail retrieval of the natural pair.
    q = np.stack([thumb(v["rgb_t"]) for v in vids])
    g = np.stack([thumb(v["rgb_u"]) for v in vids])
    d2 = ((q[:, None, :] - g[None, :, :]) ** 2).sum(-1)
    rows["thumbnail top-1 of t+dt (chance %.3f)" % (1 / n)] = float((d2.argmin(1) == np.arange(n)).mean())
    # Silhouette IoU.
    def iou(a_, b_):
        a_, b_ = a_ > 0, b_ > 0
        u = (a_ | b_).sum()
        return (a_ & b_).sum() / u if u else 0.0
    within = [iou(v["dm_t"], v["dm_u"]) for v in vids if v["dm_t"] is not None and v["dm_u"] is not None]
    across = [iou(vids[i]["dm_t"], vids[(i + 1) % n]["dm_t"]) for i in range(n) if vids[i]["dm_t"] is not None]
    rows["silhouette IoU t vs t+dt, same video"] = float(np.mean(within))
    rows["silhouette IoU, two videos at t"] = float(np.mean(across))
    # Pose change without the translation.
    # Pose change over the pairs a cache draws: every t (step 5) with t + dt in the clip.
    moves, video_moves = [], []
    for v in vids:
        sk = v["skel"]
        if not sk:
            continue
        here = []
        for t0 in range(0, len(sk) - dt, 5):
            if sk[t0] and sk[t0 + dt]:
                p0 = np.array(sk[t0]); p1 = np.array(sk[t0 + dt])
                here.append(float(np.linalg.norm((p0 - p0[0]) - (p1 - p1[0]), axis=1).mean()))
        moves += here
        if here:
            video_moves.append(max(here))
    rows["pose change t vs t+dt (mean joint m, all t)"] = float(np.mean(moves)) if moves else float("nan")
    rows["pairs with pose change > 0.10 m"] = float(np.mean([m > 0.10 for m in moves])) if moves else float("nan")
    rows["videos with a pair > 0.10 m"] = float(np.mean([m > 0.10 for m in video_moves])) if video_moves else float("nan")
    # Unmasked depth.
    full = [v["full_t"] for v in vids if v["full_t"] is not None]
    rows["valid pixels of unmasked depth"] = float(np.mean([(f > 0).mean() for f in full])) if full else float("nan")
    # Subject distance and yaw to the camera.
    dist, yaw = [], []
    for v in vids:
        sk = v["skel"]
        if sk and sk[0]:
            j = np.array(sk[0])
            dist.append(j[0, 2])
            sh = j[8] - j[4]  # shoulder left -> right
            yaw.append(math.degrees(math.atan2(sh[2], sh[0])))
    rows["subject distance min (m)"] = float(np.min(dist))
    rows["subject distance max (m)"] = float(np.max(dist))
    rows["subject distance std (m)"] = float(np.std(dist))
    # Circular spread: sqrt(-2 ln R) of the angles' mean resultant length R.
    ang = np.radians(np.array(yaw))
    R = math.hypot(np.cos(ang).mean(), np.sin(ang).mean())
    rows["subject yaw to camera, circular std (deg)"] = math.degrees(math.sqrt(-2 * math.log(max(R, 1e-12))))
    cams = [v["truth"]["camera"]["yaw_deg"] for v in vids if "camera" in v["truth"]]
    rows["camera yaw std (deg, truth)"] = float(np.std(cams)) if cams else 0.0
    rows["setups seen"] = float(len({v["setup"] for v in vids}))
    # Appearance of the body: a 6x6x6 histogram of its colour pixels at one brightness.
    hists = []
    for v in vids:
        m = v["dm_t"]
        body = cv2.erode((m > 0).astype(np.uint8), np.ones((3, 3), np.uint8)) if m is not None else None
        ys, xs = np.nonzero(body) if body is not None else (np.array([]), np.array([]))
        A = v["map"]
        cx = ((A[0, 0] * xs + A[0, 1] * ys + A[0, 2]) + 0.5) * scale - 0.5
        cy = ((A[1, 0] * xs + A[1, 1] * ys + A[1, 2]) + 0.5) * scale - 0.5
        img = v["rgb_t"]
        ok = (cx >= 0) & (cy >= 0) & (cx < img.shape[1] - 0.5) & (cy < img.shape[0] - 0.5)
        px = img[np.round(cy[ok]).astype(int), np.round(cx[ok]).astype(int)].astype(np.float32)
        if len(px):
            px = np.clip(px * (128 / max(px.mean(), 1)), 0, 255)
            h = np.histogramdd(px, bins=(6, 6, 6), range=((0, 256),) * 3)[0].ravel()
        else:
            h = np.zeros(216)
        hists.append(h / max(h.sum(), 1))
    H = np.stack(hists)
    D = np.abs(H[:, None, :] - H[None, :, :]).sum(-1)
    same, other, hits, asked = [], [], 0, 0
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            if vids[i]["performer"] == vids[j]["performer"]:
                if vids[i]["setup"] != vids[j]["setup"] or vids[i]["camera"] != vids[j]["camera"]:
                    same.append(D[i, j])
            else:
                other.append(D[i, j])
        if any(vids[k]["performer"] == vids[i]["performer"] for k in range(n) if k != i):
            asked += 1
            order = [k for k in np.argsort(D[i]) if k != i]
            hits += vids[order[0]]["performer"] == vids[i]["performer"]
    rows["appearance L1, same performer (other video)"] = float(np.mean(same)) if same else float("nan")
    rows["appearance L1, other performers"] = float(np.mean(other))
    rows["performer top-1 by appearance"] = hits / asked if asked else float("nan")
    rows["videos"] = float(n)
    label = a.label or os.path.basename(os.path.normpath(root))
    print("| measure | %s |" % label)
    print("|---|---|")
    for k, v in rows.items():
        print("| %s | %s |" % (k, "n/a" if v != v else ("%.3f" % v if abs(v) < 100 else "%.0f" % v)))
    if a.json:
        json.dump({"label": label, "rows": rows}, open(a.json, "w"), indent=1)


if __name__ == "__main__":
    main()
