import numpy as np
import pytest

from airl import Track


@pytest.mark.parametrize("name", Track.presets())
def test_presets_are_valid_tracks(name):
    t = Track.preset(name)
    assert t.name == name
    c = t.centre
    assert c.shape[1] == 2 and len(c) == len(t.arc_length) == len(t.headings) == len(t.half_widths)
    np.testing.assert_allclose(np.diff(t.arc_length), t.length / (len(c) - (0 if t.closed else 1)), rtol=1e-3)
    steps = np.hypot(*np.diff(c, axis=0).T)
    np.testing.assert_allclose(steps, 0.05, atol=2e-3)  # uniform in arc length


def test_preset_lengths_follow_the_paper():
    assert Track.preset("A").length == pytest.approx(170.0, abs=0.5)
    assert Track.preset("B").length == pytest.approx(70.0, abs=1.0)
    c = Track.preset("C")
    assert not c.closed and 28 < c.length < 36
    assert c.half_widths.max() < 0.6 * Track.preset("B").half_widths.min()
    np.testing.assert_array_equal(Track.preset("D").centre, Track.preset("B").centre)
    np.testing.assert_array_equal(Track.preset("E").centre, Track.preset("A").centre)


def test_costmap_is_zero_on_the_centre_line_and_one_on_the_border():
    t = Track.preset("A")
    left, right = t.borders()
    on_centre = t.locate(t.centre[::50])
    np.testing.assert_allclose(on_centre["cost"], 0.0, atol=1e-3)
    for border in (left, right):
        b = t.locate(border[::50])
        np.testing.assert_allclose(b["cost"], 1.0, atol=0.02)
        np.testing.assert_allclose(b["signed_distance"], 0.0, atol=0.03)
    assert np.all(t.locate(left[::50])["lateral"] > 0)  # left is positive
    wm = t.world_map(resolution=0.1)
    # Bilinear interpolation on the 0.1 m grid rounds the V of |lateral| at the centre line
    # by up to half a cell: 0.05 m / 1.5 m.
    np.testing.assert_allclose(wm.value(t.centre[::50]), 0.0, atol=0.05)
    np.testing.assert_allclose(wm.value(left[::50]), 1.0, atol=0.06)
    assert wm.value([[1000.0, 1000.0]])[0] >= 1.0


def test_progress_increases_along_the_track():
    t = Track.preset("B")
    s = t.locate(t.centre[::20])["s"]
    assert np.all(np.diff(s) > 0)
    np.testing.assert_allclose(s, t.arc_length[::20], atol=1e-3)


def test_random_tracks_are_deterministic_and_distinct():
    a, b, c = Track.random(3), Track.random(3), Track.random(4)
    np.testing.assert_array_equal(a.centre, b.centre)
    assert a.centre.shape != c.centre.shape or not np.array_equal(a.centre, c.centre)
    assert Track.random(3, length=90.0).length == pytest.approx(90.0, abs=0.5)


@pytest.mark.parametrize(
    "make, error",
    [
        (lambda: Track.preset("F"), ValueError),
        (lambda: Track.random("abc"), TypeError),
        (lambda: Track.random(1.5), TypeError),
        (lambda: Track.random(True), TypeError),
        (lambda: Track.random(-1), ValueError),
        (lambda: Track.random(1, length=5.0), ValueError),
        (lambda: Track([[0, 0], [1, 0]], closed=True), ValueError),
        (lambda: Track([[0, 0], [10, 0], [10, 10]], width=0.0), ValueError),
        (lambda: Track.preset("A").locate([[np.nan, 0.0]]), ValueError),
        (lambda: Track.preset("A").world_map(resolution=0.0), ValueError),
    ],
)
def test_bad_track_input_raises(make, error):
    with pytest.raises(error):
        make()
