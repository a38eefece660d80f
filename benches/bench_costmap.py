"""Costmap speed: CostmapExtractor per 160x128 image (resize and threshold included) at conv6 (the
paper's layer), pool3 and conv4+pool3 (AIRL's), the network up to conv6 alone, the LRP heatmap
and one training step (batch 64, L1, Adam), per preset, single images as in the 50 Hz loop.
Medians.

    python benches/bench_costmap.py [--threads 2] [--calls 200] [--markdown docs/results/bench_costmap.md]
"""

import argparse
import platform
import time
from pathlib import Path

import numpy as np
import torch

from airl.learning import NetConfig, PanNet
from airl.learning.binarize import BINARIZE
from airl.learning.costmap import CostmapExtractor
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
    ap.add_argument("--markdown", help="also write the table here")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    image = np.random.default_rng(0).integers(0, 256, (128, 160, 3), dtype=np.uint8)
    lines = [f"torch {torch.__version__}, {args.threads} threads, {platform.processor() or platform.machine()}; "
             f"median (p99) over {args.calls} calls", "", "| preset | what | ms |", "| --- | --- | --- |"]

    def row(text: str) -> None:
        lines.append(text)
        print(text, flush=True)

    for line in lines:
        print(line)
    for preset in ("cpu", "paper"):
        torch.manual_seed(0)
        net = PanNet(NetConfig.preset(preset))
        for layer in ("conv6", "pool3", "conv4+pool3"):
            for rule in BINARIZE:
                ex = CostmapExtractor(net, layer=layer, binarize=rule)
                m, p = median_ms(lambda: ex(image), args.calls)
                row(f"| {preset} | CostmapExtractor {layer}, {rule}, per image | {m:.2f} ({p:.2f}) |")
        x = net.normalize(torch.from_numpy(image)[None]).contiguous(memory_format=torch.channels_last)

        def conv6():
            with torch.inference_mode():
                net.features(x, "conv6")

        m, p = median_ms(conv6, args.calls)
        row(f"| {preset} | network up to conv6 only, per image | {m:.2f} ({p:.2f}) |")
        s = torch.zeros(1, 4)
        xi = torch.from_numpy(image)[None].permute(0, 3, 1, 2)
        m, p = median_ms(lambda: backward_heatmap(net, xi, s, "conv6"), max(20, args.calls // 5))
        row(f"| {preset} | LRP backward heatmap at conv6, per image | {m:.2f} ({p:.2f}) |")
        row(f"| {preset} | training step, batch 64 (L1, Adam) | {train_step_ms(net, max(3, args.calls // 40)):.0f} |")
    if args.markdown:
        Path(args.markdown).write_text("\n".join(lines) + "\n")


def train_step_ms(net, steps: int) -> float:
    """One optimiser step as `airl train` takes it: a batch of 64 images and wheel speeds."""
    net.train()
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    gen = torch.Generator().manual_seed(0)
    images = torch.randint(0, 256, (64, 128, 160, 3), dtype=torch.uint8, generator=gen)
    speeds, target = torch.rand(64, 4, generator=gen) * 250, torch.rand(64, 2, generator=gen) * 2 - 1
    times = []
    for _ in range(steps + 1):
        t = time.perf_counter()
        opt.zero_grad()
        torch.nn.functional.l1_loss(net(images, speeds), target).backward()
        opt.step()
        times.append(time.perf_counter() - t)
    net.eval()
    return 1e3 * float(np.median(times[1:]))


if __name__ == "__main__":
    main()
