"""The frozen settings of the experiment, one place for each, with the tuning run that chose it.

Everything here was chosen on tuning starts (``airl eval`` base seed 1) on the training
track A and the tuning tracks ``random:100`` and ``random:101``, then frozen for every test
track. The table in ``docs/results/README.md`` names the record of each choice; a test
checks that every setting has one and that the record is committed. Torch-free, imported
by the controllers, the experiment and the CLI alike.
"""

from __future__ import annotations

from typing import Any, Sequence

#: The AIRL costmap's layer (20x16, the paper's coarser depth), binarisation rule and polarity
#: (``CostmapExtractor(invert=)``), for the bundled network ``pretrained.NAME``.
AIRL_LAYER, AIRL_BINARIZE, AIRL_INVERT = "pool3", "otsu", False
#: The heatmap's outer ring, in costmap pixels, replaced by its nearest pixel inside
#: (``CostmapExtractor(border=)``): where the convolutions' zero padding draws a frame.
AIRL_BORDER = 0
#: Cost islands cleared from the binary costmap (``CostmapExtractor(islands=)``): components
#: of at most this many pixels that touch none of the image's left, right and top edges.
AIRL_ISLANDS = 0
#: How the layer's kernels become one heatmap (``CostmapExtractor(reduce=)``): the paper's mean.
AIRL_REDUCE = "mean"
#: A per-pixel baseline taken off the heatmap (``CostmapExtractor(baseline=)``): the paper's none.
AIRL_BASELINE = "none"
#: The per-step cost of a predicted point outside the image, for the image-space methods.
OUTSIDE_IMAGE_COST = 1.0
#: MPPI's fixed temperature lambda for the image-space methods (the paper gives none), used
#: only where ``target_ess`` is 0.
IMAGE_TEMPERATURE = 10.0
#: How the map expert's MPPI draws its noise and steps its model (``MppiConfig(sampler=,
#: arithmetic=)``): as when the datasets were collected, so that they and the networks
#: trained on them stay valid. The image-space planners keep the core's defaults (both
#: ``"fast"``).
EXPERT_MPPI: dict[str, str] = {"sampler": "box_muller", "arithmetic": "exact"}
#: The image-space planner's settings beyond the paper's.
IMAGE_PLANNER: dict[str, Any] = {
    "footprint": True,    # the simulator's 1.0 x 0.6 m body, not the CG alone
    "target_ess": 400.0,  # the temperature adapts each step to 400 of 2048 rollouts
    "iterations": 1,
    "delay_steps": 0,
    "memory": 0,          # earlier costmaps for points out of view
    "model": "kinematic",
    "dynamic_integrator": "midpoint",  # how the planner steps the dynamic model (model=dynamic); the simulator steps RK4
    "outside_cost": OUTSIDE_IMAGE_COST,   # per predicted point the camera cannot see
    "temperature": IMAGE_TEMPERATURE,     # in force only where target_ess is 0
    "clearance": 2.0,     # the clearance term's weight (ClearanceCost, its reach 2 m); 0 leaves it out
}
#: Per method, where its settings differ from ``IMAGE_PLANNER`` (chosen on its own tuning
#: starts). AIRL's coarse costmap leaves no free path for the 0.6 m wide body, so AIRL checks
#: the CG, as in the paper; and it lost two validation runs with the clearance term read at
#: every 4th step, so it reads every step (docs/research/clearance.md).
METHOD_PLANNER: dict[str, dict[str, Any]] = {"airl": {"footprint": False, "clearance.stride": 1}}

#: The base seed of the experiment's starts, and the one kept for tuning.
EXPERIMENT_SEED, TUNING_SEED = 0, 1


#: MppiConfig fields that ``--set`` leaves to others: the planner's own keys above, and the
#: seed and threads, which a run sets.
_MPPI_ELSEWHERE = ("temperature", "target_ess", "iterations", "delay_steps", "seed", "num_threads")
#: The image crash term's parameters that ``--set crash.KEY`` reaches; footprint, memory and
#: outside_cost are the planner's keys, and the body's outline is the simulator's.
_CRASH_KEYS = ("coeff", "threshold", "sticky")
#: The clearance term's parameters that ``--set clearance.KEY`` reaches; its weight is the
#: planner's key ``clearance``.
_CLEARANCE_KEYS = ("reach", "resolution", "stride")


def setting_names() -> dict[str, Any]:
    """Every key ``--set`` takes, with the value in force when it is not given:
    ``IMAGE_PLANNER``'s keys as they are; ``mppi.FIELD`` for the other ``MppiConfig`` fields;
    ``crash.KEY``, ``speed.KEY`` and ``clearance.KEY`` for the cost terms' parameters; ``extractor.layer`` and
    ``extractor.binarize`` for AIRL's costmap. The defaults are read from the Rust objects,
    so none is written twice."""
    from airl import _core

    names: dict[str, Any] = dict(IMAGE_PLANNER)
    names.update({f"mppi.{k}": v for k, v in _core.MppiConfig().to_dict().items() if k not in _MPPI_ELSEWHERE})
    crash = _core.ImageCrashCost()
    names.update({f"crash.{k}": getattr(crash, k) for k in _CRASH_KEYS})
    clearance = _core.ClearanceCost()
    names.update({f"clearance.{k}": getattr(clearance, k) for k in _CLEARANCE_KEYS})
    speed = _core.SpeedCost()
    names.update({"speed.coeff": speed.coeff, "speed.desired_speed": None})  # None: the track's own
    names.update({"extractor.layer": AIRL_LAYER, "extractor.binarize": AIRL_BINARIZE, "extractor.border": AIRL_BORDER,
                  "extractor.islands": AIRL_ISLANDS, "extractor.reduce": AIRL_REDUCE, "extractor.baseline": AIRL_BASELINE})
    # The Rust side stores f32: show 0.9, not 0.8999999761581421.
    short = lambda v: float(f"{v:.7g}") if isinstance(v, float) else [short(x) for x in v] if isinstance(v, list) else v  # noqa: E731
    return {k: short(v) for k, v in names.items()}


def planner_settings(method: str, overrides: dict | None = None) -> dict[str, Any]:
    """A method's image-planner settings: ``IMAGE_PLANNER``, the method's own, then
    ``overrides`` (``airl eval --set`` or ``--planner``). An unknown key is a ValueError."""
    known = setting_names()
    unknown = sorted(set(overrides or {}) - set(known))
    if unknown:
        raise ValueError(f"settings: unknown {unknown}; expected keys among {', '.join(known)}")
    return {**IMAGE_PLANNER, **METHOD_PLANNER.get(method, {}), **(overrides or {})}


def _typed(item: str, value: str, default: Any) -> Any:
    kind = type(default)
    try:
        if kind is bool:
            if value.lower() not in ("0", "1", "true", "false"):
                raise ValueError(value)
            return value.lower() in ("1", "true")
        if kind is list:  # a pair of bounds or noise levels: "0.3,0.2"
            parts = [float(v) for v in value.split(",")]
            if len(parts) != len(default):
                raise ValueError(value)
            return parts
        return float(value) if default is None else kind(value)
    except ValueError:
        name = kind.__name__
        shape = f"{len(default)} comma-separated numbers" if kind is list else "a number" if default is None else \
            f"{'an' if name[0] in 'aeiou' else 'a'} {name}"
        raise ValueError(f"setting {item!r}: {value!r} is not {shape}") from None


def parse_settings(items: Sequence[str]) -> dict:
    """``["footprint=0", "mppi.num_samples=1024", "extractor.layer=conv6"]`` -> settings typed
    as their defaults (``setting_names``); an unknown key lists the valid ones, a bad value
    says what was expected. Both are ValueErrors."""
    known = setting_names()
    out: dict = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or key not in known:
            raise ValueError(f"setting {item!r}: expected KEY=VALUE with KEY one of {', '.join(known)}")
        out[key] = _typed(item, value, known[key])
    return out


#: ``airl eval --planner``, from before ``--set``: the same parser.
parse_planner = parse_settings
