"""Two builds of airl side by side: the plain kinematic command and the methods' frozen
planners (``bench_python.py``'s problem), timed in separate processes that take turns, so
that a machine whose speed drifts treats both alike. Each row gives the median over the
rounds of each process's median, and each planner's time relative to the plain command in
the same process, which holds across machines better than milliseconds do.

    python benches/planner_ab.py BEFORE_DIR AFTER_DIR [--rounds 6] [--calls 100] [--markdown F]

A DIR is what goes on PYTHONPATH for that build: a folder holding an ``airl`` package with
its compiled ``_core`` (an unpacked wheel, or ``python/`` after a build).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

CHILD = r"""
import json, statistics, sys, time
import numpy as np
import airl
sys.path.insert(0, sys.argv[2])
from bench_python import corridor_costmap, cpu_name
from airl.control.planner import image_mppi
from airl.settings import planner_settings
camera = airl.Camera(); costmap = corridor_costmap(camera); state = np.array([0, 0, 0, 0, 5.0, 0, 0])
makers = {"command": lambda: airl.Mppi(airl.MppiConfig(), camera=camera),
          "airl": lambda: image_mppi(camera, settings=planner_settings("airl")),
          "oracle": lambda: image_mppi(camera, settings=planner_settings("oracle"))}
out = {"cpu": cpu_name(), "simd": airl.build_info()["simd"]}
for name, make in makers.items():
    m = make()
    for _ in range(5):
        m.command(state, costmap)
    times = []
    for _ in range(int(sys.argv[1])):
        t = time.perf_counter(); m.command(state, costmap); times.append(time.perf_counter() - t)
    out[name] = statistics.median(times)
print(json.dumps(out))
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--rounds", type=int, default=6, help="processes per build, in turns (default 6)")
    ap.add_argument("--calls", type=int, default=100, help="timed calls per planner and process (default 100)")
    ap.add_argument("--markdown", help="also write the table here")
    args = ap.parse_args()
    for d in (args.before, args.after):
        if not (Path(d) / "airl").is_dir():
            ap.error(f"{d}: holds no airl package")
    if args.rounds < 1 or args.calls < 5:
        ap.error("--rounds: at least 1; --calls: at least 5")
    benches = str(Path(__file__).resolve().parent)
    runs: dict[str, list[dict]] = {"before": [], "after": []}
    for _ in range(args.rounds):
        for key, path in (("before", args.before), ("after", args.after)):
            env = {**os.environ, "PYTHONPATH": str(Path(path).resolve())}
            done = subprocess.run([sys.executable, "-c", CHILD, str(args.calls), benches], env=env, capture_output=True, text=True, check=True)
            runs[key].append(json.loads(done.stdout.strip().splitlines()[-1]))
    first = runs["after"][0]
    lines = [f"{first['cpu']}, SIMD path {first['simd']}; K=2048, T=60, 2 threads; {args.rounds} processes per build in turns, "
             f"{args.calls} calls each; ms (medians over the processes of each process's median)", "",
             "| what | before | after | after / before | before, relative to its command | after, relative to its command |",
             "| --- | --- | --- | --- | --- | --- |"]
    for name in ("command", "airl", "oracle"):
        b, a = (statistics.median(r[name] for r in runs[k]) for k in ("before", "after"))
        rel = [statistics.median(r[name] / r["command"] for r in runs[k]) for k in ("before", "after")]
        label = {"command": "`command`, kinematic, the paper's cost", "airl": "the airl planner (CG, target ESS)",
                 "oracle": "the oracle's and ACP's planner (footprint, target ESS)"}[name]
        lines.append(f"| {label} | {1e3 * b:.3f} | {1e3 * a:.3f} | {a / b:.2f} | {rel[0]:.2f} | {rel[1]:.2f} |")
    print("\n".join(lines))
    if args.markdown:
        Path(args.markdown).write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
