"""airl reproduce: list the README's tables and figures with their files and commands, or re-make them."""

from __future__ import annotations

import argparse
import sys

from airl.cli._common import checkout


def add(sub: argparse._SubParsersAction, set_help: str) -> None:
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
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    root = checkout(args.root)
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    from research import reproduce

    return reproduce.main(args.names, args.list, args.quick, args.dry_run, str(root), args.fresh, args.carry)
