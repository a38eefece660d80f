"""The bundled weights (docs/learning.md, "Bundled weights", names the commands, seeds and
data that rebuild each). The package carries the networks a documented method loads by
default; any other network is named by its path (``CostmapExtractor("weights/pan-cpu-A-aug")``),
or by name from a folder given explicitly in ``AIRL_WEIGHTS`` (a checkout's ``weights/``, the
networks of past experiments, which ``airl reproduce`` sets for its steps). Nothing is looked
for around the working directory."""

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
NAME = "pan-cpu-looks60k-aug-e8"


#: The ACP checkpoint the plain ``acp`` method loads: the one trained on the same data as
#: ``NAME`` (docs/research/looks.md, "ACP on the across-looks data"); ``acp-A`` is the A-only one.
ACP_NAME = "acp-looks60k"

#: The IRL costmap the plain ``irl`` method loads (``airl train-irl``; docs/learning.md).
IRL_NAME = "irl-head-looks60k-reg1e-4-k10"

#: The environment variable naming a folder of further networks, found there by name (a
#: checkout's ``weights/``). Explicit: where it is unset, only bundled networks have names.
ARCHIVE_ENV = "AIRL_WEIGHTS"


def _as_path(name: str) -> Path | None:
    """The stem of the checkpoint ``name`` points to, where it is a path (it holds a folder
    separator or ends in .safetensors) and the checkpoint exists; None for a plain name."""
    if "/" not in name and os.sep not in name and not name.endswith(".safetensors"):
        return None
    stem = Path(name[: -len(".safetensors")] if name.endswith(".safetensors") else name)
    return stem if stem.with_suffix(".safetensors").is_file() else None


def weights_path(name: str = NAME) -> Path:
    """The stem of a checkpoint (``.safetensors`` plus ``.json``): ``name`` itself where it is
    a checkpoint's path, else one in the package by name, else one in ``AIRL_WEIGHTS``; where
    none has it, the package's place for it."""
    path = _as_path(name)
    if path is not None:
        return path
    packaged = Path(str(resources.files("airl") / "weights" / name))
    if packaged.with_suffix(".safetensors").is_file():
        return packaged
    archive = _archive()
    if archive is not None and (archive / f"{name}.safetensors").is_file():
        return archive / name
    return packaged


def _archive() -> Path | None:
    """The folder ``AIRL_WEIGHTS`` names, if set; a ValueError naming it where it is no folder."""
    folder = os.environ.get(ARCHIVE_ENV)
    if not folder:
        return None
    if not Path(folder).is_dir():
        raise ValueError(f"{ARCHIVE_ENV}={folder!r}: not a folder (it names the folder of further networks, "
                         "a checkout's weights/)")
    return Path(folder)


#: The name prefixes of the checkpoints that are not E2E networks.
KIND_PREFIX = {"acp": "acp-", "irl": "irl-"}


def _networks(folder: Path | None, acp: bool = False, kind: str | None = None) -> list[str]:
    """The checkpoints in ``folder`` of one kind: E2E networks (no kind's prefix), ACP's or IRL's."""
    if folder is None or not folder.is_dir():
        return []
    kind = kind or ("acp" if acp else "e2e")
    of = lambda stem: next((k for k, p in KIND_PREFIX.items() if stem.startswith(p)), "e2e")  # noqa: E731
    return sorted(p.stem for p in folder.glob("*.safetensors") if of(p.stem) == kind)


def bundled_irl() -> list[str]:
    """The names of the IRL costmap checkpoints (``airl train-irl``) in the package and in ``AIRL_WEIGHTS``."""
    package = _networks(Path(str(resources.files("airl") / "weights")), kind="irl")
    return package + [n for n in _networks(_archive(), kind="irl") if n not in package]


def check_irl(name: str) -> str:
    """``name`` if it is a bundled or archived IRL checkpoint's, or a checkpoint's path; else a
    ValueError listing them."""
    if not isinstance(name, str):
        raise TypeError(f"weights: expected an IRL checkpoint's name or path (str), got {type(name).__name__}")
    if _as_path(name) is None and name not in bundled_irl():
        raise ValueError(f"weights {name!r}: no such IRL costmap; the bundled ones are {', '.join(bundled_irl()) or 'none'}; "
                         "name a run's by its path (irl:RUN/last, from airl train-irl)")
    return name


def bundled_acp() -> list[str]:
    """The names of the ACP checkpoints in the package and in ``AIRL_WEIGHTS``."""
    package = _networks(Path(str(resources.files("airl") / "weights")), acp=True)
    return package + [n for n in _networks(_archive(), acp=True) if n not in package]


def check_acp(name: str) -> str:
    """``name`` if a bundled or archived ACP checkpoint has it, else a ValueError listing them."""
    if not isinstance(name, str):
        raise TypeError(f"weights: expected an ACP checkpoint's name (str), got {type(name).__name__}")
    if name not in bundled_acp():
        raise ValueError(f"weights {name!r}: no such ACP checkpoint; the bundled ones are {', '.join(bundled_acp()) or 'none'}")
    return name


def bundled() -> list[str]:
    """The names of the E2E networks in the package (the ACP baseline's weights are not one)."""
    return _networks(Path(str(resources.files("airl") / "weights")))


def archived() -> list[str]:
    """The names of the E2E networks in the folder ``AIRL_WEIGHTS`` names (none where it is
    unset): the networks of past experiments, readable by name."""
    return [n for n in _networks(_archive()) if n not in bundled()]


def check_bundled(name: str) -> str:
    """``name`` if it is a bundled or archived network's, or a checkpoint's path; else a
    ValueError listing them."""
    if not isinstance(name, str):
        raise TypeError(f"weights: expected a network's name or a checkpoint's path (str), got {type(name).__name__}")
    if _as_path(name) is None and name not in bundled() and name not in archived():
        known = ", ".join(bundled()) or "none"
        more = (f"; in {ARCHIVE_ENV} ({os.environ[ARCHIVE_ENV]}): {', '.join(archived())}" if archived() else
                f"; name another network by its checkpoint's path (weights/{name}), or set {ARCHIVE_ENV} to the "
                "folder that holds it (a checkout's weights/)")
        raise ValueError(f"weights {name!r}: no such bundled network; the bundled ones are {known}{more}")
    return name


def pretrained(name: str = NAME) -> PanNet:
    """A bundled or archived E2E network by name (default ``NAME``), or one by its checkpoint's
    path, in eval mode."""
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
    if isinstance(model_or_checkpoint, str) and _as_path(model_or_checkpoint) is None and (
            model_or_checkpoint in bundled() or model_or_checkpoint in archived()):
        return pretrained(model_or_checkpoint)
    if isinstance(model_or_checkpoint, (str, os.PathLike)):
        return load_checkpoint(model_or_checkpoint)
    raise TypeError(f"expected a torch.nn.Module, a checkpoint path or 'pretrained', got {type(model_or_checkpoint).__name__}")
