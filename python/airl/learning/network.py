"""The end-to-end imitation network of Pan et al. (RSS 2018), as in ACDSLab's public Keras
code (``imitation_learning_autorally/scripts/nn.py``), with a width multiplier.

Image branch: six 3x3 'same' convs with ReLU in three blocks, each block ending in a 2x2
max-pool; then FC 512 (dropout 0.5) and FC 256 (dropout 0.25). Wheel-speed branch: FC 64
(on AutoRally's 4 wheel speeds; ``NetConfig.speed_inputs`` sets the width for another car).
Head: the two branches concatenated, FC 128 (dropout 0.25), FC 2, linear. No batch norm.

Outputs are ``[throttle, steering]`` (the order of ``Mppi.command`` and the datasets; Pan's
code emits ``[steering, throttle]``). The head is linear, as in Pan; ``predict`` clips to
[-1, 1] for driving.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import cv2
import numpy as np
import torch
from torch import nn

from airl import IMAGE_HEIGHT, IMAGE_WIDTH, _check
from airl.data.format import MAX_SPEED_INPUTS

#: The image layers in order; any can end a truncated forward pass.
LAYERS = ("conv1", "conv2", "pool1", "conv3", "conv4", "pool2", "conv5", "conv6", "pool3")
#: The paper's three heatmap depths (one per max-pool block) and the layer giving each.
#: 40x32 is conv6, the paper's "128 kernels at 40x32".
DEPTHS = {"80x64": "conv4", "40x32": "conv6", "20x16": "pool3"}
#: Width presets: ``paper`` is Pan's network; ``cpu`` fits the 50 Hz loop on a laptop CPU.
PRESETS = {"paper": 1.0, "cpu": 0.25}


@dataclass(frozen=True)
class NetConfig:
    """Everything that fixes the network's tensors and its input normalisation."""

    width: float = 1.0
    height: int = IMAGE_HEIGHT
    image_width: int = IMAGE_WIDTH
    #: Image normalisation: (pixel / 255 - mean) / std, per channel.
    mean: tuple[float, float, float] = (0.5, 0.5, 0.5)
    std: tuple[float, float, float] = (0.25, 0.25, 0.25)
    #: Wheel speeds (rad/s) are multiplied by this: about 1 at 5 m/s.
    speed_scale: float = 0.02
    #: The width of the speed input: AutoRally's 4 wheel speeds (FL FR RL RR), or another
    #: car's sensors (training takes it from the data).
    speed_inputs: int = 4

    def __post_init__(self) -> None:
        _check.real(self.width, "width", 0.0, 4.0, lo_open=True)
        # The image sizes bound the first fully connected layer (its inputs grow with them).
        _check.integer(self.height, "height", 8, 1024)
        _check.integer(self.image_width, "image_width", 8, 1024)
        if self.height % 8 or self.image_width % 8:
            raise ValueError(f"image size: expected multiples of 8 (three 2x2 pools), got {self.image_width}x{self.height}")
        for name in ("mean", "std"):
            v = getattr(self, name)
            if not (isinstance(v, tuple) and len(v) == 3):
                raise ValueError(f"{name}: expected three numbers (R, G, B), got {v!r}")
            for i, x in enumerate(v):
                _check.real(x, f"{name}[{i}]", -10.0 if name == "mean" else 1e-6, 10.0)
        _check.real(self.speed_scale, "speed_scale", 1e-6, 100.0)
        _check.integer(self.speed_inputs, "speed_inputs", 1, MAX_SPEED_INPUTS)

    def channels(self, n: int) -> int:
        return max(1, round(n * self.width))

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "NetConfig":
        if not isinstance(d, dict):
            raise TypeError(f"network config: expected a dict, got {type(d).__name__}")
        known = set(cls.__dataclass_fields__)
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"network config: unknown keys {sorted(unknown)}")
        d = {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}
        return cls(**d)

    @classmethod
    def preset(cls, name: str) -> "NetConfig":
        if name not in PRESETS:
            raise ValueError(f"unknown preset {name!r}; choose from {', '.join(PRESETS)}")
        return cls(width=PRESETS[name])


class MaxPool2x2(nn.MaxPool2d):
    """``nn.MaxPool2d(2)`` that, where no gradient is wanted and the input is channels-last
    with even sizes, takes two elementwise maxima over views instead: the same bits (a
    maximum is exact) without computing the indices (``benches/costmap_stage.py`` times it).
    With a gradient it is the plain pool, whose backward LRP and training use."""

    def __init__(self) -> None:
        super().__init__(2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if (torch.is_grad_enabled() and x.requires_grad) or x.ndim != 4 or x.shape[2] % 2 or x.shape[3] % 2 \
                or not x.is_contiguous(memory_format=torch.channels_last):
            return super().forward(x)
        n, c, h, w = x.shape
        rows = x.permute(0, 2, 3, 1).reshape(n, h // 2, 2, w // 2, 2 * c)
        cols = torch.maximum(rows[:, :, 0], rows[:, :, 1]).view(n, h // 2, w // 2, 2, c)
        return torch.maximum(cols[:, :, :, 0], cols[:, :, :, 1]).permute(0, 3, 1, 2)


class PanNet(nn.Module):
    """Image (uint8 or normalised float, NCHW) plus the speed input (N, ``speed_inputs``;
    AutoRally's 4 wheel speeds) -> [throttle, steering]."""

    def __init__(self, config: NetConfig | None = None):
        super().__init__()
        if config is not None and not isinstance(config, NetConfig):
            raise TypeError(f"config: expected a NetConfig, got {type(config).__name__}")
        self.config = config = config or NetConfig()
        c = config.channels
        self.conv1 = nn.Conv2d(3, c(32), 3, padding=1)
        self.conv2 = nn.Conv2d(c(32), c(32), 3, padding=1)
        self.pool1 = MaxPool2x2()
        self.conv3 = nn.Conv2d(c(32), c(64), 3, padding=1)
        self.conv4 = nn.Conv2d(c(64), c(64), 3, padding=1)
        self.pool2 = MaxPool2x2()
        self.conv5 = nn.Conv2d(c(64), c(128), 3, padding=1)
        self.conv6 = nn.Conv2d(c(128), c(128), 3, padding=1)
        self.pool3 = MaxPool2x2()
        flat = c(128) * (config.height // 8) * (config.image_width // 8)
        self.fc1 = nn.Linear(flat, c(512))
        self.drop1 = nn.Dropout(0.5)
        self.fc2 = nn.Linear(c(512), c(256))
        self.drop2 = nn.Dropout(0.25)
        self.speed_fc = nn.Linear(config.speed_inputs, c(64))
        self.fc3 = nn.Linear(c(256) + c(64), c(128))
        self.drop3 = nn.Dropout(0.25)
        self.out = nn.Linear(c(128), 2)
        self.register_buffer("mean", torch.tensor(config.mean).view(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor(config.std).view(1, 3, 1, 1), persistent=False)

    def normalize(self, images: torch.Tensor) -> torch.Tensor:
        """uint8 NCHW (or NHWC) pixels -> the float input of conv1; float input passes as is.
        Pixels in CPU memory laid out NHWC (a camera frame's layout) are looked up in
        ``input_table``: the same bits in one pass instead of four."""
        if images.dtype == torch.uint8:
            if images.shape[-1] == 3 and images.shape[1] != 3:
                images = images.permute(0, 3, 1, 2)
            nhwc = images.permute(0, 2, 3, 1) if images.ndim == 4 else None
            if nhwc is not None and images.shape[1] == 3 and images.device.type == self.mean.device.type == "cpu" \
                    and nhwc.is_contiguous() and images.numel():
                n, _, h, w = images.shape
                table = self.input_table().numpy().reshape(1, 256, 3)
                out = cv2.LUT(nhwc.numpy().reshape(n * h, w, 3), table)
                return torch.from_numpy(out).view(n, h, w, 3).permute(0, 3, 1, 2)
            images = self._arithmetic(images)
        return images

    def _arithmetic(self, images: torch.Tensor) -> torch.Tensor:
        return (images.float() * (1.0 / 255.0) - self.mean) / self.std

    def input_table(self) -> torch.Tensor:
        """``normalize``'s value of every uint8 level in each channel, (256, 3) float32, made by
        its own arithmetic (exact per element), so a lookup in it gives the same bits."""
        key = (self.mean.device, self.mean.data_ptr(), self.mean._version, self.std.data_ptr(), self.std._version)
        if getattr(self, "_table_key", None) != key:
            levels = torch.arange(256, dtype=torch.uint8, device=self.mean.device).view(1, 1, 256, 1).expand(1, 3, 256, 1)
            self._table = self._arithmetic(levels)[0, :, :, 0].t().contiguous()
            self._table_key = key
        return self._table

    def features(self, images: torch.Tensor, until: str = "conv6") -> torch.Tensor:
        """The image branch up to and including layer ``until`` (post-ReLU for convs); the
        layers after it are never run."""
        return self.taps(images, (until,))[0]

    def taps(self, images: torch.Tensor, layers: tuple[str, ...]) -> list[torch.Tensor]:
        """The outputs of several image layers in one pass, in the order of ``layers``; the
        pass stops at the deepest of them."""
        unknown = [n for n in layers if n not in LAYERS]
        if unknown or not layers:
            raise ValueError(f"unknown layer {unknown[0] if unknown else None!r}; layers are {', '.join(LAYERS)}")
        deepest = max(LAYERS.index(n) for n in layers)
        x, out = self.normalize(images), {}
        for name in LAYERS[: deepest + 1]:
            layer = getattr(self, name)
            # In place: the conv's output is fresh and nothing else holds it; the same bits
            # with less memory traffic.
            x = layer(x) if name.startswith("pool") else layer(x).relu_()
            if name in layers:
                out[name] = x
        return [out[n] for n in layers]

    def forward(self, images: torch.Tensor, wheel_speeds: torch.Tensor) -> torch.Tensor:
        return self.head(self.features(images, "pool3"), wheel_speeds)

    def head(self, pool3: torch.Tensor, wheel_speeds: torch.Tensor) -> torch.Tensor:
        """The layers after the image branch: pool3's output and the speed input -> the output."""
        x = pool3.flatten(1)
        x = self.drop1(torch.relu(self.fc1(x)))
        x = self.drop2(torch.relu(self.fc2(x)))
        s = torch.relu(self.speed_fc(wheel_speeds * self.config.speed_scale))
        x = self.drop3(torch.relu(self.fc3(torch.cat([x, s], dim=1))))
        return self.out(x)

    @torch.inference_mode()
    def predict(self, images: torch.Tensor, wheel_speeds: torch.Tensor) -> torch.Tensor:
        """Eval-mode output clipped to the control bounds."""
        was_training = self.training
        self.eval()
        try:
            return self(images, wheel_speeds).clamp(-1.0, 1.0)
        finally:
            self.train(was_training)


class NetworkDriver:
    """The network as a driver: an observation (``image``, ``wheel_speeds``) in,
    ``[throttle, steering]`` out (E2E IL's controller and DAgger's learner)."""

    def __init__(self, model: PanNet):
        self.model = model

    def __call__(self, obs: dict) -> np.ndarray:
        image = torch.from_numpy(np.require(obs["image"], requirements="CW"))[None]  # a read-only frame is copied
        speeds = torch.from_numpy(np.asarray(obs["wheel_speeds"], np.float32))[None]
        return self.model.predict(image, speeds)[0].numpy()
