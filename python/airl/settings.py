"""The frozen settings of the experiment, one place for each, with the tuning run that chose it.

Everything here was chosen on tuning starts (``airl eval`` base seed 1) on the training
track A and the tuning tracks ``random:100`` and ``random:101``, then frozen for every test
track. The table in ``docs/results/README.md`` names the record of each choice; a test
checks that every setting has one and that the record is committed. Torch-free, imported
by the controllers, the experiment and the CLI alike.
"""

from __future__ import annotations

import warnings
from typing import Any, Mapping, Sequence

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
#: Where the extractor's network runs (``CostmapExtractor(runtime=)``): torch, a run-time
#: dependency already; "onnxruntime" is an optional one.
AIRL_RUNTIME = "torch"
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
#: The image-space planner's settings beyond the paper's, each key named after the object it
#: sets (``crash.*`` the image crash term, ``clearance.*`` the clearance term, ``mppi.*`` the
#: MPPI config, ``model.*`` the motion model).
IMAGE_PLANNER: dict[str, Any] = {
    "crash.footprint": True,     # the simulator's 1.0 x 0.6 m body, not the CG alone
    "crash.outside_cost": OUTSIDE_IMAGE_COST,  # per predicted point the camera cannot see
    "crash.memory": 0,           # earlier costmaps for points out of view
    "clearance.weight": 2.0,     # the clearance term's weight (ClearanceCost, its reach 2 m); 0 leaves it out
    "mppi.target_ess": 400.0,    # the temperature adapts each step to 400 of 2048 rollouts
    "mppi.temperature": IMAGE_TEMPERATURE,  # in force only where target_ess is 0
    "mppi.iterations": 1,
    "mppi.delay_steps": 0,
    "model.name": "kinematic",
    "model.integrator": None,    # None: the model's own in MODEL_INTEGRATOR, else the core's
    "image.coeff": 0.0,          # the image cost term (ImageCost, a learned costmap's value); 0 leaves it out
    "image.footprint": True,     # it counts the simulator's body outline, not the CG alone
    "image.outside_cost": OUTSIDE_IMAGE_COST,  # its value of a point the camera cannot see
}
#: How the planner steps a model where ``model.integrator`` is not given: the dynamic model by
#: the midpoint rule (the simulator steps RK4); a model not named keeps the core's default
#: (the kinematic model's semi-implicit Euler).
MODEL_INTEGRATOR: dict[str, str] = {"dynamic": "midpoint"}
#: Per method, where its settings differ from ``IMAGE_PLANNER`` (chosen on its own tuning
#: starts). AIRL's coarse costmap leaves no free path for the 0.6 m wide body, so AIRL checks
#: the CG, as in the paper; and it lost two validation runs with the clearance term read at
#: every 4th step, so it reads every step (docs/research/clearance.md).
#: IRL's planner, in the training loop (``airl.learning.irl``) and driving, is the one its
#: costmap was fitted to: the speed term and the image cost term alone (``crash.coeff`` 0 and
#: ``clearance.weight`` 0 leave theirs out), at one temperature. MaxEnt's distribution is
#: exp(-S / lambda) at a fixed lambda, and a temperature that adapts to a target sample size
#: fixes the rollouts' spread whatever the costs, so the planner's visitation could not narrow
#: onto the expert's (tests/learning/test_irl.py measures it). Its out-of-view cost and
#: footprint are its checkpoint's (``airl.control.methods``).
METHOD_PLANNER: dict[str, dict[str, Any]] = {
    "airl": {"crash.footprint": False, "clearance.stride": 1},
    "irl": {"mppi.target_ess": 0.0, "crash.coeff": 0.0, "clearance.weight": 0.0, "image.coeff": 1.0},
}
#: The settings' old names, from before every key was named after its object: each still
#: works for one release, with a DeprecationWarning naming its new key.
RENAMED: dict[str, str] = {
    "footprint": "crash.footprint", "outside_cost": "crash.outside_cost", "memory": "crash.memory",
    "clearance": "clearance.weight", "model": "model.name", "dynamic_integrator": "model.integrator",
    "temperature": "mppi.temperature", "target_ess": "mppi.target_ess", "iterations": "mppi.iterations",
    "delay_steps": "mppi.delay_steps",
}

#: The base seed of the experiment's starts, and the one kept for tuning.
EXPERIMENT_SEED, TUNING_SEED = 0, 1


#: MppiConfig fields that a run sets, never ``--set``.
_MPPI_ELSEWHERE = ("seed", "num_threads")
#: The image crash term's parameters that ``--set crash.KEY`` reaches beside IMAGE_PLANNER's;
#: the body's outline is the simulator's (``crash.footprint`` turns it on).
_CRASH_KEYS = ("coeff", "threshold", "sticky")
#: The clearance term's parameters that ``--set clearance.KEY`` reaches beside its weight.
_CLEARANCE_KEYS = ("reach", "resolution", "stride")
#: The extractor's settings: ``CostmapExtractor``'s keywords, with AIRL's frozen values.
EXTRACTOR = {"layer": AIRL_LAYER, "binarize": AIRL_BINARIZE, "border": AIRL_BORDER, "islands": AIRL_ISLANDS,
             "reduce": AIRL_REDUCE, "baseline": AIRL_BASELINE, "runtime": AIRL_RUNTIME}


def canonical(given: Mapping | None, what: str = "settings", warn: bool = True) -> dict[str, Any]:
    """``given`` with every old key (``RENAMED``) under its new name, each with a
    DeprecationWarning (``warn``; off where a record written before the renaming is read
    back); an old and a new name of one setting given together are a ValueError."""
    if given is None:
        return {}
    if not isinstance(given, Mapping):
        raise TypeError(f"{what}: expected a dict of settings, got {type(given).__name__}")
    out: dict[str, Any] = {}
    for key, value in given.items():
        new = RENAMED.get(key, key)
        if new != key:
            if warn:
                warnings.warn(f"{what}: the setting {key!r} is now {new!r}; the old name goes in the next release",
                              DeprecationWarning, stacklevel=3)
            if new in given:
                raise ValueError(f"{what}: {key!r} and {new!r} are one setting ({new!r}); give it once")
        out[new] = value
    return out


def setting_names() -> dict[str, Any]:
    """Every key ``--set`` takes, with the value in force when it is not given:
    ``IMAGE_PLANNER``'s; ``mppi.FIELD`` for every other ``MppiConfig`` field; ``crash.KEY``,
    ``speed.KEY`` and ``clearance.KEY`` for the cost terms' parameters, ``crash.ego_mask``
    (None: no mask; a (height, width) bool or 0/1 array, or a .npy file of one); ``extractor.*`` for AIRL's costmap. The
    core's defaults are read from the Rust objects, so none is written twice."""
    from airl import _core

    names: dict[str, Any] = dict(IMAGE_PLANNER)
    names.update({f"mppi.{k}": v for k, v in _core.MppiConfig().to_dict().items() if k not in _MPPI_ELSEWHERE and f"mppi.{k}" not in names})
    crash = _core.ImageCrashCost()
    names.update({f"crash.{k}": getattr(crash, k) for k in _CRASH_KEYS})
    names["crash.ego_mask"] = None
    clearance = _core.ClearanceCost()
    names.update({f"clearance.{k}": getattr(clearance, k) for k in _CLEARANCE_KEYS})
    speed = _core.SpeedCost()
    names.update({"speed.coeff": speed.coeff, "speed.desired_speed": None})  # None: the track's own
    names.update({f"extractor.{k}": v for k, v in EXTRACTOR.items()})
    # The Rust side stores f32: show 0.9, not 0.8999999761581421.
    short = lambda v: float(f"{v:.7g}") if isinstance(v, float) else [short(x) for x in v] if isinstance(v, list) else v  # noqa: E731
    return {k: short(v) for k, v in names.items()}


def checked(given: Mapping | None, what: str = "settings") -> dict[str, Any]:
    """``canonical(given)``, with an unknown key a ValueError that lists the known ones."""
    given = canonical(given, what)
    known = setting_names()
    unknown = sorted(set(given) - set(known))
    if unknown:
        raise ValueError(f"{what}: unknown {unknown}; expected keys among {', '.join(known)}")
    return given


def planner_settings(method: str, overrides: Mapping | None = None) -> dict[str, Any]:
    """A method's image-planner settings: ``IMAGE_PLANNER``, the method's own, then
    ``overrides`` (``airl eval --set``; old names with a DeprecationWarning). An unknown key
    is a ValueError."""
    return {**IMAGE_PLANNER, **METHOD_PLANNER.get(method, {}), **checked(overrides)}


def _typed(item: str, value: str, default: Any) -> Any:
    kind = type(default)
    if default is None:
        return _untyped(item, value)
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
        return kind(value)
    except ValueError:
        name = kind.__name__
        shape = f"{len(default)} comma-separated numbers" if kind is list else f"{'an' if name[0] in 'aeiou' else 'a'} {name}"
        raise ValueError(f"setting {item!r}: {value!r} is not {shape}") from None


def _untyped(item: str, value: str) -> Any:
    """A setting whose default is None: ``model.integrator`` a name, ``crash.ego_mask`` a .npy
    file of the mask, ``speed.desired_speed`` a number."""
    key = item.partition("=")[0]
    if key == "model.integrator":
        return value
    if key == "speed.desired_speed":
        try:
            return float(value)
        except ValueError:
            raise ValueError(f"setting {item!r}: {value!r} is not a number") from None
    if key == "crash.ego_mask":  # the path stands in the record (eval.json); the planner loads it
        import numpy as np

        try:
            np.load(value, allow_pickle=False)
        except (OSError, ValueError) as e:
            raise ValueError(f"setting {item!r}: expected a .npy file of the (height, width) mask ({e})") from None
        return value
    raise ValueError(f"setting {item!r}: no parser for a setting without a default")


def parse_settings(items: Sequence[str]) -> dict:
    """``["crash.footprint=0", "mppi.num_samples=1024", "extractor.layer=conv6"]`` -> settings
    typed as their defaults (``setting_names``); an old key (``RENAMED``) is taken under its
    new name with a DeprecationWarning; an unknown key lists the valid ones, a bad value says
    what was expected. Both are ValueErrors."""
    known = setting_names()
    out: dict = {}
    for item in items:
        key, sep, value = item.partition("=")
        new = RENAMED.get(key, key)
        if not sep or new not in known:
            raise ValueError(f"setting {item!r}: expected KEY=VALUE with KEY one of {', '.join(known)}")
        if new != key:
            warnings.warn(f"setting {item!r}: {key!r} is now {new!r}; the old name goes in the next release", DeprecationWarning, stacklevel=2)
            item = f"{new}={value}"
        if new in out:
            raise ValueError(f"setting {item!r}: {new!r} is given twice")
        out[new] = _typed(item, value, known[new])
    return out


#: ``airl eval --planner``, from before ``--set``: the same parser.
parse_planner = parse_settings
