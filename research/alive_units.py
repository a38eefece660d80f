"""How much of each image layer is alive: per layer, the share of activations above zero and
the share of kernels that fire on at least one pixel of the frames, for each network.

    python research/alive_units.py pan-cpu-A runs/cpu-A20k-aug/best --data data/A20k --markdown docs/results/alive_units.md

A kernel that never fires adds nothing to the forward heatmap (the kernel mean) and gets no
gradient through its ReLU, so it stays dead. The frames are every ``--every``-th frame of
the held-out (last) episode of ``--data``.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from _records import emit


def alive(networks: list[str], data: str, every: int = 10) -> list[dict]:
    import torch

    from airl.data.format import DatasetReader
    from airl.learning.network import LAYERS
    from airl.learning.pretrained import load_model

    torch.set_num_threads(1)
    reader = DatasetReader(data)
    episode = reader.field("episode")
    held = np.flatnonzero(episode == episode.max())[::every]
    images = torch.from_numpy(reader.field("image")[held])
    rows = []
    for name in networks:
        net = load_model(name).eval()
        with torch.inference_mode():
            outs = net.taps(images, LAYERS)
        for layer, act in zip(LAYERS, outs):
            rows.append({"network": name, "layer": layer, "frames": len(held), "active": float((act > 0).float().mean()),
                         "kernels": act.shape[1], "live_kernels": int((act > 0).any(dim=(0, 2, 3)).sum())})
    return rows


def markdown(rows: list[dict]) -> str:
    nets = list(dict.fromkeys(r["network"] for r in rows))
    layers = list(dict.fromkeys(r["layer"] for r in rows))
    head = ["layer"] + [f"`{n}`: active / live kernels" for n in nets]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for layer in layers:
        cells = []
        for n in nets:
            r = next(r for r in rows if r["network"] == n and r["layer"] == layer)
            cells.append(f"{r['active']:.3f} / {r['live_kernels']} of {r['kernels']}")
        lines.append("| " + " | ".join([layer] + cells) + " |")
    frames = rows[0]["frames"] if rows else 0
    return "\n".join(lines) + f"\n\nActive: the share of activations > 0 over {frames} held-out frames; live kernels: those > 0 somewhere.\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("networks", nargs="+", help="bundled names or checkpoint paths")
    p.add_argument("--markdown", help="write the table here (default: print it)")
    p.add_argument("--data", required=True, help="a dataset folder; its last episode is used")
    p.add_argument("--every", type=int, default=10, help="every n-th frame of that episode (default 10)")
    args = p.parse_args(argv)
    return emit(markdown(alive(args.networks, args.data, args.every)), args.markdown)


if __name__ == "__main__":
    sys.exit(main())
