"""airl expert-lap: a video of the map expert's lap: camera view beside the top-down view."""

from __future__ import annotations

import argparse

from airl.cli._common import track_name


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
    p = sub.add_parser("expert-lap", help="a video of the map expert's lap: camera view beside the top-down view")
    p.add_argument("track", type=track_name)
    p.add_argument("--out", help="MP4 or GIF path (default expert_lap_<name>.mp4)")
    p.add_argument("--laps", type=float, default=1.0)
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from airl.viz import expert_lap_video

    out, summary = expert_lap_video(args.track, args.out or f"expert_lap_{args.track}.mp4", laps=args.laps, seed=args.seed)
    print(summary)
    print(f"wrote {out}")
    return 0
