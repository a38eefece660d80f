"""Photometric augmentation for imitation training (``airl train --augment``).

Only the look changes: the pixels' brightness, contrast, colour, sharpness and noise, cast
shadows, and (off by default) flat occluders over random rectangles. Nothing moves, so the expert's label of a frame stays its label, and the
input is still only the training track's images. It runs on a training batch alone; the
network never holds it, so validation, export and inference see the images as they are.

Each batch's draws come from a ``torch.Generator`` seeded by the caller (training seeds it
from ``(seed, epoch, step)``), so a run and its resumption augment identically.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import torch
import torch.nn.functional as F

from airl import _check

#: The largest Gaussian blur sigma (pixels) the 7-tap kernel holds without truncating much.
MAX_BLUR = 2.0
#: Cast shadows per image at most; each is drawn with probability ``shadows``.
MAX_SHADOWS = 3
#: Occluders per image at most; each is drawn with probability ``erase``.
MAX_ERASE = 2


@dataclass(frozen=True)
class Augment:
    """The strength of each change; 0 turns it off. Factors are drawn uniformly per image.

    - ``brightness``: pixels scaled by a factor in [1 - b, 1 + b];
    - ``contrast``: the deviation from the image's mean scaled by [1 - c, 1 + c];
    - ``saturation``: the deviation from grey scaled by [1 - s, 1 + s];
    - ``hue``: the colours rotated about the grey axis by up to ``hue`` of a full turn;
    - ``blur``: a Gaussian blur of sigma up to ``blur`` pixels (at most ``MAX_BLUR``);
    - ``noise``: Gaussian pixel noise of standard deviation up to ``noise`` (of full scale);
    - ``shadows``: the probability of each of up to ``MAX_SHADOWS`` soft elliptical shadows
      (blobs and long bars, like trees and poles), each darkening by up to ``shadow_depth``;
    - ``erase``: the probability of each of up to ``MAX_ERASE`` occluders (random erasing,
      Zhong et al. 2020): a rectangle a tenth to half of the image's width and height, at
      a uniform place, painted one uniform random colour. It hides a part of one cue (a
      stretch of A's border tubes, say) so that the label must come from the others as
      well. Off by default, so the recipes of the bundled networks are unchanged; drawn
      after everything else, so a setting without it draws what it drew before.
    """

    brightness: float = 0.4
    contrast: float = 0.5
    saturation: float = 0.5
    hue: float = 0.1
    blur: float = 1.2
    noise: float = 0.04
    shadows: float = 0.5
    shadow_depth: float = 0.6
    erase: float = 0.0

    def __post_init__(self) -> None:
        bounds = {"brightness": 0.95, "contrast": 0.95, "saturation": 1.0, "hue": 0.5, "blur": MAX_BLUR, "noise": 0.5,
                  "shadows": 1.0, "shadow_depth": 0.95, "erase": 1.0}
        for name, hi in bounds.items():
            object.__setattr__(self, name, _check.real(getattr(self, name), f"augment {name}", 0.0, hi))

    @classmethod
    def from_dict(cls, d: dict | None) -> "Augment":
        """From ``TrainConfig.augment`` (a dict of the fields to change; ``{}`` is the
        defaults). An unknown key is a ValueError naming the known ones."""
        if not isinstance(d, dict):
            raise TypeError(f"augment: expected a dict of settings, got {type(d).__name__}")
        known = [f.name for f in fields(cls)]
        unknown = sorted(set(d) - set(known))
        if unknown:
            raise ValueError(f"augment: unknown settings {unknown}; expected keys among {', '.join(known)}")
        return cls(**d)

    def to_dict(self) -> dict:
        return asdict(self)

    def __call__(self, images: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        """A batch of uint8 (N, H, W, 3) images -> the augmented batch, uint8 of the same
        shape; the draws come from ``generator`` alone."""
        if not isinstance(images, torch.Tensor) or images.dtype != torch.uint8 or images.ndim != 4 or images.shape[-1] != 3:
            raise ValueError(f"images: expected a uint8 tensor (N, H, W, 3), got {getattr(images, 'dtype', type(images).__name__)} "
                             f"{tuple(getattr(images, 'shape', ()))}")
        n, h, w, _ = images.shape
        g = generator

        def uniform(lo: float, hi: float, *shape: int) -> torch.Tensor:
            return lo + (hi - lo) * torch.rand(n, *shape, generator=g)

        x = images.permute(0, 3, 1, 2).float() * (1.0 / 255.0)  # N, 3, H, W in [0, 1]
        if self.shadows > 0:
            x = x * self._shadow_mask(n, h, w, g)
        if self.brightness > 0:
            x = x * uniform(1 - self.brightness, 1 + self.brightness, 1, 1, 1)
        if self.contrast > 0:
            mean = x.mean(dim=(1, 2, 3), keepdim=True)
            x = mean + (x - mean) * uniform(1 - self.contrast, 1 + self.contrast, 1, 1, 1)
        if self.saturation > 0 or self.hue > 0:
            x = self._colour(x, uniform(1 - self.saturation, 1 + self.saturation), uniform(-self.hue, self.hue))
        if self.blur > 0:
            x = self._blur(x, uniform(0.0, self.blur))
        if self.noise > 0:
            x = x + torch.randn(x.shape, generator=g) * uniform(0.0, self.noise, 1, 1, 1)
        if self.erase > 0:
            x = self._erase(x, g)
        out = (x.clamp(0.0, 1.0) * 255.0).round().to(torch.uint8)
        return out.permute(0, 2, 3, 1).contiguous()

    def _shadow_mask(self, n: int, h: int, w: int, g: torch.Generator) -> torch.Tensor:
        """(N, 1, H, W) factors in (0, 1]: up to ``MAX_SHADOWS`` soft ellipses per image,
        centred on the lower part of the image (the ground), drawn at a quarter of the
        resolution (a shadow is smooth) and upsampled."""
        k = MAX_SHADOWS
        full = (h, w)
        h, w = max(1, h // 4), max(1, w // 4)
        r = torch.rand(n, k, 7, generator=g)
        on = (r[..., 0] < self.shadows).float()
        cy, cx = (0.5 + 0.6 * r[..., 1]) * h, r[..., 2] * w
        # Semi-axes from a tenth of the width to a whole width: round blobs to long bars.
        a = (0.1 + 0.9 * r[..., 3]) * w
        b = (0.04 + 0.3 * r[..., 4]) * w
        angle = r[..., 5] * math.pi
        depth = self.shadow_depth * (0.3 + 0.7 * r[..., 6]) * on
        ys = torch.arange(h, dtype=torch.float32).view(1, 1, h, 1) + 0.5
        xs = torch.arange(w, dtype=torch.float32).view(1, 1, 1, w) + 0.5
        dy, dx = ys - cy[..., None, None], xs - cx[..., None, None]
        cos, sin = torch.cos(angle)[..., None, None], torch.sin(angle)[..., None, None]
        u = (dx * cos + dy * sin) / a[..., None, None]
        v = (-dx * sin + dy * cos) / b[..., None, None]
        inside = torch.sigmoid((1.0 - torch.sqrt(u * u + v * v)) * 8.0)  # soft edge (penumbra)
        lit = torch.prod(1.0 - depth[..., None, None] * inside, dim=1)
        return F.interpolate(lit[:, None], size=full, mode="bilinear", align_corners=False)

    def _erase(self, x: torch.Tensor, g: torch.Generator) -> torch.Tensor:
        """Up to ``MAX_ERASE`` rectangles per image, each present with probability
        ``erase``, painted a uniform random colour."""
        n, _, h, w = x.shape
        r = torch.rand(n, MAX_ERASE, 8, generator=g)
        on = r[..., 0] < self.erase
        half_w, half_h = (0.1 + 0.4 * r[..., 1]) * w / 2, (0.1 + 0.4 * r[..., 2]) * h / 2
        cx, cy = r[..., 3] * w, r[..., 4] * h
        colour = r[..., 5:8]  # N, K, 3
        xs = torch.arange(w, dtype=torch.float32).view(1, 1, 1, w) + 0.5
        ys = torch.arange(h, dtype=torch.float32).view(1, 1, h, 1) + 0.5
        inside = ((xs - cx[..., None, None]).abs() <= half_w[..., None, None]) & \
                 ((ys - cy[..., None, None]).abs() <= half_h[..., None, None]) & on[..., None, None]  # N, K, H, W
        for k in range(MAX_ERASE):  # later occluders lie over earlier ones
            m = inside[:, k, None]
            x = torch.where(m, colour[:, k, :, None, None], x)
        return x

    @staticmethod
    def _colour(x: torch.Tensor, saturation: torch.Tensor, hue: torch.Tensor) -> torch.Tensor:
        """Saturation about each pixel's grey, then a rotation of the chroma by ``hue`` turns
        (in YIQ, where the grey axis is Y)."""
        to_yiq = torch.tensor([[0.299, 0.587, 0.114], [0.596, -0.274, -0.322], [0.211, -0.523, 0.312]])
        from_yiq = torch.linalg.inv(to_yiq)
        theta = hue * (2 * math.pi)
        c, s = torch.cos(theta) * saturation, torch.sin(theta) * saturation
        one, zero = torch.ones_like(c), torch.zeros_like(c)
        rot = torch.stack([torch.stack([one, zero, zero], -1), torch.stack([zero, c, -s], -1), torch.stack([zero, s, c], -1)], -2)
        m = from_yiq @ rot @ to_yiq  # N, 3, 3
        return torch.bmm(m, x.reshape(x.shape[0], 3, -1)).reshape(x.shape)

    @staticmethod
    def _blur(x: torch.Tensor, sigma: torch.Tensor) -> torch.Tensor:
        """A separable 7-tap Gaussian per image (sigma near 0 leaves the image as it is)."""
        n, c, h, w = x.shape
        taps = torch.arange(-3, 4, dtype=torch.float32)
        kernel = torch.exp(-0.5 * (taps[None] / sigma.clamp_min(1e-3)[:, None]) ** 2)
        kernel = (kernel / kernel.sum(dim=1, keepdim=True)).repeat_interleave(c, 0)  # N*3, 7
        y = x.reshape(1, n * c, h, w)
        y = F.conv2d(F.pad(y, (3, 3, 0, 0), mode="replicate"), kernel.view(n * c, 1, 1, 7), groups=n * c)
        y = F.conv2d(F.pad(y, (0, 0, 3, 3), mode="replicate"), kernel.view(n * c, 1, 7, 1), groups=n * c)
        return y.reshape(n, c, h, w)


def parse_augment(items: list[str]) -> dict:
    """``["blur=0", "hue=0.2"]`` (``airl train --augment``) -> ``TrainConfig.augment``."""
    known = [f.name for f in fields(Augment)]
    out: dict = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or key not in known:
            raise ValueError(f"augment {item!r}: expected KEY=VALUE with KEY one of {', '.join(known)}")
        try:
            out[key] = float(value)
        except ValueError:
            raise ValueError(f"augment {item!r}: {value!r} is not a number") from None
    Augment.from_dict(out)
    return out


def batch_generator(seed: int, epoch: int, step: int) -> torch.Generator:
    """The generator of one training batch's augmentation: a function of the run's seed, the
    epoch and the step, so a resumed run draws what the uninterrupted one drew."""
    return torch.Generator().manual_seed(((seed * 1_000_003 + epoch) * 1_000_003 + step) % (2**63))
