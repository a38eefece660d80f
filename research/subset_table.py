"""The experiment's table on a subset of its runs: some tracks, methods or attempts. The
README uses it for Track A on the starts that no setting was ever chosen on (attempts 10-19
of base seed 0; the first layer ablation used attempts 0-9).

    python research/subset_table.py docs/results/eval_runs.csv --tracks A --first-attempt 10 \
        --markdown docs/results/eval_A_clean.md

With --csv it also writes the rows it keeps, as they stand in the runs file (its header and
lines unchanged), so a record derived from the experiment is a subset of it byte for byte.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path


def main() -> int:
    from airl.evaluation.experiment import read_rows
    from airl.evaluation.report import table

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", help="a runs.csv written by airl eval")
    ap.add_argument("--tracks", nargs="+", help="keep these tracks (default all)")
    ap.add_argument("--methods", nargs="+", help="keep these methods (default all)")
    ap.add_argument("--first-attempt", type=int, default=0, help="keep attempts from this one on")
    ap.add_argument("--last-attempt", type=int, default=None, help="and up to this one (default all)")
    ap.add_argument("--markdown", help="also write the table here")
    ap.add_argument("--csv", help="also write the rows it keeps here, as they stand in the runs file")
    args = ap.parse_args()

    def keep(r: dict) -> bool:
        return ((not args.tracks or r["track"] in args.tracks) and (not args.methods or r["method"] in args.methods)
                and int(r["attempt"]) >= args.first_attempt and (args.last_attempt is None or int(r["attempt"]) <= args.last_attempt))

    rows = [r for r in read_rows(Path(args.runs)) if keep(r)]
    if not rows:
        raise SystemExit(f"{args.runs}: no runs match")
    attempts = sorted({r["attempt"] for r in rows})
    text = f"Runs of `{args.runs}`, attempts {attempts[0]}-{attempts[-1]} ({len(rows)} runs).\n\n" + table(rows)
    print(text)
    if args.markdown:
        Path(args.markdown).write_text(text)
    if args.csv:
        with open(args.runs, newline="") as f:
            lines = f.read().splitlines(keepends=True)
        header = next(csv.reader(lines[:1]))
        kept = [line for line in lines[1:] if line.strip() and keep(dict(zip(header, next(csv.reader([line])))))]
        Path(args.csv).write_text(lines[0] + "".join(kept))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
