"""MPPI temperature sweep for the image-space methods on Track A (README, "Choosing AIRL's
settings"): mean travel per lambda, over starts that `airl eval` does not use.

    python benches/temperature_sweep.py --temperatures 1 3 10 30 --first-attempt 50 --attempts 4
"""

from __future__ import annotations

import argparse

import numpy as np


def main() -> int:
    import torch

    import airl
    from airl.control import ExtractorSource, ImageMppiController, drive
    from airl.control.controllers import image_mppi_config
    from airl.settings import planner_settings
    from airl.sim import TrackEnv

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--track", default="A")
    ap.add_argument("--temperatures", type=float, nargs="+", default=[1.0, 3.0, 10.0, 30.0])
    ap.add_argument("--first-attempt", type=int, default=50, help="attempts 0-19 are the experiment's (default 50)")
    ap.add_argument("--attempts", type=int, default=4, help="per direction (default 4)")
    args = ap.parse_args()

    torch.set_num_threads(1)
    track = airl.Track.named(args.track)
    speed = track.desired_speed
    source = ExtractorSource()
    for lam in args.temperatures:
        distances = []
        for direction in ("ccw", "cw"):
            for a in range(args.first_attempt, args.first_attempt + args.attempts):
                seed = a * 10 + (direction == "cw")  # as `airl eval` seeds attempt a
                # A fixed temperature: the sweep predates the target ESS, which would override it.
                fixed = {"target_ess": 0.0}
                planner = planner_settings("airl", fixed)
                config = image_mppi_config(seed, planner, num_threads=1, temperature=lam)
                controller = ImageMppiController(source, "airl", mppi_config=config, costmap_budget_ms=None, desired_speed=speed,
                                                 planner=planner)
                r = drive(TrackEnv(track, direction=direction), controller, laps=1, max_seconds=track.length / speed * 1.6 + 10, seed=seed)
                distances.append(r["distance"])
        print(f"lambda {lam:g}: mean travel {np.mean(distances):.0f} m over {len(distances)} runs  {np.round(distances).astype(int).tolist()}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
