"""The Python side of benchmarks/detector_vs_python.sh: MYOLOv4 in plain PyTorch
(scripts/timclr_detector.py, the weights `timclr bench detector --save-weights` wrote), timed the
way `timclr bench detector` times the C++ network, on the same libtorch.

    /usr/bin/python3 benchmarks/detector_python.py --weights W.pt --size 416 --batch 1,8 --threads 2 [--train-step]

Inference: forward + decode + NMS (detection preset) per batch, under torch.no_grad(), NCHW as
eager PyTorch runs it. --train-step: train mode, forward + a stand-in loss (the mean of every
squared map) + backward, the network's cost without the YOLO loss (the C++ side does the same).
Prints the lines bench detector prints."""
import argparse
import os
import resource
import sys
import time

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
import timclr_detector as td  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--weights", required=True)
    ap.add_argument("--size", type=int, default=416)
    ap.add_argument("--batch", default="1,8")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--iterations", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--train-step", action="store_true")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    model, meta = td.load(a.weights)
    nms = td.nms_preset(meta, "detection")
    what = "forward + stand-in loss + backward" if a.train_step else "forward + decode + NMS"
    print(f"PyTorch {torch.__version__} MYOLOv4 {meta['modality']} width {meta['width']} at {a.size} px, "
          f"{torch.get_num_threads()} threads, {a.iterations} timed passes ({what})")
    if a.train_step:
        model.train()
    for b in (int(x) for x in a.batch.split(",")):
        torch.manual_seed(0)
        rgb, depth = torch.rand(b, 3, a.size, a.size), torch.rand(b, 1, a.size, a.size)
        ms = []
        for i in range(a.warmup + a.iterations):
            t0 = time.perf_counter()
            if a.train_step:
                model.zero_grad(set_to_none=True)
                maps = model(rgb, depth)
                loss = sum((m * m).mean() for m in maps)
                loss.backward()
            else:
                with torch.no_grad():
                    rows = td.decode(model(rgb, depth), meta)
                    for k in range(b):
                        td.select(rows[k], **nms)
            if i >= a.warmup:
                ms.append(1000 * (time.perf_counter() - t0))
        ms.sort()
        at = lambda q: ms[min(len(ms) - 1, int(q * len(ms)))]  # noqa: E731
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"batch {b}: {1000 * b * len(ms) / sum(ms):.1f} images/s, latency p50 {at(0.5):.1f} ms, "
              f"p99 {at(0.99):.1f} ms per batch, peak RSS {rss:.1f} MiB")


if __name__ == "__main__":
    main()
