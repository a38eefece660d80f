"""airl export: write a checkpoint as float16 weights (the bundled-weights format)."""

from __future__ import annotations

import argparse
import json


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
    p = sub.add_parser("export", help="write a checkpoint as float16 weights (the bundled-weights format)")
    p.add_argument("checkpoint", help="a checkpoint (path stem, .safetensors or .json)")
    p.add_argument("--out", default=None, help="output stem (default: the package's bundled weights)")
    p.add_argument("--note", default=None, help="JSON object merged into the checkpoint's info")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from airl.learning.pretrained import export

    note = json.loads(args.note) if args.note else None
    stem = export(args.checkpoint, args.out, note)
    size = stem.with_suffix(".safetensors").stat().st_size
    print(f"wrote {stem}.safetensors ({size / 1e6:.1f} MB, float16) and {stem}.json")
    return 0
