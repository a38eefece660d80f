"""The costmaps a closed loop meets: the eval's runs again, each step's costmap scored against
the true one at the car's pose, over the whole run and over its last second.

    python research/crash_frames.py --methods airl:conv4+pool3:otsu:pan-cpu-A-aug ... --tracks A --shift 0 2 \\
        --attempts 4 --seed 1 --csv runs.csv --markdown table.md

Each run is written to ``--csv`` as it ends; run the same command again and it goes on from
there (a run is deterministic, so a resumed table equals an unbroken one).

The runs are ``airl eval``'s (the same specs, starts and loop, so the same distances as an
eval with these arguments): an observer beside the controller renders the labels at each
step's pose and compares the costmap the controller planned on with them. Per run it keeps the
near-field recall (true cost marked) and the lane false cost (drivable ground in the car's own
lane marked; ``airl.evaluation.costmap_score``), over the run and over its last second. A
crash whose last second has a high recall was seen and driven into anyway (the planner, or
cost in the lane that left no way); one with a low recall drove into a border the costmap
did not mark.
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections import defaultdict
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from _records import emit

#: The last stretch of a run that is scored apart: one second at 50 Hz.
LAST_STEPS = 50
FIELDS = ["method", "track", "shift", "direction", "attempt", "distance", "crashed", "steps",
          "recall", "lane_false_cost", "recall_last", "lane_false_cost_last"]


class CostmapWitness:
    """A ``drive`` observer: per step, the costmap's true positives and the truth's pixels in
    the near field, and its cost on the lane's drivable pixels and their count."""

    def __init__(self, env: Any):
        from airl.evaluation.costmap_score import lane, near_field

        base = env.unwrapped
        # The renderer itself, not the loop's timed wrapper: these frames are not the car's.
        self.renderer = base.renderer
        self.near, self.lane = near_field(base.camera), lane(base.camera)
        self.steps: list[tuple[int, int, int, int]] = []

    def add(self, step: int, obs: dict, info: dict, controller: Any, **_: Any) -> None:
        from airl.evaluation.costmap_score import binary
        from airl.sim.labels import DRIVABLE, true_costmap

        costmap = getattr(controller, "costmap", None)
        if costmap is None:
            return
        state = info["state"]
        labels = self.renderer.render(state[:3], roll=float(state[3]))[1]
        # A continuous costmap (IRL's) read as the offline score reads it: Otsu's over the near field.
        pred = binary(costmap, self.near) > 0.5
        truth = true_costmap(labels) & self.near
        free = self.lane & (labels == DRIVABLE)
        self.steps.append((int((pred & truth).sum()), int(truth.sum()), int((pred & free).sum()), int(free.sum())))

    def close(self) -> None:
        pass

    def shares(self, last: int | None = None) -> tuple[float, float]:
        """(recall, lane false cost) summed over the run's steps, or its last ``last``."""
        a = np.asarray(self.steps[-last:] if last else self.steps, np.int64).reshape(-1, 4).sum(axis=0)
        return (a[0] / a[1] if a[1] else float("nan")), (a[2] / a[3] if a[3] else float("nan"))


def _one(spec: Any) -> dict:
    from airl.evaluation.experiment import run_one

    seen: list[CostmapWitness] = []
    row = run_one(spec, observers=lambda env: seen.append(CostmapWitness(env)) or seen)
    recall, lane = seen[0].shares()
    recall_last, lane_last = seen[0].shares(LAST_STEPS)
    return {**{k: row[k] for k in ("method", "track", "shift", "direction", "attempt", "distance", "crashed")},
            "steps": len(seen[0].steps), "recall": recall, "lane_false_cost": lane, "recall_last": recall_last,
            "lane_false_cost_last": lane_last}


def table(rows: list[dict]) -> str:
    by: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        by[r["method"]].append(r)
    head = ["method", "runs", "travel, mean", "crashed", "recall: runs / last second of crashes",
            "lane false cost: runs / last second of crashes"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    f = lambda rs, k: float(np.nanmean([float(r[k]) for r in rs])) if rs else float("nan")  # noqa: E731
    for m, rs in by.items():
        crashed = [r for r in rs if int(r["crashed"])]
        lines.append(f"| `{m}` | {len(rs)} | {f(rs, 'distance'):.1f} m | {len(crashed)} | {f(rs, 'recall'):.3f} / "
                     f"{f(crashed, 'recall_last'):.3f} | {f(rs, 'lane_false_cost'):.3f} / {f(crashed, 'lane_false_cost_last'):.3f} |")
    return "\n".join(lines) + ("\n\nPer run, summed over its steps; the means are over runs. The last second: the "
                               f"{LAST_STEPS} steps before a crash.\n")


def _key(r: dict) -> tuple:
    return (r["method"], r["track"], int(r["shift"]), r["direction"], int(r["attempt"]))


def _read(path: Path) -> list[dict]:
    """The runs already in ``path``; a row torn by a kill (too few fields) is dropped."""
    if not path.exists():
        return []
    with open(path, newline="") as fh:
        return [r for r in csv.DictReader(fh) if None not in r.values() and len(r) == len(FIELDS)]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--methods", nargs="+", required=True, help="image-space methods, as airl eval takes them")
    p.add_argument("--tracks", nargs="+", default=["A"])
    p.add_argument("--shift", nargs="+", type=int, default=[0])
    p.add_argument("--attempts", type=int, default=4, help="per direction (default 4)")
    p.add_argument("--laps", type=float, default=1.0)
    p.add_argument("--seed", type=int, default=1, help="the eval's base seed (default 1, the tuning starts)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--csv", required=True, help="the runs, one row each as it ends; run again, it resumes from here")
    p.add_argument("--markdown", help="write the table here (default: print it)")
    args = p.parse_args(argv)

    from airl.control.methods import parse_method
    from airl.evaluation.experiment import plan

    for m in args.methods:
        if not parse_method(m)[0].image_space:
            p.error(f"--methods: {m!r} makes no costmap")
    try:
        specs = plan(args.methods, args.tracks, ["ccw", "cw"], args.attempts, args.laps, seed=args.seed, threads=1, shifts=args.shift)
    except ValueError as e:
        p.error(str(e))
    from tqdm import tqdm

    path = Path(args.csv)
    done = {_key(r): r for r in _read(path)}
    todo = [s for s in specs if s.key not in done]
    # Rewritten whole first, so that a torn row is gone before new ones follow it.
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(done.values())
        with get_context("spawn").Pool(max(1, args.workers)) as pool:
            for r in tqdm(pool.imap_unordered(_one, todo), total=len(specs), initial=len(specs) - len(todo), unit="run",
                          desc="closed-loop costmaps"):
                w.writerow({k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items()})
                fh.flush()
                done[_key(r)] = r
    rows = [done[s.key] for s in specs]
    # In the specs' order at the end, whatever order the workers finished in: the same file every time.
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        w.writerows({k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items()} for r in rows)
    tmp.replace(path)
    return emit(table(rows), args.markdown)


if __name__ == "__main__":
    sys.exit(main())
