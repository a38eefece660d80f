"""Fingerprints of the image-space planner, for changes that must not move a bit: per setting
(both models, target ESS 0 / 400 / 100, the CG or the footprint, one or two iterations), a
hash of twelve commands on varied costmaps with the controls, the rollout costs, the
temperature, the effective sample size and the nominal trajectory; 1 and 2 threads must agree.

    python benches/planner_bits.py > before.txt   # on the old build
    python benches/planner_bits.py > after.txt    # on the new one
    diff before.txt after.txt
"""

from __future__ import annotations

import argparse
import hashlib
import itertools

import numpy as np

from airl import BicycleModel, Camera, Mppi, MppiConfig
from airl.costs import ImageCrashCost, SpeedCost


def costmaps() -> list[np.ndarray]:
    """Six corridors of different widths with scattered cost pixels."""
    rng = np.random.default_rng(0)
    maps = []
    for i in range(6):
        m = np.zeros((128, 160), np.float32)
        m[:, : 40 + 5 * i] = 1
        m[:, 120 - 4 * i:] = 1
        m[rng.integers(0, 128, 30), rng.integers(0, 160, 30)] = 1
        maps.append(m)
    return maps


def fingerprint(model: str, ess: float, footprint: tuple | None, iterations: int, threads: int, maps: list) -> str:
    crash = ImageCrashCost(footprint=footprint, outside_cost=1.0) if footprint else ImageCrashCost(outside_cost=1.0)
    mppi = Mppi(MppiConfig(target_ess=ess, iterations=iterations, num_threads=threads, seed=3), BicycleModel(model),
                camera=Camera(), costs=[SpeedCost(desired_speed=5.0), crash])
    h = hashlib.sha256()
    state = np.array([0, 0, 0, 0.0, 4.0, 0, 0.1])
    for step in range(12):
        u = mppi.command(state, maps[step % len(maps)])
        for a in (np.asarray(u, np.float32), np.asarray(mppi.sample_costs, np.float32), np.float32(mppi.temperature),
                  np.float32(mppi.effective_sample_size), np.asarray(mppi.nominal_trajectory, np.float32)):
            h.update(np.ascontiguousarray(a).tobytes())
        state = state + np.array([0, 0, 0, 0, 0.05 * u[0], 0, 0.01 * u[1]])
    return h.hexdigest()[:16]


def main() -> int:
    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    maps, whole = costmaps(), hashlib.sha256()
    for model, ess, footprint, iterations in itertools.product(("kinematic", "dynamic"), (0.0, 400.0, 100.0), (None, (1.0, 0.6)), (1, 2)):
        one, two = (fingerprint(model, ess, footprint, iterations, threads, maps) for threads in (1, 2))
        if one != two:
            print(f"{model} ess={ess:g} footprint={footprint} iterations={iterations}: 1 and 2 threads differ")
            return 1
        whole.update(one.encode())
        print(f"{model} ess={ess:g} footprint={footprint} iterations={iterations} {one}")
    print(f"all {whole.hexdigest()[:16]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
