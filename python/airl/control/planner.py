"""The image-space planner of AIRL, ACP and the oracle, built from one settings tree.

Every key is named after the object it sets (``airl.settings.setting_names``): ``mppi.*`` the
``MppiConfig``, ``model.*`` the ``BicycleModel``, ``speed.*``, ``crash.*`` and
``clearance.*`` and ``image.*`` the cost terms, ``extractor.*`` AIRL's ``CostmapExtractor`` (its source's,
not the planner's). ``PlannerSettings.of`` reads the frozen ``IMAGE_PLANNER`` with a run's
settings over it into one frozen object per group, and ``build`` makes the planner; what is in
force is read back from the objects built (``record``), so the record cannot name a term that
is not there.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any, Mapping

from airl import settings

#: The cost terms' namespaces, by the term's class name.
TERM_GROUPS = {"SpeedCost": "speed", "ImageCrashCost": "crash", "ClearanceCost": "clearance", "ImageCost": "image"}
#: The prefixes of the default terms' settings: with ``costs=`` given they have no term to set.
DEFAULT_TERM_SETTINGS = tuple(f"{g}." for g in TERM_GROUPS.values())


def _params(p: Mapping, group: str, skip: tuple[str, ...] = ()) -> tuple[tuple[str, Any], ...]:
    """The settings of ``group`` given (``group.KEY``), as sorted keyword items; the rest keep
    the object's own defaults."""
    return tuple(sorted((k[len(group) + 1 :], v) for k, v in p.items() if k.startswith(group + ".") and k[len(group) + 1 :] not in skip))


@dataclass(frozen=True)
class ModelSettings:
    """``model.*``: the motion model and how the planner steps it."""

    name: str
    integrator: str | None = None

    def build(self):
        import airl

        integrator = self.integrator or settings.MODEL_INTEGRATOR.get(self.name)
        try:
            return airl.BicycleModel(self.name, **({} if integrator is None else {"integrator": integrator}))
        except ValueError as e:
            key = "model.integrator" if "integrator" in str(e) else "model.name"
            raise ValueError(f"{key}: {e}") from None


@dataclass(frozen=True)
class MppiSettings:
    """``mppi.*``: the ``MppiConfig`` fields given; the rest keep the core's defaults."""

    fields: tuple[tuple[str, Any], ...] = ()

    def build(self, seed: int, **run: Any):
        import airl

        return airl.MppiConfig(seed=seed, **dict(self.fields), **run)


@dataclass(frozen=True)
class SpeedSettings:
    """``speed.*``: the paper's speed term."""

    params: tuple[tuple[str, Any], ...] = ()

    def build(self, desired_speed: float | None):
        from airl.costs import SpeedCost

        given = dict(self.params)
        if given.get("desired_speed") is None:  # speed.desired_speed, given, wins over the track's
            given.pop("desired_speed", None)
            if desired_speed is not None:
                given["desired_speed"] = desired_speed
        return SpeedCost(**given)


@dataclass(frozen=True)
class CrashSettings:
    """``crash.*``: the image crash term, in force unless ``coeff`` is 0; ``footprint`` puts
    the simulator's body outline on it (else the CG alone), ``ego_mask`` the pixels of the
    car's own body."""

    footprint: bool
    outside_cost: float
    memory: int
    ego_mask: Any = field(default=None, compare=False)
    params: tuple[tuple[str, Any], ...] = ()

    def build(self):
        from airl.costs import ImageCrashCost
        from airl.sim.env import body_footprint

        if dict(self.params).get("coeff") == 0:  # a term that adds nothing is left out
            return None
        body = body_footprint() if self.footprint else {}
        mask = self.ego_mask
        if isinstance(mask, (str, os.PathLike)):
            import numpy as np

            try:
                mask = np.load(mask, allow_pickle=False)
            except (OSError, ValueError) as e:
                raise ValueError(f"crash.ego_mask: expected a .npy file of the (height, width) mask ({e})") from None
        mask = {} if mask is None else {"ego_mask": mask}
        return ImageCrashCost(outside_cost=self.outside_cost, memory=self.memory, **body, **mask, **dict(self.params))


@dataclass(frozen=True)
class ClearanceSettings:
    """``clearance.*``: the clearance term, in force where ``weight`` is above 0."""

    weight: float
    params: tuple[tuple[str, Any], ...] = ()

    def build(self):
        from airl.costs import ClearanceCost

        return ClearanceCost(weight=self.weight, **dict(self.params)) if self.weight > 0 else None


@dataclass(frozen=True)
class ImageSettings:
    """``image.*``: the image cost term (a learned costmap's value under the car), in force
    where ``coeff`` is above 0; ``footprint`` as the crash term's."""

    coeff: float
    footprint: bool
    outside_cost: float

    def build(self):
        from airl.costs import ImageCost
        from airl.sim.env import body_footprint

        if not self.coeff > 0:
            return None
        return ImageCost(coeff=self.coeff, outside_cost=self.outside_cost, **(body_footprint() if self.footprint else {}))


@dataclass(frozen=True)
class PlannerSettings:
    """The image-space planner's settings, one frozen group per object it builds."""

    mppi: MppiSettings
    model: ModelSettings
    speed: SpeedSettings
    crash: CrashSettings
    clearance: ClearanceSettings
    image: ImageSettings

    @classmethod
    def of(cls, planner: Mapping | None = None) -> PlannerSettings:
        """The frozen ``IMAGE_PLANNER`` with ``planner`` over it (old keys with a
        DeprecationWarning). An unknown key, or ``extractor.*`` (the costmap source's, not
        the planner's), is a ValueError."""
        given = settings.checked(planner)
        source = sorted(k for k in given if k.startswith("extractor."))
        if source:
            raise ValueError(f"settings {', '.join(source)}: they set the costmap source's CostmapExtractor, not the planner; "
                             "give them to make_controller (or the extractor itself)")
        p = {**settings.IMAGE_PLANNER, **given}
        return cls(
            mppi=MppiSettings(_params(p, "mppi")),
            model=ModelSettings(p["model.name"], p["model.integrator"]),
            speed=SpeedSettings(_params(p, "speed")),
            crash=CrashSettings(bool(p["crash.footprint"]), p["crash.outside_cost"], p["crash.memory"], p.get("crash.ego_mask"),
                                _params(p, "crash", skip=("footprint", "outside_cost", "memory", "ego_mask"))),
            clearance=ClearanceSettings(p["clearance.weight"], _params(p, "clearance", skip=("weight",))),
            image=ImageSettings(float(p["image.coeff"]), bool(p["image.footprint"]), float(p["image.outside_cost"])),
        )

    def costs(self, desired_speed: float | None = None) -> list:
        """The default cost terms: speed, image crash (unless its coeff is 0), clearance where
        its weight is above 0 and the image cost where its coeff is."""
        terms = [self.speed.build(desired_speed), self.crash.build(), self.clearance.build(), self.image.build()]
        return [t for t in terms if t is not None]

    def build(self, camera: Any, desired_speed: float | None = None, seed: int = 0, config: Any = None, costs: list | None = None,
              model: Any = None, **run: Any):
        """The planner: ``config``, ``costs`` and ``model``, where given, replace what these
        settings build (the caller refuses settings beside them: ``refuse_beside``)."""
        import airl

        config = config if config is not None else self.mppi.build(seed, **run)
        costs = costs if costs is not None else self.costs(desired_speed)
        return airl.Mppi(config, model if model is not None else self.model.build(), camera=camera, costs=costs), costs


def image_mppi_config(seed: int = 0, settings: Mapping | None = None, **run: Any):
    """The MPPI config of the image-space methods: the frozen ``IMAGE_PLANNER``'s ``mppi.*``
    (or ``settings``' over it), ``seed`` and the run's ``num_threads``."""
    return PlannerSettings.of(settings).mppi.build(seed, **run)


def image_costs(desired_speed: float | None = None, settings: Mapping | None = None) -> list:
    """The cost terms of the image-space methods (``PlannerSettings.costs``)."""
    return PlannerSettings.of(settings).costs(desired_speed)


def planner_model(settings: Mapping | None = None):
    """The image-space planner's motion model (``model.*``)."""
    return PlannerSettings.of(settings).model.build()


def image_mppi(camera: Any, desired_speed: float | None = None, seed: int = 0, config: Any = None, costs: list | None = None,
               model: Any = None, settings: Mapping | None = None, **run: Any):
    """The image-space planner of AIRL, ACP and the oracle: one place for its settings."""
    return PlannerSettings.of(settings).build(camera, desired_speed, seed, config, costs, model, **run)[0]


def refuse_beside(planner: Mapping | None, desired_speed: Any = None, costs: Any = None, config: Any = None, model: Any = None,
                  num_threads: Any = None, owner: str = "ImageMppiController") -> None:
    """A setting beside the object that replaces what it builds would be ignored, so it is a
    ValueError that names both: ``costs=`` (the terms are the whole cost) beside ``speed.*``,
    ``crash.*``, ``clearance.*`` or ``desired_speed``; ``mppi_config=`` beside ``mppi.*`` or
    ``num_threads``; ``model=`` beside ``model.*``."""
    given = settings.canonical(planner)
    clashes = []
    if costs is not None:
        keys = sorted(k for k in given if k.startswith(DEFAULT_TERM_SETTINGS))
        keys += ["desired_speed"] if desired_speed is not None else []
        if keys:
            clashes.append(f"costs: the given cost terms are the whole cost, so {', '.join(keys)} would be ignored; set them on the "
                           "terms (SpeedCost(desired_speed=...), ImageCrashCost(...), ClearanceCost(...)) or leave costs out")
    if config is not None:
        keys = sorted(k for k in given if k.startswith("mppi.")) + (["num_threads"] if num_threads is not None else [])
        if keys:
            clashes.append(f"mppi_config: it replaces the MPPI config the settings build, so {', '.join(keys)} would be ignored; "
                           "set them on the MppiConfig or leave mppi_config out")
    if model is not None:
        keys = sorted(k for k in given if k.startswith("model."))
        if keys:
            clashes.append(f"model: it replaces the motion model the settings build, so {', '.join(keys)} would be ignored; "
                           "give one of them")
    if clashes:
        raise ValueError(f"{owner}: " + "; ".join(clashes))


def _short(v: Any) -> Any:
    # The Rust side stores f32: show 0.9, not 0.8999999761581421.
    if isinstance(v, float):
        return float(f"{v:.7g}")
    if isinstance(v, (list, tuple)):
        return [_short(x) for x in v]
    return v


def term_record(term: Any) -> dict[str, Any]:
    """A cost term's parameters under its namespace (``crash.coeff``, ...), read off the term;
    a term of one's own is its repr under ``costs``."""
    group = TERM_GROUPS.get(type(term).__name__)
    if group is None:
        return {}
    out: dict[str, Any] = {}
    for name in dir(type(term)):
        if name.startswith("_"):
            continue
        value = getattr(term, name)
        if callable(value):
            continue
        if name == "ego_mask":
            value = None if value is None else f"mask {value.shape[0]}x{value.shape[1]}, {int(value.sum())} pixels"
        elif name == "footprint":  # as crash.footprint sets it: the simulator's outline, or the CG alone
            value = value is not None
        out[f"{group}.{name}"] = _short(value)
    return out


def record(mppi: Any, costs: list, given_costs: bool) -> dict[str, Any]:
    """What a built planner runs with, read off the objects themselves: the config's fields
    (``mppi.*``, the run's seed and threads aside), the model (``model.name``,
    ``model.integrator``) and each cost term's parameters; with ``costs=`` given, their
    reprs under ``costs`` too."""
    out = {f"mppi.{k}": _short(v) for k, v in mppi.config.to_dict().items() if k not in ("seed", "num_threads")}
    out["model.name"], out["model.integrator"] = mppi.model.kind, mppi.model.integrator
    for term in costs:
        out.update(term_record(term))
    if given_costs:
        out["costs"] = [repr(c) for c in costs]
    return out
