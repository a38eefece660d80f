"""Imitation training of the E2E network (``airl train``): L1 loss, Adam 1e-3, batch 64,
as in Pan's code; optional DAgger rounds through the simulator's learner hook.

A run folder holds one checkpoint per epoch (``epoch-NNN``), ``last`` and ``best`` (lowest
validation loss), ``history.json`` and ``loss.png``. ``train_state`` (optimizer moments and
the epoch reached) is replaced atomically after every epoch, so an interrupted run resumes
from the last finished epoch. Each epoch's shuffle and dropout are seeded from
``(seed, epoch)``, so a resumed run is the run that was not interrupted.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import torch
from tqdm import tqdm

from airl import IMAGE_HEIGHT, IMAGE_WIDTH
from airl.data.format import MAX_SPEED_INPUTS, DatasetReader
from airl.learning.checkpoint import (
    _write_atomic,
    load_checkpoint,
    load_optimizer,
    load_tensors,
    optimizer_tensors,
    read_meta,
    save_checkpoint,
    save_tensors,
)
from airl.learning.augment import Augment, batch_generator
from airl.learning.network import NetConfig, NetworkDriver, PanNet


#: ``TrainConfig.weight_init``'s choices.
WEIGHT_INITS = ("torch", "glorot")
#: Where DAgger rounds drive (``TrainConfig.dagger_looks``).
DAGGER_LOOKS = ("own", "across")


def glorot_(model: torch.nn.Module) -> torch.nn.Module:
    """Keras's default initialisation, in place: Glorot-uniform weights, zero biases."""
    for m in model.modules():
        if isinstance(m, (torch.nn.Conv2d, torch.nn.Linear)):
            torch.nn.init.xavier_uniform_(m.weight)
            torch.nn.init.zeros_(m.bias)
    return model


@dataclass
class TrainConfig:
    data: list[str]
    preset: str = "cpu"
    width: float | None = None
    epochs: int = 20
    batch_size: int = 64
    lr: float = 1e-3
    seed: int = 0
    #: The last episodes of each ``data`` dataset are held out for validation (DAgger rounds all train).
    val_episodes: int = 1
    #: DAgger: rounds after the first ``epochs``, each collecting ``dagger_frames`` frames
    #: with the learner driving a (1 - mixing) share of steps, then ``dagger_epochs`` epochs
    #: on all data. Pan: 5 rounds of 20 epochs after 30, mixing 0.6.
    dagger_rounds: int = 0
    dagger_epochs: int = 20
    dagger_frames: int = 5000
    dagger_tracks: list[str] = field(default_factory=lambda: ["A"])
    #: Where the rounds drive: ``"own"``, ``dagger_tracks`` each in its own look; ``"across"``,
    #: each episode in a look of the training split (``airl collect --looks across``;
    #: ``dagger_tracks`` is then not read), for a network trained across looks.
    dagger_looks: str = "own"
    #: The rounds' episode length (s); None: ``collect``'s own. Short episodes meet more looks.
    dagger_episode_seconds: float | None = None
    mixing: float = 0.6
    #: The network's input (height, width); None takes the data's (checked before training).
    image_size: tuple[int, int] | None = None
    #: Photometric augmentation of the training batches (``airl.learning.augment.Augment``'s
    #: fields to change; ``{}`` is its defaults); None trains on the images as they are.
    augment: dict | None = None
    #: The weights the run starts from (a checkpoint path or a bundled network's name, e.g.
    #: to continue a trained net with augmentation); None starts from the seed's random ones.
    init: str | None = None
    #: The random initial weights: ``"torch"`` (PyTorch's defaults: what trained the first
    #: bundled net) or ``"glorot"`` (Glorot-uniform weights and zero biases: Keras's defaults,
    #: so Pan's code's). With torch's, the deep convs start mostly dead (negative biases over
    #: shrinking activations) and photometric augmentation killed conv6 entirely.
    weight_init: str = "torch"

    def __post_init__(self) -> None:
        if self.image_size is not None:
            self.image_size = tuple(int(v) for v in self.image_size)  # JSON gives a list back
        for name in ("epochs", "batch_size", "dagger_epochs", "dagger_frames"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name}: expected >= 1, got {getattr(self, name)}")
        if not self.lr > 0:
            raise ValueError(f"lr: expected > 0, got {self.lr}")
        if self.val_episodes < 0 or self.dagger_rounds < 0:
            raise ValueError("val_episodes and dagger_rounds must be >= 0")
        if self.dagger_looks not in DAGGER_LOOKS:
            raise ValueError(f"dagger_looks: expected one of {', '.join(DAGGER_LOOKS)}, got {self.dagger_looks!r}")
        if self.dagger_episode_seconds is not None and not self.dagger_episode_seconds > 0:
            raise ValueError(f"dagger_episode_seconds: expected > 0 or None, got {self.dagger_episode_seconds}")
        if not 0.0 <= self.mixing <= 1.0:
            raise ValueError(f"mixing: expected the expert's share in [0, 1], got {self.mixing}")
        if not self.data:
            raise ValueError("data: expected at least one dataset folder")
        if self.weight_init not in WEIGHT_INITS:
            raise ValueError(f"weight_init: expected one of {', '.join(WEIGHT_INITS)}, got {self.weight_init!r}")
        if self.augment is not None:
            self.augment = Augment.from_dict(self.augment).to_dict()  # checked, and whole in the record

    def net_config(self, image_size: tuple[int, int] | None = None, speed_inputs: int = 4) -> NetConfig:
        """The network's config: the preset or width, at ``image_size`` (default this
        config's, else the camera's) with ``speed_inputs`` speeds in."""
        net = NetConfig(width=self.width) if self.width is not None else NetConfig.preset(self.preset)
        net = replace(net, speed_inputs=speed_inputs)
        size = image_size or self.image_size
        return replace(net, height=size[0], image_width=size[1]) if size else net

    def total_epochs(self) -> int:
        return self.epochs + self.dagger_rounds * self.dagger_epochs


def data_shapes(roots: Sequence[str | os.PathLike]) -> tuple[tuple[int, int], int]:
    """The image (height, width) and the speed input's width of every dataset in ``roots``;
    a ValueError if one is empty or they differ."""
    shapes = {}
    for root in roots:
        reader = DatasetReader(root)
        if len(reader) == 0:
            raise ValueError(f"data {root}: holds no frames")
        frame = reader[0]
        shape, speeds = tuple(frame["image"].shape), tuple(frame["wheel_speeds"].shape)
        if len(shape) != 3 or shape[2] != 3:
            raise ValueError(f"data {root}: images of shape {shape}, expected (height, width, 3)")
        if len(speeds) != 1 or not 1 <= speeds[0] <= MAX_SPEED_INPUTS:
            raise ValueError(f"data {root}: speed inputs of shape {speeds}, expected (k,) with 1 <= k <= {MAX_SPEED_INPUTS}")
        shapes[str(root)] = (shape[:2], speeds[0])
    if len({s for s, _ in shapes.values()}) > 1:
        raise ValueError(f"data: datasets of different image sizes { {r: s for r, (s, _) in shapes.items()} }; train on one size")
    if len({k for _, k in shapes.values()}) > 1:
        raise ValueError(f"data: datasets of different speed-input widths { {r: k for r, (_, k) in shapes.items()} }; train on one width")
    return next(iter(shapes.values()))


class Frames:
    """Datasets loaded into memory as tensors, split by episode into train and validation.
    ``train_only`` datasets (DAgger's rounds) hold nothing out: a round is often one episode,
    which would otherwise go to validation whole, and the validation set stays the same
    across rounds, so that the best epoch is chosen on one set."""

    def __init__(self, roots: Sequence[str | os.PathLike], val_episodes: int, progress: bool = True,
                 train_only: Sequence[str | os.PathLike] = ()):
        parts: dict[str, list[np.ndarray]] = {k: [] for k in ("image", "wheel_speeds", "expert", "val")}
        every = [(r, val_episodes) for r in roots] + [(r, 0) for r in train_only]
        for root, held_out in tqdm(every, desc="load data", unit="dataset", disable=not progress or len(every) < 2):
            reader = DatasetReader(root)
            episode = reader.field("episode")
            held = np.unique(episode)[-held_out:] if held_out > 0 else np.array([], episode.dtype)
            for k in ("image", "wheel_speeds", "expert"):
                parts[k].append(reader.field(k))
            parts["val"].append(np.isin(episode, held))
        if not parts["image"] or sum(len(a) for a in parts["image"]) == 0:
            raise ValueError(f"no frames in {list(roots)}")
        self.images = torch.from_numpy(np.concatenate(parts["image"]))  # N, H, W, 3 uint8
        self.speeds = torch.from_numpy(np.concatenate(parts["wheel_speeds"]))
        self.labels = torch.from_numpy(np.concatenate(parts["expert"]))
        val = np.concatenate(parts["val"])
        self.train_idx = torch.from_numpy(np.flatnonzero(~val))
        self.val_idx = torch.from_numpy(np.flatnonzero(val))
        if len(self.train_idx) == 0:
            raise ValueError("every frame is held out for validation: lower val_episodes or add data")


def fit_epoch(opt: torch.optim.Optimizer, loss_of: Callable[[int], torch.Tensor], steps: int, desc: str,
              progress: bool = True) -> list[float]:
    """One epoch of ``steps`` optimiser steps on the losses ``loss_of(step)``, with a tqdm bar
    of the running loss; returns the per-step losses."""
    losses: list[float] = []
    bar = tqdm(range(steps), desc=desc, unit="batch", disable=not progress, leave=False)
    for s in bar:
        loss = loss_of(s)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
        if s % 10 == 0:
            bar.set_postfix(loss=f"{np.mean(losses[-50:]):.4f}")
    bar.close()
    return losses


def evaluate(model: PanNet, frames: Frames, idx: torch.Tensor, batch: int = 256) -> float:
    """Mean L1 loss over the frames ``idx``, in eval mode."""
    if len(idx) == 0:
        return float("nan")
    model.eval()
    total = 0.0
    with torch.inference_mode():
        for i in range(0, len(idx), batch):
            b = idx[i : i + batch]
            pred = model(frames.images[b], frames.speeds[b])
            total += float((pred - frames.labels[b]).abs().mean(dim=1).sum())
    return total / len(idx)


def _plot_history(history: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    ep = [h["epoch"] for h in history]
    ax.plot(ep, [h["train_loss"] for h in history], label="train")
    ax.plot(ep, [h["val_loss"] for h in history], label="validation")
    ax.set_xlabel("epoch")
    ax.set_ylabel("L1 loss")
    ax.set_yscale("log")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _conveniences(out: Path, model: PanNet, state: dict) -> None:
    """What follows a commit and is rebuilt from it: ``last`` and ``best`` as copies of the
    named epochs, the history, and no optimizer state but the committed one."""
    save_checkpoint(out / "last", model, read_meta(out / state["weights"]).get("info", {}))
    if state.get("best_weights"):
        best = out / state["best_weights"]
        save_checkpoint(out / "best", load_checkpoint(best), read_meta(best).get("info", {}))
    _write_atomic(out / "history.json", json.dumps(state["history"], indent=1).encode())
    for old in out.glob("optimizer*.safetensors"):
        if old.name != state["optimizer"]:
            old.unlink(missing_ok=True)


def train(config: TrainConfig, out: str | os.PathLike, progress: bool = True, threads: int | None = None) -> dict:
    """Trains (or resumes) into the run folder ``out``; returns the history and paths."""
    out = Path(out)
    state_json = out / "train_state.json"
    if out.exists() and any(out.iterdir()) and not state_json.exists():
        raise FileExistsError(f"{out}: exists with other content and holds no airl training run; choose a new folder")
    # The network's input shapes come from the data, checked before anything is written, so a
    # refusal leaves no run folder behind.
    size, speed_inputs = data_shapes(config.data)
    if config.image_size is not None and tuple(config.image_size) != size:
        raise ValueError(f"image_size: {tuple(config.image_size)} (height, width), but the data's images are {size}")
    if config.dagger_rounds and (size, speed_inputs) != ((IMAGE_HEIGHT, IMAGE_WIDTH), 4):
        raise ValueError(f"dagger_rounds: DAgger collects in this project's simulator (160x128 images, 4 wheel speeds), "
                         f"but the data are {size[1]}x{size[0]} with {speed_inputs} speed inputs; train without DAgger")
    net_config = config.net_config(size, speed_inputs)
    start = None
    if config.init is not None:  # checked before the folder is made
        from airl.learning.pretrained import load_model

        start = load_model(str(config.init))
        if start.config != net_config:
            raise ValueError(f"init {config.init}: a network of another shape {start.config} (this run's is {net_config})")
    out.mkdir(parents=True, exist_ok=True)
    if threads:
        torch.set_num_threads(threads)
    start_epoch, history, best = 0, [], math.inf
    torch.manual_seed(config.seed)  # the initial weights
    model = PanNet(net_config)
    if config.weight_init == "glorot":
        glorot_(model)
    if start is not None:
        model.load_state_dict(start.state_dict())
    opt = torch.optim.Adam(model.parameters(), lr=config.lr)
    if state_json.exists():
        state = json.loads(state_json.read_text())
        # Without DAgger, more epochs extend a finished run; DAgger rounds may follow a run
        # whose pre-training is done and that has none yet (its data is the expert's alone);
        # anything else must match.
        extendable = {"epochs"} if config.dagger_rounds == 0 else set()
        if state["epoch"] == state["config"].get("epochs") and not state["config"].get("dagger_rounds"):
            extendable |= {"dagger_rounds", "dagger_epochs", "dagger_frames", "dagger_tracks", "dagger_looks",
                           "dagger_episode_seconds", "mixing"}
        now = json.loads(json.dumps(asdict(config)))  # as the state holds it (tuples are lists)
        for name in ("dagger_looks", "dagger_episode_seconds"):  # a run recorded before they were settings holds their defaults
            state["config"].setdefault(name, TrainConfig.__dataclass_fields__[name].default)
        if state["config"].get("augment") is not None:  # a run recorded before a setting was added holds its default
            state["config"]["augment"] = Augment.from_dict(state["config"]["augment"]).to_dict()
        diff = {k: (state["config"].get(k), v) for k, v in now.items() if state["config"].get(k) != v and k not in extendable}
        if diff:
            raise ValueError(f"{out}: holds a run with other settings {diff} (was, now); use a new folder")
        start_epoch, history, best = state["epoch"], state["history"], state["best"]
        if start_epoch > 0:
            # The files the last commit named: a kill after it left them whole, and a kill
            # before it left the previous commit's, never a mix.
            weights = state.get("weights", "last")
            model = load_checkpoint(out / weights)
            opt = torch.optim.Adam(model.parameters(), lr=config.lr)
            load_optimizer(opt, load_tensors(out / state.get("optimizer", "optimizer.safetensors")))
            _conveniences(out, model, state)
    else:
        state = {"config": asdict(config), "epoch": 0, "history": [], "best": best}
        _write_atomic(state_json, json.dumps(state, indent=1).encode())
    history = history[: start_epoch]
    total = config.total_epochs()
    augment = Augment.from_dict(config.augment) if config.augment is not None else None
    frames = None
    data_at = None
    for epoch in range(start_epoch, total):
        # DAgger: before each round's first epoch, its dataset (collect resumes if cut).
        rounds_done = 0 if epoch < config.epochs else 1 + (epoch - config.epochs) // config.dagger_epochs
        rounds = [str(out / f"dagger-{r}") for r in range(rounds_done)]
        roots = list(config.data) + rounds
        if rounds_done and epoch >= config.epochs and (epoch - config.epochs) % config.dagger_epochs == 0:
            from airl.data.collect import collect

            r = rounds_done - 1
            across = config.dagger_looks == "across"
            length = {} if config.dagger_episode_seconds is None else {"episode_seconds": config.dagger_episode_seconds}
            collect(str(out / f"dagger-{r}"), tracks=None if across else config.dagger_tracks, frames=config.dagger_frames,
                    seed=config.seed * 1000 + r, learner=NetworkDriver(model), learner_share=1.0 - config.mixing, progress=progress,
                    looks="across" if across else None, **length)
        if data_at != roots:
            frames, data_at = Frames(config.data, config.val_episodes, progress, train_only=rounds), roots
        assert frames is not None
        gen = torch.Generator().manual_seed(config.seed * 100_003 + epoch)
        torch.manual_seed(config.seed * 100_003 + epoch)
        perm = frames.train_idx[torch.randperm(len(frames.train_idx), generator=gen)]
        model.train()
        t0 = time.perf_counter()

        def l1(s: int, perm: torch.Tensor = perm, frames: Frames = frames, epoch: int = epoch) -> torch.Tensor:
            b = perm[s * config.batch_size : (s + 1) * config.batch_size]
            images = frames.images[b]
            if augment is not None:  # training batches only: validation and DAgger's learner see the images as they are
                images = augment(images, batch_generator(config.seed, epoch, s))
            return (model(images, frames.speeds[b]) - frames.labels[b]).abs().mean()

        losses = fit_epoch(opt, l1, math.ceil(len(perm) / config.batch_size), f"epoch {epoch + 1}/{total}", progress)
        val = evaluate(model, frames, frames.val_idx)
        rec = {"epoch": epoch + 1, "train_loss": float(np.mean(losses)), "val_loss": val, "seconds": time.perf_counter() - t0, "frames": len(frames.images),
               "train_frames": len(frames.train_idx)}
        history.append(rec)
        info = {"epoch": epoch + 1, "train_loss": rec["train_loss"], "val_loss": val, "data": roots, "seed": config.seed,
                "augment": config.augment}
        # The epoch's own files first, then one atomic record naming them: the commit.
        weights, optimizer = f"epoch-{epoch + 1:03d}", f"optimizer-{epoch + 1:03d}.safetensors"
        save_checkpoint(out / weights, model, info)
        save_tensors(out / optimizer, optimizer_tensors(opt))
        if val < best or not math.isfinite(best):
            best = val if math.isfinite(val) else best
            state["best_weights"] = weights
        state.update({"config": asdict(config), "epoch": epoch + 1, "history": history, "best": best, "weights": weights, "optimizer": optimizer})
        _write_atomic(state_json, json.dumps(state, indent=1).encode())
        # After the commit, only copies that a resume rebuilds from it.
        _conveniences(out, model, state)
        if progress:
            print(f"epoch {epoch + 1}/{total}: train L1 {rec['train_loss']:.4f}  val L1 {val:.4f}  ({rec['seconds']:.0f} s)", flush=True)
    if history:
        _plot_history(history, out / "loss.png")
    return {"history": history, "best": str(out / "best"), "last": str(out / "last"), "out": str(out)}
