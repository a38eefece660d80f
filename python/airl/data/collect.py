"""Drive the map expert on tracks and record what the car saw and what the expert did.

Noise injection perturbs the executed control (not the label), so the data holds
recoveries. The DAgger hook lets a learner drive part of the time while the expert labels
every frame.
"""

from __future__ import annotations

import time
from typing import Callable, Sequence

import numpy as np
from tqdm import tqdm

from airl import DT
from airl.data.format import DatasetWriter
from airl.sim import MapExpert, TrackEnv, expert_config

#: A learner for DAgger: observation in, [throttle, steering] out.
Driver = Callable[[dict], np.ndarray]


def collect(
    out: str,
    tracks: Sequence[str] = ("A",),
    frames: int = 20_000,
    seed: int = 0,
    noise: tuple[float, float] = (0.1, 0.1),
    desired_speed: float | None = None,
    num_samples: int = 1024,
    episode_seconds: float = 60.0,
    learner: Driver | None = None,
    learner_share: float = 0.0,
    progress: bool = True,
    shard_frames: int = 500,
) -> dict:
    """Collects until the dataset at ``out`` holds ``frames`` frames; resumes if it exists.

    Episodes cycle through ``tracks``, each from a seeded random start and direction, and end
    at a crash, at the end of an open course, or after ``episode_seconds``. The speed is
    5 m/s, or 2.5 m/s on C, unless ``desired_speed`` is given. With a ``learner`` (DAgger),
    each step is driven by it with probability ``learner_share`` (the paper's mixing leaves
    the expert 0.6); the label is always the expert's.
    """
    if frames < 1:
        raise ValueError(f"frames: expected >= 1, got {frames}")
    if not tracks:
        raise ValueError("tracks: expected at least one track")
    if not 0.0 <= learner_share <= 1.0:
        raise ValueError(f"learner_share: expected a share in [0, 1], got {learner_share}")
    if learner_share > 0 and learner is None:
        raise ValueError("learner_share > 0 needs a learner")
    meta = {
        "tracks": list(tracks),
        "seed": seed,
        "noise": list(noise),
        "desired_speed": desired_speed,
        "num_samples": num_samples,
        "episode_seconds": episode_seconds,
        "learner_share": learner_share,
    }
    writer = DatasetWriter(out, meta, shard_frames=shard_frames)
    if writer.repaired and progress:
        print(f"{out}: {len(writer.repaired)} damaged or missing shard(s) from {writer.repaired[0]} on are collected again", flush=True)
    # Resuming, the last episode on disk is driven again from its start (it is deterministic
    # for its seed) and its frames already stored are skipped: the dataset ends up frame for
    # frame as if never interrupted.
    resume = writer.last_frame()
    if resume is not None:
        writer.set_episodes(resume[0])
    envs = {name: TrackEnv(name) for name in dict.fromkeys(tracks)}
    experts = {}
    start_frames = writer.frames
    bar = tqdm(total=frames, initial=start_frames, unit="frame", disable=not progress, desc="collect")
    t0 = time.perf_counter()
    try:
        while writer.frames < frames:
            episode = writer.new_episode()
            skip = resume[1] if resume is not None and episode == resume[0] else -1
            name = tracks[episode % len(tracks)]
            env = envs[name]
            speed = desired_speed or env.track.desired_speed
            if name not in experts:
                experts[name] = MapExpert(env.track, expert_config(num_samples=num_samples, seed=seed), desired_speed=speed)
            expert = experts[name]
            expert.reset()
            episode_seed = seed * 1_000_003 + episode
            rng = np.random.default_rng(episode_seed)
            obs, info = env.reset(seed=episode_seed)
            for step in range(int(episode_seconds / DT)):
                label = np.asarray(expert(info), dtype=np.float32)
                if learner is not None and rng.random() < learner_share:
                    applied = np.asarray(learner(obs), dtype=np.float32)
                else:
                    applied = label + rng.normal(0.0, 1.0, 2).astype(np.float32) * np.asarray(noise, np.float32)
                applied = np.clip(applied, -1.0, 1.0)
                if step > skip:
                    writer.append(
                        image=obs["image"],
                        wheel_speeds=obs["wheel_speeds"],
                        state=info["state"].astype(np.float32),
                        expert=label,
                        applied=applied,
                        episode=episode,
                        step=step,
                        track=name,
                        seed=episode_seed,
                    )
                    bar.update(1)
                    if writer.frames >= frames:
                        break
                obs, _, terminated, truncated, info = env.step(applied)
                if terminated or truncated:
                    break
    finally:
        writer.close()
        bar.close()
    elapsed = time.perf_counter() - t0
    made = writer.frames - start_frames
    return {"frames": writer.frames, "new_frames": made, "seconds": elapsed, "fps": made / elapsed if elapsed > 0 else 0.0, "episodes": writer.episodes}
