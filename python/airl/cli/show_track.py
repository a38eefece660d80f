"""airl show-track: a figure of a track from above with first-person frames."""

from __future__ import annotations

import argparse

from airl.cli._common import track_name


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
    p = sub.add_parser("show-track", help="a figure of a track from above with first-person frames")
    p.add_argument("track", type=track_name)
    p.add_argument("--out", help="PNG path (default track_<name>.png)")
    p.add_argument("--frames", type=int, default=6, help="first-person frames along the lap (default 6)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from airl.viz import show_track

    out = show_track(args.track, args.out or f"track_{args.track}.png", frames=args.frames)
    print(f"wrote {out}")
    return 0
