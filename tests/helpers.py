"""Helpers the tests share (imported as ``tests.helpers``; the fixtures are in conftest.py):
the ring corridor (``airl.control.RingCorridorSource``), rendered by the test harness from
the true pose, never by the controller, and small untrained networks with random images."""

import numpy as np

import airl
from airl.control.sources import RingCorridorSource

_RING = RingCorridorSource()
RING_RADIUS, HALF_WIDTH = _RING.radius, _RING.half_width


def ring_world_map() -> airl.WorldMap:
    """|r - R| / half width on a 0.1 m grid: 0 on the centre line, 1 on the border."""
    return _RING.world_map()


def start_on_ring(speed: float = 2.0) -> np.ndarray:
    return _RING.start(speed)


def small_net(seed=0, width=0.125):
    """An untrained PanNet in eval mode (torch is imported here, never by ``import airl``)."""
    import torch

    from airl.learning import NetConfig, PanNet

    torch.manual_seed(seed)
    return PanNet(NetConfig(width=width)).eval()


def images(n=2, seed=0):
    return np.random.default_rng(seed).integers(0, 256, (n, 128, 160, 3), dtype=np.uint8)
