"""Controllers, the drive loop, fault handling and `airl drive`."""

import inspect
import subprocess
import sys
import time

import numpy as np
import pytest

import torch  # noqa: F401  (a hard dependency: a broken install fails here, never skips)

from airl.control import (  # noqa: E402
    METHODS,
    OBSERVATION_KEYS,
    SAFE_STOP,
    E2EController,
    ImageMppiController,
    Method,
    ObservationError,
    TrueCostmapSource,
    drive,
    make_controller,
    register,
)
from airl.sim import TrackEnv  # noqa: E402


def observation(env_obs=None):
    if env_obs is not None:
        return {k: env_obs[k] for k in OBSERVATION_KEYS}
    rng = np.random.default_rng(0)
    return {
        "image": rng.integers(0, 256, (128, 160, 3), dtype=np.uint8),
        "wheel_speeds": np.full(4, 30.0, np.float32),
        "v_x": np.float32(3.0), "v_y": np.float32(0.0), "yaw_rate": np.float32(0.0), "roll": np.float32(0.0),
    }


class FlakyCostmap:
    """A costmap source that fails (raises or overruns) on the calls in `bad`."""

    privileged = False

    def __init__(self, bad, mode="raise"):
        self.bad, self.mode, self.calls, self.infos = set(bad), mode, 0, []

    def reset(self):
        pass

    def __call__(self, obs, info=None):
        self.infos.append(info)
        self.calls += 1
        if self.calls in self.bad:
            if self.mode == "raise":
                raise RuntimeError("injected costmap fault")
            time.sleep(0.03)
        costmap = np.zeros((128, 160), np.float32)
        costmap[:, :30] = 1.0
        return costmap


def test_vision_controllers_take_the_observation_alone():
    assert list(inspect.signature(E2EController.__call__).parameters) == ["self", "obs"]
    flaky = FlakyCostmap([])
    image_space = ImageMppiController(flaky)
    obs = observation()
    for controller in (E2EController(), image_space):
        assert controller.privileged is False
        for leak in ("pose", "state", "progress", "info"):
            with pytest.raises(ObservationError, match="never the pose"):
                controller({**obs, leak: np.zeros(3)})
    # Handed info by mistake, a vision controller's source still never sees it.
    image_space(obs, {"state": np.zeros(7)})
    assert flaky.infos == [None]


def test_the_loop_never_hands_info_to_a_vision_controller():
    seen = []

    class Spy:
        name, privileged = "spy", False

        def reset(self):
            pass

        def __call__(self, *args):
            seen.append(args)
            return np.array([0.3, 0.0], np.float32)

    drive(TrackEnv("B"), Spy(), max_seconds=0.2)
    assert seen and all(len(a) == 1 and set(a[0]) == set(OBSERVATION_KEYS) for a in seen)


@pytest.mark.parametrize("controller", [E2EController, lambda: ImageMppiController(FlakyCostmap([]))])
def test_invalid_observations_raise_clear_errors(controller):
    c = controller()
    obs = observation()
    with pytest.raises(ObservationError, match="missing \\['roll'\\]"):
        c({k: v for k, v in obs.items() if k != "roll"})
    with pytest.raises(ObservationError, match=r"uint8 \(128, 160, 3\)"):
        c({**obs, "image": np.zeros((64, 80, 3), np.uint8)})
    with pytest.raises(ObservationError, match="wheel_speeds.*not finite"):
        c({**obs, "wheel_speeds": np.array([1, np.nan, 1, 1], np.float32)})
    with pytest.raises(ObservationError, match="'v_x'.*finite"):
        c({**obs, "v_x": np.float32(np.inf)})
    with pytest.raises(ObservationError, match="expected a dict"):
        c([1, 2, 3])


@pytest.mark.parametrize("mode", ["raise", "overrun"])
def test_costmap_faults_hold_the_last_costmap_then_stop_safely(mode):
    # Calls 3..20 fail: 0.2 s of hold at 50 Hz is 10 steps, then safe stop, then recovery.
    flaky = FlakyCostmap(range(3, 21), mode)
    c = ImageMppiController(flaky, costmap_budget_ms=20.0, hold_seconds=0.2)
    obs = observation()
    out = [c(obs) for _ in range(24)]
    assert c.faults == 18
    held = out[2:12]  # faults 1..10: within the hold, MPPI still plans on the last costmap
    assert all(not np.array_equal(u, SAFE_STOP) for u in held)
    stopped = out[12:20]
    assert all(np.array_equal(u, SAFE_STOP) for u in stopped) and c.safe_stops == 8
    assert not np.array_equal(out[21], SAFE_STOP)  # a fresh costmap: driving again


def test_no_costmap_yet_means_a_safe_stop():
    c = ImageMppiController(FlakyCostmap([1], mode="overrun"), costmap_budget_ms=20.0)
    assert np.array_equal(c(observation()), SAFE_STOP)


def test_a_source_that_fails_its_first_frame_raises_and_a_later_fault_is_reported():
    # The first frame after a reset: the source cannot work as set up, so the error reaches
    # the user instead of a car braking for the rest of the run.
    c = ImageMppiController(FlakyCostmap([1]))
    with pytest.raises(RuntimeError, match="injected costmap fault"):
        c(observation())
    c.reset()
    c = ImageMppiController(FlakyCostmap([3, 4, 5]))
    with pytest.warns(RuntimeWarning, match="costmap source raised RuntimeError: injected costmap fault"):
        [c(observation()) for _ in range(6)]
    assert c.faults == 3 and c.fault_errors == {"RuntimeError: injected costmap fault": 3}
    c.reset()
    assert c.fault_errors == {} and c.faults == 0


def test_an_oracle_without_its_info_says_what_it_needs():
    oracle = make_controller("oracle", track="B")
    for info in (None, {}, {"state": np.full(7, np.nan)}, {"state": np.zeros(3)}, {"state": "x"}):
        oracle.reset()
        with pytest.raises(ValueError, match=r"info"):
            oracle(observation(), info)
        assert oracle.safe_stops == 0


def test_a_vision_controller_checks_the_speed_input_against_its_network():
    obs = observation()
    for method in ("airl", "acp"):
        c = make_controller(method)
        assert c.speed_inputs == 4
        with pytest.raises(ObservationError, match=r"wheel_speeds.*expected 4"):
            c({**obs, "wheel_speeds": np.full(3, 30.0, np.float32)})
    # A source that names no width (the oracle's, a test's) takes any.
    assert ImageMppiController(FlakyCostmap([])).speed_inputs is None


def test_costs_given_with_the_default_terms_settings_are_refused():
    from airl.costs import ImageCrashCost, SpeedCost

    costs = [SpeedCost(desired_speed=3.0), ImageCrashCost()]
    with pytest.raises(ValueError, match="costs: .*crash.coeff"):
        make_controller("acp", settings={"crash.coeff": 2.0}, costs=costs)
    with pytest.raises(ValueError, match="costs: .*crash.footprint"):
        make_controller("acp", settings={"crash.footprint": False}, costs=costs)
    with pytest.raises(ValueError, match="costs: .*desired_speed"):
        make_controller("acp", desired_speed=3.0, costs=costs)
    for key in ("speed.desired_speed", "crash.footprint", "crash.outside_cost", "crash.memory", "clearance.weight"):
        with pytest.raises(ValueError, match=f"ImageMppiController: costs: .*{key}"):
            ImageMppiController(FlakyCostmap([]), settings={key: 2.0}, costs=costs)
    # With a track, its v_d is not a conflict: the given terms carry their own.
    c = make_controller("acp", track="B", costs=costs)
    assert c(observation()).shape == (2,)
    # A method's own setting of a default term (AIRL's clearance stride) is no conflict either:
    # the given terms replace the defaults; the caller's own setting of one still is.
    with pytest.raises(ValueError, match="costs: .*clearance.stride"):
        make_controller("oracle", track="B", settings={"clearance.stride": 2}, costs=costs)
    from airl.control.methods import settings_in_force

    record = settings_in_force("acp", None, costs=costs)
    assert record["crash.coeff"] == 0.9 and record["crash.footprint"] is False and len(record["costs"]) == 2
    assert not any(k.startswith("clearance.") for k in record)  # no clearance term is in force
    assert record == make_controller("acp", track="B", costs=costs).settings_in_force


def test_objects_given_beside_settings_refuse_the_settings_they_replace():
    import airl
    from airl.costs import SpeedCost

    with pytest.raises(ValueError, match="model: .*model.name"):
        ImageMppiController(FlakyCostmap([]), settings={"model.name": "dynamic"}, model=airl.BicycleModel())
    with pytest.raises(ValueError, match="mppi_config: .*mppi.num_samples, num_threads"):
        ImageMppiController(FlakyCostmap([]), settings={"mppi.num_samples": 64}, mppi_config=airl.MppiConfig(), num_threads=1)
    with pytest.raises(ValueError, match="extractor.layer: they set the costmap source's extractor"):
        ImageMppiController(FlakyCostmap([]), settings={"extractor.layer": "conv6"})
    with pytest.raises(ValueError, match="planner: is the old name of settings="):
        ImageMppiController(FlakyCostmap([]), settings={}, planner={})
    with pytest.warns(DeprecationWarning, match=r"planner=\) is now settings="):
        old = ImageMppiController(FlakyCostmap([]), planner={"memory": 2})
    assert old.costs[1].memory == 2 and old.settings == {"crash.memory": 2}
    # The model given takes effect; so does the config's desired speed refused beside costs= in Rust.
    c = ImageMppiController(FlakyCostmap([]), model=airl.BicycleModel("dynamic"))
    assert c.settings_in_force["model.name"] == "dynamic"
    with pytest.warns(DeprecationWarning):
        legacy = airl.MppiConfig(desired_speed=3.0)
    with pytest.raises(ValueError, match="costs: .*SpeedCost"):
        airl.Mppi(legacy, camera=airl.Camera(), costs=[SpeedCost()])
    for old_field, term in (("speed_coeff", "SpeedCost"), ("crash_coeff", "ImageCrashCost"), ("crash_sticky", "ImageCrashCost")):
        with pytest.raises(TypeError, match=f"{old_field}.*{term}"):
            airl.MppiConfig(**{old_field: 1.0})
    from airl.control.controllers import E2EController

    with pytest.raises(TypeError, match="network="):
        E2EController(model="pretrained")


def test_the_ego_mask_is_a_setting_and_the_auto_patch_may_not_lie_on_it(tmp_path):
    import airl
    from airl.learning.network import NetConfig, PanNet
    from airl.settings import parse_settings

    top = airl.Camera.top_down((6.0, 6.0), (48.0, 80.0), (96, 96))
    mask = np.zeros((96, 96), np.uint8)
    mask[60:80, 40:56] = 1
    np.save(tmp_path / "ego.npy", mask)
    given = parse_settings([f"crash.ego_mask={tmp_path / 'ego.npy'}"])
    c = ImageMppiController(FlakyCostmap([]), camera=top, settings=given)
    assert c.costs[1].ego_mask.sum() == mask.sum() and "320 pixels" in c.settings_in_force["crash.ego_mask"]
    with pytest.raises(ValueError, match="crash.ego_mask=.*npy"):
        parse_settings([f"crash.ego_mask={tmp_path / 'none.npy'}"])
    net = PanNet(NetConfig(width=0.25, height=96, image_width=96)).eval()
    ahead = np.zeros((96, 96), np.uint8)
    ahead[70:75, 44:52] = 1  # on the car's drawn body
    with pytest.raises(ValueError, match="ahead: .*40 pixels of the ego mask"):
        make_controller("airl", network=net, camera=top, invert="auto", ahead=ahead, settings={"crash.ego_mask": mask})
    ahead[:] = 0
    ahead[20:30, 40:56] = 1  # road beyond it: a 0/1 mask is taken as ahead= as it is as ego_mask=
    ok = make_controller("airl", network=net, camera=top, invert="auto", ahead=ahead, settings={"crash.ego_mask": mask})
    assert ok.source.extractor.ahead.sum() == 160
    with pytest.raises(ValueError, match="extractor.border: the keyword border= is given too"):
        make_controller("airl", network=net, camera=top, border=1, settings={"extractor.border": 2})


def test_a_network_of_another_size_names_the_camera_and_takes_auto_polarity():
    import airl
    from airl.learning.network import NetConfig, PanNet

    net = PanNet(NetConfig(width=0.25, height=96, image_width=96)).eval()
    with pytest.raises(ValueError, match=r"camera: it sees 128x160 .* the network takes 96x96; pass camera="):
        make_controller("airl", network=net)
    top = airl.Camera.top_down((6.0, 6.0), (48.0, 80.0), (96, 96))
    c = make_controller("airl", network=net, camera=top, invert="auto")
    assert c.source.extractor.invert == "auto"
    # A camera that sees nothing ahead of the car has no free patch to read the polarity on.
    blind = airl.Camera.top_down((6.0, 6.0), (48.0, 2.0), (96, 96))
    with pytest.raises(ValueError, match=r"invert='auto': camera= sees no ground .* give ahead="):
        make_controller("airl", network=net, camera=blind, invert="auto")


def test_observation_limits_are_a_setting():
    obs = {**observation(), "v_x": np.float32(80.0)}
    c = ImageMppiController(FlakyCostmap([]))
    with pytest.raises(ObservationError, match=r"'v_x'.*60.*observation_limits="):
        c(obs)
    fast = ImageMppiController(FlakyCostmap([]), observation_limits={"v_x": 120.0})
    assert fast(obs).shape == (2,)
    with pytest.raises(ValueError, match="observation_limits: 'speed' is no sensor"):
        ImageMppiController(FlakyCostmap([]), observation_limits={"speed": 1.0})
    with pytest.raises(ValueError, match=r"observation_limits\['v_x'\]"):
        ImageMppiController(FlakyCostmap([]), observation_limits={"v_x": -1.0})


def test_the_old_controller_names_still_build_with_a_deprecation_warning():
    import airl.control as control

    with pytest.warns(DeprecationWarning, match="OracleController is deprecated"):
        oracle = control.OracleController(airl_track("B"))
    assert oracle.privileged and oracle.name == "oracle"
    with pytest.raises(AttributeError):
        control.NoSuchController  # noqa: B018


def airl_track(name):
    import airl

    return airl.Track.named(name)


@pytest.mark.slow
@pytest.mark.parametrize("track,direction,seed,metres", [("A", "cw", 2, 35.0), ("C", "ccw", 0, 15.0)])
def test_airl_closed_loop_with_the_bundled_weights_stays_on_the_track(track, direction, seed, metres):
    # From a fixed start; AIRL does not finish every start (README, "Closed loop"). C's is the
    # experiment's first (tarmac and tape, 2.4 m/s), an unseen look: from this start the bundled
    # network drives about 23 m of C and then crashes, so the claim is the first `metres` without
    # a crash. No costmap budget, as in the experiment: a wall-clock budget makes a loaded CI
    # machine hold old costmaps and drive another trajectory (CI crashed at 22.1 m that way).
    env = TrackEnv(track, direction=direction)
    controller = make_controller("airl", track=env.track, costmap_budget_ms=None)
    result = drive(env, controller, laps=1, max_seconds=metres / env.track.desired_speed + 2.0, seed=seed)
    assert not result["crashed"] and result["distance"] > metres, result
    assert result["faults"] == 0, result
    assert set(result["latency_ms"]) >= {"total", "costmap", "mppi", "render"}


@pytest.mark.slow
def test_drive_cli_writes_a_video(tmp_path):
    out = tmp_path / "drive.gif"
    done = subprocess.run([sys.executable, "-m", "airl.cli", "drive", "--track", "B", "--method", "e2e", "--seconds", "1",
                           "--video", str(out), "--quiet"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "latency: total p50" in done.stdout and out.stat().st_size > 1000
    bad = subprocess.run([sys.executable, "-m", "airl.cli", "drive", "--method", "nope"], capture_output=True, text=True)
    assert bad.returncode != 0 and "unknown method 'nope'; choose from airl" in bad.stderr


def test_drive_cli_set_changes_the_planner_and_writes_what_was_in_force(tmp_path):
    import json

    out = tmp_path / "oracle.gif"
    done = subprocess.run([sys.executable, "-m", "airl.cli", "drive", "--track", "B", "--method", "oracle", "--seconds", "0.3",
                           "--set", "mppi.num_samples=512", "crash.footprint=0", "--video", str(out), "--quiet"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "settings: mppi.num_samples=512, crash.footprint=False" in done.stdout
    record = json.loads(out.with_suffix(".settings.json").read_text())["methods"]["oracle"]
    assert record["mppi.num_samples"] == 512 and record["crash.footprint"] is False and record["crash.coeff"] == 0.9
    for bad, match in ((["nope=1"], "KEY one of crash.footprint"), (["mppi.num_samples=many"], "not an int")):
        r = subprocess.run([sys.executable, "-m", "airl.cli", "drive", "--method", "oracle", "--no-video", "--set", *bad],
                           capture_output=True, text=True)
        assert r.returncode == 2 and match in r.stderr, r.stderr
    r = subprocess.run([sys.executable, "-m", "airl.cli", "drive", "--method", "e2e", "--no-video", "--set", "crash.coeff=1"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "not an image-space method" in r.stderr


def test_acp_controller_plans_on_its_own_costmap():
    from airl.control import AcpSource

    c = make_controller("acp")
    assert isinstance(c.source, AcpSource) and c.privileged is False
    obs = observation()
    u = c(obs)
    assert u.shape == (2,) and np.all(np.abs(u) <= 1.0)
    assert c.costmap.shape == (128, 160) and set(np.unique(c.costmap)) <= {0.0, 1.0}
    assert set(c.stage_ms) == {"costmap", "mppi"}
    with pytest.raises(ObservationError, match="never the pose"):
        c({**obs, "pose": np.zeros(3)})


def test_acp_names_its_weights_and_the_plain_method_pairs_with_the_default_network():
    from airl.learning.acp import load_acp
    from airl.learning.pretrained import ACP_NAME, bundled_acp, weights_path

    assert ACP_NAME in bundled_acp() and "acp-A" in bundled_acp()
    for spec, name in (("acp", ACP_NAME), ("acp:acp-A", "acp-A")):
        want = load_acp(weights_path(name)).state_dict()
        got = make_controller(spec).source.net.state_dict()
        assert all(torch.equal(got[k], v) for k, v in want.items()), spec
    a, b = (load_acp(weights_path(n)).state_dict() for n in ("acp-A", ACP_NAME))
    assert not all(torch.equal(a[k], b[k]) for k in a), "the two bundled ACPs are one network"


def test_the_oracle_plans_on_the_true_costmap_and_is_marked_privileged():
    from airl.sim.labels import BORDER, OFF_TRACK

    env = TrackEnv("B")
    c = make_controller("oracle", track=env.track)
    assert isinstance(c.source, TrueCostmapSource) and c.privileged is True
    obs, info = env.reset(seed=0)
    u = c(observation(obs), info)
    assert u.shape == (2,) and np.all(np.abs(u) <= 1.0)
    labels = env.unwrapped.renderer.render(info["state"][:3], roll=float(info["state"][3]))[1]
    assert np.array_equal(c.costmap, ((labels == BORDER) | (labels == OFF_TRACK)).astype(np.float32))
    # The loop hands it info; how far it drives is the experiment's business (README).
    result = drive(env, c, max_seconds=0.5, seed=0)
    assert result["method"] == "oracle" and set(result["latency_ms"]) >= {"costmap", "mppi"}
    # A foreign world's true costmap of another size than the camera's names camera=.
    source = TrueCostmapSource(None, costmap=lambda info: np.zeros((96, 96), np.float32))
    with pytest.raises(ValueError, match=r"costmap\(info\): .*\(128, 160\) \(the camera's height x width; pass camera="):
        source(observation(), {})


@pytest.mark.slow
@pytest.mark.parametrize("direction,start", [("ccw", 5.0), ("cw", 30.0), ("ccw", 52.0)])
def test_the_oracle_keeps_the_car_on_the_track_from_rest(direction, start):
    """From rest, where the planner used to lose a third of its runs, the image-space planner
    on the true costmap holds the first 15 m on B (starts that no setting was chosen on)."""
    env = TrackEnv("B", direction=direction, start=start)
    result = drive(env, make_controller("oracle", track=env.unwrapped.track, seed=7), laps=15.0 / env.unwrapped.track.length,
                   max_seconds=12, seed=3)
    assert not result["crashed"] and result["distance"] >= 14.5, result


def test_a_new_costmap_source_and_method_through_the_registry_alone():
    """A newcomer's method: a source of a few lines (here the true costmap with the border
    lines left out, off-track only), one register(), and it drives."""
    from airl.sim.labels import OFF_TRACK

    class OffTrackOnly:
        privileged = True

        def __init__(self, track, camera):
            self.renderer = TrueCostmapSource(track, camera).renderer

        def reset(self):
            pass

        def __call__(self, obs, info=None):
            labels = self.renderer.render(info["state"][:3], roll=float(info["state"][3]))[1]
            return (labels == OFF_TRACK).astype(np.float32)

    register(Method("off-track", "MPPI on the off-track labels", source=OffTrackOnly, needs_track=True, privileged=True))
    try:
        env = TrackEnv("B", direction="ccw", start=5.0)
        c = make_controller("off-track", track=env.unwrapped.track, seed=7)
        assert isinstance(c.source, OffTrackOnly) and c.name == "off-track"
        result = drive(env, c, laps=10.0 / env.unwrapped.track.length, max_seconds=8, seed=3)
        assert result["method"] == "off-track" and result["distance"] >= 9.5 and not result["crashed"], result
        with pytest.raises(ValueError, match="registered already"):
            register(Method("off-track", "again", source=OffTrackOnly))
    finally:
        METHODS.pop("off-track", None)


def test_unknown_methods_and_bad_registrations_are_clear_errors():
    with pytest.raises(ValueError, match="unknown method 'nope'; choose from airl .or airl:LAYER:BINARIZE:WEIGHTS:POLARITY:REDUCE:BASELINE, trailing ones optional., acp .or acp:WEIGHTS., "
                       "irl .or irl:WEIGHTS., e2e .or e2e:WEIGHTS., expert, oracle"):
        make_controller("nope")
    with pytest.raises(ValueError, match="unknown method 'acp:acp-A:x'"):
        make_controller("acp:acp-A:x")
    with pytest.raises(ValueError, match="weights 'x': no such ACP checkpoint; the bundled ones are acp-A, acp-looks60k"):
        make_controller("acp:x")
    with pytest.raises(ValueError, match="needs the track"):
        make_controller("oracle")
    with pytest.raises(ValueError, match="not both or neither"):
        Method("x", "neither")
    with pytest.raises(TypeError, match="source: expected a costmap source"):
        ImageMppiController(42)


def test_a_runs_seed_goes_through_the_controller():
    c = ImageMppiController(FlakyCostmap([]), seed=3)
    obs = observation()
    first = c(obs)
    c.reset(seed=4)
    other = c(obs)
    c.reset(seed=3)
    again = c(obs)
    assert c.seed == 3 and np.array_equal(first, again) and not np.array_equal(first, other)


def test_make_controller_routes_each_argument_to_what_takes_it_and_refuses_the_rest():
    import airl
    from airl.control import make_controller
    from airl.sim import TrackEnv
    from airl.sim.labels import true_costmap

    with pytest.raises(TypeError, match="num_threads: the method 'e2e' takes no such argument; it takes .*network"):
        make_controller("e2e", num_threads=2)
    with pytest.raises(TypeError, match="layer: the method 'acp' takes no such argument"):
        make_controller("acp", layer="conv6")
    with pytest.raises(TypeError, match="network: the method 'expert'"):
        make_controller("expert", track="B", network="pretrained")
    with pytest.raises(TypeError, match="model: the method 'e2e'"):  # model is the motion model's name, never the network's
        make_controller("e2e", model="pretrained")
    assert make_controller("expert", track="B", num_samples=256).num_samples == 256
    # The oracle on a world without a project Track: the truth as a callable of info.
    env = TrackEnv("B")
    renderer = env.unwrapped.renderer
    labels = lambda info: renderer.render(info["state"][:3], roll=float(info["state"][3]))[1]  # noqa: E731
    by_track = make_controller("oracle", track="B", seed=3)
    by_labels = make_controller("oracle", labels=labels, desired_speed=5.0, seed=3)
    by_costmap = make_controller("oracle", costmap=lambda info: true_costmap(labels(info)), desired_speed=5.0, seed=3)
    obs, info = env.reset(seed=0)
    view = {k: obs[k] for k in ("image", "wheel_speeds", "v_x", "v_y", "yaw_rate", "roll")}
    a, b, c = (ctl(view, info) for ctl in (by_track, by_labels, by_costmap))
    assert np.array_equal(a, b) and np.array_equal(a, c) and by_costmap.faults == 0
    with pytest.raises(ValueError, match="give exactly one"):
        make_controller("oracle", track="B", costmap=lambda info: 0)
    bad = make_controller("oracle", costmap=lambda info: np.zeros((3, 3)), desired_speed=5.0)
    shape = (airl.Camera().height, airl.Camera().width)
    with pytest.raises(ValueError, match=rf"costmap\(info\): expected finite numbers \(or booleans\) of shape \({shape[0]}, {shape[1]}\)"):
        bad.source(view, info)
    # The first frame: a source that cannot work as set up raises, never a silent safe stop.
    with pytest.raises(ValueError, match=r"costmap\(info\): expected finite numbers"):
        bad(view, info)
    assert bad.faults == 0 and bad.safe_stops == 0
    with pytest.raises(TypeError, match="labels: expected a callable"):
        make_controller("oracle", labels=np.zeros(shape))
