"""Heatmap analysis: Assumption 1 as numbers, and forward vs backward (LRP) heatmaps.

Everything is measured on held-out frames (the validation episodes of a dataset) against
the renderer's ground-truth labels, re-rendered from each frame's logged pose; the networks
never see those labels.

- *border mass*: the share of a heatmap's mass on border pixels, among ground pixels (sky
  excluded). A heatmap blind to borders scores the border pixels' share of the ground
  (*border fraction*); the ratio of the two is the *lift*.
- *IoU*: of the binary costmap's 1-pixels with the border label, on ground pixels; and with
  everything not drivable (border or off-track).
"""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path
from typing import Sequence

import numpy as np
import torch
from tqdm import tqdm

from airl.data.format import DatasetReader
from airl.learning.checkpoint import load_checkpoint
from airl.learning.costmap import CostmapExtractor
from airl.learning.lrp import backward_heatmap
from airl.sim.labels import BORDER, DRIVABLE, SKY


def logged_labels(states: np.ndarray, tracks: Sequence[str], progress: bool = False) -> np.ndarray:
    """The renderer's labels (N, IMAGE_HEIGHT, IMAGE_WIDTH) re-rendered from logged states
    [x, y, yaw, roll, ...] on their tracks (names as ``Track.named`` reads them)."""
    from airl import IMAGE_HEIGHT, IMAGE_WIDTH, Renderer, Track

    renderers: dict[str, Renderer] = {}
    out = np.zeros((len(states), IMAGE_HEIGHT, IMAGE_WIDTH), np.uint8)
    for i in tqdm(range(len(states)), desc="labels", unit="frame", disable=not progress):
        name = str(tracks[i])
        if name not in renderers:
            renderers[name] = Renderer(Track.named(name))  # the track's own look
        st = np.asarray(states[i], np.float64)
        out[i] = renderers[name].render(st[:3], roll=float(st[3]))[1]
    return out


def held_out_frames(root: str | Path, count: int = 64, val_episodes: int = 1) -> dict[str, np.ndarray]:
    """``count`` frames spread over the last ``val_episodes`` episodes, with their labels."""
    reader = DatasetReader(root)
    episode = reader.field("episode")
    held = np.flatnonzero(np.isin(episode, np.unique(episode)[-val_episodes:]))
    pick = held[np.linspace(0, len(held) - 1, min(count, len(held))).astype(int)]
    frames = [reader[int(i)] for i in pick]
    return {
        "image": np.stack([f["image"] for f in frames]),
        "wheel_speeds": np.stack([f["wheel_speeds"] for f in frames]),
        "label": logged_labels([f["state"] for f in frames], [f["track"] for f in frames]),
        "index": pick,
    }


def heatmap_scores(heat: np.ndarray, labels: np.ndarray) -> dict[str, float]:
    """Border mass, border fraction and lift of [0, 1] heatmaps (N, H, W) at label size."""
    ground = labels != SKY
    border = labels == BORDER
    mass = (heat * ground).sum((1, 2))
    on_border = (heat * border).sum((1, 2))
    share = float(np.mean(on_border / np.maximum(mass, 1e-12)))
    fraction = float(np.mean(border.sum((1, 2)) / np.maximum(ground.sum((1, 2)), 1)))
    return {"border_mass": share, "border_fraction": fraction, "lift": share / max(fraction, 1e-12)}


def costmap_scores(costmaps: np.ndarray, labels: np.ndarray) -> dict[str, float]:
    """IoU of binary costmaps (N, H, W) with the border label and with non-drivable ground."""
    ground = labels != SKY
    cost = (costmaps > 0.5) & ground

    def iou(target: np.ndarray) -> float:
        inter = (cost & target).sum((1, 2))
        union = (cost | target).sum((1, 2))
        return float(np.mean(inter / np.maximum(union, 1)))

    return {
        "iou_border": iou(labels == BORDER),
        "iou_not_drivable": iou(ground & (labels != DRIVABLE)),
        "cost_fraction": float(np.mean(cost.sum((1, 2)) / np.maximum(ground.sum((1, 2)), 1))),
    }


def assumption1(run: str | Path, data: str | Path, out: str | Path, every: int = 1, count: int = 64,
                layer: str = "conv6", binarize: str = "positive", progress: bool = True) -> list[dict]:
    """Scores the forward heatmap of every ``every``-th epoch checkpoint of a run; writes
    ``assumption1.csv``, ``assumption1.png`` (scores per epoch) and ``heatmap_grid.png``."""
    run, out = Path(run), Path(out)
    out.mkdir(parents=True, exist_ok=True)
    epochs = sorted(int(p.stem.split("-")[1]) for p in run.glob("epoch-*.safetensors"))
    if not epochs:
        raise FileNotFoundError(f"{run}: no epoch-NNN checkpoints")
    chosen = [e for e in epochs if e % every == 0 or e == epochs[0] or e == epochs[-1]]
    frames = held_out_frames(data, count)
    rows, grid = [], []
    # Epoch 0: the untrained network of the same run's seed, as the baseline.
    from airl.learning.train import TrainConfig

    config = TrainConfig(**json.loads((run / "train_state.json").read_text())["config"])
    for epoch in tqdm([0] + chosen, desc="assumption 1", unit="checkpoint", disable=not progress):
        if epoch == 0:
            from airl.learning.network import PanNet

            torch.manual_seed(config.seed)  # as train() seeds the initial weights
            model = PanNet(load_checkpoint(run / f"epoch-{chosen[0]:03d}").config).eval()  # the run's size
        else:
            model = load_checkpoint(run / f"epoch-{epoch:03d}")
        ex = CostmapExtractor(model, layer=layer, binarize=binarize)
        heat = ex.heatmap(frames["image"])
        cost = ex(frames["image"])
        rows.append({"epoch": epoch, **heatmap_scores(heat, frames["label"]), **costmap_scores(cost, frames["label"])})
        grid.append(heat[np.linspace(0, len(heat) - 1, 4).astype(int)])
    with open(out / "assumption1.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    _plot_scores(rows, out / "assumption1.png")
    # The grid shows at most 7 checkpoints, evenly spread, as the paper's figure does.
    cols = sorted(set(np.linspace(0, len(rows) - 1, min(7, len(rows))).round().astype(int)))
    _plot_grid(frames["image"][np.linspace(0, len(heat) - 1, 4).astype(int)], [grid[c] for c in cols], [rows[c]["epoch"] for c in cols], out / "heatmap_grid.png")
    return rows


def forward_vs_backward(model, data: str | Path, count: int = 32, layer: str = "conv6", repeats: int = 3) -> dict[str, dict[str, float]]:
    """Per-image time (median over frames, single images as in the drive loop) and border
    mass of the forward heatmap and the LRP backward heatmap on the same held-out frames."""
    frames = held_out_frames(data, count)
    ex = CostmapExtractor(model, layer=layer, binarize="positive")
    net = ex.model
    import cv2

    results = {}
    fwd_t, bwd_t, fwd_h, bwd_h = [], [], [], []
    for img, spd in zip(frames["image"], frames["wheel_speeds"]):
        x = torch.from_numpy(img)[None]
        s = torch.from_numpy(spd)[None]
        best_f = best_b = np.inf
        for _ in range(repeats):
            t = time.perf_counter()
            hf = ex.heatmap(img)
            best_f = min(best_f, time.perf_counter() - t)
            t = time.perf_counter()
            hb = backward_heatmap(net, x, s, layer)[0].numpy()
            hb = cv2.resize(hb, (img.shape[1], img.shape[0]), interpolation=cv2.INTER_LINEAR)
            best_b = min(best_b, time.perf_counter() - t)
        fwd_t.append(best_f)
        bwd_t.append(best_b)
        fwd_h.append(hf)
        bwd_h.append(hb)
    for name, times, heats in (("forward", fwd_t, fwd_h), ("backward (LRP)", bwd_t, bwd_h)):
        results[name] = {"ms_per_image": 1e3 * float(np.median(times)), **heatmap_scores(np.stack(heats), frames["label"])}
    return results


def _plot_scores(rows: Sequence[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ep = [r["epoch"] for r in rows]
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    ax[0].plot(ep, [r["border_mass"] for r in rows], "o-", label="heatmap mass on borders")
    ax[0].plot(ep, [r["border_fraction"] for r in rows], "--", label="border share of ground (uniform heatmap)")
    ax[0].set_xlabel("epoch")
    ax[0].set_ylabel("share")
    ax[0].legend(fontsize=8)
    ax[1].plot(ep, [r["iou_border"] for r in rows], "o-", label="IoU costmap / border")
    ax[1].plot(ep, [r["iou_not_drivable"] for r in rows], "s-", label="IoU costmap / not drivable")
    ax[1].set_xlabel("epoch")
    ax[1].legend(fontsize=8)
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle("Assumption 1 on held-out Track A frames (forward heatmap)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _plot_grid(images: np.ndarray, grid: Sequence[np.ndarray], epochs: Sequence[int], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, cols = len(images), len(grid) + 1
    fig, ax = plt.subplots(rows, cols, figsize=(1.6 * cols, 1.35 * rows))
    ax = np.atleast_2d(ax)
    for i in range(rows):
        ax[i, 0].imshow(images[i])
        for j, heats in enumerate(grid):
            ax[i, j + 1].imshow(heats[i], cmap="inferno", vmin=0, vmax=1)
            if i == 0:
                ax[i, j + 1].set_title(f"epoch {epochs[j]}", fontsize=8)
        if i == 0:
            ax[i, 0].set_title("input", fontsize=8)
    for a in ax.flat:
        a.axis("off")
    fig.tight_layout(pad=0.2)
    fig.savefig(path, dpi=120)
    plt.close(fig)
