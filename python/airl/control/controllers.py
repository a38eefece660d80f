"""Controllers with one interface: an observation in, ``[throttle, steering]`` out.

Vision controllers (AIRL, ACP, E2E IL) are called with the observation alone and check it:
an observation that carries the pose, the map or anything from the simulator's ``info`` is
refused, so that the experiment cannot be voided by accident. The map expert and the oracle
are privileged (``privileged = True``): the drive loop gives them ``info``.

The observation, for a simulator of one's own (``check_observation`` refuses anything else,
naming the key; the limits are ``airl.sim.env.OBSERVATION_LIMITS``):

- ``image``: uint8 RGB, (height, width, 3) of the camera (``airl.Camera()``: 128 x 160);
- ``wheel_speeds``: 4 wheel angular speeds in rad/s, in the order front-left, front-right,
  rear-left, rear-right (v_x / wheel_radius when rolling), within +-1000;
- ``v_x``, ``v_y``: the body-frame velocity in m/s (forward, left), within +-60;
- ``yaw_rate``: rad/s, counter-clockwise positive, within +-50;
- ``roll``: rad, right side down positive (as in a left turn), within +-pi/2.

The image-space methods are one ``ImageMppiController`` with another costmap source
(``airl.control.sources``); ``airl.control.methods`` names them all.
"""

from __future__ import annotations

import time
import warnings
from typing import Any, Mapping

import numpy as np

from airl import _check, settings
from airl.data.format import MAX_SPEED_INPUTS
from airl.sim.env import OBSERVATION_LIMITS

#: What a vision controller may read: the camera image and the car's own sensors.
OBSERVATION_KEYS = ("image", "wheel_speeds", "v_x", "v_y", "yaw_rate", "roll")


def _planner(planner: Mapping | None) -> dict[str, Any]:
    """The frozen IMAGE_PLANNER with ``planner``'s settings over it."""
    return {**settings.IMAGE_PLANNER, **(planner or {})}


def image_mppi_config(seed: int = 0, planner: Mapping | None = None, **kwargs: Any):
    """MPPI optimiser settings of the image-space methods: the paper's, plus the frozen
    ``IMAGE_TEMPERATURE`` and ``IMAGE_PLANNER`` (or the ``planner`` settings given instead)."""
    import airl

    p = _planner(planner)
    kwargs = {"temperature": p["temperature"], "target_ess": p["target_ess"], "iterations": p["iterations"],
              "delay_steps": p["delay_steps"], **_group(p, "mppi"), **kwargs}
    return airl.MppiConfig(seed=seed, **kwargs)


def _group(p: Mapping, prefix: str) -> dict[str, Any]:
    """The ``--set PREFIX.KEY`` settings given, as keyword arguments; the rest keep the Rust
    defaults."""
    return {k[len(prefix) + 1 :]: v for k, v in p.items() if k.startswith(prefix + ".")}


def image_costs(desired_speed: float | None = None, planner: Mapping | None = None) -> list:
    """The cost terms of the image-space methods: the paper's speed term, and the image crash
    term with ``OUTSIDE_IMAGE_COST``, the simulator's body as footprint and the costmap memory
    of ``IMAGE_PLANNER`` (or of ``planner``), and the clearance term where its weight
    (``clearance``) is above 0."""
    from airl.costs import ClearanceCost, ImageCrashCost, SpeedCost
    from airl.sim.env import body_footprint

    p = _planner(planner)
    body = body_footprint() if p["footprint"] else {}
    speed = {} if desired_speed is None else {"desired_speed": desired_speed}
    speed.update(_group(p, "speed"))  # speed.desired_speed, given, wins over the track's
    terms = [SpeedCost(**speed), ImageCrashCost(outside_cost=p["outside_cost"], memory=p["memory"], **body, **_group(p, "crash"))]
    if p["clearance"] > 0:
        terms.append(ClearanceCost(weight=p["clearance"], **_group(p, "clearance")))
    return terms


def image_mppi(camera: Any, desired_speed: float | None = None, seed: int = 0, config: Any = None, costs: list | None = None,
               model: Any = None, planner: Mapping | None = None, **config_changes: Any):
    """The image-space planner of AIRL, ACP and the oracle: one place for its settings."""
    import airl

    p = _planner(planner)
    config = config or image_mppi_config(seed, planner, **config_changes)
    costs = costs if costs is not None else image_costs(desired_speed, planner)
    return airl.Mppi(config, model or planner_model(planner), camera=camera, costs=costs)


def planner_model(planner: Mapping | None = None):
    """The image-space planner's motion model: ``model``, and for the dynamic one its
    integrator ``dynamic_integrator`` (the kinematic model keeps its semi-implicit Euler)."""
    import airl

    p = _planner(planner)
    if p["model"] != "dynamic":
        return airl.BicycleModel(p["model"])
    try:
        return airl.BicycleModel("dynamic", integrator=p["dynamic_integrator"])
    except ValueError as e:
        raise ValueError(f"dynamic_integrator: {e}") from None


#: The prefixes of the default terms' settings (crash, speed, clearance): with ``costs=`` given
#: they have no term to set.
DEFAULT_TERM_SETTINGS = ("crash.", "speed.", "clearance.")


def refuse_cost_settings(planner: Mapping | None, desired_speed: Any, also: tuple[str, ...] = ()) -> None:
    """With ``costs=`` given, the terms are the whole cost: a setting of the default terms
    beside them (``crash.*``, ``speed.*``, the keys ``also``, ``desired_speed``) would be
    ignored, so it is refused."""
    clash = sorted(k for k in (planner or {}) if k.startswith(DEFAULT_TERM_SETTINGS) or k in also)
    clash += ["desired_speed"] if desired_speed is not None else []
    if clash:
        raise ValueError(f"costs: the given cost terms are the whole cost, so {', '.join(clash)} would be ignored; "
                         "set them on the terms (SpeedCost(desired_speed=...), ImageCrashCost(...)) or leave costs out")


#: Commanded when the costmap has been missing too long: brake, wheels straight.
SAFE_STOP = np.array([-1.0, 0.0], np.float32)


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
            raise ObservationError(f"{what}: expected {_expected(sizes, limit, units)}, got {obs[k]!r} (not finite, or beyond the limit)")


def _limits(limits: Mapping | None) -> dict[str, float] | None:
    """A controller's observation limits, checked once (None: this project's car's)."""
    return None if limits is None else observation_limits(limits)


def body_state(obs: Mapping) -> np.ndarray:
    """The state vector MPPI gets in image mode: the pose is zero (the image's own frame);
    only roll, v_x, v_y and yaw rate are measured."""
    return np.array([0.0, 0.0, 0.0, float(obs["roll"]), float(obs["v_x"]), float(obs["v_y"]), float(obs["yaw_rate"])])


class ImageMppiController:
    """Image-space MPPI on the costmap of a ``source`` (``airl.control.sources``): AIRL (the
    forward heatmap), ACP (a predicted costmap) and the oracle (the true one) are this
    controller with another source. From the state it reads only v_x, v_y, yaw rate and roll.

    If the source raises or takes longer than ``costmap_budget_ms`` (default: one 50 Hz
    period; None: no budget, as in the experiment, whose simulated time does not wait),
    MPPI keeps the last good costmap for up to ``hold_seconds``; after that it commands
    ``SAFE_STOP`` until a costmap arrives in time again. A source that raises on the first
    frame after a reset raises here: it cannot work (a missing ``camera=``, a privileged
    source without ``info``). A later error is a fault: counted in ``faults``, kept in
    ``fault_errors`` (message -> count) and warned about once per message and run.

    A vision controller checks the observation's ``wheel_speeds`` against the width its
    source's network was trained on (the source's ``speed_inputs``; None for any width).

    ``seed`` seeds MPPI's noise; ``reset(seed=...)`` starts a run on another seed. The
    planner's settings are ``planner`` (``airl.settings.planner_settings`` of the method).
    """

    def __init__(self, source: Any, name: str = "image-mppi", camera: Any = None, desired_speed: float | None = None,
                 seed: int = 0, planner: Mapping | None = None, mppi_config: Any = None, costs: list | None = None,
                 model: Any = None, costmap_budget_ms: float | None = 20.0, hold_seconds: float = 0.2,
                 num_threads: int | None = None, observation_limits: Mapping | None = None):
        import airl

        if not callable(source) or not hasattr(source, "reset"):
            raise TypeError(f"source: expected a costmap source (callable with reset()), got {type(source).__name__}")
        if costs is not None:
            refuse_cost_settings(planner, desired_speed)
        if costmap_budget_ms is not None:
            costmap_budget_ms = _check.real(costmap_budget_ms, "costmap_budget_ms", 0.0, 1e9, lo_open=True)
        hold_seconds = _check.real(hold_seconds, "hold_seconds", 0.0, 3600.0)
        seed = _check.integer(seed, "seed", 0, 2**64 - 1)
        self.observation_limits = _limits(observation_limits)
        self.source, self.name = source, name
        self.privileged = bool(getattr(source, "privileged", False))
        self.costmap_budget_ms = None if costmap_budget_ms is None else float(costmap_budget_ms)
        self.hold_seconds = float(hold_seconds)
        self.camera = camera or airl.Camera()
        self.desired_speed, self.planner = desired_speed, dict(planner or settings.IMAGE_PLANNER)
        self._fixed = {"config": mppi_config, "costs": costs, "model": model}
        self._threads = {} if num_threads is None else {"num_threads": num_threads}
        self.seed = seed
        self.mppi = self._mppi(seed)
        self.dt = self.mppi.config.dt
        self.reset()

    def _mppi(self, seed: int):
        f = self._fixed
        return image_mppi(self.camera, self.desired_speed, seed, config=f["config"], costs=f["costs"], model=f["model"],
                          planner=self.planner, **({} if f["config"] is not None else self._threads))

    def reset(self, seed: int | None = None) -> None:
        """Forgets the plan, the costmap and the counts; with ``seed``, MPPI's noise starts
        anew from it (a run's seed)."""
        if seed is not None:
            seed = _check.integer(seed, "seed", 0, 2**64 - 1)
            if self._fixed["config"] is not None:
                raise ValueError("seed: this controller was given an mppi_config; set its seed there")
            self.seed, self.mppi = seed, self._mppi(seed)
        self.mppi.reset()
        self.source.reset()
        self.costmap: np.ndarray | None = None
        self._age = 0.0  # seconds since the last good costmap
        self._frames = 0
        self.fault_errors: dict[str, int] = {}
        self.faults = 0
        self.safe_stops = 0
        self.stage_ms: dict[str, float] = {}

    def __call__(self, obs: Mapping, info: Mapping | None = None) -> np.ndarray:
        if not self.privileged:
            # MPPI reads no wheel speeds, but the source's network was trained on a car with
            # a speed input of its own width: another width is another car.
            check_observation(obs, (self.camera.height, self.camera.width, 3), speed_inputs=self.speed_inputs,
                              limits=self.observation_limits)
            info = None  # a vision controller's source never sees the simulator's info
        t0 = time.perf_counter()
        try:
            fresh = self.source(obs, info)
        except Exception as e:
            if not self._frames:
                raise  # no frame yet since the reset: the source cannot work as set up
            fresh = None  # a later failure must not stop the car's loop: a fault, reported
            self._report_fault(e)
        self._frames += 1
        t1 = time.perf_counter()
        if fresh is not None and (self.costmap_budget_ms is None or (t1 - t0) * 1e3 <= self.costmap_budget_ms):
            self.costmap, self._age = fresh, 0.0
        else:
            self.faults += 1
            self._age += self.dt
        if self.costmap is None or self._age > self.hold_seconds:
            self.safe_stops += 1
            self.stage_ms = {"costmap": (t1 - t0) * 1e3, "mppi": 0.0}
            return SAFE_STOP.copy()
        control = self.mppi.command(body_state(obs), self.costmap)
        self.stage_ms = {"costmap": (t1 - t0) * 1e3, "mppi": (time.perf_counter() - t1) * 1e3}
        return control

    @property
    def speed_inputs(self) -> int | None:
        """The width of ``wheel_speeds`` the source's network takes (None: any)."""
        return getattr(self.source, "speed_inputs", None)

    def _report_fault(self, error: Exception) -> None:
        message = f"{type(error).__name__}: {error}"
        if message not in self.fault_errors:
            warnings.warn(f"{self.name}: the costmap source raised {message}; MPPI holds the last costmap for "
                          f"{self.hold_seconds:g} s, then stops safely", RuntimeWarning, stacklevel=3)
        self.fault_errors[message] = self.fault_errors.get(message, 0) + 1

    @property
    def plan_pixels(self) -> np.ndarray:
        return self.mppi.nominal_pixels


class E2EController:
    """The E2E IL baseline: the same trained network's own output (``network``: a PanNet, a
    checkpoint or ``"pretrained"``; ``model`` elsewhere is always the motion model), on one
    torch thread unless ``torch_threads`` says otherwise. Deterministic: a run's seed changes
    nothing."""

    privileged = False
    name = "e2e"

    def __init__(self, network: Any = "pretrained", torch_threads: int | None = 1, observation_limits: Mapping | None = None):
        from airl.control.sources import set_torch_threads
        from airl.learning.network import NetworkDriver
        from airl.learning.pretrained import load_model

        # As the costmap sources: one torch thread unless told otherwise (None leaves torch's).
        set_torch_threads(torch_threads)
        self.observation_limits = _limits(observation_limits)
        # predict() runs in eval mode and restores the mode, so a caller's model is left as it was.
        self.driver = NetworkDriver(load_model(network))
        self.model = self.driver.model
        self.image_shape = (self.model.config.height, self.model.config.image_width, 3)
        self.stage_ms: dict[str, float] = {}

    def reset(self, seed: int | None = None) -> None:
        """The network is deterministic: the seed changes nothing."""
        self.stage_ms = {}

    def __call__(self, obs: Mapping) -> np.ndarray:
        check_observation(obs, self.image_shape, self.model.config.speed_inputs, limits=self.observation_limits)
        t0 = time.perf_counter()
        out = self.driver(obs)
        self.stage_ms = {"network": (time.perf_counter() - t0) * 1e3}
        return out


class ExpertController:
    """The map expert (world-mode MPPI on the track costmap with the true state), for
    reference. Privileged: it is called with the simulator's ``info``."""

    privileged = True
    name = "expert"

    def __init__(self, track: Any, desired_speed: float | None = None, num_samples: int = 2048, seed: int = 0):
        import airl

        if not isinstance(track, airl.Track):
            raise TypeError(f"track: the expert needs the airl.Track it drives on, got {type(track).__name__}")
        self.track, self.desired_speed, self.num_samples = track, desired_speed, num_samples
        self.reset(seed)

    def reset(self, seed: int | None = None) -> None:
        if seed is not None:
            from airl.sim import MapExpert, expert_config

            self.seed = seed
            self.expert = MapExpert(self.track, expert_config(num_samples=self.num_samples, seed=seed), desired_speed=self.desired_speed)
        self.expert.reset()
        self.stage_ms: dict[str, float] = {}

    def __call__(self, obs: Mapping, info: Mapping) -> np.ndarray:
        from airl.control.sources import info_state

        state = info_state(info, "the expert")
        t0 = time.perf_counter()
        out = np.asarray(self.expert({"state": state}), np.float32)
        self.stage_ms = {"mppi": (time.perf_counter() - t0) * 1e3}
        return out
