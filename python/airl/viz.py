"""Pictures and videos of the world: a track figure and the expert's lap."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from airl import DT, Renderer, Track


def show_track(name: str, out: str | Path, frames: int = 6) -> Path:
    """The track from above, with its borders and start, beside first-person frames at
    evenly spaced points of the lap."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if frames < 1:
        raise ValueError(f"frames: expected >= 1, got {frames}")
    track = Track.named(name)
    renderer = Renderer(track)
    left, right = track.borders()
    fig = plt.figure(figsize=(4 + 2.2 * ((frames + 1) // 2), 5.5))
    grid = fig.add_gridspec(2, 2 + (frames + 1) // 2)
    top = fig.add_subplot(grid[:, :2])
    c = track.centre
    lo, hi = np.minimum(left.min(0), right.min(0)) - 2, np.maximum(left.max(0), right.max(0)) + 2
    centre, size = 0.5 * (lo + hi), hi - lo
    res = max(size) / 600
    image = renderer.top_down(centre, resolution=res, size=(int(size[0] / res), int(size[1] / res)))
    top.imshow(image, extent=(lo[0], hi[0], lo[1], hi[1]))
    top.plot(c[0, 0], c[0, 1], "w^", ms=9, mec="k")
    idx = np.linspace(0, len(c) - 1, frames, endpoint=False).astype(int)
    for k, i in enumerate(idx):
        top.annotate(str(k + 1), c[i], color="white", fontsize=11, weight="bold", ha="center", va="center")
        ax = fig.add_subplot(grid[k % 2, 2 + k // 2])
        img, _ = renderer.render([c[i, 0], c[i, 1], track.headings[i]])
        ax.imshow(img)
        ax.set_title(f"{k + 1}: s = {track.arc_length[i]:.0f} m", fontsize=9)
        ax.axis("off")
    top.set_title(f"track {name}: {track.length:.0f} m, {'closed' if track.closed else 'open'}, width {2 * track.half_widths.mean():.1f} m")
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)")
    fig.tight_layout()
    out = Path(out)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def follow_view(renderer: Renderer, pose, trail, size: int, resolution: float = 0.05) -> np.ndarray:
    """A size x size top-down view centred on the car: the track, the car's ``trail`` (world
    points, green) and its 1.0 x 0.6 m body (red)."""
    import cv2

    x, y, yaw = (float(v) for v in pose[:3])
    top = renderer.top_down((x, y), resolution=resolution, size=(size, size)).copy()

    def to_px(p):
        return (int(size / 2 + (p[0] - x) / resolution), int(size / 2 - (p[1] - y) / resolution))

    if len(trail):
        cv2.polylines(top, [np.array([to_px(p) for p in trail], np.int32)], False, (0, 255, 0), 2)
    c, s = np.cos(yaw), np.sin(yaw)
    corners = [(x + dx * c - dy * s, y + dx * s + dy * c) for dx, dy in ((0.6, 0.3), (0.6, -0.3), (-0.4, -0.3), (-0.4, 0.3))]
    cv2.fillPoly(top, [np.array([to_px(q) for q in corners], np.int32)], (220, 30, 30))
    return top


def expert_lap_video(name: str, out: str | Path, laps: float = 1.0, seed: int = 0, fps: int = 25) -> tuple[Path, str]:
    """Drives the map expert around the track and writes the camera view beside a top-down
    view that follows the car, every other frame (25 fps of a 50 Hz loop)."""
    import cv2
    import imageio.v2 as imageio
    from tqdm import tqdm

    from airl.sim import MapExpert, TrackEnv, expert_config

    env = TrackEnv(name, direction="ccw", start=0.0)
    speed = env.track.desired_speed
    expert = MapExpert(env.track, expert_config(seed=seed), desired_speed=speed)
    obs, info = env.reset(seed=seed)
    renderer, track = env.renderer, env.track
    out = Path(out)
    writer = imageio.get_writer(out, fps=fps) if out.suffix.lower() == ".gif" else imageio.get_writer(out, fps=fps, macro_block_size=8)
    path, worst = [], 0.0
    scale = 2  # camera view shown at 320x256
    steps = int(laps * track.length / speed / DT * 1.3)
    bar = tqdm(total=round(laps * track.length), unit="m", desc=f"expert lap of {name}")
    try:
        for t in range(steps):
            if t % 25 == 0:  # progress in metres along the lap
                bar.n = min(bar.total, max(0, round(info["progress"])))
                bar.refresh()
            action = expert(info)
            path.append(info["pose"][:2].copy())
            if t % 2 == 0:
                cam = cv2.resize(obs["image"], None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
                top = follow_view(renderer, info["pose"], path[-400:], cam.shape[0])
                writer.append_data(np.concatenate([cam, top], axis=1))
            obs, _, terminated, _, info = env.step(action)
            worst = max(worst, abs(info["cross_track_error"]))
            if terminated or info["laps"] >= laps:
                break
    finally:
        writer.close()
        bar.close()
    summary = (
        f"track {name}: {info['progress']:.1f} m in {t * DT:.1f} s, laps {info['laps']}, "
        f"crashed {info['crashed']}, max |cross-track error| {worst:.2f} m"
    )
    return out, summary
