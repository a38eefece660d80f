"""The image-space planner's settings, chosen on tuning starts (README, "Choosing the planner's
settings"): each variant of ``IMAGE_PLANNER`` runs ``airl eval`` with the tuning base seed 1,
whose starts the experiment (base seed 0) never uses, on the training track A and on a random
track that no evaluation uses. The table goes to stdout and ``--markdown``.

    python research/planner_tuning.py --out results/tuning/oracle --methods oracle --attempts 4 \
        --variants point body body+ess100 body+ess400 body+iter2 body+delay1 body+memory10 body+dynamic

Runs are kept per variant under ``--out``, so an interrupted sweep resumes.
``--table-from docs/results/planner_tuning_runs.csv`` prints the table of the committed runs.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

#: name -> overrides of IMAGE_PLANNER. "point" is the paper's cost (the CG alone).
VARIANTS = {
    "point": "crash.footprint=0",
    "body": "crash.footprint=1",
    "body+ess100": "crash.footprint=1 mppi.target_ess=100",
    "body+ess400": "crash.footprint=1 mppi.target_ess=400",
    "body+iter2": "crash.footprint=1 mppi.iterations=2",
    "body+delay1": "crash.footprint=1 mppi.delay_steps=1",
    "body+memory10": "crash.footprint=1 crash.memory=10",
    "body+dynamic": "crash.footprint=1 model.name=dynamic",
    "point+ess100": "crash.footprint=0 mppi.target_ess=100",
    "point+ess400": "crash.footprint=0 mppi.target_ess=400",
    "point+iter2": "crash.footprint=0 mppi.iterations=2",
    "point+delay1": "crash.footprint=0 mppi.delay_steps=1",
    "point+memory10": "crash.footprint=0 crash.memory=10",
    "point+dynamic": "crash.footprint=0 model.name=dynamic",
}


def _cell(r: dict) -> tuple[str, int]:
    """A run's cell: its track at one look shift (runs from before the shifts have none)."""
    return r["track"], int(r.get("shift") or 0)


def summary(rows: list[dict]) -> list[str]:
    from airl import Track

    lines = ["| method | variant | track | runs | finished | crashed | first-10-m crashes | mean travel (m) |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    # Shift 0 (every table before the shifts) keeps the track's name alone.
    cell = lambda r: r["track"] if _cell(r)[1] == 0 else f'{r["track"]} shift {r["shift"]}'  # noqa: E731
    order = {v: i for i, v in enumerate(dict.fromkeys([*VARIANTS, *(r["variant"] for r in rows)]))}
    keys = sorted({(r["method"], r["variant"], cell(r)) for r in rows}, key=lambda k: (k[0], order[k[1]], k[2]))
    for m, v, t in keys:
        rs = [r for r in rows if (r["method"], r["variant"], cell(r)) == (m, v, t)]
        track = Track.named(rs[0]["track"])
        done = sum((int(r["laps"]) >= 1) if track.closed else (float(r["progress"]) >= track.length - 0.1) for r in rs)
        crashed = sum(int(r["crashed"]) for r in rs)
        early = sum(int(r["crashed"]) and float(r["distance"]) < 10.0 for r in rs)
        lines.append(f"| {m} | {v} | {t} | {len(rs)} | {done} | {crashed} | {early} | {np.mean([float(r['distance']) for r in rs]):.1f} |")
    return lines


def per_variant(rows: list[dict]) -> list[str]:
    """What the rule of README step 9 reads, per variant: the mean over its cells of each
    cell's mean travel, and the laps finished on the training track A's cells."""
    lines = ["| method | variant | cells | mean travel over the cells (m) | laps finished on A's cells |", "| --- | --- | --- | --- | --- |"]
    for m, v in dict.fromkeys((r["method"], r["variant"]) for r in rows):
        rs = [r for r in rows if (r["method"], r["variant"]) == (m, v)]
        cells = {_cell(r): [float(x["distance"]) for x in rs if _cell(x) == _cell(r)] for r in rs}
        on_a = [r for r in rs if r["track"] == "A"]
        laps = f"{sum(int(r['laps']) >= 1 for r in on_a)} of {len(on_a)}" if on_a else "-"
        lines.append(f"| {m} | {v} | {len(cells)} | {np.mean([np.mean(d) for d in cells.values()]):.1f} | {laps} |")
    return lines


def main() -> int:
    from airl.evaluation.experiment import evaluate, plan
    from airl.settings import TUNING_SEED, parse_planner

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/tuning")
    ap.add_argument("--methods", nargs="+", default=["oracle", "airl"])
    ap.add_argument("--tracks", nargs="+", default=["A", "random:100"])
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), help=f"names from {', '.join(VARIANTS)}, or NAME=KEY=VALUE,KEY=VALUE")
    ap.add_argument("--attempts", type=int, default=4, help="per track and direction (default 4)")
    ap.add_argument("--shift", type=int, nargs="+", default=[0], help="look shifts of each track (default 0, its own look)")
    ap.add_argument("--workers", type=int, default=0)
    ap.add_argument("--markdown", help="also write the table here")
    ap.add_argument("--csv", help="also write every run, with its variant, here")
    ap.add_argument("--per-variant", action="store_true", help="add a table per variant: the mean over its cells and A's laps")
    ap.add_argument("--table-from", nargs="+", help="print the table of CSVs written by --csv (a run in several keeps its last), "
                    "write it to --markdown and the runs to --csv, and run nothing")
    args = ap.parse_args()

    rows: list[dict] = []
    if args.table_from:
        runs: dict[tuple, dict] = {}
        for path in args.table_from:
            with open(path, newline="") as f:
                for r in csv.DictReader(f):
                    runs[(*(r[k] for k in ("method", "variant", "track", "direction", "attempt", "seed")), r.get("shift") or "0")] = r
        rows = list(runs.values())
        _write(rows, args)
        return 0

    for item in args.variants:
        name, _, spec = item.partition("=")
        spec = spec.replace(",", " ") if spec else VARIANTS[name]
        planner = parse_planner(spec.split())
        specs = plan(args.methods, args.tracks, ["ccw", "cw"], args.attempts, 1.0, seed=TUNING_SEED, planner=planner,
                     shifts=args.shift)
        out = Path(args.out) / name
        print(f"== {name}: {planner}", flush=True)
        for r in evaluate(specs, out, workers=args.workers, progress=False):
            rows.append({**r, "variant": name, "planner": spec})
        print("\n".join(summary([r for r in rows if r["variant"] == name])), flush=True)
    _write(rows, args)
    return 0


def _write(rows: list[dict], args: argparse.Namespace) -> None:
    text = "\n".join(summary(rows) + (["", *per_variant(rows)] if args.per_variant else []))
    print(text)
    if args.markdown:
        Path(args.markdown).write_text(text + "\n")
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    raise SystemExit(main())
