"""Costmap speed: CostmapExtractor per 160x128 image (resize and threshold included) and the
network up to conv6 alone, per preset, single images as in the 50 Hz loop. Medians.

    python benches/bench_costmap.py [--threads 2] [--calls 200]
"""

import argparse
import time

import numpy as np
import torch

from airl.learning import NetConfig, PanNet
from airl.learning.costmap import BINARIZE, CostmapExtractor
from airl.learning.lrp import backward_heatmap


def median_ms(fn, calls):
    for _ in range(10):
        fn()
    times = []
    for _ in range(calls):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * float(np.median(times)), 1e3 * float(np.percentile(times, 99))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--calls", type=int, default=200)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    image = np.random.default_rng(0).integers(0, 256, (128, 160, 3), dtype=np.uint8)
    print(f"torch {torch.__version__}, {args.threads} threads, median (p99) over {args.calls} calls")
    print("| preset | what | ms per image |")
    print("| --- | --- | --- |")
    for preset in ("cpu", "paper"):
        torch.manual_seed(0)
        net = PanNet(NetConfig.preset(preset))
        for rule in BINARIZE:
            ex = CostmapExtractor(net, layer="conv6", binarize=rule)
            m, p = median_ms(lambda: ex(image), args.calls)
            print(f"| {preset} | CostmapExtractor conv6, {rule} | {m:.2f} ({p:.2f}) |")
        x = net.normalize(torch.from_numpy(image)[None]).contiguous(memory_format=torch.channels_last)

        def conv6():
            with torch.inference_mode():
                net.features(x, "conv6")

        m, p = median_ms(conv6, args.calls)
        print(f"| {preset} | network up to conv6 only | {m:.2f} ({p:.2f}) |")
        s = torch.zeros(1, 4)
        xi = torch.from_numpy(image)[None].permute(0, 3, 1, 2)
        m, p = median_ms(lambda: backward_heatmap(net, xi, s, "conv6"), max(20, args.calls // 5))
        print(f"| {preset} | LRP backward heatmap at conv6 | {m:.2f} ({p:.2f}) |")


if __name__ == "__main__":
    main()
