"""The paper's GPS-map expert: MPPI in world mode on the track's metric costmap, given the
true state. It is the only controller allowed to read ``info``."""

from __future__ import annotations

import numpy as np

from airl import BicycleModel, Mppi, MppiConfig, Track
from airl.costs import SpeedCost, WorldMapCost
from airl.settings import EXPERT_MPPI


def expert_config(**changes) -> MppiConfig:
    """The expert's MPPI optimiser settings: the paper's (temperature 1, one iteration), with
    the noise and arithmetic its datasets were collected with (``settings.EXPERT_MPPI``)."""
    return MppiConfig(**{**EXPERT_MPPI, **changes})


def expert_costs(desired_speed: float | None = None) -> list:
    """The expert's cost terms: the paper's, plus AutoRally's track term.

    The map value (0 centre, 1 border) is also weighed per step (``track_coeff=1``), as in
    AutoRally's expert; without it the car hugs the borders as the sparse image costmap makes
    AIRL do. With it, the expert drives A at 5 m/s within 0.2 m of the centre line. The crash
    is checked at the CG, as when the experiment's expert rows were recorded.
    """
    speed = {} if desired_speed is None else {"desired_speed": desired_speed}
    return [SpeedCost(**speed), WorldMapCost(track_coeff=1.0)]


class MapExpert:
    """``MapExpert(track)(info) -> [throttle, steering]`` from the true state in ``info``, at
    ``desired_speed`` (default: the track's, ``Track.desired_speed``)."""

    def __init__(self, track: Track, config: MppiConfig | None = None, resolution: float = 0.1,
                 desired_speed: float | None = None, costs: list | None = None):
        self.track = track
        desired_speed = track.desired_speed if desired_speed is None else desired_speed
        self.mppi = Mppi(config or expert_config(), BicycleModel("kinematic"), world_map=track.world_map(resolution),
                         costs=costs if costs is not None else expert_costs(desired_speed))

    def __call__(self, info: dict) -> np.ndarray:
        return self.mppi.command(info["state"])

    def reset(self) -> None:
        self.mppi.reset()
