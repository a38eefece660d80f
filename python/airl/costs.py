"""MPPI's cost terms ("critics"), each with its own parameters, summed over the rollouts:

>>> from airl import Mppi, Camera
>>> from airl.costs import SpeedCost, ImageCrashCost
>>> mppi = Mppi(camera=Camera(), costs=[SpeedCost(desired_speed=5.0), ImageCrashCost(footprint=(1.0, 0.6))])

``costs=None`` gives the defaults of the mode: ``SpeedCost()`` plus ``ImageCrashCost()`` with a
camera or ``WorldMapCost()`` with a world map. A term of the other mode is a ``ValueError``.
``ClearanceCost`` fits either mode: it prices nearness to cost in metres, which pulls the car
towards the middle of the free space. ``ImageCost`` charges the costmap's value itself, not a
threshold: the cost a learned costmap is fitted to (its gradient is ``Mppi.visitation()``).
"""

from airl._core import ClearanceCost, ImageCost, ImageCrashCost, SpeedCost, WorldMapCost

__all__ = ["ClearanceCost", "ImageCost", "ImageCrashCost", "SpeedCost", "WorldMapCost"]
