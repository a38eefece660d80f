"""The image cost and the visitation through the bindings: against a reference re-rolled in
Python, the gradient identity, and bad input."""

import numpy as np
import pytest
from airl import BicycleModel, Camera, Mppi, MppiConfig
from airl.costs import ImageCost, SpeedCost

BODY = (1.0, 0.6)
STATE = np.array([0.0, 0.0, 0.0, 0.02, 4.0, 0.1, 0.3], np.float32)


def _planner(footprint=None, k=256, **config):
    cam = Camera()
    costmap = np.random.default_rng(1).random((cam.height, cam.width), dtype=np.float32)
    term = ImageCost(coeff=1.5, outside_cost=0.7, **({"footprint": footprint} if footprint else {}))
    mppi = Mppi(MppiConfig(num_samples=k, seed=5, temperature=2.0, **config), BicycleModel("kinematic"), camera=cam,
                costs=[term], keep_rollouts=True)
    mppi.command(STATE, costmap)
    return mppi, cam, costmap, term


@pytest.mark.parametrize("footprint", [None, BODY])
def test_the_visitation_matches_a_reference_from_the_rollouts_re_rolled(footprint):
    mppi, cam, _, _ = _planner(footprint)
    kw = {"footprint": footprint} if footprint else {}
    visits, outside, skipped = mppi.visitation(min_weight=0.0, **kw)
    assert visits.shape == (cam.height, cam.width) and visits.dtype == np.float32 and skipped == 0.0
    costs = mppi.sample_costs
    w = np.exp(-(costs.astype(np.float64) - costs.min()) / mppi.temperature)
    w /= w.sum()
    rolled = mppi.sampled_rollouts(list(range(len(costs))))
    ref, ref_out, _ = cam.visitation(rolled[:, :, :3], w, roll=float(STATE[3]), **kw)
    # Re-rolled to within the rounding of plan + noise: a pixel may flip, not more.
    assert np.abs(ref - visits).sum() < 1e-3 * visits.sum()
    assert outside == pytest.approx(ref_out, rel=1e-3, abs=1e-4)
    assert visits.sum() + outside == pytest.approx(60.0, rel=1e-4)


def test_the_image_cost_is_linear_in_the_costmap_with_the_visitation_its_gradient():
    mppi, _, costmap, term = _planner(BODY)
    visits, outside, _ = mppi.visitation(footprint=BODY, min_weight=0.0)
    costs = mppi.sample_costs.astype(np.float64)
    w = np.exp(-(costs - costs.min()) / mppi.temperature)
    mean = (w * costs).sum() / w.sum()
    linear = term.coeff * ((visits.astype(np.float64) * costmap).sum() + term.outside_cost * outside)
    assert mean == pytest.approx(linear, rel=1e-4)


def test_the_visitation_has_the_same_bits_with_one_or_two_threads():
    a, *_ = _planner(BODY, num_threads=1)
    b, *_ = _planner(BODY, num_threads=2)
    va, vb = a.visitation(footprint=BODY), b.visitation(footprint=BODY)
    assert va[0].tobytes() == vb[0].tobytes() and va[1:] == vb[1:]


def test_keeping_the_rollouts_changes_no_command():
    cam = Camera()
    costmap = np.random.default_rng(1).random((cam.height, cam.width), dtype=np.float32)
    plans = []
    for keep in (False, True):
        m = Mppi(MppiConfig(num_samples=256, seed=5), camera=cam, costs=[SpeedCost(), ImageCost()], keep_rollouts=keep)
        assert m.keep_rollouts is keep
        plans.append([m.command(STATE, costmap).tobytes() for _ in range(3)])
    assert plans[0] == plans[1]


def test_bad_visitation_calls_are_clear_errors():
    cam = Camera()
    m = Mppi(MppiConfig(num_samples=64), camera=cam, costs=[ImageCost()])
    m.command(STATE, np.zeros((cam.height, cam.width), np.float32))
    with pytest.raises(ValueError, match="keep_rollouts"):
        m.visitation()
    mppi, *_ = _planner()
    with pytest.raises(ValueError, match="min_weight"):
        mppi.visitation(min_weight=-1.0)
    with pytest.raises(ValueError, match="footprint"):
        mppi.visitation(footprint=(0.0, 1.0))
    with pytest.raises(TypeError, match="keep_rollouts"):
        Mppi(camera=cam, keep_rollouts="yes")
    with pytest.raises(ValueError, match="paths"):
        cam.visitation(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="weights"):
        cam.visitation(np.zeros((2, 5, 3)), [1.0])
    with pytest.raises(ValueError, match="weights"):
        cam.visitation(np.zeros((1, 5, 3)), [-1.0])
    with pytest.raises(ValueError, match="paths"):
        cam.visitation(np.full((1, 5, 3), np.nan))
    with pytest.raises(ValueError, match="coeff"):
        ImageCost(coeff=-1.0)
    with pytest.raises(ValueError, match="outside_cost"):
        ImageCost(outside_cost=float("inf"))
    with pytest.raises(ValueError, match="camera"):
        Mppi(costs=[ImageCost()])


def test_image_cost_repr_and_equality():
    a = ImageCost(coeff=2.0, footprint=BODY)
    assert a == ImageCost(coeff=2.0, footprint=BODY) and a != ImageCost()
    assert "ImageCost(coeff=2" in repr(a) and a.footprint == pytest.approx(BODY)


def test_a_footprint_offset_without_a_footprint_is_refused_not_ignored():
    from airl.costs import ImageCrashCost, WorldMapCost
    cam = Camera()
    for make in (lambda: ImageCost(footprint_offset=0.1), lambda: ImageCrashCost(footprint_offset=0.1),
                 lambda: WorldMapCost(footprint_offset=0.1), lambda: cam.visitation(np.zeros((1, 3, 3)), footprint_offset=0.1)):
        with pytest.raises(ValueError, match="footprint_offset"):
            make()
    mppi, *_ = _planner()
    with pytest.raises(ValueError, match="footprint_offset"):
        mppi.visitation(footprint_offset=0.1)
