"""A markdown table of an ``airl costmap-score`` CSV, one row per method: precision, recall
and IoU averaged over the cells (track x shift x offset), the worst cell's IoU, the lane's
false cost averaged over the cells (where the file has it), and each cell's IoU; where the
file has the plan-to-expert distance, a second table of it per cell, with the cells where
the first method's is below every other's counted.

    python research/score_table.py results/score/costmap_score.csv --markdown table.md [--sort iou]
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections import defaultdict

import numpy as np

from _records import emit


def cell(r: dict) -> str:
    """A cell's name: the track, its shift and its offset (files before the offset column
    read as on the path)."""
    offset = float(r.get("offset") or 0.0)
    return r["track"] + (f" s{r['shift']}" if str(r["shift"]) != "0" else "") + (f" {offset:+g} m" if offset else "")


def table(rows: list[dict], sort: str | None = None) -> str:
    by: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        by[r["method"]].append(r)
    cells = list(dict.fromkeys(cell(r) for r in rows))
    mean = lambda rs, k: float(np.nanmean([float(r[k]) for r in rs]))  # noqa: E731
    order = list(by)
    if sort:
        order.sort(key=lambda m: -mean(by[m], sort))
    # Files before the lane's column have none, and their tables stay as they were.
    lane = any(r.get("lane_false_cost") not in (None, "") for r in rows)
    head = ["method", "precision", "recall", "IoU", "worst IoU"] + (["lane false cost"] if lane else []) + [f"IoU {c}" for c in cells]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for m in order:
        rs = by[m]
        per = {cell(r): float(r["iou"]) for r in rs}
        vals = [mean(rs, "precision"), mean(rs, "recall"), mean(rs, "iou"), min(per.values())] + ([mean(rs, "lane_false_cost")] if lane else [])
        lines.append("| " + " | ".join([f"`{m}`"] + [f"{v:.3f}" for v in vals] + [f"{per.get(c, float('nan')):.2f}" for c in cells]) + " |")
    if all(r.get("plan_distance") not in (None, "") for r in rows):
        lines += ["", "Plan-to-expert distance (m; modified Hausdorff, the method's planner on the frame's costmap against the "
                  "expert's next poses), mean over the frames:", ""]
        lines += ["| method | mean | " + " | ".join(cells) + " |", "|" + " --- |" * (len(cells) + 2)]
        dist = {m: {cell(r): float(r["plan_distance"]) for r in by[m]} for m in order}
        for m in order:
            lines.append("| " + " | ".join([f"`{m}`", f"{np.mean(list(dist[m].values())):.3f}"] + [f"{dist[m].get(c, float('nan')):.2f}" for c in cells]) + " |")
        if len(order) > 1:
            first, rest = order[0], order[1:]
            below = [c for c in cells if all(dist[first].get(c, np.inf) < dist[o].get(c, -np.inf) for o in rest)]
            lines += ["", f"`{first}`'s is below every other method's in {len(below)} of {len(cells)} cells."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("csv", nargs="+", help="costmap_score.csv files (rows are joined)")
    p.add_argument("--markdown", help="write the table here (default: print it)")
    p.add_argument("--sort", choices=["precision", "recall", "iou"], help="sort the methods by this mean (default: as they come)")
    args = p.parse_args(argv)
    rows = [r for path in args.csv for r in csv.DictReader(open(path))]
    if not rows:
        print("no rows", file=sys.stderr)
        return 1
    return emit(table(rows, args.sort), args.markdown)


if __name__ == "__main__":
    sys.exit(main())
