//! The preset tracks and looks.

use airl::world::presets::*;
use airl::world::appearance::{Appearance, Surface};
use airl::world::track::Track;
use airl::error::Result;

#[test]
fn presets_have_the_papers_proportions() {
    let a = preset("A").unwrap();
    assert!((a.length() - 170.0).abs() < 0.5 && a.closed());
    let b = preset("B").unwrap();
    assert!((b.length() - 70.0).abs() < 1.0, "{}", b.length());
    let c = preset("C").unwrap();
    assert!(!c.closed() && c.length() > 28.0 && c.length() < 36.0, "{}", c.length());
    assert!(c.half_widths()[0] < 0.5 * b.half_widths()[0] * 1.2);
    // D and E share B's and A's geometry.
    assert_eq!(preset("D").unwrap().centre(), b.centre());
    assert_eq!(preset("E").unwrap().centre(), a.centre());
    assert_eq!(preset("E").unwrap().name(), "E");
    for t in [&a, &b] {
        assert!(t.max_curvature() < 1.0 / 3.0, "{}: {}", t.name(), t.max_curvature());
    }
    assert!(preset("F").is_err());
    // The record carries the look and the speed.
    assert_eq!(preset("C").unwrap().desired_speed(), ON_ROAD_SPEED);
    assert_eq!(preset("D").unwrap().appearance(), &Appearance::preset("D").unwrap());
    assert!(preset("D").unwrap().appearance().flat);
}

#[test]
fn a_new_record_is_one_literal() {
    fn square(name: &str) -> Result<Track> {
        Track::from_control_points(name, &[[0.0, 0.0], [20.0, 0.0], [20.0, 20.0], [0.0, 20.0]], true, |_| 1.5)
    }
    let record = Record { name: "S", summary: "a test square", geometry: square, appearance: || Appearance::preset("C").unwrap(), desired_speed: 3.0, copy_of: None };
    let t = record.build().unwrap();
    assert_eq!((t.name(), t.desired_speed(), t.appearance().surface), ("S", 3.0, Surface::Tarmac));
}

#[test]
fn names_parse_presets_and_random_seeds() {
    assert_eq!(named("B").unwrap().name(), "B");
    let r = named("random:7").unwrap();
    assert_eq!(r.centre(), random(7, RANDOM_LENGTH, RANDOM_WIDTH).unwrap().centre());
    assert_eq!(r.appearance(), &Appearance::random(7));
    for bad in ["random:", "random:-1", "random:x", "F", ""] {
        let e = named(bad).unwrap_err().to_string();
        assert!(e.contains("random:SEED"), "{bad}: {e}");
    }
}

#[test]
fn random_tracks_are_deterministic_valid_and_distinct() {
    let a = random(7, 100.0, 3.0).unwrap();
    let b = random(7, 100.0, 3.0).unwrap();
    assert_eq!(a.centre(), b.centre());
    let c = random(8, 100.0, 3.0).unwrap();
    assert_ne!(a.centre(), c.centre());
    for seed in 0..20 {
        let t = random(seed, 120.0, 3.0).unwrap();
        assert!((t.length() - 120.0).abs() < 0.5);
        assert!(t.closest_approach(9.0) > 4.5 && t.max_curvature() < 1.0 / 3.5);
    }
    assert!(random(1, 5.0, 3.0).is_err());
    assert!(random(1, 100.0, f32::NAN).is_err());
}
