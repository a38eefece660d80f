"""airl kernel-weights: store each kernel's share in the network's decision in a checkpoint, ."""

from __future__ import annotations

import argparse

from airl.cli._common import spread_frames


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
    p = sub.add_parser("kernel-weights", help="store each kernel's share in the network's decision in a checkpoint, "
                                              "for CostmapExtractor(reduce='weighted')",
                       description="The Taylor criterion, mean over frames of |mean over pixels of a_k * d output / d a_k|, "
                                   "over frames spread evenly through a dataset (the network's training data); written into "
                                   "the checkpoint's JSON (info.kernel_weights), the weights untouched.")
    p.add_argument("checkpoint", help="a checkpoint (path stem, .safetensors or .json); its JSON is updated")
    p.add_argument("--data", required=True, help="a dataset folder (airl collect)")
    p.add_argument("--frames", type=int, default=2000, help="frames used, spread evenly")
    p.add_argument("--layers", nargs="+", default=["conv4", "pool3", "conv6"], help="layers to weigh")
    p.add_argument("--output", choices=("steering", "throttle"), default="steering", help="the output whose decision is weighed")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from airl.learning.checkpoint import update_info
    from airl.learning.calibrate import kernel_weights
    from airl.learning.pretrained import load_model

    model = load_model(args.checkpoint)
    frames = spread_frames(args.data, args.frames)
    n = len(frames)
    images, speeds = np.stack([f["image"] for f in frames]), np.stack([f["wheel_speeds"] for f in frames])
    weights = kernel_weights(model, images, speeds, tuple(args.layers), output=("throttle", "steering").index(args.output))
    path = update_info(args.checkpoint, {"kernel_weights": weights, "kernel_weights_from": {
        "data": str(args.data), "frames": int(n), "output": args.output, "criterion": "taylor"}})
    for name, w in weights.items():
        w = np.asarray(w)
        top = np.sort(w)[::-1]
        print(f"{name}: {len(w)} kernels; the top quarter holds {top[: max(1, len(w) // 4)].sum() / w.sum():.0%} of the weight")
    print(f"wrote the weights into {path}")
    return 0
