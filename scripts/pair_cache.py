"""Reads a timclr pair cache with h5py alone (the layout is schemas/pair-shards.md).

    import sys; sys.path.insert(0, "scripts")
    import pair_cache
    for sample, t1, t2, rgb, depth in pair_cache.pairs("cache", frames=True): ...

Runs under /usr/bin/python3 (h5py from Debian's python3-h5py)."""
import json
import os

import h5py


def manifest(cache):
    """The cache's manifest.json, parsed."""
    with open(os.path.join(cache, "manifest.json"), encoding="utf-8") as f:
        return json.load(f)


def pairs(cache, frames=False):
    """Every pair of the cache in manifest order: (sample, t1, t2), and with `frames` also
    rgb [2, H, W, 3] uint8 and depth [2, H, W] uint16 (native order, t1 then t2)."""
    for shard in manifest(cache)["shards"]:
        with h5py.File(os.path.join(cache, shard["file"]), "r") as h5:
            samples, t1, t2 = h5["sample"][:], h5["t1"][:], h5["t2"][:]
            for i, (s, a, b) in enumerate(zip(samples, t1, t2)):
                if frames:
                    yield s.decode(), int(a), int(b), h5["rgb"][i], h5["depth"][i]
                else:
                    yield s.decode(), int(a), int(b)
