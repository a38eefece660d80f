"""Costmap sources: where an image-space planner's costmap comes from.

A source is called once per control step and gives the costmap MPPI plans on: float32
(height, width) of the camera, 1 = cost, 0 = drivable. It is the one piece that differs
between AIRL, ACP and the oracle; the planner around it (``ImageMppiController``) is shared.

The protocol is small: ``__call__(obs, info=None)``, ``reset()`` and ``privileged``. A source
that is not privileged is called with the observation alone (``info`` is None); a privileged
one (the true costmap, the ring corridor) is handed the simulator's ``info`` and is a
reference, never a method of the paper.

A new source is one class here (or anywhere) and one ``register`` in
``airl.control.methods``.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Protocol, runtime_checkable

import numpy as np

from airl import IMAGE_HEIGHT, IMAGE_WIDTH, _check, settings


def info_state(info: Mapping | None, who: str) -> np.ndarray:
    """The true state in the simulator's ``info``, checked: a privileged source or controller
    reads nothing else."""
    if not isinstance(info, Mapping) or "state" not in info:
        raise ValueError(f"info: {who} is privileged and reads info['state'] (the simulator's info dict), got {type(info).__name__}")
    try:
        state = np.asarray(info["state"])
    except (TypeError, ValueError):
        raise ValueError(f"info['state']: expected 7 finite numbers, got {info['state']!r}") from None
    if state.dtype.kind not in "iuf" or state.shape != (7,) or not np.isfinite(state.astype(np.float64)).all():
        raise ValueError(f"info['state']: expected 7 finite numbers [x, y, yaw, roll, v_x, v_y, yaw_rate], got {info['state']!r}")
    return state.astype(np.float64)


@runtime_checkable
class CostmapSource(Protocol):
    """What ``ImageMppiController`` needs of a costmap source."""

    privileged: bool

    def __call__(self, obs: Mapping, info: Mapping | None = None) -> np.ndarray: ...

    def reset(self) -> None: ...


def set_torch_threads(threads: int | None) -> None:
    """torch's thread count for a network-driven controller; None leaves torch's own."""
    # With 2 threads, torch's OpenMP workers keep spinning after each call and slow MPPI's own
    # threads on a 2-core machine (README "Speed"): the costmap networks default to one.
    if threads is not None:
        import torch

        torch.set_num_threads(_check.threads(threads, "torch_threads"))


class ExtractorSource:
    """AIRL's costmap: the forward heatmap of the imitation network (``CostmapExtractor``) of
    ``network`` (a PanNet, a checkpoint or ``"pretrained"``), at the frozen layer and rule
    unless ``layer`` and ``binarize`` are given (the ablation), inverted with ``invert``; or a
    ready ``extractor``."""

    privileged = False

    def __init__(self, extractor: Any = None, layer: str | None = None, binarize: str | None = None,
                 torch_threads: int | None = 1, image_shape: tuple[int, int] | None = None, network: Any = "pretrained",
                 invert: bool | str | None = None, border: int | None = None, islands: int | None = None, ahead: Any = None,
                 reduce: str | None = None, baseline: str | None = None, runtime: str | None = None):
        set_torch_threads(torch_threads)
        # Only what is given goes on: the extractor's own defaults are the frozen layer, rule
        # border and islands; the polarity is AIRL's frozen one.
        given = {k: v for k, v in (("layer", layer), ("binarize", binarize), ("invert", invert), ("border", border), ("islands", islands),
                                   ("ahead", ahead), ("reduce", reduce), ("baseline", baseline), ("runtime", runtime)) if v is not None}
        if extractor is None:
            from airl.learning.costmap import CostmapExtractor

            extractor = CostmapExtractor(network, **{"invert": settings.AIRL_INVERT, **given})
            takes = tuple(extractor.image_shape[:2])
            if image_shape is not None and tuple(image_shape) != takes:
                raise ValueError(f"camera: it sees {image_shape[0]}x{image_shape[1]} (height x width) images, but the network "
                                 f"takes {takes[0]}x{takes[1]}; pass camera= with the network's image size")
            # torch's first pass is several times slower (allocations, kernel choice): run it
            # now, or the first frame overruns the budget and the car starts on a safe stop.
            h, w = takes
            extractor(np.zeros((h, w, 3), np.uint8))
        elif given or not (isinstance(network, str) and network == "pretrained"):
            raise ValueError("network, layer, binarize, invert, border, islands, ahead, reduce, baseline and runtime make the extractor; "
                             "give them or an extractor, not both")
        self.extractor = extractor

    @property
    def speed_inputs(self) -> int | None:
        """The speed input's width of the car the network was trained on (None: unknown)."""
        config = getattr(getattr(self.extractor, "model", None), "config", None)
        return getattr(config, "speed_inputs", None)

    @property
    def settings(self) -> dict[str, Any]:
        """The extractor's settings in force (``extractor.*``), read off it; {} for an
        extractor of one's own that does not say."""
        return dict(getattr(self.extractor, "settings", {}))

    def reset(self) -> None:
        pass

    def __call__(self, obs: Mapping, info: Mapping | None = None) -> np.ndarray:
        return self.extractor(obs["image"])


class _NetworkSource:
    """A costmap network stepped frame by frame, its recurrent state carried from one frame to
    the next (ACP's ConvLSTM) and dropped by ``reset``."""

    privileged = False

    def __init__(self, torch_threads: int | None):
        import torch

        set_torch_threads(torch_threads)
        self._torch = torch
        self._state = None

    def _warm_up(self) -> None:
        # As for AIRL's extractor: torch's first pass is slow, and would overrun the budget.
        self.reset()
        self({"image": np.zeros((IMAGE_HEIGHT, IMAGE_WIDTH, 3), np.uint8)})
        self.reset()

    def reset(self) -> None:
        self._state = None


class AcpSource(_NetworkSource):
    """The ACP baseline's costmap: predicted directly from the image by a network trained on
    the true costmaps (ConvLSTM state carried from frame to frame), thresholded at 0.5.
    ``acp`` is an ACP checkpoint or ``"pretrained"`` (the bundled one trained on the default
    network's data, ``airl.learning.pretrained.ACP_NAME``)."""

    #: ACP reads no speed, but was trained on this project's car: four wheel speeds.
    speed_inputs = 4

    def __init__(self, acp: Any = "pretrained", torch_threads: int | None = 1):
        from airl.learning.acp import load_acp

        super().__init__(torch_threads)
        if isinstance(acp, str) and acp == "pretrained":
            from airl.learning.pretrained import ACP_NAME, weights_path

            acp = weights_path(ACP_NAME)
        self.net = load_acp(acp)
        self._warm_up()

    def __call__(self, obs: Mapping, info: Mapping | None = None) -> np.ndarray:
        """The next frame's binary costmap (sigmoid > 0.5); the recurrent state moves on."""
        torch = self._torch
        with torch.inference_mode():
            logits, self._state = self.net.step(torch.from_numpy(np.ascontiguousarray(obs["image"]))[None], self._state)
        return (logits[0] > 0).float().numpy()


class IrlSource(_NetworkSource):
    """A costmap learned by MaxEnt IRL from the demonstrations (``airl train-irl``): the
    model's cost per pixel, continuous (the planner's ``ImageCost`` reads the value, no
    threshold), the recurrent state carried for ACP's architecture. ``weights`` is an IRL
    checkpoint (``RUN/last``) or a bundled one's name."""

    #: It reads the image alone.
    speed_inputs = None

    def __init__(self, weights: Any, torch_threads: int | None = 1):
        from airl.learning.irl_model import load_irl

        super().__init__(torch_threads)
        self.model = load_irl(weights)
        self._warm_up()

    def __call__(self, obs: Mapping, info: Mapping | None = None) -> np.ndarray:
        torch = self._torch
        with torch.inference_mode():
            cost, self._state = self.model(torch.from_numpy(np.ascontiguousarray(obs["image"]))[None], self._state)
        return np.ascontiguousarray(cost[0].numpy(), np.float32)


class TrueCostmapSource:
    """The true costmap (border or off-track, as ACP's labels) at the true pose in ``info``:
    what any costmap predictor could at best give the planner.

    On this project's world it renders the track's labels (``track``). On any other world,
    give ``labels(info)`` (an image of ``Renderer``'s label codes, as large as the camera's)
    or ``costmap(info)`` (the costmap itself: 1 = cost, 0 = drivable) instead, so the
    oracle runs wherever the truth is known."""

    privileged = True

    def __init__(self, track: Any = None, camera: Any = None, labels: Callable | None = None, costmap: Callable | None = None):
        import airl
        from airl.sim.labels import true_costmap

        given = [n for n, v in (("track", track), ("labels", labels), ("costmap", costmap)) if v is not None]
        if len(given) != 1:
            raise ValueError(f"track, labels, costmap: give exactly one (the track to render, or a callable of info), got {given or 'none'}")
        for name, fn in (("labels", labels), ("costmap", costmap)):
            if fn is not None and not callable(fn):
                raise TypeError(f"{name}: expected a callable of info, got {type(fn).__name__}")
        self.camera = camera or airl.Camera()
        self._true_costmap, self._labels, self._costmap = true_costmap, labels, costmap
        self.renderer = airl.Renderer(track, camera=self.camera) if track is not None else None

    def reset(self) -> None:
        pass

    def __call__(self, obs: Mapping, info: Mapping | None = None) -> np.ndarray:
        if self.renderer is not None:
            state = info_state(info, "the true costmap")
            labels = self.renderer.render(state[:3], roll=float(state[3]))[1]
            return self._true_costmap(labels).astype(np.float32)
        if info is None:
            raise ValueError("info: the true costmap needs the simulator's info")
        shape = (self.camera.height, self.camera.width)
        if self._costmap is not None:
            return _checked_map(self._costmap(info), shape, "costmap(info)").astype(np.float32)
        return self._true_costmap(_checked_map(self._labels(info), shape, "labels(info)")).astype(np.float32)


def _checked_map(value: Any, shape: tuple[int, int], name: str) -> np.ndarray:
    out = np.asarray(value)
    if out.shape != shape or out.dtype.kind not in "biuf" or not np.isfinite(out).all():
        fix = f" (the camera's height x width; pass camera= with the size {name} gives)" if out.shape != shape else ""
        raise ValueError(f"{name}: expected finite numbers (or booleans) of shape {shape}{fix}, got {out.dtype} {out.shape}")
    return out


class RingCorridorSource:
    """A ring corridor of ``radius`` and ``half_width`` (m) around the origin, seen through the
    camera from the true pose: the closed-loop fixture of the tests, the examples and the
    benches, with no track or renderer. ``costmap(state)`` takes a state directly."""

    privileged = True

    def __init__(self, camera: Any = None, radius: float = 6.0, half_width: float = 1.0):
        import airl

        if not (radius > half_width > 0):
            raise ValueError(f"radius, half_width: expected radius > half_width > 0, got {radius}, {half_width}")
        self.camera = camera or airl.Camera()
        self.radius, self.half_width = float(radius), float(half_width)
        rows, cols = np.mgrid[0 : self.camera.height, 0 : self.camera.width]
        self._pixels = np.stack([cols.ravel() + 0.5, rows.ravel() + 0.5], axis=1)

    def reset(self) -> None:
        pass

    def costmap(self, state: np.ndarray) -> np.ndarray:
        ground, ok = self.camera.ground_points(self._pixels, roll=float(state[3]))
        c, s = np.cos(state[2]), np.sin(state[2])
        wx = state[0] + c * ground[:, 0] - s * ground[:, 1]
        wy = state[1] + s * ground[:, 0] + c * ground[:, 1]
        off = ok & (np.abs(np.hypot(wx, wy) - self.radius) >= self.half_width)
        return off.reshape(self.camera.height, self.camera.width).astype(np.float32)

    def __call__(self, obs: Mapping, info: Mapping | None = None) -> np.ndarray:
        return self.costmap(info_state(info, "the ring corridor"))

    def start(self, speed: float = 2.0) -> np.ndarray:
        """A state on the centre line, heading along it (counter-clockwise)."""
        return np.array([self.radius, 0.0, np.pi / 2, 0.0, speed, 0.0, 0.0])

    def offset(self, state: np.ndarray) -> float:
        """Distance (m) of the state's CG from the centre line."""
        return float(abs(np.hypot(state[0], state[1]) - self.radius))

    def world_map(self, resolution: float = 0.1) -> Any:
        """|r - R| / half width on a metric grid: 0 on the centre line, 1 on the border."""
        import airl

        extent = self.radius + 3.0 * self.half_width
        size = int(round(2 * extent / resolution)) + 1
        xs = -extent + resolution * np.arange(size)
        x, y = np.meshgrid(xs, xs)  # data[j, i] is (xs[i], xs[j])
        data = (np.abs(np.hypot(x, y) - self.radius) / self.half_width).astype(np.float32)
        return airl.WorldMap(data, origin=(-extent, -extent), resolution=resolution)
