"""The expert's visitation from a dataset's poses: a hand-made straight and a hand-made turn,
the frame's pose and roll, episode ends, and a dataset on disk."""

import numpy as np
import pytest
from airl import Camera
from airl.data import DatasetReader, DatasetWriter
from airl.data.visitation import expert_paths, expert_visitation

H = 30


def _drive(n, yaw_rate=0.0, speed=4.0, dt=0.02, pose=(0.0, 0.0, 0.0), roll=0.0):
    """n states of a car at constant speed and yaw rate from `pose`."""
    st = np.zeros((n, 7), np.float32)
    x, y, yaw = pose
    for i in range(n):
        st[i, :4] = (x, y, yaw, roll)
        st[i, 4] = speed
        x, y, yaw = x + speed * dt * np.cos(yaw), y + speed * dt * np.sin(yaw), yaw + yaw_rate * dt
    return st


def _data(states, episodes=None):
    n = len(states)
    return {"state": states, "episode": np.zeros(n, np.int64) if episodes is None else episodes, "step": np.arange(n)}


def test_a_straight_path_runs_up_one_column_and_lands_ahead():
    cam = Camera()
    v = expert_visitation(_data(_drive(H + 5)), cam, H)
    assert list(v.frames) == list(range(5)) and list(v.dropped) == list(range(5, H + 5))
    m = v.maps[0]
    assert m.sum() + v.outside[0] == pytest.approx(H)
    rows, cols = np.nonzero(m)
    # Straight ahead: one column (the principal point's), rows from the bottom up.
    assert cols.max() - cols.min() <= 1
    pixels, valid = cam.project(np.array([[2.0, 0.0, 0.0], [H * 0.08, 0.0, 0.0]]))
    assert valid.all() and abs(cols.mean() - pixels[0, 0]) <= 1.0
    assert rows.min() == int(pixels[1, 1])


def test_a_left_turn_bends_to_the_left_of_the_straight():
    cam = Camera()
    straight = expert_visitation(_data(_drive(H + 1)), cam, H).maps[0]
    left = expert_visitation(_data(_drive(H + 1, yaw_rate=1.5)), cam, H).maps[0]
    right = expert_visitation(_data(_drive(H + 1, yaw_rate=-1.5)), cam, H).maps[0]
    col = lambda m: (np.nonzero(m)[1] * m[np.nonzero(m)]).sum() / m.sum()
    assert col(left) < col(straight) - 2 < col(right) - 4
    # Mirror images about the straight's column, to a pixel.
    assert abs((col(left) + col(right)) / 2 - col(straight)) < 1.0


def test_the_path_is_in_the_frame_of_the_frames_pose():
    cam = Camera()
    a = expert_visitation(_data(_drive(H + 1, yaw_rate=0.7)), cam, H).maps[0]
    b = expert_visitation(_data(_drive(H + 1, yaw_rate=0.7, pose=(12.0, -3.0, 2.5))), cam, H).maps[0]
    assert np.abs(a - b).sum() < 1e-3 * a.sum()
    paths, lengths = expert_paths(_drive(H + 1, pose=(5.0, 5.0, -1.0)), np.zeros(H + 1), np.arange(H + 1), H)
    assert lengths[0] == H and np.allclose(paths[0, :, 1:], 0.0, atol=1e-4)
    assert np.allclose(paths[0, :, 0], 0.08 * np.arange(1, H + 1), atol=1e-4)
    # The roll of the frame moves its image.
    rolled = expert_visitation(_data(_drive(H + 1, yaw_rate=1.5, roll=0.1)), cam, H).maps[0]
    assert np.abs(rolled - expert_visitation(_data(_drive(H + 1, yaw_rate=1.5)), cam, H).maps[0]).sum() > 0.5


def test_a_future_that_leaves_the_episode_is_dropped_or_truncated():
    cam = Camera()
    states = _drive(2 * H)
    episodes = np.repeat([0, 1], H)
    data = {"state": states, "episode": episodes, "step": np.concatenate([np.arange(H), np.arange(H)])}
    v = expert_visitation(data, cam, H // 2)
    assert set(v.dropped) == set(range(H // 2, H)) | set(range(H + H // 2, 2 * H))
    t = expert_visitation(data, cam, H // 2, truncate=True)
    assert set(t.dropped) == {H - 1, 2 * H - 1} and set(t.truncated) == set(range(H // 2, H - 1)) | set(range(H + H // 2, 2 * H - 1))
    row = list(t.frames).index(H - 2)
    assert t.steps[row] == 1 and t.maps[row].sum() + t.outside[row] == pytest.approx(1.0)
    # A gap in the steps, or an unknown state, ends the future too.
    gap = dict(data, step=np.concatenate([np.arange(H), np.arange(H) + 100]))
    assert len(expert_visitation(gap, cam, H // 2).dropped) == len(v.dropped)
    unknown = states.copy()
    unknown[3] = np.nan
    assert 3 in expert_visitation(dict(data, state=unknown), cam, 2).dropped
    assert 1 in expert_visitation(dict(data, state=unknown), cam, 2).dropped


def test_it_reads_a_dataset_on_disk_and_counts_the_footprint(tmp_path):
    cam = Camera()
    states = _drive(H + 3, yaw_rate=0.5)
    w = DatasetWriter(tmp_path / "d", meta={"camera": "test"})
    e = w.new_episode()
    for i, s in enumerate(states):
        w.append(image=np.zeros((8, 8, 3), np.uint8), wheel_speeds=np.zeros(4, np.float32), state=s,
                 expert=np.zeros(2, np.float32), applied=np.zeros(2, np.float32), episode=e, step=i, track="t", seed=0)
    w.close()
    from_disk = expert_visitation(DatasetReader(tmp_path / "d"), cam, H, footprint=(1.0, 0.6))
    in_memory = expert_visitation(_data(states), cam, H, footprint=(1.0, 0.6))
    assert np.array_equal(from_disk.maps, in_memory.maps) and list(from_disk.frames) == [0, 1, 2]
    # The outline spreads the visits over more pixels than the reference point.
    point = expert_visitation(_data(states), cam, H)
    assert (from_disk.maps[0] > 0).sum() > 2 * (point.maps[0] > 0).sum()


def test_bad_input_is_a_clear_error():
    cam = Camera()
    with pytest.raises(ValueError, match="horizon"):
        expert_visitation(_data(_drive(5)), cam, 0)
    with pytest.raises(ValueError, match="state"):
        expert_paths(np.zeros(5), np.zeros(5), np.arange(5), 3)
    with pytest.raises(ValueError, match="episode"):
        expert_paths(np.zeros((5, 7)), np.zeros(4), np.arange(5), 3)
    with pytest.raises(ValueError, match="missing"):
        expert_visitation({"state": np.zeros((5, 7))}, cam, 3)
    with pytest.raises(TypeError, match="data"):
        expert_visitation([1, 2], cam, 3)
    with pytest.raises(TypeError, match="truncate"):
        expert_visitation(_data(_drive(5)), cam, 3, truncate="yes")
