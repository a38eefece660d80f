"""Argument checks for the Python side: each bad value is a ``ValueError`` or ``TypeError``
that names the argument, as the Rust bindings' are. Torch-free."""

from __future__ import annotations

import math
import numbers
import os
from typing import Any


def integer(value: Any, name: str, lo: int | None = None, hi: int | None = None) -> int:
    """An int (numpy ints too, never a bool or a float) in ``[lo, hi]``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}: expected an int, got {type(value).__name__} {value!r}")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ValueError(f"{name}: expected an int in [{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}], got {v}")
    return v


def real(value: Any, name: str, lo: float | None = None, hi: float | None = None, *, lo_open: bool = False) -> float:
    """A finite real number (numpy scalars too, never a bool, a string or a complex) in
    ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected a real number, got {type(value).__name__} {value!r}")
    v = float(value)
    below = lo is not None and (v <= lo if lo_open else v < lo)
    if not math.isfinite(v) or below or (hi is not None and v > hi):
        bounds = f"{'(' if lo_open else '['}{lo if lo is not None else '-inf'}, {hi if hi is not None else 'inf'}]"
        raise ValueError(f"{name}: expected a finite number in {bounds}, got {v}")
    return v


def threads(value: Any, name: str = "threads") -> int:
    """A thread count: 1 to 16 per core."""
    return integer(value, name, 1, 16 * (os.cpu_count() or 1))


def size(value: Any, name: str, hi: int) -> tuple[int, int]:
    """A (width, height) pair of ints in [1, hi]."""
    try:
        w, h = value
    except (TypeError, ValueError):
        raise TypeError(f"{name}: expected (width, height), got {value!r}") from None
    return integer(w, f"{name}[0]", 1, hi), integer(h, f"{name}[1]", 1, hi)
