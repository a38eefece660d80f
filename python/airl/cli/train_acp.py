"""airl train-acp: train the ACP baseline (costmap from image, ground-truth labels; resumable)."""

from __future__ import annotations

import argparse

from airl.cli._common import options_given


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
    p = sub.add_parser("train-acp", help="train the ACP baseline (costmap from image, ground-truth labels; resumable)",
                       description="Options left out take airl.learning.acp.train_acp's defaults.")
    p.add_argument("--data", required=True, help="a dataset (Track A for the paper's comparison)")
    p.add_argument("--out", required=True, help="run folder")
    p.add_argument("--epochs", type=int)
    p.add_argument("--width", type=int, help="encoder channels")
    p.add_argument("--seed", type=int)
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from airl.learning.acp import train_acp

    state = train_acp(args.data, args.out, progress=not args.quiet, **options_given(args, epochs="epochs", width="width", seed="seed"))
    last = state["history"][-1] if state["history"] else None
    if last:
        print(f"ACP: {last['epoch']} epochs, train BCE {last['train_bce']:.4f}, val BCE {last['val_bce']:.4f}")
    print(f"checkpoint: {args.out}/acp.safetensors")
    return 0
