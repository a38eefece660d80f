"""Controllers with one interface: an observation in, ``[throttle, steering]`` out.

Vision controllers (AIRL, ACP, E2E IL) are called with the observation alone and check it:
an observation that carries the pose, the map or anything from the simulator's ``info`` is
refused, so that the experiment cannot be voided by accident. The map expert and the oracle
are privileged (``privileged = True``): the drive loop gives them ``info``.

The observation and its checks are ``airl.control.observation``'s; the image-space
planner's construction is ``airl.control.planner``'s.

The image-space methods are one ``ImageMppiController`` with another costmap source
(``airl.control.sources``); ``airl.control.methods`` names them all.
"""

from __future__ import annotations

import time
import warnings
from typing import Any, Mapping

import numpy as np

from airl import _check
from airl import settings as _settings
from airl.control.observation import body_state, check_observation, limits_once
from airl.control.planner import PlannerSettings, record, refuse_beside

#: Commanded when the costmap has been missing too long: brake, wheels straight.
SAFE_STOP = np.array([-1.0, 0.0], np.float32)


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

    ``seed`` seeds MPPI's noise; ``reset(seed=...)`` starts a run on another seed.

    ``settings`` are the planner's (``airl.settings.setting_names``: ``mppi.*``, ``model.*``,
    ``speed.*``, ``crash.*``, ``clearance.*``) over the frozen ``IMAGE_PLANNER``; the old
    parameter name ``planner`` and the old keys work for one release, with a
    DeprecationWarning. ``mppi_config``, ``costs`` and ``model`` replace what the settings
    build: a setting beside the object that replaces it is a ValueError, never ignored.
    ``settings_in_force`` reads back what the planner runs with.
    """

    def __init__(self, source: Any, name: str = "image-mppi", camera: Any = None, desired_speed: float | None = None,
                 seed: int = 0, settings: Mapping | None = None, mppi_config: Any = None, costs: list | None = None,
                 model: Any = None, costmap_budget_ms: float | None = 20.0, hold_seconds: float = 0.2,
                 num_threads: int | None = None, observation_limits: Mapping | None = None, planner: Mapping | None = None):
        import airl

        if not callable(source) or not hasattr(source, "reset"):
            raise TypeError(f"source: expected a costmap source (callable with reset()), got {type(source).__name__}")
        if planner is not None:
            if settings is not None:
                raise ValueError("planner: is the old name of settings=; give settings= alone")
            warnings.warn("ImageMppiController(planner=) is now settings=; the old name goes in the next release",
                          DeprecationWarning, stacklevel=2)
            settings = planner
        given = _settings.checked(settings, "settings")
        source_keys = sorted(k for k in given if k.startswith("extractor."))
        if source_keys:
            raise ValueError(f"settings {', '.join(source_keys)}: they set the costmap source's extractor, not the planner; "
                             "give them to the source (ExtractorSource, CostmapExtractor) or to make_controller")
        refuse_beside(given, desired_speed, costs, mppi_config, model, num_threads, owner="ImageMppiController")
        if costmap_budget_ms is not None:
            costmap_budget_ms = _check.real(costmap_budget_ms, "costmap_budget_ms", 0.0, 1e9, lo_open=True)
        hold_seconds = _check.real(hold_seconds, "hold_seconds", 0.0, 3600.0)
        seed = _check.integer(seed, "seed", 0, 2**64 - 1)
        self.observation_limits = limits_once(observation_limits)
        self.source, self.name = source, name
        self.privileged = bool(getattr(source, "privileged", False))
        self.costmap_budget_ms = None if costmap_budget_ms is None else float(costmap_budget_ms)
        self.hold_seconds = float(hold_seconds)
        self.camera = camera or airl.Camera()
        self.desired_speed, self.settings = desired_speed, given
        self._built = PlannerSettings.of(given)
        self._fixed = {"config": mppi_config, "costs": costs, "model": model}
        self._threads = {} if num_threads is None else {"num_threads": num_threads}
        self.seed = seed
        self.mppi, self.costs = self._mppi(seed)
        _check_ahead(source, self.costs)
        self.dt = self.mppi.config.dt
        self.reset()

    @property
    def planner(self) -> dict[str, Any]:
        """The old name of ``settings``."""
        warnings.warn("ImageMppiController.planner is now .settings; the old name goes in the next release", DeprecationWarning, stacklevel=2)
        return self.settings

    def _mppi(self, seed: int):
        f = self._fixed
        return self._built.build(self.camera, self.desired_speed, seed, config=f["config"], costs=f["costs"], model=f["model"],
                                 **({} if f["config"] is not None else self._threads))

    @property
    def settings_in_force(self) -> dict[str, Any]:
        """Every setting the planner runs with, read off the objects built (``mppi.*``,
        ``model.*``, each cost term's own; with ``costs=`` given, their reprs under ``costs``),
        and the costmap source's ``extractor.*`` where it has an extractor."""
        out = record(self.mppi, self.costs, given_costs=self._fixed["costs"] is not None)
        out.update({f"extractor.{k}": v for k, v in getattr(self.source, "settings", {}).items()})
        return out

    def reset(self, seed: int | None = None) -> None:
        """Forgets the plan, the costmap and the counts; with ``seed``, MPPI's noise starts
        anew from it (a run's seed)."""
        if seed is not None:
            seed = _check.integer(seed, "seed", 0, 2**64 - 1)
            if self._fixed["config"] is not None:
                raise ValueError("seed: this controller was given an mppi_config; set its seed there")
            self.seed, (self.mppi, self.costs) = seed, self._mppi(seed)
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


def _check_ahead(source: Any, costs: list) -> None:
    """The patch ``invert='auto'`` reads as free road must not be the car's own drawn body
    (``crash.ego_mask``): there it would read the car, not the road."""
    ahead = getattr(getattr(source, "extractor", None), "ahead", None)
    for term in costs:
        mask = getattr(term, "ego_mask", None)
        if ahead is None or mask is None or mask.shape != ahead.shape:
            continue
        both = int(np.logical_and(ahead, mask).sum())
        if both:
            raise ValueError(f"ahead: the patch invert='auto' reads as free road covers {both} pixels of the ego mask "
                             "(crash.ego_mask, the car's own body): give ahead= a patch of road beyond the car")


class E2EController:
    """The E2E IL baseline: the same trained network's own output (``network``: a PanNet, a
    checkpoint or ``"pretrained"``; ``model`` elsewhere is always the motion model), on one
    torch thread unless ``torch_threads`` says otherwise. Deterministic: a run's seed changes
    nothing."""

    privileged = False
    name = "e2e"

    def __init__(self, network: Any = "pretrained", torch_threads: int | None = 1, observation_limits: Mapping | None = None,
                 **old: Any):
        if old:
            key = next(iter(old))
            hint = " it is network= now (model elsewhere is the motion model)" if key == "model" else ""
            raise TypeError(f"E2EController: no argument {key!r};{hint or ' it takes network, torch_threads and observation_limits'}")
        from airl.control.sources import set_torch_threads
        from airl.learning.network import NetworkDriver
        from airl.learning.pretrained import load_model

        # As the costmap sources: one torch thread unless told otherwise (None leaves torch's).
        set_torch_threads(torch_threads)
        self.observation_limits = limits_once(observation_limits)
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
