"""The E2E network's own policy in closed loop: how far it drives before a crash.

A quick check that a trained network is a usable policy (the full comparison is ``airl
eval``). The policy sees only the camera image and the wheel speeds.

    python research/e2e_drive.py [CHECKPOINT|pretrained] [--tracks A B] [--attempts 4] [--seconds 40]
"""

import argparse

import numpy as np

import airl
from airl.control import OBSERVATION_KEYS, E2EController
from airl.sim import TrackEnv


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint", nargs="?", default="pretrained")
    ap.add_argument("--tracks", nargs="+", default=["A"])
    ap.add_argument("--attempts", type=int, default=4)
    ap.add_argument("--seconds", type=float, default=40.0)
    args = ap.parse_args()
    policy = E2EController(args.checkpoint)
    print("| track | attempt | direction | distance (m) | laps | crashed | mean v_x (m/s) |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for name in args.tracks:
        env = TrackEnv(name)
        dists = []
        for k in range(args.attempts):
            obs, info = env.reset(seed=1000 + k)
            speeds = []
            for _ in range(int(args.seconds / airl.DT)):
                obs, _, terminated, truncated, info = env.step(policy({k: obs[k] for k in OBSERVATION_KEYS}))
                speeds.append(obs["v_x"])
                if terminated or truncated:
                    break
            dists.append(info["distance"])
            print(f"| {name} | {k} | {info['direction']} | {info['distance']:.1f} | {info['laps']} | {info['crashed']} | {np.mean(speeds):.2f} |")
        print(f"| {name} | mean | | {np.mean(dists):.1f} | | | |")


if __name__ == "__main__":
    main()
