"""airl train-irl: learn a costmap from the demonstrations by MaxEnt IRL, MPPI in the loop (resumable)."""

from __future__ import annotations

import argparse

from airl.cli._common import options_given


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
    from airl.learning.irl import FOOTPRINTS, LOSSES, MODELS

    p = sub.add_parser("train-irl", help="learn a costmap from the demonstrations by MaxEnt IRL, MPPI in the loop (resumable)",
                       description="Options left out take airl.learning.irl.IrlConfig's defaults. The run resumes from its last "
                                   "finished epoch when the same command is run again; a larger --epochs extends it.")
    p.add_argument("--data", nargs="+", required=True, help="dataset folders written by airl collect (or airl import-bag)")
    p.add_argument("--out", required=True, help="run folder (created, or resumed if it holds this run)")
    p.add_argument("--model", choices=MODELS, help="head: over the frozen layers of --features (default); acp: ACP's "
                   "architecture from scratch")
    p.add_argument("--features", help="the E2E network whose frozen conv4 and pool3 the head reads (a bundled name or a "
                   "checkpoint; default the bundled 'pretrained')")
    p.add_argument("--loss", choices=LOSSES, help="maxent: the MaxEnt gradient, MPPI in the loop (default); pu: the "
                   "positive-unlabeled baseline, no planner")
    p.add_argument("--footprint", choices=FOOTPRINTS, help="where the visitations count the car: body (its outline, the "
                   "default) or point (its reference point)")
    p.add_argument("--epochs", type=int)
    p.add_argument("--streams", type=int, help="frames per step, one from each stream walking its episode")
    p.add_argument("--lr", type=float)
    p.add_argument("--weight-decay", type=float)
    p.add_argument("--costmap-reg", type=float, help="Triest's costmap regulariser: this times the cost, per pixel, added "
                   "to the MaxEnt gradient (default 0: none)")
    p.add_argument("--set", nargs="+", default=[], metavar="KEY=VALUE", dest="planner",
                   help="a setting of the planner in the loop (mppi.*, model.*, speed.*; e.g. mppi.noise_std=0.7,0.6); it shapes "
                        "the training, and the irl method drives with its own planner")
    p.add_argument("--max-steps", type=int, help="steps per epoch at most (default a whole pass)")
    p.add_argument("--val-frames", type=int, help="held-out frames planned on after each epoch")
    p.add_argument("--seed", type=int)
    p.add_argument("--threads", type=int, default=None, help="torch and MPPI threads (default: torch's choice)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from airl.learning.irl import IrlConfig, train_irl

    names = ("model", "features", "loss", "footprint", "epochs", "streams", "lr", "weight_decay", "costmap_reg", "max_steps", "val_frames", "seed")
    from airl.settings import parse_settings

    planner = {k: list(v) if isinstance(v, tuple) else v for k, v in parse_settings(args.planner).items()}
    config = IrlConfig(data=[str(d) for d in args.data], **options_given(args, **{n: n for n in names}), **({"planner": planner} if planner else {}))
    result = train_irl(config, args.out, progress=not args.quiet, threads=args.threads)
    if result["history"]:
        last = result["history"][-1]
        print(f"trained {last['epoch']} epochs: held-out plan-to-expert distance {last['val_plan_distance']:.3f} m")
    print(f"checkpoints in {result['out']} (last: {result['last']}.safetensors)")
    return 0
