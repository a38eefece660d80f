//! The track's geometry and its nearest-point index.

use airl::world::track::*;

fn circle(r: f64, n: usize) -> Vec<[f64; 2]> {
    (0..n).map(|i| {
        let a = i as f64 / n as f64 * std::f64::consts::TAU;
        [r * a.cos(), r * a.sin()]
    }).collect()
}

#[test]
fn a_circle_has_the_right_length_and_costs() {
    let t = Track::from_control_points("ring", &circle(10.0, 16), true, |_| 1.5).unwrap();
    assert!((t.length() - std::f32::consts::TAU * 10.0).abs() < 0.05, "{}", t.length());
    // Counter-clockwise: the left is the inside.
    let on = t.locate([10.0, 0.0]);
    assert!(on.lateral.abs() < 0.01 && on.cost() < 0.01);
    let inside = t.locate([9.0, 0.0]);
    assert!((inside.lateral - 1.0).abs() < 0.02, "{inside:?}");
    let border = t.locate([0.0, -11.5]);
    assert!((border.cost() - 1.0).abs() < 0.02 && border.signed_distance().abs() < 0.03);
    let off = t.locate([0.0, 14.0]);
    assert!(off.cost() > 2.5 && off.signed_distance() < -2.0);
    // Progress runs counter-clockwise from the first control point.
    let quarter = t.locate([0.0, 10.0]).s;
    assert!((quarter - t.length() / 4.0).abs() < 0.1, "{quarter}");
}

#[test]
fn the_world_map_follows_the_convention() {
    let t = Track::from_control_points("ring", &circle(8.0, 12), true, |_| 1.0).unwrap();
    let map = t.world_map(0.1, 1.0).unwrap();
    let at = |x: f32, y: f32| map.value(x, y);
    assert!(at(8.0, 0.0) < 0.05);
    assert!((at(0.0, 9.0) - 1.0).abs() < 0.05);
    assert!(at(0.0, 0.0) > 5.0);
}

#[test]
fn an_open_course_continues_straight_past_its_ends() {
    let t = Track::from_control_points("line", &[[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]], false, |_| 0.8).unwrap();
    assert!((t.length() - 20.0).abs() < 0.01);
    let past = t.locate([25.0, 0.5]);
    assert!((past.lateral - 0.5).abs() < 1e-3 && past.cost() < 1.0);
    let before = t.locate([-3.0, -1.0]);
    assert!((before.lateral + 1.0).abs() < 1e-3);
    // Progress runs from 0 to the full length, without wrapping at the end.
    assert!(t.locate([0.0, 0.0]).s < 0.01);
    assert!((t.locate([20.0, 0.1]).s - 20.0).abs() < 0.01);
}

#[test]
fn bad_tracks_are_rejected() {
    assert!(Track::from_control_points("x", &[[0.0, 0.0], [1.0, 0.0]], true, |_| 1.0).is_err());
    assert!(Track::from_control_points("x", &circle(10.0, 8), true, |_| 0.0).is_err());
    assert!(Track::from_control_points("x", &[[0.0, f64::NAN], [1.0, 0.0], [2.0, 0.0]], false, |_| 1.0).is_err());
}

#[test]
fn huge_tracks_are_errors_and_far_points_are_far() {
    let square = |k: f64| [[0.0, 0.0], [k, 0.0], [k, k], [0.0, k]];
    // 100 km a side: longer than MAX_LENGTH, refused before anything is allocated.
    assert!(Track::from_control_points("big", &square(1e5), true, |_| 1.5).is_err());
    for k in [5e18, 5e298, f64::NAN] {
        assert!(Track::from_control_points("big", &square(k), true, |_| 1.5).is_err(), "{k}");
    }
    // 10 km a side is allowed, with a coarser index within its bound.
    let t = Track::from_control_points("big", &square(1e4), true, |_| 1.5).unwrap();
    let (cols, rows) = t.index_shape();
    assert!(cols * rows <= MAX_INDEX_CELLS, "{cols} x {rows}");
    for k in (0..t.centre().len()).step_by(9973) {
        let c = t.centre()[k];
        let on = t.locate([c[0] + 1.0, c[1]]);
        assert!(on.lateral.abs() <= 1.01, "{k}: {on:?}");
    }
    let ring = Track::from_control_points("ring", &circle(10.0, 16), true, |_| 1.5).unwrap();
    let t0 = std::time::Instant::now();
    for (p, dist) in [([1e4f32, 1e4], 1.414e4), ([1e30, 0.0], 1e30), ([-3e38, 3e38], 4.2e38), ([2e3, 0.0], 1990.0)] {
        let q = ring.locate(p);
        assert!(q.lateral.is_finite() && q.lateral.abs() >= (dist as f32).min(f32::MAX) * 0.99, "{p:?}: {q:?}");
        assert!(q.signed_distance() < -1000.0 && q.cost() > 100.0, "{p:?}: {q:?}");
    }
    assert!(t0.elapsed().as_secs_f32() < 1.0, "far points took {:?}", t0.elapsed());
}
