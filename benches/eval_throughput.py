"""The evaluation's throughput, before against after, side by side in one run (issue 53, 2).

A fixed set: 40 runs, AIRL and ACP on B and random:7, both directions, 5 attempts each, one
lap (``airl eval``'s own pool, every core). BEFORE_DIR and AFTER_DIR are what goes on
PYTHONPATH for each build, as for ``planner_ab.py``: a folder holding an ``airl`` package with
its compiled ``_core`` (``pip install --no-deps --target DIR CHECKOUT``, or ``python/`` after
a build in place). The two alternate ``--repeats`` times, so a drift of the machine's speed
falls on both; the wall times' medians give the ratio. The CPU share is the process tree's
CPU seconds over wall seconds and cores: how much of the machine the set keeps busy. The
runs' rows must be the same (``benches/compare_runs.py``), or the script exits 1.

Then, with AFTER's package, where a step's time goes: one run of each method on B (attempt 0,
ccw) in this process, one thread, each stage's mean per step (the controller's costmap and
MPPI, the camera image, and the rest of the simulator's step).

    python benches/eval_throughput.py BEFORE_DIR AFTER_DIR --markdown docs/results/eval_throughput.md
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _report import add_builds, builds, command_table, cpu

HERE = Path(__file__).resolve().parents[1]
TRACKS, DIRECTIONS = ["B", "random:7"], ["ccw", "cw"]
SET = ["--tracks", *TRACKS, "--directions", *DIRECTIONS]


#: One run of each method in this process, each stage timed: (method, ms per step of the
#: costmap, MPPI, the controller's other work, the camera image, the simulator's other work).
BREAKDOWN = r"""
import json, sys, time
from airl.control import drive
from airl.control.loop import _TimedRenderer
from airl.evaluation.experiment import _controller, plan
from airl import Track
from airl.sim import TrackEnv

class Stages:
    def __init__(self): self.ms = {}
    def add(self, step, obs, info, controller, total_ms, **_):
        for k, v in {**controller.stage_ms, "total": total_ms}.items(): self.ms[k] = self.ms.get(k, 0.0) + v
    def close(self): pass

import torch
torch.set_num_threads(1)
out = []
for method in sys.argv[1].split(","):
    spec = plan([method], ["B"], ["ccw"], 1, 1.0)[0]
    track = Track.named("B")
    env = TrackEnv(track, direction="ccw")
    controller = _controller(spec, track, track.desired_speed)
    drive(env, controller, laps=0.2, seed=spec.seed)  # torch's first passes and the caches
    env.renderer = render = _TimedRenderer(env.renderer)
    stages = Stages()
    t = time.perf_counter()
    r = drive(env, controller, laps=1.0, max_seconds=track.length / track.desired_speed * 1.6 + 10, seed=spec.seed, observers=[stages])
    wall = (time.perf_counter() - t) * 1e3
    n = round(r["seconds"] / 0.02)
    ms = {k: v / n for k, v in stages.ms.items()}
    out.append({"method": method, "steps": n, "costmap": ms.get("costmap", 0.0), "mppi": ms.get("mppi", 0.0),
                "controller": ms["total"], "render": sum(render.ms) / n, "step": wall / n})
print(json.dumps(out))
"""


def timed_eval(tree: Path, out: Path, laps: str, extra: list[str]) -> tuple[float, float]:
    """Wall seconds and the CPU share of one ``airl eval`` of the set with ``tree``'s package."""
    import psutil

    env = {**os.environ, "PYTHONPATH": str(tree)}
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


def schedule(rows_csv: Path, per_step: dict[str, float], args: argparse.Namespace) -> str:
    """The set's compute and the wall time a pool of one worker per core would take, in the
    plan's order and in the order the pool runs (``longest_first``): each run as its steps
    times its method's ms per step above. An estimate, free of the machine's drift."""
    import heapq

    from airl.evaluation.experiment import longest_first, plan, read_rows, row_key

    rows = {row_key(r): r for r in read_rows(rows_csv)}
    specs = plan(args.methods, TRACKS, DIRECTIONS, args.attempts, float(args.laps))
    cost = {s.key: float(rows[s.key]["seconds"]) / 0.02 * per_step[s.method] / 1e3 for s in specs}
    cores = os.cpu_count() or 1

    def wall(order) -> float:
        free = [0.0] * cores
        for s in order:
            heapq.heappush(free, heapq.heappop(free) + cost[s.key])
        return max(free)

    total = sum(cost.values())
    return (f"The schedule, estimated from the runs' steps and the ms per step above: {total:.0f} s of compute, "
            f"{total / cores:.0f} s on {cores} cores at best; {wall(specs):.0f} s in the plan's order, "
            f"{wall(longest_first(specs)):.0f} s longest first (the pool's order since issue 53).")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_builds(ap)
    ap.add_argument("--repeats", type=int, default=2, help="alternating before/after pairs (default 2)")
    ap.add_argument("--laps", default="1", help="lap cap per run (default 1, the experiment's)")
    ap.add_argument("--attempts", type=int, default=5, help="attempts per cell (default 5, the set's; fewer for a quick look)")
    ap.add_argument("--methods", nargs="+", default=["airl", "acp"], help="the set's methods (default: airl acp)")
    ap.add_argument("--set", nargs="*", default=[], help="extra airl eval options for both (e.g. --workers 2)")
    ap.add_argument("--after-args", default="", help="extra airl eval options for after alone, one string "
                    "(--after-args='--set extractor.runtime=onnxruntime': one build, two settings)")
    ap.add_argument("--work", default=None, help="folder for the runs (default: a temporary one)")
    ap.add_argument("--markdown", help="also write the table here")
    args = ap.parse_args()
    before, after = builds(ap, args)
    if args.repeats < 1 or args.attempts < 1:
        ap.error("--repeats, --attempts: at least 1")
    work = Path(args.work or tempfile.mkdtemp(prefix="eval_throughput_")).resolve()  # the evals run from another folder
    times: dict[str, list[float]] = {"before": [], "after": []}
    shares: dict[str, list[float]] = {"before": [], "after": []}
    for r in range(args.repeats):
        for side, tree in (("before", before), ("after", after)):
            out = work / f"{side}{r}"
            extra = ["--methods", *args.methods, "--attempts", str(args.attempts), *args.set, *(shlex.split(args.after_args) if side == "after" else [])]
            wall, share = timed_eval(tree, out, args.laps, extra)
            times[side].append(wall)
            shares[side].append(share)
            print(f"{side} {r}: {wall:.1f} s, CPU {100 * share:.0f} %", flush=True)
    same = subprocess.run([sys.executable, str(HERE / "benches/compare_runs.py"), str(work / "before0/runs.csv"), str(work / "after0/runs.csv")],
                          check=False, capture_output=True, text=True)
    b, a = statistics.median(times["before"]), statistics.median(times["after"])
    runs = 4 * args.attempts * len(args.methods)
    lines = [(f"{cpu()}; {runs} runs ({', '.join(args.methods)} on B and random:7, both directions, {args.attempts} attempts, "
              f"{args.laps} lap), {args.repeats} alternating repeats; before: {before}, after: {after}"
              + (f" with {args.after_args}" if args.after_args else "")),
             "", "| side | wall (s), each repeat | median wall (s) | CPU share of the cores | runs per hour |", "| --- | --- | --- | --- | --- |"]
    for side, med in (("before", b), ("after", a)):
        lines.append(f"| {side} | {', '.join(f'{t:.1f}' for t in times[side])} | {med:.1f} | "
                     f"{100 * statistics.median(shares[side]):.0f} % | {runs * 3600 / med:.0f} |")
    lines += ["", f"After / before wall time: **{a / b:.2f}x**. Rows: {same.stdout.strip()}"]
    split = subprocess.run([sys.executable, "-c", BREAKDOWN, ",".join(args.methods)], env={**os.environ, "PYTHONPATH": str(after), "RAYON_NUM_THREADS": "1"},
                           check=True, capture_output=True, text=True, cwd=tempfile.gettempdir())
    lines += ["", "Where a step's time goes (after; one run of each on B, attempt 0, ccw, one thread; ms per step, mean):", "",
              "| method | steps | costmap | MPPI | controller, in all | camera image | simulator's step, in all, with the image |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    per_step = {}
    for r in json.loads(split.stdout.strip().splitlines()[-1]):
        per_step[r["method"]] = r["step"]
        lines.append(f"| {r['method']} | {r['steps']} | {r['costmap']:.2f} | {r['mppi']:.2f} | {r['controller']:.2f} | {r['render']:.2f} | "
                     f"{r['step'] - r['controller']:.2f} |")
    lines += ["", schedule(work / "after0/runs.csv", per_step, args)]
    command_table("eval_throughput.py", sys.argv[1:], lines, args.markdown)
    return 1 if same.returncode else 0


if __name__ == "__main__":
    raise SystemExit(main())
