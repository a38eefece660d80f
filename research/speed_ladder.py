"""The planner's speed ladder: the oracle (image-space MPPI on the true costmap) at several
desired speeds, one ``airl eval --set speed.desired_speed=V`` per speed and set of tracks,
kept under ``--out/vV`` (a stopped sweep resumes); then one table per speed and track.

    python research/speed_ladder.py --out results/ladder --rung 8:A,B:20 --rung 8:C,random:7:10 \\
        --rung 6.5:A,B,C,random:7:5 --csv docs/results/speed_ladder_runs.csv --markdown docs/results/speed_ladder_table.md

A rung is SPEED:TRACK,TRACK...:ATTEMPTS (attempts per direction). ``--set model.name=dynamic
--label dynamic`` plans with the dynamic model. ``--table-from RUNS.csv ...`` prints the
table of committed runs (``desired_speed`` and ``planner`` columns).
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


def _rung(text: str) -> tuple[float, list[str], int]:
    try:
        speed, tracks, attempts = text.split(":", 1)[0], text.split(":", 1)[1].rsplit(":", 1)[0], text.rsplit(":", 1)[1]
        return float(speed), tracks.split(","), int(attempts)
    except (IndexError, ValueError):
        raise argparse.ArgumentTypeError(f"{text!r}: expected SPEED:TRACK,TRACK...:ATTEMPTS") from None


def table(rows: list[dict]) -> list[str]:
    from airl import Track

    lines = ["| desired speed (m/s) | planner | track | runs | finished | crashed | mean / max cross-track (m) | lap time, mean of finished (s) |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    keys = sorted({(float(r["desired_speed"]), r["planner"], r["track"]) for r in rows})
    for speed, planner, track in keys:
        rs = [r for r in rows if (float(r["desired_speed"]), r["planner"], r["track"]) == (speed, planner, track)]
        t = Track.named(track)
        done = [r for r in rs if (int(r["laps"]) >= 1 if t.closed else float(r["progress"]) >= t.length - 0.1)]
        lap = f"{np.mean([float(r['seconds']) for r in done]):.1f}" if done else "-"
        lines.append(f"| {speed:g} | {planner} | {track} | {len(rs)} | {len(done)} | {sum(int(r['crashed']) for r in rs)} | "
                     f"{np.mean([float(r['mean_cross_track']) for r in rs]):.2f} / {max(float(r['max_cross_track']) for r in rs):.2f} | {lap} |")
    return lines


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", help="one results folder per rung under it")
    p.add_argument("--rung", action="append", type=_rung, default=[], help="SPEED:TRACK,TRACK...:ATTEMPTS (repeatable)")
    p.add_argument("--laps", default="1")
    p.add_argument("--set", nargs="+", default=[], metavar="KEY=VALUE", help="more airl eval --set settings")
    p.add_argument("--label", default="kinematic", help="the planner column of these runs (default kinematic)")
    p.add_argument("--markdown")
    p.add_argument("--csv")
    p.add_argument("--table-from", nargs="+", help="RUNS.csv files (with desired_speed and planner columns)")
    args = p.parse_args()
    if args.table_from:
        rows = [r for path in args.table_from for r in csv.DictReader(open(path))]
    else:
        if not args.out or not args.rung:
            p.error("--out and --rung are needed (or --table-from)")
        rows = []
        for k, (speed, tracks, attempts) in enumerate(args.rung):
            out = Path(args.out) / f"{args.label}-v{speed:g}-{k}"
            cmd = ["airl", "eval", "--out", str(out), "--methods", "oracle", "--tracks", *tracks, "--attempts", str(attempts),
                   "--laps", args.laps, "--quiet", "--set", f"speed.desired_speed={speed:g}", *args.set]
            print("$", " ".join(cmd), flush=True)
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            rows += [{"desired_speed": f"{speed:g}", "planner": args.label, **r} for r in csv.DictReader(open(out / "runs.csv"))]
    lines = table(rows)
    write_runs(rows, args.csv)
    return command_table("speed_ladder.py", sys.argv[1:], lines, args.markdown)


if __name__ == "__main__":
    sys.exit(main())
