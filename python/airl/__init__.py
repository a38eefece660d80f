"""airl: Approximate Inverse Reinforcement Learning from vision-based imitation learning.

The control core (bicycle models, camera projection, MPPI) is Rust, in ``airl._core``.
``import airl`` never imports torch: the learning parts load it when they are used.

>>> import numpy as np
>>> from airl import Mppi, MppiConfig, Camera, BicycleModel
>>> mppi = Mppi(MppiConfig(), BicycleModel("kinematic"), camera=Camera())
>>> costmap = np.zeros((128, 160), np.float32)          # 1 = cost, 0 = drivable
>>> throttle, steering = mppi.command(np.array([0, 0, 0, 0, 5.0, 0, 0]), costmap)
"""

from airl._core import (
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
)

__all__ = [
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
]


class CostmapExtractor:
    """The AIRL costmap: a forward heatmap from a middle layer of the imitation network.

    Not built yet: it arrives with the learning issue (the E2E network, forward heatmaps and
    bundled weights). Constructing one raises NotImplementedError rather than pretending.
    """

    def __init__(self, *args: object, **kwargs: object) -> None:
        raise NotImplementedError(
            "CostmapExtractor is not implemented yet: it comes with the learning issue "
            "(E2E imitation network and forward heatmaps). Until then, give Mppi.command a "
            "float32 (height, width) costmap of your own."
        )
