"""IRL costmaps side by side, offline: the near-field AUROC of each (``irl_look.look``) on
each track, and their mean, the highest first; for choosing among runs on validation tracks
by the rule in docs/research/irl.md.

    python research/irl_compare.py runs/irl-head-looks60k:epoch-001 runs/irl-head-looks60k \\
        runs/irl-looks-reg1e-3 --tracks random:200 val-oval --frames 20 --markdown docs/results/x.md

A candidate is a run folder (its last epoch) or ``RUN:epoch-NNN``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from _records import command_table
from irl_look import look


def _split(candidate: str) -> tuple[str, str]:
    run, _, checkpoint = candidate.partition(":")
    return run, checkpoint or "last"


def compare(candidates: list[str], tracks: list[str], frames: int, work: str | None = None) -> list[dict]:
    """With ``work``, each candidate's result is kept there and read back by a later call with
    the same tracks and frames, so a stopped comparison resumes."""
    out = []
    for cand in candidates:
        cache = Path(work) / (cand.replace("/", "_").replace(":", "@") + ".json") if work else None
        key = {"tracks": tracks, "frames": frames}
        if cache and cache.is_file() and json.loads(cache.read_text())["key"] == key:
            out.append(json.loads(cache.read_text())["result"])
            continue
        run, checkpoint = _split(cand)
        rows, _, blank = look(run, tracks, frames, checkpoint=checkpoint)
        cfg = json.loads((Path(run) / "irl_state.json").read_text())["config"]
        meta = json.loads((Path(run) / f"{checkpoint}.json").read_text()).get("info", {})
        out.append({"candidate": cand, "costmap_reg": cfg.get("costmap_reg", 0.0), "epoch": meta.get("epoch"),
                    "auroc": {r["track"]: r["auroc"] for r in rows}, "mean": float(np.nanmean([r["auroc"] for r in rows])),
                    "plan_distance": float(np.mean([r["plan_distance"] for r in rows])), "blank_corr": blank["blank grey"]["corr"]})
        if cache:
            cache.parent.mkdir(parents=True, exist_ok=True)
            cache.write_text(json.dumps({"key": key, "result": out[-1]}))
    return sorted(out, key=lambda r: -r["mean"])


def markdown(results: list[dict], tracks: list[str], frames: int, max_plan: float | None = None) -> list[str]:
    lines = [f"Near-field AUROC of each costmap ({frames} frames a track along the expert's path; 1: every cost pixel "
             "above every free one, 0.5: chance), highest mean first; the mean plan-to-expert distance and the blank "
             "image's correlation with the expert's mean visitation beside it.", "",
             "| candidate | costmap_reg | epoch | " + " | ".join(tracks) + " | mean AUROC | plan-to-expert (m) | blank corr |",
             "| --- | --- | --- | " + " | ".join("---" for _ in tracks) + " | --- | --- | --- |"]
    for r in results:
        lines.append(f"| `{r['candidate']}` | {r['costmap_reg']:g} | {r['epoch']} | " + " | ".join(f"{r['auroc'][t]:.3f}" for t in tracks)
                     + f" | **{r['mean']:.3f}** | {r['plan_distance']:.3f} | {r['blank_corr']:.3f} |")
    lines += ["", f"Highest mean AUROC: `{results[0]['candidate']}`."]
    if max_plan is not None:
        kept = [r for r in results if r["plan_distance"] <= max_plan]
        lines.append(f"Highest mean AUROC with a mean plan-to-expert distance of at most {max_plan:g} m: "
                     + (f"`{kept[0]['candidate']}`." if kept else "none."))
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("candidates", nargs="+", help="run folders, or RUN:epoch-NNN")
    ap.add_argument("--tracks", nargs="+", required=True)
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--markdown")
    ap.add_argument("--max-plan-distance", type=float, help="also name the best of those whose mean plan-to-expert distance is at most this (m)")
    ap.add_argument("--work", help="a folder keeping each candidate's result, so a stopped comparison resumes")
    args = ap.parse_args()
    results = compare(args.candidates, args.tracks, args.frames, args.work)
    command_table("irl_compare.py", sys.argv[1:], markdown(results, args.tracks, args.frames, args.max_plan_distance), args.markdown)


if __name__ == "__main__":
    main()
