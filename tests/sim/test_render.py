import numpy as np
import pytest

from airl import Appearance, Camera, Renderer, Track


def pose_at(track: Track, index: int) -> np.ndarray:
    c, h = track.centre, track.headings
    return np.array([c[index, 0], c[index, 1], h[index]])


def ground_of_pixels(camera: Camera, pose, roll, rows, cols):
    pixels = np.stack([cols + 0.5, rows + 0.5], axis=1)
    ground, ok = camera.ground_points(pixels, roll=roll)
    c, s = np.cos(pose[2]), np.sin(pose[2])
    world = np.stack([pose[0] + c * ground[:, 0] - s * ground[:, 1], pose[1] + s * ground[:, 0] + c * ground[:, 1]], axis=1)
    return world, ok


def test_shapes_labels_and_the_sky():
    track = Track.preset("A")
    renderer = Renderer(track)
    image, labels = renderer.render(pose_at(track, 200))
    assert image.shape == (128, 160, 3) and image.dtype == np.uint8
    assert labels.shape == (128, 160) and labels.dtype == np.uint8
    assert set(np.unique(labels)) <= {Renderer.DRIVABLE, Renderer.BORDER, Renderer.OFF_TRACK, Renderer.SKY}
    assert np.all(labels[:40] == Renderer.SKY)  # above the horizon (no pitch: row 66)
    assert labels[-1, 80] == Renderer.DRIVABLE  # on the centre line, looking along it
    assert (labels == Renderer.BORDER).any() and (labels == Renderer.OFF_TRACK).any()


@pytest.mark.parametrize("roll", [0.0, 0.04])
def test_painted_border_pixels_project_back_onto_the_border(roll):
    track = Track.preset("C")
    renderer = Renderer(track)
    camera = renderer.camera
    size = renderer.appearance.to_dict()["border_size"]
    for index in (0, 150, 300):
        pose = pose_at(track, index)
        _, labels = renderer.render(pose, roll=roll)
        rows, cols = np.nonzero(labels == Renderer.BORDER)
        assert len(rows) > 20
        world, ok = ground_of_pixels(camera, pose, roll, rows, cols)
        assert ok.all()
        d = track.locate(world)["signed_distance"]
        # The tape lies just inside the border, centred 0.02 m + half its width in.
        np.testing.assert_allclose(d, 0.5 * size + 0.02, atol=0.5 * size + 0.01)


def test_raised_tubes_occlude_the_ground_behind_them():
    track = Track.preset("A")
    renderer = Renderer(track)
    r = renderer.appearance.to_dict()["border_size"]
    pose = pose_at(track, 300)
    _, labels = renderer.render(pose)
    rows, cols = np.nonzero(labels == Renderer.BORDER)
    world, ok = ground_of_pixels(renderer.camera, pose, 0.0, rows, cols)
    d = track.locate(world[ok])["signed_distance"]
    # Paint would project onto itself; a raised tube hides ground well behind it.
    assert d.min() < -(2 * r + 0.1)
    # The lowest tube pixel of each column projects close to the tube's footprint.
    lowest = {}
    for row, col, dist in zip(rows[ok], cols[ok], d):
        if row >= lowest.get(col, (-1, 0))[0]:
            lowest[col] = (row, dist)
    near = np.array([v[1] for v in lowest.values()])
    assert np.median(np.abs(near + r)) < 2 * r + 0.05


def test_rendering_is_deterministic_and_the_noise_follows_the_frame():
    track = Track.preset("B")
    renderer = Renderer(track)
    pose = pose_at(track, 50)
    a, la = renderer.render(pose, frame=3)
    b, lb = renderer.render(pose, frame=3)
    c, lc = renderer.render(pose, frame=4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    np.testing.assert_array_equal(la, lc)
    # Camera noise is small: the frames differ by a few grey levels.
    assert np.abs(a.astype(int) - c.astype(int)).mean() < 8
    # Flat simulator shading has no noise at all.
    flat = Renderer(Track.preset("D"))
    np.testing.assert_array_equal(flat.render(pose, frame=1)[0], flat.render(pose, frame=2)[0])


def test_presets_look_different():
    track = Track.preset("B")
    pose = pose_at(track, 50)
    b = Renderer(track, Appearance.preset("B")).render(pose)[0].astype(float)
    d = Renderer(track, Appearance.preset("D")).render(pose)[0].astype(float)
    c_look = Renderer(track, Appearance.preset("C")).render(pose)[0].astype(float)
    assert np.abs(b - d).mean() > 3 and np.abs(b - c_look).mean() > 10
    # Flat shading: the near track surface (below the hazy far field, away from the
    # filtered edges) is one colour.
    _, labels = Renderer(track, Appearance.preset("D")).render(pose)
    near = np.zeros_like(labels, dtype=bool)
    near[100:, 60:100] = True
    assert d[near & (labels == Renderer.DRIVABLE)].std(axis=0).max() < 1.0
    assert b[near & (labels == Renderer.DRIVABLE)].std(axis=0).max() > 3.0


def test_top_down_view():
    track = Track.preset("B")
    renderer = Renderer(track)
    img = renderer.top_down([0.0, 0.0], resolution=0.1, size=(320, 200))
    assert img.shape == (200, 320, 3) and img.dtype == np.uint8
    assert img.std() > 10


@pytest.mark.parametrize(
    "call, error",
    [
        (lambda: Appearance.preset("Z"), ValueError),
        (lambda: Appearance.preset("A").replace(border="bricks"), ValueError),
        (lambda: Appearance.preset("A").replace(surface=3), TypeError),
        (lambda: Appearance.preset("A").replace(colour=1), TypeError),
        (lambda: Appearance.preset("A").replace(brightness=-1.0), ValueError),
        (lambda: Renderer(Track.preset("B")).render([0.0, np.nan, 0.0]), ValueError),
        (lambda: Renderer(Track.preset("B")).render([0.0, 0.0]), ValueError),
        (lambda: Renderer(Track.preset("B")).top_down([0, 0], size=(0, 10)), ValueError),
        (lambda: Renderer(Track.preset("B")).top_down([0, 0], resolution=0.0), ValueError),
        (lambda: Renderer("B"), TypeError),
    ],
)
def test_bad_render_input_raises(call, error):
    with pytest.raises(error):
        call()


def test_frames_do_not_flicker_as_the_car_creeps_forward():
    # With the camera noise off, moving 2 cm changes the image smoothly: mip-mapped textures
    # and filtered edges, not sparkling texels.
    track = Track.preset("A")
    renderer = Renderer(track, Appearance.preset("A").replace(camera_noise=0.0))
    c, h = track.centre, track.headings
    a = renderer.render([c[500, 0], c[500, 1], h[500]])[0].astype(float)
    step = 0.02 * np.array([np.cos(h[500]), np.sin(h[500])])
    b = renderer.render([c[500, 0] + step[0], c[500, 1] + step[1], h[500]])[0].astype(float)
    assert np.abs(a - b).mean() < 2.0
    # The far field, where aliasing would show first, is as calm.
    assert np.abs(a[66:80] - b[66:80]).mean() < 3.0


def test_random_appearances_are_valid_and_varied():
    looks = [Appearance.random(s).to_dict() for s in range(30)]
    assert len({d["border"] for d in looks}) == 3 and len({d["surface"] for d in looks}) == 2
    assert Appearance.random(4).to_dict() == Appearance.random(4).to_dict()
    track = Track.random(9)
    image, labels = Renderer(track, Appearance.random(9)).render(pose_at(track, 0))
    assert image.std() > 5 and (labels == Renderer.DRIVABLE).any()


def test_names_of_surfaces_and_borders_are_listed_when_wrong():
    with pytest.raises(ValueError, match="border: must be one of 'tubes', 'lines', 'none', got 'bricks'"):
        Appearance.preset("A").replace(border="bricks")
    with pytest.raises(ValueError, match="surface: must be one of 'dirt', 'tarmac', got 'ice'"):
        Appearance.preset("A").replace(surface="ice")
    assert Appearance.preset("C").replace(border="none").to_dict()["border"] == "none"


@pytest.mark.parametrize("copy", ["D", "E"])
def test_d_and_e_are_their_originals_in_another_simulators_look(copy):
    """At the same pose a frame of D (E) differs from B (A) by at least 25 grey levels on
    average, and by at least 5 times the noise between two frames of B (A); the geometry and
    the true labels are the same."""
    c = Track.named(copy)
    base = Track.named(c.copy_of)
    assert np.array_equal(c.centre, base.centre)
    rc, rb = Renderer(c), Renderer(base)
    grey = lambda img: img.astype(np.float64).mean(axis=2)  # noqa: E731
    diffs, noise = [], []
    for k in range(0, len(base.centre), len(base.centre) // 8):
        pose = (float(base.centre[k][0]), float(base.centre[k][1]), float(base.headings[k]))
        (b1, lb), (b2, _), (f, lc) = rb.render(pose, frame=1), rb.render(pose, frame=2), rc.render(pose, frame=1)
        diffs.append(np.abs(grey(b1) - grey(f)).mean())
        noise.append(np.abs(grey(b1) - grey(b2)).mean())
        assert np.array_equal(lb, lc)  # the true costmap does not depend on the look
    assert min(diffs) >= 25.0, diffs
    assert min(diffs) >= 5 * np.mean(noise), (diffs, noise)
