//! The named tracks A-E and random tracks from a seed (PAPER.md, "The tracks").
//!
//! | preset | shape | length | width | in the paper |
//! | --- | --- | --- | --- | --- |
//! | A | complex closed loop (seeded) | 170 m | 3.0 m, varying | the real training track |
//! | B | oval (stadium) | 70 m | 3.0 m | the real oval |
//! | C | zigzag lane, open course | about 32 m | 1.6 m | the narrow tarmac lane |
//! | D | B's shape | 70 m | 3.0 m | Gazebo copy of B |
//! | E | A's shape | 170 m | 3.0 m | Gazebo copy of A |
//!
//! D and E differ from B and A in appearance only (the renderer's business).

use super::track::Track;
use crate::error::{Error, Result};
use crate::mppi::sampler::splitmix64;

pub const PRESETS: [&str; 5] = ["A", "B", "C", "D", "E"];

/// The seed of track A's shape among the random tracks. Fixed forever: changing it changes
/// the training track.
const A_SEED: u64 = 2020;

pub fn preset(name: &str) -> Result<Track> {
    let mut track = match name {
        "A" | "E" => random_shape(A_SEED, 170.0, 1.5, 0.2, name)?,
        "B" | "D" => oval(70.0, 7.0, 1.5, name)?,
        "C" => zigzag(name)?,
        _ => return Err(Error::config("track preset", format!("unknown preset '{name}'; expected one of {}", PRESETS.join(", ")))),
    };
    track.set_name(name);
    Ok(track)
}

/// A random closed track of about `length` m and `width` m, from `seed`. Deterministic; it
/// never overlaps itself and its tightest turn has a radius of at least 3.5 m.
pub fn random(seed: u64, length: f32, width: f32) -> Result<Track> {
    if !(20.0..=2000.0).contains(&length) {
        return Err(Error::config("track length", format!("must be in [20, 2000] m, got {length}")));
    }
    if !(0.5..=20.0).contains(&width) {
        return Err(Error::config("track width", format!("must be in [0.5, 20] m, got {width}")));
    }
    random_shape(seed, length, 0.5 * width, 0.0, &format!("random-{seed}"))
}

/// Uniform in [0, 1) from a SplitMix64 stream.
fn uniform(state: &mut u64) -> f64 {
    (splitmix64(state) >> 11) as f64 / (1u64 << 53) as f64
}

/// Radially jittered control points around a circle, scaled to `length`, retried with the
/// next draw of the stream until the track is valid.
fn random_shape(seed: u64, length: f32, half_width: f32, width_wave: f32, name: &str) -> Result<Track> {
    let mut state = seed ^ 0x7261_6365_7472_6163;
    for _ in 0..500 {
        let n = 9 + (splitmix64(&mut state) % 6) as usize;
        let control: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let a = (i as f64 + 0.35 * (uniform(&mut state) - 0.5)) / n as f64 * std::f64::consts::TAU;
                let r = 1.0 + 0.75 * (uniform(&mut state) - 0.5);
                [r * a.cos(), r * a.sin()]
            })
            .collect();
        let phase = uniform(&mut state) as f32 * std::f32::consts::TAU;
        let width = move |u: f32| half_width * (1.0 + width_wave * (3.0 * std::f32::consts::TAU * u + phase).sin());
        let unit = Track::from_control_points(name, &control, true, |_| 1.0)?;
        let scale = length as f64 / unit.length() as f64;
        let scaled: Vec<[f64; 2]> = control.iter().map(|p| [p[0] * scale, p[1] * scale]).collect();
        let track = Track::from_control_points(name, &scaled, true, width)?;
        let widest = 2.0 * half_width * (1.0 + width_wave);
        if track.max_curvature() < 1.0 / 3.5 && track.closest_approach(3.0 * widest) > 1.5 * widest {
            return Ok(track);
        }
    }
    Err(Error::config("random track", format!("no valid track of {length} m found for seed {seed}")))
}

/// A stadium: two straights joined by half circles of `radius`.
fn oval(length: f64, radius: f64, half_width: f32, name: &str) -> Result<Track> {
    let straight = (length - std::f64::consts::TAU * radius) / 2.0;
    let mut pts = Vec::new();
    let steps = (straight / 1.0).ceil() as usize;
    for k in 0..steps {
        pts.push([-straight / 2.0 + k as f64 * straight / steps as f64, -radius]);
    }
    for k in 0..24 {
        let a = -std::f64::consts::FRAC_PI_2 + k as f64 / 24.0 * std::f64::consts::PI;
        pts.push([straight / 2.0 + radius * a.cos(), radius * a.sin()]);
    }
    for k in 0..steps {
        pts.push([straight / 2.0 - k as f64 * straight / steps as f64, radius]);
    }
    for k in 0..24 {
        let a = std::f64::consts::FRAC_PI_2 + k as f64 / 24.0 * std::f64::consts::PI;
        pts.push([-straight / 2.0 + radius * a.cos(), radius * a.sin()]);
    }
    Track::from_control_points(name, &pts, true, |_| half_width)
}

/// A narrow zigzag lane: an open course with alternating turns every 6 m.
fn zigzag(name: &str) -> Result<Track> {
    let pts: Vec<[f64; 2]> = (0..=5)
        .map(|i| {
            let y = match i {
                0 | 5 => 0.0,
                i if i % 2 == 1 => 1.2,
                _ => -1.2,
            };
            [6.0 * i as f64, y]
        })
        .collect();
    Track::from_control_points(name, &pts, false, |_| 0.8)
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
