"""Controllers, the drive loop, fault handling and `airl drive`."""

import inspect
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("torch")

from airl.control import (  # noqa: E402
    OBSERVATION_KEYS,
    SAFE_STOP,
    AirlController,
    E2EController,
    ObservationError,
    drive,
    make_controller,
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
    """A costmap stage that fails (raises or overruns) on the calls in `bad`."""

    def __init__(self, bad, mode="raise"):
        self.bad, self.mode, self.calls = set(bad), mode, 0

    def __call__(self, image):
        self.calls += 1
        if self.calls in self.bad:
            if self.mode == "raise":
                raise RuntimeError("injected costmap fault")
            time.sleep(0.03)
        costmap = np.zeros((128, 160), np.float32)
        costmap[:, :30] = 1.0
        return costmap


def test_vision_controllers_take_the_observation_alone():
    for cls in (AirlController, E2EController):
        params = list(inspect.signature(cls.__call__).parameters)
        assert params == ["self", "obs"], cls
        assert cls.privileged is False
    controller = E2EController()
    obs = observation()
    for leak in ("pose", "state", "progress", "info"):
        with pytest.raises(ObservationError, match="never the pose"):
            controller({**obs, leak: np.zeros(3)})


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


@pytest.mark.parametrize("controller", [E2EController, lambda: AirlController(FlakyCostmap([]))])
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
    c = AirlController(flaky, costmap_budget_ms=20.0, hold_seconds=0.2)
    obs = observation()
    out = [c(obs) for _ in range(24)]
    assert c.faults == 18
    held = out[2:12]  # faults 1..10: within the hold, MPPI still plans on the last costmap
    assert all(not np.array_equal(u, SAFE_STOP) for u in held)
    stopped = out[12:20]
    assert all(np.array_equal(u, SAFE_STOP) for u in stopped) and c.safe_stops == 8
    assert not np.array_equal(out[21], SAFE_STOP)  # a fresh costmap: driving again


def test_no_costmap_yet_means_a_safe_stop():
    c = AirlController(FlakyCostmap([1]))
    assert np.array_equal(c(observation()), SAFE_STOP)


@pytest.mark.parametrize("track,seed", [("A", 2), ("B", 0)])
def test_airl_closed_loop_with_the_bundled_weights_stays_on_the_track(track, seed):
    # From a fixed start; AIRL does not finish every start (README, "Closed loop").
    env = TrackEnv(track)
    result = drive(env, make_controller("airl", track=env.track), laps=1, max_seconds=9, seed=seed)
    assert not result["crashed"] and result["distance"] > 35.0, result
    assert set(result["latency_ms"]) >= {"total", "costmap", "mppi", "render"}


def test_drive_cli_writes_a_video(tmp_path):
    out = tmp_path / "drive.gif"
    done = subprocess.run([sys.executable, "-m", "airl.cli", "drive", "--track", "B", "--method", "e2e", "--seconds", "1",
                           "--video", str(out), "--quiet"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "latency: total p50" in done.stdout and out.stat().st_size > 1000
    bad = subprocess.run([sys.executable, "-m", "airl.cli", "drive", "--method", "nope"], capture_output=True, text=True)
    assert bad.returncode != 0 and "invalid choice" in bad.stderr


def test_acp_controller_plans_on_its_own_costmap():
    from airl.control import AcpController

    c = AcpController()
    obs = observation()
    u = c(obs)
    assert u.shape == (2,) and np.all(np.abs(u) <= 1.0)
    assert c.costmap.shape == (128, 160) and set(np.unique(c.costmap)) <= {0.0, 1.0}
    assert set(c.stage_ms) == {"costmap", "mppi"}
    assert list(inspect.signature(AcpController.__call__).parameters) == ["self", "obs"]
    with pytest.raises(ObservationError, match="never the pose"):
        c({**obs, "pose": np.zeros(3)})


def test_the_oracle_plans_on_the_true_costmap_and_is_marked_privileged():
    from airl.control import OracleController
    from airl.sim.labels import BORDER, OFF_TRACK

    env = TrackEnv("B")
    c = make_controller("oracle", track=env.track)
    assert isinstance(c, OracleController) and c.privileged is True
    obs, info = env.reset(seed=0)
    u = c(observation(obs), info)
    assert u.shape == (2,) and np.all(np.abs(u) <= 1.0)
    labels = env.unwrapped.renderer.render(info["state"][:3], roll=float(info["state"][3]))[1]
    assert np.array_equal(c.costmap, ((labels == BORDER) | (labels == OFF_TRACK)).astype(np.float32))
    # The loop hands it info; how far it drives is the experiment's business (README).
    result = drive(env, c, max_seconds=0.5, seed=0)
    assert result["method"] == "oracle" and set(result["latency_ms"]) >= {"costmap", "mppi"}


@pytest.mark.parametrize("direction,start", [("ccw", 5.0), ("cw", 30.0), ("ccw", 52.0)])
def test_the_oracle_keeps_the_car_on_the_track_from_rest(direction, start):
    """From rest, where the planner used to lose a third of its runs, the image-space planner
    on the true costmap holds the first 15 m on B (starts that no setting was chosen on)."""
    env = TrackEnv("B", direction=direction, start=start)
    result = drive(env, make_controller("oracle", track=env.unwrapped.track, seed=7), laps=15.0 / env.unwrapped.track.length,
                   max_seconds=12, seed=3)
    assert not result["crashed"] and result["distance"] >= 14.5, result
