"""The planner's visitation (MaxEnt IRL's gradient, ``Mppi::visitation``) beside the command
it follows, in one criterion run: the command, the command with its rollouts kept, and the
visitation, for the reference point and the footprint's outline.

    python benches/visitation.py --markdown docs/results/visitation.md

Builds the ``mppi`` bench suite (``cargo bench --no-run``) and runs its ``visitation`` group.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _report import cpu, emit  # noqa: E402
from criterion_ab import TIME, UNITS, binary  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
TARGET = 0.1  # ms, the budget beside a 0.7 ms command


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seconds", type=float, default=4.0, help="criterion's measurement time per benchmark (default 4)")
    p.add_argument("--markdown", type=Path, help="write the table here too")
    args = p.parse_args()
    if not args.seconds > 0:
        p.error("--seconds: must be > 0")
    subprocess.run(["cargo", "bench", "--bench", "mppi", "--no-run"], cwd=REPO, check=True)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    with tempfile.TemporaryDirectory() as home:
        done = subprocess.run([str(binary(target, "mppi")), "--bench", "--noplot", "--measurement-time", str(args.seconds), "visitation"],
                              capture_output=True, text=True, env={**os.environ, "CRITERION_HOME": home})
    if done.returncode:
        sys.exit(f"the mppi bench failed:\n{done.stderr[-2000:]}")
    ms = {m.group(1).strip(): float(m.group(2)) * UNITS[m.group(3)] for m in TIME.finditer(done.stdout)}
    rows = []
    for points, label in (("point", "the reference point"), ("footprint", "the footprint's outline (8 points)")):
        get = lambda what: ms.get(f"visitation/{what}_K2048_T60/{points}", float("nan"))  # noqa: E731
        plain, kept, visits = get("command"), get("command_kept"), get("visitation")
        rows.append(f"| {label} | {plain:.3f} | {kept:.3f} | {visits:.3f} | {visits / plain:.2f} |")
    point = ms.get("visitation/visitation_K2048_T60/point", float("nan"))
    verdict = "met" if point <= TARGET else f"missed by {point / TARGET:.1f}x"
    lines = [
        "# The visitation beside the command it follows (issue 51, item 2)", "",
        f"`python benches/visitation.py {' '.join(sys.argv[1:])}`".replace(" `", "`"), "",
        f"criterion's point estimates, {cpu()}, {os.cpu_count()} cores. K = 2048, T = 60, the kinematic model, the speed "
        "term and `ImageCost` on the 2 m corridor costmap of `benches/mppi.rs`, default `min_weight` (1e-6).", "",
        "| checked points | command (ms) | command, rollouts kept (ms) | visitation (ms) | visitation / command |",
        "| --- | --- | --- | --- | --- |", *rows, "",
        f"The issue's budget, {TARGET} ms beside a 0.7 ms command, with the reference point: {verdict}.",
    ]
    emit("\n".join(lines) + "\n", str(args.markdown) if args.markdown else None)


if __name__ == "__main__":
    main()
