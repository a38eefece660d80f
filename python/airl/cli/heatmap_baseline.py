"""airl heatmap-baseline: store the per-pixel mean and spread of the kernel-mean heatmap over training ."""

from __future__ import annotations

import argparse

from airl.cli._common import spread_frames


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
    p = sub.add_parser("heatmap-baseline", help="store the per-pixel mean and spread of the kernel-mean heatmap over training "
                                                "frames in a checkpoint, for CostmapExtractor(baseline=...)",
                       description="Each layer's kernel-mean heatmap, its per-pixel mean and standard deviation over frames spread "
                                   "evenly through a dataset (the network's training data), written into the checkpoint's JSON "
                                   "(info.heatmap_baseline), the weights untouched. No label is read.")
    p.add_argument("checkpoint", help="a checkpoint (path stem, .safetensors or .json); its JSON is updated")
    p.add_argument("--data", required=True, help="a dataset folder (airl collect)")
    p.add_argument("--frames", type=int, default=2000, help="frames used, spread evenly")
    p.add_argument("--layers", nargs="+", default=None, help="layers to measure (default: AIRL's frozen layer, airl.settings.AIRL_LAYER)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from airl.learning.checkpoint import update_info
    from airl.learning.calibrate import heatmap_baseline
    from airl.learning.pretrained import load_model

    from airl import settings

    frames = spread_frames(args.data, args.frames)
    layers = tuple(args.layers or settings.AIRL_LAYER.split("+"))
    baseline = heatmap_baseline(load_model(args.checkpoint), np.stack([f["image"] for f in frames]), layers)
    path = update_info(args.checkpoint, {"heatmap_baseline": baseline, "heatmap_baseline_from": {
        "data": str(args.data), "frames": len(frames)}})
    for name, b in baseline.items():
        mean = np.asarray(b["mean"])
        print(f"{name}: {mean.shape[1]}x{mean.shape[0]}; the per-pixel mean spans {mean.min():.3g} to {mean.max():.3g}")
    print(f"wrote the baseline into {path}")
    return 0
