"""The ``airl`` command line. ``airl --help`` lists the commands; each has its own --help."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _cmd_collect(args: argparse.Namespace) -> int:
    from airl.data.collect import collect

    result = collect(
        args.out,
        tracks=args.tracks,
        frames=args.frames,
        seed=args.seed,
        noise=(args.noise, args.noise),
        desired_speed=args.speed,
        num_samples=args.samples,
        episode_seconds=args.episode_seconds,
        progress=not args.quiet,
    )
    print(
        f"{args.out}: {result['frames']} frames in {result['episodes']} episodes; "
        f"{result['new_frames']} new at {result['fps']:.0f} frames/s"
    )
    return 0


def _cmd_show_track(args: argparse.Namespace) -> int:
    from airl.viz import show_track

    out = show_track(args.track, args.out or f"track_{args.track}.png", frames=args.frames)
    print(f"wrote {out}")
    return 0


def _cmd_expert_lap(args: argparse.Namespace) -> int:
    from airl.viz import expert_lap_video

    out, summary = expert_lap_video(args.track, args.out or f"expert_lap_{args.track}.mp4", laps=args.laps, seed=args.seed)
    print(summary)
    print(f"wrote {out}")
    return 0


def _track_name(value: str) -> str:
    from airl import Track

    if value not in Track.presets():
        raise argparse.ArgumentTypeError(f"unknown track {value!r}; choose from {', '.join(Track.presets())}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="airl", description="Approximate Inverse Reinforcement Learning: tools for the driving world.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("collect", help="drive the map expert and record a dataset (resumable)")
    p.add_argument("--out", required=True, help="dataset folder (created, or resumed if it holds a dataset)")
    p.add_argument("--tracks", nargs="+", type=_track_name, default=["A"], help="tracks to drive, in turn (default A)")
    p.add_argument("--frames", type=int, default=20_000, help="frames the dataset should hold (default 20000)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--noise", type=float, default=0.1, help="std of the noise on the executed controls (default 0.1)")
    p.add_argument("--speed", type=float, default=None, help="desired speed, m/s (default 5, 2.5 on C)")
    p.add_argument("--samples", type=int, default=1024, help="MPPI samples of the expert (default 1024)")
    p.add_argument("--episode-seconds", type=float, default=60.0, help="episode length cap (default 60 s)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_collect)

    p = sub.add_parser("show-track", help="a figure of a track from above with first-person frames")
    p.add_argument("track", type=_track_name)
    p.add_argument("--out", help="PNG path (default track_<name>.png)")
    p.add_argument("--frames", type=int, default=6, help="first-person frames along the lap (default 6)")
    p.set_defaults(func=_cmd_show_track)

    p = sub.add_parser("expert-lap", help="a video of the map expert's lap: camera view beside the top-down view")
    p.add_argument("track", type=_track_name)
    p.add_argument("--out", help="MP4 or GIF path (default expert_lap_<name>.mp4)")
    p.add_argument("--laps", type=float, default=1.0)
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=_cmd_expert_lap)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("interrupted: what was written is kept; run the same command again to resume", file=sys.stderr)
        return 130
    except (ValueError, TypeError, OSError) as e:
        print(f"airl {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
