"""What an IRL costmap (``airl train-irl``) reads, offline, on frames along the expert's path:

- per track, near field (``costmap_score.NEAR``): the AUROC of the cost against the true
  costmap (1: every cost pixel above every free one; 0.5: no better than chance), the mean
  cost on the lane's drivable pixels and on the true cost, and the plan-to-expert distance
  (modified Hausdorff, m) of the planner in the training loop, warm-started frame by frame;
- the positional prior: the costmap of a blank grey image and of the frames' pixels shuffled,
  as the correlation of their cost with the mean expert visitation (a free wedge where the
  expert usually drives is a strong negative one);
- the training record: epochs, minutes, the held-out plan distance per epoch.

    python research/irl_look.py RUN --tracks A B C D E random:7 --frames 60 \
        --markdown docs/results/irl_look.md --png docs/results/figures/irl_look.png
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from _records import _report, command_table


def auroc(score: np.ndarray, label: np.ndarray) -> float:
    """The probability that a random positive pixel scores above a random negative one, by
    ranks (ties in the order they come: float costs seldom tie)."""
    score, label = np.asarray(score, np.float64).ravel(), np.asarray(label, bool).ravel()
    n_pos, n_neg = int(label.sum()), int((~label).sum())
    if not (n_pos and n_neg):
        return float("nan")
    ranks = np.empty(len(score))
    ranks[np.argsort(score, kind="stable")] = np.arange(1, len(score) + 1)
    return float((ranks[label].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))


def track_frames(track: str, frames: int, every: int, horizon: int) -> list[dict]:
    """Consecutive 50 Hz frames along the expert's path (each ``every``-th scored), enough that
    the scored ones have a whole future."""
    from airl.evaluation.costmap_score import expert_frames

    return expert_frames(track, frames * every + horizon + 1, every=1)


def look(run: str, tracks: list[str], frames: int, every: int = 5, checkpoint: str = "last") -> tuple[list[dict], dict, dict]:
    """``checkpoint``: the run's ``last`` or one of its epochs (``epoch-001``)."""
    import torch

    from airl import Camera
    from airl.data.visitation import expert_paths, visits_of
    from airl.evaluation.costmap_score import lane, near_field
    from airl.learning.irl import IrlConfig, LoopPlanner, modified_hausdorff
    from airl.learning.irl_model import load_irl
    from airl.sim.labels import DRIVABLE, true_costmap

    model = load_irl(Path(run) / checkpoint)
    config = IrlConfig(**json.loads((Path(run) / "irl_state.json").read_text())["config"])
    camera = Camera()
    near, lane_px = near_field(camera), lane(camera)
    rows, shown, mean_visits = [], {}, []
    for track in tracks:
        planner = LoopPlanner(camera, config.footprint, 0, 2, config.planner, config.num_samples)
        seq = track_frames(track, frames, every, planner.horizon)
        state = np.stack([f["info"]["state"] for f in seq]).astype(np.float32)
        paths, lengths = expert_paths(state, np.zeros(len(seq), np.int64), np.arange(len(seq)), planner.horizon)
        costs, labels, dist, recurrent = [], [], [], None
        with torch.no_grad():
            for i, f in enumerate(seq):
                cost, recurrent = model(torch.from_numpy(np.ascontiguousarray(f["obs"]["image"]))[None], recurrent)
                cm = np.ascontiguousarray(cost[0].numpy())
                planner.plan(state[i], cm, float(model.outside()))
                if i % every == 0 and lengths[i] == planner.horizon and len(costs) < frames:
                    dist.append(modified_hausdorff(planner.mppi.nominal_trajectory, paths[i]))
                    costs.append(cm)
                    labels.append(f["labels"])
                    mean_visits.append(visits_of(camera, paths, lengths, state[:, 3], [i], **planner.footprint)[0][0])
        c, lab = np.stack(costs), np.stack(labels)
        truth = np.stack([true_costmap(x) for x in lab])
        m = np.broadcast_to(near, c.shape)
        lane_free = np.broadcast_to(lane_px, c.shape) & (lab == DRIVABLE)
        rows.append({"track": track, "frames": len(costs), "auroc": auroc(c[m], truth[m]),
                     "lane_cost": float(c[lane_free].mean()), "true_cost": float(c[m & truth].mean()),
                     "free_cost": float(c[m & ~truth].mean()), "plan_distance": float(np.mean(dist))})
        shown[track] = (seq[0]["obs"]["image"], costs[0], seq[len(seq) // 2]["obs"]["image"], costs[len(costs) // 2])
    prior = np.mean(mean_visits, 0)
    rng = np.random.default_rng(0)
    image = shown[tracks[0]][0]
    probes = {"blank grey": np.full_like(image, 128), "shuffled pixels": rng.permutation(image.reshape(-1, 3)).reshape(image.shape)}
    blank = {}
    with torch.no_grad():
        for name, img in probes.items():
            cm = model(torch.from_numpy(np.ascontiguousarray(img))[None])[0][0].numpy()
            blank[name] = {"map": cm, "corr": float(np.corrcoef(cm[near].ravel(), prior[near].ravel())[0, 1]),
                           "spread": float(cm[near].std() / max(cm[near].mean(), 1e-9))}
    return rows, shown, blank


def markdown(run: str, rows: list[dict], blank: dict) -> list[str]:
    state = json.loads((Path(run) / "irl_state.json").read_text())
    cfg, hist = state["config"], state["history"]
    lines = [
        f"On {_report.cpu()}; the run: "
        f"model `{cfg['model']}` ({cfg.get('features')}), loss `{cfg['loss']}`, footprint `{cfg['footprint']}`, data "
        f"{', '.join(Path(d).name for d in cfg['data'])}, {state['epoch']} epochs of {hist[-1]['steps']} steps x {cfg['streams']} frames, "
        f"{sum(h['seconds'] for h in hist) / 60:.1f} min of training.",
        "",
        "Near field, frames along the expert's path (every 5th step at 50 Hz):",
        "",
        "| track | frames | AUROC | cost on the lane | on true cost | on free | plan-to-expert (m) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    lines += [f"| {r['track']} | {r['frames']} | {r['auroc']:.3f} | {r['lane_cost']:.3f} | {r['true_cost']:.3f} | {r['free_cost']:.3f} "
              f"| {r['plan_distance']:.3f} |" for r in rows]
    lines += ["", "The positional prior: the costmap of images with no look, near field (correlation with the mean expert "
              "visitation: strongly negative is a free wedge where the expert usually drives; spread: std / mean):", "",
              "| probe | correlation | spread |", "| --- | --- | --- |"]
    lines += [f"| {k} | {v['corr']:.3f} | {v['spread']:.3f} |" for k, v in blank.items()]
    lines += ["", "Training, per epoch:", "", "| epoch | loss | training plan distance (m) | held-out plan distance (m) | out-of-view cost | minutes |",
              "| --- | --- | --- | --- | --- | --- |"]
    lines += [f"| {h['epoch']} | {h['train_loss']:.5f} | {h.get('train_plan_distance', float('nan')):.3f} | {h['val_plan_distance']:.3f} "
              f"| {h['train_outside']:.3f} | {h['seconds'] / 60:.1f} |" for h in hist]
    return lines


def figure(shown: dict, blank: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = len(shown) + 1
    fig, axes = plt.subplots(4, cols, figsize=(2.2 * cols, 7))
    axes = np.asarray(axes).reshape(4, cols)
    vmax = max(float(np.percentile(np.concatenate([v[1].ravel() for v in shown.values()]), 99)), 1e-6)
    for j, (track, (im0, c0, im1, c1)) in enumerate(shown.items()):
        for i, x in enumerate((im0, c0, im1, c1)):
            axes[i, j].imshow(x, vmin=0, vmax=vmax) if x.ndim == 2 else axes[i, j].imshow(x)
        axes[0, j].set_title(track, fontsize=9)
    for i, (name, v) in enumerate(blank.items()):
        axes[2 * i + 1, -1].imshow(v["map"], vmin=0, vmax=vmax)
        axes[2 * i, -1].set_title(name, fontsize=8)
        axes[2 * i, -1].axis("off")
    for ax in axes.ravel():
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="an airl train-irl run folder")
    ap.add_argument("--tracks", nargs="+", default=["A", "B", "C", "D", "E", "random:7"])
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--markdown")
    ap.add_argument("--png")
    args = ap.parse_args()
    rows, shown, blank = look(args.run, args.tracks, args.frames)
    command_table("irl_look.py", sys.argv[1:], markdown(args.run, rows, blank), args.markdown)
    if args.png:
        figure(shown, blank, Path(args.png))


if __name__ == "__main__":
    main()
