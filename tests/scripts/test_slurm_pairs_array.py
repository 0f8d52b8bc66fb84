#!/usr/bin/python3
"""A 3-task Slurm array build through scripts/slurm/pairs-array.sbatch and pairs-merge.sbatch,
run as plain scripts with the Slurm variables set by hand, gives the pairs of a one-machine build
(same samples, frame indices and pixels in the same order; read with h5py).

Runs under /usr/bin/python3 because h5py comes from Debian's python3-h5py."""
import os
import subprocess
import sys
import tempfile

import numpy as np

TIMCLR = os.environ.get("TIMCLR", "timclr")
SOURCE = os.environ.get("TIMCLR_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(SOURCE, "scripts"))
import pair_cache  # noqa: E402

PAIRS_ARGS = "--size 64 --delta-t 20 --pairs-per-video 2 --shard-pairs 3"


def main():
    with tempfile.TemporaryDirectory(prefix="timclr-slurm-") as tmp:
        ntu, out, single = (os.path.join(tmp, d) for d in ("ntu", "out", "single"))
        subprocess.run([TIMCLR, "synth", "ntu", "--out", ntu, "--samples", "5", "--frames", "60", "--size", "320x180"],
                       check=True, stdout=subprocess.DEVNULL)
        subprocess.run([TIMCLR, "pairs", "build", "--root", ntu, "--out", single, *PAIRS_ARGS.split()], check=True,
                       stdout=subprocess.DEVNULL)
        base = dict(os.environ, TIMCLR=TIMCLR, NTU=ntu, OUT=out, PAIRS_ARGS=PAIRS_ARGS)
        for task in range(3):  # what `sbatch --array=0-2` would start, one after another here
            env = dict(base, SLURM_ARRAY_TASK_ID=str(task), SLURM_ARRAY_TASK_MIN="0", SLURM_ARRAY_TASK_COUNT="3",
                       SLURM_CPUS_PER_TASK="1")
            subprocess.run(["bash", os.path.join(SOURCE, "scripts/slurm/pairs-array.sbatch")], env=env, check=True,
                           stdout=subprocess.DEVNULL)
        subprocess.run(["bash", os.path.join(SOURCE, "scripts/slurm/pairs-merge.sbatch")], env=dict(base, WORKERS="3"),
                       check=True, stdout=subprocess.DEVNULL)
        failures = []
        workers = [len(list(pair_cache.pairs(os.path.join(out, f"worker-{i}")))) for i in range(3)]
        if min(workers) == 0:
            failures.append(f"a worker built no pairs ({workers}): the test does not split the plan")
        a = list(pair_cache.pairs(single, frames=True))
        b = list(pair_cache.pairs(os.path.join(out, "cache"), frames=True))
        if len(a) != len(b):
            failures.append(f"{len(b)} merged pairs, {len(a)} in the one-machine build")
        for i, (x, y) in enumerate(zip(a, b)):
            if x[:3] != y[:3]:
                failures.append(f"pair {i}: {y[:3]} merged, {x[:3]} one-machine")
            elif not (np.array_equal(x[3], y[3]) and np.array_equal(x[4], y[4])):
                failures.append(f"pair {i} ({x[0]}): pixels differ")
        for f in failures[:10]:
            print("FAIL:", f)
        print(f"ok: {len(a)} pairs, workers {workers}" if not failures else f"{len(failures)} failures")
        return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
