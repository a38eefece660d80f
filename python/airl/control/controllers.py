"""Controllers with one interface: an observation in, ``[throttle, steering]`` out.

Vision controllers (AIRL, E2E IL) are called with the observation alone and check it: an
observation that carries the pose, the map or anything from the simulator's ``info`` is
refused, so that the experiment cannot be voided by accident. The map expert is the one
privileged controller (``privileged = True``): the drive loop gives it ``info``.
"""

from __future__ import annotations

import time
from typing import Any, Mapping

import numpy as np

#: What a vision controller may read: the camera image and the car's own sensors.
OBSERVATION_KEYS = ("image", "wheel_speeds", "v_x", "v_y", "yaw_rate", "roll")
#: The AIRL costmap's layer and binarisation, chosen by closed-loop travel distance on
#: Track A (``airl eval`` ablation, README "Closed loop") and then frozen for every track.
AIRL_LAYER, AIRL_BINARIZE = "pool3", "positive"
#: The per-step cost of a predicted point outside the image, for the image-space methods
#: (AIRL, ACP). With 0, plans that leave the 76-degree view sideways cost nothing; 1.0 was
#: chosen on Track A (AIRL 131 -> 159 m, ACP 10 -> 39 m mean travel over 6 starts).
OUTSIDE_IMAGE_COST = 1.0
#: MPPI's fixed temperature lambda for the image-space methods (the paper gives none): used
#: only where target_ess is 0. 10.0 was chosen on Track A over 8 starts not used in the
#: experiment (benches/temperature_sweep.py), before the target ESS existed.
IMAGE_TEMPERATURE = 10.0
#: The image-space planner's frozen settings beyond the paper's, chosen on tuning starts
#: (base seed 1, disjoint from the experiment's base seed 0) on Track A and the tuning
#: tracks random:100 and random:101: docs/planner_tuning.md has every alternative measured.
IMAGE_PLANNER: dict[str, Any] = {
    "footprint": True,    # the simulator's 1.0 x 0.6 m body, not the CG alone
    "target_ess": 400.0,  # the temperature adapts each step to 400 of 2048 rollouts
    "iterations": 1,
    "delay_steps": 0,
    "memory": 0,          # earlier costmaps for points out of view
    "model": "kinematic",
}
#: Per method, where its settings differ from IMAGE_PLANNER (chosen on its own tuning starts).
#: AIRL's coarse costmap leaves no free path for the 0.6 m wide body (0 of 8 laps on A's
#: tuning starts, against 3 of 8 for the CG alone), so AIRL checks the CG, as in the paper.
METHOD_PLANNER: dict[str, dict[str, Any]] = {"airl": {"footprint": False}}


def planner_settings(method: str, overrides: Mapping | None = None) -> dict[str, Any]:
    """The image planner's settings of a method: IMAGE_PLANNER, the method's own, then
    ``overrides`` (``airl eval --planner``)."""
    return {**IMAGE_PLANNER, **METHOD_PLANNER.get(method, {}), **(overrides or {})}


def airl_extractor(layer: str = AIRL_LAYER, binarize: str = AIRL_BINARIZE):
    """The bundled network's ``CostmapExtractor`` at AIRL's layer and rule (or a variant's)."""
    from airl.learning.costmap import CostmapExtractor

    return CostmapExtractor("pretrained", layer=layer, binarize=binarize)


def image_mppi_config(seed: int = 0, planner: Mapping | None = None, **kwargs: Any):
    """MPPI optimiser settings of the image-space methods: the paper's, plus
    IMAGE_TEMPERATURE and IMAGE_PLANNER (or the ``planner`` settings given instead)."""
    import airl

    p = {**IMAGE_PLANNER, **(planner or {})}
    kwargs = {"temperature": IMAGE_TEMPERATURE, "target_ess": p["target_ess"], "iterations": p["iterations"],
              "delay_steps": p["delay_steps"], **kwargs}
    return airl.MppiConfig(seed=seed, **kwargs)


def image_costs(desired_speed: float = 5.0, planner: Mapping | None = None) -> list:
    """The cost terms of the image-space methods: the paper's speed term, and the image crash
    term with OUTSIDE_IMAGE_COST, the simulator's body as footprint and the costmap memory of
    IMAGE_PLANNER (or of ``planner``)."""
    from airl.costs import ImageCrashCost, SpeedCost
    from airl.sim.env import body_footprint

    p = {**IMAGE_PLANNER, **(planner or {})}
    body = body_footprint() if p["footprint"] else {}
    return [SpeedCost(desired_speed=desired_speed),
            ImageCrashCost(outside_cost=OUTSIDE_IMAGE_COST, memory=p["memory"], **body)]


def image_mppi(camera: Any, desired_speed: float = 5.0, seed: int = 0, config: Any = None, costs: list | None = None,
               model: Any = None, planner: Mapping | None = None, **config_changes: Any):
    """The image-space planner of AIRL, ACP and the oracle: one place for its settings."""
    import airl

    p = {**IMAGE_PLANNER, **(planner or {})}
    config = config or image_mppi_config(seed, planner, **config_changes)
    costs = costs if costs is not None else image_costs(desired_speed, planner)
    return airl.Mppi(config, model or airl.BicycleModel(p["model"]), camera=camera, costs=costs)


#: Commanded when the costmap has been missing too long: brake, wheels straight.
SAFE_STOP = np.array([-1.0, 0.0], np.float32)


class ObservationError(ValueError):
    """An observation that is incomplete, malformed, or carries what a vision controller
    must not see."""


def check_observation(obs: Any, image_shape: tuple[int, int, int] = (128, 160, 3)) -> None:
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
    speeds = np.asarray(obs["wheel_speeds"], dtype=np.float64)
    if speeds.shape != (4,):
        raise ObservationError(f"observation['wheel_speeds']: expected 4 values, got shape {speeds.shape}")
    for k in ("v_x", "v_y", "yaw_rate", "roll"):
        v = np.asarray(obs[k], dtype=np.float64)
        if v.size != 1 or not np.isfinite(v).all():
            raise ObservationError(f"observation[{k!r}]: expected one finite number, got {obs[k]!r}")
    if not np.isfinite(speeds).all():
        raise ObservationError(f"observation['wheel_speeds']: not finite: {speeds}")


def body_state(obs: Mapping) -> np.ndarray:
    """The state vector MPPI gets in image mode: the pose is zero (the image's own frame);
    only roll, v_x, v_y and yaw rate are measured."""
    return np.array([0.0, 0.0, 0.0, float(obs["roll"]), float(obs["v_x"]), float(obs["v_y"]), float(obs["yaw_rate"])])


class _CostmapPlanner:
    """The tail shared by the costmap methods: image-space MPPI on ``self.costmap``, with
    the costmap stage (begun at ``t0``) and MPPI timed apart."""

    mppi: Any
    costmap: np.ndarray | None

    def _plan(self, obs: Mapping, t0: float) -> np.ndarray:
        t1 = time.perf_counter()
        control = self.mppi.command(body_state(obs), self.costmap)
        self.stage_ms = {"costmap": (t1 - t0) * 1e3, "mppi": (time.perf_counter() - t1) * 1e3}
        return control

    @property
    def plan_pixels(self) -> np.ndarray:
        return self.mppi.nominal_pixels


class AirlController(_CostmapPlanner):
    """The paper's method: camera image -> ``CostmapExtractor`` -> binary costmap -> image-space
    MPPI. From the state it reads only v_x, v_y, yaw rate and roll.

    If the costmap stage raises or takes longer than ``costmap_budget_ms`` (default: one
    50 Hz period), MPPI keeps the last good costmap for up to ``hold_seconds``; after that
    it commands ``SAFE_STOP`` until a costmap arrives in time again.

    The costmap network runs on ``torch_threads`` threads (default 1). With 2, torch's
    OpenMP workers keep spinning after each call and slow MPPI's own threads: on 2 cores
    the loop's p99 was 16 ms with 2 torch threads and 7 ms with 1.
    """

    privileged = False
    name = "airl"

    def __init__(self, extractor: Any = None, mppi_config: Any = None, model: Any = None, camera: Any = None,
                 costmap_budget_ms: float = 20.0, hold_seconds: float = 0.2, desired_speed: float = 5.0,
                 torch_threads: int | None = 1, costs: list | None = None, planner: Mapping | None = None):
        import airl
        from airl.learning.costmap import CostmapExtractor

        if costmap_budget_ms <= 0 or hold_seconds < 0:
            raise ValueError("costmap_budget_ms must be > 0 and hold_seconds >= 0")
        self.costmap_budget_ms, self.hold_seconds = float(costmap_budget_ms), float(hold_seconds)
        if torch_threads:
            import torch

            torch.set_num_threads(torch_threads)
        self.extractor = extractor = extractor if extractor is not None else airl_extractor()
        self.camera = camera or airl.Camera()
        self.mppi = image_mppi(self.camera, desired_speed, config=mppi_config, costs=costs, model=model,
                               planner=planner_settings(self.name, planner))
        if isinstance(extractor, CostmapExtractor):
            # torch's first pass is several times slower (allocations, kernel choice): run it
            # now, or the first frame overruns the budget and the car starts on a safe stop.
            extractor(np.zeros((self.camera.height, self.camera.width, 3), np.uint8))
        self.dt = self.mppi.config.dt
        self.reset()

    def reset(self) -> None:
        self.mppi.reset()
        self.costmap: np.ndarray | None = None
        self._age = 0.0  # seconds since the last good costmap
        self.faults = 0
        self.safe_stops = 0
        self.stage_ms: dict[str, float] = {}

    def __call__(self, obs: Mapping) -> np.ndarray:
        check_observation(obs, (self.camera.height, self.camera.width, 3))
        t0 = time.perf_counter()
        try:
            fresh = self.extractor(obs["image"])
        except Exception:  # a failed costmap stage must not stop the car's loop
            fresh = None
        t1 = time.perf_counter()
        if fresh is not None and (t1 - t0) * 1e3 <= self.costmap_budget_ms:
            self.costmap, self._age = fresh, 0.0
        else:
            self.faults += 1
            self._age += self.dt
        if self.costmap is None or self._age > self.hold_seconds:
            self.safe_stops += 1
            self.stage_ms = {"costmap": (t1 - t0) * 1e3, "mppi": 0.0}
            return SAFE_STOP.copy()
        return self._plan(obs, t0)


class AcpController(_CostmapPlanner):
    """The ACP baseline: a costmap predicted directly from the image (ConvLSTM state carried
    from frame to frame), thresholded at 0.5, and image-space MPPI on it. ``acp`` is an ACP
    checkpoint or ``"pretrained"`` (the bundled one, trained on Track A)."""

    privileged = False
    name = "acp"

    def __init__(self, acp: Any = "pretrained", mppi_config: Any = None, camera: Any = None, torch_threads: int | None = 1,
                 desired_speed: float = 5.0, costs: list | None = None, planner: Mapping | None = None):
        import torch

        import airl
        from airl.learning.acp import load_acp

        if torch_threads:
            torch.set_num_threads(torch_threads)
        if acp == "pretrained":
            from airl.learning.pretrained import weights_path

            acp = weights_path().with_name("acp-A")
        self.net = load_acp(acp)
        self._torch = torch
        self.camera = camera or airl.Camera()
        self.mppi = image_mppi(self.camera, desired_speed, config=mppi_config, costs=costs, planner=planner_settings(self.name, planner))
        self.reset()

    def reset(self) -> None:
        self.mppi.reset()
        self._state = None
        self.costmap: np.ndarray | None = None
        self.stage_ms: dict[str, float] = {}

    def __call__(self, obs: Mapping) -> np.ndarray:
        check_observation(obs, (self.camera.height, self.camera.width, 3))
        t0 = time.perf_counter()
        self.costmap = self.costmap_of(obs["image"])
        return self._plan(obs, t0)

    def costmap_of(self, image: np.ndarray) -> np.ndarray:
        """The next frame's binary costmap (sigmoid > 0.5); the recurrent state moves on."""
        with self._torch.inference_mode():
            logits, self._state = self.net.step(self._torch.from_numpy(np.ascontiguousarray(image))[None], self._state)
        return (logits[0] > 0).float().numpy()


class E2EController:
    """The E2E IL baseline: the same trained network's own output."""

    privileged = False
    name = "e2e"

    def __init__(self, model: Any = "pretrained"):
        import torch

        from airl.learning.checkpoint import load_model

        self.model = load_model(model).eval()
        self._torch = torch
        self.image_shape = (self.model.config.height, self.model.config.image_width, 3)
        self.stage_ms: dict[str, float] = {}

    def reset(self) -> None:
        self.stage_ms = {}

    def __call__(self, obs: Mapping) -> np.ndarray:
        check_observation(obs, self.image_shape)
        t0 = time.perf_counter()
        torch = self._torch
        image = torch.from_numpy(np.ascontiguousarray(obs["image"]))[None]
        speeds = torch.from_numpy(np.asarray(obs["wheel_speeds"], np.float32))[None]
        out = self.model.predict(image, speeds)[0].numpy()
        self.stage_ms = {"network": (time.perf_counter() - t0) * 1e3}
        return out


class OracleController(_CostmapPlanner):
    """Image-space MPPI on the simulator's true costmap (border or off-track, as ACP's labels),
    rendered at the true pose: what any costmap predictor could at best give this planner and
    camera. Privileged, like the expert; a reference, not a method of the paper."""

    privileged = True
    name = "oracle"

    def __init__(self, track: Any, mppi_config: Any = None, camera: Any = None, desired_speed: float = 5.0,
                 costs: list | None = None, planner: Mapping | None = None):
        import airl
        from airl.sim import default_appearance
        from airl.sim.labels import true_costmap

        self._true_costmap = true_costmap
        self.camera = camera or airl.Camera()
        self.renderer = airl.Renderer(track, default_appearance(track), self.camera)
        self.mppi = image_mppi(self.camera, desired_speed, config=mppi_config, costs=costs, planner=planner_settings(self.name, planner))
        self.reset()

    def reset(self) -> None:
        self.mppi.reset()
        self.costmap: np.ndarray | None = None
        self.stage_ms: dict[str, float] = {}

    def __call__(self, obs: Mapping, info: Mapping) -> np.ndarray:
        t0 = time.perf_counter()
        state = np.asarray(info["state"], np.float64)
        labels = self.renderer.render(state[:3], roll=float(state[3]))[1]
        self.costmap = self._true_costmap(labels).astype(np.float32)
        return self._plan(obs, t0)


class ExpertController:
    """The map expert (world-mode MPPI on the track costmap with the true state), for
    reference. Privileged: it is called with the simulator's ``info``."""

    privileged = True
    name = "expert"

    def __init__(self, track: Any, desired_speed: float = 5.0, num_samples: int = 2048, seed: int = 0):
        from airl.sim import MapExpert, expert_config

        self.expert = MapExpert(track, expert_config(num_samples=num_samples, seed=seed), desired_speed=desired_speed)
        self.stage_ms: dict[str, float] = {}

    def reset(self) -> None:
        self.expert.reset()

    def __call__(self, obs: Mapping, info: Mapping) -> np.ndarray:
        t0 = time.perf_counter()
        out = np.asarray(self.expert(info), np.float32)
        self.stage_ms = {"mppi": (time.perf_counter() - t0) * 1e3}
        return out


METHODS = ("airl", "acp", "e2e", "expert", "oracle")


def make_controller(method: str, track: Any = None, desired_speed: float = 5.0, seed: int = 0, **kwargs: Any):
    """A controller by name: ``airl``, ``acp``, ``e2e`` or ``expert``."""
    if method in ("airl", "acp", "oracle"):
        kwargs.setdefault("mppi_config", image_mppi_config(seed, planner_settings(method, kwargs.get("planner"))))
        kwargs["desired_speed"] = desired_speed
    if method == "airl":
        return AirlController(**kwargs)
    if method == "e2e":
        return E2EController(**kwargs)
    if method == "acp":
        return AcpController(**kwargs)
    if method == "expert":
        if track is None:
            raise ValueError("the expert needs the track (it drives on the map)")
        return ExpertController(track, desired_speed=desired_speed, seed=seed, **kwargs)
    if method == "oracle":
        if track is None:
            raise ValueError("the oracle needs the track (it renders the true costmap)")
        return OracleController(track, **kwargs)
    raise ValueError(f"unknown method {method!r}; choose from {', '.join(METHODS)}")
