//! Track geometry: a smooth centre line (a centripetal Catmull-Rom spline through control
//! points, resampled uniformly in arc length) with a width profile, closed or open.
//!
//! What the rest of the pipeline asks of it: the centre line with arc length, the borders,
//! the signed distance to the border, progress along the centre line, and a metric costmap in
//! the AutoRally convention (0 on the centre line, 1 on the border, above 1 off the track).

use rayon::prelude::*;

use super::appearance::Appearance;
use crate::costmap::WorldMap;
use crate::error::{Error, Result};

mod index;
use index::{bounds, Grid};
pub use index::MAX_INDEX_CELLS;

/// The desired speed of a track without a record: the paper's off-road v_d (m/s), which the
/// presets' records name `OFF_ROAD_SPEED`.
pub const DEFAULT_DESIRED_SPEED: f32 = 5.0;

/// Bounds on a track, so that its samples and index stay within memory: 50 km of centre line
/// is a million samples.
pub const MAX_LENGTH: f64 = 50_000.0;
pub const MAX_COORDINATE: f64 = 1e6;
pub const MAX_CONTROL_POINTS: usize = 20_000;
/// The most cells of a world map (64 MiB of f32).
pub const MAX_MAP_CELLS: usize = 1 << 24;

/// Spacing of the resampled centre line (m).
const DS: f32 = 0.05;

/// Where a point lies relative to the track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackPoint {
    /// Arc length of the nearest centre-line point (m), in [0, length).
    pub s: f32,
    /// Signed offset from the centre line (m), positive to the left of the driving direction.
    pub lateral: f32,
    /// Half the track width at `s` (m).
    pub half_width: f32,
    /// Heading of the centre line at `s` (rad).
    pub heading: f32,
}

impl TrackPoint {
    /// Distance to the nearer border (m): positive on the track, negative off it.
    pub fn signed_distance(&self) -> f32 {
        self.half_width - self.lateral.abs()
    }
    /// The AutoRally costmap value: 0 on the centre line, 1 on the border, above 1 off it.
    pub fn cost(&self) -> f32 {
        self.lateral.abs() / self.half_width
    }
}

#[derive(Clone, Debug)]
pub struct Track {
    name: String,
    /// How it looks, and the desired speed on it: a preset's record, else A's look at
    /// [`DEFAULT_DESIRED_SPEED`].
    appearance: Appearance,
    desired_speed: f32,
    closed: bool,
    length: f32,
    centre: Vec<[f32; 2]>,
    heading: Vec<f32>,
    half_width: Vec<f32>,
    index: Grid,
}

/// Centripetal Catmull-Rom point between p1 and p2 at u in [0, 1].
fn catmull_rom(p: [[f64; 2]; 4], u: f64) -> [f64; 2] {
    let d = |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt().powf(0.5).max(1e-9);
    let t0 = 0.0;
    let t1 = t0 + d(p[0], p[1]);
    let t2 = t1 + d(p[1], p[2]);
    let t3 = t2 + d(p[2], p[3]);
    let t = t1 + u * (t2 - t1);
    let lerp = |a: [f64; 2], b: [f64; 2], ta: f64, tb: f64| -> [f64; 2] {
        let w = (t - ta) / (tb - ta);
        [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])]
    };
    let a1 = lerp(p[0], p[1], t0, t1);
    let a2 = lerp(p[1], p[2], t1, t2);
    let a3 = lerp(p[2], p[3], t2, t3);
    let b1 = lerp(a1, a2, t0, t2);
    let b2 = lerp(a2, a3, t1, t3);
    lerp(b1, b2, t1, t2)
}

impl Track {
    /// The centre-line index's (columns, rows): bounded by [`MAX_INDEX_CELLS`].
    #[doc(hidden)] // for rust/tests
    pub fn index_shape(&self) -> (usize, usize) {
        (self.index.cols, self.index.rows)
    }


    /// A track through `control` points (m), closed into a loop or open, with the half width
    /// given as a function of the arc-length fraction in [0, 1).
    pub fn from_control_points(name: &str, control: &[[f64; 2]], closed: bool, half_width: impl Fn(f32) -> f32) -> Result<Self> {
        let n = control.len();
        if n < if closed { 3 } else { 2 } {
            return Err(Error::config("track", format!("needs at least {} control points, got {n}", if closed { 3 } else { 2 })));
        }
        if control.iter().flatten().any(|v| !(v.is_finite() && v.abs() <= MAX_COORDINATE)) {
            return Err(Error::config("track", format!("control points must be finite and within +-{MAX_COORDINATE} m")));
        }
        if n > MAX_CONTROL_POINTS {
            return Err(Error::config("track", format!("at most {MAX_CONTROL_POINTS} control points, got {n}")));
        }
        // Dense spline samples.
        let at = |i: isize| -> [f64; 2] {
            if closed {
                control[i.rem_euclid(n as isize) as usize]
            } else if i < 0 {
                // Reflect the first and last points so the ends have a natural tangent.
                let (a, b) = (control[0], control[1]);
                [2.0 * a[0] - b[0], 2.0 * a[1] - b[1]]
            } else if i as usize >= n {
                let (a, b) = (control[n - 1], control[n - 2]);
                [2.0 * a[0] - b[0], 2.0 * a[1] - b[1]]
            } else {
                control[i as usize]
            }
        };
        let segments = if closed { n } else { n - 1 };
        let per = 200;
        let mut dense: Vec<[f64; 2]> = Vec::with_capacity(segments * per + 1);
        for seg in 0..segments as isize {
            let p = [at(seg - 1), at(seg), at(seg + 1), at(seg + 2)];
            for k in 0..per {
                dense.push(catmull_rom(p, k as f64 / per as f64));
            }
        }
        dense.push(if closed { dense[0] } else { control[n - 1] });
        // Resample uniformly in arc length.
        let mut cum = vec![0.0f64; dense.len()];
        for i in 1..dense.len() {
            cum[i] = cum[i - 1] + ((dense[i][0] - dense[i - 1][0]).powi(2) + (dense[i][1] - dense[i - 1][1]).powi(2)).sqrt();
        }
        let length = *cum.last().unwrap();
        if length < 1.0 {
            return Err(Error::config("track", format!("is too short ({length:.2} m)")));
        }
        if length.is_nan() || length > MAX_LENGTH {
            return Err(Error::config("track", format!("is {length:.0} m long; at most {MAX_LENGTH} m (one centre-line sample per {DS} m)")));
        }
        let count = (length / DS as f64).round() as usize;
        let step = length / count as f64;
        let samples = if closed { count } else { count + 1 };
        let mut centre = Vec::with_capacity(samples);
        let mut j = 0;
        for k in 0..samples {
            let s = k as f64 * step;
            while j + 2 < cum.len() && cum[j + 1] < s {
                j += 1;
            }
            let w = ((s - cum[j]) / (cum[j + 1] - cum[j]).max(1e-12)).clamp(0.0, 1.0);
            centre.push([(dense[j][0] + w * (dense[j + 1][0] - dense[j][0])) as f32, (dense[j][1] + w * (dense[j + 1][1] - dense[j][1])) as f32]);
        }
        let m = centre.len();
        let heading: Vec<f32> = (0..m)
            .map(|i| {
                let (a, b) = if closed {
                    (centre[(i + m - 1) % m], centre[(i + 1) % m])
                } else {
                    (centre[i.saturating_sub(1)], centre[(i + 1).min(m - 1)])
                };
                (b[1] - a[1]).atan2(b[0] - a[0])
            })
            .collect();
        let half: Vec<f32> = (0..m).map(|i| half_width(i as f32 / m as f32)).collect();
        if half.iter().any(|h| !(h.is_finite() && *h > 0.05)) {
            return Err(Error::config("track width", "the half width must be finite and above 5 cm everywhere"));
        }
        let index = Grid::new(&centre);
        Ok(Track {
            name: name.to_string(),
            appearance: Appearance::default(),
            desired_speed: DEFAULT_DESIRED_SPEED,
            closed,
            length: length as f32,
            centre,
            heading,
            half_width: half,
            index,
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn set_name(&mut self, name: &str) {
        self.name = name.to_string();
    }
    pub fn appearance(&self) -> &Appearance {
        &self.appearance
    }
    pub fn set_appearance(&mut self, appearance: Appearance) {
        self.appearance = appearance;
    }
    /// The desired speed v_d on this track (m/s).
    pub fn desired_speed(&self) -> f32 {
        self.desired_speed
    }
    pub fn set_desired_speed(&mut self, speed: f32) -> Result<()> {
        if !(speed.is_finite() && speed > 0.0 && speed <= 30.0) {
            return Err(Error::config("desired_speed", format!("must be in (0, 30] m/s, got {speed}")));
        }
        self.desired_speed = speed;
        Ok(())
    }
    pub fn closed(&self) -> bool {
        self.closed
    }
    /// Centre-line length (m).
    pub fn length(&self) -> f32 {
        self.length
    }
    /// Centre-line samples, 5 cm apart in arc length.
    pub fn centre(&self) -> &[[f32; 2]] {
        &self.centre
    }
    pub fn headings(&self) -> &[f32] {
        &self.heading
    }
    pub fn half_widths(&self) -> &[f32] {
        &self.half_width
    }
    /// Arc length of sample i.
    pub fn arc_length(&self, i: usize) -> f32 {
        i as f32 * self.length / if self.closed { self.centre.len() } else { self.centre.len() - 1 } as f32
    }

    /// The box (lower, upper corners) around the centre line, each sample `i` padded by
    /// `pad(i)` m: the one bounding box of the track's grids and maps.
    pub fn bounds(&self, pad: impl Fn(usize) -> f32) -> ([f32; 2], [f32; 2]) {
        bounds(&self.centre, pad)
    }

    /// The left and right borders, one point per centre-line sample.
    pub fn borders(&self) -> (Vec<[f32; 2]>, Vec<[f32; 2]>) {
        let side = |sign: f32| {
            self.centre
                .iter()
                .zip(&self.heading)
                .zip(&self.half_width)
                .map(|((c, h), w)| [c[0] - sign * w * h.sin(), c[1] + sign * w * h.cos()])
                .collect()
        };
        (side(1.0), side(-1.0))
    }

    /// Where `p` lies relative to the track: the nearest centre-line point, refined onto the
    /// segments beside it.
    pub fn locate(&self, p: [f32; 2]) -> TrackPoint {
        let m = self.centre.len();
        let Some(i) = self.index.nearest(&self.centre, p) else {
            return self.locate_far(p);
        };
        // Project onto the segments before and after sample i; keep the closer foot.
        let mut best = (f32::INFINITY, 0.0f32, 0.0f32, i, 0.0f32); // (d2, along, lateral, i, frac)
        for (a, b) in [(i as isize - 1, i as isize), (i as isize, i as isize + 1)] {
            let (a, b) = if self.closed {
                (a.rem_euclid(m as isize) as usize, b.rem_euclid(m as isize) as usize)
            } else if a < 0 || b as usize >= m {
                continue;
            } else {
                (a as usize, b as usize)
            };
            let (pa, pb) = (self.centre[a], self.centre[b]);
            let (dx, dy) = (pb[0] - pa[0], pb[1] - pa[1]);
            let len2 = (dx * dx + dy * dy).max(1e-12);
            let mut w = ((p[0] - pa[0]) * dx + (p[1] - pa[1]) * dy) / len2;
            // An open course continues straight past its ends.
            let at_end = !self.closed && ((a == 0 && w < 0.0) || (b == m - 1 && w > 1.0));
            if !at_end {
                w = w.clamp(0.0, 1.0);
            }
            let (fx, fy) = (pa[0] + w * dx, pa[1] + w * dy);
            let lateral = (dx * (p[1] - pa[1]) - dy * (p[0] - pa[0])) / len2.sqrt();
            let d2 = (p[0] - fx).powi(2) + (p[1] - fy).powi(2);
            let d2 = if at_end { lateral * lateral } else { d2 };
            if d2 < best.0 {
                best = (d2, w, lateral, a, w.clamp(0.0, 1.0));
            }
        }
        let (_, _, lateral, a, frac) = best;
        let b = if self.closed { (a + 1) % m } else { (a + 1).min(m - 1) };
        let s = self.arc_length(a) + frac * self.length / if self.closed { m } else { m - 1 } as f32;
        // A loop wraps at the start line; an open course runs from 0 to its length.
        let s = if self.closed { s % self.length } else { s.min(self.length) };
        let half_width = self.half_width[a] + frac * (self.half_width[b] - self.half_width[a]);
        TrackPoint { s, lateral, half_width, heading: self.heading[a] }
    }

    /// `locate` for a point far from the track (or NaN): a scan of every sample and the
    /// projection in f64, so that a point a light year away is reported as that far off the
    /// track (lateral saturates at the largest f32), never on the centre line.
    fn locate_far(&self, p: [f32; 2]) -> TrackPoint {
        let m = self.centre.len();
        let (px, py) = (p[0] as f64, p[1] as f64);
        let d2 = |q: [f32; 2]| (q[0] as f64 - px).powi(2) + (q[1] as f64 - py).powi(2);
        let i = (0..m).min_by(|&a, &b| d2(self.centre[a]).total_cmp(&d2(self.centre[b]))).unwrap_or(0);
        let (a, b) = if self.closed || i + 1 < m { (i, (i + 1) % m) } else { (i - 1, i) };
        let (pa, pb) = (self.centre[a], self.centre[b]);
        let cross = (pb[0] - pa[0]) as f64 * (py - pa[1] as f64) - (pb[1] - pa[1]) as f64 * (px - pa[0] as f64);
        // The distance to the nearest centre-line sample, on the side the point lies.
        let dist = d2(self.centre[i]).sqrt();
        let lateral = if dist.is_nan() { f32::MAX } else { (dist.min(f32::MAX as f64) as f32).copysign(cross as f32) };
        TrackPoint { s: self.arc_length(i), lateral, half_width: self.half_width[i], heading: self.heading[i] }
    }

    /// The AutoRally world costmap on a grid of `resolution` m covering the track with
    /// `margin` m around it.
    pub fn world_map(&self, resolution: f32, margin: f32) -> Result<WorldMap> {
        crate::error::check_positive("resolution", resolution)?;
        crate::error::check_range("margin", margin, 0.0, 1000.0)?;
        let (lo, hi) = self.bounds(|i| self.half_width[i]);
        let origin = [lo[0] - margin, lo[1] - margin];
        let cols = ((hi[0] + margin - origin[0]) / resolution).ceil() as usize + 1;
        let rows = ((hi[1] + margin - origin[1]) / resolution).ceil() as usize + 1;
        if cols.saturating_mul(rows) > MAX_MAP_CELLS {
            return Err(Error::config(
                "world map",
                format!("{rows}x{cols} cells is too many (at most {MAX_MAP_CELLS}, {} MB); use a coarser resolution", (MAX_MAP_CELLS * 4) >> 20),
            ));
        }
        let mut data = vec![0.0f32; rows * cols];
        data.par_chunks_mut(cols).enumerate().for_each(|(j, row)| {
            for (i, v) in row.iter_mut().enumerate() {
                *v = self.locate([origin[0] + i as f32 * resolution, origin[1] + j as f32 * resolution]).cost();
            }
        });
        WorldMap::new(data, rows, cols, origin, resolution)
    }

    /// The smallest distance (m) between two centre-line points that are more than
    /// `min_gap` m apart along the track: twice that must exceed the track width, or the track
    /// overlaps itself.
    pub fn closest_approach(&self, min_gap: f32) -> f32 {
        let m = self.centre.len();
        let skip = (min_gap / (self.length / m as f32)) as usize;
        (0..m)
            .into_par_iter()
            .map(|i| {
                let p = self.centre[i];
                let mut best = f32::INFINITY;
                for (j, q) in self.centre.iter().enumerate() {
                    let gap = if self.closed { i.abs_diff(j).min(m - i.abs_diff(j)) } else { i.abs_diff(j) };
                    if gap > skip {
                        best = best.min(((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt());
                    }
                }
                best
            })
            .reduce(|| f32::INFINITY, f32::min)
    }

    /// Largest curvature (1/m) of the centre line.
    pub fn max_curvature(&self) -> f32 {
        let m = self.heading.len();
        let ds = self.length / m as f32;
        (1..m)
            .chain(if self.closed { Some(0) } else { None })
            .map(|i| {
                let d = self.heading[i] - self.heading[(i + m - 1) % m];
                let d = (d + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI;
                (d / ds).abs()
            })
            .fold(0.0, f32::max)
    }
}
