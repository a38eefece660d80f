import threading
import time

import numpy as np
import pytest

from airl import BicycleModel, Camera, Mppi, MppiConfig, WorldMap
from airl.control.sources import RingCorridorSource
from airl.costs import ClearanceCost, ImageCrashCost, SpeedCost, WorldMapCost
from tests.helpers import HALF_WIDTH, RING_RADIUS, ring_world_map, start_on_ring


def drive_ring(mppi: Mppi, steps: int, renderer: RingCorridorSource | None = None):
    """Closes the loop around the true (dynamic) vehicle. Returns the worst distance from the
    centre line, the mean forward speed over the second half, and the distance driven."""
    truth = BicycleModel("dynamic")
    s = start_on_ring()
    worst, speeds, travelled = 0.0, [], 0.0
    for i in range(steps):
        costmap = None if renderer is None else renderer.costmap(s)
        u = mppi.command(s, costmap)
        nxt = truth.step(s, u).astype(np.float64)
        travelled += float(np.hypot(*(nxt[:2] - s[:2])))
        s = nxt
        worst = max(worst, abs(np.hypot(s[0], s[1]) - RING_RADIUS))
        if i >= steps // 2:
            speeds.append(s[4])
    return worst, float(np.mean(speeds)), travelled


def test_world_mode_keeps_the_car_in_a_corridor_at_about_the_desired_speed():
    config = MppiConfig(num_samples=512)
    mppi = Mppi(config, BicycleModel("kinematic"), world_map=ring_world_map(), costs=[SpeedCost(desired_speed=4.0), WorldMapCost()])
    assert mppi.mode == "world"
    worst, speed, travelled = drive_ring(mppi, 400)
    assert worst < HALF_WIDTH, f"left the corridor: {worst:.2f} m from the centre line"
    assert abs(speed - 4.0) < 1.0, speed
    assert travelled > 25.0


def test_image_mode_keeps_the_car_in_a_corridor_seen_through_the_camera(camera):
    config = MppiConfig(num_samples=512)
    mppi = Mppi(config, BicycleModel("kinematic"), camera=camera, costs=[SpeedCost(desired_speed=4.0), ImageCrashCost()])
    assert mppi.mode == "image"
    worst, speed, travelled = drive_ring(mppi, 400, RingCorridorSource(camera))
    assert worst < HALF_WIDTH, f"left the corridor: {worst:.2f} m from the centre line"
    assert speed > 2.5, speed
    assert travelled > 20.0
    assert mppi.nominal_pixels.shape == (60, 2)


def test_the_plan_avoids_the_cost_pixels(camera):
    renderer = RingCorridorSource(camera)
    s = start_on_ring(speed=4.0)
    s[2] += 0.3  # heading out towards the outer border
    costmap = renderer.costmap(s)
    mppi = Mppi(MppiConfig(num_samples=1024, iterations=2), camera=camera)
    for _ in range(10):  # the same view for a few steps: let the plan converge
        mppi.command(s, costmap)
    px = mppi.nominal_pixels
    seen = px[~np.isnan(px[:, 0])].astype(int)
    assert len(seen) > 10
    on_cost = costmap[seen[:, 1], seen[:, 0]]
    assert on_cost.mean() < 0.05, f"{on_cost.mean():.0%} of the planned pixels are on cost"


def test_extreme_states_give_finite_commands_and_absurd_ones_are_refused(camera):
    mppi = Mppi(MppiConfig(num_samples=64), camera=camera)
    for vx in (999.0, -999.0, 1e-30):
        u = mppi.command(np.array([0, 0, 0, 0.0, vx, 999.0, -999.0]), GOOD_MAP)
        assert np.all(np.isfinite(u)) and np.all(np.abs(u) <= 1)
    for i, v in [(4, 1e20), (5, -1e15), (6, 1e15), (0, 1e30)]:
        state = np.zeros(7)
        state[i] = v
        with pytest.raises(ValueError, match=rf"state\[{i}\]: expected a value within"):
            mppi.command(state, GOOD_MAP)


def commands(num_threads: int, image_mode: bool) -> np.ndarray:
    camera = Camera()
    config = MppiConfig(seed=3, num_threads=num_threads, iterations=2)
    kwargs = dict(camera=camera) if image_mode else dict(world_map=ring_world_map())
    mppi = Mppi(config, BicycleModel("dynamic"), **kwargs)
    renderer = RingCorridorSource(camera)
    s = start_on_ring()
    out = []
    for _ in range(4):
        u = mppi.command(s, renderer.costmap(s) if image_mode else None)
        out += [u, mppi.plan.ravel(), mppi.sample_costs, [mppi.effective_sample_size]]
        s = BicycleModel("dynamic").step(s, u).astype(np.float64)
    return np.concatenate([np.ravel(np.asarray(o, dtype=np.float32)) for o in out])


@pytest.mark.parametrize("image_mode", [False, True])
def test_same_seed_is_bit_identical_with_1_or_2_threads(image_mode):
    one, two = commands(1, image_mode), commands(2, image_mode)
    assert one.tobytes() == two.tobytes()
    assert one.tobytes() == commands(1, image_mode).tobytes()
    other_seed = Mppi(MppiConfig(seed=4), camera=Camera())
    assert not np.array_equal(
        other_seed.command(start_on_ring(), np.zeros((128, 160), np.float32)), one[:2]
    )


def test_diagnostics_and_reset(camera):
    mppi = Mppi(MppiConfig(num_samples=256), camera=camera)
    assert mppi.nominal_trajectory.shape == (0, 7)
    s = start_on_ring()
    costmap = RingCorridorSource(camera).costmap(s)
    u = mppi.command(s, costmap)
    assert u.shape == (2,) and u.dtype == np.float32 and np.all(np.abs(u) <= 1)
    assert mppi.nominal_trajectory.shape == (60, 7)
    # Image mode starts at the camera pose, not at the world pose of the state.
    assert abs(mppi.nominal_trajectory[0, 0]) < 0.2 and abs(mppi.nominal_trajectory[0, 1]) < 0.2
    assert mppi.sample_costs.shape == (256,)
    assert 1.0 <= mppi.effective_sample_size <= 256
    assert mppi.plan.shape == (60, 2)
    mppi.reset()
    np.testing.assert_array_equal(mppi.plan, 0)
    np.testing.assert_array_equal(mppi.command(s, costmap), u)


def test_image_mode_reads_only_velocities_yaw_rate_and_roll(camera):
    costmap = RingCorridorSource(camera).costmap(start_on_ring())
    a = Mppi(MppiConfig(num_samples=256), camera=camera).command(start_on_ring(), costmap)
    moved = start_on_ring()
    moved[:3] = [100.0, -40.0, 2.5]  # another pose, same body state
    b = Mppi(MppiConfig(num_samples=256), camera=camera).command(moved, costmap)
    np.testing.assert_array_equal(a, b)


def test_the_gil_is_released_during_command():
    mppi = Mppi(MppiConfig(num_samples=16384, horizon=100, num_threads=1), camera=Camera())
    costmap = np.zeros((128, 160), np.float32)
    done = threading.Event()

    def work():
        for _ in range(3):
            mppi.command(start_on_ring(), costmap)
        done.set()

    ticks = 0
    worker = threading.Thread(target=work)
    worker.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0)
    worker.join()
    # Holding the GIL would freeze this loop for the whole call.
    assert ticks > 100


def test_two_controllers_in_two_threads_agree_with_serial_runs():
    costmap = RingCorridorSource(Camera()).costmap(start_on_ring())
    serial = [Mppi(MppiConfig(seed=k, num_samples=512), camera=Camera()).command(start_on_ring(), costmap) for k in range(2)]
    results = [None, None]

    def run(k):
        results[k] = Mppi(MppiConfig(seed=k, num_samples=512), camera=Camera()).command(start_on_ring(), costmap)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(2)]
    [t.start() for t in threads]
    [t.join() for t in threads]
    for a, b in zip(serial, results):
        np.testing.assert_array_equal(a, b)


GOOD_STATE = np.array([0, 0, 0, 0, 5.0, 0, 0])
GOOD_MAP = np.zeros((128, 160), np.float32)


@pytest.mark.parametrize(
    "state, costmap, error, match",
    [
        (np.zeros(6), GOOD_MAP, ValueError, "shape"),
        (np.zeros((1, 7)), GOOD_MAP, ValueError, "shape"),
        (np.array([0, 0, 0, 0, np.nan, 0, 0]), GOOD_MAP, ValueError, "finite"),
        (np.array([0, 0, 0, np.inf, 5.0, 0, 0]), GOOD_MAP, ValueError, "finite"),
        (np.zeros(7, dtype=np.int32), GOOD_MAP, TypeError, "float"),
        (GOOD_STATE, np.zeros((128, 160), np.float64), TypeError, "float32"),
        (GOOD_STATE, np.zeros((128, 160), np.uint8), TypeError, "float32"),
        (GOOD_STATE, np.zeros((64, 80), np.float32), ValueError, "match the camera"),
        (GOOD_STATE, np.zeros((128, 160, 3), np.float32), ValueError, "2-D"),
        (GOOD_STATE, np.zeros((128, 320), np.float32)[:, ::2], ValueError, "contiguous"),
        (GOOD_STATE, np.asfortranarray(np.zeros((128, 160), np.float32)), ValueError, "contiguous"),
        (GOOD_STATE, np.full((128, 160), np.nan, np.float32), ValueError, "finite"),
        (GOOD_STATE, np.full((128, 160), np.inf, np.float32), ValueError, "finite"),
        (GOOD_STATE, [[0.0] * 160] * 128, TypeError, "numpy"),
        (GOOD_STATE, None, ValueError, "needs a costmap"),
    ],
)
def test_bad_command_inputs_raise_clear_errors(state, costmap, error, match):
    mppi = Mppi(MppiConfig(num_samples=64), camera=Camera())
    with pytest.raises(error, match=match):
        mppi.command(state, costmap)
    # And the controller still works afterwards.
    assert mppi.command(GOOD_STATE, GOOD_MAP).shape == (2,)


def test_a_costmap_without_a_camera_is_an_error():
    with pytest.raises(ValueError, match="no camera"):
        Mppi(MppiConfig(num_samples=64), world_map=ring_world_map()).command(GOOD_STATE, GOOD_MAP)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(num_samples=0), "num_samples"),
        (dict(horizon=0), "horizon"),
        (dict(iterations=0), "iterations"),
        (dict(dt=-0.02), "dt"),
        (dict(dt=0.0), "dt"),
        (dict(temperature=0.0), "temperature"),
        (dict(noise_std=[-0.1, 0.3]), "noise_std"),
        (dict(control_min=[0.5, -1.0], control_max=[0.2, 1.0]), "control bounds"),
        (dict(pure_noise_fraction=2.0), "pure_noise_fraction"),
        (dict(target_ess=-1.0), "target_ess"),
        (dict(target_ess=5000.0), "target_ess"),
        (dict(target_ess=float("nan")), "target_ess"),
        (dict(delay_steps=61), "delay_steps"),
    ],
)
def test_bad_configs_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        MppiConfig(**kwargs)
    # Nor can a config be broken after construction: each setter checks the whole config, and
    # a refused value leaves the config as it was.
    config = MppiConfig()
    with pytest.raises(ValueError, match=match):
        for k, v in kwargs.items():
            before = config.to_dict()
            setattr(config, k, v)
    assert config.to_dict() == before


def test_config_rejects_unknown_fields_and_wrong_types():
    with pytest.raises(TypeError, match="no field"):
        MppiConfig(samples=10)
    with pytest.raises(TypeError):
        MppiConfig(num_samples="many")
    with pytest.raises(ValueError, match=r"num_samples: expected an int in 0\.\."):
        MppiConfig(num_samples=-1)
    with pytest.raises(TypeError, match="num_samples: expected an int, got bool"):
        MppiConfig(num_samples=True)
    with pytest.raises(TypeError, match="temperature: expected a real number, got str"):
        MppiConfig(temperature="hot")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(num_samples=2**28, horizon=1), "num_samples: must be in 1..=1048576"),
        (dict(num_samples=2**20, horizon=60), r"num_samples \* horizon: must be at most 16777216"),
        (dict(horizon=10**6), "horizon: must be in 1..=10000"),
        (dict(iterations=10**9), "iterations: must be in 1..=100"),
        (dict(num_threads=100_000), "num_threads: must be in 0..="),
        (dict(temperature=1e-39), "temperature: must be a finite number > 0 .at least 1.17"),
        (dict(seed=-1), "seed: expected an int in 0..=18446744073709551615, got -1"),
        (dict(seed=2**64), "seed: expected an int"),
        (dict(dt=5.0), "dt: must be at most 1 s"),
    ],
)
def test_sizes_and_counts_are_bounded(kwargs, match):
    with pytest.raises(ValueError, match=match):
        MppiConfig(**kwargs)


def test_a_controllers_config_is_a_read_only_copy():
    mppi = Mppi(MppiConfig(num_samples=64))
    assert mppi.config.num_samples == 64 and mppi.config == MppiConfig(num_samples=64)
    with pytest.raises(AttributeError, match="read-only copy"):
        mppi.config.temperature = 5.0
    with pytest.raises(AttributeError, match="read-only copy"):
        BicycleModel("dynamic").params.mass = 30.0
    assert MppiConfig(num_samples=64).to_dict()["num_samples"] == 64


def test_camera_and_world_map_together_are_an_error():
    with pytest.raises(ValueError, match="not both"):
        Mppi(camera=Camera(), world_map=ring_world_map())


def test_world_map_checks_its_input():
    with pytest.raises(TypeError, match="float32"):
        WorldMap(np.zeros((10, 10)), origin=(0, 0), resolution=0.1)
    with pytest.raises(ValueError, match="resolution"):
        WorldMap(np.zeros((10, 10), np.float32), origin=(0, 0), resolution=-1.0)
    with pytest.raises(ValueError, match="finite"):
        WorldMap(np.full((10, 10), np.nan, np.float32), origin=(0, 0), resolution=0.1)
    m = ring_world_map()
    np.testing.assert_allclose(m.value([[RING_RADIUS, 0.0], [0.0, RING_RADIUS + HALF_WIDTH]]), [0.0, 1.0], atol=1e-3)
    assert m.value([[100.0, 0.0]])[0] == m.outside_value


# -- cost terms (airl.costs) --------------------------------------------------------------

def _commands(mppi: Mppi, costmap, steps: int = 4):
    s = np.array([0.0, 0.0, 0.0, 0.01, 1.0, 0.05, 0.1])
    out = []
    for _ in range(steps):
        out.append(mppi.command(s, costmap).tobytes())
        out.append(mppi.plan.tobytes())
        s[4] += 0.3
    return out


def test_the_default_terms_written_out_give_bit_identical_commands(camera):
    renderer = RingCorridorSource(camera)
    costmap = renderer.costmap(start_on_ring(speed=2.0))
    config = MppiConfig(num_samples=256, seed=5, temperature=3.0)
    default = _commands(Mppi(config, camera=camera), costmap)
    explicit = _commands(Mppi(config, camera=camera, costs=[SpeedCost(), ImageCrashCost()]), costmap)
    assert default == explicit
    world = _commands(Mppi(config, world_map=ring_world_map()), None)
    assert world == _commands(Mppi(config, world_map=ring_world_map(), costs=[SpeedCost(), WorldMapCost()]), None)
    # A changed term changes the commands.
    assert default != _commands(Mppi(config, camera=camera, costs=[SpeedCost(desired_speed=3.0), ImageCrashCost()]), costmap)


def test_terms_keep_their_settings_and_defaults():
    assert SpeedCost() == SpeedCost(desired_speed=5.0, coeff=1.8)
    t = ImageCrashCost(footprint=(1.0, 0.6), footprint_offset=0.055, memory=3, outside_cost=1.0)
    assert t.footprint == pytest.approx((1.0, 0.6)) and t.footprint_offset == pytest.approx(0.055)
    assert (t.memory, t.outside_cost, t.coeff, t.threshold, t.sticky) == (3, 1.0, pytest.approx(0.9), 0.5, True)
    assert ImageCrashCost().footprint is None and WorldMapCost().track_coeff == 0.0
    assert "footprint=(1, 0.6)" in repr(t)
    assert Mppi(camera=Camera()).cost_names == ["SpeedCost", "ImageCrashCost"]
    assert Mppi(world_map=ring_world_map()).cost_names == ["SpeedCost", "WorldMapCost"]


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: ImageCrashCost(footprint=(1.0,)), "footprint"),
        (lambda: ImageCrashCost(footprint=(1.0, -0.6)), "footprint width"),
        (lambda: ImageCrashCost(footprint=(float("nan"), 0.6)), "footprint"),
        (lambda: WorldMapCost(footprint=(1.0, float("inf"))), "footprint"),
        (lambda: ImageCrashCost(footprint=(1.0, 0.6), footprint_offset=float("nan")), "footprint_offset"),
        (lambda: ImageCrashCost(footprint=(1.0, 0.6), footprint_offset=500.0), "footprint offset"),
        (lambda: ImageCrashCost(memory=51), "memory"),
        (lambda: ImageCrashCost(outside_cost=-1.0), "outside_cost"),
        (lambda: SpeedCost(desired_speed=float("nan")), "desired_speed"),
        (lambda: Mppi(world_map=ring_world_map(), costs=[ImageCrashCost()]), "ImageCrashCost.*camera"),
        (lambda: Mppi(camera=Camera(), costs=[WorldMapCost()]), "WorldMapCost.*world_map"),
        (lambda: ClearanceCost(weight=-1.0), "clearance weight"),
        (lambda: ClearanceCost(reach=0.0), "clearance reach"),
        (lambda: ClearanceCost(reach=100.0), "clearance reach: must span at most 180 cells"),
        (lambda: ClearanceCost(resolution=float("nan")), "resolution"),
        (lambda: ClearanceCost(resolution=0.0), "clearance resolution"),
        (lambda: ClearanceCost(extent=1e9), "clearance extent"),
        (lambda: ClearanceCost(threshold=float("inf")), "threshold"),
        (lambda: ClearanceCost(stride=0), "clearance stride: must be 1 to 16"),
        (lambda: ClearanceCost(stride=17), "clearance stride"),
        (lambda: ClearanceCost(stride=-1), "stride"),
    ],
)
def test_bad_terms_raise_value_error_naming_the_argument(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_the_clearance_term_keeps_its_settings_and_fits_either_mode(camera):
    t = ClearanceCost(weight=2.0, reach=1.5)
    assert (t.weight, t.reach, t.threshold) == (2.0, 1.5, None)
    assert t == ClearanceCost(weight=2.0, reach=1.5, resolution=ClearanceCost().resolution) and t != ClearanceCost()
    assert repr(t).startswith("ClearanceCost(weight=2, reach=1.5, threshold=None")
    assert Mppi(camera=camera, costs=[SpeedCost(), ImageCrashCost(), t]).cost_names == ["SpeedCost", "ImageCrashCost", "ClearanceCost"]
    assert Mppi(world_map=ring_world_map(), costs=[SpeedCost(), WorldMapCost(), t]).cost_names[-1] == "ClearanceCost"


def test_a_strided_clearance_term_prices_the_same_corridor_nearly_alike(camera):
    """Every 4th step, counted 4 times: a different sum from the same field, so the planner
    still keeps to the middle; the stride is part of the term's identity."""
    strided = ClearanceCost(stride=4)
    assert strided.stride == 4 and strided != ClearanceCost(stride=1) and "stride=4" in repr(strided)
    with pytest.raises(TypeError, match="stride"):
        ClearanceCost(stride=2.5)
    h, w = camera.height, camera.width
    costmap = np.zeros((h, w), np.float32)
    costmap[:, : w // 3] = costmap[:, 2 * w // 3 :] = 1.0
    state = np.array([0, 0, 0, 0, 5.0, 0, 0], np.float32)
    steer = {}
    for k in (1, 4):
        mppi = Mppi(MppiConfig(seed=3), camera=camera, costs=[SpeedCost(), ImageCrashCost(), ClearanceCost(stride=k)])
        steer[k] = [float(mppi.command(state, costmap)[0]) for _ in range(5)]
    assert steer[1] != steer[4]
    assert max(abs(a - b) for a, b in zip(steer[1], steer[4])) < 0.2, steer


def _mean_offset(mppi: Mppi, steps: int, renderer: RingCorridorSource | None) -> float:
    truth = BicycleModel("dynamic")
    s = start_on_ring()
    offsets = []
    for i in range(steps):
        s = truth.step(s, mppi.command(s, None if renderer is None else renderer.costmap(s))).astype(np.float64)
        if i >= steps // 2:
            offsets.append(abs(np.hypot(s[0], s[1]) - RING_RADIUS))
    return float(np.mean(offsets))


@pytest.mark.parametrize("image_mode", [True, False])
def test_the_clearance_term_keeps_the_car_nearer_the_middle(camera, image_mode):
    config = MppiConfig(num_samples=512, seed=3)
    where = {"camera": camera} if image_mode else {"world_map": ring_world_map()}
    crash = ImageCrashCost() if image_mode else WorldMapCost()
    renderer = RingCorridorSource(camera) if image_mode else None
    plain = _mean_offset(Mppi(config, costs=[SpeedCost(desired_speed=4.0), crash], **where), 300, renderer)
    centred = _mean_offset(Mppi(config, costs=[SpeedCost(desired_speed=4.0), crash, ClearanceCost(weight=1.0, reach=1.0)], **where),
                           300, renderer)
    assert centred < 0.7 * plain and centred < 0.35, f"mean offset {centred:.2f} m with the clearance term, {plain:.2f} m without"


def test_costs_must_be_a_list_of_terms():
    with pytest.raises(TypeError, match=r"costs\[1\]"):
        Mppi(camera=Camera(), costs=[SpeedCost(), "crash"])
    with pytest.raises(TypeError, match="costs"):
        Mppi(camera=Camera(), costs=3)
    with pytest.raises(ValueError, match="memory: expected an int in 0"):
        ImageCrashCost(memory=-1)
    with pytest.raises(TypeError):
        ImageCrashCost(footprint="big")
    with pytest.raises(TypeError, match="weight"):
        ClearanceCost(weight="heavy")


def test_point_cost_drives_on_beside_a_wall_the_footprint_moves_away(camera):
    """A straight corridor whose left wall lies 0.2 m beside the centre path: the CG alone never
    touches it, the 0.6 m wide body does."""
    from airl.sim.env import body_footprint

    px = np.stack(np.meshgrid(np.arange(160) + 0.5, np.arange(128) + 0.5), -1).reshape(-1, 2)
    ground, ok = camera.ground_points(px)

    def wall_costmap(state: np.ndarray) -> np.ndarray:
        # The path is the world x axis; from 2 m on, a wall lies 0.2 m to its left (inside the
        # body's half width of 0.3 m), with open ground to the right.
        c, s = np.cos(state[2]), np.sin(state[2])
        x = state[0] + c * ground[:, 0] - s * ground[:, 1]
        y = state[1] + s * ground[:, 0] + c * ground[:, 1]
        return (ok & (((y > 0.2) & (x > 2.0)) | (y < -3.0))).astype(np.float32).reshape(128, 160)

    def drive(costs) -> float:
        mppi = Mppi(MppiConfig(num_samples=1024, temperature=10.0, seed=1), camera=camera, costs=costs)
        truth = BicycleModel("kinematic")
        s = np.array([0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0])
        worst = -np.inf  # the leftmost CG position beside the wall
        for _ in range(150):  # about 6 m at 2 m/s
            s = truth.step(s, mppi.command(s, wall_costmap(s))).astype(np.float64)
            if s[0] > 2.0:
                worst = max(worst, s[1])
        return worst

    point = drive([SpeedCost(desired_speed=2.0), ImageCrashCost()])
    body = drive([SpeedCost(desired_speed=2.0), ImageCrashCost(**body_footprint())])
    assert abs(point) < 0.15, f"the point cost has no reason to move: {point:.2f} m"
    assert body < -0.1 and body < point - 0.1, f"the footprint should take the body clear of the wall: {body:.2f} m (point: {point:.2f} m)"


def test_target_ess_sets_the_temperature_from_python(camera):
    costmap = RingCorridorSource(camera).costmap(start_on_ring())
    rest = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    fixed = Mppi(MppiConfig(num_samples=512, temperature=10.0), camera=camera)
    fixed.command(rest, costmap)
    assert fixed.temperature == 10.0
    adaptive = Mppi(MppiConfig(num_samples=512, temperature=10.0, target_ess=128.0), camera=camera)
    adaptive.command(rest, costmap)
    assert abs(adaptive.effective_sample_size / 128.0 - 1) < 0.02
    assert adaptive.temperature != 10.0


def test_the_kinematic_model_plans_alike_whatever_the_measured_slip_and_yaw_rate(camera):
    """Image mode with the kinematic model reads v_x and roll; v_y and the yaw rate only
    reach the plan through the dynamic model (docs/research/planner_tuning.md)."""
    costmap = RingCorridorSource(camera).costmap(start_on_ring())

    def plan(kind: str, vy: float, r: float) -> bytes:
        mppi = Mppi(MppiConfig(num_samples=256, seed=2), BicycleModel(kind), camera=camera)
        mppi.command(np.array([0, 0, 0, 0, 4.0, vy, r]), costmap)
        return mppi.nominal_trajectory[:, :3].tobytes()

    assert plan("kinematic", 0.0, 0.0) == plan("kinematic", 1.0, 1.5) == plan("kinematic", -1.0, -1.5)
    assert plan("dynamic", 0.0, 0.0) != plan("dynamic", 0.5, 1.5)


def test_one_mppi_shared_by_threads_serialises_its_calls(camera):
    """Four threads command one controller while a fifth reads its properties: every call
    succeeds, and the commands are those of the same calls made one at a time."""
    costmap = RingCorridorSource(camera).costmap(start_on_ring())
    state = start_on_ring()

    def fresh():
        return Mppi(MppiConfig(num_samples=256, seed=4), camera=camera)

    serial = fresh()
    expected = [serial.command(state, costmap) for _ in range(40)]
    shared, results, errors = fresh(), [], []

    def commander():
        try:
            for _ in range(10):
                results.append(shared.command(state, costmap))
        except Exception as e:  # noqa: BLE001 - the test reports any
            errors.append(e)

    def reader():
        try:
            for _ in range(200):
                shared.effective_sample_size, shared.plan, shared.config, shared.nominal_pixels  # noqa: B018
        except Exception as e:  # noqa: BLE001
            errors.append(e)

    threads = [threading.Thread(target=commander) for _ in range(4)] + [threading.Thread(target=reader)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    assert not errors, errors[:3]
    assert len(results) == 40
    # Serialised: the same 40 commands in some order of calls; each call saw a whole plan.
    assert sorted(map(tuple, results)) == sorted(map(tuple, expected))


def test_the_ego_mask_lets_a_top_down_camera_see_its_own_car():
    """From above the car's own pixels are cost in the costmap; without a mask every rollout
    crashes from step 0 (the crash is sticky), with the ego mask the plan is free to go."""
    cam = Camera.top_down((10.0, 10.0), (48.0, 80.0), (96, 96))
    costmap = np.zeros((96, 96), np.float32)
    costmap[74:86, 45:52] = 1.0  # the car, 1.2 x 0.7 m around its CG
    ego = costmap > 0
    state = np.array([0, 0, 0, 0, 3.0, 0, 0])
    config = MppiConfig(num_samples=256, horizon=30)
    T = config.horizon
    blind = Mppi(config, camera=cam, costs=[ImageCrashCost()])  # the crash term alone
    blind.command(state, costmap)
    assert blind.sample_costs.min() >= 0.9 * T * 0.999  # every rollout crashed at its first step
    masked = Mppi(config, camera=cam, costs=[ImageCrashCost(ego_mask=ego)])
    masked.command(state, costmap)
    assert masked.sample_costs.min() == 0.0  # the car's pixels no longer count
    assert ImageCrashCost(ego_mask=ego).ego_mask.shape == (96, 96) and "ego_mask=(96, 96)" in repr(ImageCrashCost(ego_mask=ego))
    with pytest.raises(ValueError, match="ego_mask"):
        Mppi(config, camera=cam, costs=[ImageCrashCost(ego_mask=np.zeros((10, 10), bool))]).command(state, costmap)
    for bad in (np.zeros(5), np.full((4, 4), 0.5)):
        with pytest.raises(ValueError, match="ego_mask"):
            ImageCrashCost(ego_mask=bad)


_SIMD_SCRIPT = """
import numpy as np, airl
from airl.control.sources import RingCorridorSource
from airl.costs import ImageCrashCost, SpeedCost
ring = RingCorridorSource()
costs = [SpeedCost(), ImageCrashCost(footprint=(1.0, 0.6), memory=5)]
m = airl.Mppi(airl.MppiConfig(seed=3, num_samples=512), airl.BicycleModel("dynamic"), camera=ring.camera, costs=costs)
s, out = ring.start(2.0), []
for _ in range(4):
    u = m.command(s, ring.costmap(s))
    out.append(np.asarray(m.plan, np.float32).tobytes().hex() + np.float32(m.effective_sample_size).tobytes().hex())
    s = airl.BicycleModel("dynamic").step(s, u)
print(airl.build_info()["simd"], m.simd, "|".join(out))
"""


def test_every_simd_path_gives_the_same_commands_and_a_bad_path_is_refused_at_import():
    """One build carries every SIMD path; AIRL_SIMD forces one. Each path this CPU has gives
    the very bits of the baseline (no operation is fused); an unknown or unsupported one fails
    the import with a ValueError naming the paths this CPU supports, never an illegal
    instruction."""
    import os
    import subprocess
    import sys

    import airl

    info = airl.build_info()
    assert info["simd"] in info["simd_supported"] and "baseline" in info["simd_supported"]
    assert set(info) >= {"version", "arch", "simd", "simd_supported"}

    def run(path):
        env = {**os.environ, "AIRL_SIMD": path}
        return subprocess.run([sys.executable, "-c", _SIMD_SCRIPT], capture_output=True, text=True, env=env)

    outputs = {}
    for path in info["simd_supported"]:
        done = run(path)
        assert done.returncode == 0, done.stderr
        used, mppi_path, bits = done.stdout.split()
        assert used == mppi_path == path
        outputs[path] = bits
    assert len(set(outputs.values())) == 1, "the paths differ"
    # An unknown path (there is no AVX-512 one), and a known one this CPU lacks.
    for bad in ("sse9", "avx512", *({"baseline", "avx2"} - set(info["simd_supported"]))):
        done = run(bad)
        assert done.returncode != 0 and "ValueError" in done.stderr and "baseline" in done.stderr, done.stderr


def test_a_uint8_ego_mask_is_a_mask():
    mask = np.zeros((128, 160), np.uint8)
    mask[100:, 60:100] = 1
    assert np.array_equal(ImageCrashCost(ego_mask=mask).ego_mask, mask.astype(bool))
    with pytest.raises(ValueError, match="ego_mask: expected booleans"):
        ImageCrashCost(ego_mask=mask * 3)


def test_the_thread_bound_says_why():
    with pytest.raises(ValueError, match=r"num_threads: .*16 per core, since more only queue"):
        MppiConfig(num_threads=10_000)


def test_the_old_desired_speed_of_mppi_config_still_reaches_the_speed_term(camera):
    with pytest.warns(DeprecationWarning, match=r"MppiConfig\(desired_speed=...\) is deprecated"):
        old = MppiConfig(num_samples=256, desired_speed=3.0)
    costmap = np.zeros((128, 160), np.float32)
    state = np.array([0, 0, 0, 0, 2.0, 0, 0])
    new = Mppi(MppiConfig(num_samples=256), camera=camera, costs=[SpeedCost(desired_speed=3.0), ImageCrashCost()])
    np.testing.assert_array_equal(Mppi(old, camera=camera).command(state, costmap), new.command(state, costmap))


def test_set_costs_keeps_the_warm_start_and_refuses_bad_terms():
    from airl.costs import ImageCost

    state = np.array([0, 0, 0, 0, 3.0, 0, 0], np.float32)

    def run(swap):
        m = Mppi(MppiConfig(seed=2), costs=[SpeedCost(desired_speed=3.0)])
        out = []
        for i in range(5):
            if i == 2 and swap is not None:
                m.set_costs(swap)
            out.append(m.command(state))
        return np.array(out), m

    plain, _ = run(None)
    same, m = run([SpeedCost(desired_speed=3.0)])
    assert np.array_equal(plain, same)  # the same terms again: not a bit changes
    slower, m = run([SpeedCost(desired_speed=0.5)])
    # Two commands after the swap the car brakes for the new speed; before it, nothing differs.
    assert np.array_equal(plain[:2], slower[:2]) and slower[4, 0] < plain[4, 0] - 0.3
    with pytest.raises(ValueError, match="ImageCost"):
        m.set_costs([ImageCost()])  # an image term without a camera
    with pytest.raises(TypeError, match="costs"):
        m.set_costs(42)
