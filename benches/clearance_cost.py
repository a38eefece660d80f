"""What the clearance term adds to one image-space command, measured in turns: two
controllers, the same but for the term (the 2 m corridor costmap of benches/mppi.rs, the
body footprint, K = 2048, T = 60, 2 threads), their commands alternated so that the machine's
drift falls on both alike; the medians and the median of the paired differences.

    python benches/clearance_cost.py --markdown docs/results/clearance_cost.md
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _report import commands_in_turns, corridor_problem, cpu, turns_parser  # noqa: E402


def main() -> int:
    args = turns_parser(__doc__, pairs=400).parse_args()

    from airl import BicycleModel, Mppi, MppiConfig
    from airl.costs import ClearanceCost, ImageCrashCost, SpeedCost
    from airl.sim.env import body_footprint

    cam, costmap, state = corridor_problem()
    config = MppiConfig(num_threads=args.threads)
    base = [SpeedCost(), ImageCrashCost(**body_footprint())]
    plain = Mppi(config, BicycleModel("kinematic"), camera=cam, costs=base)
    clear = Mppi(config, BicycleModel("kinematic"), camera=cam, costs=[*base, ClearanceCost()])
    a, b = map(np.array, commands_in_turns(plain, clear, state, costmap, args.pairs, warmup=50))
    lines = [f"`python benches/clearance_cost.py {' '.join(sys.argv[1:])}`", "",
             f"{cpu()}, {args.threads} threads, {args.pairs} pairs in turns (order alternated); ms per command",
             "", "| command | median | p10 | p90 |", "| --- | --- | --- | --- |",
             *(f"| {n} | {np.median(v):.3f} | {np.percentile(v, 10):.3f} | {np.percentile(v, 90):.3f} |" for n, v in (("footprint", a), ("footprint + clearance", b))),
             "", f"The term adds {np.median(b - a):.3f} ms per command (median of the paired differences; "
             f"p25 {np.percentile(b - a, 25):.3f}, p75 {np.percentile(b - a, 75):.3f}), "
             f"{100 * (np.median(b) / np.median(a) - 1):.1f} % of the command's median."]
    print("\n".join(lines))
    if args.markdown:
        Path(args.markdown).write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
