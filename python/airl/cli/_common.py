"""What the commands share: argument types, the options-to-keywords rule, and a few helpers."""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path


def options_given(args: argparse.Namespace, **names: str) -> dict:
    """The options given on the command line, as keyword arguments (``{parameter: option}``):
    an option left out is not passed, so the function's own default stands (one place)."""
    return {param: getattr(args, opt) for param, opt in names.items() if getattr(args, opt) is not None}


def track_name(value: str) -> str:
    from airl import Track

    try:
        Track.named(value)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return value


def method_name(value: str) -> str:
    from airl.control.methods import parse_method

    try:
        parse_method(value)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return value


def methods_help() -> str:
    from airl.control.methods import METHODS

    return "; ".join(f"{m.name}: {m.summary}" for m in METHODS.values())


def shown(value: object) -> str:
    if value is None:
        return "the track's"
    return ",".join(map(str, value)) if isinstance(value, list) else str(value)


def spread_frames(data: str, frames: int) -> list[dict]:
    """Images of ``frames`` frames spread evenly through a dataset (memory-mapped: only those are read)."""
    import numpy as np

    from airl.data.format import DatasetReader

    reader = DatasetReader(data)
    n = min(frames, len(reader))
    if n < 1:
        raise ValueError(f"--frames: expected >= 1, got {frames}")
    picks = np.linspace(0, len(reader) - 1, n).round().astype(np.int64)
    return [reader[int(i)] for i in picks]


def write_settings(path: Path, by_method: dict, keep: bool = False) -> None:
    """``keep``: the methods already in the file stay (an evaluation extended or narrowed
    keeps the settings of every method in its folder)."""

    try:
        kept = json.loads(path.read_text())["methods"] if keep and path.is_file() else {}
        kept = kept if isinstance(kept, dict) else {}
    except (OSError, ValueError, KeyError, TypeError):
        kept = {}
    record = {"methods": {**kept, **by_method}, "note": "every image-planner setting in force, per method (airl.settings); "
              "methods that are not image-space planners have their own and show {}", "provenance": "docs/results/README.md of a checkout: the record that chose each frozen setting"}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=1) + "\n")


def checkout(start: str | None) -> Path:
    """The airl checkout at or above ``start`` (the working directory by default): the research
    record lives there, not in the installed package."""
    here = Path(start or os.getcwd()).resolve()
    for p in (here, *here.parents):
        if (p / "research" / "figures.toml").is_file() and (p / "pyproject.toml").is_file():
            return p
    raise ValueError(f"no airl checkout (a folder with research/figures.toml and pyproject.toml) at or above {here}: "
                     "the research record is not installed with the package; run airl reproduce in a clone of the repository")
