"""The frozen settings of the experiment, one place for each, with the tuning run that chose it.

Everything here was chosen on tuning starts (``airl eval`` base seed 1) on the training
track A and the tuning tracks ``random:100`` and ``random:101``, then frozen for every test
track. ``PROVENANCE`` names the record of each
choice; ``tests/test_package.py`` checks that every setting has one and that the record is
committed. Torch-free, imported by the controllers, the experiment and the CLI alike.
"""

from __future__ import annotations

from typing import Any, Sequence

#: The AIRL costmap's layer and binarisation rule.
AIRL_LAYER, AIRL_BINARIZE = "pool3", "positive"
#: The per-step cost of a predicted point outside the image, for the image-space methods.
OUTSIDE_IMAGE_COST = 1.0
#: MPPI's fixed temperature lambda for the image-space methods (the paper gives none), used
#: only where ``target_ess`` is 0.
IMAGE_TEMPERATURE = 10.0
#: The image-space planner's settings beyond the paper's.
IMAGE_PLANNER: dict[str, Any] = {
    "footprint": True,    # the simulator's 1.0 x 0.6 m body, not the CG alone
    "target_ess": 400.0,  # the temperature adapts each step to 400 of 2048 rollouts
    "iterations": 1,
    "delay_steps": 0,
    "memory": 0,          # earlier costmaps for points out of view
    "model": "kinematic",
    "outside_cost": OUTSIDE_IMAGE_COST,   # per predicted point the camera cannot see
    "temperature": IMAGE_TEMPERATURE,     # in force only where target_ess is 0
}
#: Per method, where its settings differ from ``IMAGE_PLANNER`` (chosen on its own tuning
#: starts). AIRL's coarse costmap leaves no free path for the 0.6 m wide body, so AIRL checks
#: the CG, as in the paper.
METHOD_PLANNER: dict[str, dict[str, Any]] = {"airl": {"footprint": False}}

#: Which record chose each setting (a committed file, and where in it).
PROVENANCE: dict[str, str] = {
    "AIRL_LAYER": "docs/results/ablation.md and docs/results/ablation_runs.csv (airl reproduce ablation): Track A, tuning seed 1, "
                  "attempts 0-9 each way, 20 runs per layer and rule, with IMAGE_PLANNER",
    "AIRL_BINARIZE": "docs/results/ablation.md and docs/results/ablation_runs.csv, the same ablation",
    "OUTSIDE_IMAGE_COST": "docs/results/outside_image.md and docs/results/outside_image_runs.csv (airl reproduce outside-image): "
                          "Track A, tuning seed 1, attempts 0-9 each way, AIRL and ACP, 0 against 1 and 3",
    "IMAGE_TEMPERATURE": "docs/results/temperature.md and docs/results/temperature_runs.csv (airl reproduce temperature): Track A, "
                         "tuning seed 1, attempts 0-3 each way, AIRL with target_ess 0; in force only where target_ess is 0",
    "IMAGE_PLANNER": "docs/planner_tuning.md and docs/results/planner_tuning_runs.csv: tuning seed 1 on A, random:100, random:101",
    "METHOD_PLANNER": "docs/planner_tuning.md, the airl rows (point against body)",
    "EXPERIMENT_SEED": "fixed before any run: the experiment's starts",
    "TUNING_SEED": "fixed before any run: disjoint from the experiment's starts",
}

#: The base seed of the experiment's starts, and the one kept for tuning.
EXPERIMENT_SEED, TUNING_SEED = 0, 1


def planner_settings(method: str, overrides: dict | None = None) -> dict[str, Any]:
    """A method's image-planner settings: ``IMAGE_PLANNER``, the method's own, then
    ``overrides`` (``airl eval --planner``). An unknown key is a ValueError."""
    unknown = sorted(set(overrides or {}) - set(IMAGE_PLANNER))
    if unknown:
        raise ValueError(f"planner: unknown settings {unknown}; expected keys among {', '.join(IMAGE_PLANNER)}")
    return {**IMAGE_PLANNER, **METHOD_PLANNER.get(method, {}), **(overrides or {})}


def parse_planner(items: Sequence[str]) -> dict:
    """``["footprint=0", "target_ess=200"]`` -> overrides of ``IMAGE_PLANNER``, typed as its
    values; an unknown key or a bad value is a ValueError."""
    out: dict = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or key not in IMAGE_PLANNER:
            raise ValueError(f"planner setting {item!r}: expected KEY=VALUE with KEY one of {', '.join(IMAGE_PLANNER)}")
        kind = type(IMAGE_PLANNER[key])
        try:
            if kind is bool:
                if value.lower() not in ("0", "1", "true", "false"):
                    raise ValueError(value)
                out[key] = value.lower() in ("1", "true")
            else:
                out[key] = kind(value)
        except ValueError:
            raise ValueError(f"planner setting {item!r}: {value!r} is not a {kind.__name__}") from None
    return out
