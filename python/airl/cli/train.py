"""airl train: train the E2E imitation network on datasets (resumable)."""

from __future__ import annotations

import argparse

from airl.cli._common import options_given, track_name


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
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
    p.add_argument("--dagger-tracks", nargs="+", type=track_name)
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
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from airl.learning.train import TrainConfig, train

    names = ("preset", "width", "epochs", "batch_size", "lr", "seed", "val_episodes", "dagger_rounds", "dagger_epochs",
             "dagger_frames", "dagger_tracks", "dagger_looks", "dagger_episode_seconds", "mixing", "image_size", "init", "weight_init")
    kwargs = options_given(args, **{n: n for n in names})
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
