"""Issue 53's ratios, before against after, measured side by side on the machine of the run
(``docs/results/speed_side_by_side.md``): each figure is two builds in turns, or one build
against pytorch-mppi in one run, so none depends on how fast the machine is that day.

1. AIRL's costmap stage (``CostmapExtractor("pretrained")(image)``, one torch thread), p50,
   in separate processes that take turns: after / before (the target: at most 0.5).
2. The evaluation's 40-run set (``eval_throughput.py``): after / before wall time, with the
   rows compared (the target: at most 0.5, the rows unchanged).
3. The kinematic image command against pytorch-mppi on the same problem, after's build
   (``bench_python.py``; needs ``pip install '.[bench]'``): the speed-up (the target: 40x).
4. AIRL's loop through ``airl.control.drive`` on B (``latency_drive.py``, 3 runs): the
   controller's p99, the worst run, each build (the target: at most 10 ms).

BEFORE and AFTER are what goes on PYTHONPATH for each build, as for ``planner_ab.py``.

    python benches/speed_side_by_side.py BEFORE_DIR AFTER_DIR [--quick] [--markdown docs/results/speed_side_by_side.md]
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _report import add_builds, builds, command_table, cpu

HERE = Path(__file__).resolve().parent

STAGE = r"""
import statistics, sys, time
import torch
torch.set_num_threads(1)
sys.path.insert(0, sys.argv[2])
from _report import weave_frames
from airl.learning.costmap import CostmapExtractor
frames = weave_frames(["B"], 40, every=1)
ex = CostmapExtractor("pretrained")
for f in frames[:10]:
    ex(f)
ts = []
for k in range(int(sys.argv[1])):
    t = time.perf_counter(); ex(frames[k % len(frames)]); ts.append(time.perf_counter() - t)
print(statistics.median(ts) * 1e3)
"""


def run(cmd: list[str], tree: Path | None = None) -> str:
    env = {**os.environ, **({"PYTHONPATH": str(tree)} if tree else {})}
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=tempfile.gettempdir(), check=False)
    if done.returncode not in (0, 1):  # eval_throughput exits 1 when the rows differ: reported, not fatal
        raise SystemExit(f"{' '.join(cmd)}: exit {done.returncode}\n{done.stderr[-2000:]}")
    return done.stdout


def found(pattern: str, text: str, what: str) -> re.Match:
    m = re.search(pattern, text)
    if m is None:
        raise SystemExit(f"{what}: no {pattern!r} in its output:\n{text[-2000:]}")
    return m


def airl_p99(text: str) -> float:
    """The worst run's controller p99 (ms) of AIRL's rows in ``latency_drive.py``'s table."""
    rows = re.findall(r"^\| airl \| \d+ \| [\d.]+ \| [\d.]+ / ([\d.]+) \|", text, flags=re.MULTILINE)
    if not rows:
        raise SystemExit(f"latency_drive.py: no AIRL rows in its output:\n{text[-2000:]}")
    return max(float(v) for v in rows)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_builds(ap)
    ap.add_argument("--quick", action="store_true", help="fewer calls, one repeat of a fifth of the set, one drive run: a smoke run")
    ap.add_argument("--work", help="folder for the runs (default: a temporary one)")
    ap.add_argument("--markdown", help="also write the table here")
    args = ap.parse_args()
    before, after = builds(ap, args)
    work = Path(args.work or tempfile.mkdtemp(prefix="speed_side_by_side_")).resolve()  # the benches run from another folder
    py = sys.executable
    rounds, calls = (2, 30) if args.quick else (6, 200)

    stage: dict[str, list[float]] = {"before": [], "after": []}
    for _ in range(rounds):
        for side, tree in (("before", before), ("after", after)):
            stage[side].append(float(run([py, "-c", STAGE, str(calls), str(HERE)], tree).strip().splitlines()[-1]))
    s_b, s_a = statistics.median(stage["before"]), statistics.median(stage["after"])

    eval_args = ["--repeats", "1", "--attempts", "1", "--laps", "0.2"] if args.quick else ["--repeats", "2"]
    text = run([py, str(HERE / "eval_throughput.py"), str(before), str(after), *eval_args, "--work", str(work / "eval")])
    e_ratio = float(found(r"After / before wall time: \*\*([\d.]+)x\*\*", text, "eval_throughput.py").group(1))
    walls = re.findall(r"^\| (before|after) \| [^|]+ \| ([\d.]+) \|", text, flags=re.MULTILINE)
    rows = found(r"Rows: (.*)", text, "eval_throughput.py").group(1)
    same = rows.endswith(": 0 differ")

    bench = run([py, str(HERE / "bench_python.py"), "--repeats", "10" if args.quick else "30"], after)
    vs = re.search(r"pytorch-mppi / airl \(kinematic, the same point cost\): ([\d.]+)x", bench)
    command = found(r"command, kinematic, K=2048, T=60 \| ([\d.]+) ms", bench, "bench_python.py").group(1)

    drive_args = ["--methods", "airl", "--runs", "1" if args.quick else "3"]
    p99 = {side: airl_p99(run([py, str(HERE / "latency_drive.py"), *drive_args], tree)) for side, tree in (("before", before), ("after", after))}

    wall = dict(walls)
    lines = [f"{cpu()}; before: {before}, after: {after}" + (" (--quick: a smoke run, not a record)" if args.quick else ""), "",
             "| what | before | after | after / before | target | met |", "| --- | --- | --- | --- | --- | --- |",
             (f"| AIRL's costmap stage, p50 ({rounds} processes each in turns, {calls} calls) | {s_b:.3f} ms | {s_a:.3f} ms | {s_a / s_b:.2f} | "
             f"≤ 0.5 | {'yes' if s_a / s_b <= 0.5 else 'no'} |"),
             (f"| the evaluation's set, {'8 short runs' if args.quick else '40 runs'} (eval_throughput.py {' '.join(eval_args)}) | {wall.get('before', '-')} s | {wall.get('after', '-')} s | "
             f"{e_ratio:.2f} | ≤ 0.5, rows unchanged | {'yes' if e_ratio <= 0.5 and same else 'no'} (rows: {rows}) |"),
             (f"| pytorch-mppi against the kinematic image command, K=2048, T=60 (after's build) | - | {command} ms | {vs.group(1)}x faster | "
              f"≥ 40x | {'yes' if float(vs.group(1)) >= 40 else 'no'} |") if vs else
             f"| pytorch-mppi against the kinematic image command (after's build) | - | {command} ms | not measured: pip install '.[bench]' | ≥ 40x | - |",
             (f"| AIRL's controller p99 in the drive loop on B, the worst of {drive_args[-1]} run(s) | {p99['before']:.2f} ms | {p99['after']:.2f} ms | "
             f"{p99['after'] / p99['before']:.2f} | ≤ 10 ms | {'yes' if p99['after'] <= 10 else 'no'} |")]
    return command_table("speed_side_by_side.py", sys.argv[1:], lines, args.markdown)


if __name__ == "__main__":
    raise SystemExit(main())
