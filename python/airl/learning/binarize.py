"""The extractor's last stages, each a table of small functions: the binarisation rules
(``binarize=``), the islands' clearing, and the patch ``invert="auto"`` reads as free."""

from __future__ import annotations

from typing import Any, Callable

import cv2
import numpy as np

#: The patch ``invert="auto"`` takes as free: ground metres ahead of the CG, and half its width
#: (m). The car drives on it in every expert frame and nearly every frame of its own.
AHEAD, AHEAD_HALF_WIDTH = (0.8, 2.0), 0.3


def ground_patch(camera: Any, ahead: tuple[float, float] = AHEAD, half_width: float | None = AHEAD_HALF_WIDTH) -> np.ndarray:
    """Pixels (H, W) of ``camera`` whose ground point (at zero roll) lies ``ahead[0]`` to
    ``ahead[1]`` m ahead and, unless ``half_width`` is None, within ``half_width`` m of the
    car's axis."""
    rows, cols = np.mgrid[0 : camera.height, 0 : camera.width]
    ground, ok = camera.ground_points(np.stack([cols.ravel() + 0.5, rows.ravel() + 0.5], axis=1))
    inside = ok & (ground[:, 0] >= ahead[0]) & (ground[:, 0] <= ahead[1])
    if half_width is not None:
        inside &= np.abs(ground[:, 1]) <= half_width
    return inside.reshape(camera.height, camera.width)


def free_patch(ahead: Any, shape: tuple[int, int]) -> np.ndarray:
    """``ahead``, the free patch ``invert='auto'`` reads: a bool or 0/1 mask of ``shape``
    (height, width) with at least one pixel."""
    mask = np.asarray(ahead)
    if mask.dtype != bool and np.issubdtype(mask.dtype, np.integer) and mask.size and mask.min() >= 0 and mask.max() <= 1:
        mask = mask.astype(bool)
    if mask.dtype != bool or mask.shape != tuple(shape):
        raise ValueError(f"ahead: expected a bool or 0/1 mask of shape {tuple(shape)}, got {mask.dtype} {mask.shape}")
    if not mask.any():
        raise ValueError(f"ahead: the free patch that invert='auto' reads has no pixels; give ahead= a mask of road pixels "
                         f"just ahead of the car, or a fixed polarity (invert=True or False)")
    return mask


def polarity(invert: Any, ahead: Any, out_size: tuple[int, int]) -> tuple[bool | str, np.ndarray | None]:
    """``CostmapExtractor(invert=, ahead=)`` checked: the polarity, and with ``"auto"`` the
    free patch it reads (by default the default camera's ``ground_patch``)."""
    if isinstance(invert, str):
        if invert != "auto":
            raise ValueError(f"invert: expected True, False or 'auto', got {invert!r}")
    elif not isinstance(invert, (bool, np.bool_)):
        raise TypeError(f"invert: expected True, False or 'auto', got {type(invert).__name__}")
    else:
        invert = bool(invert)
    if invert != "auto":
        if ahead is not None:
            raise ValueError("ahead: is the patch invert='auto' reads; give invert='auto' with it")
        return invert, None
    if ahead is None:
        from airl import Camera

        camera = Camera()
        if (camera.width, camera.height) != tuple(out_size):
            raise ValueError(f"ahead: invert='auto' at out_size {tuple(out_size)} needs the mask of free pixels at that size "
                             f"(the default camera's patch is {camera.width}x{camera.height})")
        ahead = ground_patch(camera)
    return invert, free_patch(ahead, tuple(out_size)[::-1])


def unit(m: np.ndarray) -> np.ndarray:
    """``m`` min-max normalised to [0, 1]; all zeros where it is flat."""
    lo, hi = float(m.min()), float(m.max())
    return (m - lo) / (hi - lo) if hi > lo else np.zeros_like(m)


def _positive(m: np.ndarray, ex: Any) -> np.ndarray:
    std = float(m.std())
    return (m > m.mean()).astype(np.float32) if std > 0 else np.zeros_like(m, np.float32)


def _literal(m: np.ndarray, ex: Any) -> np.ndarray:
    return (m > 0).astype(np.float32)


def _u8(m: np.ndarray) -> np.ndarray:
    return np.round(unit(m) * 255.0).astype(np.uint8)


def _adaptive(m: np.ndarray, ex: Any) -> np.ndarray:
    # 1 where above the local Gaussian-weighted mean by `offset` levels.
    out = cv2.adaptiveThreshold(_u8(m), 1, cv2.ADAPTIVE_THRESH_GAUSSIAN_C, cv2.THRESH_BINARY, ex.block_size, -ex.offset)
    return out.astype(np.float32)


def _otsu(m: np.ndarray, ex: Any) -> np.ndarray:
    _, out = cv2.threshold(_u8(m), 0, 1, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    return out.astype(np.float32)


def _triangle(m: np.ndarray, ex: Any) -> np.ndarray:
    _, out = cv2.threshold(_u8(m), 0, 1, cv2.THRESH_BINARY | cv2.THRESH_TRIANGLE)
    return out.astype(np.float32)


def _fixed(m: np.ndarray, ex: Any) -> np.ndarray:
    return (unit(m) > ex.threshold).astype(np.float32)


#: The binarisation rules (``binarize=``). The extractor's defaults are AIRL's frozen layer
#: and rule (``airl.settings.AIRL_LAYER``, ``AIRL_BINARIZE``); the paper's text names conv6.
BINARIZE_RULES: dict[str, Callable[[np.ndarray, Any], np.ndarray]] = {
    "positive": _positive,
    "literal": _literal,
    "adaptive": _adaptive,
    "otsu": _otsu,
    "triangle": _triangle,
    "fixed": _fixed,
}
BINARIZE = tuple(BINARIZE_RULES)


def clear_islands(out: np.ndarray, islands: int) -> np.ndarray:
    """``out`` (a binary costmap) without its cost blobs of at most ``islands`` pixels that
    touch neither side nor the top: specks the planner would steer around for nothing."""
    if not islands:
        return out
    n, labels, stats, _ = cv2.connectedComponentsWithStats(out.astype(np.uint8), connectivity=8)
    w = out.shape[1]
    x, y, bw, area = stats[:, cv2.CC_STAT_LEFT], stats[:, cv2.CC_STAT_TOP], stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_AREA]
    keep = (x == 0) | (x + bw == w) | (y == 0) | (area > islands)
    keep[0] = False  # the background (0) stays 0
    return keep[labels].astype(np.float32)
