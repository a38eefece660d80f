"""The 50 Hz drive loop: the simulator, a controller, per-stage latency, and a video.

Latency stages: ``render`` (the simulator's camera image), ``costmap`` and ``mppi`` (AIRL),
``network`` (E2E), and ``total`` (the controller call, from observation to command).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from airl import DT
from airl.control.observation import OBSERVATION_KEYS


class _TimedRenderer:
    """Wraps the simulator's renderer to time each camera frame."""

    def __init__(self, renderer: Any):
        self._renderer = renderer
        self.ms: list[float] = []

    def render(self, *args: Any, **kwargs: Any):
        t = time.perf_counter()
        out = self._renderer.render(*args, **kwargs)
        self.ms.append((time.perf_counter() - t) * 1e3)
        return out

    def __getattr__(self, name: str) -> Any:
        return getattr(self._renderer, name)


def percentiles(ms: list[float]) -> dict[str, float]:
    if not ms:
        return {"p50": float("nan"), "p99": float("nan")}
    return {"p50": float(np.percentile(ms, 50)), "p99": float(np.percentile(ms, 99))}


class DriveVideo:
    """Camera image and costmap with MPPI's plan drawn on both, beside a top-down view that
    follows the car: one frame every ``every`` steps."""

    def __init__(self, path: str | Path, renderer: Any, fps: int = 25, every: int = 2, scale: int = 2):
        import imageio.v2 as imageio

        self.path = Path(path)
        self.renderer, self.every, self.scale = renderer, every, scale
        kw = {} if self.path.suffix.lower() == ".gif" else {"macro_block_size": 8}
        self.writer = imageio.get_writer(self.path, fps=fps, **kw)
        self.trail: list[np.ndarray] = []

    def add(self, step: int, obs: dict, info: dict, controller: Any, **_: Any) -> None:
        import cv2

        from airl.viz import follow_view

        self.trail.append(np.asarray(info["pose"][:2], np.float64).copy())
        if step % self.every:
            return
        s = self.scale
        cam = cv2.resize(obs["image"], None, fx=s, fy=s, interpolation=cv2.INTER_NEAREST)
        tiles = [cam]
        costmap = getattr(controller, "costmap", None)
        if costmap is not None:
            tiles.append(cv2.resize(np.repeat((costmap * 255).astype(np.uint8)[..., None], 3, 2), None, fx=s, fy=s, interpolation=cv2.INTER_NEAREST))
        pixels = getattr(controller, "plan_pixels", None)
        if pixels is not None:
            pts = np.asarray(pixels, np.float64)
            pts = (pts[np.isfinite(pts).all(1)] * s).astype(np.int32)
            for t in tiles:
                cv2.polylines(t, [pts], False, (0, 220, 0), 2)
        top = follow_view(self.renderer, info["pose"], self.trail[-400:], cam.shape[0])
        tiles.append(top)
        self.writer.append_data(np.concatenate(tiles, axis=1))

    def close(self) -> None:
        self.writer.close()


def drive(env: Any, controller: Any, laps: float = 1.0, max_seconds: float = 120.0, seed: int | None = 0,
          video: str | Path | None = None, progress: bool = False, options: dict | None = None,
          record: str | Path | None = None, observers: Sequence[Any] = ()) -> dict:
    """Runs one episode until a crash, ``laps`` laps (or the end of an open course), or
    ``max_seconds``. Returns distance, laps, crash, cross-track errors and latencies.
    ``video`` writes an MP4 or GIF, ``record`` a Rerun recording (``airl.control.record``).
    ``observers`` see every step as the recorders do: ``add(step, obs, info, controller,
    action=..., total_ms=...)`` after the controller's call and before the step, then
    ``close()``; what they keep is theirs (``research/crash_frames.py``)."""
    from tqdm import tqdm

    base = env.unwrapped
    timed = _TimedRenderer(base.renderer)
    base.renderer = timed
    obs, info = env.reset(seed=seed, options=options)
    controller.reset()
    recorders: list[Any] = list(observers)
    if record:
        from airl.control.record import RerunRecorder

        recorders.append(RerunRecorder(record, base.track))
    if video:
        recorders.append(DriveVideo(video, timed._renderer))
    stages: dict[str, list[float]] = {"total": []}
    errors = []
    steps = int(max_seconds / DT)
    target = laps * base.track.length
    bar = tqdm(total=round(target), unit="m", desc=f"{getattr(controller, 'name', 'drive')} on {base.track.name}", disable=not progress)
    try:
        for step in range(steps):
            # A vision controller is handed the observation alone, never info.
            view = {k: obs[k] for k in OBSERVATION_KEYS}
            t0 = time.perf_counter()
            action = controller(view, info) if getattr(controller, "privileged", False) else controller(view)
            stages["total"].append((time.perf_counter() - t0) * 1e3)
            for k, v in getattr(controller, "stage_ms", {}).items():
                stages.setdefault(k, []).append(v)
            for recorder in recorders:
                recorder.add(step, obs, info, controller, action=action, total_ms=stages["total"][-1])
            obs, _, terminated, truncated, info = env.step(action)
            errors.append(abs(info["cross_track_error"]))
            if step % 25 == 0:
                bar.n = min(bar.total, max(0, round(info["progress"])))
                bar.set_postfix(laps=info["laps"], refresh=False)
                bar.refresh()
            if terminated or truncated or info["progress"] >= target:
                break
    finally:
        bar.close()
        for recorder in recorders:
            recorder.close()
        base.renderer = timed._renderer
    latency = {k: percentiles(v) for k, v in stages.items()}
    latency["render"] = percentiles(timed.ms)
    return {
        "track": base.track.name,
        "method": getattr(controller, "name", type(controller).__name__),
        "direction": info["direction"],
        "distance": float(info["distance"]),
        "progress": float(info["progress"]),
        "laps": int(info["laps"]),
        "crashed": bool(info["crashed"]),
        "seconds": (step + 1) * DT,
        "mean_cross_track": float(np.mean(errors)) if errors else 0.0,
        "max_cross_track": float(np.max(errors)) if errors else 0.0,
        "latency_ms": latency,
        "faults": int(getattr(controller, "faults", 0)),
        "safe_stops": int(getattr(controller, "safe_stops", 0)),
        "fault_errors": dict(getattr(controller, "fault_errors", {})),
        "video": str(video) if video else None,
        "record": str(record) if record else None,
    }
