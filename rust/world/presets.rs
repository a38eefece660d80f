//! The named tracks A-E and random tracks from a seed (PAPER.md, "The tracks"). Each preset
//! is one [`Record`] in [`RECORDS`]: its geometry, its look and the paper's desired speed.
//! A new preset is one more record.
//!
//! | preset | shape | length | width | in the paper |
//! | --- | --- | --- | --- | --- |
//! | A | complex closed loop (seeded) | 170 m | 3.0 m, varying | the real training track |
//! | B | oval (stadium) | 70 m | 3.0 m | the real oval |
//! | C | zigzag lane, open course | about 32 m | 1.6 m | the narrow tarmac lane |
//! | D | B's shape | 70 m | 3.0 m | Gazebo copy of B: another simulator's look |
//! | E | A's shape | 170 m | 3.0 m | Gazebo copy of A: another simulator's look |
//!
//! Four more are validation's alone (`airl.splits.DESIGNED`), drawn the way the test tracks
//! are, so that a choice can be made on looks of the test's kinds without meeting a test
//! track; none shares a geometry or a look with A-E or `random:7-9` (`tests/test_splits.py`):
//!
//! | preset | shape | length | width | the test look it is drawn like |
//! | --- | --- | --- | --- | --- |
//! | val-oval | oval (stadium), other radius | 90 m | 3.0 m | B: dirt, tube borders |
//! | val-ruts | closed loop (seed 3030) | 140 m | 2.8 m, varying | A: dirt with deep ruts, no border but the grass |
//! | val-lane | zigzag lane, open course | about 45 m | 1.7 m | C: tarmac, painted lines |
//! | val-sim | closed loop (seed 4040) | 150 m | 3.0 m | D, E: another simulator's flat palette |

use super::appearance::{Appearance, Border, Surface};
use super::track::Track;
use crate::error::{Error, Result};
use crate::rng::{splitmix64, uniform};

/// The seed of track A's shape among the random tracks. Fixed forever: changing it changes
/// the training track.
const A_SEED: u64 = 2020;

/// The paper's desired speed v_d off-road (dirt; a track's default) and on the tarmac lane
/// (m/s).
pub const OFF_ROAD_SPEED: f32 = super::track::DEFAULT_DESIRED_SPEED;
pub const ON_ROAD_SPEED: f32 = 2.5;

/// Everything that makes a named track.
pub struct Record {
    pub name: &'static str,
    /// What it stands for in the paper.
    pub summary: &'static str,
    /// The centre line and width, named `name`.
    pub geometry: fn(&str) -> Result<Track>,
    /// How it looks.
    pub appearance: fn() -> Appearance,
    /// The desired speed v_d (m/s).
    pub desired_speed: f32,
    /// The preset whose geometry this one copies under another look (D of B, E of A): the
    /// runs that read no image (the expert's) are the same on both, by construction.
    pub copy_of: Option<&'static str>,
}

impl Appearance {
    /// The look of a preset track (its record in [`RECORDS`]).
    pub fn preset(name: &str) -> Result<Self> {
        Ok(record(name)?.appearance())
    }
}

impl Record {
    /// The track, carrying its look and desired speed.
    pub fn build(&self) -> Result<Track> {
        let mut track = (self.geometry)(self.name)?;
        track.set_name(self.name);
        track.set_appearance((self.appearance)());
        track.set_desired_speed(self.desired_speed)?;
        Ok(track)
    }

    pub fn appearance(&self) -> Appearance {
        (self.appearance)()
    }
}

pub const RECORDS: &[Record] = &[
    Record { name: "A", summary: "the real training track", geometry: shape_a, appearance: look_a, desired_speed: OFF_ROAD_SPEED, copy_of: None },
    Record { name: "B", summary: "the real oval", geometry: shape_b, appearance: look_b, desired_speed: OFF_ROAD_SPEED, copy_of: None },
    Record { name: "C", summary: "the narrow tarmac lane, an open course", geometry: zigzag, appearance: look_c, desired_speed: ON_ROAD_SPEED, copy_of: None },
    Record { name: "D", summary: "B in another simulator's look", geometry: shape_b, appearance: look_d, desired_speed: OFF_ROAD_SPEED, copy_of: Some("B") },
    Record { name: "E", summary: "A in another simulator's look", geometry: shape_a, appearance: look_e, desired_speed: OFF_ROAD_SPEED, copy_of: Some("A") },
    Record { name: "val-oval", summary: "validation: an oval with tube borders", geometry: shape_val_oval, appearance: look_val_oval, desired_speed: OFF_ROAD_SPEED, copy_of: None },
    Record { name: "val-ruts", summary: "validation: a rutted dirt course", geometry: shape_val_ruts, appearance: look_val_ruts, desired_speed: OFF_ROAD_SPEED, copy_of: None },
    Record { name: "val-lane", summary: "validation: a narrow tarmac lane, an open course", geometry: zigzag_val, appearance: look_val_lane, desired_speed: ON_ROAD_SPEED, copy_of: None },
    Record { name: "val-sim", summary: "validation: another simulator's palette", geometry: shape_val_sim, appearance: look_val_sim, desired_speed: OFF_ROAD_SPEED, copy_of: None },
];

/// The presets' names, in order.
pub fn presets() -> Vec<&'static str> {
    RECORDS.iter().map(|r| r.name).collect()
}

/// The record of a preset.
pub fn record(name: &str) -> Result<&'static Record> {
    RECORDS
        .iter()
        .find(|r| r.name == name)
        .ok_or_else(|| Error::config("track preset", format!("unknown preset '{name}'; expected one of {}", presets().join(", "))))
}

pub fn preset(name: &str) -> Result<Track> {
    record(name)?.build()
}

/// A track by name: a preset, or `random:SEED` (`Track.random(SEED)` at its defaults).
pub fn named(name: &str) -> Result<Track> {
    if let Some(seed) = name.strip_prefix("random:") {
        let seed: u64 = seed
            .parse()
            .map_err(|_| Error::config("track", format!("'{name}': expected random:SEED with an integer seed >= 0")))?;
        return random(seed, RANDOM_LENGTH, RANDOM_WIDTH);
    }
    record(name).map_err(|_| Error::config("track", format!("unknown track '{name}'; expected one of {} or random:SEED", presets().join(", "))))?.build()
}

/// The defaults of `random:SEED`.
pub const RANDOM_LENGTH: f32 = 120.0;
pub const RANDOM_WIDTH: f32 = 3.0;

fn shape_a(name: &str) -> Result<Track> {
    random_shape(A_SEED, 170.0, 1.5, 0.2, name)
}

fn shape_b(name: &str) -> Result<Track> {
    oval(70.0, 7.0, 1.5, name)
}

/// Track A's look: the default look ([`Appearance::default`]).
fn look_a() -> Appearance {
    Appearance::default()
}

/// Another dirt and grass, another sun, the same border kind.
fn look_b() -> Appearance {
    Appearance {
        track_colour: [0.55, 0.45, 0.33],
        ground_colour: [0.33, 0.45, 0.20],
        sun_azimuth: 2.6,
        sun_elevation: 0.7,
        brightness: 1.1,
        tree_shadows: 0.12,
        texture_seed: 23,
        ..look_a()
    }
}

/// Tarmac, white tape, low late-afternoon sun.
fn look_c() -> Appearance {
    Appearance {
        surface: Surface::Tarmac,
        border: Border::Lines,
        track_colour: [0.30, 0.30, 0.32],
        ground_colour: [0.36, 0.34, 0.30],
        sun_azimuth: -0.4,
        sun_elevation: 0.22,
        brightness: 0.85,
        tint: [1.0, 0.8, 0.6],
        tree_shadows: 0.2,
        border_size: 0.05,
        texture_seed: 37,
        ..look_a()
    }
}

/// D and E are B and A as another simulator draws them (the paper's Gazebo copies): the same
/// geometry and border kind (so the true costmap is the same), under flat shading with no
/// texture, shadows or camera noise, an overhead sun, a uniform `sky`, and their own palette
/// and tube colour.
fn other_simulator(original: Appearance, track: [f32; 3], ground: [f32; 3], sky: [f32; 3], tubes: [f32; 3], brightness: f32) -> Appearance {
    Appearance {
        flat: true,
        camera_noise: 0.0,
        tree_shadows: 0.0,
        track_colour: track,
        ground_colour: ground,
        sun_azimuth: 0.0,
        sun_elevation: 1.45,
        brightness,
        sky_top: sky,
        sky_low: sky,
        tube_colour: tubes,
        ..original
    }
}

fn look_d() -> Appearance {
    other_simulator(look_b(), [0.80, 0.68, 0.47], [0.30, 0.68, 0.22], [0.58, 0.62, 0.68], [0.16, 0.20, 0.58], 1.2)
}

fn look_e() -> Appearance {
    other_simulator(look_a(), [0.72, 0.43, 0.24], [0.16, 0.50, 0.42], [0.86, 0.86, 0.80], [0.58, 0.10, 0.08], 1.15)
}

fn shape_val_oval(name: &str) -> Result<Track> {
    oval(90.0, 9.0, 1.5, name)
}

fn shape_val_ruts(name: &str) -> Result<Track> {
    random_shape(3030, 140.0, 1.4, 0.15, name)
}

fn shape_val_sim(name: &str) -> Result<Track> {
    random_shape(4040, 150.0, 1.5, 0.0, name)
}

/// Drier dirt and darker grass than B's, a low sun from the side, grey tubes.
fn look_val_oval() -> Appearance {
    Appearance {
        track_colour: [0.60, 0.50, 0.38],
        ground_colour: [0.22, 0.35, 0.14],
        sun_azimuth: 1.3,
        sun_elevation: 0.5,
        brightness: 0.95,
        tree_shadows: 0.25,
        tube_colour: [0.22, 0.22, 0.24],
        texture_seed: 51,
        ..look_a()
    }
}

/// Pale dirt with ruts twice A's depth, bordered by the grass alone, under patchy shade.
fn look_val_ruts() -> Appearance {
    Appearance {
        border: Border::None,
        track_colour: [0.64, 0.54, 0.42],
        ground_colour: [0.36, 0.42, 0.22],
        sun_azimuth: -1.1,
        sun_elevation: 0.8,
        brightness: 1.05,
        tree_shadows: 0.4,
        rut_depth: 0.4,
        texture_seed: 67,
        ..look_a()
    }
}

/// Dark tarmac with yellow paint at dusk.
fn look_val_lane() -> Appearance {
    Appearance {
        surface: Surface::Tarmac,
        border: Border::Lines,
        track_colour: [0.24, 0.24, 0.26],
        ground_colour: [0.30, 0.36, 0.24],
        sun_azimuth: 2.1,
        sun_elevation: 0.3,
        brightness: 0.9,
        tint: [1.0, 0.9, 0.8],
        tree_shadows: 0.15,
        border_size: 0.06,
        line_colour: [0.90, 0.80, 0.25],
        texture_seed: 71,
        ..look_a()
    }
}

/// Another simulator's flat shading in a palette of its own: sand, bright grass, green tubes.
fn look_val_sim() -> Appearance {
    other_simulator(look_a(), [0.66, 0.58, 0.44], [0.44, 0.60, 0.18], [0.70, 0.78, 0.92], [0.10, 0.45, 0.20], 1.1)
}

/// The validation's narrow lane: alternating turns every 7 m, wider swings than C's.
fn zigzag_val(name: &str) -> Result<Track> {
    let pts: Vec<[f64; 2]> = (0..=6)
        .map(|i| {
            let y = match i {
                0 | 6 => 0.0,
                i if i % 2 == 1 => -1.5,
                _ => 1.5,
            };
            [7.0 * i as f64, y]
        })
        .collect();
    Track::from_control_points(name, &pts, false, |_| 0.85)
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
    let mut track = random_shape(seed, length, 0.5 * width, 0.0, &format!("random-{seed}"))?;
    track.set_appearance(Appearance::random(seed));
    track.set_desired_speed(OFF_ROAD_SPEED)?;
    Ok(track)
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
