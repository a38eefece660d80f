"""The offline costmap score (``airl costmap-score``): how good a method's costmap is, before
any closed loop.

Frames are rendered along the map expert's path on each track (the experiment's camera and
noise). Each method's costmap source sees them in order (ACP's recurrent state runs on), and
its binary costmap is compared with the true costmap (border or off-track, ACP's labels) in
the near field the planner uses: ground points 0.5 to 6 m ahead of the car. ``offsets`` also
render each frame with the car moved sideways off the expert's path (heading kept), where a
closed loop that drifts finds itself. Per method, track, shift and offset it reports
precision, recall and IoU (summed over the frames), the share of the
near field marked as cost, and the border mass (the share of the costmap's cost on border
pixels; for AIRL also of its continuous heatmap). Minutes, not hours: a change to learning
is judged here first, and the closed loop stays the verdict.

Beside them, Triest et al.'s metric: ``plan_distance``, the modified Hausdorff distance (m)
between the method's planner's nominal plan on the frame's costmap (its own planner, as it
drives, from the frame's state: three commands from a fresh start, to settle the plan) and
the expert's next ``horizon`` poses. It reads no threshold. A continuous costmap (IRL's)
is read as binary for the other columns by Otsu's threshold per frame over the near field.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from airl import _check

FIELDS = ["method", "track", "shift", "offset", "frames", "precision", "recall", "iou", "cost_share", "true_share", "border_mass",
          "heatmap_border_mass", "lane_false_cost", "plan_distance"]
#: The near field, metres ahead of the CG along the ground.
NEAR = (0.5, 6.0)
#: The largest sideways offset from the expert's path (m): the widest preset half-width.
MAX_OFFSET = 2.0
#: The car's own lane: ground metres ahead, and the half-width about its axis (m; the body is
#: 0.6 m wide). Cost marked on drivable ground there stands in the planner's way.
LANE, LANE_HALF_WIDTH = (1.0, 6.0), 0.5


def near_field(camera: Any, near: tuple[float, float] = NEAR) -> np.ndarray:
    """Pixels (H, W) whose ground point lies ``near[0]`` to ``near[1]`` m ahead (at zero roll)."""
    from airl.learning.binarize import ground_patch

    return ground_patch(camera, near, half_width=None)


def expert_frames(track_name: str, frames: int, seed: int = 0, every: int = 5, shift: int = 0, offset: float = 0.0,
                  direction: str = "ccw", horizon: int = 60) -> list[dict]:
    """``frames`` observations along the expert's path on a track (every ``every``-th step of
    50 Hz, from the start line, in ``direction``), each with the true labels and state. The
    expert reads the map, so every ``shift`` of the look meets the same poses.

    ``offset`` (m, + to the left) renders each frame, image and labels, from the expert's pose
    moved sideways by that much with its heading kept; the state in ``info`` is that pose's.
    The camera noise then follows the frame's step instead of the episode's seed.

    Each frame's ``future`` is the expert's next ``horizon`` true states (fewer where an open
    course ends first), the path its plan is compared with; the expert drives on past the
    last frame to give it."""
    offset = _check.real(offset, "offset", -MAX_OFFSET, MAX_OFFSET)
    if direction not in ("ccw", "cw"):
        raise ValueError(f"direction: expected 'ccw' or 'cw', got {direction!r}")
    from airl.sim import MapExpert, TrackEnv, expert_config

    env = TrackEnv(track_name, direction=direction, start=0.0, shift=shift)
    expert = MapExpert(env.track, expert_config(num_samples=512, seed=seed))
    obs, info = env.reset(seed=seed)
    out: list[dict] = []
    taken: list[tuple[int, int]] = []  # (step, episode) of each frame
    poses: list[tuple[int, np.ndarray]] = []  # (episode, true state) of every step
    step = episode = 0
    while not out or len(out) < frames or step <= taken[-1][0] + horizon:
        poses.append((episode, info["state"].copy()))
        if len(out) < frames and step % every == 0:
            state = info["state"].copy()
            seen = {k: obs[k] for k in ("image", "wheel_speeds", "v_x", "v_y", "yaw_rate", "roll")}
            if offset:
                state[:2] += offset * np.array([-np.sin(state[2]), np.cos(state[2])])
                seen["image"] = env.renderer.render(state[:3], roll=float(state[3]), frame=step)[0]
            labels = env.renderer.render(state[:3], roll=float(state[3]))[1]
            out.append({"obs": seen, "labels": labels, "info": {"state": state}})
            taken.append((step, episode))
        obs, _, terminated, _, info = env.step(expert(info))
        step += 1
        if terminated:  # an open course's end: start again
            obs, info = env.reset(seed=seed + step)
            episode += 1
    for f, (at, ep) in zip(out, taken):
        later = [p for e, p in poses[at + 1 : at + 1 + horizon] if e == ep]
        f["future"] = np.stack(later) if later else np.zeros((0, 7), np.float32)
    return out


def lane(camera: Any) -> np.ndarray:
    """Pixels (H, W) of the car's own lane ahead (``LANE``, ``LANE_HALF_WIDTH``)."""
    from airl.learning.binarize import ground_patch

    return ground_patch(camera, LANE, LANE_HALF_WIDTH)


def score(costmaps: Sequence[np.ndarray], labels: Sequence[np.ndarray], mask: np.ndarray,
          heatmaps: Sequence[np.ndarray] | None = None, lane_mask: np.ndarray | None = None) -> dict[str, float]:
    """Precision, recall and IoU of binary costmaps against the true costmap in ``mask``,
    summed over the frames, with the cost shares, the border mass and, given ``lane_mask``
    (``lane``), the share of the lane's drivable pixels marked as cost."""
    from airl.sim.labels import BORDER, DRIVABLE, true_costmap

    tp = fp = fn = cost = true = on_border = lane_cost = lane_free = 0
    for c, lab in zip(costmaps, labels):
        marked = np.asarray(c) > 0.5
        if lane_mask is not None:
            free = lane_mask & (lab == DRIVABLE)
            lane_cost += int((marked & free).sum())
            lane_free += int(free.sum())
        pred, truth = marked & mask, true_costmap(lab) & mask
        tp += int((pred & truth).sum())
        fp += int((pred & ~truth).sum())
        fn += int((~pred & truth).sum())
        cost += int(pred.sum())
        true += int(truth.sum())
        on_border += int((pred & (lab == BORDER)).sum())
    n = int(mask.sum()) * len(costmaps)
    out = {
        "precision": tp / (tp + fp) if tp + fp else float("nan"),
        "recall": tp / (tp + fn) if tp + fn else float("nan"),
        "iou": tp / (tp + fp + fn) if tp + fp + fn else float("nan"),
        "cost_share": cost / n if n else float("nan"),
        "true_share": true / n if n else float("nan"),
        "border_mass": on_border / cost if cost else float("nan"),
        "heatmap_border_mass": float("nan"),
        "lane_false_cost": lane_cost / lane_free if lane_free else float("nan"),
    }
    if heatmaps is not None:
        mass = sum(float((h * mask).sum()) for h in heatmaps)
        border = sum(float((h * mask * (lab == BORDER)).sum()) for h, lab in zip(heatmaps, labels))
        out["heatmap_border_mass"] = border / mass if mass > 0 else float("nan")
    return out


def binary(costmap: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """A costmap as the score reads it: a binary one as it is; a continuous one (IRL's) 1 above
    Otsu's threshold over its ``mask`` pixels."""
    import cv2

    c = np.asarray(costmap, np.float32)
    if np.isin(c, (0.0, 1.0)).all():
        return c
    v = c[mask]
    lo, hi = float(v.min()), float(v.max())
    if not hi > lo:
        return np.zeros_like(c)
    level = lambda x: np.round((x - lo) / (hi - lo) * 255.0)  # noqa: E731
    t, _ = cv2.threshold(level(v).clip(0, 255).astype(np.uint8).reshape(-1, 1), 0, 1, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    return (level(c) > t).astype(np.float32)


def expert_path(frame: dict) -> np.ndarray:
    """A frame's ``future`` (world states) as (x, y) in the vehicle frame at its state."""
    state, future = frame["info"]["state"], np.asarray(frame["future"], np.float64)
    d = future[:, :2] - state[:2]
    c, s = np.cos(state[2]), np.sin(state[2])
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], 1)


def planner(spec: str, camera: Any, desired_speed: float | None, seed: int = 0) -> Any:
    """The image-space planner ``spec`` drives with (its own settings and those its weights
    imply), without its costmap source."""
    from airl.control.methods import _implied, _own_settings, parse_method
    from airl.control.planner import PlannerSettings

    method, options = parse_method(spec)
    return PlannerSettings.of({**_own_settings(method, {}), **_implied(method, options, {})}).build(camera, desired_speed, seed)[0]


def plan_distance(mppi: Any, frame: dict, costmap: np.ndarray, settle: int = 3) -> float:
    """Triest et al.'s metric: the modified Hausdorff distance (m) between ``mppi``'s nominal
    plan on ``costmap`` from the frame's state (``settle`` commands from a fresh start) and the
    expert's next poses; NaN where the frame has no future."""
    from airl.data.visitation import modified_hausdorff

    path = expert_path(frame)
    if not len(path):
        return float("nan")
    mppi.reset()
    state = np.asarray(frame["info"]["state"], np.float32)
    costmap = np.ascontiguousarray(costmap, np.float32)
    for _ in range(settle):
        mppi.command(state, costmap)
    return modified_hausdorff(mppi.nominal_trajectory[:, :2], path)


def _source(spec: str, track: Any, camera: Any, extractor: dict | None = None) -> tuple[Callable, Any]:
    from airl.control.methods import _arguments, parse_method

    method, options = parse_method(spec)
    if not method.image_space:
        raise ValueError(f"methods: {spec!r} makes no costmap (an image-space method has a costmap source)")
    # The extractor settings go to the methods that have an extractor; the others ignore them.
    takes = _arguments(method.source)
    given = {k: v for k, v in (extractor or {}).items() if k in takes and options.get(k) is None}
    return method.source(track=track, camera=camera, **options, **given), method


def costmap_score(methods: Sequence[str], tracks: Sequence[str], out: str | os.PathLike, frames: int = 200, seed: int = 0,
                  progress: bool = True, shifts: Sequence[int] = (0,), offsets: Sequence[float] = (0.0,),
                  settings: dict | None = None) -> list[dict]:
    """Scores each method's costmap on each track, shift of its look (``airl eval --shift``)
    and sideways offset from the expert's path (``expert_frames``); ``settings`` are
    ``extractor.*`` settings (``airl.settings.setting_names``, as ``--set`` gives them) for the
    methods with a feature extractor; writes ``costmap_score.csv`` and ``costmap_score.png`` in
    ``out``. Every argument is checked before anything is written."""
    from tqdm import tqdm

    import airl

    frames = _check.integer(frames, "frames", 1, 100_000)
    shifts = [_check.integer(k, "shift", 0, airl.Appearance.MAX_SHIFT) for k in shifts]
    if not shifts:
        raise ValueError("shift: expected at least one shift")
    offsets = [_check.real(o, "offset", -MAX_OFFSET, MAX_OFFSET) for o in offsets]
    if not offsets:
        raise ValueError("offset: expected at least one offset")
    if not methods or not tracks:
        raise ValueError("methods and tracks: expected at least one of each")
    from airl.control.methods import parse_method

    for m in methods:
        method, _ = parse_method(m)
        if not method.image_space:
            raise ValueError(f"methods: {m!r} makes no costmap; choose image-space methods (airl, acp, oracle, ...)")
    for t in tracks:
        airl.Track.named(t)
    from airl.settings import setting_names

    known = setting_names()
    settings = dict(settings or {})
    wrong = sorted(k for k in settings if not k.startswith("extractor.") or k not in known)
    if wrong:
        raise ValueError(f"set: {wrong[0]!r}: the score reads costmaps, so only the extractor's settings apply "
                         f"({', '.join(k for k in known if k.startswith('extractor.'))})")
    given = {k.split(".", 1)[1]: v for k, v in settings.items()}
    camera = airl.Camera()
    mask, ahead = near_field(camera), lane(camera)
    rows = []
    bar = tqdm(total=len(methods) * len(tracks) * len(shifts) * len(offsets), unit="cell", desc="costmap score", disable=not progress)
    for t, k, o in ((t, k, o) for t in tracks for k in shifts for o in offsets):
        track = airl.Track.named(t)
        data = expert_frames(t, frames, seed, shift=k, offset=o)
        labels = [f["labels"] for f in data]
        for m in methods:
            source, method = _source(m, track, camera, given)
            source.reset()
            maps, heats = [], []
            extractor = getattr(source, "extractor", None)
            for f in data:
                maps.append(source(f["obs"], f["info"] if method.privileged else None))
                if extractor is not None and hasattr(extractor, "heatmap"):
                    heats.append(extractor.heatmap(f["obs"]["image"]))
            mppi = planner(m, camera, track.desired_speed, seed)
            dist = [plan_distance(mppi, f, c) for f, c in zip(data, maps)]
            rows.append({"method": m, "track": t, "shift": k, "offset": o, "frames": len(data),
                         **score([binary(c, mask) for c in maps], labels, mask, heats or None, ahead),
                         "plan_distance": float(np.nanmean(dist)) if np.isfinite(dist).any() else float("nan")})
            bar.update(1)
    bar.close()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "costmap_score.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items()})
    _figure(rows, out / "costmap_score.png")
    return rows


def _figure(rows: Sequence[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    label = lambda r: r["track"] + (f" shift {r['shift']}" if r["shift"] else "") + (f" {r['offset']:+g} m" if r["offset"] else "")  # noqa: E731
    tracks = list(dict.fromkeys(label(r) for r in rows))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    fig, axes = plt.subplots(1, 3, figsize=(4 + 1.2 * len(tracks) * 3, 3.2), sharey=True)
    width = 0.8 / max(1, len(methods))
    for ax, key in zip(axes, ("precision", "recall", "iou")):
        for k, m in enumerate(methods):
            vals = [next((r[key] for r in rows if label(r) == t and r["method"] == m), np.nan) for t in tracks]
            ax.bar(np.arange(len(tracks)) + (k - (len(methods) - 1) / 2) * width, vals, width, label=m)
        ax.set_xticks(np.arange(len(tracks)), tracks, rotation=30 if len(tracks) > 8 else 0, fontsize=8)
        ax.set_title(f"{key} (near field {NEAR[0]}-{NEAR[1]} m)", fontsize=9)
        ax.set_ylim(0, 1)
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
