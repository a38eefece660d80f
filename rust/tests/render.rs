//! The renderer's own tests (the images' looks are tested from Python, tests/sim/test_render.py).

use airl::world::render::noise::noise_table;
use airl::world::render::surface::SurfaceGrid;
use airl::world::render::*;
use airl::world::appearance::Appearance;
use airl::world::track::Track;
use airl::camera::Camera;
use airl::world::preset;

fn frame(r: &Renderer, pose: [f32; 3], seed: u64) -> (Vec<u8>, Vec<u8>) {
    let (w, h) = (r.camera().width() as usize, r.camera().height() as usize);
    let (mut rgb, mut labels) = (vec![0u8; w * h * 3], vec![0u8; w * h]);
    r.render(pose, 0.0, seed, &mut rgb, Some(&mut labels)).unwrap();
    (rgb, labels)
}

fn on_centre_line(track: &Track, k: usize) -> [f32; 3] {
    let c = track.centre()[k];
    [c[0], c[1], track.headings()[k]]
}

#[test]
fn from_the_centre_line_the_road_is_below_the_sky_above_and_borders_either_side() {
    let track = preset("B").unwrap();
    let r = Renderer::new(&track, track.appearance().clone(), Camera::autorally(160, 128).unwrap()).unwrap();
    let (_, labels) = frame(&r, on_centre_line(&track, 10), 0);
    let at = |row: usize, col: usize| labels[row * 160 + col];
    assert_eq!(at(127, 80), LABEL_DRIVABLE);
    assert_eq!(at(0, 80), LABEL_SKY);
    let bottom = &labels[76 * 160..77 * 160];
    let border_cols: Vec<usize> = (0..160).filter(|&c| bottom[c] == LABEL_BORDER).collect();
    assert!(border_cols.iter().any(|&c| c < 80) && border_cols.iter().any(|&c| c > 80), "{border_cols:?}");
}

#[test]
fn frames_are_deterministic_and_the_noise_follows_the_frame_seed() {
    let track = preset("A").unwrap();
    let cam = Camera::autorally(160, 128).unwrap();
    let noisy = Renderer::new(&track, track.appearance().clone(), cam.clone()).unwrap();
    let pose = on_centre_line(&track, 100);
    assert_eq!(frame(&noisy, pose, 3), frame(&noisy, pose, 3));
    assert_ne!(frame(&noisy, pose, 3).0, frame(&noisy, pose, 4).0);
    // Labels never depend on the noise; a flat look has none.
    assert_eq!(frame(&noisy, pose, 3).1, frame(&noisy, pose, 4).1);
    let flat = Renderer::new(&track, Appearance::preset("E").unwrap(), cam).unwrap();
    assert_eq!(frame(&flat, pose, 3), frame(&flat, pose, 4));
}

#[test]
fn bad_buffers_and_poses_are_errors() {
    let track = preset("B").unwrap();
    let r = Renderer::new(&track, track.appearance().clone(), Camera::autorally(16, 12).unwrap()).unwrap();
    assert!(r.render([0.0; 3], 0.0, 0, &mut [0u8; 10], None).is_err());
    assert!(r.render([f32::NAN, 0.0, 0.0], 0.0, 0, &mut [0u8; 16 * 12 * 3], None).is_err());
    assert!(r.render([0.0; 3], 0.0, 0, &mut [0u8; 16 * 12 * 3], Some(&mut [0u8; 5])).is_err());
}

#[test]
fn the_camera_noise_table_has_unit_variance() {
    let t = noise_table(11);
    let mean = t.iter().sum::<f32>() / t.len() as f32;
    let var = t.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / t.len() as f32;
    assert!(mean.abs() < 0.02 && (var - 1.0).abs() < 0.05, "mean {mean}, variance {var}");
}

#[test]
fn the_surface_raster_agrees_with_the_track() {
    let track = preset("A").unwrap();
    let grid = SurfaceGrid::new(&track, 3.0, 0.05).unwrap();
    for k in (0..track.centre().len()).step_by(97) {
        let c = track.centre()[k];
        let spot = grid.query(c[0], c[1]).unwrap();
        let exact = track.locate(c);
        assert!((spot.d - exact.signed_distance()).abs() < 0.03, "{k}: {} vs {}", spot.d, exact.signed_distance());
    }
    // Far off the track there is no surface.
    let (lo, _) = track.bounds(|_| 0.0);
    assert!(grid.query(lo[0] - 50.0, lo[1] - 50.0).is_none());
}

#[test]
fn a_shifted_look_is_deterministic_moves_further_with_the_shift_and_keeps_the_labels() {
    let track = preset("B").unwrap();
    let cam = Camera::autorally(160, 128).unwrap();
    let pose = on_centre_line(&track, 200);
    let (base, labels) = frame(&Renderer::new(&track, track.appearance().clone(), cam.clone()).unwrap(), pose, 1);
    let mut last = 0.0;
    for k in 1..=airl::world::appearance::MAX_SHIFT {
        let a = track.appearance().shifted(k, 3).unwrap();
        assert_eq!(a, track.appearance().shifted(k, 3).unwrap());
        let (img, lab) = frame(&Renderer::new(&track, a, cam.clone()).unwrap(), pose, 1);
        assert_eq!(lab, labels, "shift {k} changed the true labels");
        let diff = img.iter().zip(&base).map(|(a, b)| (*a as f32 - *b as f32).abs()).sum::<f32>() / img.len() as f32;
        assert!(diff > last, "shift {k}: {diff} after {last}");
        last = diff;
    }
    assert!(last > 30.0, "{last}");
    assert_eq!(track.appearance().shifted(0, 3).unwrap(), *track.appearance());
    assert!(track.appearance().shifted(airl::world::appearance::MAX_SHIFT + 1, 3).is_err());
}
