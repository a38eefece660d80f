"""airl: Approximate Inverse Reinforcement Learning from vision-based imitation learning.

The control core (bicycle models, camera projection, MPPI) is Rust, in ``airl._core``.
``import airl`` never imports torch: the learning parts load it when they are used.

>>> import numpy as np
>>> import airl
>>> from airl import Mppi, MppiConfig, Camera, BicycleModel
>>> mppi = Mppi(MppiConfig(), BicycleModel("kinematic"), camera=Camera())
>>> costmap = np.zeros((airl.IMAGE_HEIGHT, airl.IMAGE_WIDTH), np.float32)  # 1 = cost, 0 = drivable
>>> throttle, steering = mppi.command(np.array([0, 0, 0, 0, 5.0, 0, 0]), costmap)

The costmap comes from a camera image through the bundled network (this loads torch):

>>> from airl import CostmapExtractor
>>> extractor = CostmapExtractor("pretrained")       # the bundled CPU network, AIRL's frozen layers and rule
>>> costmap = extractor(image)                      # uint8 (128, 160, 3) -> float32 0/1 (128, 160)
"""

from airl._core import (
    DT,
    IMAGE_HEIGHT,
    IMAGE_WIDTH,
    Appearance,
    BicycleModel,
    Camera,
    Mppi,
    MppiConfig,
    Renderer,
    Track,
    VehicleParams,
    WorldMap,
    __version__,
    build_info,
)

__all__ = [
    "DT",
    "IMAGE_HEIGHT",
    "IMAGE_WIDTH",
    "Appearance",
    "BicycleModel",
    "Camera",
    "CostmapExtractor",
    "Mppi",
    "MppiConfig",
    "Renderer",
    "Track",
    "VehicleParams",
    "WorldMap",
    "__version__",
    "build_info",
    "pretrained",
]


def __getattr__(name: str):
    # The learning parts import torch: load them on first use, so `import airl` stays fast.
    if name == "CostmapExtractor":
        from airl.learning.costmap import CostmapExtractor

        return CostmapExtractor
    if name == "pretrained":
        from airl.learning.pretrained import pretrained

        return pretrained
    raise AttributeError(f"module 'airl' has no attribute {name!r}")
