"""AIRL's and ACP's networks at batch 1 against batches of several frames (issue 53, item 2:
"batched network calls across the runs a worker holds"): one torch thread, ms per frame (the batch sizes timed in turns), and
whether every frame's output is bit for bit the one it gets alone. Frames of the validation
tracks in their own looks. A batched call that changes a bit would change the runs' rows.

    python benches/network_batch.py [--calls 30] [--markdown docs/results/network_batch.md]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).parent))
from _report import command_table, cpu, weave_frames

BATCHES = (1, 2, 4, 8, 16)


def timed(fns: dict, calls: int) -> dict:
    """Median ms of each call, the calls taking turns (one of each per round), so a drift of
    the machine's speed falls on every batch size alike."""
    ts: dict = {k: [] for k in fns}
    for fn in fns.values():
        fn()
    for _ in range(calls):
        for k, fn in fns.items():
            t = time.perf_counter()
            fn()
            ts[k].append(time.perf_counter() - t)
    return {k: statistics.median(v) * 1e3 for k, v in ts.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--calls", type=int, default=30, help="timed calls per batch size (default 30)")
    ap.add_argument("--markdown", help="also write the table here")
    args = ap.parse_args()
    if args.calls < 1:
        ap.error("--calls: at least 1")
    torch.set_num_threads(1)
    from airl.control.methods import make_controller
    from airl.splits import VALIDATION

    tracks = VALIDATION.tracks
    images = weave_frames(tracks, max(BATCHES) // len(tracks) + 1)[: max(BATCHES)]
    airl = make_controller("airl", desired_speed=5.0).source.extractor
    acp = make_controller("acp", desired_speed=5.0).source.net
    x = torch.from_numpy(images)

    def acp_step(batch: torch.Tensor) -> torch.Tensor:
        with torch.inference_mode():
            return acp.step(batch, None)[0]

    nets = {"AIRL (the network to pool3, kernel mean, Otsu)": (lambda b: airl._raw(images[b])[0], lambda b: airl(images[b])),
            "ACP (one ConvLSTM step from a zero state)": (lambda b: acp_step(x[b]).numpy(), lambda b: acp_step(x[b]).numpy() > 0)}
    lines = [f"torch {torch.__version__}, 1 thread, {cpu()}; {len(images)} frames of the validation tracks; medians over {args.calls} calls",
             "", "| network | batch | ms per frame | against batch 1 | outputs bit-identical to batch 1 | binary costmap pixels that differ |",
             "| --- | --- | --- | --- | --- | --- |"]
    for name, (raw, binary) in nets.items():
        alone = np.concatenate([raw(slice(i, i + 1)) for i in range(len(images))])
        alone_bin = np.concatenate([binary(slice(i, i + 1)) for i in range(len(images))])
        ms_of = timed({n: (lambda n=n, binary=binary: binary(slice(0, n))) for n in BATCHES}, args.calls)
        base = ms_of[1]
        for n in BATCHES:
            ms = ms_of[n] / n
            got = np.concatenate([raw(slice(i, i + n)) for i in range(0, len(images), n)])
            got_bin = np.concatenate([binary(slice(i, i + n)) for i in range(0, len(images), n)])
            lines.append(f"| {name} | {n} | {ms:.3f} | {ms / base:.2f} | {'yes' if np.array_equal(got, alone) else 'no'} | "
                         f"{int((got_bin != alone_bin).sum())} of {alone_bin.size} |")
    return command_table("network_batch.py", sys.argv[1:], lines, args.markdown)


if __name__ == "__main__":
    raise SystemExit(main())
