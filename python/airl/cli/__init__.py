"""The ``airl`` command line: one module per command, each with ``add(sub, set_help)``, which
declares its options, and ``run(args)``, which does the work. A new command is one module plus
one name in ``COMMANDS``."""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import warnings

from airl.cli._common import shown

#: The commands in the order ``airl --help`` lists them: module names under ``airl.cli``.
COMMANDS = (
    "drive", "eval", "costmap_score", "collect", "import_bag", "show_track", "expert_lap",
    "train", "train_acp", "train_irl", "heatmaps", "reproduce", "export", "kernel_weights", "heatmap_baseline",
)


def build_parser() -> argparse.ArgumentParser:
    from airl.settings import setting_names

    set_help = ("change a setting of the image-space planner, its cost terms or AIRL's extractor for this run; "
                "unknown keys are refused. Keys and their values in force: "
                + ", ".join(f"{k}={shown(v)}" for k, v in setting_names().items()))

    parser = argparse.ArgumentParser(prog="airl", description="Approximate Inverse Reinforcement Learning: tools for the driving world.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"airl.cli.{name}").add(sub, set_help)
    return parser


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    # `kill` stops a long command as Ctrl-C does: workers are ended, what was written stays.
    signal.signal(signal.SIGTERM, _interrupt)
    # An old setting's name warns once on the command line too (Python hides DeprecationWarning
    # outside __main__ by default).
    warnings.filterwarnings("default", category=DeprecationWarning, module=r"airl(\.|$)")
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("interrupted: what was written is kept; run the same command again to resume", file=sys.stderr)
        return 130
    except (ValueError, TypeError, OSError, MemoryError) as e:
        print(f"airl {args.command}: error: {e}", file=sys.stderr)
        return 2
