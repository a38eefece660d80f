"""The one method registry: every controller the CLI, the experiment and the report know.

A method is either an image-space planner on a costmap source (AIRL, ACP, the oracle: the
same ``ImageMppiController`` with another source) or a controller of its own (E2E IL, the map
expert). Adding a method is one ``register(Method(...))``:

>>> from airl.control.methods import Method, register, make_controller
>>> register(Method("mine", "image-space MPPI on my costmap", source=lambda track, camera: MySource()))
>>> controller = make_controller("mine")

A method with ``options`` takes variants as ``name:value:value``, given to its factory by
keyword: ``airl:conv4:adaptive`` (layer and rule), ``airl:::pan-cpu-A`` (bundled weights by
name), ``airl:pool3:otsu::auto`` (the polarity), ``airl:conv6::::vbp`` (how the kernels are
reduced: ``mean``, ``max``, ``weighted``, ``vbp``), ``airl::::::subtract`` (a per-pixel baseline
off the heatmap: ``none``, ``subtract``, ``standardise``). Trailing options may be left out and
an empty one keeps its default.
"""

from __future__ import annotations

import inspect
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from airl import settings as _settings


@dataclass(frozen=True)
class Method:
    """``source(track, camera, **options)`` gives a costmap source for the image-space planner;
    ``controller(track, desired_speed, seed, **options)`` gives a controller of its own. One of
    the two. ``needs_track``: it reads the track (the map, the true costmap), so it is built
    per track; ``privileged``: it is handed the simulator's ``info`` (a reference, not a vision
    method). ``planner(**options)``, for an image-space method, gives the planner settings
    its weights imply (IRL's learned out-of-view cost), over the method's own and under the
    caller's."""

    name: str
    summary: str
    source: Callable[..., Any] | None = None
    controller: Callable[..., Any] | None = None
    options: tuple[str, ...] = ()
    needs_track: bool = False
    privileged: bool = False
    planner: Callable[..., dict] | None = None

    def __post_init__(self) -> None:
        if (self.source is None) == (self.controller is None):
            raise ValueError(f"method {self.name!r}: give a source or a controller, not both or neither")
        if not self.name or ":" in self.name:
            raise ValueError(f"method name {self.name!r}: expected a non-empty name without ':'")

    @property
    def image_space(self) -> bool:
        return self.source is not None


METHODS: dict[str, Method] = {}


def register(method: Method, replace: bool = False) -> Method:
    """Adds a method to the registry (a second one of the same name needs ``replace``)."""
    if method.name in METHODS and not replace:
        raise ValueError(f"method {method.name!r} is registered already; pass replace=True")
    METHODS[method.name] = method
    return method


def names() -> str:
    """The registered methods, with their variants, for messages and --help."""
    return ", ".join(m.name + (f" (or {m.name}:{':'.join(o.upper() for o in m.options)}, trailing ones optional)"
                               if len(m.options) > 1 else f" (or {m.name}:{m.options[0].upper()})" if m.options else "")
                     for m in METHODS.values())


def parse_method(spec: str) -> tuple[Method, dict[str, str]]:
    """``"airl"`` or ``"airl:conv4:adaptive"`` -> the method and the options it names (an
    empty value is left out, so the factory's default stands)."""
    if not isinstance(spec, str):
        raise TypeError(f"method: expected a name, got {type(spec).__name__}")
    name, *values = spec.split(":")
    method = METHODS.get(name)
    if method is None or len(values) > len(method.options):
        raise ValueError(f"unknown method {spec!r}; choose from {names()}")
    return method, {k: v for k, v in zip(method.options, values) if v != ""}


def make_controller(method: str, track: Any = None, desired_speed: float | None = None, seed: int = 0,
                    settings: dict | None = None, planner: dict | None = None, **kwargs: Any):
    """A controller by name (``METHODS``). ``desired_speed`` defaults to the track's (or the
    speed term's own default without a track); ``settings`` set the image-space planner over
    the frozen ones (``airl.settings.setting_names``, as ``--set`` gives them; ``extractor.*``
    goes to AIRL's costmap source; ``planner=`` is their old name). ``kwargs`` go to whichever
    takes them: the method's own factory (E2E's ``network``, the expert's ``num_samples``), its
    costmap source (the oracle's ``labels=`` or ``costmap=`` callable, for a world without a
    project ``Track``) or ``ImageMppiController``; any other is a TypeError that lists what
    the method takes. ``seed`` is every run's: E2E IL is deterministic, so it changes nothing
    there. A setting that something given beside it would replace is a ValueError."""
    from airl.control.controllers import ImageMppiController

    import airl

    m, options = parse_method(method)
    given = _settings.checked(_renamed_argument(settings, planner, "make_controller"), "settings")
    if isinstance(track, str):
        track = airl.Track.named(track)
    elif track is not None and not isinstance(track, airl.Track):
        raise TypeError(f"track: expected an airl.Track or a track name, got {type(track).__name__}")
    own = _arguments(m.source or m.controller) - {"track", "camera", "desired_speed", "seed", *m.options}
    planner_takes = _arguments(ImageMppiController) - {"source", "name", "desired_speed", "seed", "settings", "planner"} | {"camera"}
    takes = own | (planner_takes if m.image_space else set())
    unknown = sorted(set(kwargs) - takes)
    if unknown:
        raise TypeError(f"{unknown[0]}: the method {m.name!r} takes no such argument; it takes "
                        f"{', '.join(sorted(takes | {'track', 'desired_speed', 'seed'} | ({'settings'} if m.image_space else set())))}")
    source_kwargs = {k: kwargs.pop(k) for k in list(kwargs) if k in own}
    if m.needs_track and track is None and not source_kwargs:
        raise ValueError(f"track: the method {m.name!r} needs the track")
    # With costs= the given terms are the whole cost: the track's v_d has no term to set, so
    # only a desired_speed the caller gave can clash (ImageMppiController refuses it).
    if desired_speed is None and track is not None and not (m.image_space and kwargs.get("costs") is not None):
        desired_speed = track.desired_speed
    if not m.image_space:
        if given:
            raise ValueError(f"settings {sorted(given)}: {m.name!r} is not an image-space method; they set its planner")
        return m.controller(track=track, desired_speed=desired_speed, seed=seed, **options, **source_kwargs)
    camera = kwargs.pop("camera", None) or airl.Camera()
    extractor = _extractor_settings(m, options, source_kwargs, given)
    source = m.source(track=track, camera=camera, **options, **extractor, **source_kwargs)
    return ImageMppiController(source, name=method, camera=camera, desired_speed=desired_speed, seed=seed,
                               settings={**_own_settings(m, kwargs), **_implied(m, options, kwargs), **given}, **kwargs)


def _renamed_argument(settings: Any, planner: Any, owner: str) -> Any:
    """``settings=``, or its old name ``planner=`` with a DeprecationWarning; not both."""
    if planner is None:
        return settings
    if settings is not None:
        raise ValueError(f"planner: is the old name of settings=; give settings= alone ({owner})")
    warnings.warn(f"{owner}(planner=) is now settings=; the old name goes in the next release", DeprecationWarning, stacklevel=3)
    return planner


def _own_settings(m: Method, kwargs: Mapping) -> dict[str, Any]:
    """The method's own planner settings (``METHOD_PLANNER``), less those of an object given
    beside them: with ``costs=`` the default terms', with ``mppi_config=`` the config's, with
    ``model=`` the model's (they are the method's choice, not the caller's, so they yield)."""
    from airl.control.planner import DEFAULT_TERM_SETTINGS

    given = {"costs": DEFAULT_TERM_SETTINGS, "mppi_config": ("mppi.",), "model": ("model.",)}
    yields = tuple(p for arg, prefixes in given.items() if kwargs.get(arg) is not None for p in prefixes)
    return {k: v for k, v in _settings.METHOD_PLANNER.get(m.name, {}).items() if not (yields and k.startswith(yields))}


def _implied(m: Method, options: Mapping, kwargs: Mapping) -> dict[str, Any]:
    """The planner settings a method's weights imply (``Method.planner``), less the cost terms'
    where ``costs=`` replaces them."""
    if m.planner is None or kwargs.get("costs") is not None:
        return {}
    return dict(m.planner(**{k: v for k, v in options.items() if k in _arguments(m.planner)}))


def _extractor_settings(m: Method, options: Mapping, source_kwargs: Mapping, given: dict) -> dict[str, Any]:
    """``extractor.*`` taken out of ``given`` for the costmap source, as ``airl:LAYER:RULE``
    gives them; one named twice (in the spec, as a keyword and as a setting) is a ValueError."""
    extractor = {k.split(".", 1)[1]: given.pop(k) for k in [k for k in given if k.startswith("extractor.")]}
    if not extractor:
        return {}
    takes = _arguments(m.source) & set(_settings.EXTRACTOR)
    if not takes:
        raise ValueError(f"settings extractor.{', extractor.'.join(extractor)}: the method {m.name!r} has no feature extractor")
    unknown = sorted(set(extractor) - takes)
    if unknown:
        raise ValueError(f"settings extractor.{', extractor.'.join(unknown)}: the method {m.name!r}'s extractor takes "
                         f"extractor.{', extractor.'.join(sorted(takes))}")
    for key in sorted(extractor):
        if options.get(key) is not None:
            raise ValueError(f"settings extractor.{key}: the method spec already names it; give it once")
        if source_kwargs.get(key) is not None:
            raise ValueError(f"settings extractor.{key}: the keyword {key}= is given too; give it once")
    return extractor


def _arguments(fn: Callable) -> set[str]:
    """The keyword arguments a factory or class takes."""
    return {n for n, p in inspect.signature(fn).parameters.items() if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}


#: ``airl:...:POLARITY``: the extractor's ``invert``.
POLARITY = {"plain": False, "inverted": True, "auto": "auto"}


def _weights(weights: str | None, network: Any) -> Any:
    """A spec's WEIGHTS (a bundled network's name) or the ``network=`` argument, not both."""
    if weights is None:
        return network
    if not (isinstance(network, str) and network == "pretrained"):
        raise ValueError(f"weights {weights!r}: the method names its weights and network= is given too; give one")
    from airl.learning.pretrained import check_bundled

    return check_bundled(weights)


def _airl(track: Any, camera: Any, layer: str | None = None, binarize: str | None = None, weights: str | None = None,
          polarity: str | None = None, network: Any = "pretrained", invert: bool | str | None = None, border: int | None = None,
          islands: int | None = None, ahead: Any = None, reduce: str | None = None, baseline: str | None = None,
          runtime: str | None = None):
    from airl.control.sources import ExtractorSource

    if polarity is not None:
        if polarity not in POLARITY:
            raise ValueError(f"polarity {polarity!r}: expected one of {', '.join(POLARITY)}")
        if invert is not None:
            raise ValueError(f"polarity {polarity!r}: the method names its polarity and invert= is given too; give one")
        invert = POLARITY[polarity]
    if invert == "auto" and ahead is None:
        import airl
        from airl.learning.binarize import AHEAD, ground_patch

        if (camera.width, camera.height) != (airl.IMAGE_WIDTH, airl.IMAGE_HEIGHT):
            # The free patch just ahead of the car, as the planner's own camera sees it.
            ahead = ground_patch(camera)
            if not ahead.any():
                raise ValueError(f"invert='auto': camera= sees no ground {AHEAD[0]:g}-{AHEAD[1]:g} m ahead of the car, so the free "
                                 "patch it reads has no pixels; give ahead= a mask of road pixels (a bool or 0/1 array of the "
                                 "camera's height x width), or a fixed polarity")
    return ExtractorSource(layer=layer, binarize=binarize, image_shape=(camera.height, camera.width), network=_weights(weights, network),
                           invert=invert, border=border, islands=islands, ahead=ahead, reduce=reduce,
                           baseline=baseline, runtime=runtime)


def _acp(track: Any, camera: Any, weights: str | None = None):
    from airl.control.sources import AcpSource

    if weights is None:
        return AcpSource()
    from airl.learning.pretrained import check_acp, weights_path

    return AcpSource(weights_path(check_acp(weights)))


def _irl_weights(weights: str | None) -> Any:
    from airl.learning.pretrained import IRL_NAME, check_irl, weights_path

    return weights_path(check_irl(IRL_NAME if weights is None else weights))


def _irl(track: Any, camera: Any, weights: str | None = None):
    from airl.control.sources import IrlSource

    return IrlSource(_irl_weights(weights))


def _irl_planner(weights: str | None = None) -> dict[str, Any]:
    """What an IRL checkpoint fixes of the planner it drives: the out-of-view cost it learned,
    the footprint its visitations counted, and the settings it was chosen on validation to
    drive with (its ``"drive"``, such as ``image.coeff``)."""
    from airl.learning.irl_model import drive_settings, outside_cost, read_irl_meta

    path = _irl_weights(weights)
    return {**drive_settings(path), "image.outside_cost": outside_cost(path),
            "image.footprint": read_irl_meta(path)["footprint"] == "body"}


def _oracle(track: Any, camera: Any, labels: Callable | None = None, costmap: Callable | None = None):
    from airl.control.sources import TrueCostmapSource

    return TrueCostmapSource(track, camera, labels=labels, costmap=costmap)


def _e2e(track: Any, desired_speed: Any, seed: int, weights: str | None = None, network: Any = "pretrained",
         torch_threads: int | None = 1, observation_limits: Any = None):
    from airl.control.controllers import E2EController

    return E2EController(_weights(weights, network), torch_threads=torch_threads, observation_limits=observation_limits)


def _expert(track: Any, desired_speed: Any, seed: int, num_samples: int | None = None):
    from airl.control.controllers import ExpertController

    return ExpertController(track, desired_speed=desired_speed, seed=seed, **({} if num_samples is None else {"num_samples": num_samples}))


register(Method("airl", "the paper's method: image-space MPPI on the forward-heatmap costmap (bundled weights)",
                source=_airl, options=("layer", "binarize", "weights", "polarity", "reduce", "baseline")))
register(Method("acp", "baseline: image-space MPPI on a directly predicted costmap (bundled ACP; acp:acp-A the A-only one)",
                source=_acp, options=("weights",)))
register(Method("irl", "image-space MPPI on a costmap learned from the demonstrations by MaxEnt IRL (airl train-irl; "
                "irl:RUN/last names a run's)", source=_irl, options=("weights",), planner=_irl_planner))
register(Method("e2e", "baseline: the imitation network's own output (E2E IL)", controller=_e2e, options=("weights",)))
register(Method("expert", "privileged: world-mode MPPI on the track map with the true state", controller=_expert,
                needs_track=True, privileged=True))
register(Method("oracle", "privileged: image-space MPPI on the true costmap at the true pose", source=_oracle,
                needs_track=True, privileged=True))


def settings_in_force(method: str, settings: dict | None = None, costs: list | None = None, desired_speed: float | None = None,
                      planner: dict | None = None) -> dict[str, Any]:
    """Every setting a method runs with, for the record beside the results: the planner is
    built (the frozen settings, the method's own and ``settings`` over them; ``costs``, the
    terms given to ``make_controller``, in place of the default ones) and read back
    (``airl.control.planner.record``), so no term that is not in force is reported. The
    extractor's settings (``extractor.*``) are the frozen ones with the spec's and
    ``settings``' over them, as the source is made. Without ``desired_speed`` (or
    ``speed.desired_speed``) the speed term's is recorded as None: each track's own. ``{}`` for
    a method that is not an image-space planner (an evaluation's settings set its planners;
    ``costs`` beside such a method is a ValueError)."""
    import airl

    from airl.control.planner import PlannerSettings, record, refuse_beside

    m, options = parse_method(method)
    given = _settings.checked(_renamed_argument(settings, planner, "settings_in_force"), "settings")
    if not m.image_space:  # an evaluation's settings are its planners'; this method has none
        if costs is not None:
            raise ValueError(f"costs: {m.name!r} is not an image-space method; they set its planner")
        return {}
    extractor = _extractor_settings(m, options, {}, given)
    refuse_beside(given, desired_speed, costs, owner="settings_in_force")
    kwargs = {} if costs is None else {"costs": costs}
    built = PlannerSettings.of({**_own_settings(m, kwargs), **_implied(m, options, kwargs), **given})
    mppi, terms = built.build(airl.Camera(), desired_speed, costs=costs)
    chosen = record(mppi, terms, given_costs=costs is not None)
    if costs is None and desired_speed is None and given.get("speed.desired_speed") is None:
        chosen["speed.desired_speed"] = None  # each track's own
    if "layer" in _arguments(m.source):
        polarity = {"invert": POLARITY[options["polarity"]]} if "polarity" in options else {}
        spec = {k: v for k, v in options.items() if k in _settings.EXTRACTOR}
        frozen = {**_settings.EXTRACTOR, "invert": _settings.AIRL_INVERT}
        chosen.update({f"extractor.{k}": v for k, v in {**frozen, **spec, **polarity, **extractor}.items()})
    return chosen
