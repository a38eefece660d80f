"""What the clearance term adds to one image-space command, measured in turns: two
controllers, the same but for the term (the 2 m corridor costmap of benches/mppi.rs, K = 2048,
T = 60, 2 threads), their commands alternated so that the machine's drift falls on both alike;
the medians and the median of the paired differences. Two pairs, the methods' own commands:
the body footprint with the term at its default stride (the oracle's and ACP's), and the
plain command with the term read at every step (AIRL's, which checks the CG).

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
    default = ClearanceCost()
    lines = [f"`python benches/clearance_cost.py {' '.join(sys.argv[1:])}`", "",
             f"{cpu()}, {args.threads} threads, {args.pairs} pairs in turns (order alternated); ms per command",
             "", "| command | median | p10 | p90 | the term adds (median of paired differences; p25, p75) |",
             "| --- | --- | --- | --- | --- |"]
    for name, crash, term in ((f"footprint, stride {default.stride} (oracle, ACP)", ImageCrashCost(**body_footprint()), default),
                              ("plain, stride 1 (AIRL)", ImageCrashCost(), ClearanceCost(stride=1))):
        base = [SpeedCost(), crash]
        without = Mppi(config, BicycleModel("kinematic"), camera=cam, costs=base)
        with_term = Mppi(config, BicycleModel("kinematic"), camera=cam, costs=[*base, term])
        a, b = map(np.array, commands_in_turns(without, with_term, state, costmap, args.pairs, warmup=50))
        d = b - a
        for label, v, extra in ((f"{name}: without the term", a, ""),
                                (f"{name}: with it", b, f"**{np.median(d):.3f}** ({np.percentile(d, 25):.3f}, "
                                                        f"{np.percentile(d, 75):.3f}), {100 * (np.median(b) / np.median(a) - 1):.1f} %")):
            lines.append(f"| {label} | {np.median(v):.3f} | {np.percentile(v, 10):.3f} | {np.percentile(v, 90):.3f} | {extra} |")
    print("\n".join(lines))
    if args.markdown:
        Path(args.markdown).write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
