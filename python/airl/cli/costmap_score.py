"""airl costmap-score: score methods' costmaps against the true one, offline, along the expert's path."""

from __future__ import annotations

import argparse

from airl.cli._common import method_name, track_name


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
    p = sub.add_parser("costmap-score", help="score methods' costmaps against the true one, offline, along the expert's path")
    p.add_argument("--methods", nargs="+", type=method_name, default=["airl", "acp"], help="image-space methods (default airl acp)")
    p.add_argument("--tracks", nargs="+", type=track_name, default=["A", "B", "C", "D", "E"], help="presets or random:SEED")
    p.add_argument("--frames", type=int, default=200, help="frames per track, every 5th step of the expert's path (default 200)")
    p.add_argument("--shift", nargs="+", type=int, default=[0], metavar="K",
                   help="look shifts to score, 0-6 (default 0, each track's own look), as airl eval --shift")
    p.add_argument("--offset", nargs="+", type=float, default=[0.0], metavar="M",
                   help="sideways offsets of the car from the expert's path to score, metres, + left, within 2 (default 0: on "
                        "the path); the heading is kept")
    p.add_argument("--set", nargs="+", default=[], metavar="extractor.KEY=VALUE",
                   help="the feature extractor's settings (the extractor.* keys of airl eval --set) for the methods that have "
                        "one; a method that names its layer or rule keeps its own")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="folder for costmap_score.csv and .png")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from airl.evaluation.costmap_score import costmap_score
    from airl.settings import parse_settings

    rows = costmap_score(args.methods, args.tracks, args.out, frames=args.frames, seed=args.seed, progress=not args.quiet, shifts=args.shift,
                         offsets=args.offset, settings=parse_settings(args.set))
    print("method               track      shift  offset  precision  recall   IoU    cost share  border mass  lane false  plan (m)")
    for r in rows:
        print(f"{r['method']:20s} {r['track']:10s} {r['shift']:5d}  {r['offset']:+6.2f}  {r['precision']:9.3f}  {r['recall']:6.3f}  {r['iou']:5.3f}  "
              f"{r['cost_share']:10.3f}  {r['border_mass']:11.3f}  {r['lane_false_cost']:10.3f}  {r['plan_distance']:8.3f}")
    print(f"wrote {args.out}/costmap_score.csv and costmap_score.png")
    return 0
