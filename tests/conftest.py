"""Shared fixtures: the ring corridor (``airl.control.RingCorridorSource``), rendered by the
test harness from the true pose, never by the controller."""

import numpy as np
import pytest

import airl
from airl.control.sources import RingCorridorSource

_RING = RingCorridorSource()
RING_RADIUS, HALF_WIDTH = _RING.radius, _RING.half_width


def ring_world_map() -> airl.WorldMap:
    """|r - R| / half width on a 0.1 m grid: 0 on the centre line, 1 on the border."""
    return _RING.world_map()


def start_on_ring(speed: float = 2.0) -> np.ndarray:
    return _RING.start(speed)


@pytest.fixture
def camera() -> airl.Camera:
    return airl.Camera()
