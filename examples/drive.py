"""The 50 Hz drive loop, written out: the simulator renders the camera image, AIRL turns it
into a costmap with the bundled network, and image-space MPPI plans on it.

    python examples/drive.py [--track B] [--method airl|acp|e2e|expert] [--video drive.mp4]

The controller is handed the observation alone (image, wheel speeds, v_x, v_y, yaw rate,
roll); only the map expert gets the simulator's info.
"""

import argparse
import time

import numpy as np

import airl

from airl.control import OBSERVATION_KEYS, make_controller
from airl.control.loop import DriveVideo
from airl.control.methods import METHODS
from airl.sim import TrackEnv


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--track", default="B")
    ap.add_argument("--method", default="airl", choices=sorted(METHODS))
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--video", default="drive.mp4", help="MP4 or GIF; '' for none")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    env = TrackEnv(args.track, direction="ccw")
    controller = make_controller(args.method, track=env.track)  # at the track's desired speed
    video = DriveVideo(args.video, env.renderer) if args.video else None
    obs, info = env.reset(seed=args.seed)
    latency = {"render": [], "total": []}
    for step in range(int(args.seconds / airl.DT)):
        view = {k: obs[k] for k in OBSERVATION_KEYS}  # what a vision controller may see
        t0 = time.perf_counter()
        action = controller(view, info) if controller.privileged else controller(view)
        latency["total"].append((time.perf_counter() - t0) * 1e3)
        for stage, ms in controller.stage_ms.items():
            latency.setdefault(stage, []).append(ms)
        if video:
            video.add(step, obs, info, controller)
        t1 = time.perf_counter()
        obs, _, terminated, _, info = env.step(action)  # the dynamic car, then its camera image
        latency["render"].append((time.perf_counter() - t1) * 1e3)
        if terminated or info["laps"] >= 1:
            break
    if video:
        video.close()
    print(f"{args.method} on {args.track}: {info['distance']:.1f} m, laps {info['laps']}, crashed {info['crashed']}")
    for stage, ms in latency.items():
        label = "simulate + render" if stage == "render" else stage
        print(f"  {label:18s} p50 {np.percentile(ms, 50):6.2f} ms   p99 {np.percentile(ms, 99):6.2f} ms")
    if video:
        print(f"wrote {args.video}")


if __name__ == "__main__":
    main()
