"""The renderer's per-pixel classes (the second image of ``Renderer.render``), and the true
costmap made from them: the labels of ACP and of the oracle, never seen by AIRL."""

from __future__ import annotations

import numpy as np

from airl import Renderer

#: The codes, from the renderer itself (one place: ``rust/world/render.rs``).
DRIVABLE, BORDER, OFF_TRACK, SKY = Renderer.DRIVABLE, Renderer.BORDER, Renderer.OFF_TRACK, Renderer.SKY


def true_costmap(labels: np.ndarray) -> np.ndarray:
    """True where the renderer says border or off-track (boolean, the labels' shape)."""
    return (labels == BORDER) | (labels == OFF_TRACK)
