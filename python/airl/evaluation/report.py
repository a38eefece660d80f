"""The evaluation's outputs: a Markdown table of means with their spread, the bar chart of
average travel distance per track and method (the paper's "total_results"), and the
costmap comparison figure (the paper's "costmap_comparison")."""

from __future__ import annotations

from collections import defaultdict
from functools import lru_cache
from pathlib import Path
from typing import Sequence

import numpy as np


@lru_cache(maxsize=None)
def _track(name: str):
    """``Track.named``, once per name: the table asks each track several times."""
    from airl import Track

    return Track.named(name)


def _label(r: dict) -> str:
    """A row's track, with its shift when the look was shifted."""
    return r["track"] if not r.get("shift") else f"{r['track']} (shift {r['shift']})"


def _groups(rows: Sequence[dict]) -> dict[tuple[str, str], list[dict]]:
    g: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for r in rows:
        g[(_label(r), r["method"])].append(r)
    return g


def _laps(track: str, rs: Sequence[dict]) -> float:
    """Mean laps; on an open course (C) a run that reached the end counts as one."""
    t = _track(rs[0]["track"])
    if t.closed:
        return float(np.mean([r["laps"] for r in rs]))
    return float(np.mean([r["progress"] >= t.length - 0.1 for r in rs]))


def _track_order(label: str) -> tuple:
    """A track next to the one it copies (B, D; A, E), so the pairs read side by side; its
    shifts after it, in order."""
    track, _, shift = label.partition(" (shift ")
    try:
        base = _track(track).copy_of
    except ValueError:
        base = None
    return (base or track, base is not None, track, int(shift.rstrip(")") or 0))


def table(rows: Sequence[dict]) -> str:
    """The per-track, per-method means. The std is the population std over the runs; p50 is
    the median of the runs' median latencies and p99 the largest of their p99s."""
    lines = [
        "| track | method | runs | travel distance (m), mean ± std (population) | laps, mean (C: finished) | crashed | mean / max cross-track (m) | controller p50 (median of runs) / p99 (max of runs) (ms) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (track, method), rs in sorted(_groups(rows).items(), key=lambda kv: (_track_order(kv[0][0]), kv[0][1])):
        d = np.array([r["distance"] for r in rs])
        lines.append(
            f"| {track} | {method} | {len(rs)} | {d.mean():.1f} ± {d.std():.1f} | {_laps(track, rs):.2f} | "
            f"{sum(r['crashed'] for r in rs)}/{len(rs)} | {np.mean([r['mean_cross_track'] for r in rs]):.2f} / {np.max([r['max_cross_track'] for r in rs]):.2f} | "
            f"{np.median([r['latency_p50_ms'] for r in rs]):.2f} / {np.max([r['latency_p99_ms'] for r in rs]):.2f} |"
        )
    notes = _pair_notes({r["track"] for r in rows if not r.get("shift")})
    return "\n".join(lines) + "\n" + ("\n" + "\n".join(notes) + "\n" if notes else "")


def _pair_notes(tracks: set) -> list[str]:
    """Which rows of a copy equal its original's by construction: the starts' seeds do not
    depend on the track, so the expert (which reads the map, never the image) drives a copy
    exactly as its original, and the oracle too (the true costmap does not depend on the look)."""
    notes = []
    for t in sorted(tracks):
        try:
            base = _track(t).copy_of
        except ValueError:
            continue
        if base and base in tracks:
            notes.append(f"{t} is {base}'s geometry in another look, met from the same starts: its expert and oracle rows equal {base}'s by construction; only the vision methods' rows are evidence of the look.")
    return notes


def bar_chart(rows: Sequence[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = _groups(rows)
    tracks = sorted({t for t, _ in groups})
    methods = sorted({m for _, m in groups})
    width = 0.8 / max(1, len(methods))
    fig, ax = plt.subplots(figsize=(max(6, 1.4 * len(tracks) * max(1, len(methods)) / 2), 4))
    for k, m in enumerate(methods):
        means = [np.mean([r["distance"] for r in groups.get((t, m), [])]) if groups.get((t, m)) else 0 for t in tracks]
        stds = [np.std([r["distance"] for r in groups.get((t, m), [])]) if groups.get((t, m)) else 0 for t in tracks]
        ax.bar(np.arange(len(tracks)) + (k - (len(methods) - 1) / 2) * width, means, width, yerr=stds, capsize=3, label=m)
    ax.set_xticks(np.arange(len(tracks)), tracks)
    ax.set_ylabel("average travel distance (m)")
    ax.set_xlabel("track")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def costmap_comparison(tracks: Sequence[str], path: Path, methods: Sequence[str] = ("airl",)) -> None:
    """Per track: the camera image, the costmap of each costmap method, and the true costmap
    (border or off-track, ACP's labels), from the same pose a quarter of the way along the
    centre line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from airl import Camera, Renderer
    from airl.control.methods import parse_method
    from airl.sim.labels import true_costmap

    camera = Camera()
    extractors = {}
    for m in methods:
        method, opts = parse_method(m)
        if not method.image_space or method.privileged:
            continue
        source = method.source(track=None, camera=camera, **opts)

        def predict(image, source=source):
            source.reset()
            for _ in range(3):  # a few frames for a recurrent state (ACP's) to settle
                source({"image": image})
            return source({"image": image})

        extractors[m] = predict
    cols = 2 + len(extractors)
    fig, ax = plt.subplots(len(tracks), cols, figsize=(2.4 * cols, 1.9 * len(tracks)), squeeze=False)
    for i, name in enumerate(tracks):
        track = _track(name)
        renderer = Renderer(track, camera=camera)
        k = len(track.centre) // 4
        c, h = track.centre[k], track.headings[k]
        image, labels = renderer.render((float(c[0]), float(c[1]), float(h)))
        ax[i, 0].imshow(image)
        ax[i, 0].set_ylabel(name)
        for j, (m, ex) in enumerate(extractors.items()):
            ax[i, j + 1].imshow(ex(image), cmap="gray", vmin=0, vmax=1)
            if i == 0:
                ax[i, j + 1].set_title(f"{m} costmap", fontsize=8)
        ax[i, -1].imshow(true_costmap(labels), cmap="gray", vmin=0, vmax=1)
        if i == 0:
            ax[i, 0].set_title("input", fontsize=8)
            ax[i, -1].set_title("true costmap", fontsize=8)
    for a in ax.flat:
        a.set_xticks([])
        a.set_yticks([])
    fig.tight_layout(pad=0.3)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _vision_costmap(spec: str) -> bool:
    """A method that plans on a costmap it makes from the image (not privileged)."""
    from airl.control.methods import parse_method

    try:
        method, _ = parse_method(spec)
    except ValueError:  # a row of a method this install does not register
        return False
    return method.image_space and not method.privileged


def generalisation_curve(rows: Sequence[dict], path: Path) -> None:
    """Mean travel distance per method against the look's shift, one panel per track: the
    generalisation curve that the paper's four tracks only sample."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tracks = sorted({r["track"] for r in rows})
    methods = sorted({r["method"] for r in rows})
    fig, axes = plt.subplots(1, len(tracks), figsize=(4.2 * len(tracks), 3.4), squeeze=False)
    for ax, t in zip(axes[0], tracks):
        for m in methods:
            shifts = sorted({r["shift"] for r in rows if r["track"] == t and r["method"] == m})
            means = [np.mean([r["distance"] for r in rows if r["track"] == t and r["method"] == m and r["shift"] == k]) for k in shifts]
            ax.plot(shifts, means, "o-", label=m)
        ax.set_title(f"track {t}", fontsize=9)
        ax.set_xlabel("shift of the look")
        ax.set_ylabel("average travel distance (m)")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_report(rows: Sequence[dict], out: Path) -> None:
    if not rows:
        return
    (out / "table.md").write_text(table(rows))
    bar_chart(rows, out / "travel_distance.png")
    if len({r.get("shift", 0) for r in rows}) > 1:
        generalisation_curve(rows, out / "generalisation.png")
    tracks = sorted({r["track"] for r in rows if not r.get("shift")}) or sorted({r["track"] for r in rows})
    costmap_methods = sorted({r["method"] for r in rows if _vision_costmap(r["method"])}) or ["airl"]
    costmap_comparison(tracks, out / "costmaps.png", costmap_methods)
