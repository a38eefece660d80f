"""The bundled weights: the CPU preset trained on Track A data only (see README, "Bundled
weights", for the command, seed and data that rebuild them)."""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path
from typing import Any

import torch

from airl.learning.checkpoint import CheckpointError, load_checkpoint, read_meta, save_checkpoint
from airl.learning.network import PanNet

NAME = "pan-cpu-A"


def weights_path() -> Path:
    """The stem of the bundled checkpoint (``.safetensors`` plus ``.json``)."""
    return Path(str(resources.files("airl") / "weights" / NAME))


def pretrained() -> PanNet:
    """The bundled E2E network, in eval mode."""
    stem = weights_path()
    if not stem.with_suffix(".safetensors").exists():
        raise CheckpointError(f"{stem}.safetensors: the bundled weights are missing from this install; reinstall airl")
    return load_checkpoint(stem)


def export(checkpoint: str | Path, out: str | Path | None = None, note: dict | None = None) -> Path:
    """Writes a checkpoint as float16 weights plus its JSON (half the size; ``pretrained()``
    loads them back as float32). ``out`` defaults to the bundled weights' place in the source
    tree."""
    model = load_checkpoint(checkpoint)
    info = dict(read_meta(checkpoint).get("info", {}))
    info.update(note or {})
    return save_checkpoint(out or weights_path(), model, info, half=True)


def load_model(model_or_checkpoint: Any) -> PanNet:
    """A PanNet from a model, a checkpoint path, or ``"pretrained"`` (the bundled weights)."""
    if isinstance(model_or_checkpoint, torch.nn.Module):
        return model_or_checkpoint
    if model_or_checkpoint == "pretrained":
        return pretrained()
    if isinstance(model_or_checkpoint, (str, os.PathLike)):
        return load_checkpoint(model_or_checkpoint)
    raise TypeError(f"expected a torch.nn.Module, a checkpoint path or 'pretrained', got {type(model_or_checkpoint).__name__}")
