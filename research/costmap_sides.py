"""A method's costmap by side and by direction: the offline score (``airl costmap-score``) of
the image's left and right halves, counter-clockwise and clockwise. The offline score drives
counter-clockwise only; the experiment drives both ways, and AIRL's laps there differ by
direction on some tracks. Counter-clockwise the inner border is on the left.

    python research/costmap_sides.py --tracks A B D E random:7 --frames 60 \
        --runs docs/results/eval_ours_runs.csv --markdown docs/results/costmap_sides.md \
        --png docs/results/figures/costmap_sides.png

``--runs`` adds the method's laps in the closed loop per track and direction, from an
``airl eval`` runs file; ``--png`` draws a few frames of the first track each way, the
costmap in red over the image and the true cost it misses in blue.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

FIGURE_FRAMES = 5


def overlay(image: np.ndarray, costmap: np.ndarray, truth: np.ndarray) -> np.ndarray:
    out = np.asarray(image, dtype=np.float64).copy()
    out[costmap] = 0.5 * out[costmap] + [127, 0, 0]
    missed = truth & ~costmap
    out[missed] = 0.5 * out[missed] + [0, 0, 127]
    return np.concatenate([np.asarray(image, dtype=np.uint8), out.astype(np.uint8)], axis=0)


def laps(runs: Path, method: str) -> dict[tuple[str, str], str]:
    from airl.evaluation.experiment import read_rows

    done: dict[tuple[str, str], list[bool]] = {}
    for r in read_rows(Path(runs)):
        if r["method"] == method:
            done.setdefault((r["track"], r["direction"]), []).append(r["laps"] >= 1)
    return {k: f"{sum(v)}/{len(v)}" for k, v in done.items()}


def main() -> int:
    import airl
    from airl.evaluation.costmap_score import _source, expert_frames, lane, near_field, score
    from airl.sim.labels import true_costmap

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--method", default="airl", help="an image-space method (default airl)")
    ap.add_argument("--tracks", nargs="+", required=True, help="presets or random:SEED")
    ap.add_argument("--frames", type=int, default=60, help="frames per track and direction (default 60)")
    ap.add_argument("--runs", help="an airl eval runs.csv: add the method's laps per track and direction")
    ap.add_argument("--markdown", help="also write the table here")
    ap.add_argument("--csv", help="also write the rows here")
    ap.add_argument("--png", help="draw frames of the first track, both ways, here")
    args = ap.parse_args()

    camera = airl.Camera()
    near, ahead = near_field(camera), lane(camera)
    left = np.zeros_like(near)
    left[:, : near.shape[1] // 2] = True
    done = laps(Path(args.runs), args.method) if args.runs else {}
    rows, drawn = [], []
    for t in args.tracks:
        for d in ("ccw", "cw"):
            data = expert_frames(t, args.frames, direction=d)
            source, method = _source(args.method, airl.Track.named(t), camera)
            source.reset()
            maps = [np.asarray(source(f["obs"], f["info"] if method.privileged else None)) > 0.5 for f in data]
            labels = [f["labels"] for f in data]
            for half, side in (("left", left), ("right", ~left)):
                s = score(maps, labels, near & side, lane_mask=ahead & side)
                border = "inner" if (half == "left") == (d == "ccw") else "outer"
                rows.append({"track": t, "direction": d, "half": half, "border": border, "frames": len(data),
                             "recall": s["recall"], "precision": s["precision"], "lane_false_cost": s["lane_false_cost"],
                             "laps": done.get((t, d), "")})
            if t == args.tracks[0]:
                shown = range(0, len(data), max(1, len(data) // FIGURE_FRAMES))[:FIGURE_FRAMES]
                drawn.append(np.concatenate([overlay(data[i]["obs"]["image"], maps[i], true_costmap(labels[i]))
                                             for i in shown], axis=1))
    head = ["track", "direction", "half", "border", "frames", "recall", "precision", "lane_false_cost"] + (["laps"] if done else [])
    lines = [f"{args.method}'s costmap in the near field by image half, {args.frames} frames along the expert's path each way"
             + (f"; laps in the closed loop from `{args.runs}`" if done else "") + ".", "",
             "| " + " | ".join(head) + " |", "| " + " | ".join("---" for _ in head) + " |"]
    for r in rows:
        lines.append("| " + " | ".join(f"{r[k]:.3f}" if isinstance(r[k], float) else str(r[k]) for k in head) + " |")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.markdown:
        Path(args.markdown).write_text(text)
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=head)
            w.writeheader()
            w.writerows({k: (round(r[k], 4) if isinstance(r[k], float) else r[k]) for k in head} for r in rows)
    if args.png and drawn:
        import imageio.v3 as iio

        iio.imwrite(args.png, np.concatenate(drawn, axis=0))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
