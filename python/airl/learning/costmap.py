"""The AIRL costmap: the forward heatmap of a middle layer of the imitation network.

The image runs through the network only up to ``layer``; the activations are averaged over
the kernels, resized to the costmap size and binarised: 1 = cost (white), 0 = drivable
(black). No costmap label is ever used.
"""

from __future__ import annotations

from typing import Any, Callable

import cv2
import numpy as np
import torch
from torch import nn

from airl import IMAGE_HEIGHT, IMAGE_WIDTH, _check, settings
from airl.learning.network import DEPTHS, LAYERS, PanNet
from airl.learning.pretrained import load_model

#: The binarisation rules (``binarize=``). The extractor's defaults are AIRL's frozen layer
#: and rule (``airl.settings.AIRL_LAYER``, ``AIRL_BINARIZE``); the paper's text names conv6.
BINARIZE = ("positive", "adaptive", "otsu", "fixed")


class _Stop(Exception):
    """Raised by a hook to cut a generic module's forward pass at the chosen layer."""

    def __init__(self, output: torch.Tensor):
        self.output = output


class CostmapExtractor:
    """``CostmapExtractor(model_or_checkpoint, layer=AIRL_LAYER, ...)(image)`` -> binary costmap.

    - ``model_or_checkpoint``: a ``PanNet``, a checkpoint path, ``"pretrained"`` (the bundled
      weights), or any ``torch.nn.Module`` with ``layer`` naming one of its submodules (give
      ``normalize`` then; the default scales uint8 to [0, 1]).
    - ``layer``: a layer name (``conv1`` .. ``conv6``, ``pool1`` .. ``pool3``) or one of the
      paper's depths ``"80x64"``, ``"40x32"`` (= conv6, the paper's choice), ``"20x16"``
      (= pool3, AIRL's frozen layer, chosen on tuning starts of Track A).
    - ``reduce``: ``"mean"`` over kernels (the paper) or ``"max"``.
    - ``binarize``:
      - ``"positive"``: 1 where the standardised heatmap is > 0, the paper's "activation > 0"
        (see the README: on the raw post-ReLU mean nearly every pixel is > 0);
      - ``"adaptive"``: OpenCV's adaptive Gaussian threshold (``block_size``, ``offset``);
      - ``"otsu"``: Otsu's threshold;
      - ``"fixed"``: the [0, 1] heatmap > ``threshold``;
      - ``None``: no binarisation; the call returns the [0, 1] heatmap.
    - ``invert``: the costmap is 1 minus the map: for a network whose kernels respond to the
      road it follows rather than to its boundaries (the paper's premise, which holds on this
      project's tracks); ``airl.learning.costmap.cost_sign`` reads it off demonstrations.
    - ``out_size``: (width, height) of the costmap, which must be the camera's image size for
      ``Mppi``; by default a PanNet's input size (a 96x96 network gives a 96x96 costmap), else
      the camera's.
    """

    def __init__(
        self,
        model_or_checkpoint: Any = "pretrained",
        layer: str = settings.AIRL_LAYER,
        reduce: str = "mean",
        binarize: str | None = settings.AIRL_BINARIZE,
        out_size: tuple[int, int] | None = None,
        threshold: float = 0.5,
        block_size: int = 31,
        offset: float = 8.0,
        normalize: Callable[[torch.Tensor], torch.Tensor] | None = None,
        threads: int | None = None,
        invert: bool = False,
    ):
        self.model = load_model(model_or_checkpoint)
        self.layer = DEPTHS.get(layer, layer)
        self._generic = not isinstance(self.model, PanNet)
        if self._generic:
            modules = dict(self.model.named_modules())
            if self.layer not in modules or not self.layer:
                raise ValueError(f"layer {layer!r}: the model has no such submodule; it has {', '.join(n for n in modules if n)}")
            self._module = modules[self.layer]
            self._normalize = normalize or (lambda x: x.float() * (1.0 / 255.0))
            self.image_shape = None
        else:
            if self.layer not in LAYERS:
                raise ValueError(f"layer {layer!r}: unknown; choose from {', '.join(LAYERS)} or the depths {', '.join(DEPTHS)}")
            self._normalize = normalize or self.model.normalize
            self.image_shape = (self.model.config.height, self.model.config.image_width, 3)
        if reduce not in ("mean", "max"):
            raise ValueError(f"reduce: expected 'mean' or 'max', got {reduce!r}")
        if binarize is not None and binarize not in BINARIZE:
            raise ValueError(f"binarize: expected one of {', '.join(BINARIZE)} or None, got {binarize!r}")
        # The costmap is as large as the image the network reads (MPPI needs the camera's size);
        # a foreign module's input size is unknown, so it defaults to the camera's.
        if out_size is None:
            out_size = (self.image_shape[1], self.image_shape[0]) if self.image_shape else (IMAGE_WIDTH, IMAGE_HEIGHT)
        out_size = _check.size(out_size, "out_size", 4096)
        block_size = _check.integer(block_size, "block_size", 3, 1023)
        if block_size % 2 == 0:
            raise ValueError(f"block_size: expected an odd size in [3, 1023], got {block_size}")
        threshold = _check.real(threshold, "threshold", 0.0, 1.0)
        offset = _check.real(offset, "offset", -255.0, 255.0)
        if not isinstance(invert, (bool, np.bool_)):
            raise TypeError(f"invert: expected a bool, got {type(invert).__name__}")
        self.reduce, self.binarize, self.out_size, self.invert = reduce, binarize, out_size, bool(invert)
        self.threshold, self.block_size, self.offset = threshold, block_size, offset
        if threads is not None:
            torch.set_num_threads(_check.threads(threads))
        self.model.eval()
        if not self._generic:  # channels-last convs are faster on CPU; a foreign model is left as given
            self.model.to(memory_format=torch.channels_last)

    # -- input ---------------------------------------------------------------------------
    def _batch(self, image: Any) -> tuple[torch.Tensor, bool]:
        if isinstance(image, torch.Tensor):
            arr = image
        else:
            arr = np.asarray(image)
            if arr.dtype != np.uint8:
                raise TypeError(f"image: expected uint8 pixels (H, W, 3), got dtype {arr.dtype}")
            if arr.ndim not in (3, 4) or arr.shape[-1] != 3:
                raise ValueError(f"image: expected (H, W, 3) or (N, H, W, 3) uint8, got shape {arr.shape}")
            arr = torch.from_numpy(np.ascontiguousarray(arr))
        if arr.dtype != torch.uint8:
            raise TypeError(f"image: expected uint8 pixels (H, W, 3), got dtype {arr.dtype}")
        single = arr.ndim == 3
        if single:
            arr = arr[None]
        if arr.ndim != 4 or arr.shape[-1] != 3:
            raise ValueError(f"image: expected (H, W, 3) or (N, H, W, 3) uint8, got shape {tuple(arr.shape)}")
        if self.image_shape is not None and tuple(arr.shape[1:]) != self.image_shape:
            h, w, _ = self.image_shape
            raise ValueError(f"image: the network takes {w}x{h} images, shape ({h}, {w}, 3); got {tuple(arr.shape[1:])}")
        if len(arr) == 0:
            raise ValueError("image: an empty batch")
        return arr, single

    # -- the forward heatmap ---------------------------------------------------------------
    def activations(self, images: torch.Tensor) -> torch.Tensor:
        """The chosen layer's activations (N, C, h, w); the layers after it never run."""
        x = self._normalize(images.permute(0, 3, 1, 2)).contiguous(memory_format=torch.channels_last)
        with torch.inference_mode():
            if not self._generic:
                return self.model.features(x, self.layer)

            def hook(_m: nn.Module, _i: Any, out: torch.Tensor) -> None:
                raise _Stop(out)

            handle = self._module.register_forward_hook(hook)
            try:
                self.model(x)
            except _Stop as stop:
                return stop.output
            finally:
                handle.remove()
            raise ValueError(f"layer {self.layer!r} was never called by the model's forward pass")

    def _raw(self, image: Any) -> tuple[np.ndarray, bool]:
        """Kernel-reduced heatmaps at the layer's resolution, (N, h, w) float32."""
        batch, single = self._batch(image)
        act = self.activations(batch)
        if act.ndim != 4:
            raise ValueError(f"layer {self.layer!r} gives shape {tuple(act.shape)}; a heatmap needs (N, C, h, w)")
        red = act.mean(dim=1) if self.reduce == "mean" else act.amax(dim=1)
        return red.float().numpy(), single

    def _resize(self, m: np.ndarray) -> np.ndarray:
        if m.shape[::-1] == self.out_size:
            return np.ascontiguousarray(m, dtype=np.float32)
        return cv2.resize(m, self.out_size, interpolation=cv2.INTER_LINEAR)

    @staticmethod
    def _unit(m: np.ndarray) -> np.ndarray:
        lo, hi = float(m.min()), float(m.max())
        return (m - lo) / (hi - lo) if hi > lo else np.zeros_like(m)

    def heatmap(self, image: Any) -> np.ndarray:
        """The continuous forward heatmap, min-max normalised to [0, 1] per image, at
        ``out_size``: float32 (height, width), or (N, height, width) for a batch."""
        raw, single = self._raw(image)
        out = np.stack([self._unit(self._resize(m)) for m in raw]).astype(np.float32)
        return out[0] if single else out

    def _binary(self, m: np.ndarray) -> np.ndarray:
        rule = self.binarize
        if rule == "positive":
            std = float(m.std())
            return (m > m.mean()).astype(np.float32) if std > 0 else np.zeros_like(m, np.float32)
        unit = self._unit(m)
        if rule == "fixed":
            return (unit > self.threshold).astype(np.float32)
        u8 = np.round(unit * 255.0).astype(np.uint8)
        if rule == "otsu":
            _, out = cv2.threshold(u8, 0, 1, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
        else:  # adaptive: 1 where above the local Gaussian-weighted mean by `offset` levels
            out = cv2.adaptiveThreshold(u8, 1, cv2.ADAPTIVE_THRESH_GAUSSIAN_C, cv2.THRESH_BINARY, self.block_size, -self.offset)
        return out.astype(np.float32)

    def __call__(self, image: Any) -> np.ndarray:
        """The costmap for ``Mppi.command``: float32 (height, width) of exactly 0 and 1 (or the
        [0, 1] heatmap with ``binarize=None``); a batch gives (N, height, width)."""
        raw, single = self._raw(image)
        maps = []
        for m in raw:
            m = self._resize(m)
            maps.append(self._unit(m) if self.binarize is None else self._binary(m))
        out = np.stack(maps).astype(np.float32, copy=False)
        if self.invert:
            out = 1.0 - out
        return out[0] if single else out

    def __repr__(self) -> str:
        return f"CostmapExtractor(layer={self.layer!r}, reduce={self.reduce!r}, binarize={self.binarize!r}, out_size={self.out_size}{', invert=True' if self.invert else ''})"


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
