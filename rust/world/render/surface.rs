//! The track rasterised for the renderer's per-pixel lookups.
//!
//! A dense 5 cm raster holding, per cell, the nearest centre-line sample: one load per ground
//! point in the hot loop. `Track::locate`'s 1 m buckets answer exact queries with a ring
//! search, several times the cost per pixel, so the renderer keeps this raster over the same
//! centre-line samples (and the same bounding box, `Track::bounds`).

use rayon::prelude::*;

use super::super::track::Track;
use crate::error::{Error, Result};

/// The most raster cells (with the baked colours, 8 bytes each: 400 MB), about a 1.4 km
/// square at 5 cm.
pub(super) const MAX_CELLS: usize = 50_000_000;

/// The track rasterised for fast lookups: per 5 cm cell, the nearest centre-line sample
/// within `band` m of the track (or none).
#[derive(Clone, Debug)]
pub struct SurfaceGrid {
    pub(super) origin: [f32; 2],
    pub(super) res: f32,
    pub(super) cols: usize,
    pub(super) rows: usize,
    pub(super) nearest: Vec<u32>,
    /// Per centre-line sample, packed in one cache-friendly record:
    /// [x, y, cos heading, sin heading, arc length, half width].
    pub(super) samples: Vec<[f32; 6]>,
}

/// What the ground is at a point.
#[derive(Clone, Copy, Debug)]
pub struct Spot {
    /// Signed distance to the border (m), positive on the track.
    pub d: f32,
    pub(super) lateral: f32,
    pub(super) s: f32,
    /// Unit vector pointing away from the track centre, across the nearer border.
    pub(super) outward: [f32; 2],
}

impl SurfaceGrid {
    #[doc(hidden)]
    pub fn new(track: &Track, band: f32, res: f32) -> Result<Self> {
        let centre = track.centre().to_vec();
        let max_hw = track.half_widths().iter().copied().fold(0.0, f32::max);
        let reach = max_hw + band;
        let (lo, hi) = track.bounds(|_| reach);
        let (fc, fr) = (((hi[0] - lo[0]) / res) as f64 + 2.0, ((hi[1] - lo[1]) / res) as f64 + 2.0);
        let cells = fc * fr;
        if cells.is_nan() || cells > MAX_CELLS as f64 {
            return Err(Error::config(
                "track",
                format!("too large to render: its {res} m raster would take {:.0} cells ({:.1} GB with the baked colours); at most {MAX_CELLS}", fc * fr, fc * fr * 8.0 / 1e9),
            ));
        }
        let (cols, rows) = (fc as usize, fr as usize);
        let mut by_y: Vec<u32> = (0..centre.len() as u32).collect();
        by_y.sort_by(|a, b| centre[*a as usize][1].total_cmp(&centre[*b as usize][1]));
        let ys: Vec<f32> = by_y.iter().map(|i| centre[*i as usize][1]).collect();
        let mut nearest = vec![u32::MAX; rows * cols];
        nearest.par_chunks_mut(cols).enumerate().for_each(|(j, row)| {
            let y = lo[1] + j as f32 * res;
            let mut best = vec![reach * reach; cols];
            let first = ys.partition_point(|v| *v < y - reach);
            for k in first..ys.len() {
                if ys[k] > y + reach {
                    break;
                }
                let i = by_y[k];
                let c = centre[i as usize];
                let dy2 = (c[1] - y).powi(2);
                let half = (reach * reach - dy2).max(0.0).sqrt();
                let c_lo = (((c[0] - half - lo[0]) / res).floor().max(0.0)) as usize;
                let c_hi = ((((c[0] + half - lo[0]) / res).ceil()) as usize).min(cols - 1);
                for col in c_lo..=c_hi {
                    let x = lo[0] + col as f32 * res;
                    let d2 = (x - c[0]).powi(2) + dy2;
                    if d2 < best[col] {
                        best[col] = d2;
                        row[col] = i;
                    }
                }
            }
        });
        let samples = (0..centre.len())
            .map(|i| {
                let h = track.headings()[i];
                [centre[i][0], centre[i][1], h.cos(), h.sin(), track.arc_length(i), track.half_widths()[i]]
            })
            .collect();
        Ok(SurfaceGrid { origin: lo, res, cols, rows, nearest, samples })
    }

    #[inline]
    #[doc(hidden)] // for rust/tests
    pub fn query(&self, x: f32, y: f32) -> Option<Spot> {
        let inv = 1.0 / self.res; // a constant: the division folds away
        let c = ((x - self.origin[0]) * inv + 0.5) as isize;
        let r = ((y - self.origin[1]) * inv + 0.5) as isize;
        if c < 0 || r < 0 || c >= self.cols as isize || r >= self.rows as isize {
            return None;
        }
        let i = self.nearest[r as usize * self.cols + c as usize];
        if i == u32::MAX {
            return None;
        }
        let i = i as usize;
        let [px, py, tx, ty, s0, hw] = self.samples[i];
        let (p, t) = ([px, py], [tx, ty]);
        let (dx, dy) = (x - p[0], y - p[1]);
        let lateral = -dx * t[1] + dy * t[0];
        let side = if lateral >= 0.0 { 1.0 } else { -1.0 };
        Some(Spot {
            d: hw - lateral.abs(),
            lateral,
            s: s0 + dx * t[0] + dy * t[1],
            outward: [-t[1] * side, t[0] * side],
        })
    }
}
