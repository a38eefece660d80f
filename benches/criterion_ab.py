"""Two builds' criterion benchmarks, run in turns on one machine: every figure of the
``mppi``, ``dynamics_camera`` and ``render`` suites, before and after, with the ratio.

    cargo bench --no-run --profile release            # in each checkout (or CARGO_TARGET_DIR)
    python benches/criterion_ab.py BEFORE_TARGET AFTER_TARGET --rounds 3 \\
        --markdown docs/results/build_ab.md

Each TARGET is a cargo target folder holding ``release/deps/<suite>-<hash>`` bench binaries
(the newest of each suite is taken). A round runs every suite of the first build, then of
the second, then the next round swaps the order, so that the machine's drift falls on both;
a figure is the median over rounds of criterion's point estimate. Criterion's own history
goes to a fresh folder per run, so no run is compared with another's.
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
from _report import emit  # noqa: E402

SUITES = ("mppi", "dynamics_camera", "render")
UNITS = {"ps": 1e-9, "ns": 1e-6, "µs": 1e-3, "us": 1e-3, "ms": 1.0, "s": 1e3}
# "name\n   time:   [lo unit est unit hi unit]" or "name   time:   [...]" on one line.
TIME = re.compile(r"^(\S[^\n]*?)\s*(?:\n\s*)?time:\s+\[\S+ \S+ (\S+) (\S+) \S+ \S+\]", re.M)


def binary(target: Path, suite: str) -> Path:
    found = [p for p in (target / "release" / "deps").glob(f"{suite}-*") if p.is_file() and os.access(p, os.X_OK) and not p.suffix]
    if not found:
        sys.exit(f"{target}: no {suite} bench binary under release/deps (cargo bench --no-run --profile release)")
    return max(found, key=lambda p: p.stat().st_mtime)


def run(exe: Path, seconds: float) -> dict[str, float]:
    """One run of a suite: benchmark -> point estimate (ms)."""
    with tempfile.TemporaryDirectory() as home:
        done = subprocess.run([str(exe), "--bench", "--noplot", "--warm-up-time", "1", "--measurement-time", str(seconds)],
                              capture_output=True, text=True, env={**os.environ, "CRITERION_HOME": home})
    if done.returncode:
        sys.exit(f"{exe} failed:\n{done.stderr[-2000:]}")
    return {m.group(1).strip(): float(m.group(2)) * UNITS[m.group(3)] for m in TIME.finditer(done.stdout)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("before", type=Path, help="the cargo target folder of the build before")
    p.add_argument("after", type=Path, help="the cargo target folder of the build after")
    p.add_argument("--rounds", type=int, default=3, help="runs of each build, in turns (default 3)")
    p.add_argument("--seconds", type=float, default=3.0, help="criterion's measurement time per benchmark (default 3)")
    p.add_argument("--suites", nargs="+", default=list(SUITES), choices=SUITES)
    p.add_argument("--markdown", type=Path, help="write the table here too")
    args = p.parse_args()
    if args.rounds < 1:
        p.error("--rounds: at least 1")
    times: dict[tuple[str, str, str], list[float]] = {}
    builds = {"before": args.before, "after": args.after}
    for r in range(args.rounds):
        order = ("before", "after") if r % 2 == 0 else ("after", "before")
        for suite in args.suites:
            for which in order:
                for name, ms in run(binary(builds[which], suite), args.seconds).items():
                    times.setdefault((suite, name, which), []).append(ms)
                print(f"round {r + 1}/{args.rounds}: {suite} {which} done", file=sys.stderr, flush=True)
    rows = []
    names = sorted({(s, n) for s, n, _ in times})
    for suite, name in names:
        a, b = times.get((suite, name, "before")), times.get((suite, name, "after"))
        if not a or not b:
            continue
        ma, mb = statistics.median(a), statistics.median(b)
        rows.append([suite, name, f"{ma:.4g}", f"{mb:.4g}", f"{mb / ma:.3f}"])
    worst = max((float(r[4]) for r in rows), default=float("nan"))
    header = ["suite", "benchmark", "before (ms)", "after (ms)", "after / before"]
    note = (f"{len(rows)} criterion figures, median of {args.rounds} runs each, the two builds in turns on one machine "
            f"({os.cpu_count()} cores); the slowest ratio is {worst:.3f}.")
    lines = ["# Criterion, before and after, in turns", "", f"`{' '.join(['python benches/criterion_ab.py', *sys.argv[1:]])}`", "", note, "",
             "| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    emit("\n".join(lines) + "\n", str(args.markdown) if args.markdown else None)


if __name__ == "__main__":
    main()
