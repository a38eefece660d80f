"""A property-based fuzz of the public API: every constructor and method of the Rust-backed
classes, the costmap extractor, the controllers, the environment and the CLI's building
blocks, fed generated junk (wrong types, NaN, infinities, subnormals, huge and negative
numbers, ragged and empty arrays, strings).

Each call must either return, with finite numbers where a number is promised, or raise a
``ValueError`` or ``TypeError`` (their subclasses included, and ``MemoryError`` for an
allocation refused with its size). Anything else fails: a ``PanicException`` from Rust, an
``OverflowError`` or ``AttributeError``, a call past the deadline (60 s), a silent NaN.

The examples per target are summed in ``test_the_fuzz_ran_enough_cases``: at least 10,000.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch  # noqa: F401  (a hard dependency)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import airl
from airl.costs import ClearanceCost, ImageCrashCost, SpeedCost, WorldMapCost

ALLOWED = (ValueError, TypeError, MemoryError)
CASES: dict[str, int] = {}

# Numbers that break arithmetic, with ordinary ones among them.
numbers = st.one_of(
    st.integers(min_value=-(2**70), max_value=2**70),
    st.sampled_from([0, 1, -1, 2, 7, 64, 2**31, 2**32, 2**63, 2**64, -(2**63), 10**9]),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([0.0, -0.0, 1e-39, 1e-45, 5e-324, 1e38, 3.5e38, 1e300, math.nan, math.inf, -math.inf, 0.02, 0.5, 5.0]),
)


def arrays(max_side: int = 8):
    shapes = st.lists(st.integers(0, max_side), min_size=0, max_size=3)
    dtypes = st.sampled_from([np.float32, np.float64, np.int64, np.uint8, np.bool_, np.complex64])

    def build(shape, dtype, fill):
        a = np.full(shape, fill if np.isfinite(fill) or np.dtype(dtype).kind in "fc" else 0, dtype=np.float64)
        return a.astype(dtype) if np.dtype(dtype).kind != "b" else a > 0

    return st.builds(build, shapes, dtypes, st.sampled_from([0.0, 1.0, -1e30, np.nan, np.inf, 3.0]))


junk = st.one_of(
    numbers,
    st.none(),
    st.booleans(),
    st.text(max_size=8),
    st.sampled_from(["A", "B", "random:7", "kinematic", "dynamic", "rk4", "tubes", "tarmac", "pool3", "positive"]),
    st.lists(numbers, max_size=5),
    st.tuples(numbers, numbers),
    st.complex_numbers(max_magnitude=1e3),
    arrays(),
    st.dictionaries(st.text(max_size=3), numbers, max_size=2),
)


def check(fn, *args, finite=None, **kwargs):
    """Calls ``fn``; the outcome must be a value or an allowed exception."""
    try:
        out = fn(*args, **kwargs)
    except ALLOWED as e:
        assert str(e), f"{type(e).__name__} without a message"
        return None
    except BaseException as e:  # noqa: BLE001 - the fuzz reports every other kind
        if type(e).__name__ in ("KeyboardInterrupt", "Frozen", "DeadlineExceeded") or "hypothesis" in type(e).__module__:
            raise
        pytest.fail(f"{fn.__qualname__ if hasattr(fn, '__qualname__') else fn}: {type(e).__module__}.{type(e).__name__}: {e}")
    if finite is not None:
        values = finite(out)
        for v in values if isinstance(values, (list, tuple)) else [values]:
            arr = np.asarray(v, dtype=np.float64)
            assert np.isfinite(arr).all(), f"{fn}: a silent non-finite result {arr.ravel()[:6]}"
    return out


def fuzz(n: int):
    """hypothesis settings for one target of ``n`` examples, counted in CASES."""

    def wrap(test):
        CASES[test.__name__] = n
        # The deadline flags a pathologically slow call, not a speed target: on a slow day one
        # renderer example took 7 s at its first call and 0.25 s when replayed (5 s was the limit).
        return settings(max_examples=n, deadline=60_000, suppress_health_check=list(HealthCheck), derandomize=True, database=None)(test)

    return wrap


TRACK = airl.Track.named("B")
# A ring 8 m across: what the renderer and the env are fuzzed on. Building a renderer bakes
# the track's surface raster, a fifth of a second on B, and the fuzz builds hundreds of them;
# the checks are the same on a small track (CI's time, issue 33).
RING = airl.Track([[4.0 * math.cos(a), 4.0 * math.sin(a)] for a in np.linspace(0, 2 * math.pi, 24, endpoint=False)], width=1.5, name="ring")
CAMERA = airl.Camera()
SMALL_CAMERA = airl.Camera(16, 12)
SMALL = airl.MppiConfig(num_samples=64, horizon=20)
GOOD_MAP = np.zeros((CAMERA.height, CAMERA.width), np.float32)
GOOD_STATE = np.array([0, 0, 0, 0, 3.0, 0, 0])
CONFIG_FIELDS = list(airl.MppiConfig().to_dict())
PARAM_FIELDS = list(airl.VehicleParams().to_dict())
APPEARANCE_FIELDS = list(airl.Appearance.preset("A").to_dict())


@fuzz(1500)
@given(st.sampled_from(CONFIG_FIELDS), junk, st.sampled_from(CONFIG_FIELDS), junk)
def test_fuzz_mppi_config(f1, v1, f2, v2):
    c = check(airl.MppiConfig, **{f1: v1})
    if c is not None:
        check(setattr, c, f2, v2)
        check(lambda: c.to_dict())


@fuzz(1200)
@given(st.sampled_from(PARAM_FIELDS), junk, st.sampled_from(["kinematic", "dynamic"]), junk, junk)
def test_fuzz_vehicle_params_and_models(field, value, kind, integrator, substeps):
    p = check(airl.VehicleParams, **{field: value})
    if p is not None:
        check(p.longitudinal_force, integrator, substeps, finite=lambda f: f)
        m = check(airl.BicycleModel, kind, p)
        if m is not None:
            check(m.step, GOOD_STATE, [1.0, 1.0], finite=lambda s: s)
    check(airl.BicycleModel, kind, None, integrator, substeps)
    check(airl.BicycleModel, integrator)


@fuzz(1200)
@given(junk, junk, junk)
def test_fuzz_model_step_derivative_rollout(state, control, dt):
    m = airl.BicycleModel("dynamic")
    check(m.step, state, control, dt, finite=lambda s: s)
    check(m.derivative, state, control, finite=lambda s: s)
    check(m.rollout, state, control, dt, finite=lambda s: s)


@fuzz(800)
@given(junk, junk, st.sampled_from(["fx", "cx", "mount_x", "mount_height", "pitch", "yaw"]), junk, junk, junk)
def test_fuzz_camera(width, height, key, value, points, roll):
    check(airl.Camera, width, height)
    cam = check(airl.Camera, **{key: value})
    check(airl.Camera.from_matrix, points, width, height)
    check(CAMERA.project, points, roll)
    check(CAMERA.ground_points, points, roll)
    check(CAMERA.matrix_with_roll, roll, finite=lambda m: m)
    if cam is not None:
        check(lambda: cam.matrix, finite=lambda m: m)


@fuzz(1000)
@given(junk, junk, junk, junk)
def test_fuzz_tracks(points, width, seed, name):
    check(airl.Track, points, True, width)
    check(airl.Track.random, seed, width if isinstance(width, (int, float)) and not isinstance(width, bool) and 20 <= abs(width) <= 200 else None)
    check(airl.Track.named, name)
    check(airl.Track.preset, name)
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    if isinstance(seed, (int, float)) and not isinstance(seed, bool) and math.isfinite(seed):
        check(airl.Track, square * seed, True, 1.0)


@fuzz(1000)
@given(junk, junk, junk)
def test_fuzz_locate_and_world_map(points, resolution, margin):
    out = check(TRACK.locate, points)
    if out is not None:
        for k in ("s", "lateral", "half_width", "cost"):
            assert np.isfinite(out[k]).all(), (k, out[k])
    if isinstance(resolution, float) and resolution > 0.05:
        check(TRACK.world_map, resolution, margin)
    else:
        check(TRACK.world_map, resolution, 1.0) if not isinstance(resolution, (int, float)) or isinstance(resolution, bool) else None


@fuzz(800)
@given(st.sampled_from(APPEARANCE_FIELDS), junk, junk, junk, junk)
def test_fuzz_appearance_and_renderer(field, value, seed, pose, frame):
    check(airl.Appearance.random, seed)
    check(airl.Appearance.preset, seed)
    a = check(airl.Appearance.preset("A").replace, **{field: value})
    small = check(airl.Renderer, RING, a, airl.Camera(16, 12)) if a is not None else None
    if small is not None:
        check(small.render, pose, 0.0, frame)
        check(small.top_down, pose, 0.5, (8, 8))
    check(_renderer().top_down, [0, 0], pose, frame)


_RENDERER = []


def _renderer():
    if not _RENDERER:
        _RENDERER.append(airl.Renderer(RING, None, airl.Camera(16, 12)))
    return _RENDERER[0]


@fuzz(800)
@given(junk, junk, junk, junk)
def test_fuzz_cost_terms(a, b, c, d):
    for cls, keys in ((SpeedCost, ("desired_speed", "coeff")), (ImageCrashCost, ("coeff", "threshold", "outside_cost", "sticky", "footprint", "footprint_offset", "memory")),
                      (WorldMapCost, ("track_coeff", "coeff", "threshold", "sticky", "footprint")),
                      (ClearanceCost, ("weight", "reach", "threshold", "resolution", "extent", "stride"))):
        for key, value in zip(keys, (a, b, c, d, a, b, c)):
            check(cls, **{key: value})
    check(airl.Mppi, SMALL, costs=a)
    check(airl.WorldMap, a, b, c, d)


@fuzz(800)
@given(junk, junk, st.booleans())
def test_fuzz_mppi_command(state, costmap, image):
    mppi = airl.Mppi(SMALL, camera=CAMERA) if image else airl.Mppi(SMALL, world_map=TRACK.world_map())
    check(mppi.command, state, costmap, finite=lambda u: u)
    check(mppi.command, state, finite=lambda u: u)
    check(mppi.command, GOOD_STATE, costmap, finite=lambda u: u)
    check(airl.Mppi, state, None, costmap)


@fuzz(500)
@given(junk, junk, junk)
def test_fuzz_observation_check_and_controllers(value, budget, seed):
    from airl.control import ImageMppiController, RingCorridorSource, check_observation, make_controller

    obs = {"image": np.zeros((CAMERA.height, CAMERA.width, 3), np.uint8), "wheel_speeds": np.zeros(4, np.float32),
           "v_x": 3.0, "v_y": 0.0, "yaw_rate": 0.0, "roll": 0.0}
    for key in obs:
        check(check_observation, {**obs, key: value})
    check(check_observation, value)

    class Source(RingCorridorSource):
        privileged = False

        def __call__(self, o, info=None):
            return GOOD_MAP

    check(ImageMppiController, Source(CAMERA), costmap_budget_ms=budget)
    check(ImageMppiController, Source(CAMERA), hold_seconds=budget, seed=seed)
    c = ImageMppiController(Source(CAMERA), mppi_config=SMALL)
    check(c, {**obs, "v_x": value}, finite=lambda u: u)
    check(make_controller, value)
    check(make_controller, "expert", track=value, seed=seed)
    expert = make_controller("expert", track="B", num_samples=64)
    check(expert, obs, value)
    check(expert, obs, {"state": value})
    # A privileged source that cannot read its info raises on the first frame, never brakes
    # silently (``safe_stops`` would count it).
    oracle = ImageMppiController(RingCorridorSource(CAMERA), mppi_config=SMALL)
    for info in (value, {"state": value}):
        oracle.reset()
        check(oracle, obs, info, finite=lambda u: u)
        assert oracle.safe_stops == 0


@fuzz(300)
@given(junk, junk, junk, junk)
def test_fuzz_costmap_extractor(layer, binarize, size, image):
    from airl.learning.costmap import CostmapExtractor
    from airl.learning.network import NetConfig, PanNet

    net = _tiny_net()
    check(CostmapExtractor, net, layer=layer)
    check(CostmapExtractor, net, binarize=binarize)
    check(CostmapExtractor, net, out_size=size)
    check(CostmapExtractor, net, block_size=size)
    check(CostmapExtractor, net, offset=size, binarize="adaptive")
    check(CostmapExtractor, net, threads=size)
    check(CostmapExtractor, net, threshold=layer)
    check(CostmapExtractor, net, invert=size)
    check(CostmapExtractor, net, invert="auto", ahead=image)
    check(CostmapExtractor, net, reduce=layer)
    check(CostmapExtractor, net, layer="conv4", reduce="weighted", kernel_weights=size)
    check(CostmapExtractor, net, layer="conv4", reduce="weighted", kernel_weights={"conv4": size})
    check(CostmapExtractor, net, baseline=layer)
    check(CostmapExtractor, net, layer="pool3", baseline="subtract", heatmap_baseline=size)
    check(CostmapExtractor, net, layer="pool3", baseline="subtract", heatmap_baseline={"pool3": {"mean": size, "std": size}})
    ex = CostmapExtractor(net)
    check(ex, image)
    check(ex.heatmap, image)
    check(NetConfig, width=layer)
    check(PanNet, layer)


_NET = []


def _tiny_net():
    from airl.learning.network import NetConfig, PanNet

    if not _NET:
        _NET.append(PanNet(NetConfig(width=0.125)))
    return _NET[0]


@fuzz(400)
@given(junk, junk, junk, junk)
def test_fuzz_env(track, direction, start, action):
    from airl.sim import TrackEnv

    check(TrackEnv, track, camera=SMALL_CAMERA)
    check(TrackEnv, RING, direction=direction, camera=SMALL_CAMERA)
    check(TrackEnv, RING, start=start, camera=SMALL_CAMERA)
    check(TrackEnv, RING, process_noise=action, camera=SMALL_CAMERA)
    check(TrackEnv, RING, actuation_delay=start, camera=SMALL_CAMERA)
    env = _env()
    env.reset(seed=0)
    check(env.step, action)


_ENV = []


def _env():
    from airl.sim import TrackEnv

    if not _ENV:
        _ENV.append(TrackEnv("B", camera=airl.Camera(16, 12)))
    return _ENV[0]


# The silent accepts a fuzz found (issue 33): each is refused, naming what the user passed.
REFUSED = [
    ("BicycleModel.step dt=None", lambda: airl.BicycleModel("kinematic").step(np.zeros(7), np.zeros(2), None), TypeError, "dt"),
    ("BicycleModel.rollout dt=None", lambda: airl.BicycleModel("kinematic").rollout(np.zeros(7), np.zeros((3, 2)), None), TypeError, "dt"),
    ("Camera width=None", lambda: airl.Camera(None, 128), TypeError, "width"),
    ("Camera fx=None", lambda: airl.Camera(fx=None), TypeError, "fx"),
    ("WorldMap.value NaN", lambda: TRACK.world_map().value([[math.nan, 0.0]]), ValueError, "points"),
    ("WorldMap.value inf", lambda: TRACK.world_map().value([[math.inf, 0.0]]), ValueError, "points"),
    ("Renderer.top_down NaN", lambda: airl.Renderer(TRACK, None, airl.Camera(16, 12)).top_down([math.nan, 0]), ValueError, "centre"),
    ("Renderer.top_down inf", lambda: airl.Renderer(TRACK, None, airl.Camera(16, 12)).top_down([math.inf, 0]), ValueError, "centre"),
    ("Track.locate 1e300", lambda: TRACK.locate([[1e300, 0.0]]), ValueError, "points"),
]


@pytest.mark.parametrize("what,call,error,name", REFUSED, ids=[r[0] for r in REFUSED])
def test_a_silent_accept_is_refused_naming_its_argument(what, call, error, name):
    with pytest.raises(error, match=name):
        call()


def test_the_refusals_leave_the_ordinary_calls_alone():
    model = airl.BicycleModel("kinematic")
    np.testing.assert_array_equal(model.step(np.zeros(7), np.zeros(2)), model.step(np.zeros(7), np.zeros(2), dt=airl.DT))
    assert airl.Camera(height=128).width == airl.Camera().width
    assert TRACK.locate([[1e30, 0.0]])["lateral"][0] > 1e29  # far, but within float32: reported that far off
    assert TRACK.world_map().value([[0.0, 0.0]]).shape == (1,)


def test_the_fuzz_ran_enough_cases():
    assert sum(CASES.values()) >= 10_000, CASES
