"""The expert's visitation: where a demonstration's next steps put the car in each frame's
image, the demonstrations' half of MaxEnt IRL's gradient (the planner's half is
``Mppi.visitation()``).

For each frame, the same episode's next ``horizon`` states (``state``, ``episode``,
``step``: a bag's odometry as well as the simulator's pose) go into the vehicle frame at the
frame's pose, then through the camera at the frame's roll, counting the points that
``ImageCost`` charges and ``Mppi.visitation`` counts (``Camera.visitation``): the reference
point, or the footprint's outline. A frame whose future leaves its episode (or whose state is
unknown) is dropped, or with ``truncate=True`` kept with the steps it has; the result says
which.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

X, Y, YAW, ROLL = 0, 1, 2, 3


@dataclass(frozen=True)
class ExpertVisitation:
    """Per kept frame, its visits (H, W) and the visits out of view."""

    maps: np.ndarray  # (N, H, W) float32
    outside: np.ndarray  # (N,) float32
    frames: np.ndarray  # (N,) the dataset rows kept
    steps: np.ndarray  # (N,) future steps counted per kept frame (horizon unless truncated)
    dropped: np.ndarray  # rows whose future leaves the episode, or whose state is unknown
    truncated: np.ndarray  # rows kept with fewer than horizon steps (truncate=True)


def expert_paths(state: Any, episode: Any, step: Any, horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """Every row's next ``horizon`` states of its episode as (x, y, yaw) in the vehicle frame at
    the row's pose: ``(paths (N, horizon, 3) float32, NaN past the episode's end; lengths (N,),
    the future steps each row has)``. Rows need not be sorted; an episode's steps must be
    consecutive where they continue."""
    state, episode, step = np.asarray(state, np.float64), np.asarray(episode), np.asarray(step)
    if state.ndim != 2 or state.shape[1] < 3:
        raise ValueError(f"state: expected shape (N, 7), got {state.shape}")
    if episode.shape != (len(state),) or step.shape != (len(state),):
        raise ValueError(f"episode, step: expected shape ({len(state)},) each, got {episode.shape} and {step.shape}")
    if not (isinstance(horizon, (int, np.integer)) and not isinstance(horizon, bool) and 1 <= horizon <= 10_000):
        raise ValueError(f"horizon: expected an int in 1..=10000, got {horizon!r}")
    n = len(state)
    order = np.lexsort((step, episode))
    ep, st, xy = episode[order], step[order], state[order, :3]
    known = np.isfinite(xy).all(axis=1)
    # Row pos's future goes on while the k-th next sorted row is the same episode's next step,
    # known: a running AND over k, vectorised over the rows.
    going = known.copy()
    lengths_sorted = np.zeros(n, np.int64)
    paths_sorted = np.full((n, horizon, 3), np.nan, np.float32)
    c, s = np.cos(xy[:, YAW]), np.sin(xy[:, YAW])
    for k in range(1, min(horizon, n - 1) + 1):
        going[: n - k] &= (ep[k:] == ep[: n - k]) & (st[k:] == st[: n - k] + k) & known[k:]
        going[n - k:] = False
        rows = np.flatnonzero(going)
        if not len(rows):
            break
        d = xy[rows + k] - xy[rows]
        paths_sorted[rows, k - 1] = np.stack([c[rows] * d[:, X] + s[rows] * d[:, Y], -s[rows] * d[:, X] + c[rows] * d[:, Y],
                                              np.angle(np.exp(1j * d[:, YAW]))], axis=1)
        lengths_sorted[rows] = k
    paths = np.empty_like(paths_sorted)
    lengths = np.empty_like(lengths_sorted)
    paths[order], lengths[order] = paths_sorted, lengths_sorted
    return paths, lengths


def expert_visitation(data: Any, camera: Any, horizon: int, *, footprint: tuple[float, float] | None = None,
                      footprint_offset: float | None = None, truncate: bool = False) -> ExpertVisitation:
    """The expert's visitation of every frame of ``data`` (a ``DatasetReader``, or a mapping
    with ``state``, ``episode`` and ``step`` arrays) through ``camera``, ``horizon`` steps
    ahead (the planner's horizon). See the module's notes."""
    if not isinstance(truncate, bool):
        raise TypeError(f"truncate: expected a bool, got {type(truncate).__name__}")
    fields = _fields(data)
    paths, lengths = expert_paths(fields["state"], fields["episode"], fields["step"], horizon)
    keep = lengths > 0 if truncate else lengths == horizon
    frames = np.flatnonzero(keep)
    maps, outside = visits_of(camera, paths, lengths, np.asarray(fields["state"], np.float64)[:, ROLL], frames,
                              footprint=footprint, footprint_offset=footprint_offset)
    return ExpertVisitation(
        maps=maps,
        outside=outside,
        frames=frames,
        steps=lengths[frames],
        dropped=np.flatnonzero(~keep),
        truncated=np.flatnonzero(keep & (lengths < horizon)),
    )


def visits_of(camera: Any, paths: np.ndarray, lengths: np.ndarray, roll: np.ndarray, rows: Any, *,
              footprint: tuple[float, float] | None = None, footprint_offset: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The visits of ``rows`` of ``expert_paths``' output: ``(maps (n, H, W) float32, outside
    (n,) float32)``, each row's path (its ``lengths[row]`` steps) through ``camera`` at its
    ``roll`` (0 where unknown)."""
    kwargs = {k: v for k, v in (("footprint", footprint), ("footprint_offset", footprint_offset)) if v is not None}
    maps, outside = [], []
    for row in np.asarray(rows, np.int64):
        r = float(roll[row]) if np.isfinite(roll[row]) else 0.0
        m, out, _ = camera.visitation(paths[row, : lengths[row]], roll=r, **kwargs)
        maps.append(m)
        outside.append(out)
    h, w = camera.height, camera.width
    return (np.stack(maps) if maps else np.zeros((0, h, w), np.float32)), np.asarray(outside, np.float32)


def _fields(data: Any) -> Mapping[str, np.ndarray]:
    if hasattr(data, "field"):
        return {k: data.field(k) for k in ("state", "episode", "step")}
    if isinstance(data, Mapping):
        missing = [k for k in ("state", "episode", "step") if k not in data]
        if missing:
            raise ValueError(f"data: missing {missing}; expected a DatasetReader or a mapping with state, episode and step")
        return data
    raise TypeError(f"data: expected a DatasetReader or a mapping of arrays, got {type(data).__name__}")


def modified_hausdorff(a: np.ndarray, b: np.ndarray) -> float:
    """The modified Hausdorff distance (Dubuisson and Jain 1994; Triest et al.'s plan-to-expert
    metric) between two paths of points (n, 2) and (m, 2), in their units."""
    a, b = np.asarray(a, np.float64)[:, :2], np.asarray(b, np.float64)[:, :2]
    if not (len(a) and len(b)):
        raise ValueError("modified_hausdorff: both paths need a point")
    d = np.linalg.norm(a[:, None] - b[None], axis=-1)
    return float(max(d.min(1).mean(), d.min(0).mean()))
