"""Triest et al.'s plan-to-expert distance in the offline score, and how a continuous costmap
is read as binary there."""

import numpy as np
import pytest


@pytest.fixture(scope="module")
def frames():
    from airl.evaluation.costmap_score import expert_frames

    return expert_frames("B", 6, every=50)


def test_each_frame_carries_the_experts_next_poses(frames):
    from airl.evaluation.costmap_score import expert_path

    for f in frames:
        assert f["future"].shape == (60, 7)
        path = expert_path(f)
        # In the vehicle frame: the path leaves the car's position forwards.
        assert np.linalg.norm(path[0]) < 0.3 and path[-1, 0] > 2.0


def test_the_plan_on_the_true_costmap_follows_the_expert_and_on_a_shifted_one_does_not(frames):
    import airl
    from airl.evaluation.costmap_score import plan_distance, planner
    from airl.sim.labels import true_costmap

    camera = airl.Camera()
    mppi = planner("oracle", camera, 5.0)
    truth = [true_costmap(f["labels"]).astype(np.float32) for f in frames]
    on_truth = [plan_distance(mppi, f, c) for f, c in zip(frames, truth)]
    # The same costmap 50 pixels to the right: the free lane it shows is not the expert's.
    shifted = [plan_distance(mppi, f, np.roll(c, 50, axis=1)) for f, c in zip(frames, truth)]
    assert np.mean(on_truth[2:]) < 0.2, on_truth  # past the start, where the car gathers speed
    assert np.mean(shifted[2:]) > 3 * np.mean(on_truth[2:]), (shifted, on_truth)


def test_a_continuous_costmap_is_read_by_otsu_over_the_mask_and_a_binary_one_as_it_is():
    from airl.evaluation.costmap_score import binary

    mask = np.zeros((8, 8), bool)
    mask[4:] = True
    c = np.full((8, 8), 0.2, np.float32)
    c[4:, :3] = 3.0
    c[:4] = 100.0  # outside the mask: it sets no threshold
    out = binary(c, mask)
    assert out[4:, :3].all() and not out[4:, 3:].any()
    b = (np.arange(64).reshape(8, 8) % 2).astype(np.float32)
    assert np.array_equal(binary(b, mask), b)
    assert not binary(np.full((8, 8), 0.7, np.float32), mask).any()
