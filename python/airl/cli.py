"""The ``airl`` command line. ``airl --help`` lists the commands; each has its own --help."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path


def _cmd_collect(args: argparse.Namespace) -> int:
    from airl.data.collect import collect

    given = _given(args, tracks="tracks", frames="frames", seed="seed", desired_speed="speed", num_samples="samples",
                   episode_seconds="episode_seconds", looks="looks")
    if args.noise is not None:
        given["noise"] = (args.noise, args.noise)
    result = collect(args.out, progress=not args.quiet, **given)
    print(
        f"{args.out}: {result['frames']} frames in {result['episodes']} episodes; "
        f"{result['new_frames']} new at {result['fps']:.0f} frames/s"
    )
    return 0


def _cmd_import_bag(args: argparse.Namespace) -> int:
    from airl.data.bag import BagTopics, import_bag

    topics = BagTopics(image=args.image_topic, wheel_speeds=args.wheel_topic, commands=args.command_topic, state=args.state_topic,
                       wheel_fields=tuple(args.wheel_fields), throttle_field=args.throttle_field, steering_field=args.steering_field)
    size = (args.height, args.width) if args.height or args.width else None
    if size and not (args.height and args.width):
        raise ValueError("--height and --width: give both, or neither (the camera's size)")
    given = _given(args, wheel_speed_units="wheel_speed_units", wheel_radius="wheel_radius", max_gap="max_gap", min_seconds="min_seconds")
    r = import_bag(args.bags, args.out, topics, image_size=size, progress=not args.quiet, **given)
    print(f"{r['out']}: {r['frames']} frames in {r['episodes']} episodes at 50 Hz ({len(r['notes'])} notes above)")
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


def _cmd_train(args: argparse.Namespace) -> int:
    from airl.learning.train import TrainConfig, train

    names = ("preset", "width", "epochs", "batch_size", "lr", "seed", "val_episodes", "dagger_rounds", "dagger_epochs",
             "dagger_frames", "dagger_tracks", "dagger_looks", "dagger_episode_seconds", "mixing", "image_size", "init", "weight_init")
    kwargs = _given(args, **{n: n for n in names})
    if args.augment is not None:
        from airl.learning.augment import parse_augment

        kwargs["augment"] = parse_augment(args.augment)
    config = TrainConfig(data=[str(d) for d in args.data], **kwargs)
    result = train(config, args.out, progress=not args.quiet, threads=args.threads)
    if result["history"]:
        last = result["history"][-1]
        print(f"trained {last['epoch']} epochs: train L1 {last['train_loss']:.4f}, val L1 {last['val_loss']:.4f}")
    print(f"checkpoints in {result['out']} (best: {result['best']}.safetensors)")
    return 0


def _cmd_heatmaps(args: argparse.Namespace) -> int:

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


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from airl import reproduce

    return reproduce.main(args.names, args.list, args.quick, args.dry_run, args.root, args.fresh, args.carry)


def _cmd_export(args: argparse.Namespace) -> int:
    import json

    from airl.learning.pretrained import export

    note = json.loads(args.note) if args.note else None
    stem = export(args.checkpoint, args.out, note)
    size = stem.with_suffix(".safetensors").stat().st_size
    print(f"wrote {stem}.safetensors ({size / 1e6:.1f} MB, float16) and {stem}.json")
    return 0


def _spread_frames(data: str, frames: int) -> list[dict]:
    """Images of ``frames`` frames spread evenly through a dataset (memory-mapped: only those are read)."""
    import numpy as np

    from airl.data.format import DatasetReader

    reader = DatasetReader(data)
    n = min(frames, len(reader))
    if n < 1:
        raise ValueError(f"--frames: expected >= 1, got {frames}")
    picks = np.linspace(0, len(reader) - 1, n).round().astype(np.int64)
    return [reader[int(i)] for i in picks]


def _cmd_heatmap_baseline(args: argparse.Namespace) -> int:
    import numpy as np

    from airl.learning.checkpoint import update_info
    from airl.learning.costmap import heatmap_baseline
    from airl.learning.pretrained import load_model

    from airl import settings

    frames = _spread_frames(args.data, args.frames)
    layers = tuple(args.layers or settings.AIRL_LAYER.split("+"))
    baseline = heatmap_baseline(load_model(args.checkpoint), np.stack([f["image"] for f in frames]), layers)
    path = update_info(args.checkpoint, {"heatmap_baseline": baseline, "heatmap_baseline_from": {
        "data": str(args.data), "frames": len(frames)}})
    for name, b in baseline.items():
        mean = np.asarray(b["mean"])
        print(f"{name}: {mean.shape[1]}x{mean.shape[0]}; the per-pixel mean spans {mean.min():.3g} to {mean.max():.3g}")
    print(f"wrote the baseline into {path}")
    return 0


def _cmd_kernel_weights(args: argparse.Namespace) -> int:
    import numpy as np

    from airl.learning.checkpoint import update_info
    from airl.learning.costmap import kernel_weights
    from airl.learning.pretrained import load_model

    model = load_model(args.checkpoint)
    frames = _spread_frames(args.data, args.frames)
    n = len(frames)
    images, speeds = np.stack([f["image"] for f in frames]), np.stack([f["wheel_speeds"] for f in frames])
    weights = kernel_weights(model, images, speeds, tuple(args.layers), output=("throttle", "steering").index(args.output))
    path = update_info(args.checkpoint, {"kernel_weights": weights, "kernel_weights_from": {
        "data": str(args.data), "frames": int(n), "output": args.output, "criterion": "taylor"}})
    for name, w in weights.items():
        w = np.asarray(w)
        top = np.sort(w)[::-1]
        print(f"{name}: {len(w)} kernels; the top quarter holds {top[: max(1, len(w) // 4)].sum() / w.sum():.0%} of the weight")
    print(f"wrote the weights into {path}")
    return 0


def _cmd_drive(args: argparse.Namespace) -> int:
    from airl.control import drive, make_controller
    from airl.sim import TrackEnv

    from airl.control.methods import settings_in_force
    from airl.settings import parse_settings

    chosen = parse_settings(args.set)
    env = TrackEnv(args.track, direction=args.direction)
    controller = make_controller(args.method, track=env.track, desired_speed=args.speed, seed=args.seed,
                                 **({"planner": chosen} if chosen else {}))
    video = None if args.no_video else (args.video or f"drive_{args.method}_{args.track}.mp4")
    if chosen:
        print("settings: " + ", ".join(f"{k}={v}" for k, v in chosen.items()) + " (the rest frozen: airl.settings)")
    if video:
        _write_settings(Path(video).with_suffix(".settings.json"), {args.method: settings_in_force(args.method, chosen)})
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


def _write_settings(path: Path, by_method: dict, keep: bool = False) -> None:
    """``keep``: the methods already in the file stay (an evaluation extended or narrowed
    keeps the settings of every method in its folder)."""
    import json

    from airl.settings import PROVENANCE

    try:
        kept = json.loads(path.read_text())["methods"] if keep and path.is_file() else {}
        kept = kept if isinstance(kept, dict) else {}
    except (OSError, ValueError, KeyError, TypeError):
        kept = {}
    record = {"methods": {**kept, **by_method}, "note": "every image-planner setting in force, per method (airl.settings); "
              "methods that are not image-space planners have their own and show {}", "provenance": PROVENANCE}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=1) + "\n")


def _cmd_eval(args: argparse.Namespace) -> int:
    from airl.control.methods import settings_in_force
    from airl.evaluation.experiment import evaluate, plan, write_config
    from airl.settings import parse_planner, parse_settings

    from airl.settings import EXPERIMENT_SEED
    from airl.splits import suite, suite_score

    planner = {**parse_planner(args.planner), **parse_settings(args.set)}
    # A suite gives the cells; an option given beside it wins (and is recorded).
    named = suite(args.suite) if args.suite else None
    given = lambda value, field, default: value if value is not None else getattr(named, field) if named else default  # noqa: E731
    tracks = given(args.tracks, "tracks", ["A", "B", "C", "D", "E"])
    shifts = list(given(args.shift, "shifts", [0]))
    directions = list(given(args.directions, "directions", ["ccw", "cw"]))
    attempts = given(args.attempts, "attempts", 20)
    seed = given(args.seed, "seed", EXPERIMENT_SEED)
    shift_seed = named.shift_seed if named else 0
    specs = plan(args.methods, tracks, directions, attempts, args.laps, seed=seed,
                 threads=1 if (args.workers or 2) > 1 or args.ray else 2, planner=planner, shifts=shifts, shift_seed=shift_seed)
    out = Path(args.out)
    config = {"methods": args.methods, "tracks": list(tracks), "directions": directions,
              "attempts": attempts, "laps": args.laps, "seed": seed}
    if planner:  # recorded only when given, so evaluations made before the option resume
        config["planner"] = planner
    if shifts != [0]:
        config["shifts"] = shifts
    if shift_seed:
        config["shift_seed"] = shift_seed
    if named:
        config["suite"] = named.name
    write_config(out, config)
    # The settings in force, every key, per method (written after the config check passed).
    _write_settings(out / "settings.json", {m: settings_in_force(m, planner) for m in args.methods}, keep=True)
    if args.record_failures:
        from airl.control.record import require_rerun

        require_rerun()  # refuse before the sweep, not after it
    rows = evaluate(specs, out, workers=args.workers, ray_address=args.ray, progress=not args.quiet)
    print((out / "table.md").read_text())
    if named and args.laps == 1:
        scores = [suite_score(rows, m) for m in args.methods]
        (out / "suite_score.json").write_text(json.dumps(scores, indent=2) + "\n")
        for sc in scores:
            print(f"{named.name} score of {sc['method']}: {sc['score']:.3f} (laps finished per cell, {sc['cells']} cells equally "
                  f"weighed, {sc['runs']} runs; mean cross-track {sc['mean_cross_track']:.3f} m)")
    if args.record_failures:
        from airl.evaluation.experiment import record_failures

        paths = record_failures(specs, rows, args.record_failures, progress=not args.quiet)
        print(f"recorded {len(paths)} crashed runs in {args.record_failures} (open one with: rerun FILE.rrd)")
    print(f"{len(rows)} runs; wrote {out}/runs.csv, table.md, travel_distance.png, costmaps.png")
    return 0


def _cmd_costmap_score(args: argparse.Namespace) -> int:
    from airl.evaluation.costmap_score import costmap_score
    from airl.settings import parse_settings

    rows = costmap_score(args.methods, args.tracks, args.out, frames=args.frames, seed=args.seed, progress=not args.quiet, shifts=args.shift,
                         offsets=args.offset, settings=parse_settings(args.set))
    print("method               track      shift  offset  precision  recall   IoU    cost share  border mass")
    for r in rows:
        print(f"{r['method']:20s} {r['track']:10s} {r['shift']:5d}  {r['offset']:+6.2f}  {r['precision']:9.3f}  {r['recall']:6.3f}  {r['iou']:5.3f}  {r['cost_share']:10.3f}  {r['border_mass']:11.3f}")
    print(f"wrote {args.out}/costmap_score.csv and costmap_score.png")
    return 0


def _cmd_train_acp(args: argparse.Namespace) -> int:
    from airl.learning.acp import train_acp

    state = train_acp(args.data, args.out, progress=not args.quiet, **_given(args, epochs="epochs", width="width", seed="seed"))
    last = state["history"][-1] if state["history"] else None
    if last:
        print(f"ACP: {last['epoch']} epochs, train BCE {last['train_bce']:.4f}, val BCE {last['val_bce']:.4f}")
    print(f"checkpoint: {args.out}/acp.safetensors")
    return 0


def _given(args: argparse.Namespace, **names: str) -> dict:
    """The options given on the command line, as keyword arguments (``{parameter: option}``):
    an option left out is not passed, so the function's own default stands (one place)."""
    return {param: getattr(args, opt) for param, opt in names.items() if getattr(args, opt) is not None}


def _track_name(value: str) -> str:
    from airl import Track

    try:
        Track.named(value)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return value


def _method_name(value: str) -> str:
    from airl.control.methods import parse_method

    try:
        parse_method(value)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return value


def _methods_help() -> str:
    from airl.control.methods import METHODS

    return "; ".join(f"{m.name}: {m.summary}" for m in METHODS.values())


def _shown(value: object) -> str:
    if value is None:
        return "the track's"
    return ",".join(map(str, value)) if isinstance(value, list) else str(value)


def build_parser() -> argparse.ArgumentParser:
    from airl.settings import EXPERIMENT_SEED, TUNING_SEED, setting_names
    from airl.splits import SUITES

    set_help = ("change a setting of the image-space planner, its cost terms or AIRL's extractor for this run; "
                "unknown keys are refused. Keys and their values in force: "
                + ", ".join(f"{k}={_shown(v)}" for k, v in setting_names().items()))

    parser = argparse.ArgumentParser(prog="airl", description="Approximate Inverse Reinforcement Learning: tools for the driving world.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("drive", help="drive a lap with a controller and write a video (the main job)")
    p.add_argument("--track", type=_track_name, default="B", help="track: a preset A-E or random:SEED (default B)")
    p.add_argument("--method", type=_method_name, default="airl", help=f"controller (default airl). {_methods_help()}")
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
    p.set_defaults(func=_cmd_drive)

    p = sub.add_parser("eval", help="the paper's experiment: methods x tracks x directions x attempts (resumable)")
    p.add_argument("--out", required=True, help="results folder (created, or resumed)")
    p.add_argument("--methods", nargs="+", type=_method_name, default=["airl", "acp", "e2e", "expert"],
                   help="methods (an evaluation may be extended with more); airl:LAYER:RULE for the ablation")
    p.add_argument("--suite", choices=sorted(SUITES), default=None,
                   help="a named set of cells (airl.splits), whose tracks, shifts, shift seed, directions, attempts and starts "
                        "an option given beside it overrides; with one-lap runs its score goes to suite_score.json. "
                        + "; ".join(f"{s.name}: {s.summary} ({', '.join(s.tracks)})" for s in SUITES.values()))
    p.add_argument("--tracks", nargs="+", type=_track_name, default=None, help="presets or random:SEED (default A-E)")
    p.add_argument("--directions", nargs="+", default=None, choices=["ccw", "cw"], help="(default both)")
    p.add_argument("--attempts", type=int, default=None, help="attempts per track and direction (default 20, as in the paper)")
    p.add_argument("--laps", type=float, default=1.0, help="lap cap per run (default 1)")
    p.add_argument("--seed", type=int, default=None,
                   help=f"base seed of the starts (default {EXPERIMENT_SEED}, the experiment's; {TUNING_SEED} is kept for tuning)")
    p.add_argument("--set", nargs="+", default=[], metavar="KEY=VALUE",
                   help=set_help + ". Recorded in eval.json (an evaluation refuses to be extended with other settings); "
                        "every setting in force goes to settings.json")
    p.add_argument("--planner", nargs="+", default=[], metavar="KEY=VALUE", help="the same as --set (kept for older commands)")
    p.add_argument("--record-failures", metavar="DIR", default=None,
                   help="after the sweep, re-drive every crashed run with a Rerun recording into DIR (needs airl[rerun])")
    p.add_argument("--shift", nargs="+", type=int, default=None, metavar="K",
                   help="look shifts to run, 0-6 (0, the default, is each track's own look; 4 is strong): the generalisation ladder")
    p.add_argument("--workers", type=int, default=0, help="processes (default: every core)")
    p.add_argument("--ray", default=None, metavar="ADDRESS", help="run on a Ray cluster ('local' starts one here)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_cmd_eval)

    p = sub.add_parser("costmap-score", help="score methods' costmaps against the true one, offline, along the expert's path")
    p.add_argument("--methods", nargs="+", type=_method_name, default=["airl", "acp"], help="image-space methods (default airl acp)")
    p.add_argument("--tracks", nargs="+", type=_track_name, default=["A", "B", "C", "D", "E"], help="presets or random:SEED")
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
    p.set_defaults(func=_cmd_costmap_score)

    p = sub.add_parser("collect", help="drive the map expert and record a dataset (resumable)",
                       description="Options left out take airl.data.collect.collect's defaults.")
    p.add_argument("--out", required=True, help="dataset folder (created, or resumed if it holds a dataset)")
    p.add_argument("--tracks", nargs="+", type=_track_name, help="tracks to drive, in turn, each in its own look (default A)")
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
    p.set_defaults(func=_cmd_collect)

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
    p.set_defaults(func=_cmd_import_bag)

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

    p = sub.add_parser("train", help="train the E2E imitation network on datasets (resumable)",
                       description="Options left out take airl.learning.train.TrainConfig's defaults.")
    p.add_argument("--data", nargs="+", required=True, help="dataset folders written by airl collect")
    p.add_argument("--out", required=True, help="run folder (created, or resumed if it holds this run)")
    p.add_argument("--preset", choices=["cpu", "paper"], help="network width preset (default cpu)")
    p.add_argument("--width", type=float, help="width multiplier instead of a preset (1.0 = paper)")
    p.add_argument("--epochs", type=int, help="epochs before any DAgger round")
    p.add_argument("--batch-size", type=int)
    p.add_argument("--lr", type=float)
    p.add_argument("--seed", type=int)
    p.add_argument("--val-episodes", type=int, help="last episodes of each --data dataset held out (DAgger rounds all train)")
    p.add_argument("--dagger-rounds", type=int, help="DAgger rounds after the first epochs (Pan: 5)")
    p.add_argument("--dagger-epochs", type=int, help="epochs per DAgger round")
    p.add_argument("--dagger-frames", type=int, help="frames collected per DAgger round")
    p.add_argument("--dagger-tracks", nargs="+", type=_track_name)
    p.add_argument("--dagger-looks",
                   help="where the rounds drive: own (the dagger tracks in their own looks, the default) or across (each "
                        "episode in a look of the training split, as airl collect --looks across; --dagger-tracks is not read)")
    p.add_argument("--dagger-episode-seconds", type=float, help="the rounds' episode length (default: airl collect's)")
    p.add_argument("--mixing", type=float, help="DAgger: the expert's share of steps")
    p.add_argument("--image-size", type=int, nargs=2, metavar=("HEIGHT", "WIDTH"),
                   help="the network's input; checked against the data's before training (default: the data's)")
    p.add_argument("--weight-init", choices=["torch", "glorot"], help="random initial weights: torch's defaults (default) or "
                   "Glorot-uniform with zero biases (Keras's, as in Pan's code)")
    p.add_argument("--init", help="start from these weights (a checkpoint or a bundled name) instead of random ones")
    p.add_argument("--augment", nargs="*", metavar="KEY=VALUE",
                   help="photometric augmentation of the training batches: alone for the defaults, or with settings "
                        "(brightness contrast saturation hue blur noise shadows shadow_depth erase; 0 turns one off; "
                        "erase, the occluders, is off unless given)")
    p.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's choice)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=_cmd_train)

    p = sub.add_parser("train-acp", help="train the ACP baseline (costmap from image, ground-truth labels; resumable)",
                       description="Options left out take airl.learning.acp.train_acp's defaults.")
    p.add_argument("--data", required=True, help="a dataset (Track A for the paper's comparison)")
    p.add_argument("--out", required=True, help="run folder")
    p.add_argument("--epochs", type=int)
    p.add_argument("--width", type=int, help="encoder channels")
    p.add_argument("--seed", type=int)
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_cmd_train_acp)

    p = sub.add_parser("heatmaps", help="Assumption 1 over a run's epochs, and forward vs LRP heatmaps")
    p.add_argument("--run", required=True, help="a run folder written by airl train")
    p.add_argument("--data", required=True, help="a dataset; its last episode is the held-out set")
    p.add_argument("--out", required=True, help="folder for the CSV and figures")
    p.add_argument("--every", type=int, default=1, help="score every N-th epoch (default 1)")
    p.add_argument("--frames", type=int, default=64, help="held-out frames to score (default 64)")
    p.add_argument("--layer", default="conv6", help="the layer scored (default conv6, the paper's 40x32)")
    p.add_argument("--binarize", default="positive", choices=["positive", "adaptive", "otsu", "fixed"])
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_cmd_heatmaps)

    p = sub.add_parser("reproduce", help="list the README's tables and figures with their files and commands, or re-make them",
                       description="Every table and figure of the README comes from a committed file under docs/results/. "
                                   "--list prints each one's files and commands; NAME re-makes it in place (git diff shows what "
                                   "changed); --quick runs a small version into results/quick/NAME/ and leaves docs/results alone.")
    p.add_argument("names", nargs="*", metavar="NAME", help="figures to re-make (airl reproduce --list names them)")
    p.add_argument("--list", action="store_true", help="print every figure, its files and its commands (the default without NAME)")
    p.add_argument("--quick", action="store_true", help="a small version of each step, written to results/quick/NAME/")
    p.add_argument("--dry-run", action="store_true", help="print the steps and run nothing")
    p.add_argument("--fresh", action="store_true", help="delete the figure's intermediate runs first, and any carried ones "
                   "(run again, a figure resumes them)")
    p.add_argument("--carry", action="store_true", help="copy the figures' runs so far to unfinished/NAME/, to commit: "
                   "airl reproduce NAME on another clone resumes from them while the code is unchanged")
    p.add_argument("--root", default=None, help="the repository (default: found from the working directory)")
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("export", help="write a checkpoint as float16 weights (the bundled-weights format)")
    p.add_argument("checkpoint", help="a checkpoint (path stem, .safetensors or .json)")
    p.add_argument("--out", default=None, help="output stem (default: the package's bundled weights)")
    p.add_argument("--note", default=None, help="JSON object merged into the checkpoint's info")
    p.set_defaults(func=_cmd_export)

    p = sub.add_parser("kernel-weights", help="store each kernel's share in the network's decision in a checkpoint, "
                                              "for CostmapExtractor(reduce='weighted')",
                       description="The Taylor criterion, mean over frames of |mean over pixels of a_k * d output / d a_k|, "
                                   "over frames spread evenly through a dataset (the network's training data); written into "
                                   "the checkpoint's JSON (info.kernel_weights), the weights untouched.")
    p.add_argument("checkpoint", help="a checkpoint (path stem, .safetensors or .json); its JSON is updated")
    p.add_argument("--data", required=True, help="a dataset folder (airl collect)")
    p.add_argument("--frames", type=int, default=2000, help="frames used, spread evenly")
    p.add_argument("--layers", nargs="+", default=["conv4", "pool3", "conv6"], help="layers to weigh")
    p.add_argument("--output", choices=("steering", "throttle"), default="steering", help="the output whose decision is weighed")
    p.set_defaults(func=_cmd_kernel_weights)

    p = sub.add_parser("heatmap-baseline", help="store the per-pixel mean and spread of the kernel-mean heatmap over training "
                                                "frames in a checkpoint, for CostmapExtractor(baseline=...)",
                       description="Each layer's kernel-mean heatmap, its per-pixel mean and standard deviation over frames spread "
                                   "evenly through a dataset (the network's training data), written into the checkpoint's JSON "
                                   "(info.heatmap_baseline), the weights untouched. No label is read.")
    p.add_argument("checkpoint", help="a checkpoint (path stem, .safetensors or .json); its JSON is updated")
    p.add_argument("--data", required=True, help="a dataset folder (airl collect)")
    p.add_argument("--frames", type=int, default=2000, help="frames used, spread evenly")
    p.add_argument("--layers", nargs="+", default=None, help="layers to measure (default: AIRL's frozen layer, airl.settings.AIRL_LAYER)")
    p.set_defaults(func=_cmd_heatmap_baseline)
    return parser


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    # `kill` stops a long command as Ctrl-C does: workers are ended, what was written stays.
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("interrupted: what was written is kept; run the same command again to resume", file=sys.stderr)
        return 130
    except (ValueError, TypeError, OSError, MemoryError) as e:
        print(f"airl {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
