import cv2
import numpy as np
import pytest

from airl import Camera


def roll_matrix(roll: float) -> np.ndarray:
    c, s = np.cos(roll), np.sin(roll)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


@pytest.mark.parametrize("roll", [0.0, 0.07, -0.12])
@pytest.mark.parametrize(
    "mount",
    [dict(), dict(mount_x=0.3, mount_y=-0.1, mount_height=0.5, pitch=0.2, yaw=-0.15)],
)
def test_projection_matches_cv2_project_points(roll, mount):
    cam = Camera(160, 128, **mount)
    rng = np.random.default_rng(1)
    pts = np.stack([rng.uniform(0.5, 20, 500), rng.uniform(-8, 8, 500), rng.uniform(-0.5, 1.5, 500)], axis=1)
    pixels, valid = cam.project(pts, roll=roll)
    R, t = cam.extrinsics
    # A road-frame point seen from a body rolled by `roll`: p_body = R_x(roll)^T p_road.
    rvec, _ = cv2.Rodrigues(R @ roll_matrix(roll).T)
    expected, _ = cv2.projectPoints(pts, rvec, t, cam.intrinsics, None)
    expected = expected.reshape(-1, 2)
    depth = (pts @ (R @ roll_matrix(roll).T).T + t)[:, 2]
    front = depth > 0
    assert front.sum() > 400
    np.testing.assert_allclose(pixels[front], expected[front], atol=1e-3)
    inside = front & (expected[:, 0] >= 0) & (expected[:, 0] < 160) & (expected[:, 1] >= 0) & (expected[:, 1] < 128)
    np.testing.assert_array_equal(valid, inside)
    assert np.isnan(pixels[~front]).all()


def test_world_frame_projection_uses_the_pose():
    cam = Camera()
    pose = np.array([50.0, -20.0, 2.0])
    local = np.array([[3.0, 0.5, 0.0], [6.0, -1.0, 0.0]])
    c, s = np.cos(pose[2]), np.sin(pose[2])
    world = np.stack([pose[0] + c * local[:, 0] - s * local[:, 1], pose[1] + s * local[:, 0] + c * local[:, 1], local[:, 2]], axis=1)
    np.testing.assert_allclose(cam.project(world, pose=pose)[0], cam.project(local)[0], atol=1e-9)


def test_ground_ray_inverts_projection_and_rejects_the_sky():
    cam = Camera()
    ground = np.stack([np.linspace(1.5, 8, 40), np.linspace(-0.9, 0.9, 40), np.zeros(40)], axis=1)
    for roll in (0.0, 0.05):
        pixels, valid = cam.project(ground, roll=roll)
        assert valid.all()
        back, ok = cam.ground_points(pixels, roll=roll)
        assert ok.all()
        np.testing.assert_allclose(back, ground, atol=1e-7)
    _, ok = cam.ground_points([[80.0, 5.0]])
    assert not ok[0]


def test_defaults_are_autorally_scaled_to_160x128():
    K = Camera().intrinsics
    np.testing.assert_allclose([K[0, 0], K[1, 1], K[0, 2], K[1, 2]], [102.19, 102.64, 77.66, 66.58], atol=0.01)


def test_generic_matrix_camera_top_down():
    P = np.array([[0.0, -10.0, 0.0, 80.0], [-10.0, 0.0, 0.0, 120.0], [0.0, 0.0, 0.0, 1.0]])
    cam = Camera.from_matrix(P, 160, 128)
    px, ok = cam.project([[2.0, 1.0, 0.0]])
    assert ok[0]
    np.testing.assert_allclose(px[0], [70.0, 100.0])
    g, ok = cam.ground_points(px)
    np.testing.assert_allclose(g[0], [2.0, 1.0, 0.0])
    assert cam.intrinsics is None and cam.extrinsics is None


@pytest.mark.parametrize(
    "make, error",
    [
        (lambda: Camera(0, 128), ValueError),
        (lambda: Camera(160, -5), ValueError),
        (lambda: Camera(fx=-1.0), ValueError),
        (lambda: Camera(pitch=float("nan")), ValueError),
        (lambda: Camera.from_matrix(np.zeros((3, 3)), 160, 128), ValueError),
        (lambda: Camera.from_matrix(np.zeros((3, 4)), 160, 128), ValueError),
        (lambda: Camera().project(np.zeros((4, 2))), ValueError),
        (lambda: Camera().project(np.zeros((4, 3), dtype=np.int32)), TypeError),
        (lambda: Camera().project([[np.nan, 0.0, 0.0]]), ValueError),
        (lambda: Camera().ground_points(np.zeros((4, 3))), ValueError),
    ],
)
def test_bad_cameras_and_inputs_raise(make, error):
    with pytest.raises(error):
        make()


def test_world_projection_keeps_f64_precision_far_from_the_origin():
    cam = Camera()
    pose = np.array([123456.789, -98765.4321, 0.3])
    local = np.array([[4.0, 0.3, 0.0]])
    c, s = np.cos(pose[2]), np.sin(pose[2])
    world = np.array([[pose[0] + c * 4.0 - s * 0.3, pose[1] + s * 4.0 + c * 0.3, 0.0]])
    np.testing.assert_allclose(cam.project(world, pose=pose)[0], cam.project(local)[0], atol=1e-3)


def test_top_down_camera_maps_the_ground_from_above():
    cam = Camera.top_down((10.0, 10.0), (48.0, 80.0), (96, 96))
    assert (cam.width, cam.height) == (96, 96)
    px, ok = cam.project(np.array([[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.5], [20.0, 0.0, 0.0]]))
    assert ok.tolist() == [True, True, True, False]  # 20 m ahead is off the top of the image
    assert np.allclose(px[:3], [[48, 60], [38, 80], [58, 80]])  # forward is up, left is left, z ignored
    ground, valid = cam.ground_points(np.array([[48.5, 60.5]]))
    assert valid.all() and np.allclose(ground[0, :2], [1.95, -0.05])  # and back
    for bad in (((0.0, 10.0), (48, 80), (96, 96)), ((10, 10), (np.nan, 80), (96, 96)), ((10, 10), (48, 80), (96.5, 96)),
                ((10, 10), (48, 80), (0, 96)), ((10, 10), (48, 80), (96,))):
        with pytest.raises(ValueError):
            Camera.top_down(*bad)
    with pytest.raises(TypeError):
        Camera.top_down("10", (48, 80), (96, 96))
