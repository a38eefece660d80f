//! Image mode: predicted positions, relative to the pose at which the image was taken, go
//! through the camera into the costmap; a high-cost pixel is a crash.

use wide::f32x8;

use super::memory::MAX_MEMORY;
use super::{crash_sum, crash_sum_lanes, CostContext, CostTerm, CostmapMemory, Footprint, Mode, Observation};
use crate::camera::Projection;
use crate::dynamics::{Control, Lanes, State, LANES, X, Y, YAW};
use crate::error::{check_non_negative, Error, Result};
use crate::math;

/// C_crash at every step where a checked point lands on a pixel at or above `threshold`. The
/// checked points are the reference point alone (the paper), or the car's outline with a
/// footprint. A checked point the camera cannot see costs `outside_cost / points`, so a step
/// entirely out of view costs `outside_cost` whatever the number of points; with `memory`,
/// such a point is first looked up in the newest of the last `memory` costmaps that saw it.
#[derive(Clone, Debug)]
pub struct ImageCrashCost {
    /// C_crash.
    pub coeff: f32,
    /// A pixel at or above this value is high cost (binary costmaps are 0 or 1).
    pub threshold: f32,
    /// The per-step cost of a step out of view (0 in the paper: what the camera cannot see is
    /// not penalised).
    pub outside_cost: f32,
    /// Once a rollout crashes, every later step pays C_crash too (AutoRally's crash flag).
    pub sticky: bool,
    /// The car's outline; `None` checks the reference point alone.
    pub footprint: Option<Footprint>,
    /// Earlier costmaps for points out of view: `CostmapMemory::new(n)` keeps the last n
    /// (0: the current one alone, as in the paper).
    pub memory: CostmapMemory,
}

impl Default for ImageCrashCost {
    fn default() -> Self {
        Self { coeff: 0.9, threshold: 0.5, outside_cost: 0.0, sticky: true, footprint: None, memory: CostmapMemory::new(0) }
    }
}

impl PartialEq for ImageCrashCost {
    fn eq(&self, other: &Self) -> bool {
        (self.coeff, self.threshold, self.outside_cost, self.sticky, self.footprint, self.memory.capacity())
            == (other.coeff, other.threshold, other.outside_cost, other.sticky, other.footprint, other.memory.capacity())
    }
}

impl ImageCrashCost {
    pub fn validate(&self) -> Result<()> {
        let frames = self.memory.capacity();
        if frames > MAX_MEMORY {
            return Err(Error::config("memory", format!("must be in 0..={MAX_MEMORY} costmaps, got {frames}")));
        }
        check_non_negative("crash coeff", self.coeff)?;
        check_non_negative("outside_cost", self.outside_cost)?;
        if !self.threshold.is_finite() {
            return Err(Error::config("threshold", format!("must be finite, got {}", self.threshold)));
        }
        Ok(())
    }

    fn points(&self) -> Vec<[f32; 2]> {
        match self.footprint {
            Some(f) => f.points().to_vec(),
            None => vec![[0.0, 0.0]],
        }
    }

    /// The value of the costmap at the ground point (x, y), if any costmap saw it.
    #[inline(always)]
    fn value(&self, ctx: &CostContext<'_>, projection: &Projection, x: f32, y: f32) -> Option<f32> {
        match projection.ground_pixel(x, y) {
            Some((u, v)) => ctx.costmap.map(|m| m.at(u, v)),
            None => self.memory.lookup(x, y),
        }
    }
}

impl CostTerm for ImageCrashCost {
    fn name(&self) -> &'static str {
        "ImageCrashCost"
    }

    fn mode(&self) -> Mode {
        Mode::Image
    }

    fn observe(&mut self, obs: &Observation<'_>) -> Result<()> {
        if let (Some(map), Some(p)) = (obs.context.costmap, obs.context.projection) {
            self.memory.observe(map, p, obs.state, obs.dt);
        }
        Ok(())
    }

    fn reset(&mut self) {
        self.memory.clear();
    }

    #[inline]
    fn rollout_cost(&self, ctx: &CostContext<'_>, states: &[State], _: &[Control]) -> f32 {
        let Some(projection) = ctx.projection else { return 0.0 };
        let points = self.points();
        let share = self.outside_cost / points.len() as f32;
        let rotate = self.footprint.is_some();
        crash_sum(states.len(), self.coeff, self.sticky, |t| {
            let s = &states[t];
            let (sn, cs) = if rotate { math::sin_cos(s[YAW]) } else { (0.0, 1.0) };
            let (mut hit, mut extra) = (false, 0.0);
            for p in &points {
                let (x, y) = if rotate { (s[X] + (cs * p[0] - sn * p[1]), s[Y] + (sn * p[0] + cs * p[1])) } else { (s[X], s[Y]) };
                match self.value(ctx, &projection, x, y) {
                    Some(v) => hit |= v >= self.threshold,
                    None => extra += share,
                }
            }
            (hit, extra)
        })
    }

    #[inline]
    fn rollout_cost_lanes(&self, ctx: &CostContext<'_>, states: &[[Lanes; 7]], _: &[[Lanes; 2]]) -> Lanes {
        let (Some(projection), Some(costmap)) = (ctx.projection, ctx.costmap) else { return [0.0; LANES] };
        let [a, b, c] = projection.rows.map(|r| r.map(f32x8::splat));
        let (w, h) = (f32x8::splat(projection.width), f32x8::splat(projection.height));
        let data = costmap.data();
        let stride = costmap.width();
        let (eps, one, zero) = (f32x8::splat(1e-6), f32x8::ONE, f32x8::ZERO);
        let threshold = f32x8::splat(self.threshold);
        let points = self.points();
        let share = f32x8::splat(self.outside_cost / points.len() as f32);
        let rotate = self.footprint.is_some();
        let remember = !self.memory.is_empty();
        crash_sum_lanes(states.len(), self.coeff, self.sticky, |t, crashed| {
            let s = &states[t];
            let (x0, y0) = (f32x8::from(s[X]), f32x8::from(s[Y]));
            let (sn, cs) = if rotate { math::sin_cos(f32x8::from(s[YAW])) } else { (zero, one) };
            let skip = crashed.to_bitmask();
            let (mut hit, mut extra) = (zero, zero);
            for p in &points {
                let (x, y) = if rotate {
                    let (px, py) = (f32x8::splat(p[0]), f32x8::splat(p[1]));
                    (x0 + (cs * px - sn * py), y0 + (sn * px + cs * py))
                } else {
                    (x0, y0)
                };
                // `ground_pixel` for eight points: lanes out of view are masked, not branched on.
                let z = c[0] * x + c[1] * y + c[3];
                let front = z.simd_gt(eps);
                let inv = one / front.select(z, one);
                let u = (a[0] * x + a[1] * y + a[3]) * inv;
                let v = (b[0] * x + b[1] * y + b[3]) * inv;
                let inside = front & u.simd_ge(zero) & v.simd_ge(zero) & u.simd_lt(w) & v.simd_lt(h);
                let mask = inside.to_bitmask();
                let (ua, va) = (u.to_array(), v.to_array());
                let (xa, ya) = (x.to_array(), y.to_array());
                let mut seen = mask;
                // The gather itself is scalar: one load per lane, none for lanes whose crash
                // is already decided.
                let values: [f32; LANES] = std::array::from_fn(|l| {
                    if mask & (1 << l) != 0 {
                        if skip & (1 << l) != 0 {
                            0.0
                        } else {
                            data[va[l] as usize * stride + ua[l] as usize]
                        }
                    } else if remember {
                        self.memory.lookup(xa[l], ya[l]).map_or(0.0, |v| {
                            seen |= 1 << l;
                            v
                        })
                    } else {
                        0.0
                    }
                });
                let seen = if remember {
                    f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| if seen & (1 << l) != 0 { f32::from_bits(u32::MAX) } else { 0.0 }))
                } else {
                    inside
                };
                hit |= seen & f32x8::from(values).simd_ge(threshold);
                extra += seen.select(zero, share);
            }
            (hit, extra)
        })
    }
}

