"""Settings compared on the validation suite (``airl eval --suite validation``, ``airl.splits``):
one ``airl eval`` per variant, kept under ``--out/VARIANT`` (so a stopped sweep resumes), then
one table of the suite's score (laps finished per cell, cells weighed equally) and the
cross-track error per variant and method.

    python research/suite_tuning.py --out results/clearance --methods oracle --shift 0 --attempts 1 \\
        --variants none=clearance.weight=0 w1r1.5=clearance.weight=1,clearance.reach=1.5 --markdown docs/results/clearance_tuning.md

``--table-from RUNS.csv`` prints the table of committed runs (a ``variant`` column, or the
runs.csv of one ``airl eval`` whose methods are the candidates). Given several (one per
suite), each file's rows are a variant named by its folder, and the variant ``all`` scores
them together, every cell weighed equally.
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _records import command_table, write_runs  # noqa: E402


def _variant(text: str) -> tuple[str, list[str]]:
    name, sep, sets = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=KEY=VALUE[,KEY=VALUE...]")
    return name, [s for s in sets.split(",") if s]


def table(rows: list[dict]) -> list[str]:
    from airl.splits import suite_score

    lines = ["| variant | method | runs | cells | score (laps finished per cell) | crashed | mean cross-track (m) | max cross-track, mean of runs (m) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    # Runs of one `airl eval` (methods, no variants) read as the variant "-".
    v = lambda r: r.get("variant") or "-"  # noqa: E731
    for variant in dict.fromkeys(v(r) for r in rows):
        for method in dict.fromkeys(r["method"] for r in rows if v(r) == variant):
            rs = [r for r in rows if (v(r), r["method"]) == (variant, method)]
            sc = suite_score(rs, method)
            lines.append(f"| {variant} | {method} | {sc['runs']} | {sc['cells']} | {sc['score']:.3f} | {sum(int(r['crashed']) for r in rs)} | "
                         f"{sc['mean_cross_track']:.3f} | {np.mean([float(r['max_cross_track']) for r in rs]):.3f} |")
    return lines


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", help="one results folder per variant under it")
    p.add_argument("--suite", default="validation")
    p.add_argument("--methods", nargs="+", default=["oracle"])
    p.add_argument("--variants", nargs="+", type=_variant, default=[])
    p.add_argument("--shift", nargs="+", default=None, help="as airl eval --shift (default: the suite's)")
    p.add_argument("--attempts", default=None, help="as airl eval --attempts (default: the suite's)")
    p.add_argument("--tracks", nargs="+", default=None, help="as airl eval --tracks (default: the suite's)")
    p.add_argument("--laps", default=None, help="as airl eval --laps (a quick run; the score counts one-lap runs)")
    p.add_argument("--workers", default="0")
    p.add_argument("--markdown", help="also write the table here")
    p.add_argument("--csv", help="also write every run, with its variant, here")
    p.add_argument("--table-from", nargs="+", help="the table of committed runs instead (several: each, then all together)")
    args = p.parse_args()
    if args.table_from and len(args.table_from) == 1:
        rows = list(csv.DictReader(open(args.table_from[0])))
    elif args.table_from:
        rows = [{**r, "variant": Path(f).parent.name} for f in args.table_from for r in csv.DictReader(open(f))]
        rows += [{**r, "variant": "all"} for r in rows]
    else:
        if not args.out or not args.variants:
            p.error("--out and --variants are needed (or --table-from)")
        rows = []
        for name, sets in args.variants:
            out = Path(args.out) / name
            cmd = ["airl", "eval", "--suite", args.suite, "--out", str(out), "--methods", *args.methods, "--workers", args.workers, "--quiet"]
            cmd += ["--shift", *args.shift] if args.shift else []
            cmd += ["--attempts", args.attempts] if args.attempts else []
            cmd += ["--tracks", *args.tracks] if args.tracks else []
            cmd += ["--laps", args.laps] if args.laps else []
            cmd += ["--set", *sets] if sets else []
            print("$", " ".join(cmd), flush=True)
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            rows += [{"variant": name, **r} for r in csv.DictReader(open(out / "runs.csv"))]
    lines = table(rows)
    write_runs([r for r in rows if r.get("variant") != "all"] if args.table_from and len(args.table_from) > 1 else rows,
               args.csv if not args.table_from or len(args.table_from) > 1 else None)
    return command_table("suite_tuning.py", sys.argv[1:], lines, args.markdown)


if __name__ == "__main__":
    sys.exit(main())
