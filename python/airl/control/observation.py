"""The observation a vision controller reads, and its checks.

The observation, for a simulator of one's own (``check_observation`` refuses anything else,
naming the key; the limits are ``airl.sim.env.OBSERVATION_LIMITS``, changed by
``observation_limits=``):

- ``image``: uint8 RGB, (height, width, 3) of the camera (``airl.Camera()``: 128 x 160);
- ``wheel_speeds``: 4 wheel angular speeds in rad/s, in the order front-left, front-right,
  rear-left, rear-right (v_x / wheel_radius when rolling), within +-1000;
- ``v_x``, ``v_y``: the body-frame velocity in m/s (forward, left), within +-60;
- ``yaw_rate``: rad/s, counter-clockwise positive, within +-50;
- ``roll``: rad, right side down positive (as in a left turn), within +-pi/2.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from airl import _check
from airl.data.format import MAX_SPEED_INPUTS
from airl.sim.env import OBSERVATION_LIMITS

#: What a vision controller may read: the camera image and the car's own sensors.
OBSERVATION_KEYS = ("image", "wheel_speeds", "v_x", "v_y", "yaw_rate", "roll")


class ObservationError(ValueError):
    """An observation that is incomplete, malformed, or carries what a vision controller
    must not see."""


#: The car's own sensors: (key, values, units); their limits are ``OBSERVATION_LIMITS``.
_SENSORS = (("wheel_speeds", 4, "rad/s, FL FR RL RR"), ("v_x", 1, "m/s"), ("v_y", 1, "m/s"), ("yaw_rate", 1, "rad/s"), ("roll", 1, "rad"))


def observation_limits(limits: Mapping | None = None) -> dict[str, float]:
    """``OBSERVATION_LIMITS`` (this project's car) with ``limits`` over it, checked: a faster
    car of one's own gives its own, e.g. ``{"v_x": 120.0, "wheel_speeds": 3000.0}``."""
    if limits is None:
        return dict(OBSERVATION_LIMITS)
    if not isinstance(limits, Mapping):
        raise TypeError(f"observation_limits: expected a dict of sensor -> limit, got {type(limits).__name__}")
    unknown = sorted(set(limits) - set(OBSERVATION_LIMITS))
    if unknown:
        raise ValueError(f"observation_limits: {unknown[0]!r} is no sensor; the sensors are {', '.join(OBSERVATION_LIMITS)}")
    return {**OBSERVATION_LIMITS, **{k: _check.real(v, f"observation_limits[{k!r}]", 0.0, 1e9, lo_open=True) for k, v in limits.items()}}


def _expected(sizes: range, limit: float, units: str) -> str:
    count = f"{sizes[0]}" if len(sizes) == 1 else f"{sizes[0]} to {sizes[-1]}"
    return f"{count} real number{'s' if sizes[-1] > 1 else ''} in [-{limit:g}, {limit:g}] ({units})"


def check_observation(obs: Any, image_shape: tuple[int, int, int] | None = None, speed_inputs: int | None = 4,
                      limits: Mapping | None = None) -> None:
    """Refuses an observation that is incomplete, malformed, or carries more than the car's
    own sensors; ``image_shape`` defaults to the camera's (IMAGE_HEIGHT, IMAGE_WIDTH, 3), and
    ``speed_inputs`` is the width of ``wheel_speeds`` (a network's ``speed_inputs``; None
    takes any width up to ``MAX_SPEED_INPUTS``, for a controller that does not read them).

    The numbers must be real (not strings, bools or complex) and within the observation
    space's limits (``airl.sim.env.OBSERVATION_LIMITS``): ``wheel_speeds`` four angular speeds
    in rad/s ordered FL, FR, RL, RR; ``v_x`` and ``v_y`` in m/s (body frame); ``yaw_rate`` in
    rad/s; ``roll`` in rad. ``limits`` replaces some of those limits (``observation_limits``)."""
    bounds = OBSERVATION_LIMITS if limits is None else observation_limits(limits)
    if image_shape is None:
        from airl import IMAGE_HEIGHT, IMAGE_WIDTH

        image_shape = (IMAGE_HEIGHT, IMAGE_WIDTH, 3)
    if not isinstance(obs, Mapping):
        raise ObservationError(f"observation: expected a dict of {', '.join(OBSERVATION_KEYS)}, got {type(obs).__name__}")
    extra = sorted(set(obs) - set(OBSERVATION_KEYS))
    if extra:
        raise ObservationError(f"observation: holds {extra}; a vision controller sees only {', '.join(OBSERVATION_KEYS)} (never the pose, the map or the simulator's info)")
    missing = [k for k in OBSERVATION_KEYS if k not in obs]
    if missing:
        raise ObservationError(f"observation: missing {missing}")
    image = np.asarray(obs["image"])
    if image.dtype != np.uint8 or image.shape != image_shape:
        raise ObservationError(f"observation['image']: expected uint8 {image_shape}, got {image.dtype} {image.shape}")
    for k, size, units in _SENSORS:
        limit = bounds[k]
        what = f"observation[{k!r}]"
        sizes = range(size, size + 1)
        if k == "wheel_speeds" and speed_inputs != 4:
            # Another car's speed input; None: any width (a controller that does not read it).
            sizes = range(1, MAX_SPEED_INPUTS + 1) if speed_inputs is None else range(speed_inputs, speed_inputs + 1)
            units = "the car's speed input: wheel speeds in rad/s"
        try:
            v = np.asarray(obs[k])
        except Exception:  # an object numpy cannot take as an array at all
            raise ObservationError(f"{what}: expected {_expected(sizes, limit, units)}, got {obs[k]!r}") from None
        # A vector is one axis; a scalar may come as a 0-d or one-element array.
        ok = v.ndim == 1 and v.size in sizes if k == "wheel_speeds" else v.size == 1
        if v.dtype.kind not in "iuf" or not ok:
            raise ObservationError(f"{what}: expected {_expected(sizes, limit, units)}, got {obs[k]!r}")
        v = v.astype(np.float64)
        if not (np.isfinite(v).all() and (np.abs(v) <= limit).all()):
            raise ObservationError(f"{what}: expected {_expected(sizes, limit, units)}, got {obs[k]!r} (not finite, or beyond the limit; "
                                   f"another car's limits go in the controller's observation_limits={{{k!r}: ...}})")


def limits_once(limits: Mapping | None) -> dict[str, float] | None:
    """A controller's observation limits, checked once (None: this project's car's)."""
    return None if limits is None else observation_limits(limits)


def body_state(obs: Mapping) -> np.ndarray:
    """The state vector MPPI gets in image mode: the pose is zero (the image's own frame);
    only roll, v_x, v_y and yaw rate are measured."""
    return np.array([0.0, 0.0, 0.0, float(obs["roll"]), float(obs["v_x"]), float(obs["v_y"]), float(obs["yaw_rate"])])
