import numpy as np
import pytest

from airl import BicycleModel, VehicleParams


def test_kinematic_constant_steering_draws_circle_of_radius_l_over_tan_delta():
    params = VehicleParams(drag=0.0, rolling_resistance=0.0)
    model = BicycleModel("kinematic", params)
    steer = 0.5
    delta = steer * params.max_steer
    radius = params.wheelbase / np.tan(delta)
    state = np.array([0, 0, 0, 0, 3.0, 0, 0])
    steps = int(2 * np.pi * radius / 3.0 / 0.02) + 1
    traj = model.rollout(state, np.tile([0.0, steer], (steps, 1)))
    # The rear axle, lr behind the CG, runs on a circle of radius L / tan(delta) about
    # (-lr, R): the point R to the left of the rear axle at the start.
    rear = traj[:, :2] - params.lr * np.stack([np.cos(traj[:, 2]), np.sin(traj[:, 2])], axis=1)
    dist = np.hypot(rear[:, 0] + params.lr, rear[:, 1] - radius)
    np.testing.assert_allclose(dist, radius, atol=2e-3)
    # And it really went round: the heading covers a full turn.
    assert traj[-1, 2] > 2 * np.pi - 0.1


def test_step_matches_rollout_and_batches_match_single_rollouts():
    model = BicycleModel("dynamic")
    rng = np.random.default_rng(0)
    states = np.zeros((5, 7))
    states[:, 4] = rng.uniform(0, 6, 5)
    controls = rng.uniform(-1, 1, (5, 30, 2))
    batch = model.rollout(states, controls)
    assert batch.shape == (5, 30, 7) and batch.dtype == np.float32
    for i in range(5):
        np.testing.assert_array_equal(batch[i], model.rollout(states[i], controls[i]))
    s = states[0]
    for t in range(3):
        s = model.step(s, controls[0, t])
    np.testing.assert_array_equal(s, batch[0, 2])


def test_models_and_params_are_configurable():
    assert BicycleModel().kind == "kinematic"
    assert BicycleModel("kinematic").integrator == "semi_implicit_euler"
    dyn = BicycleModel("dynamic")
    assert dyn.integrator == "rk4" and dyn.substeps == 1
    slow = BicycleModel("dynamic", VehicleParams(max_drive_force=20.0), integrator="semi_implicit_euler", substeps=4)
    assert slow.params.max_drive_force == 20.0 and slow.substeps == 4
    fast = BicycleModel("dynamic")
    u = np.tile([1.0, 0.0], (100, 1))
    assert slow.rollout(np.zeros(7), u)[-1, 4] < fast.rollout(np.zeros(7), u)[-1, 4]
    p = VehicleParams()
    assert (p.mass, p.iz, p.lf, p.lr) == pytest.approx((21.8, 1.12, 0.34, 0.23))


def test_the_midpoint_rule_sits_between_euler_and_rk4():
    # The planner's cheaper dynamic model: two evaluations a step, against RK4 at a
    # twentieth of the step it errs far less than Euler with the same two evaluations.
    assert BicycleModel("dynamic", integrator="rk2").integrator == "midpoint"
    s0 = np.array([0, 0, 0, 0, 5.0, 0, 0])
    u = np.stack([np.full(60, 0.6), np.sin(0.15 * np.arange(60))], axis=1)
    fine = BicycleModel("dynamic", substeps=20).rollout(s0, u)

    def err(model):
        out = model.rollout(s0, u)
        return np.hypot(*(out[:, :2] - fine[:, :2]).T).max()

    rk4, mid = err(BicycleModel("dynamic")), err(BicycleModel("dynamic", integrator="midpoint"))
    euler2 = err(BicycleModel("dynamic", integrator="euler", substeps=2))
    assert rk4 < 1e-3 < mid < 0.02 and mid < euler2 / 2


@pytest.mark.parametrize(
    "call, error",
    [
        (lambda m: m.step(np.zeros(6), [0, 0]), ValueError),
        (lambda m: m.step(np.zeros(7), [0, 0, 0]), ValueError),
        (lambda m: m.step(np.full(7, np.nan), [0, 0]), ValueError),
        (lambda m: m.step(np.zeros(7), [0, np.inf]), ValueError),
        (lambda m: m.step(np.zeros(7, dtype=np.int64), [0, 0]), TypeError),
        (lambda m: m.step("state", [0, 0]), TypeError),
        (lambda m: m.step(np.zeros(7), [0, 0], dt=-0.02), ValueError),
        (lambda m: m.rollout(np.zeros((3, 7)), np.zeros((2, 10, 2))), ValueError),
        (lambda m: m.rollout(np.zeros(7), np.zeros((10, 3))), ValueError),
    ],
)
def test_bad_inputs_raise_clear_errors(call, error):
    with pytest.raises(error):
        call(BicycleModel("dynamic"))


def test_bad_models_raise():
    with pytest.raises(ValueError, match="kind: must be one of 'kinematic', 'dynamic', got 'unicycle'"):
        BicycleModel("unicycle")
    with pytest.raises(ValueError, match="integrator: must be one of 'semi_implicit_euler', 'rk4', 'midpoint', got 'leapfrog'"):
        BicycleModel("kinematic", integrator="leapfrog")
    with pytest.raises(TypeError, match="integrator: expected a string"):
        BicycleModel("kinematic", integrator=4)
    with pytest.raises(ValueError, match="mass"):
        VehicleParams(mass=-1.0)
    with pytest.raises(TypeError, match="no field"):
        VehicleParams(wheel_base=0.5)


def test_the_longitudinal_force_law_is_the_one_the_models_apply():
    """A foreign car model can match the speed law: the force over the mass is the model's
    acceleration (kinematic model, one Euler step of a straight-line run)."""
    p = VehicleParams()
    model = BicycleModel("kinematic", p)
    for throttle, v in ((1.0, 0.0), (0.5, 5.0), (-1.0, 5.0), (0.0, 8.0)):
        state = np.array([0, 0, 0, 0, v, 0, 0], np.float32)
        nxt = model.step(state, np.array([throttle, 0.0], np.float32), dt=0.001)
        accel = (nxt[4] - v) / 0.001
        assert accel == pytest.approx(p.longitudinal_force(throttle, v) / p.mass, rel=2e-3, abs=2e-2), (throttle, v)
    assert p.longitudinal_force(1.0, 0.0) == pytest.approx(p.max_drive_force)
    assert p.longitudinal_force(-1.0, 0.0) == 0.0  # braking at rest never reverses
    for bad, error in (((1.5, 0.0), ValueError), ((0.0, float("inf")), ValueError), (("full", 0.0), TypeError)):
        with pytest.raises(error):
            p.longitudinal_force(*bad)


@pytest.mark.slow
def test_the_foreign_world_example_drives_airl_through_the_public_api():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parents[2] / "examples" / "foreign_world.py"
    spec = importlib.util.spec_from_file_location("foreign_world", path)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    r = example.run("airl", seconds=4.0)
    assert not r["crashed"] and r["distance"] > 10.0, r
    # It reaches the controller through the public API alone: nothing private is imported.
    assert "import airl._" not in path.read_text() and "from airl._" not in path.read_text()


def test_the_speed_law_fits_back_from_logged_driving():
    """Drive the kinematic model with varied throttles, log v_x, and fit the law's four
    parameters back: they are recovered, and data without braking cannot give the brake."""
    from airl.fit import fit_speed_law

    truth = VehicleParams(max_drive_force=95.0, max_brake_force=140.0, drag=0.4, rolling_resistance=0.03)
    model = BicycleModel("kinematic", truth)
    rng = np.random.default_rng(0)
    dt, state, vs, us = 0.02, np.zeros(7, np.float32), [], []
    for k in range(1500):
        u = float(np.clip(np.sin(k / 60.0) + 0.3 * rng.standard_normal(), -1, 1))
        vs.append(float(state[4]))
        us.append(u)
        state = model.step(state, np.array([u, 0.0], np.float32), dt=dt)
    vs.append(float(state[4]))
    fitted, info = fit_speed_law(vs, us + [0.0], dt=dt)
    for name, want in (("max_drive_force", 95.0), ("max_brake_force", 140.0), ("drag", 0.4), ("rolling_resistance", 0.03)):
        assert getattr(fitted, name) == pytest.approx(want, rel=0.05), name
    assert info["rms"] < 0.1 and info["samples"] == 1500  # m/s^2: finite differences of an Euler-stepped log
    assert fitted.mass == VehicleParams().mass  # only the law's parameters change
    with pytest.raises(ValueError, match="max_brake_force: the data cannot determine it"):
        fit_speed_law(np.linspace(0, 5, 50), np.full(50, 0.5), dt=dt)
    with pytest.raises(ValueError, match="accel or dt"):
        fit_speed_law(vs, us + [0.0])
    assert info["at_bound"] == []


def test_the_speed_law_fit_is_bounded_where_a_real_log_would_give_a_negative_drag():
    """A log whose unbounded least squares gives a negative drag (a car that gains speed
    with speed, as a slope or a tailwind fakes) is fitted within the bounds, and says so."""
    from airl.fit import BOUNDS, fit_speed_law

    rng = np.random.default_rng(1)
    v = rng.uniform(0.5, 12.0, 400)
    u = rng.uniform(-1.0, 1.0, 400)
    m = VehicleParams().mass
    accel = (np.where(u > 0, 90.0 * u, 120.0 * u) + 0.2 * v * v) / m  # drag of -0.2: not this law
    unbounded = np.linalg.lstsq(np.c_[np.clip(u, 0, None), np.clip(u, None, 0), -v * v, -np.ones_like(v)], accel, rcond=None)[0]
    assert unbounded[2] < 0
    fitted, info = fit_speed_law(v, u, accel=accel)
    assert fitted.drag == 0.0 and "drag" in info["at_bound"]
    assert fitted.max_drive_force > 0 and fitted.max_brake_force > 0
    narrow, info = fit_speed_law(v, u, accel=accel, bounds={"max_drive_force": (10.0, 50.0)})
    assert narrow.max_drive_force == pytest.approx(50.0) and "max_drive_force" in info["at_bound"]
    with pytest.raises(ValueError, match="bounds: 'mass' is not fitted"):
        fit_speed_law(v, u, accel=accel, bounds={"mass": (1, 2)})
    with pytest.raises(ValueError, match=r"bounds\['drag'\]: expected 0 <= low < high <= 1000"):
        fit_speed_law(v, u, accel=accel, bounds={"drag": (-1.0, 2.0)})
    with pytest.raises(TypeError, match="bounds: expected a dict"):
        fit_speed_law(v, u, accel=accel, bounds=[(0, 1)])
    assert set(BOUNDS) == {"max_drive_force", "max_brake_force", "drag", "rolling_resistance"}
