"""A costmap learned from the demonstrations by MaxEnt IRL, with the Rust MPPI in the loop
(``airl train-irl``), after Triest et al. (ICRA 2023, castacks/maxent_irl_maps), in image
space.

Per frame: the model's costmap ``c`` (H, W) and one learned out-of-view cost ``o``; MPPI with
``SpeedCost(desired_speed=the frame's v_x)`` and ``ImageCost(outside_cost=o)``, warm-started
along the episode, plans on it from the frame's state; the expert's next ``horizon`` poses of
the same episode give its visitation ``mu_E`` through the camera, and the planner's weighted
rollouts give ``mu_L`` (``Mppi.visitation``), both at the same points (the car's outline by
default). The MaxEnt gradient of the negative log-likelihood with respect to ``c`` is
``(mu_E - mu_L) / T`` per pixel and ``(out_E - out_L) / T`` for ``o``; it goes back through the
model, with weight decay (Adam's) and a clipped norm, as in Triest's code. The factor
``1 / lambda`` is left out, as there: the planner's temperature is fixed, so it is a constant,
and Adam's step does not depend on the gradient's scale.

A step takes one frame from each of ``streams`` streams. Each epoch the usable frames (the
training episodes' frames with a whole future) in episode order are rotated by a seeded
offset and cut into ``streams`` runs; a stream walks its run frame by frame, so its planner is
warm-started from the previous frame's plan, and starts afresh where its run crosses into
another episode. An epoch is one pass; the planners, the recurrent state and the shuffle
restart each epoch from ``(seed, epoch)``, so a run resumed from its last committed epoch is
the run that was not interrupted.

The models, their checkpoints and the cost's activation: ``airl.learning.irl_model``; the
demonstrations and the planner in the loop: ``airl.learning.irl_loop``.
Losses (``loss``): ``"maxent"``, the method; ``"pu"``, a positive-unlabeled baseline with no
planner in the loop (the pixels of the expert's footprint are free, the rest unlabeled; the
non-negative risk of Kiryo et al. 2017 with the free share ``pu_prior``), which marks free
where the expert's path usually projects.

A run folder holds ``irl_state.json`` (the commit), one ``epoch-NNN`` checkpoint
(``.safetensors`` plus ``.json``) and optimizer file per committed epoch, ``last`` as a copy of
the newest, ``history.json`` and ``loss.png``.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from airl.data.visitation import modified_hausdorff
from airl.learning.checkpoint import _write_atomic, load_optimizer, load_tensors, optimizer_tensors, save_tensors
from airl.learning.irl_loop import Demonstrations, LoopPlanner, _follows, _footprint
from airl.learning.irl_model import MODELS, FeatureHead, IrlModel, build_model, save_irl

LOSSES = ("maxent", "pu")
#: Where the visitations count the car: its outline (``airl.sim.env.body_footprint``, as the
#: crash term with ``crash.footprint``) or its reference point (the CG).
FOOTPRINTS = ("body", "point")


@dataclass
class IrlConfig:
    data: list[str]
    model: str = "head"
    #: The E2E network whose frozen layers the head reads (a bundled name or a checkpoint).
    features: str = "pretrained"
    loss: str = "maxent"
    epochs: int = 4
    #: Frames per step, one from each stream.
    streams: int = 16
    lr: float = 1e-3
    weight_decay: float = 1e-4
    #: The gradient's norm is clipped to this (Triest's 1.0).
    grad_clip: float = 1.0
    #: Triest's costmap regulariser (``reg_coeff``): ``costmap_reg * c`` per pixel added to the
    #: MaxEnt gradient ``(mu_E - mu_L) / T``, i.e. ``costmap_reg / 2`` times the sum of ``c**2``
    #: over a frame's pixels added to the loss. It pulls the cost of pixels neither the expert nor the planner visits
    #: down, so the planner goes there and the MaxEnt gradient prices them; 0 leaves it out.
    costmap_reg: float = 0.0
    footprint: str = "body"
    #: The free share of the image for ``loss="pu"`` (the class prior of the free pixels).
    pu_prior: float = 0.3
    #: Channels of the head's hidden layers (``"head"``) or of ACP's encoder (``"acp"``).
    hidden: int = 16
    acp_width: int = 8
    seed: int = 0
    #: The last episodes of each dataset are held out for the per-epoch validation.
    val_episodes: int = 1
    #: Frames of the held-out episodes planned on per epoch (one stream, in order).
    val_frames: int = 300
    #: Steps per epoch at most (None: a whole pass); for short runs and tests.
    max_steps: int | None = None
    #: MPPI samples of the planner in the loop (None: the image planner's).
    num_samples: int | None = None
    planner: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if isinstance(self.data, (str, os.PathLike)):
            self.data = [str(self.data)]
        self.data = [str(d) for d in self.data]
        if not self.data:
            raise ValueError("data: expected at least one dataset folder")
        for name, choices in (("model", MODELS), ("loss", LOSSES), ("footprint", FOOTPRINTS)):
            if getattr(self, name) not in choices:
                raise ValueError(f"{name}: expected one of {', '.join(choices)}, got {getattr(self, name)!r}")
        for name in ("epochs", "streams", "hidden", "acp_width", "val_frames"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name}: expected an int >= 1, got {v!r}")
        if self.max_steps is not None and (isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) or self.max_steps < 1):
            raise ValueError(f"max_steps: expected an int >= 1 or None, got {self.max_steps!r}")
        if self.num_samples is not None and (isinstance(self.num_samples, bool) or not isinstance(self.num_samples, int) or self.num_samples < 1):
            raise ValueError(f"num_samples: expected an int >= 1 or None, got {self.num_samples!r}")
        for name in ("lr", "grad_clip"):
            if not float(getattr(self, name)) > 0:
                raise ValueError(f"{name}: expected > 0, got {getattr(self, name)}")
        for name in ("weight_decay", "costmap_reg"):
            if not float(getattr(self, name)) >= 0:
                raise ValueError(f"{name}: expected >= 0, got {getattr(self, name)}")
        if self.costmap_reg and self.loss != "maxent":
            raise ValueError(f"costmap_reg: applies to loss='maxent' only, got loss={self.loss!r}")
        if not 0.0 < float(self.pu_prior) < 1.0:
            raise ValueError(f"pu_prior: expected in (0, 1), got {self.pu_prior}")
        if isinstance(self.val_episodes, bool) or not isinstance(self.val_episodes, int) or self.val_episodes < 0:
            raise ValueError(f"val_episodes: expected an int >= 0, got {self.val_episodes!r}")
        if not isinstance(self.planner, dict):
            raise TypeError(f"planner: expected a dict of the image planner's mppi.* and speed.* settings, got {type(self.planner).__name__}")
        bad = sorted(k for k in self.planner if not k.startswith(("mppi.", "speed.", "model.")) or k == "speed.desired_speed")
        if bad:
            raise ValueError(f"planner: {', '.join(bad)} would be ignored; the planner in the loop takes mppi.*, model.* and "
                             "speed.* settings (its desired speed is each frame's v_x, its image term the learned costmap)")


# --- training -------------------------------------------------------------------------------


def _pu_risk(cost: torch.Tensor, free: torch.Tensor, prior: float) -> torch.Tensor:
    """nnPU's risk with the sigmoid loss: ``free`` (the expert's pixels) positive, the rest
    unlabeled; ``cost`` is the model's probability of not free."""
    p = free.float()
    n_p, n_u = p.sum().clamp(min=1.0), (1 - p).sum().clamp(min=1.0)
    pos_as_free = (cost * p).sum() / n_p  # sigmoid loss of calling a free pixel not free
    pos_as_cost = ((1 - cost) * p).sum() / n_p
    unl_as_cost = ((1 - cost) * (1 - p)).sum() / n_u
    return prior * pos_as_free + torch.clamp(unl_as_cost - prior * pos_as_cost, min=0.0)


def train_irl(config: IrlConfig, out: str | os.PathLike, progress: bool = True, threads: int | None = None) -> dict:
    """Trains (or resumes) into the run folder ``out``; returns the history and paths."""
    from airl import Camera
    from airl.data.visitation import visits_of

    out = Path(out)
    state_json = out / "irl_state.json"
    if out.exists() and any(out.iterdir()) and not state_json.exists():
        raise FileExistsError(f"{out}: exists with other content and holds no airl IRL run; choose a new folder")
    if threads:
        torch.set_num_threads(threads)
    threads = threads or torch.get_num_threads()
    camera = Camera()
    probe = LoopPlanner(camera, config.footprint, config.seed, threads, config.planner, config.num_samples)  # checks the settings
    horizon = probe.horizon
    demos = Demonstrations(config.data, horizon, config.val_episodes, progress)
    if tuple(demos.images.shape[1:3]) != (camera.height, camera.width):
        raise ValueError(f"data: images of {tuple(demos.images.shape[1:3])}, the camera's are {(camera.height, camera.width)}")
    torch.manual_seed(config.seed)
    model = build_model(config)
    params = [p for p in model.parameters() if p.requires_grad]
    opt = torch.optim.Adam(params, lr=config.lr, weight_decay=config.weight_decay)
    now = json.loads(json.dumps(asdict(config)))
    if state_json.exists():
        state = json.loads(state_json.read_text())
        # A setting added since the run was made reads as its default there.
        was = {**json.loads(json.dumps(asdict(IrlConfig(data=config.data)))), **state["config"]}
        diff = {k: (was.get(k), v) for k, v in now.items() if was.get(k) != v and k != "epochs"}
        if diff:
            raise ValueError(f"{out}: holds an IRL run with other settings {diff} (was, now); use a new folder")
        if state["epoch"] > 0:
            model.load_state_dict(load_tensors(out / state["weights"]), strict=False)  # the frozen features are the built model's
            load_optimizer(opt, load_tensors(out / state["optimizer"]))
    else:
        out.mkdir(parents=True, exist_ok=True)
        state = {"config": now, "epoch": 0, "history": []}
        _write_atomic(state_json, json.dumps(state, indent=1).encode())
    history = state["history"][: state["epoch"]]
    fp = _footprint(config.footprint)
    rows = demos.train
    b = config.streams
    steps = len(rows) // b
    if steps < 1:
        raise ValueError(f"streams: {b} streams need at least {b} training frames, the data have {len(rows)}")
    steps = min(steps, config.max_steps or steps)

    for epoch in range(state["epoch"], config.epochs):
        gen = torch.Generator().manual_seed(config.seed * 100_003 + epoch)
        torch.manual_seed(config.seed * 100_003 + epoch)
        shift = int(torch.randint(len(rows), (1,), generator=gen))
        order = np.roll(np.arange(len(rows)), -shift)
        runs = [order[k * (len(rows) // b) : (k + 1) * (len(rows) // b)] for k in range(b)]
        planners = [LoopPlanner(camera, config.footprint, config.seed * 100_003 + epoch * 1009 + k, threads, config.planner, config.num_samples)
                    for k in range(b)] if config.loss == "maxent" else []
        recurrent: list[Any] = [None] * b
        model.train()
        t0 = time.perf_counter()
        sums = {"loss": 0.0, "plan_distance": 0.0, "expert_cost": 0.0, "learner_cost": 0.0, "outside": 0.0}
        bar = tqdm(range(steps), desc=f"irl epoch {epoch + 1}/{config.epochs}", unit="step", disable=not progress, leave=False)
        for s in bar:
            idx = [runs[k][s] for k in range(b)]
            fresh = [s == 0 or not _follows(rows, runs[k][s - 1], runs[k][s]) for k in range(b)]
            frame = rows[idx, 0]
            costs, new_state = _step_costs(model, demos.images[frame], recurrent, fresh)
            recurrent = new_state
            e_maps, e_out = visits_of(camera, demos.paths, demos.lengths, demos.state[:, 3], frame, **fp)
            if config.loss == "maxent":
                outside = model.outside()
                cm = costs.detach().numpy()
                l_maps, l_out = [], []
                for k in range(b):
                    if fresh[k]:
                        planners[k].mppi.reset()
                    v, o = planners[k].plan(demos.state[frame[k]], np.ascontiguousarray(cm[k]), float(outside.detach()))
                    l_maps.append(v)
                    l_out.append(o)
                    sums["plan_distance"] += modified_hausdorff(planners[k].mppi.nominal_trajectory, demos.paths[frame[k]])
                g = torch.from_numpy((e_maps - np.stack(l_maps)) / horizon)
                g_out = torch.from_numpy((e_out - np.asarray(l_out, np.float32)) / horizon)
                # The surrogate whose gradient is the MaxEnt one: the expert's cost minus the
                # planner's expected cost, per step of the horizon, mean over the frames.
                loss = ((costs * g).sum((1, 2)) + outside * g_out).mean()
                reg = (0.5 * config.costmap_reg * (costs * costs).sum((1, 2))).mean() if config.costmap_reg else None
                with torch.no_grad():
                    sums["expert_cost"] += float(((costs * torch.from_numpy(e_maps)).sum((1, 2)) + outside * torch.from_numpy(e_out)).mean()) / horizon
                    sums["learner_cost"] += float(((costs * torch.from_numpy(np.stack(l_maps))).sum((1, 2)) + outside * torch.from_numpy(np.asarray(l_out, np.float32))).mean()) / horizon
            else:
                loss = _pu_risk(costs, torch.from_numpy(e_maps > 0), config.pu_prior)
                reg = None
            opt.zero_grad(set_to_none=True)
            (loss if reg is None else loss + reg).backward()
            torch.nn.utils.clip_grad_norm_(params, config.grad_clip)
            opt.step()
            sums["loss"] += float(loss.detach())
            sums["outside"] += float(model.outside().detach())
            if s % 20 == 0:
                bar.set_postfix(loss=f"{sums['loss'] / (s + 1):.4f}")
        bar.close()
        rec = {"epoch": epoch + 1, "steps": steps, "frames": steps * b, "seconds": time.perf_counter() - t0}
        rec.update({f"train_{k}": v / (steps * (b if k == "plan_distance" else 1)) for k, v in sums.items()
                    if config.loss == "maxent" or k in ("loss", "outside")})
        rec.update(validate(model, demos, camera, config, threads))
        history.append(rec)
        weights, optimizer = f"epoch-{epoch + 1:03d}", f"optimizer-{epoch + 1:03d}.safetensors"
        save_irl(out / weights, model, config, {"epoch": epoch + 1, "data": config.data, "seed": config.seed, **rec})
        save_tensors(out / optimizer, optimizer_tensors(opt))
        state.update({"config": now, "epoch": epoch + 1, "history": history, "weights": f"{weights}.safetensors", "optimizer": optimizer})
        _write_atomic(state_json, json.dumps(state, indent=1).encode())
        _copies(out, state)
        if progress:
            print(f"irl epoch {epoch + 1}/{config.epochs}: loss {rec['train_loss']:.4f}, validation plan distance "
                  f"{rec['val_plan_distance']:.3f} m ({rec['seconds']:.0f} s)", flush=True)
    if history:
        _plot(history, out / "loss.png")
    return {"history": history, "last": str(out / "last"), "out": str(out)}


def _step_costs(model: IrlModel, images: torch.Tensor, recurrent: list, fresh: list[bool]) -> tuple[torch.Tensor, list]:
    """The costmaps of one frame per stream; a recurrent model's state goes on along a stream
    (detached: no gradient through time) and starts afresh with it."""
    if isinstance(model.core, FeatureHead):
        return model(images)[0], recurrent
    states = [None if f or r is None else r for f, r in zip(fresh, recurrent)]
    if all(s is None for s in states):
        joined = None
    else:
        zero = next(s for s in states if s is not None)
        joined = tuple(torch.cat([(s[i] if s is not None else torch.zeros_like(zero[i][:1])) for s in states]) for i in range(2))
    costs, (h, c) = model(images, joined)
    return costs, [(h[k : k + 1].detach(), c[k : k + 1].detach()) for k in range(len(fresh))]


@torch.no_grad()
def validate(model: IrlModel, demos: Demonstrations, camera: Any, config: IrlConfig, threads: int) -> dict[str, float]:
    """On the held-out frames (one stream, in order, ``val_frames`` at most): the planner's
    plan-to-expert distance (modified Hausdorff, metres) and the MaxEnt gap (expert cost minus
    the planner's expected cost, per step)."""
    from airl.data.visitation import visits_of

    rows = demos.val[: config.val_frames]
    if len(rows) == 0:
        return {"val_plan_distance": float("nan"), "val_gap": float("nan")}
    model.eval()
    planner = LoopPlanner(camera, config.footprint, config.seed, threads, config.planner, config.num_samples)
    fp = _footprint(config.footprint)
    dist, gap, state = [], [], [None]
    for i in range(len(rows)):
        fresh = i == 0 or not _follows(rows, i - 1, i)
        if fresh:
            planner.mppi.reset()
        frame = rows[i : i + 1, 0]
        cost, state = _step_costs(model, demos.images[frame], state, [fresh])
        cm = np.ascontiguousarray(cost[0].numpy())
        outside = float(model.outside())
        v, o = planner.plan(demos.state[frame[0]], cm, outside)
        e, eo = visits_of(camera, demos.paths, demos.lengths, demos.state[:, 3], frame, **fp)
        dist.append(modified_hausdorff(planner.mppi.nominal_trajectory, demos.paths[frame[0]]))
        gap.append((float((cm * e[0]).sum() + outside * eo[0]) - float((cm * v).sum() + outside * o)) / planner.horizon)
    model.train()
    return {"val_plan_distance": float(np.mean(dist)), "val_gap": float(np.mean(gap))}


def _copies(out: Path, state: dict) -> None:
    """``last`` as a copy of the committed epoch; older epochs' optimizer files go."""
    stem = out / state["weights"][: -len(".safetensors")]
    for suffix in (".safetensors", ".json"):
        _write_atomic((out / "last").with_suffix(suffix), stem.with_suffix(suffix).read_bytes())
    _write_atomic(out / "history.json", json.dumps(state["history"], indent=1).encode())
    for old in out.glob("optimizer-*.safetensors"):
        if old.name != state["optimizer"]:
            old.unlink(missing_ok=True)


def _plot(history: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
    ep = [h["epoch"] for h in history]
    axes[0].plot(ep, [h["train_loss"] for h in history], marker="o")
    axes[0].set_ylabel("training loss")
    axes[1].plot(ep, [h["val_plan_distance"] for h in history], marker="o", label="held out")
    if "train_plan_distance" in history[0]:
        axes[1].plot(ep, [h["train_plan_distance"] for h in history], marker="o", label="training")
    axes[1].set_ylabel("plan-to-expert distance (m)")
    axes[1].legend()
    for ax in axes:
        ax.set_xlabel("epoch")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
