"""What one MaxEnt IRL step reads (``airl.learning.irl``): the demonstrations in memory, each
frame's expert path and the usable frames split by episode, and the image planner put in the
loop, whose weighted rollouts give the planner's visitation."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import torch
from tqdm import tqdm


# --- the data -----------------------------------------------------------------------------


class Demonstrations:
    """Datasets in memory: images, states, and every frame's expert path (``expert_paths``);
    the usable frames (a whole future) split by episode into training and held out."""

    def __init__(self, roots: Sequence[str], horizon: int, val_episodes: int, progress: bool = True):
        from airl.data.format import DatasetReader
        from airl.data.visitation import expert_paths

        images, states, paths, lengths, train, val = [], [], [], [], [], []
        offset = 0
        for root in tqdm(roots, desc="load data", unit="dataset", disable=not progress or len(roots) < 2):
            reader = DatasetReader(root)
            if len(reader) == 0:
                raise ValueError(f"data {root}: holds no frames")
            episode, step, state = reader.field("episode"), reader.field("step"), reader.field("state")
            p, n = expert_paths(state, episode, step, horizon)
            held = np.unique(episode)[-val_episodes:] if val_episodes > 0 else np.array([], episode.dtype)
            # Episode order (then step): a stream's neighbours are the next frames of one episode.
            order = np.lexsort((step, episode))
            usable = order[n[order] == horizon]
            key = np.stack([episode, step], 1)
            is_val = np.isin(episode[usable], held)
            train.append((usable[~is_val] + offset, key[usable[~is_val]]))
            val.append((usable[is_val] + offset, key[usable[is_val]]))
            images.append(reader.field("image"))
            states.append(state.astype(np.float32))
            paths.append(p)
            lengths.append(n)
            offset += len(reader)
        self.images = torch.from_numpy(np.concatenate(images))
        self.state = np.concatenate(states)
        self.paths, self.lengths = np.concatenate(paths), np.concatenate(lengths)
        # (row, dataset, episode, step): a frame follows another where the dataset and episode
        # match and the step is the next.
        self.train = _rows(train)
        self.val = _rows(val)
        if len(self.train) == 0:
            raise ValueError("no training frames with a whole future: add data or lower val_episodes")


def _rows(parts: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    out = [np.column_stack([rows, np.full(len(rows), d), key]) for d, (rows, key) in enumerate(parts)]
    return np.concatenate(out).astype(np.int64) if out else np.zeros((0, 4), np.int64)


def _follows(rows: np.ndarray, i: int, j: int) -> bool:
    a, b = rows[i], rows[j]
    return bool(a[1] == b[1] and a[2] == b[2] and b[3] == a[3] + 1)


# --- the planner in the loop ----------------------------------------------------------------


class LoopPlanner:
    """The image planner that IRL puts in the loop, the one method ``"irl"`` drives with
    (``settings.planner_settings("irl")``: a fixed temperature, the speed and image cost
    terms alone), with ``planner`` over it: the speed term (``speed.*``) at the frame's v_x and
    ``ImageCost`` (``image.coeff``) on the learned costmap with the learned out-of-view cost.
    Built from ``airl.settings`` as ``airl.control.planner`` builds it, since learning sits
    below control."""

    def __init__(self, camera: Any, footprint: str, seed: int, threads: int, planner: dict, num_samples: int | None):
        import airl
        from airl import settings

        p = settings.planner_settings("irl", {**planner, "image.footprint": footprint == "body"})
        run = {"num_threads": threads} | ({} if num_samples is None else {"num_samples": num_samples})
        self.config = airl.MppiConfig(seed=seed, **{k[5:]: v for k, v in p.items() if k.startswith("mppi.")}, **run)
        integrator = p["model.integrator"] or settings.MODEL_INTEGRATOR.get(p["model.name"])
        model = airl.BicycleModel(p["model.name"], **({} if integrator is None else {"integrator": integrator}))
        self.speed = {k[6:]: v for k, v in p.items() if k.startswith("speed.")}
        self.camera = camera
        self.image_coeff = float(p["image.coeff"])
        self.footprint = _footprint("body" if p["image.footprint"] else "point")
        self.mppi = airl.Mppi(self.config, model, camera=camera, costs=self.costs(1.0, 0.0), keep_rollouts=True)

    @property
    def horizon(self) -> int:
        return self.config.horizon

    def costs(self, speed: float, outside: float) -> list:
        from airl.costs import ImageCost, SpeedCost

        return [SpeedCost(desired_speed=max(float(speed), 0.0), **self.speed), ImageCost(coeff=self.image_coeff, outside_cost=float(outside), **self.footprint)]

    def plan(self, state: np.ndarray, costmap: np.ndarray, outside: float) -> tuple[np.ndarray, float]:
        """One command from ``state`` on ``costmap``: the planner's visitation and out-of-view weight."""
        self.mppi.set_costs(self.costs(state[4], outside))
        self.mppi.command(state, costmap)
        visits, out, _ = self.mppi.visitation(**self.footprint)
        return visits, out


def _footprint(name: str) -> dict:
    from airl.sim.env import body_footprint

    return body_footprint() if name == "body" else {}
