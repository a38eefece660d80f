"""Rerun recordings of a run (``airl drive --record run.rrd``, ``airl eval --record-failures
DIR``): scrub through the camera image, the costmap, the plan, the sampled rollouts, the car
on the track and the numbers together, and see where a crash began. Needs ``rerun-sdk``
(``pip install 'airl[rerun]'``); open a file with ``rerun run.rrd``.

Entities, per control step on the timelines ``step`` and ``sim_time``:

- ``camera/image``, and ``camera/costmap`` for the image-space methods;
- ``camera/image/plan``, ``camera/costmap/plan``: MPPI's plan in pixels;
- ``camera/image/rollouts``: a subsample of the sampled rollouts, green (cheap) to red;
- ``world/track`` (static: the centre line and the borders), ``world/car``, ``world/trail``,
  ``world/plan`` (the plan from the car's pose, in metres);
- ``state/v_x``, ``state/v_y``, ``state/yaw_rate``, ``state/roll``, ``command/throttle``,
  ``command/steering``, ``mppi/effective_sample_size``, ``latency/<stage>`` (ms) as scalars.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from airl import DT

#: The entity paths every recording holds (the image-space ones only for those methods).
ENTITIES = ("camera/image", "world/track", "world/car", "world/trail", "state/v_x", "state/v_y", "state/yaw_rate", "state/roll",
            "command/throttle", "command/steering", "latency/total")
IMAGE_SPACE_ENTITIES = ("camera/costmap", "camera/image/plan", "camera/costmap/plan", "camera/image/rollouts", "world/plan",
                        "mppi/effective_sample_size")


def require_rerun():
    try:
        import rerun as rr
    except ImportError:
        raise ValueError("record: Rerun recordings need rerun-sdk: pip install 'airl[rerun]'") from None
    return rr


class RerunRecorder:
    """Writes one run to a ``.rrd`` file; the drive loop calls ``add`` every step (as it
    does the video's) and ``close`` at the end. ``rollouts`` sampled rollouts are drawn per
    step, evenly spread over the K samples."""

    def __init__(self, path: str | Path, track: Any, rollouts: int = 32, name: str = "airl"):
        rr = require_rerun()
        self.path = Path(path)
        if self.path.suffix != ".rrd":
            raise ValueError(f"record: expected a .rrd path, got {str(path)!r}")
        try:  # fail now, with the path, instead of after the run
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.path, "wb"):
                pass
        except OSError as e:
            raise ValueError(f"record: cannot write {self.path} ({e.strerror or e})") from None
        self.rr, self.rollouts = rr, int(rollouts)
        self.rec = rr.RecordingStream(name)
        self.rec.save(str(self.path))
        self.trail: list[list[float]] = []
        left, right = track.borders()
        closed = lambda a: np.vstack([a, a[:1]]) if track.closed else a  # noqa: E731
        self.rec.log("world/track", rr.LineStrips2D([closed(track.centre), closed(left), closed(right)],
                                                     colors=[[150, 150, 150], [40, 40, 40], [40, 40, 40]], radii=[0.02, 0.05, 0.05]),
                     static=True)

    def add(self, step: int, obs: dict, info: dict, controller: Any, action: Any = None, total_ms: float | None = None) -> None:
        rr, rec = self.rr, self.rec
        rec.set_time("step", sequence=step)
        rec.set_time("sim_time", duration=step * DT)
        rec.log("camera/image", rr.Image(obs["image"]))
        pose = np.asarray(info["pose"], np.float64)
        self.trail.append([float(pose[0]), float(pose[1])])
        rec.log("world/car", rr.Points2D([pose[:2]], radii=0.3, colors=[[230, 60, 30]]))
        rec.log("world/trail", rr.LineStrips2D([self.trail[-2000:]], radii=0.03, colors=[[230, 120, 30]]))
        for k in ("v_x", "v_y", "yaw_rate", "roll"):
            rec.log(f"state/{k}", rr.Scalars(float(obs[k])))
        if action is not None:
            rec.log("command/throttle", rr.Scalars(float(action[0])))
            rec.log("command/steering", rr.Scalars(float(action[1])))
        for stage, ms in getattr(controller, "stage_ms", {}).items():
            rec.log(f"latency/{stage}", rr.Scalars(float(ms)))
        if total_ms is not None:
            rec.log("latency/total", rr.Scalars(float(total_ms)))
        costmap = getattr(controller, "costmap", None)
        mppi = getattr(controller, "mppi", None)
        if costmap is None or mppi is None:
            return
        rec.log("camera/costmap", rr.Image((np.asarray(costmap) * 255).astype(np.uint8)))
        pixels = np.asarray(mppi.nominal_pixels, np.float64)
        shown = pixels[np.isfinite(pixels).all(1)]
        for entity in ("camera/image/plan", "camera/costmap/plan"):
            rec.log(entity, rr.LineStrips2D([shown], colors=[[0, 220, 0]], radii=0.6))
        rec.log("mppi/effective_sample_size", rr.Scalars(float(mppi.effective_sample_size)))
        # The plan and a subsample of the rollouts: in the frame of the image pose.
        c, s = np.cos(pose[2]), np.sin(pose[2])
        to_world = lambda xy: pose[:2] + xy @ np.array([[c, s], [-s, c]])  # noqa: E731
        rec.log("world/plan", rr.LineStrips2D([to_world(np.asarray(mppi.nominal_trajectory)[:, :2])], colors=[[0, 200, 0]], radii=0.04))
        costs = np.asarray(mppi.sample_costs)
        if self.rollouts and len(costs):
            idx = np.unique(np.linspace(0, len(costs) - 1, min(self.rollouts, len(costs))).astype(int))
            states = mppi.sampled_rollouts(idx.tolist())
            camera = controller.camera
            strips, colours = [], []
            rank = np.argsort(np.argsort(costs[idx])) / max(1, len(idx) - 1)  # 0 cheapest, 1 dearest
            for traj, r in zip(states, rank):
                ground = np.column_stack([traj[:, 0], traj[:, 1], np.zeros(len(traj))])
                px, ok = camera.project(ground, roll=float(obs["roll"]))
                if ok.sum() >= 2:
                    strips.append(px[ok])
                    colours.append([int(255 * r), int(255 * (1 - r)), 0])
            rec.log("camera/image/rollouts", rr.LineStrips2D(strips, colors=colours, radii=0.3))

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()


def entity_paths(path: str | Path) -> set[str]:
    """The entity paths a recording holds (for tests and for checking a file)."""
    require_rerun()
    from rerun.chunk import RrdReader

    return {c.entity_path.lstrip("/") for c in RrdReader(str(path)).stream()} - {"__properties"}
