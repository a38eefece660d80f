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
from dataclasses import dataclass
from typing import Any, Callable

from airl import settings


@dataclass(frozen=True)
class Method:
    """``source(track, camera, **options)`` gives a costmap source for the image-space planner;
    ``controller(track, desired_speed, seed, **options)`` gives a controller of its own. One of
    the two. ``needs_track``: it reads the track (the map, the true costmap), so it is built
    per track; ``privileged``: it is handed the simulator's ``info`` (a reference, not a vision
    method)."""

    name: str
    summary: str
    source: Callable[..., Any] | None = None
    controller: Callable[..., Any] | None = None
    options: tuple[str, ...] = ()
    needs_track: bool = False
    privileged: bool = False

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
                    planner: dict | None = None, **kwargs: Any):
    """A controller by name (``METHODS``). ``desired_speed`` defaults to the track's (or the
    speed term's own default without a track); ``planner`` overrides the frozen image-planner
    settings (image-space methods only: ``airl.settings.setting_names``, as ``--set`` gives
    them, ``extractor.*`` included). ``kwargs`` go to whichever takes them: the method's own
    factory (E2E's ``network``, the expert's ``num_samples``), its costmap source (the oracle's
    ``labels=`` or ``costmap=`` callable, for a world without a project ``Track``) or
    ``ImageMppiController``; any other is a TypeError that lists what the method takes.
    ``seed`` is every run's: E2E IL is deterministic, so it changes nothing there."""
    from airl.control.controllers import ImageMppiController
    from airl.control.planner import DEFAULT_TERM_SETTINGS, refuse_cost_settings

    import airl

    m, options = parse_method(method)
    if isinstance(track, str):
        track = airl.Track.named(track)
    elif track is not None and not isinstance(track, airl.Track):
        raise TypeError(f"track: expected an airl.Track or a track name, got {type(track).__name__}")
    own = _arguments(m.source or m.controller) - {"track", "camera", "desired_speed", "seed", *m.options}
    planner_takes = _arguments(ImageMppiController) - {"source", "name", "desired_speed", "seed", "planner"} | {"camera"}
    takes = own | (planner_takes if m.image_space else set())
    unknown = sorted(set(kwargs) - takes)
    if unknown:
        raise TypeError(f"{unknown[0]}: the method {m.name!r} takes no such argument; it takes "
                        f"{', '.join(sorted(takes | {'track', 'desired_speed', 'seed'} | ({'planner'} if m.image_space else set())))}")
    source_kwargs = {k: kwargs.pop(k) for k in list(kwargs) if k in own}
    if m.needs_track and track is None and not source_kwargs:
        raise ValueError(f"track: the method {m.name!r} needs the track")
    if m.image_space and kwargs.get("costs") is not None:
        # Checked before the track's v_d is filled in: only what the caller gave can clash.
        refuse_cost_settings(planner, desired_speed, also=COST_SETTINGS)
    elif desired_speed is None and track is not None:
        desired_speed = track.desired_speed
    if not m.image_space:
        if planner:
            raise ValueError(f"settings {sorted(planner)}: {m.name!r} is not an image-space method; they set its planner")
        return m.controller(track=track, desired_speed=desired_speed, seed=seed, **options, **source_kwargs)
    camera = kwargs.pop("camera", None) or airl.Camera()
    chosen = settings.planner_settings(m.name, planner)
    if kwargs.get("costs") is not None:
        # The given terms are the whole cost: the method's own settings of the default terms
        # (METHOD_PLANNER's) do not apply; the caller's were refused above.
        chosen = {k: v for k, v in chosen.items() if not k.startswith(DEFAULT_TERM_SETTINGS)}
    # extractor.layer and extractor.binarize go to the costmap source, as airl:LAYER:RULE does.
    extractor = {k.split(".", 1)[1]: chosen.pop(k) for k in [k for k in chosen if k.startswith("extractor.")]}
    if extractor:
        if not set(extractor) <= _arguments(m.source):
            raise ValueError(f"settings extractor.{', extractor.'.join(extractor)}: the method {m.name!r} has no feature extractor")
        both = sorted(set(extractor) & {k for k, v in options.items() if v is not None})
        if both:
            raise ValueError(f"settings extractor.{both[0]}: {method!r} already names it; give it once")
    source = m.source(track=track, camera=camera, **options, **extractor, **source_kwargs)
    return ImageMppiController(source, name=method, camera=camera, desired_speed=desired_speed, seed=seed, planner=chosen, **kwargs)


#: The planner settings that build the default cost terms (``image_costs``), beside ``crash.*``
#: and ``speed.*``: with ``costs=`` given they would be ignored, so they are refused.
COST_SETTINGS = ("footprint", "outside_cost", "memory")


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
          islands: int | None = None, ahead: Any = None, reduce: str | None = None, baseline: str | None = None):
    from airl.control.sources import ExtractorSource

    if polarity is not None:
        if polarity not in POLARITY:
            raise ValueError(f"polarity {polarity!r}: expected one of {', '.join(POLARITY)}")
        if invert is not None:
            raise ValueError(f"polarity {polarity!r}: the method names its polarity and invert= is given too; give one")
        invert = POLARITY[polarity]
    if invert == "auto" and ahead is None:
        import airl
        from airl.learning.binarize import ground_patch

        if (camera.width, camera.height) != (airl.IMAGE_WIDTH, airl.IMAGE_HEIGHT):
            # The free patch just ahead of the car, as the planner's own camera sees it.
            ahead = ground_patch(camera)
    return ExtractorSource(layer=layer, binarize=binarize, image_shape=(camera.height, camera.width), network=_weights(weights, network),
                           invert=invert, border=border, islands=islands, ahead=ahead, reduce=reduce,
                           baseline=baseline)


def _acp(track: Any, camera: Any, weights: str | None = None):
    from airl.control.sources import AcpSource

    if weights is None:
        return AcpSource()
    from airl.learning.pretrained import check_acp, weights_path

    return AcpSource(weights_path(check_acp(weights)))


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
register(Method("e2e", "baseline: the imitation network's own output (E2E IL)", controller=_e2e, options=("weights",)))
register(Method("expert", "privileged: world-mode MPPI on the track map with the true state", controller=_expert,
                needs_track=True, privileged=True))
register(Method("oracle", "privileged: image-space MPPI on the true costmap at the true pose", source=_oracle,
                needs_track=True, privileged=True))


def settings_in_force(method: str, planner: dict | None = None, costs: list | None = None) -> dict[str, Any]:
    """Every setting a method runs with (``airl.settings.setting_names``, with the method's own
    and ``planner`` over them), for the record beside the results; ``{}`` for a method that
    is not an image-space planner. With ``costs`` (the terms given to ``make_controller``)
    the default terms' settings are replaced by the terms themselves."""
    m, options = parse_method(method)
    if not m.image_space:
        return {}
    chosen = {**settings.setting_names(), **settings.planner_settings(m.name, planner)}
    if costs is not None:
        # Given terms replace the default ones: the default terms' settings are not in force.
        chosen = {k: v for k, v in chosen.items() if not (k.startswith(("crash.", "speed.")) or k in COST_SETTINGS)}
        chosen["costs"] = [repr(c) for c in costs]
    chosen.update({f"extractor.{k}": v for k, v in options.items() if v is not None})
    if "layer" not in _arguments(m.source):
        chosen = {k: v for k, v in chosen.items() if not k.startswith("extractor.")}
    return chosen
