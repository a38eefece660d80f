"""The paper's GPS-map expert: MPPI in world mode on the track's metric costmap, given the
true state. It is the only controller allowed to read ``info``."""

from __future__ import annotations

import numpy as np

from airl import BicycleModel, Mppi, MppiConfig, Track


def desired_speed(track: str) -> float:
    """The paper's v_d for a track: 2.5 m/s on-road (Track C, tarmac), 5.0 off-road."""
    return 2.5 if track == "C" else 5.0


def expert_config(desired_speed: float = 5.0, **changes) -> MppiConfig:
    """The expert's MPPI settings: the paper's, plus AutoRally's track term.

    The map value (0 centre, 1 border) is also weighed per step (``track_coeff=1``), as in
    AutoRally's expert; without it the car hugs the borders as the sparse image costmap makes
    AIRL do. With it, the expert drives A at 5 m/s within 0.2 m of the centre line.
    """
    return MppiConfig(desired_speed=desired_speed, track_coeff=1.0, **changes)


class MapExpert:
    """``MapExpert(track)(info) -> [throttle, steering]`` from the true state in ``info``."""

    def __init__(self, track: Track, config: MppiConfig | None = None, resolution: float = 0.1):
        self.track = track
        self.mppi = Mppi(config or expert_config(), BicycleModel("kinematic"), world_map=track.world_map(resolution))

    def __call__(self, info: dict) -> np.ndarray:
        return self.mppi.command(info["state"])

    def reset(self) -> None:
        self.mppi.reset()
