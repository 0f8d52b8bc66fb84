#!/usr/bin/python3
"""The MoCo v3 augmentation in torchvision, for comparison with bench_views.

Views per second per core of moco-v3's augmentation1 / augmentation2 (main_moco.py, with the
PIL GaussianBlur and Solarize of moco/loader.py) on 455 x 256 RGB frames, RGB only (torchvision
has no joint RGB-D transform), ending in ToTensor + Normalize like the C++ path. One thread.
Run with Debian's python3-torchvision:  /usr/bin/python3 benchmarks/views_torchvision.py [views]
"""
import random
import resource
import sys
import time

import numpy as np
import torch
from PIL import Image, ImageFilter, ImageOps
from torchvision import transforms


class GaussianBlur:
    """moco/loader.py: PIL blur with sigma ~ U(0.1, 2.0)."""

    def __init__(self, sigma=(0.1, 2.0)):
        self.sigma = sigma

    def __call__(self, x):
        return x.filter(ImageFilter.GaussianBlur(radius=random.uniform(self.sigma[0], self.sigma[1])))


class Solarize:
    def __call__(self, x):
        return ImageOps.solarize(x)


def recipe(blur_p, solarize_p, crop_min=0.08):
    normalize = transforms.Normalize(mean=[0.485, 0.456, 0.406], std=[0.229, 0.224, 0.225])
    steps = [
        transforms.RandomResizedCrop(224, scale=(crop_min, 1.0)),
        transforms.RandomApply([transforms.ColorJitter(0.4, 0.4, 0.2, 0.1)], p=0.8),
        transforms.RandomGrayscale(p=0.2),
        transforms.RandomApply([GaussianBlur([0.1, 2.0])], p=blur_p),
    ]
    if solarize_p > 0:
        steps.append(transforms.RandomApply([Solarize()], p=solarize_p))
    steps += [transforms.RandomHorizontalFlip(), transforms.ToTensor(), normalize]
    return transforms.Compose(steps)


def frames(count, rng):
    """Smooth random colour fields like bench_views' synthetic source."""
    out = []
    for _ in range(count):
        coarse = Image.fromarray(rng.integers(0, 256, size=(16, 28, 3), dtype=np.uint8))
        out.append(coarse.resize((455, 256), Image.BICUBIC))
    return out


def main():
    views = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    torch.set_num_threads(1)
    random.seed(0)
    torch.manual_seed(0)
    images = frames(64, np.random.default_rng(7))
    view1, view2 = recipe(1.0, 0.0), recipe(0.1, 0.2)
    for image in images[:8]:  # warm-up
        view1(image), view2(image)
    cpu0 = resource.getrusage(resource.RUSAGE_SELF)
    t0 = time.perf_counter()
    for i in range(views // 2):
        image = images[i % len(images)]
        view1(image)
        view2(image)
    wall = time.perf_counter() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_SELF)
    cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
    done = 2 * (views // 2)
    print(f"torchvision {__import__('torchvision').__version__} MoCo v3 RGB views, 1 thread: "
          f"{done / wall:.0f} views/s wall; {done / cpu:.0f} views per CPU-second "
          f"(cpu {cpu:.2f} s, wall {wall:.2f} s, {done} views)")


if __name__ == "__main__":
    main()
