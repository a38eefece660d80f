"""Where on a track the runs of an ``airl eval`` crashed: each crash's arc length along the
centre line (metres from the start line, counter-clockwise), from the run's start (drawn from
its seed, as the eval draws it) and its progress. With the track's turns beside them, it tells
a crash at one place (a turn's exit, say) from crashes spread along the lap.

    python research/crash_places.py docs/results/eval_ours_runs.csv --methods airl --tracks A B E \
        --markdown docs/results/crash_places.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

#: A stretch of centre line whose curvature exceeds this (1/m) is a turn.
TURN_CURVATURE = 0.05


def turns(track) -> list[tuple[float, float]]:
    """The turns' arc-length ranges (m), from the centre line's curvature."""
    heading = np.unwrap(np.asarray(track.headings, dtype=np.float64))
    ds = track.length / len(heading)
    bent = np.abs(np.gradient(heading) / ds) > TURN_CURVATURE
    out, start = [], None
    for i, b in enumerate(bent):
        if b and start is None:
            start = i
        if not b and start is not None:
            out.append((start * ds, i * ds))
            start = None
    if start is not None:
        out.append((start * ds, len(bent) * ds))
    return [(a, b) for a, b in out if b - a >= 2.0]  # a few metres at least, not a kink


def main() -> int:
    from airl import Track
    from airl.evaluation.experiment import read_rows
    from airl.sim import TrackEnv

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", help="a runs.csv written by airl eval")
    ap.add_argument("--methods", nargs="+", required=True)
    ap.add_argument("--tracks", nargs="+", required=True, help="closed tracks (an open course has no lap to place a crash on)")
    ap.add_argument("--markdown", help="also write the table here")
    args = ap.parse_args()
    rows = [r for r in read_rows(Path(args.runs)) if r["method"] in args.methods and r["track"] in args.tracks]
    lines = [f"Where the runs of `{args.runs}` crashed: arc length along the centre line (m from the start line, "
             "counter-clockwise) at each crash, from the run's start and its progress.", "",
             "| method | track | direction | runs | crashes | crash places (m) | turns (m) |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for m in args.methods:
        for t in args.tracks:
            track = Track.named(t)
            if not track.closed:
                raise SystemExit(f"tracks: {t!r} is an open course")
            bends = ", ".join(f"{a:.0f}-{b:.0f}" for a, b in turns(track))
            for d in ("ccw", "cw"):
                runs = [r for r in rows if r["method"] == m and r["track"] == t and r["direction"] == d and r["shift"] == 0]
                if not runs:
                    continue
                env = TrackEnv(t, direction=d)
                places = []
                for r in runs:
                    if not r["crashed"]:
                        continue
                    _, info = env.reset(seed=r["seed"])
                    start = float(track.locate(info["state"][None, :2])["s"][0])
                    places.append((start + (1.0 if d == "ccw" else -1.0) * r["progress"]) % track.length)
                shown = ", ".join(f"{p:.0f}" for p in sorted(places)) or "none"
                lines.append(f"| {m} | {t} ({track.length:.0f} m) | {d} | {len(runs)} | {len(places)} | {shown} | {bends} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.markdown:
        Path(args.markdown).write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
