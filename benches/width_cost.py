"""What a wider network costs: per width, AIRL's costmap stage (the extractor at pool3, one
image, one torch thread) and one training step (batch 64, L1, Adam), timed in turns so that
each width's median is taken beside the others'.

    python benches/width_cost.py --widths 0.25 0.5 1.0 --markdown docs/results/width_cost.md
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from _report import emit


def measure(widths: list[float], calls: int, steps: int, train_threads: int) -> list[dict]:
    import numpy as np
    import torch

    from airl.learning.costmap import CostmapExtractor
    from airl.learning.network import NetConfig, PanNet

    torch.manual_seed(0)
    nets = {w: PanNet(NetConfig(width=w)) for w in widths}
    extractors = {w: CostmapExtractor(nets[w]) for w in widths}
    image = np.random.default_rng(0).integers(0, 256, (128, 160, 3), dtype=np.uint8)
    batch = torch.from_numpy(np.random.default_rng(1).integers(0, 256, (64, 128, 160, 3), dtype=np.uint8))
    speeds, labels = torch.rand(64, 4) * 50, torch.rand(64, 2) * 2 - 1
    opts = {w: torch.optim.Adam(nets[w].parameters(), lr=1e-3) for w in widths}
    costmap = {w: [] for w in widths}
    step = {w: [] for w in widths}
    torch.set_num_threads(1)
    for w in widths:  # warm up
        extractors[w](image)
    for _ in range(calls):
        for w in widths:
            t = time.perf_counter()
            extractors[w](image)
            costmap[w].append(time.perf_counter() - t)
    torch.set_num_threads(train_threads)
    for k in range(steps + 1):
        for w in widths:
            t = time.perf_counter()
            loss = (nets[w](batch, speeds) - labels).abs().mean()
            opts[w].zero_grad()
            loss.backward()
            opts[w].step()
            if k:  # the first step allocates
                step[w].append(time.perf_counter() - t)
    rows = []
    for w in widths:
        params = sum(p.numel() for p in nets[w].parameters())
        rows.append({"width": w, "params": params, "costmap_ms": statistics.median(costmap[w]) * 1e3,
                     "step_ms": statistics.median(step[w]) * 1e3})
    return rows


def markdown(rows: list[dict], train_threads: int, calls: int, steps: int) -> str:
    base = rows[0]
    lines = ["| width | parameters | costmap stage, 1 thread (p50) | vs first | training step, batch 64, "
             f"{train_threads} threads (p50) | vs first | 282 steps (an epoch of A20k's training split, steps alone) |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['width']} | {r['params'] / 1e6:.2f} M | {r['costmap_ms']:.2f} ms | {r['costmap_ms'] / base['costmap_ms']:.1f}x | "
                     f"{r['step_ms']:.0f} ms | {r['step_ms'] / base['step_ms']:.1f}x | {r['step_ms'] * 282 / 60e3:.1f} min |")
    return "\n".join(lines) + f"\n\nMedians of {calls} costmaps and {steps} steps per width, taken in turns.\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--widths", type=float, nargs="+", default=[0.25, 0.5, 1.0])
    p.add_argument("--calls", type=int, default=200, help="costmaps per width (default 200)")
    p.add_argument("--steps", type=int, default=8, help="training steps per width (default 8)")
    p.add_argument("--threads", type=int, default=2, help="torch threads for the training steps (default 2)")
    p.add_argument("--markdown", help="write the table here (default: print it)")
    args = p.parse_args(argv)
    return emit(markdown(measure(args.widths, args.calls, args.steps, args.threads), args.threads, args.calls, args.steps), args.markdown)


if __name__ == "__main__":
    sys.exit(main())
