"""The planners' arithmetic and the dynamic planner's integrator, measured in turns: pairs of
image-space controllers that differ in one setting (the 2 m corridor costmap of
benches/mppi.rs, K = 2048, T = 60, 2 threads), their commands alternated so that the machine's
drift falls on both alike. Per pair: both medians and the median of the per-pair ratios.

    python benches/arithmetic_ab.py --markdown docs/results/arithmetic_ab.md
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _report import command_table, commands_in_turns, corridor_problem, cpu, turns_parser  # noqa: E402

#: (what, before: (model, integrator, arithmetic, footprint), after: the same).
PAIRS = (
    ("kinematic, fast -> fast (the noise floor: one setting against itself)", ("kinematic", None, "fast", False), ("kinematic", None, "fast", False)),
    ("kinematic, exact -> fast arithmetic", ("kinematic", None, "exact", False), ("kinematic", None, "fast", False)),
    ("kinematic + footprint, exact -> fast", ("kinematic", None, "exact", True), ("kinematic", None, "fast", True)),
    ("dynamic RK4, exact -> fast", ("dynamic", "rk4", "exact", False), ("dynamic", "rk4", "fast", False)),
    ("dynamic: RK4 exact -> midpoint fast (the planner's default)", ("dynamic", "rk4", "exact", False), ("dynamic", "midpoint", "fast", False)),
)


def main() -> int:
    args = turns_parser(__doc__, pairs=200).parse_args()

    from airl import BicycleModel, Mppi, MppiConfig
    from airl.costs import ImageCrashCost, SpeedCost
    from airl.sim.env import body_footprint

    cam, costmap, state = corridor_problem()

    def planner(model: str, integrator: str | None, arithmetic: str, footprint: bool) -> Mppi:
        costs = [SpeedCost(), ImageCrashCost(**(body_footprint() if footprint else {}))]
        kw = {"integrator": integrator} if integrator else {}
        return Mppi(MppiConfig(num_threads=args.threads, arithmetic=arithmetic), BicycleModel(model, **kw), camera=cam, costs=costs)

    rows = ["| pair | before (ms) | after (ms) | after / before, median of pairs (p25-p75) |", "| --- | --- | --- | --- |"]
    for what, a_spec, b_spec in PAIRS:
        ta, tb = commands_in_turns(planner(*a_spec), planner(*b_spec), state, costmap, args.pairs)
        ratio = np.array(tb) / np.array(ta)
        rows.append(f"| {what} | {np.median(ta):.3f} | {np.median(tb):.3f} | {np.median(ratio):.3f} "
                    f"({np.percentile(ratio, 25):.3f}-{np.percentile(ratio, 75):.3f}) |")
        print(rows[-1], flush=True)
    head = [f"{cpu()}; {args.threads} threads, {args.pairs} pairs per row in turns (order alternated); ms per command", ""]
    return command_table("arithmetic_ab.py", sys.argv[1:], head + rows, args.markdown)


if __name__ == "__main__":
    sys.exit(main())
