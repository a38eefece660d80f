"""Checkpoints: a safetensors file of tensors plus a JSON file of everything else.

``run/epoch-007.safetensors`` holds the weights and ``run/epoch-007.json`` the network config
and training facts. safetensors only ever holds tensors, so loading a checkpoint from
elsewhere never executes code (unlike pickle). Both files are written to a temporary name and
renamed into place, so an interrupted save leaves the previous checkpoint intact.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import torch

from airl.learning.network import NetConfig, PanNet

FORMAT, VERSION = "airl-checkpoint", 1


class CheckpointError(ValueError):
    """A checkpoint that is missing, truncated, foreign, or whose tensors do not match its
    config."""


def _stem(path: str | os.PathLike) -> Path:
    p = Path(path)
    return p.with_suffix("") if p.suffix in (".safetensors", ".json") else p


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def save_tensors(path: Path, tensors: dict[str, torch.Tensor], metadata: dict[str, str] | None = None) -> None:
    from safetensors.torch import save

    _write_atomic(path, save({k: v.detach().contiguous().cpu() for k, v in tensors.items()}, metadata=metadata))


def load_tensors(path: Path) -> dict[str, torch.Tensor]:
    from safetensors import SafetensorError
    from safetensors.torch import load

    try:
        return load(path.read_bytes())
    except FileNotFoundError as e:
        raise CheckpointError(f"{path}: no such checkpoint file") from e
    except (SafetensorError, ValueError, OSError) as e:
        raise CheckpointError(f"{path}: not a readable safetensors file, truncated or corrupt ({e})") from e


def save_checkpoint(path: str | os.PathLike, model: PanNet, info: dict[str, Any] | None = None, half: bool = False) -> Path:
    """Writes ``path.safetensors`` and ``path.json``; returns the stem. ``half`` stores
    float16 weights (half the size; loading casts back to float32)."""
    stem = _stem(path)
    stem.parent.mkdir(parents=True, exist_ok=True)
    tensors = {k: (v.half() if half and v.is_floating_point() else v) for k, v in model.state_dict().items()}
    save_tensors(stem.with_suffix(".safetensors"), tensors, {"format": FORMAT})
    meta = {"format": FORMAT, "version": VERSION, "arch": "pan2018", "config": model.config.to_dict(), "info": info or {}}
    _write_atomic(stem.with_suffix(".json"), json.dumps(meta, indent=2).encode())
    return stem


def update_info(path: str | os.PathLike, updates: dict[str, Any]) -> Path:
    """Merges ``updates`` into a checkpoint's recorded ``info`` (its JSON, replaced atomically);
    the weights are untouched. Returns the JSON's path."""
    meta = read_meta(path)
    meta["info"] = {**meta.get("info", {}), **updates}
    json_path = _stem(path).with_suffix(".json")
    _write_atomic(json_path, json.dumps(meta, indent=2).encode())
    return json_path


def read_meta(path: str | os.PathLike) -> dict[str, Any]:
    stem = _stem(path)
    json_path = stem.with_suffix(".json")
    try:
        meta = json.loads(json_path.read_text())
    except FileNotFoundError as e:
        raise CheckpointError(f"{json_path}: missing (a checkpoint is a .safetensors file plus its .json config)") from e
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as e:
        raise CheckpointError(f"{json_path}: not valid JSON, truncated or corrupt ({type(e).__name__}: {str(e)[:200]})") from None
    except OSError as e:
        raise CheckpointError(f"{json_path}: unreadable ({e})") from e
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CheckpointError(f"{json_path}: not an airl checkpoint (format {meta.get('format') if isinstance(meta, dict) else None!r})")
    if meta.get("version") != VERSION or meta.get("arch") != "pan2018":
        raise CheckpointError(f"{json_path}: version {meta.get('version')} / arch {meta.get('arch')!r}; this airl reads version {VERSION}, arch 'pan2018'")
    return meta


def load_checkpoint(path: str | os.PathLike) -> PanNet:
    """The network of a checkpoint, in eval mode. Checks every tensor's name and shape
    against the config before loading."""
    stem = _stem(path)
    meta = read_meta(stem)
    try:
        config = NetConfig.from_dict(meta["config"])
    except (KeyError, TypeError, ValueError, AttributeError) as e:
        raise CheckpointError(f"{stem.with_suffix('.json')}: bad network config ({e})") from e
    model = PanNet(config)
    tensors = load_tensors(stem.with_suffix(".safetensors"))
    expected = model.state_dict()
    problems = [f"missing {k} {tuple(v.shape)}" for k, v in expected.items() if k not in tensors]
    problems += [f"unexpected {k}" for k in tensors if k not in expected]
    problems += [
        f"{k}: shape {tuple(tensors[k].shape)}, the config needs {tuple(v.shape)}"
        for k, v in expected.items()
        if k in tensors and tensors[k].shape != v.shape
    ]
    if problems:
        more = f" (and {len(problems) - 5} more)" if len(problems) > 5 else ""
        raise CheckpointError(f"{stem.with_suffix('.safetensors')}: tensors do not match the config (width {config.width}): " + "; ".join(problems[:5]) + more)
    weights = {k: v.float() for k, v in tensors.items()}
    bad = [k for k, v in weights.items() if not torch.isfinite(v).all()]
    if bad:
        raise CheckpointError(f"{stem.with_suffix('.safetensors')}: non-finite weights in {bad[:3]}")
    model.load_state_dict(weights)
    model.eval()
    model.info = meta.get("info", {})
    return model


def optimizer_tensors(opt: torch.optim.Optimizer) -> dict[str, torch.Tensor]:
    """Adam's per-parameter state (moments and step count, all tensors) by "index.name"."""
    return {f"{pid}.{k}": v for pid, state in opt.state_dict()["state"].items() for k, v in state.items()}


def load_optimizer(opt: torch.optim.Optimizer, tensors: dict[str, torch.Tensor]) -> None:
    """Puts ``optimizer_tensors``' output back into ``opt``."""
    sd = opt.state_dict()
    state: dict[int, dict[str, torch.Tensor]] = {}
    for key, v in tensors.items():
        pid, name = key.split(".", 1)
        state.setdefault(int(pid), {})[name] = v
    sd["state"] = state
    opt.load_state_dict(sd)
