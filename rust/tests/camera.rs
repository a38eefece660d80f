//! The camera's tests: intrinsics, projection, the ground patch.

use airl::camera::*;

#[test]
fn autorally_defaults_scale_to_160x128() {
    let p = Pinhole::autorally(160, 128);
    assert!((p.fx - 102.19).abs() < 0.01 && (p.fy - 102.64).abs() < 0.01);
    assert!((p.cx - 77.66).abs() < 0.01 && (p.cy - 66.58).abs() < 0.01);
    // Horizontal field of view about 76 degrees.
    let fov = 2.0 * (80.0f64 / p.fx).atan().to_degrees();
    assert!((fov - 76.0).abs() < 1.5, "{fov}");
}

#[test]
fn conventions_ahead_left_and_below() {
    let cam = Camera::autorally(160, 128).unwrap();
    let p = cam.pinhole_params().unwrap().clone();
    // Straight ahead at camera height: the principal point.
    let (u, v, ok) = cam.project(&[[10.0, 0.0, p.height]], 0.0)[0];
    assert!(ok && (u - p.cx).abs() < 1e-9 && (v - p.cy).abs() < 1e-9);
    // Left of the car: left of centre. On the ground: below the horizon.
    let (u, v, _) = cam.project(&[[3.0, 1.0, 0.0]], 0.0)[0];
    assert!(u < p.cx && v > p.cy);
    // Behind the camera: invalid.
    assert!(!cam.project(&[[-1.0, 0.0, 0.0]], 0.0)[0].2);
}

#[test]
fn roll_right_side_down_tilts_the_horizon() {
    let cam = Camera::autorally(160, 128).unwrap();
    // With the right side down, the ground on the right appears higher in the image
    // than the ground on the left, at the same distance.
    let pts = [[4.0, 1.0, 0.0], [4.0, -1.0, 0.0]];
    let level = cam.project(&pts, 0.0);
    assert!((level[0].1 - level[1].1).abs() < 1e-9);
    let rolled = cam.project(&pts, 0.1);
    assert!(rolled[1].1 < rolled[0].1, "{rolled:?}");
}

#[test]
fn ground_ray_inverts_projection() {
    let cam = Camera::autorally(160, 128).unwrap();
    for roll in [0.0, 0.05, -0.08] {
        let ground: Vec<[f64; 3]> = (0..50).map(|i| [1.0 + 0.2 * i as f64, -1.5 + 0.06 * i as f64, 0.0]).collect();
        let px: Vec<[f64; 2]> = cam.project(&ground, roll).iter().map(|(u, v, _)| [*u, *v]).collect();
        let back = cam.ground_points(&px, roll);
        for (g, (b, ok)) in ground.iter().zip(back) {
            assert!(ok);
            assert!((g[0] - b[0]).abs() < 1e-7 && (g[1] - b[1]).abs() < 1e-7, "{g:?} {b:?}");
        }
    }
    // Above the horizon: no ground hit.
    assert!(!cam.ground_points(&[[80.0, 10.0]], 0.0)[0].1);
}

#[test]
fn world_projection_matches_vehicle_projection() {
    let cam = Camera::autorally(160, 128).unwrap();
    let pose = [100.0f64, -50.0, 0.7];
    let (s, c) = pose[2].sin_cos();
    let local = [2.0, 0.5, 0.0];
    let world = [pose[0] + c * local[0] - s * local[1], pose[1] + s * local[0] + c * local[1], 0.0];
    let a = cam.project(&[local], 0.0)[0];
    let b = cam.project_world(&[world], pose, 0.0)[0];
    assert!((a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9);
}

#[test]
fn top_down_affine_camera() {
    // 10 px per metre, car at the image's bottom centre, looking down.
    let rows = [[0.0, -10.0, 0.0, 80.0], [-10.0, 0.0, 0.0, 120.0], [0.0, 0.0, 0.0, 1.0]];
    let cam = Camera::from_matrix(160, 128, rows).unwrap();
    let (u, v, ok) = cam.project(&[[2.0, 1.0, 0.0]], 0.0)[0];
    assert!(ok && (u - 70.0).abs() < 1e-12 && (v - 100.0).abs() < 1e-12);
    let (g, ok) = cam.ground_points(&[[70.0, 100.0]], 0.0)[0];
    assert!(ok && (g[0] - 2.0).abs() < 1e-12 && (g[1] - 1.0).abs() < 1e-12);
    // The f32 fast path agrees.
    let (fu, fv) = cam.projection(0.0).ground_pixel(2.0, 1.0).unwrap();
    assert!((fu - 70.0).abs() < 1e-4 && (fv - 100.0).abs() < 1e-4);
}

#[test]
fn bad_cameras_are_rejected() {
    assert!(Camera::autorally(0, 128).is_err());
    let mut p = Pinhole::autorally(160, 128);
    p.fx = -1.0;
    assert!(Camera::pinhole(160, 128, p).is_err());
    assert!(Camera::from_matrix(160, 128, [[f64::NAN; 4]; 3]).is_err());
    // Top-down: 2 m ahead of the CG is 20 px up at 10 px/m; 1 m to the left is 10 px left.
    let top = Camera::top_down(96, 96, [10.0, 10.0], [48.0, 80.0]).unwrap();
    let px = top.project(&[[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.7]], 0.0);
    assert!(px.iter().all(|p| p.2));
    assert!((px[0].0 - 48.0).abs() < 1e-9 && (px[0].1 - 60.0).abs() < 1e-9);
    assert!((px[1].0 - 38.0).abs() < 1e-9 && (px[1].1 - 80.0).abs() < 1e-9);
    assert!((px[2].0 - 48.0).abs() < 1e-9 && (px[2].1 - 80.0).abs() < 1e-9, "z is ignored");
    assert!(Camera::top_down(96, 96, [0.0, 10.0], [48.0, 80.0]).is_err());
    assert!(Camera::top_down(96, 96, [10.0, 10.0], [f64::NAN, 80.0]).is_err());
    assert!(Camera::from_matrix(160, 128, [[0.0; 4]; 3]).is_err());
}
