import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import airl.sim
from airl import Track
from airl.sim import MapExpert, TrackEnv, expert_config


def test_check_env_passes():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no gymnasium warnings either
        check_env(TrackEnv("B"), skip_render_check=True)


def test_registered_id_and_spaces():
    env = gym.make("airl/Track-v0", track="C")
    obs, info = env.reset(seed=1)
    assert set(obs) == {"image", "wheel_speeds", "v_x", "v_y", "yaw_rate", "roll"}
    assert obs["image"].shape == (128, 160, 3) and obs["image"].dtype == np.uint8
    # What a vision controller must never see lives in info only.
    for key in ("pose", "progress", "distance", "laps", "cross_track_error", "crashed"):
        assert key in info and key not in obs
    env.close()


def rollout(seed: int, steps: int = 30):
    env = TrackEnv("A")
    obs, info = env.reset(seed=seed)
    out = [obs["image"], info["pose"]]
    for t in range(steps):
        obs, reward, term, trunc, info = env.step([0.5, 0.3 * np.sin(t / 5)])
        out += [obs["image"], obs["wheel_speeds"], info["pose"], np.array([reward])]
    return out


def test_deterministic_for_a_seed():
    a, b, c = rollout(5), rollout(5), rollout(6)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))


def test_starts_directions_and_progress():
    env = TrackEnv("B", direction="cw", start=10.0, process_noise=(0, 0, 0), start_speed=3.0)
    _, info = env.reset(seed=0)
    assert info["direction"] == "cw"
    x, y = Track.preset("B").centre[int(round(10.0 / 70.0 * 1400)) % 1400]
    np.testing.assert_allclose(info["pose"][:2], [x, y], atol=0.1)
    total = 0.0
    for _ in range(50):
        _, reward, term, _, info = env.step([0.3, 0.0])
        total += reward
    assert total > 1.0 and info["progress"] == pytest.approx(total)
    _, info = env.reset(seed=0, options={"direction": "ccw", "start": 0.0})
    assert info["direction"] == "ccw"


def test_a_crash_ends_the_episode():
    env = TrackEnv("B", direction="ccw", start=20.0, start_speed=4.0)
    env.reset(seed=0)
    for _ in range(300):
        _, _, terminated, truncated, info = env.step([1.0, -1.0])  # hard right: off the track
        if terminated:
            break
    assert terminated and info["crashed"]


def test_wheel_speeds_follow_the_speed():
    env = TrackEnv("B", start=0.0, start_speed=5.0, process_noise=(0, 0, 0))
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(obs["wheel_speeds"], 5.0 / env.params.wheel_radius, rtol=1e-3)


@pytest.mark.parametrize(
    "kwargs, error",
    [
        (dict(track="Z"), ValueError),
        (dict(track=3), TypeError),
        (dict(direction="up"), ValueError),
        (dict(start="middle"), ValueError),
        (dict(process_noise=(0.1, -1.0, 0.0)), ValueError),
        (dict(actuation_delay=-0.1), ValueError),
        (dict(render_mode="human"), ValueError),
    ],
)
def test_bad_env_arguments_raise(kwargs, error):
    with pytest.raises(error):
        TrackEnv(**kwargs)


def test_bad_actions_raise():
    env = TrackEnv("B")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step([0.0])
    with pytest.raises(ValueError, match="action"):
        env.step([np.nan, 0.0])


@pytest.mark.parametrize("name, speed", [("A", 5.0), ("C", 2.5)])
def test_the_map_expert_finishes_a_lap_without_crashing(name, speed):
    env = TrackEnv(name, direction="ccw", start=0.0)
    assert env.track.desired_speed == speed  # the paper's v_d, from the track's record
    expert = MapExpert(env.track, expert_config(num_samples=512))
    _, info = env.reset(seed=0)
    for _ in range(int(env.track.length / speed / 0.02 * 1.3)):
        _, _, terminated, _, info = env.step(expert(info))
        if terminated or info["laps"] >= 1:
            break
    assert not info["crashed"]
    assert info["laps"] >= 1 or info["finished"]


def test_the_open_course_runs_both_ways():
    for direction in ("ccw", "cw"):
        env = TrackEnv("C", direction=direction, start="random", process_noise=(0, 0, 0))
        expert = MapExpert(env.track, expert_config(num_samples=256), desired_speed=2.5)
        _, info = env.reset(seed=0)
        assert info["progress"] == 0.0
        for _ in range(1000):
            _, _, terminated, _, info = env.step(expert(info))
            if terminated:
                break
        assert info["finished"] and not info["crashed"], (direction, info)
        assert info["progress"] > 0.95 * env.track.length


def test_random_tracks_get_their_own_look():
    env = TrackEnv(Track.random(12))
    assert env.renderer.appearance.to_dict() == airl.Appearance.random(12).to_dict()
    obs, _ = env.reset(seed=0)
    assert obs["image"].std() > 5


def test_a_new_track_record_drives_the_expert():
    """A track of one's own carries its record (look and desired speed) like a preset, and
    the expert drives it at that speed with nothing else to edit."""
    import airl

    corners = np.array([[0, 0], [24, 0], [30, 8], [24, 16], [0, 16], [-6, 8]], float)
    track = airl.Track(corners, closed=True, width=3.0, name="hexagon", appearance=airl.Appearance.preset("C"),
                       desired_speed=3.0)
    assert (track.desired_speed, track.appearance.to_dict()["surface"]) == (3.0, "tarmac")
    env = TrackEnv(track, direction="ccw", start=0.0)
    assert env.renderer.appearance.to_dict() == track.appearance.to_dict()
    expert = MapExpert(track, expert_config(num_samples=512))
    _, info = env.reset(seed=0)
    speeds = []
    for _ in range(int(track.length / 3.0 / 0.02 * 1.3)):
        obs, _, terminated, _, info = env.step(expert(info))
        speeds.append(float(obs["v_x"]))
        if terminated or info["laps"] >= 1:
            break
    assert not info["crashed"] and info["laps"] >= 1
    assert abs(np.median(speeds[100:]) - 3.0) < 0.6, np.median(speeds[100:])
    with pytest.raises(ValueError, match="desired_speed"):
        airl.Track(corners, desired_speed=-1.0)


def test_tracks_by_name_carry_their_records():
    import airl

    assert [airl.Track.named(n).desired_speed for n in ("A", "B", "C", "D", "E")] == [5.0, 5.0, 2.5, 5.0, 5.0]
    r = airl.Track.named("random:7")
    assert r.name == "random-7" and r.appearance.to_dict() == airl.Appearance.random(7).to_dict()
    assert airl.Track.named("D").appearance.to_dict()["flat"] is True
    with pytest.raises(ValueError, match="random:SEED"):
        airl.Track.named("random:x")
    with pytest.raises(ValueError, match="unknown track 'F'; expected one of A, B, C, D, E, val-oval, val-ruts, val-lane, val-sim or random:SEED"):
        airl.Track.named("F")


def test_a_shifted_env_is_deterministic_and_keeps_the_track():
    import airl

    a, b = TrackEnv("B", shift=3, shift_seed=1), TrackEnv("B", shift=3, shift_seed=1)
    oa, _ = a.reset(seed=0)
    ob, _ = b.reset(seed=0)
    assert np.array_equal(oa["image"], ob["image"])
    plain, _ = TrackEnv("B").reset(seed=0)
    assert np.abs(oa["image"].astype(float) - plain["image"].astype(float)).mean() > 10
    assert a.renderer.appearance.to_dict() == airl.Track.named("B").appearance.shifted(3, 1).to_dict()
    with pytest.raises(ValueError, match="shift"):
        TrackEnv("B", shift=7)
    with pytest.raises(TypeError, match="shift"):
        TrackEnv("B", shift="strong")


def _expert_digest(config) -> str:
    import hashlib

    env = TrackEnv("A", direction="ccw", start=0.0)
    expert = MapExpert(env.track, config)
    _, info = env.reset(seed=0)
    commands = []
    for _ in range(100):
        u = expert(info)
        commands.append(np.asarray(u, np.float32))
        _, _, _, _, info = env.step(u)
    return hashlib.sha256(np.stack(commands).tobytes()).hexdigest()


def test_the_expert_keeps_the_noise_its_datasets_were_made_with():
    """The datasets and the networks trained on them stay valid: the map expert's first 100
    commands on A are bit for bit those of the build before the sampler and the arithmetic
    became settings (issue 34), kept here as a digest. The planners' default sampler and
    arithmetic give other commands."""
    assert expert_config().sampler == "box_muller" and airl.MppiConfig().sampler == "fast"
    assert expert_config().arithmetic == "exact" and airl.MppiConfig().arithmetic == "fast"
    assert _expert_digest(expert_config(num_samples=256, seed=3)) == "cd15d2c980dd9edd9121a6f15e81a24052de1d32d32a83b8ad99c46a3af5745a"
    assert _expert_digest(expert_config(num_samples=256, seed=3, sampler="fast")) != "cd15d2c980dd9edd9121a6f15e81a24052de1d32d32a83b8ad99c46a3af5745a"
    assert _expert_digest(expert_config(num_samples=256, seed=3, arithmetic="fast")) != "cd15d2c980dd9edd9121a6f15e81a24052de1d32d32a83b8ad99c46a3af5745a"
