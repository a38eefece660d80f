"""The image-space planner of AIRL, ACP and the oracle, built from the frozen
``airl.settings.IMAGE_PLANNER`` with a run's settings over it: its MPPI config, cost terms and
motion model, in one place."""

from __future__ import annotations

from typing import Any, Mapping

from airl import settings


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
