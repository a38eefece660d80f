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
from airl.splits import Look, TrainingLooks

#: A learner for DAgger: observation in, [throttle, steering] out.
Driver = Callable[[dict], np.ndarray]


def collect(
    out: str,
    tracks: Sequence[str] | None = None,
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
    looks: str | TrainingLooks | None = None,
) -> dict:
    """Collects until the dataset at ``out`` holds ``frames`` frames; resumes if it exists.

    Episodes cycle through ``tracks`` (default A), each in its own look, or with
    ``looks="across"`` (a ``splits.TrainingLooks``) each draws its track, look shift and shift
    seed from the training split (``tracks`` is then left out); each from a seeded random start and direction, and end
    at a crash, at the end of an open course, or after ``episode_seconds``. The speed is
    5 m/s, or 2.5 m/s on C, unless ``desired_speed`` is given. With a ``learner`` (DAgger),
    each step is driven by it with probability ``learner_share`` (the paper's mixing leaves
    the expert 0.6); the label is always the expert's.
    """
    if frames < 1:
        raise ValueError(f"frames: expected >= 1, got {frames}")
    if isinstance(looks, str):
        if looks not in ("own", "across"):
            raise ValueError(f"looks: expected 'own' or 'across', got {looks!r}")
        looks = TrainingLooks() if looks == "across" else None
    if looks is not None and not isinstance(looks, TrainingLooks):
        raise TypeError(f"looks: expected 'own', 'across' or a TrainingLooks, got {type(looks).__name__}")
    if looks is not None and tracks is not None:
        raise ValueError("tracks: leave it out with looks='across' (each episode draws its track)")
    tracks = ("A",) if tracks is None and looks is None else tracks
    if looks is None and not tracks:
        raise ValueError("tracks: expected at least one track")
    if not 0.0 <= learner_share <= 1.0:
        raise ValueError(f"learner_share: expected a share in [0, 1], got {learner_share}")
    if learner_share > 0 and learner is None:
        raise ValueError("learner_share > 0 needs a learner")
    meta = {
        "tracks": list(tracks) if looks is None else [],
        "seed": seed,
        "noise": list(noise),
        "desired_speed": desired_speed,
        "num_samples": num_samples,
        "episode_seconds": episode_seconds,
        "learner_share": learner_share,
    }
    if looks is not None:
        meta["looks"] = looks.meta()
    writer = DatasetWriter(out, meta, shard_frames=shard_frames)
    if writer.repaired and progress:
        print(f"{out}: {len(writer.repaired)} damaged or missing shard(s) from {writer.repaired[0]} on are collected again", flush=True)
    # Resuming, the last episode on disk is driven again from its start (it is deterministic
    # for its seed) and its frames already stored are skipped: the dataset ends up frame for
    # frame as if never interrupted.
    resume = writer.last_frame()
    if resume is not None:
        writer.set_episodes(resume[0])
    # An env and an expert per look; drawn looks rarely repeat, so only the last few are kept.
    made: dict[Look, tuple[TrackEnv, MapExpert]] = {}
    start_frames = writer.frames
    bar = tqdm(total=frames, initial=start_frames, unit="frame", disable=not progress, desc="collect")
    t0 = time.perf_counter()
    try:
        while writer.frames < frames:
            episode = writer.new_episode()
            skip = resume[1] if resume is not None and episode == resume[0] else -1
            look = Look(tracks[episode % len(tracks)]) if looks is None else looks.draw(seed, episode)
            if look not in made:
                if len(made) >= 8:
                    del made[next(iter(made))]
                env = TrackEnv(look.track, shift=look.shift, shift_seed=look.shift_seed)
                speed = desired_speed or env.track.desired_speed
                made[look] = env, MapExpert(env.track, expert_config(num_samples=num_samples, seed=seed), desired_speed=speed)
            env, expert = made[look]
            name = look.track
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
