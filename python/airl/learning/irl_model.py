"""The costmap models that MaxEnt IRL trains (``airl.learning.irl``) and ``irl`` drives on, and
their checkpoints.

Models (``IrlConfig.model``):
- ``"head"``: a small head over the frozen layers of an E2E network (``features``): conv4
  (80x64) and pool3 (20x16), mixed and upsampled to the image: the paper's features, read by
  IRL instead of the kernel mean.
- ``"acp"``: ACP's architecture (``airl.learning.acp.AcpNet``) from scratch, its recurrent
  state carried along each stream (not through time in the gradient): ACP then is the same
  network trained on labels, so the comparison isolates the supervision.

The cost is ``softplus`` of the model's logits for the MaxEnt loss (a cost in [0, inf): the
planner's term is linear in it) and ``sigmoid`` for the PU baseline (the probability of not
free). A checkpoint is ``.safetensors`` (the trainable tensors) plus ``.json`` (the model, the
feature network's digest, the footprint); the out-of-view cost is read from its tensors
without torch (``outside_cost``), for the planner settings the method records. A checkpoint
chosen for driving may also carry, under ``"drive"``, planner settings chosen for it on the
validation suite (``image.coeff``, the costmap's scale against the planner's temperature),
which ``irl`` drives with (``drive_settings``; ``with_drive_settings`` writes them).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from airl.learning.checkpoint import CheckpointError, _stem, _write_atomic, load_tensors, save_tensors

FORMAT = "airl-irl"
MODELS = ("head", "acp")


class FeatureHead(nn.Module):
    """Logits (N, H, W) from the frozen conv4 and pool3 of an E2E network."""

    def __init__(self, features: nn.Module, hidden: int = 16):
        super().__init__()
        self.features = features.eval()
        for p in self.features.parameters():
            p.requires_grad_(False)
        near, deep = features.conv4.out_channels, features.conv6.out_channels
        self.near = nn.Conv2d(near, hidden, 1)
        self.deep = nn.Conv2d(deep, hidden, 1)
        self.mix = nn.Conv2d(2 * hidden, hidden, 3, padding=1)
        self.out = nn.Conv2d(hidden, 1, 1)
        self.size = (features.config.height, features.config.image_width)

    def train(self, mode: bool = True) -> "FeatureHead":
        super().train(mode)
        self.features.eval()  # frozen: never in training mode
        return self

    def forward(self, images: torch.Tensor, state: Any = None) -> tuple[torch.Tensor, Any]:
        with torch.no_grad():
            conv4, pool3 = self.features.taps(images, ("conv4", "pool3"))
        near = torch.relu(self.near(conv4.contiguous()))
        deep = nn.functional.interpolate(torch.relu(self.deep(pool3.contiguous())), size=near.shape[-2:], mode="bilinear", align_corners=False)
        x = self.out(torch.relu(self.mix(torch.cat([near, deep], 1))))
        return nn.functional.interpolate(x, size=self.size, mode="bilinear", align_corners=False)[:, 0], None


class AcpCost(nn.Module):
    """ACP's architecture, stepped frame by frame with its recurrent state."""

    def __init__(self, width: int = 8):
        from airl.learning.acp import AcpNet

        super().__init__()
        self.net = AcpNet(width)

    def forward(self, images: torch.Tensor, state: Any = None) -> tuple[torch.Tensor, Any]:
        return self.net.step(images, state)


class IrlModel(nn.Module):
    """A costmap model and its learned out-of-view cost: ``cost(images, state)`` gives the
    costmap (N, H, W) in its activation and the recurrent state."""

    def __init__(self, core: nn.Module, activation: str):
        super().__init__()
        if activation not in ("softplus", "sigmoid"):
            raise ValueError(f"activation: expected softplus or sigmoid, got {activation!r}")
        self.core, self.activation = core, activation
        # The out-of-view cost starts at softplus(0.55) = 1, a pixel's cost at about the same.
        self.outside_logit = nn.Parameter(torch.tensor(0.55))

    def squash(self, logits: torch.Tensor) -> torch.Tensor:
        return nn.functional.softplus(logits) if self.activation == "softplus" else torch.sigmoid(logits)

    def outside(self) -> torch.Tensor:
        return self.squash(self.outside_logit)

    def forward(self, images: torch.Tensor, state: Any = None) -> tuple[torch.Tensor, Any]:
        logits, state = self.core(images, state)
        return self.squash(logits), state

    def trainable(self) -> dict[str, torch.Tensor]:
        """The tensors a checkpoint holds: everything but a head's frozen features."""
        return {k: v for k, v in self.state_dict().items() if not k.startswith("core.features.")}


def _features_net(name: str):
    from airl.learning.pretrained import load_model

    return load_model(name)


def _file_digest(name: str) -> str:
    """The sha256 of the feature network's weights, so a checkpoint refuses other features."""
    from airl.learning.pretrained import NAME, check_bundled, weights_path

    stem = weights_path(check_bundled(NAME if name == "pretrained" else name))
    return hashlib.sha256(stem.with_suffix(".safetensors").read_bytes()).hexdigest()


def build_model(config: Any) -> IrlModel:
    """The untrained model an ``airl.learning.irl.IrlConfig`` names (its model, features, loss,
    hidden and acp_width)."""
    activation = "softplus" if config.loss == "maxent" else "sigmoid"
    if config.model == "head":
        return IrlModel(FeatureHead(_features_net(config.features), config.hidden), activation)
    return IrlModel(AcpCost(config.acp_width), activation)


def _meta(config: Any) -> dict[str, Any]:
    meta = {"format": FORMAT, "model": config.model, "activation": "softplus" if config.loss == "maxent" else "sigmoid",
            "footprint": config.footprint, "hidden": config.hidden, "acp_width": config.acp_width}
    if config.model == "head":
        meta["features"], meta["features_sha256"] = config.features, _file_digest(config.features)
    return meta


def save_irl(path: str | os.PathLike, model: IrlModel, config: Any, info: dict | None = None) -> Path:
    """``path.safetensors`` (the trainable tensors) and ``path.json`` (the model, its feature
    network's digest, the footprint the planner drives with)."""
    stem = _stem(path)
    stem.parent.mkdir(parents=True, exist_ok=True)
    save_tensors(stem.with_suffix(".safetensors"), model.trainable(), {"format": FORMAT})
    _write_atomic(stem.with_suffix(".json"), json.dumps({**_meta(config), "info": info or {}}, indent=1).encode())
    return stem


def read_irl_meta(path: str | os.PathLike) -> dict[str, Any]:
    """An IRL checkpoint's JSON (torch is not needed to read it)."""
    stem = _stem(path)
    try:
        meta = json.loads(stem.with_suffix(".json").read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as e:
        raise CheckpointError(f"{stem}.json: missing or unreadable ({e})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT or meta.get("model") not in MODELS:
        raise CheckpointError(f"{stem}.json: not an airl IRL costmap checkpoint")
    return meta


#: What a checkpoint's ``"drive"`` may not set: the out-of-view cost and the footprint are
#: learned with the costmap (its tensors, ``"footprint"``), so they are read from there alone.
LEARNED = ("image.outside_cost", "image.footprint")


def _check_drive(drive: Any, where: str) -> dict[str, float]:
    if not isinstance(drive, dict) or not all(isinstance(k, str) for k in drive):
        raise CheckpointError(f"{where}: \"drive\" must map planner settings to numbers, got {drive!r}")
    for k, v in drive.items():
        if k in LEARNED:
            raise CheckpointError(f"{where}: \"drive\" may not set {k} (it is learned with the costmap)")
        if k.startswith("extractor."):
            raise CheckpointError(f"{where}: \"drive\" may not set {k} (an AIRL heatmap's setting, not the planner's)")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise CheckpointError(f"{where}: \"drive\" setting {k} must be a finite number, got {v!r}")
    return {k: float(v) for k, v in drive.items()}


def drive_settings(path: str | os.PathLike) -> dict[str, float]:
    """The planner settings an IRL checkpoint was chosen to drive with (its JSON's ``"drive"``,
    empty where it has none); the planner refuses a key it does not know."""
    stem = _stem(path)
    return _check_drive(read_irl_meta(stem).get("drive", {}), f"{stem}.json")


def with_drive_settings(source: str | os.PathLike, out: str | os.PathLike, drive: dict[str, float]) -> Path:
    """A copy of the IRL checkpoint ``source`` at ``out`` whose JSON carries ``drive`` (the
    tensors unchanged, byte for byte), as a default is bundled after its validation runs."""
    src = _stem(source)
    stem = _stem(out)
    meta = read_irl_meta(src)
    meta["drive"] = _check_drive(drive, "drive")
    stem.parent.mkdir(parents=True, exist_ok=True)
    _write_atomic(stem.with_suffix(".safetensors"), src.with_suffix(".safetensors").read_bytes())
    _write_atomic(stem.with_suffix(".json"), json.dumps(meta, indent=1).encode())
    return stem


def outside_cost(path: str | os.PathLike) -> float:
    """The out-of-view cost an IRL checkpoint learned, read from its tensors without torch."""
    from safetensors.numpy import load_file

    stem = _stem(path)
    meta = read_irl_meta(stem)
    try:
        z = float(load_file(str(stem.with_suffix(".safetensors")))["outside_logit"])
    except (OSError, KeyError, ValueError) as e:
        raise CheckpointError(f"{stem}.safetensors: no readable out-of-view cost ({e})") from None
    return float(np.logaddexp(0.0, z)) if meta["activation"] == "softplus" else float(1.0 / (1.0 + np.exp(-z)))


def load_irl(path: str | os.PathLike) -> IrlModel:
    """An IRL costmap checkpoint, in eval mode; a head's feature network must be the one it was
    trained on (by its weights' digest)."""
    stem = _stem(path)
    meta = read_irl_meta(stem)
    if meta["model"] == "head":
        if _file_digest(meta["features"]) != meta.get("features_sha256"):
            raise CheckpointError(f"{stem}.json: trained on the features of another {meta['features']!r} (its weights differ)")
        core: nn.Module = FeatureHead(_features_net(meta["features"]), int(meta["hidden"]))
    else:
        core = AcpCost(int(meta["acp_width"]))
    model = IrlModel(core, meta["activation"])
    tensors = load_tensors(stem.with_suffix(".safetensors"))
    expected = model.trainable()
    if set(tensors) != set(expected) or any(tensors[k].shape != v.shape for k, v in expected.items()):
        raise CheckpointError(f"{stem}.safetensors: tensors do not match its JSON ({sorted(set(tensors) ^ set(expected))[:4]})")
    model.load_state_dict(tensors, strict=False)
    model.meta = meta
    return model.eval()
