"""airl drive: drive a lap with a controller and write a video (the main job)."""

from __future__ import annotations

import argparse
from pathlib import Path

from airl.cli._common import method_name, methods_help, track_name, write_settings


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
    p = sub.add_parser("drive", help="drive a lap with a controller and write a video (the main job)")
    p.add_argument("--track", type=track_name, default="B", help="track: a preset A-E or random:SEED (default B)")
    p.add_argument("--method", type=method_name, default="airl", help=f"controller (default airl). {methods_help()}")
    p.add_argument("--laps", type=float, default=1.0)
    p.add_argument("--seconds", type=float, default=120.0, help="time cap (default 120 s)")
    p.add_argument("--direction", choices=["ccw", "cw", "random"], default="ccw")
    p.add_argument("--speed", type=float, default=None, help="desired speed, m/s (default: the track's, Track.desired_speed)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--set", nargs="+", default=[], metavar="KEY=VALUE", help=set_help)
    p.add_argument("--video", default=None, help="MP4 or GIF path (default drive_<method>_<track>.mp4); the settings in "
                   "force go beside it as .settings.json")
    p.add_argument("--no-video", action="store_true")
    p.add_argument("--record", metavar="RUN.rrd", default=None,
                   help="also write a Rerun recording: camera, costmap, plan, sampled rollouts, the car on the track, state, "
                        "commands, ESS and latency per step (needs airl[rerun])")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from airl.control import drive, make_controller
    from airl.sim import TrackEnv

    from airl.control.methods import settings_in_force
    from airl.settings import parse_settings

    chosen = parse_settings(args.set)
    env = TrackEnv(args.track, direction=args.direction)
    controller = make_controller(args.method, track=env.track, desired_speed=args.speed, seed=args.seed,
                                 **({"settings": chosen} if chosen else {}))
    video = None if args.no_video else (args.video or f"drive_{args.method}_{args.track}.mp4")
    if chosen:
        print("settings: " + ", ".join(f"{k}={v}" for k, v in chosen.items()) + " (the rest frozen: airl.settings)")
    if video:
        write_settings(Path(video).with_suffix(".settings.json"), {args.method: settings_in_force(args.method, chosen)})
    r = drive(env, controller, laps=args.laps, max_seconds=args.seconds, seed=args.seed, video=video, progress=not args.quiet,
              record=args.record)
    print(
        f"{r['method']} on {r['track']} ({r['direction']}): {r['distance']:.1f} m in {r['seconds']:.1f} s, "
        f"laps {r['laps']}, {'crashed' if r['crashed'] else 'no crash'}, "
        f"cross-track error mean {r['mean_cross_track']:.2f} m, max {r['max_cross_track']:.2f} m"
    )
    lat = "  ".join(f"{k} p50 {v['p50']:.2f} / p99 {v['p99']:.2f} ms" for k, v in r["latency_ms"].items())
    print(f"latency: {lat}")
    if video:
        print(f"wrote {video}")
    if args.record:
        print(f"wrote {args.record} (open it with: rerun {args.record})")
    return 0
