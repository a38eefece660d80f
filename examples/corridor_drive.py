"""Image-space MPPI closing the loop at 50 Hz around a simulated car on a ring corridor.

The controller sees only what the paper's vision controller sees: a first-person binary
costmap (1 = cost) and the body velocities, yaw rate and roll. The costmap here is drawn
from the true pose by casting each pixel's ray to the ground (``RingCorridorSource``, the
tests' fixture: no track, renderer or network). The true car is the dynamic bicycle; MPPI
plans with the kinematic one.

    python examples/corridor_drive.py [--seconds 20] [--speed 4] [--plot corridor.png]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import airl
from airl.control.sources import RingCorridorSource
from airl.costs import ImageCrashCost, SpeedCost

def percentiles(ms: list[float]) -> str:
    return f"p50 {np.percentile(ms, 50):.2f} ms, p99 {np.percentile(ms, 99):.2f} ms"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=20.0, help="simulated time (default 20 s)")
    ap.add_argument("--speed", type=float, default=4.0, help="desired speed v_d in m/s (default 4)")
    ap.add_argument("--samples", type=int, default=2048, help="MPPI samples K (default 2048)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--plot", help="write a PNG of the path and the last costmap (needs matplotlib)")
    args = ap.parse_args()

    camera = airl.Camera()
    config = airl.MppiConfig(num_samples=args.samples, seed=args.seed)
    costs = [SpeedCost(desired_speed=args.speed), ImageCrashCost()]  # the paper's cost (the defaults)
    mppi = airl.Mppi(config, airl.BicycleModel("kinematic"), camera=camera, costs=costs)
    truth = airl.BicycleModel("dynamic")
    ring = RingCorridorSource(camera)
    RADIUS, HALF_WIDTH = ring.radius, ring.half_width

    state = ring.start(speed=0.0)
    steps = int(args.seconds / config.dt)
    render_ms, mppi_ms, path, worst, travelled = [], [], [], 0.0, 0.0
    for i in range(steps):
        t0 = time.perf_counter()
        costmap = ring.costmap(state)
        t1 = time.perf_counter()
        # The controller gets the costmap and the state; in image mode it reads only
        # roll, v_x, v_y and yaw rate.
        control = mppi.command(state, costmap)
        t2 = time.perf_counter()
        render_ms.append((t1 - t0) * 1e3)
        mppi_ms.append((t2 - t1) * 1e3)
        nxt = truth.step(state, control).astype(np.float64)
        travelled += float(np.hypot(*(nxt[:2] - state[:2])))
        state = nxt
        path.append(state[:2].copy())
        worst = max(worst, ring.offset(state))
        if worst >= HALF_WIDTH:
            print(f"crashed after {travelled:.1f} m ({i * config.dt:.1f} s)")
            break
        if i % 250 == 0:
            print(f"t={i * config.dt:5.1f} s  v={state[4]:4.2f} m/s  distance={travelled:6.1f} m  ESS={mppi.effective_sample_size:6.1f}", flush=True)

    laps = travelled / (2 * np.pi * RADIUS)
    print(f"\ndrove {travelled:.1f} m ({laps:.2f} laps), worst distance from the centre line {worst:.2f} m of {HALF_WIDTH} m")
    print(f"costmap stand-in: {percentiles(render_ms)}")
    print(f"MPPI K={config.num_samples} T={config.horizon}: {percentiles(mppi_ms)}")

    if args.plot:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("--plot needs matplotlib (pip install matplotlib)", file=sys.stderr)
            return 1
        fig, (top, cam) = plt.subplots(1, 2, figsize=(11, 4.5))
        a = np.linspace(0, 2 * np.pi, 400)
        for r in (RADIUS - HALF_WIDTH, RADIUS + HALF_WIDTH):
            top.plot(r * np.cos(a), r * np.sin(a), "k-", lw=2)
        p = np.array(path)
        top.plot(p[:, 0], p[:, 1], "tab:green", lw=1.5, label="driven path")
        top.set_aspect("equal")
        top.set_title("top-down: ring corridor and the driven path")
        top.legend(loc="upper right")
        cam.imshow(costmap, cmap="gray", vmin=0, vmax=1)
        px = mppi.nominal_pixels
        cam.plot(px[:, 0], px[:, 1], "g-", lw=2)
        cam.set_title("last costmap (white = cost) and MPPI's plan")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
        print(f"wrote {args.plot}")
    return 0 if worst < HALF_WIDTH else 1


if __name__ == "__main__":
    sys.exit(main())
