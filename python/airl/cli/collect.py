"""airl collect: drive the map expert and record a dataset (resumable)."""

from __future__ import annotations

import argparse

from airl.cli._common import options_given, track_name


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
    p = sub.add_parser("collect", help="drive the map expert and record a dataset (resumable)",
                       description="Options left out take airl.data.collect.collect's defaults.")
    p.add_argument("--out", required=True, help="dataset folder (created, or resumed if it holds a dataset)")
    p.add_argument("--tracks", nargs="+", type=track_name, help="tracks to drive, in turn, each in its own look (default A)")
    p.add_argument("--looks", choices=("own", "across"),
                   help="'across': each episode draws its track, look shift and shift seed from the training split "
                        "(airl.splits.TrainingLooks; leave --tracks out); default 'own'")
    p.add_argument("--frames", type=int, help="frames the dataset should hold")
    p.add_argument("--seed", type=int)
    p.add_argument("--noise", type=float, help="std of the noise on the executed controls")
    p.add_argument("--speed", type=float, help="desired speed, m/s (default: each track's)")
    p.add_argument("--samples", type=int, help="MPPI samples of the expert")
    p.add_argument("--episode-seconds", type=float, help="episode length cap (s)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from airl.data.collect import collect

    given = options_given(args, tracks="tracks", frames="frames", seed="seed", desired_speed="speed", num_samples="samples",
                   episode_seconds="episode_seconds", looks="looks")
    if args.noise is not None:
        given["noise"] = (args.noise, args.noise)
    result = collect(args.out, progress=not args.quiet, **given)
    print(
        f"{args.out}: {result['frames']} frames in {result['episodes']} episodes; "
        f"{result['new_frames']} new at {result['fps']:.0f} frames/s"
    )
    return 0
