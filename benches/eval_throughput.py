"""The evaluation's throughput, before against after, side by side in one run (issue 53, 2).

A fixed set: 40 runs, AIRL and ACP on B and random:7, both directions, 5 attempts each, one
lap (``airl eval``'s own pool, every core). ``--before DIR`` is a checkout of the commit the
work starts from, with its extension built in place (``python/airl/_core*.so``); the tree
this script sits in is "after". The two alternate ``--repeats`` times, so a drift of the
machine's speed falls on both; the wall times' medians give the ratio. The CPU share is the
process tree's CPU seconds over wall seconds and cores. The runs' rows must be the same
(``benches/compare_runs.py``), or the script exits 1.

    git worktree add /tmp/base START && (build its _core into /tmp/base/python/airl)
    python benches/eval_throughput.py --before /tmp/base --markdown docs/results/eval_throughput.md
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _report import command_table, cpu

HERE = Path(__file__).resolve().parents[1]
SET = ["--methods", "airl", "acp", "--tracks", "B", "random:7", "--directions", "ccw", "cw", "--attempts", "5"]


def timed_eval(tree: Path, out: Path, laps: str, extra: list[str]) -> tuple[float, float]:
    """Wall seconds and the CPU share of one ``airl eval`` of the set with ``tree``'s package."""
    import psutil

    env = {**os.environ, "PYTHONPATH": str(tree / "python")}
    cmd = [sys.executable, "-m", "airl.cli", "eval", "--out", str(out), *SET, "--laps", laps, "--quiet", *extra]
    start = time.perf_counter()
    proc = psutil.Popen(cmd, env=env, cwd=tempfile.gettempdir())
    cpu_s: dict[int, float] = {}
    while proc.poll() is None:  # the pool's workers end before the parent: sample them while they live
        for p in [proc, *proc.children(recursive=True)]:
            try:
                t = p.cpu_times()
                cpu_s[p.pid] = t.user + t.system
            except psutil.Error:
                pass
        time.sleep(0.2)
    wall = time.perf_counter() - start
    if proc.returncode:
        raise SystemExit(f"{' '.join(cmd)}: exit {proc.returncode}")
    return wall, sum(cpu_s.values()) / wall / (os.cpu_count() or 1)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before", required=True, help="a checkout of the starting commit, its extension built in place")
    ap.add_argument("--repeats", type=int, default=2, help="alternating before/after pairs (default 2)")
    ap.add_argument("--laps", default="1", help="lap cap per run (default 1, the experiment's)")
    ap.add_argument("--set", nargs="*", default=[], help="extra airl eval options for both (e.g. --workers 2)")
    ap.add_argument("--work", default=None, help="folder for the runs (default: a temporary one)")
    ap.add_argument("--markdown", help="also write the table here")
    args = ap.parse_args()
    before = Path(args.before).resolve()
    if not list((before / "python/airl").glob("_core*.so")):
        ap.error(f"--before: {before}/python/airl has no built _core extension")
    work = Path(args.work or tempfile.mkdtemp(prefix="eval_throughput_"))
    times: dict[str, list[float]] = {"before": [], "after": []}
    shares: dict[str, list[float]] = {"before": [], "after": []}
    for r in range(args.repeats):
        for side, tree in (("before", before), ("after", HERE)):
            out = work / f"{side}{r}"
            wall, share = timed_eval(tree, out, args.laps, args.set)
            times[side].append(wall)
            shares[side].append(share)
            print(f"{side} {r}: {wall:.1f} s, CPU {100 * share:.0f} %", flush=True)
    same = subprocess.run([sys.executable, str(HERE / "benches/compare_runs.py"), str(work / "before0/runs.csv"), str(work / "after0/runs.csv")],
                          check=False, capture_output=True, text=True)
    b, a = statistics.median(times["before"]), statistics.median(times["after"])
    lines = [(f"{cpu()}; 40 runs (AIRL and ACP on B and random:7, both directions, 5 attempts, {args.laps} lap), "
              f"{args.repeats} alternating repeats; before: {before}"),
             "", "| side | wall (s), each repeat | median wall (s) | CPU share of the cores | runs per hour |", "| --- | --- | --- | --- | --- |"]
    for side, med in (("before", b), ("after", a)):
        lines.append(f"| {side} | {', '.join(f'{t:.1f}' for t in times[side])} | {med:.1f} | "
                     f"{100 * statistics.median(shares[side]):.0f} % | {40 * 3600 / med:.0f} |")
    lines += ["", f"After / before wall time: **{a / b:.2f}x**. Rows: {same.stdout.strip()}"]
    command_table("eval_throughput.py", sys.argv[1:], lines, args.markdown)
    return 1 if same.returncode else 0


if __name__ == "__main__":
    raise SystemExit(main())
