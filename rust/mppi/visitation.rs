//! The visitation: where a set of weighted trajectories puts the car in the costmap. The
//! planner's (its last iteration's rollouts, weighted as MPPI weighed them) minus the
//! expert's (the demonstration's next steps) is MaxEnt IRL's gradient per pixel of the cost
//! that [`super::ImageCost`] charges; both count the same checked points, through the same
//! arithmetic as the term's pricing ([`super::cost`]'s `pixels`), so a pixel's count is
//! exactly how often the term read it.

use rayon::prelude::*;

use super::cost::pixels::{axes, homogeneous, view_lanes};
use super::cost::{footprint, Footprint};
use crate::camera::Projection;
use crate::dynamics::{Lanes, LANES};
use crate::error::{Error, Result};
use crate::math;
use crate::simd::{f32x8, Simd};

/// Partial maps, each of a fixed share of the trajectories. Fixed, so that the summation order, and
/// hence every bit, does not depend on the number of threads.
const CHUNKS: usize = 4;

/// The lightest trajectory [`visitation`] counts when not told: a normalised weight of 1e-6
/// (with MPPI's 2048 rollouts at most 0.2 % of the mass). Most of the planner's rollouts weigh
/// far less, and leaving them out is most of the visitation's speed.
pub const MIN_WEIGHT: f32 = 1e-6;

/// Packs `paths.len() / horizon` trajectories of (x, y, yaw) steps, trajectory-major, into
/// groups of [`LANES`] ([`visitation`]'s layout), padding with zeros; gives the groups.
pub fn groups_of(paths: &[[f32; 3]], horizon: usize) -> Vec<[Lanes; 3]> {
    let n = paths.len().checked_div(horizon).unwrap_or(0);
    let mut out = vec![[[0.0; LANES]; 3]; n.div_ceil(LANES) * horizon];
    for (k, path) in paths.chunks_exact(horizon.max(1)).enumerate() {
        let (g, l) = (k / LANES, k % LANES);
        for (t, p) in path.iter().enumerate() {
            for c in 0..3 {
                out[g * horizon + t][c][l] = p[c];
            }
        }
    }
    out
}

/// An (height, width) row-major map of visits, and the visits no pixel holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Visitation {
    pub width: usize,
    pub height: usize,
    /// Per pixel, the sum over trajectories k, steps t and checked points of w_k / points.
    pub map: Vec<f32>,
    /// The same sum over the points the camera cannot see.
    pub outside: f32,
    /// The weight of the trajectories left out for weighing less than `min_weight`.
    pub skipped: f32,
}

/// The visitation of `groups.len() * LANES` trajectories of `horizon` steps each, trajectory k
/// weighing `weights[k]` (0 for padding). `groups[g][t]` is step t of group g. Trajectories
/// lighter than `min_weight` are left out and their weight reported as `skipped`. Per step,
/// the checked points are the reference point, or the footprint's outline, each counting
/// 1 / points: so `map` and `outside` sum to horizon * (sum of the weights kept). `simd` is the
/// path it runs on (every path gives the same bits).
pub fn visitation(simd: Simd, projection: &Projection, footprint: Option<&Footprint>, groups: &[[Lanes; 3]], horizon: usize, weights: &[f32], min_weight: f32) -> Result<Visitation> {
    if horizon == 0 || groups.len() % horizon != 0 || weights.len() != groups.len() / horizon * LANES {
        return Err(Error::config("weights", format!("{} weights for {} steps of {horizon}", weights.len(), groups.len())));
    }
    if !(min_weight.is_finite() && min_weight >= 0.0) {
        return Err(Error::config("min_weight", format!("must be a finite number >= 0, got {min_weight}")));
    }
    if let Some(w) = weights.iter().find(|w| !(w.is_finite() && **w >= 0.0)) {
        return Err(Error::config("weights", format!("must be finite and >= 0, got {w}")));
    }
    let (width, height) = (projection.width as usize, projection.height as usize);
    if width * height > 1 << 24 {
        return Err(Error::config("camera", format!("the visitation counts at most 2^24 pixels, got {width} x {height}")));
    }
    let points = footprint::points(footprint);
    let group_count = groups.len() / horizon;
    // A fixed number of contiguous chunks, each counted into a map of its own, the maps then
    // added in chunk order: the same sums whatever the threads.
    let per_chunk = group_count.div_ceil(CHUNKS).max(1);
    let chunk = Chunk { projection, footprint, groups, horizon, weights, min_weight, points };
    let partials: Vec<(Vec<f32>, f32, f32)> = (0..CHUNKS)
        .into_par_iter()
        .map(|c| {
            let range = (c * per_chunk).min(group_count)..((c + 1) * per_chunk).min(group_count);
            let chunk = &chunk;
            crate::simd::multiversion!(simd, fn(chunk: &Chunk<'_>, range: std::ops::Range<usize>) -> (Vec<f32>, f32, f32) { chunk.count(range) })
        })
        .collect();
    let mut out = Visitation { width, height, map: vec![0.0; width * height], outside: 0.0, skipped: 0.0 };
    for (map, outside, skipped) in partials {
        if !map.is_empty() {
            out.map.iter_mut().zip(&map).for_each(|(a, b)| *a += b);
        }
        out.outside += outside;
        out.skipped += skipped;
    }
    Ok(out)
}

/// What every chunk reads.
struct Chunk<'a> {
    projection: &'a Projection,
    footprint: Option<&'a Footprint>,
    groups: &'a [[Lanes; 3]],
    horizon: usize,
    weights: &'a [f32],
    min_weight: f32,
    points: usize,
}

impl Chunk<'_> {
    /// The groups `range` counted into a map of their own (empty if none counts), with their
    /// weight out of view and their weight left out.
    #[inline(always)]
    fn count(&self, range: std::ops::Range<usize>) -> (Vec<f32>, f32, f32) {
        let p = self.projection;
        let (width, height) = (p.width as usize, p.height as usize);
        let rows = p.rows.map(|r| r.map(f32x8::splat));
        let view = View { rows, size: [f32x8::splat(p.width), f32x8::splat(p.height)], stride: f32x8::splat(p.width) };
        let mut map = Vec::new();
        let (mut outside, mut skipped) = (f32x8::ZERO, f32x8::ZERO);
        for g in range {
            let w = f32x8::from(<Lanes>::try_from(&self.weights[g * LANES..(g + 1) * LANES]).expect("LANES weights"));
            let kept = w.simd_ge(f32x8::splat(self.min_weight));
            skipped += kept.select(f32x8::ZERO, w);
            if kept.to_bitmask() == 0 {
                continue;
            }
            if map.is_empty() {
                map = vec![0.0; width * height];
            }
            let share = kept.select(w, f32x8::ZERO) / f32x8::splat(self.points as f32);
            for step in &self.groups[g * self.horizon..(g + 1) * self.horizon] {
                let (x, y) = (f32x8::from(step[0]), f32x8::from(step[1]));
                let base = homogeneous(&view.rows, x, y);
                match self.footprint {
                    Some(f) => {
                        let (sn, cs) = math::sin_cos(f32x8::from(step[2]));
                        let (fwd, left) = axes(&view.rows, sn, cs);
                        for h in f.outline(base, fwd, left) {
                            outside += view.add(h, share, &mut map);
                        }
                    }
                    None => outside += view.add(base, share, &mut map),
                }
            }
        }
        (map, outside.to_array().iter().sum(), skipped.to_array().iter().sum())
    }
}

/// The projection in eight lanes.
struct View {
    rows: [[f32x8; 4]; 3],
    size: [f32x8; 2],
    stride: f32x8,
}

impl View {
    /// Adds eight points (homogeneous pixels) to `map`, each lane its `share` (0 for lanes
    /// left out); gives their shares out of view. Branch-free: a lane out of view adds 0 to
    /// pixel 0.
    #[inline(always)]
    fn add(&self, hp: [f32x8; 3], share: f32x8, map: &mut [f32]) -> f32x8 {
        let (inside, index) = view_lanes(hp, self.size, self.stride);
        let seen = inside.select(share, f32x8::ZERO).to_array();
        for l in 0..LANES {
            // SAFETY: `view_lanes` gives indices below width * height (0 out of view), and
            // `map` holds width * height pixels.
            unsafe { *map.get_unchecked_mut(index[l] as usize) += seen[l] };
        }
        inside.select(f32x8::ZERO, share)
    }
}
