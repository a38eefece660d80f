"""The Python side of the speed story, on this machine, in one run:

1. the Python call overhead of ``Mppi.command`` (a 1-sample, 1-step problem);
2. one full ``command`` at K=2048, T=60 in image mode, from Python;
3. the same problem solved by pytorch-mppi (PyPI) on the CPU: the same kinematic bicycle and
   integrator, the same speed term, and the same sticky crash indicator read from the same
   costmap through the same camera.

Figures are medians over repeated runs, with the 10-90 % spread. Needs the bench extra
(``pip install '.[bench]'``) for part 3; without torch it runs parts 1 and 2.

    python benches/bench_python.py [--repeats 30] [--markdown results.md]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import platform
import statistics
import time

import numpy as np

import airl
from airl.costs import ImageCrashCost, SpeedCost
from airl.sim.env import body_footprint

K, T, DT = 2048, 60, airl.DT


def corridor_costmap(camera: airl.Camera) -> np.ndarray:
    """1 where a pixel's ground point is more than 1 m to either side of the car."""
    rows, cols = np.mgrid[0 : camera.height, 0 : camera.width]
    pixels = np.stack([cols.ravel() + 0.5, rows.ravel() + 0.5], axis=1)
    ground, ok = camera.ground_points(pixels)
    return (ok & (np.abs(ground[:, 1]) > 1.0)).reshape(camera.height, camera.width).astype(np.float32)


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def timed(fn, repeats: int, warmup: int = 3) -> tuple[float, float, float]:
    for _ in range(warmup):
        fn()
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    samples.sort()
    q = lambda p: samples[min(len(samples) - 1, int(p * len(samples)))]  # noqa: E731
    return statistics.median(samples), q(0.1), q(0.9)


def pytorch_mppi_controller(camera: airl.Camera, costmap: np.ndarray, config: airl.MppiConfig):
    import torch
    from pytorch_mppi import MPPI

    p = airl.VehicleParams()
    speed, crash = SpeedCost(), ImageCrashCost()  # the paper's cost, as airl's defaults
    P = torch.tensor(camera.matrix, dtype=torch.float32)
    cmap = torch.from_numpy(costmap)
    h, w = costmap.shape
    g = 9.81

    def force(throttle, vx):
        sgn = vx / torch.sqrt(vx * vx + 0.01)
        act = torch.where(throttle >= 0, throttle * p.max_drive_force, throttle * p.max_brake_force * sgn)
        return act - p.drag * vx * vx.abs() - p.rolling_resistance * p.mass * g * sgn

    def dynamics(s, u):
        # State [x, y, yaw, roll, vx, vy, yaw_rate, crashed]: the crash flag rides in the state so
        # that the crash indicator is sticky, as in airl.
        throttle, steer = u[:, 0].clamp(-1, 1), u[:, 1].clamp(-1, 1)
        kappa = torch.tan(steer * p.max_steer) / p.wheelbase
        vx0 = s[:, 4]
        r0 = vx0 * kappa
        vx1 = vx0 + DT * force(throttle, vx0) / p.mass
        r1 = vx1 * kappa
        r, vx = 0.5 * (r0 + r1), 0.5 * (vx0 + vx1)
        vy = p.lr * r
        mid = s[:, 2] + 0.5 * DT * r
        c, sn = torch.cos(mid), torch.sin(mid)
        x = s[:, 0] + DT * (vx * c - vy * sn)
        y = s[:, 1] + DT * (vx * sn + vy * c)
        roll_rate = (p.mass * p.cg_height * vx0 * r0 - p.roll_stiffness * s[:, 3]) / p.roll_damping
        # Project the new position into the costmap.
        z = P[2, 0] * x + P[2, 1] * y + P[2, 3]
        front = z > 1e-6
        zs = torch.where(front, z, torch.ones_like(z))
        col = (P[0, 0] * x + P[0, 1] * y + P[0, 3]) / zs
        row = (P[1, 0] * x + P[1, 1] * y + P[1, 3]) / zs
        inside = front & (col >= 0) & (row >= 0) & (col < w) & (row < h)
        ci = torch.where(inside, col, torch.zeros_like(col)).long()
        ri = torch.where(inside, row, torch.zeros_like(row)).long()
        hit = inside & (cmap[ri, ci] >= crash.threshold)
        crashed = torch.maximum(s[:, 7], hit.float())
        return torch.stack([x, y, s[:, 2] + DT * r, s[:, 3] + DT * roll_rate, vx1, p.lr * r1, r1, crashed], dim=1)

    def running_cost(s, u):
        return speed.coeff * (speed.desired_speed - s[:, 4]) ** 2 + crash.coeff * s[:, 7]

    sigma = torch.diag(torch.tensor([config.noise_std[0] ** 2, config.noise_std[1] ** 2]))
    ctrl = MPPI(
        dynamics, running_cost, 8, sigma, num_samples=K, horizon=T, lambda_=config.temperature,
        u_min=torch.tensor([-1.0, -1.0]), u_max=torch.tensor([1.0, 1.0]), device="cpu",
    )
    state = torch.tensor([0, 0, 0, 0, 5.0, 0, 0, 0])
    return lambda: ctrl.command(state)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=30, help="timed calls per figure (default 30)")
    ap.add_argument("--markdown", help="also write the table to this file")
    args = ap.parse_args()

    camera = airl.Camera()
    costmap = corridor_costmap(camera)
    state = np.array([0, 0, 0, 0, 5.0, 0, 0])
    rows = []

    tiny = airl.Mppi(airl.MppiConfig(num_samples=1, horizon=1, num_threads=1), camera=camera)
    med, lo, hi = timed(lambda: tiny.command(state, costmap), args.repeats * 20)
    rows.append(("airl: Python call overhead (K=1, T=1)", med, lo, hi, None))

    config = airl.MppiConfig()
    for kind in ("kinematic", "dynamic"):
        mppi = airl.Mppi(config, airl.BicycleModel(kind), camera=camera)
        med, lo, hi = timed(lambda: mppi.command(state, costmap), args.repeats)
        rows.append((f"airl: command, {kind}, K={K}, T={T}", med, lo, hi, med / (K * T)))
    # The image-space methods' cost: the body's outline (8 points) instead of the CG.
    body = airl.Mppi(config, airl.BicycleModel("kinematic"), camera=camera,
                     costs=[SpeedCost(), ImageCrashCost(**body_footprint())])
    med, lo, hi = timed(lambda: body.command(state, costmap), args.repeats)
    rows.append((f"airl: command, kinematic, footprint 1.0 x 0.6 m, K={K}, T={T}", med, lo, hi, med / (K * T)))
    # The frozen planners of the image-space methods (target ESS, outside-view cost).
    from airl.control.planner import image_mppi
    from airl.settings import planner_settings

    for method in ("airl", "oracle"):
        planner = image_mppi(camera, settings=planner_settings(method))
        med, lo, hi = timed(lambda: planner.command(state, costmap), args.repeats)
        rows.append((f"airl: the {method} planner ({'footprint' if planner_settings(method)['crash.footprint'] else 'CG'}, target ESS), K={K}, T={T}", med, lo, hi, med / (K * T)))

    try:
        import torch

        torch.set_num_threads(2)
        cmd = pytorch_mppi_controller(camera, costmap, config)
        med, lo, hi = timed(cmd, max(5, args.repeats // 3), warmup=2)
        version = importlib.metadata.version("pytorch-mppi")
        name = f"pytorch-mppi {version}: command, kinematic, K={K}, T={T} (torch {torch.__version__}, 2 threads)"
        rows.append((name, med, lo, hi, med / (K * T)))
    except ImportError as e:
        print(f"pytorch-mppi skipped: {e} (pip install '.[bench]')")

    lines = [
        f"Measured on {cpu_name()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, airl {airl.__version__}; medians of {args.repeats}+ calls.",
        "",
        "| what | median | 10-90 % | ns per sample-step |",
        "| --- | --- | --- | --- |",
    ]
    for name, med, lo, hi, per in rows:
        per_s = f"{per * 1e9:.1f}" if per is not None else "-"
        lines.append(f"| {name} | {med * 1e3:.3f} ms | {lo * 1e3:.3f}-{hi * 1e3:.3f} ms | {per_s} |")
    torch_rows = [r for r in rows if r[0].startswith("pytorch-mppi")]
    if torch_rows:
        lines.append("")
        lines.append(f"pytorch-mppi / airl (kinematic, the same point cost): {torch_rows[0][1] / rows[1][1]:.0f}x")
    text = "\n".join(lines)
    print(text)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
