"""The AIRL costmap: the forward heatmap of a middle layer of the imitation network.

The image runs through the network only up to ``layer``; the activations are averaged over
the kernels, resized to the costmap size and binarised: 1 = cost (white), 0 = drivable
(black). No costmap label is ever used.

The extractor works on its own copy of a model it is given, so the caller's model keeps its
mode (``training``), its memory format and its later updates to itself.
"""

from __future__ import annotations

import copy
from typing import Any, Callable

import cv2
import numpy as np
import torch
from torch import nn

from airl import IMAGE_HEIGHT, IMAGE_WIDTH, _check, settings
from airl.learning.binarize import BINARIZE, BINARIZE_RULES, clear_islands, polarity, unit
from airl.learning.network import DEPTHS, LAYERS, PanNet
from airl.learning.pretrained import load_model
from airl.learning.runtime import RUNTIMES, OrtTaps

#: How a layer's kernels become one heatmap (``reduce=``): the paper's mean, the max, the mean
#: weighted by each kernel's share in the network's decision (``kernel_weights``), and
#: VisualBackProp (Bojarski et al., ICRA 2018).
REDUCE = ("mean", "max", "weighted", "vbp")
#: A per-pixel baseline taken off the kernel-mean heatmap (``baseline=``), measured once over
#: training frames (``heatmap_baseline``): none (the paper), its mean subtracted, or the
#: difference divided by its standard deviation (a per-pixel z-score). What it takes off is
#: what every frame has, the zero padding's frame first among it.
BASELINE = ("none", "subtract", "standardise")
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
      (= pool3); or two or more joined by ``+`` (``"conv4+pool3"``, the frozen layers before round 3 of docs/research/looks.md,
      a PanNet only): each layer's kernel-reduced heatmap is resized and divided by its own
      per-image standard deviation, and the average is the heatmap.
    - ``reduce``: ``"mean"`` over kernels (the paper) or ``"max"``; ``"weighted"``: the mean
      weighted per kernel by ``kernel_weights`` (a ``{layer: weights}`` mapping, by default the
      network's own, stored in its checkpoint's JSON by ``airl kernel-weights``: the Taylor
      criterion, ``kernel_weights``); ``"vbp"``: VisualBackProp, a PanNet only: each conv
      layer's post-ReLU kernel mean, from ``layer`` down to conv1, the deeper map upsampled
      and multiplied into the next shallower one, so only what deep layers confirm remains
      (one layer, not joined ones).
    - ``baseline``: ``"none"`` (the paper's), ``"subtract"`` or ``"standardise"``: each layer's
      kernel mean less its per-pixel mean over training frames, and for ``standardise`` divided
      by the per-pixel standard deviation, before the resize (``reduce="mean"`` only). The
      maps are ``heatmap_baseline`` (``{layer: {"mean": rows, "std": rows}}`` at the layer's
      resolution), by default the network's own, stored in its checkpoint's JSON by
      ``airl heatmap-baseline``.
    - ``binarize``:
      - ``"positive"``: 1 where the standardised heatmap is > 0 (above its per-image mean),
        the project's reading of the paper's "activation > 0";
      - ``"literal"``: 1 where the kernel-reduced activation itself is > 0, the paper's
        words taken literally (after a ReLU nearly every pixel is > 0: see the README);
      - ``"adaptive"``: OpenCV's adaptive Gaussian threshold (``block_size``, ``offset``);
      - ``"otsu"``: Otsu's threshold (two classes, the split chosen per image);
      - ``"triangle"``: OpenCV's triangle threshold (per image, for a peak with a long
        bright tail: a few border pixels over a wide dim road);
      - ``"fixed"``: the [0, 1] heatmap > ``threshold``;
      - ``None``: no binarisation; the call returns the [0, 1] heatmap.
    - ``invert``: ``True``: the costmap is 1 minus the map, for a network whose kernels
      respond to the road it follows rather than to its boundaries (the paper's premise,
      which holds on this project's tracks; ``cost_sign`` reads it off demonstrations);
      ``"auto"``: per image, the map is inverted when it marks most of ``ahead`` as cost
      (a bool (H, W) mask at ``out_size`` of pixels known to be free; by default
      ``ground_patch`` of the default camera, the road just ahead of the car), for looks
      where the right polarity changes from one episode to the next.
    - ``border``: the heatmap's outer ``border`` pixels (at ``out_size``) are replaced by the
      nearest pixel inside, before binarisation: the convolutions' zero padding draws a
      frame along the image's edges that no look has.
    - ``islands``: after binarisation and ``invert``, cost components (8-connected) of at most ``islands``
      pixels that touch none of the image's left, right and top edges are cleared: ground
      off the track reaches the image's sides or the horizon, a false blob on the road does
      not. 0 (the default) keeps every pixel; a continuous map (``binarize=None``) is left
      as it is.
    - ``out_size``: (width, height) of the costmap, which must be the camera's image size for
      ``Mppi``; by default a PanNet's input size (a 96x96 network gives a 96x96 costmap), else
      the camera's.
    """

    def __init__(
        self,
        model_or_checkpoint: Any = "pretrained",
        layer: str = settings.AIRL_LAYER,
        reduce: str = settings.AIRL_REDUCE,
        binarize: str | None = settings.AIRL_BINARIZE,
        out_size: tuple[int, int] | None = None,
        threshold: float = 0.5,
        block_size: int = 31,
        offset: float = 8.0,
        normalize: Callable[[torch.Tensor], torch.Tensor] | None = None,
        threads: int | None = None,
        invert: bool | str = False,
        ahead: Any = None,
        border: int = settings.AIRL_BORDER,
        islands: int = settings.AIRL_ISLANDS,
        kernel_weights: Any = None,
        baseline: str = settings.AIRL_BASELINE,
        heatmap_baseline: Any = None,
        runtime: str = settings.AIRL_RUNTIME,
    ):
        model = load_model(model_or_checkpoint)
        # A copy: eval mode and channels-last are set on it, never on the caller's model.
        self.model = copy.deepcopy(model) if model is model_or_checkpoint else model
        if not isinstance(layer, str) or not layer:
            raise TypeError(f"layer: expected a layer name, got {layer!r}")
        self.layers = tuple(DEPTHS.get(part, part) for part in layer.split("+"))
        self.layer = "+".join(self.layers)
        self._generic = not isinstance(self.model, PanNet)
        if self._generic and len(self.layers) > 1:
            raise ValueError(f"layer {layer!r}: layers joined by '+' need a PanNet")
        if len(set(self.layers)) != len(self.layers):
            raise ValueError(f"layer {layer!r}: names a layer twice")
        if self._generic:
            modules = dict(self.model.named_modules())
            if self.layer not in modules or not self.layer:
                raise ValueError(f"layer {layer!r}: the model has no such submodule; it has {', '.join(n for n in modules if n)}")
            self._module = modules[self.layer]
            self._normalize = normalize or (lambda x: x.float() * (1.0 / 255.0))
            self.image_shape = None
        else:
            bad = [n for n in self.layers if n not in LAYERS]
            if bad:
                raise ValueError(f"layer {layer!r}: unknown {bad[0]!r}; choose from {', '.join(LAYERS)} or the depths {', '.join(DEPTHS)}, "
                                 "alone or joined by '+'")
            self._normalize = normalize or self.model.normalize
            self.image_shape = (self.model.config.height, self.model.config.image_width, 3)
        if reduce not in REDUCE:
            raise ValueError(f"reduce: expected one of {', '.join(REDUCE)}, got {reduce!r}")
        if reduce == "vbp":
            if self._generic or len(self.layers) > 1:
                raise ValueError(f"reduce='vbp' needs a PanNet and one layer, got layer {self.layer!r}")
            deepest = LAYERS.index(self.layers[0])
            # VisualBackProp's chain: every conv at or above the layer, and the layer itself.
            self._chain = tuple(n for n in LAYERS[: deepest + 1] if n.startswith("conv") or n == self.layers[0])
        self._kernel_weights = None
        if reduce == "weighted":
            self._kernel_weights = self._weights_for(kernel_weights)
        elif kernel_weights is not None:
            raise ValueError("kernel_weights: are what reduce='weighted' reads; give reduce='weighted' with them")
        if baseline not in BASELINE:
            raise ValueError(f"baseline: expected one of {', '.join(BASELINE)}, got {baseline!r}")
        self.baseline, self._baseline = baseline, None
        if baseline != "none":
            if reduce != "mean":
                raise ValueError(f"baseline={baseline!r}: the baseline is of the kernel mean; give reduce='mean', not {reduce!r}")
            self._baseline = self._baseline_for(heatmap_baseline)
        elif heatmap_baseline is not None:
            raise ValueError("heatmap_baseline: is what baseline='subtract' or 'standardise' reads; give baseline with it")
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
        self.border = _check.integer(border, "border", 0, (min(out_size) - 1) // 2)
        self.islands = _check.integer(islands, "islands", 0, out_size[0] * out_size[1])
        invert, self._ahead = polarity(invert, ahead, out_size)
        self.reduce, self.binarize, self.out_size, self.invert = reduce, binarize, out_size, invert
        self.threshold, self.block_size, self.offset = threshold, block_size, offset
        if threads is not None:
            torch.set_num_threads(_check.threads(threads))
        self.model.eval()
        if not self._generic:  # channels-last convs are faster on CPU; a foreign model is left as given
            self.model.to(memory_format=torch.channels_last)
        if runtime not in RUNTIMES:
            raise ValueError(f"runtime: expected one of {', '.join(RUNTIMES)}, got {runtime!r}")
        self.runtime, self._ort = runtime, None
        if runtime == "onnxruntime":
            if self._generic:
                raise ValueError("runtime='onnxruntime': exports a PanNet's layers; a model of one's own runs in torch (runtime='torch')")
            # Its threads: the extractor's, else torch's count now (one in the experiment's workers).
            self._ort = OrtTaps(self.model, self._chain if reduce == "vbp" else self.layers, self.image_shape,
                                torch.get_num_threads() if threads is None else threads)

    @property
    def ahead(self) -> np.ndarray | None:
        """The patch ``invert='auto'`` reads as free road (None without ``invert='auto'``)."""
        return self._ahead

    @property
    def settings(self) -> dict[str, Any]:
        """The settings in force, as ``--set extractor.KEY`` names them."""
        return {k: getattr(self, k) for k in ("layer", "binarize", "border", "islands", "reduce", "baseline", "invert", "runtime")}

    def _weights_for(self, given: Any) -> dict[str, torch.Tensor]:
        if given is None:
            given = getattr(self.model, "info", {}).get("kernel_weights")
            if given is None:
                raise ValueError("kernel_weights: reduce='weighted' needs them; this network has none stored "
                                 "(airl kernel-weights writes them into a checkpoint's JSON)")
        if not isinstance(given, dict):
            raise TypeError(f"kernel_weights: expected a mapping of layer to weights, got {type(given).__name__}")
        out = {}
        for name in self.layers:
            if name not in given:
                raise ValueError(f"kernel_weights: no weights for layer {name!r} (it has {', '.join(map(str, given)) or 'none'})")
            w = np.asarray(given[name], dtype=np.float64)
            if w.ndim != 1 or not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
                raise ValueError(f"kernel_weights[{name!r}]: expected finite, non-negative weights per kernel, not all 0")
            out[name] = torch.from_numpy((w / w.sum()).astype(np.float32)).view(1, -1, 1, 1)
        return out

    def _baseline_for(self, given: Any) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        if given is None:
            given = getattr(self.model, "info", {}).get("heatmap_baseline")
            if given is None:
                raise ValueError(f"heatmap_baseline: baseline={self.baseline!r} needs it; this network has none stored "
                                 "(airl heatmap-baseline writes it into a checkpoint's JSON)")
        if not isinstance(given, dict):
            raise TypeError(f"heatmap_baseline: expected a mapping of layer to its mean and std, got {type(given).__name__}")
        out = {}
        for name in self.layers:
            entry = given.get(name)
            if not isinstance(entry, dict) or "mean" not in entry or "std" not in entry:
                raise ValueError(f"heatmap_baseline: no mean and std for layer {name!r} (it has {', '.join(map(str, given)) or 'none'})")
            mean, std = (np.asarray(entry[k], dtype=np.float64) for k in ("mean", "std"))
            if mean.ndim != 2 or mean.shape != std.shape or not (np.all(np.isfinite(mean)) and np.all(np.isfinite(std))) \
                    or np.any(std < 0):
                raise ValueError(f"heatmap_baseline[{name!r}]: expected finite (h, w) mean and non-negative std of one shape, "
                                 f"got {mean.shape} and {std.shape}")
            # A pixel that never varies (std 0) is divided by a floor, not by zero: a thousandth
            # of the layer's typical spread.
            floor = max(float(std.mean()) * 1e-3, 1e-12)
            out[name] = (mean.astype(np.float32), np.maximum(std, floor).astype(np.float32))
        return out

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
            # A read-only frame (a memory-mapped dataset's) is copied: torch warns on one it cannot own.
            arr = torch.from_numpy(np.require(arr, requirements="CW"))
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
    def activations(self, images: torch.Tensor) -> torch.Tensor | list[torch.Tensor]:
        """The chosen layer's activations (N, C, h, w), or a list of them for layers joined by
        ``+``; the layers after the deepest never run."""
        x = self._normalize(images.permute(0, 3, 1, 2)).contiguous(memory_format=torch.channels_last)
        with torch.inference_mode():
            if self._ort is not None:
                out = self._ort(x)
                return out if self.reduce == "vbp" or len(self.layers) > 1 else out[0]
            if not self._generic:
                if self.reduce == "vbp":
                    return self.model.taps(x, self._chain)
                if len(self.layers) > 1:
                    return self.model.taps(x, self.layers)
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
        """Kernel-reduced heatmaps (N, h, w) float32: at the layer's resolution, or for joined
        layers their scale-free average at ``out_size``."""
        batch, single = self._batch(image)
        acts = self.activations(batch)
        if self.reduce == "vbp":
            return self._visual_backprop(acts), single
        reds = []
        for name, act in zip(self.layers, acts if isinstance(acts, list) else [acts]):
            if act.ndim != 4:
                raise ValueError(f"layer {name!r} gives shape {tuple(act.shape)}; a heatmap needs (N, C, h, w)")
            if self.reduce == "weighted":
                w = self._kernel_weights[name]
                if w.shape[1] != act.shape[1]:
                    raise ValueError(f"kernel_weights[{name!r}]: {w.shape[1]} weights for {act.shape[1]} kernels")
                red = (act * w).sum(dim=1)
            else:
                red = act.mean(dim=1) if self.reduce == "mean" else act.amax(dim=1)
            red = red.float().numpy()
            if self._baseline is not None:
                mean, std = self._baseline[name]
                if mean.shape != red.shape[1:]:
                    raise ValueError(f"heatmap_baseline[{name!r}]: measured at {mean.shape}, the layer gives {red.shape[1:]}")
                red = red - mean
                if self.baseline == "standardise":
                    red = red / std
            reds.append(red)
        if len(reds) == 1:
            return reds[0], single
        # Each depth divided by its own spread, so none outweighs the others by its scale; the
        # sign is kept, so "literal" still reads the activations' own sign.
        def scale_free(m: np.ndarray) -> np.ndarray:
            spread = float(m.std())
            return m / spread if spread > 0 else np.zeros_like(m)

        maps = [sum(scale_free(self._resize(m)) for m in per_layer) / len(per_layer) for per_layer in zip(*reds)]
        return np.stack(maps).astype(np.float32), single

    def _visual_backprop(self, acts: list[torch.Tensor]) -> np.ndarray:
        """VisualBackProp's mask (N, h, w) at the shallowest conv's resolution."""
        means = [a.mean(dim=1, keepdim=True).float() for a in acts]
        mask = means[-1]
        for m in reversed(means[:-1]):
            if mask.shape[-2:] != m.shape[-2:]:
                mask = torch.nn.functional.interpolate(mask, size=m.shape[-2:], mode="bilinear", align_corners=False)
            mask = mask * m
        return mask[:, 0].numpy()

    def _resize(self, m: np.ndarray) -> np.ndarray:
        if m.shape[::-1] == self.out_size:
            return np.ascontiguousarray(m, dtype=np.float32)
        return cv2.resize(m, self.out_size, interpolation=cv2.INTER_LINEAR)

    def _framed(self, m: np.ndarray) -> np.ndarray:
        """A heatmap at ``out_size`` with its outer ``border`` pixels from the nearest inside."""
        b = self.border
        m = self._resize(m)
        if b == 0:
            return m
        return cv2.copyMakeBorder(np.ascontiguousarray(m[b:-b, b:-b]), b, b, b, b, cv2.BORDER_REPLICATE)

    def heatmap(self, image: Any) -> np.ndarray:
        """The continuous forward heatmap, min-max normalised to [0, 1] per image, at
        ``out_size``: float32 (height, width), or (N, height, width) for a batch."""
        raw, single = self._raw(image)
        out = np.stack([unit(self._framed(m)) for m in raw]).astype(np.float32)
        return out[0] if single else out

    def _binary(self, m: np.ndarray) -> np.ndarray:
        return BINARIZE_RULES[self.binarize](m, self)

    def __call__(self, image: Any) -> np.ndarray:
        """The costmap for ``Mppi.command``: float32 (height, width) of exactly 0 and 1 (or the
        [0, 1] heatmap with ``binarize=None``); a batch gives (N, height, width)."""
        raw, single = self._raw(image)
        maps = []
        for m in raw:
            m = self._framed(m)
            maps.append(unit(m) if self.binarize is None else self._binary(m))
        out = np.stack(maps).astype(np.float32, copy=False)
        if self.invert is True:
            out = 1.0 - out
        elif self.invert == "auto":
            # A binary map that marks most of the free patch as cost has the wrong polarity; a
            # continuous one, where the patch is brighter than the image's mean.
            patch = out[:, self._ahead].mean(axis=1)
            flip = patch > (0.5 if self.binarize is not None else out.mean(axis=(1, 2)))
            out[flip] = 1.0 - out[flip]
        if self.islands and self.binarize is not None:  # of the cost, so after the polarity
            out = np.stack([clear_islands(m, self.islands) for m in out])
        return out[0] if single else out

    def __repr__(self) -> str:
        return (f"CostmapExtractor(layer={self.layer!r}, reduce={self.reduce!r}, binarize={self.binarize!r}, out_size={self.out_size}"
                f"{f', invert={self.invert!r}' if self.invert else ''}{f', border={self.border}' if self.border else ''}"
                f"{f', islands={self.islands}' if self.islands else ''}{f', baseline={self.baseline!r}' if self._baseline else ''})")
