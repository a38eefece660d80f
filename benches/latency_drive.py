"""The 50 Hz loop's controller latency per stage (costmap, MPPI, total), through
`airl.control.drive`, for AIRL and ACP on Track B, a few runs in a row (README, "Closed
loop", Speed). Run it on a quiet machine: the target is p99 10 ms for the controller call.

    python benches/latency_drive.py --runs 3 --markdown docs/results/latency_drive.md
    python benches/latency_drive.py --runs 3 --load 1 --markdown docs/results/latency_drive_load.md

``--load N`` runs N busy processes beside the loop (a core's worth of other work each).
"""

from __future__ import annotations

import argparse
import multiprocessing
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _report import cpu  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--methods", nargs="+", default=["airl", "acp"])
    ap.add_argument("--track", default="B")
    ap.add_argument("--runs", type=int, default=3, help="runs per method (default 3)")
    ap.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per run (default 30: a lap of B at 5 m/s is 14)")
    ap.add_argument("--torch-threads", type=int, default=None,
                    help="torch threads, set after the controller is built (default: the sources' own, 1)")
    ap.add_argument("--load", type=int, default=0, help="busy processes beside the loop (default 0: a quiet machine)")
    ap.add_argument("--markdown", help="also write the table here")
    args = ap.parse_args()
    if not 0 <= args.load <= 64:
        ap.error(f"--load: expected 0 to 64 processes, got {args.load}")
    busy = [multiprocessing.Process(target=_spin, daemon=True) for _ in range(args.load)]
    for p in busy:
        p.start()
    try:
        return _run(args)
    finally:
        for p in busy:
            p.terminate()


def _spin() -> None:
    while True:
        pass


def _run(args: argparse.Namespace) -> int:
    from airl.control import drive, make_controller
    from airl.sim import TrackEnv

    threads = f"{args.torch_threads} torch threads" if args.torch_threads else "1 torch thread (the sources' default)"
    load = f"; {args.load} busy process{'es' if args.load > 1 else ''} beside it" if args.load else ""
    lines = [f"{cpu()}; one lap of {args.track} (or {args.seconds:g} s), seeds 0..{args.runs - 1}; {threads}{load}; ms",
             "", "| method | run | distance (m) | total p50 / p99 | costmap p50 / p99 | MPPI p50 / p99 |", "| --- | --- | --- | --- | --- | --- |"]
    print("\n".join(lines), flush=True)
    for method in args.methods:
        for run in range(args.runs):
            env = TrackEnv(args.track)
            controller = make_controller(method, track=env.track, seed=run)
            if args.torch_threads:
                import torch

                torch.set_num_threads(args.torch_threads)
            r = drive(env, controller, laps=1, max_seconds=args.seconds, seed=run, progress=False)
            lat = r["latency_ms"]
            cell = lambda k: f"{lat[k]['p50']:.2f} / {lat[k]['p99']:.2f}" if k in lat else "-"  # noqa: E731
            lines.append(f"| {method} | {run} | {r['distance']:.1f} | {cell('total')} | {cell('costmap')} | {cell('mppi')} |")
            print(lines[-1], flush=True)
    if args.markdown:
        Path(args.markdown).write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
