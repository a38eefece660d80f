"""The expert target: 10 consecutive laps on every preset A-E, in both directions, with no
crash, at 5 m/s (2.5 m/s on C), in real time or faster on this machine.

On the open course C a "lap" is one run from end to end, ten times.

    python research/expert_laps.py [--laps 10] [--samples 2048] [--markdown out.md]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import airl
from airl.sim import MapExpert, TrackEnv, expert_config


def run(name: str, direction: str, laps: int, samples: int, seed: int) -> dict:
    env = TrackEnv(name, direction=direction, start=0.0 if direction == "ccw" else "random")
    speed = env.track.desired_speed
    expert = MapExpert(env.track, expert_config(num_samples=samples, seed=seed))
    done, crashed, sim_time, worst, speeds = 0, False, 0.0, 0.0, []
    t0 = time.perf_counter()
    _, info = env.reset(seed=seed)
    while done < laps and not crashed:
        obs, _, terminated, _, info = env.step(expert(info))
        sim_time += airl.DT
        worst = max(worst, abs(info["cross_track_error"]))
        speeds.append(float(obs["v_x"]))
        crashed = info["crashed"]
        if env.track.closed:
            done = info["laps"]
        elif info.get("finished"):
            done += 1
            expert.reset()
            _, info = env.reset(seed=seed + done)
    wall = time.perf_counter() - t0
    return dict(track=name, direction=direction, laps=done, crashed=crashed, sim=sim_time, wall=wall, worst=worst, speed=float(np.mean(speeds)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--laps", type=int, default=10)
    ap.add_argument("--samples", type=int, default=2048, help="MPPI samples (default 2048)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--markdown", help="also write the table here")
    args = ap.parse_args()
    lines = ["| track | direction | laps | crash | mean v_x (m/s) | max cross-track (m) | simulated | wall | real-time factor |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name in "ABCDE":
        for direction in ("ccw", "cw"):
            r = run(name, direction, args.laps, args.samples, args.seed)
            lines.append(
                f"| {r['track']} | {r['direction']} | {r['laps']} | {'yes' if r['crashed'] else 'no'} | {r['speed']:.2f} | {r['worst']:.2f} | "
                f"{r['sim']:.0f} s | {r['wall']:.0f} s | {r['sim'] / r['wall']:.1f}x |"
            )
            print(lines[-1], flush=True)
    text = "\n".join(lines)
    print(text)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
