"""airl import-bag: ROS 1 or ROS 2 bags to a dataset that airl train reads (needs airl[ros])."""

from __future__ import annotations

import argparse

from airl.cli._common import options_given


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
    from airl.data.bag import BagTopics

    t = BagTopics()
    p = sub.add_parser("import-bag", help="ROS 1 or ROS 2 bags to a dataset that airl train reads (needs airl[ros])",
                       description="Reads the camera, wheel speeds and commands (and optionally the state) of ROS bags with "
                                   "rosbags, resamples them to 50 Hz, resizes the images to the network's input and writes a "
                                   "new dataset. The defaults are AutoRally's topics and fields. A gap splits a bag into "
                                   "episodes (logged); nothing is left behind on an error. Options left out take "
                                   "airl.data.bag.import_bag's defaults.")
    p.add_argument("bags", nargs="+", metavar="BAG", help="ROS 1 .bag files or ROS 2 bag folders")
    p.add_argument("--out", required=True, help="the new dataset folder (must not exist)")
    p.add_argument("--image-topic", default=t.image, help=f"sensor_msgs Image or CompressedImage (default {t.image})")
    p.add_argument("--wheel-topic", default=t.wheel_speeds, help=f"wheel speeds (default {t.wheel_speeds})")
    p.add_argument("--wheel-fields", nargs=4, default=list(t.wheel_fields), metavar=("FL", "FR", "RL", "RR"),
                   help=f"the wheel-speed fields, front-left, front-right, rear-left, rear-right (default {' '.join(t.wheel_fields)})")
    p.add_argument("--wheel-speed-units", choices=["m/s", "rad/s"], help="m/s of the rim (AutoRally's, the default) or rad/s")
    p.add_argument("--wheel-radius", type=float, default=None, help="m, for m/s -> rad/s (default VehicleParams().wheel_radius)")
    p.add_argument("--command-topic", default=t.commands, help=f"the commands that label the frames (default {t.commands})")
    p.add_argument("--throttle-field", default=t.throttle_field)
    p.add_argument("--steering-field", default=t.steering_field)
    p.add_argument("--state-topic", default=None, help="nav_msgs/Odometry for the state (default none: NaN)")
    p.add_argument("--height", type=int, default=None, help="image height (default the camera's)")
    p.add_argument("--width", type=int, default=None, help="image width (default the camera's)")
    p.add_argument("--max-gap", type=float, help="s; a longer gap in any series splits the bag")
    p.add_argument("--min-seconds", type=float, help="s; shorter pieces are skipped")
    p.add_argument("--quiet", action="store_true", help="no log lines")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from airl.data.bag import BagTopics, import_bag

    topics = BagTopics(image=args.image_topic, wheel_speeds=args.wheel_topic, commands=args.command_topic, state=args.state_topic,
                       wheel_fields=tuple(args.wheel_fields), throttle_field=args.throttle_field, steering_field=args.steering_field)
    size = (args.height, args.width) if args.height or args.width else None
    if size and not (args.height and args.width):
        raise ValueError("--height and --width: give both, or neither (the camera's size)")
    given = options_given(args, wheel_speed_units="wheel_speed_units", wheel_radius="wheel_radius", max_gap="max_gap", min_seconds="min_seconds")
    r = import_bag(args.bags, args.out, topics, image_size=size, progress=not args.quiet, **given)
    print(f"{r['out']}: {r['frames']} frames in {r['episodes']} episodes at 50 Hz ({len(r['notes'])} notes above)")
    return 0
