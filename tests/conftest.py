"""Shared fixtures: a ring corridor that the test harness renders, never the controller."""

import numpy as np
import pytest

import airl

RING_RADIUS = 6.0
HALF_WIDTH = 1.0


def ring_world_map() -> airl.WorldMap:
    """|r - R| / half width on a 0.1 m grid: 0 on the centre line, 1 on the border."""
    res, size, origin = 0.1, 181, -9.0
    xs = origin + res * np.arange(size)
    x, y = np.meshgrid(xs, xs)  # data[j, i] is (xs[i], xs[j])
    data = (np.abs(np.hypot(x, y) - RING_RADIUS) / HALF_WIDTH).astype(np.float32)
    return airl.WorldMap(data, origin=(origin, origin), resolution=res)


class RingRenderer:
    """Renders the ring corridor as a binary first-person costmap from the true pose."""

    def __init__(self, camera: airl.Camera):
        self.camera = camera
        rows, cols = np.mgrid[0 : camera.height, 0 : camera.width]
        self.pixels = np.stack([cols.ravel() + 0.5, rows.ravel() + 0.5], axis=1)

    def costmap(self, state: np.ndarray) -> np.ndarray:
        ground, ok = self.camera.ground_points(self.pixels, roll=float(state[3]))
        c, s = np.cos(state[2]), np.sin(state[2])
        wx = state[0] + c * ground[:, 0] - s * ground[:, 1]
        wy = state[1] + s * ground[:, 0] + c * ground[:, 1]
        off = ok & (np.abs(np.hypot(wx, wy) - RING_RADIUS) >= HALF_WIDTH)
        return off.reshape(self.camera.height, self.camera.width).astype(np.float32)


def start_on_ring(speed: float = 2.0) -> np.ndarray:
    return np.array([RING_RADIUS, 0.0, np.pi / 2, 0.0, speed, 0.0, 0.0])


@pytest.fixture
def camera() -> airl.Camera:
    return airl.Camera()
