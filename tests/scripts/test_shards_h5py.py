#!/usr/bin/python3
"""h5py reads a pair cache unaided (schemas/pair-shards.md) and sees what the C++ reader sees.

Runs under /usr/bin/python3 because h5py comes from Debian's python3-h5py."""
import json
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

TIMCLR = os.environ.get("TIMCLR", "timclr")


def run(*args):
    subprocess.run([TIMCLR, *args], check=True, stdout=subprocess.DEVNULL)


def main():
    with tempfile.TemporaryDirectory(prefix="timclr-h5py-") as tmp:
        root, cache, dump = (os.path.join(tmp, d) for d in ("ntu", "cache", "dump"))
        run("synth", "ntu", "--out", root, "--samples", "3", "--frames", "60", "--size", "320x180")
        run("pairs", "build", "--root", root, "--out", cache, "--size", "64", "--delta-t", "20",
            "--pairs-per-video", "2", "--shard-pairs", "4", "--threads", "2")
        with open(os.path.join(cache, "manifest.json")) as f:
            manifest = json.load(f)
        failures = []
        shard = manifest["shards"][0]
        with h5py.File(os.path.join(cache, shard["file"]), "r") as h5:
            n, h, w = h5["rgb"].shape[0], int(h5.attrs["height"]), int(h5.attrs["width"])
            if h5["rgb"].shape != (shard["pairs"], 2, h, w, 3) or h5["rgb"].dtype != np.uint8:
                failures.append(f"rgb has shape {h5['rgb'].shape} {h5['rgb'].dtype}")
            if h5["depth"].shape != (n, 2, h, w) or h5["depth"].dtype != np.uint16:
                failures.append(f"depth has shape {h5['depth'].shape} {h5['depth'].dtype}")
            if h5["rgb"].chunks != (1, 2, h, w, 3):
                failures.append(f"rgb chunks {h5['rgb'].chunks}, expected one pair per chunk")
            rgb, depth = h5["rgb"][0], h5["depth"][0]
            keys = ("t1", "t2", "setup", "camera", "performer", "replication", "action", "plan_pair")
            meta = {k: h5[k][0] for k in keys}
            sample = h5["sample"][0].decode()
            if h5["plan_pair"].dtype != np.int64 or list(h5["plan_pair"][:]) != list(range(n)):
                failures.append(f"plan_pair of the first shard is {h5['plan_pair'][:]}, expected 0..{n - 1}")
            if int(h5.attrs["delta_t"]) != 20 or h5.attrs["mode"].decode() != "combined":
                failures.append("attributes delta_t / mode do not match the build")
        run("pairs", "dump", cache, "--pair", "0", "--out", dump)
        with open(os.path.join(dump, "pair.json")) as f:
            ref = json.load(f)
        ref_rgb = np.fromfile(os.path.join(dump, "rgb.u8"), dtype=np.uint8).reshape(2, h, w, 3)
        ref_depth = np.fromfile(os.path.join(dump, "depth.u16"), dtype=np.uint16).reshape(2, h, w)
        if not np.array_equal(rgb, ref_rgb):
            failures.append("rgb of pair 0 differs between h5py and the C++ reader")
        if not np.array_equal(depth, ref_depth):
            failures.append("depth of pair 0 differs between h5py and the C++ reader")
        if sample != ref["sample"]:
            failures.append(f"sample {sample} != {ref['sample']}")
        for key, value in meta.items():
            if int(value) != ref[key]:
                failures.append(f"{key} {value} != {ref[key]}")
        if rgb.max() == 0:
            failures.append("rgb of pair 0 is all zero")
        for f in failures:
            print("FAIL:", f)
        print("ok" if not failures else f"{len(failures)} failures")
        return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
