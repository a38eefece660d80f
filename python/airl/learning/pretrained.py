"""The bundled weights: the CPU preset trained on Track A data only (see README, "Bundled
weights", for the commands, seeds and data that rebuild each)."""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path
from typing import Any

import torch

from airl.learning.checkpoint import load_checkpoint, read_meta, save_checkpoint
from airl.learning.network import PanNet

#: The weights ``"pretrained"`` means (AIRL's and E2E's, chosen with ``settings.AIRL_LAYER``);
#: every other bundled E2E network stays reachable by its name (``bundled()``), as
#: ``CostmapExtractor("pan-cpu-A")`` or ``airl:::pan-cpu-A``.
NAME = "pan-cpu-A-aug-dagger"


def weights_path(name: str = NAME) -> Path:
    """The stem of a bundled checkpoint (``.safetensors`` plus ``.json``)."""
    return Path(str(resources.files("airl") / "weights" / name))


def bundled() -> list[str]:
    """The names of the bundled E2E networks (the ACP baseline's weights are not one)."""
    folder = weights_path().parent
    return sorted(p.stem for p in folder.glob("*.safetensors") if not p.stem.startswith("acp-"))


def check_bundled(name: str) -> str:
    """``name`` if it is a bundled network's, else a ValueError listing the bundled ones."""
    if name not in bundled():
        raise ValueError(f"weights {name!r}: no such bundled network; the bundled ones are {', '.join(bundled()) or 'none'}")
    return name


def pretrained(name: str = NAME) -> PanNet:
    """A bundled E2E network by name (default ``NAME``), in eval mode."""
    return load_checkpoint(weights_path(check_bundled(name)))


def export(checkpoint: str | Path, out: str | Path | None = None, note: dict | None = None) -> Path:
    """Writes a checkpoint as float16 weights plus its JSON (half the size; ``pretrained()``
    loads them back as float32). ``out`` defaults to the bundled weights' place in the source
    tree."""
    model = load_checkpoint(checkpoint)
    info = dict(read_meta(checkpoint).get("info", {}))
    info.update(note or {})
    return save_checkpoint(out or weights_path(), model, info, half=True)


def load_model(model_or_checkpoint: Any) -> PanNet:
    """A PanNet from a model, a checkpoint path, ``"pretrained"`` (the default bundled
    weights) or a bundled network's name."""
    if isinstance(model_or_checkpoint, torch.nn.Module):
        return model_or_checkpoint
    if model_or_checkpoint == "pretrained":
        return pretrained()
    if isinstance(model_or_checkpoint, str) and model_or_checkpoint in bundled():
        return pretrained(model_or_checkpoint)
    if isinstance(model_or_checkpoint, (str, os.PathLike)):
        return load_checkpoint(model_or_checkpoint)
    raise TypeError(f"expected a torch.nn.Module, a checkpoint path or 'pretrained', got {type(model_or_checkpoint).__name__}")
