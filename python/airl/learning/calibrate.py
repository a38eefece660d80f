"""Offline calibrations of the extractor, each measured once over training frames and stored
with the network, never with a costmap label: the cost's sign (``cost_sign``), each kernel's
share in the decision (``kernel_weights``) and the per-pixel baseline (``heatmap_baseline``)."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from airl import _check
from airl.learning.costmap import CostmapExtractor
from airl.learning.network import LAYERS, PanNet


def cost_sign(extractor: CostmapExtractor, images: Any, ahead: Any) -> bool:
    """Whether ``extractor``'s costmap must be inverted, read off demonstrations without
    costmap labels: in the expert's own frames the pixels ``ahead`` (a bool (H, W) mask of the
    car's next metre of road) are free. Returns True when the costmap marks most of them as
    cost; give it to ``CostmapExtractor(invert=...)`` or ``make_controller("airl", invert=...)``."""
    if extractor.invert:
        raise ValueError("extractor: give one with invert=False; cost_sign says whether to invert it")
    ahead = np.asarray(ahead)
    if ahead.dtype != bool or ahead.shape != extractor.out_size[::-1] or not ahead.any():
        raise ValueError(f"ahead: expected a bool mask of shape {extractor.out_size[::-1]} with at least one pixel, got {ahead.dtype} {ahead.shape}")
    maps = extractor(np.asarray(images))
    if maps.ndim == 2:
        maps = maps[None]
    return bool(maps[:, ahead].mean() > 0.5)


def kernel_weights(model: PanNet, images: Any, wheel_speeds: Any, layers: tuple[str, ...], output: int = 1,
                   batch: int = 64) -> dict[str, list[float]]:
    """Each kernel's share in the network's decision, once, over training frames: the Taylor
    criterion (Molchanov et al., ICLR 2017) ``mean over frames of |mean over pixels of
    a_k * d output / d a_k|``, Grad-CAM's channel weighting (Selvaraju et al., ICCV 2017)
    with the activation kept in, so ``reduce="weighted"`` needs no backward pass at run time.
    ``output`` 1 is the steering (the decision the costmap's borders govern), 0 the throttle.
    ``images`` uint8 (N, H, W, 3), ``wheel_speeds`` (N, k). The model is left as it was."""
    if not isinstance(model, PanNet):
        raise TypeError(f"model: expected a PanNet, got {type(model).__name__}")
    unknown = [n for n in layers if n not in LAYERS]
    if unknown or not layers:
        raise ValueError(f"layers: expected names from {', '.join(LAYERS)}, got {list(layers)}")
    output = _check.integer(output, "output", 0, 1)
    images = np.asarray(images)
    speeds = np.asarray(wheel_speeds, np.float32)
    if images.dtype != np.uint8 or images.ndim != 4 or images.shape[-1] != 3 or len(images) == 0:
        raise ValueError(f"images: expected uint8 (N, H, W, 3) with N >= 1, got {images.dtype} {images.shape}")
    if speeds.ndim != 2 or len(speeds) != len(images):
        raise ValueError(f"wheel_speeds: expected (N, k) for N = {len(images)} images, got {speeds.shape}")
    batch = _check.integer(batch, "batch", 1, 4096)
    was_training = model.training
    model.eval()
    sums = {n: None for n in layers}
    try:
        for i in range(0, len(images), batch):
            # One pass to pool3, the head's input, tapping the layers on the way.
            *acts, pool3 = model.taps(torch.from_numpy(np.require(images[i:i + batch], requirements="CW")), (*layers, "pool3"))
            taps = dict(zip(layers, acts))
            for a in taps.values():
                a.retain_grad()
            y = model.head(pool3, torch.from_numpy(speeds[i:i + batch]))
            model.zero_grad(set_to_none=True)
            y[:, output].sum().backward()
            for name, a in taps.items():
                score = (a * a.grad).mean(dim=(2, 3)).abs().sum(dim=0).detach().double()
                sums[name] = score if sums[name] is None else sums[name] + score
    finally:
        model.zero_grad(set_to_none=True)
        model.train(was_training)
    return {n: (s / len(images)).tolist() for n, s in sums.items()}


def heatmap_baseline(model: PanNet, images: Any, layers: tuple[str, ...], batch: int = 64) -> dict[str, dict[str, list]]:
    """The per-pixel mean and standard deviation of each layer's kernel-mean heatmap over
    ``images`` (uint8 (N, H, W, 3), training frames), at the layer's resolution: what
    ``CostmapExtractor(baseline=...)`` takes off. No label is read. The model is left as it was."""
    if not isinstance(model, PanNet):
        raise TypeError(f"model: expected a PanNet, got {type(model).__name__}")
    unknown = [n for n in layers if n not in LAYERS]
    if unknown or not layers:
        raise ValueError(f"layers: expected names from {', '.join(LAYERS)}, got {list(layers)}")
    images = np.asarray(images)
    if images.dtype != np.uint8 or images.ndim != 4 or images.shape[-1] != 3 or len(images) == 0:
        raise ValueError(f"images: expected uint8 (N, H, W, 3) with N >= 1, got {images.dtype} {images.shape}")
    batch = _check.integer(batch, "batch", 1, 4096)
    was_training = model.training
    model.eval()
    sums: dict[str, list] = {n: [0.0, 0.0] for n in layers}
    try:
        with torch.inference_mode():
            for i in range(0, len(images), batch):
                x = torch.from_numpy(np.require(images[i:i + batch], requirements="CW")).permute(0, 3, 1, 2)
                for name, act in zip(layers, model.taps(x, tuple(layers))):
                    m = act.mean(dim=1).double()
                    sums[name][0] = sums[name][0] + m.sum(dim=0)
                    sums[name][1] = sums[name][1] + (m * m).sum(dim=0)
    finally:
        model.train(was_training)
    out = {}
    for name, (s1, s2) in sums.items():
        mean = s1 / len(images)
        std = (s2 / len(images) - mean * mean).clamp(min=0).sqrt()
        # float32's precision is what the extractor reads: seven digits keep the JSON small.
        short = lambda m: [[float(f"{v:.7g}") for v in row] for row in m.tolist()]  # noqa: E731
        out[name] = {"mean": short(mean), "std": short(std)}
    return out
