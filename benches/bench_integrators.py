"""The dynamic model's integrators side by side (README, Speed): for each, the derivative
evaluations per step, the position error over MPPI's horizon against RK4 at a twentieth of
the step, and one image-mode ``command`` at K=2048, T=60 (2 threads, medians of
interleaved repeats, and the ratio to RK4 in the same run).

The error is the largest distance between the two rollouts over 60 steps of dt = 0.02 s
(1.2 s, about 6 m) from 5 m/s, under the weaving controls of the Rust accuracy test
(throttle 0.6, steering sin(0.15 t)) and a hard left turn at full throttle.

    python benches/bench_integrators.py [--repeats 60] [--markdown docs/results/bench_integrators.md]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import airl
from bench_python import cpu_name
from _report import emit

K, T = 2048, 60
#: (integrator, substeps, derivative evaluations per step)
VARIANTS = (("rk4", 1, 4), ("midpoint", 1, 2), ("semi_implicit_euler", 2, 2), ("semi_implicit_euler", 1, 1))


def controls() -> dict[str, np.ndarray]:
    t = np.arange(T)
    weaving = np.stack([np.full(T, 0.6), np.sin(0.15 * t)], axis=1)
    hard = np.tile([1.0, 1.0], (T, 1))
    return {"weaving": weaving, "hard left": hard}


def horizon_error(model: airl.BicycleModel, u: np.ndarray) -> float:
    s0 = np.zeros(7)
    s0[4] = 5.0
    fine = airl.BicycleModel("dynamic", integrator="rk4", substeps=20)
    a, b = model.rollout(s0, u), fine.rollout(s0, u)
    return float(np.hypot(a[:, 0] - b[:, 0], a[:, 1] - b[:, 1]).max())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=60, help="commands timed per integrator, interleaved (default 60)")
    ap.add_argument("--markdown", help="also write the table here")
    args = ap.parse_args()
    if not 1 <= args.repeats <= 100_000:
        ap.error(f"--repeats: expected 1 to 100000, got {args.repeats}")
    camera = airl.Camera()
    costmap = np.zeros((camera.height, camera.width), np.float32)
    state = np.array([0, 0, 0, 0.0, 5.0, 0, 0])
    models = {(i, n): airl.BicycleModel("dynamic", integrator=i, substeps=n) for i, n, _ in VARIANTS}
    mppis = {key: airl.Mppi(airl.MppiConfig(num_samples=K, horizon=T), m, camera=camera) for key, m in models.items()}
    times: dict[tuple[str, int], list[float]] = {key: [] for key in mppis}
    for m in mppis.values():
        for _ in range(5):
            m.command(state, costmap)
    # Interleaved, so that the machine's drift falls on every variant alike.
    for _ in range(args.repeats):
        for key, m in mppis.items():
            t0 = time.perf_counter()
            m.command(state, costmap)
            times[key].append(time.perf_counter() - t0)
    base = statistics.median(times[("rk4", 1)])
    us = controls()
    lines = [f"{cpu_name()}, {airl.build_info()['simd']} path; dynamic model, image mode, K={K}, T={T}, 2 threads; "
             f"medians of {args.repeats} interleaved commands each; `python benches/bench_integrators.py`", "",
             "| integrator | evaluations per step | horizon error, " + " / ".join(us) + " (mm) | command (ms) | against RK4 |",
             "| --- | --- | --- | --- | --- |"]
    for (i, n, evals) in VARIANTS:
        errs = " / ".join(f"{1e3 * horizon_error(models[(i, n)], u):.2f}" for u in us.values())
        med = statistics.median(times[(i, n)])
        name = i if n == 1 else f"{i}, {n} substeps"
        lines.append(f"| {name} | {evals} | {errs} | {1e3 * med:.3f} | {med / base:.2f}x |")
    return emit("\n".join(lines) + "\n", args.markdown)


if __name__ == "__main__":
    raise SystemExit(main())
