//! Image mode: the costmap's value under the car, summed over the horizon. The cost a learned
//! (continuous) costmap is fitted to: unlike [`super::ImageCrashCost`], which reads a
//! threshold, every pixel's value counts, so the cost is linear in the costmap and its
//! gradient per pixel is the rollouts' visitation ([`crate::mppi::visitation`]).

use crate::simd::{f32x8, gather, Simd};

use super::footprint::{self, Footprint};
use super::pixels::{axes, homogeneous, homogeneous_pixel, view_lanes};
use super::{lanes_on_every_path, CostContext, CostTerm, Mode};
use crate::dynamics::{Control, Lanes, State, LANES, X, Y, YAW};
use crate::error::{check_non_negative, Error, Result};
use crate::math;

/// `coeff` times the mean costmap value over the checked points, at every step: the reference
/// point alone, or the car's outline with a footprint. A checked point the camera cannot see
/// reads `outside_cost`, as if it were a pixel of that value.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageCost {
    pub coeff: f32,
    /// The value of every point out of view (in the costmap's units).
    pub outside_cost: f32,
    /// The car's outline; `None` checks the reference point alone.
    pub footprint: Option<Footprint>,
}

impl Default for ImageCost {
    fn default() -> Self {
        Self { coeff: 1.0, outside_cost: 0.0, footprint: None }
    }
}

impl ImageCost {
    pub fn validate(&self) -> Result<()> {
        check_non_negative("image cost coeff", self.coeff)?;
        if !self.outside_cost.is_finite() {
            return Err(Error::config("outside_cost", format!("must be finite, got {}", self.outside_cost)));
        }
        Ok(())
    }

    /// The number of checked points per step.
    pub fn points(&self) -> usize {
        footprint::points(self.footprint.as_ref())
    }
}

impl CostTerm for ImageCost {
    fn name(&self) -> &'static str {
        "ImageCost"
    }

    fn mode(&self) -> Mode {
        Mode::Image
    }

    #[inline]
    fn rollout_cost(&self, ctx: &CostContext<'_>, states: &[State], _: &[Control]) -> f32 {
        let (Some(projection), Some(costmap)) = (ctx.projection, ctx.costmap) else { return 0.0 };
        let scale = self.coeff / self.points() as f32;
        let value = |h: [f32; 3]| homogeneous_pixel(&projection, h).map_or(self.outside_cost, |(u, v)| costmap.data()[costmap.index(u, v)]);
        let mut total = 0.0;
        for s in states {
            let base = homogeneous(&projection.rows, s[X], s[Y]);
            let step = match &self.footprint {
                Some(f) => {
                    let (sn, cs) = math::sin_cos(s[YAW]);
                    let (fwd, left) = axes(&projection.rows, sn, cs);
                    f.outline(base, fwd, left).iter().fold(0.0, |sum, h| sum + value(*h))
                }
                None => value(base),
            };
            total += step * scale;
        }
        total
    }

    lanes_on_every_path!(ImageCost);
}

impl ImageCost {
    #[inline(always)]
    fn lanes(&self, simd: Simd, ctx: &CostContext<'_>, states: &[[Lanes; 7]], controls: &[[Lanes; 2]]) -> Lanes {
        let (Some(projection), Some(costmap)) = (ctx.projection, ctx.costmap) else { return [0.0; LANES] };
        if costmap.data().len() > 1 << 24 {
            // Past 2^24 pixels the vector index is inexact: price lane by lane.
            return super::scalar_lanes(self, ctx, states, controls);
        }
        let rows = projection.rows.map(|r| r.map(f32x8::splat));
        let size = [f32x8::splat(projection.width), f32x8::splat(projection.height)];
        let stride = f32x8::splat(costmap.width() as f32);
        let (outside, scale) = (f32x8::splat(self.outside_cost), f32x8::splat(self.coeff / self.points() as f32));
        // The gather reads pixel (0, 0) for lanes out of view, which read `outside_cost` instead.
        // (A function, not a closure: one the compiler leaves out of line runs on the baseline path.)
        #[inline(always)]
        fn value(simd: Simd, data: &[f32], hp: [f32x8; 3], size: [f32x8; 2], stride: f32x8, outside: f32x8) -> f32x8 {
            let (inside, index) = view_lanes(hp, size, stride);
            inside.select(f32x8::from(gather(simd, data, index)), outside)
        }
        let data = costmap.data();
        let mut total = f32x8::ZERO;
        for s in states {
            let (x, y) = (f32x8::from(s[X]), f32x8::from(s[Y]));
            let base = homogeneous(&rows, x, y);
            let step = match &self.footprint {
                Some(f) => {
                    let (sn, cs) = math::sin_cos(f32x8::from(s[YAW]));
                    let (fwd, left) = axes(&rows, sn, cs);
                    f.outline(base, fwd, left).iter().fold(f32x8::ZERO, |sum, h| sum + value(simd, data, *h, size, stride, outside))
                }
                None => value(simd, data, base, size, stride, outside),
            };
            total += step * scale;
        }
        total.to_array()
    }
}
