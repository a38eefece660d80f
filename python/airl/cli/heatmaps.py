"""airl heatmaps: Assumption 1 over a run's epochs, and forward vs LRP heatmaps."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
    p = sub.add_parser("heatmaps", help="Assumption 1 over a run's epochs, and forward vs LRP heatmaps")
    p.add_argument("--run", required=True, help="a run folder written by airl train")
    p.add_argument("--data", required=True, help="a dataset; its last episode is the held-out set")
    p.add_argument("--out", required=True, help="folder for the CSV and figures")
    p.add_argument("--every", type=int, default=1, help="score every N-th epoch (default 1)")
    p.add_argument("--frames", type=int, default=64, help="held-out frames to score (default 64)")
    p.add_argument("--layer", default="conv6", help="the layer scored (default conv6, the paper's 40x32)")
    p.add_argument("--binarize", default="positive", choices=["positive", "adaptive", "otsu", "fixed"])
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from airl.learning.analysis import assumption1, forward_vs_backward
    from airl.learning.checkpoint import load_checkpoint

    out = Path(args.out)
    rows = assumption1(args.run, args.data, out, every=args.every, count=args.frames, layer=args.layer, binarize=args.binarize, progress=not args.quiet)
    print("epoch  border mass  (uniform)  lift   IoU border  IoU not drivable  cost share")
    for r in rows:
        print(f"{r['epoch']:5d}  {r['border_mass']:11.3f}  {r['border_fraction']:9.3f}  {r['lift']:4.2f}   {r['iou_border']:10.3f}  {r['iou_not_drivable']:16.3f}  {r['cost_fraction']:10.3f}")
    fb = forward_vs_backward(load_checkpoint(Path(args.run) / "last"), args.data, count=min(args.frames, 32), layer=args.layer)
    print(f"heatmap at {args.layer}, last epoch: ms per image, border mass, lift")
    for name, r in fb.items():
        print(f"  {name:15s} {r['ms_per_image']:7.2f} ms  {r['border_mass']:.3f}  {r['lift']:.2f}")
    (out / "forward_vs_backward.json").write_text(json.dumps(fb, indent=1))
    print(f"wrote {out}/assumption1.csv, assumption1.png, heatmap_grid.png, forward_vs_backward.json")
    return 0
