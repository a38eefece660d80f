//! Image mode: predicted positions, relative to the pose at which the image was taken, go
//! through the camera into the costmap; a high-cost pixel is a crash.

use crate::simd::{f32x8, gather, Simd};

use super::memory::MAX_MEMORY;
use super::footprint;
use super::pixels::{self, axes, homogeneous, homogeneous_pixel};
use super::{crash_sum, crash_sum_lanes, lanes_on_every_path, CostContext, CostTerm, CostmapMemory, Footprint, Mode, Observation};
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
    /// Do-not-care pixels (row-major, the costmap's size): a checked point there is free
    /// whatever the costmap says. For a camera that sees the car itself (a top-down view),
    /// whose pixels would otherwise make every rollout crash from its first step.
    pub ego_mask: Option<EgoMask>,
}

/// The do-not-care pixels of [`ImageCrashCost::ego_mask`].
#[derive(Clone, Debug, PartialEq)]
pub struct EgoMask {
    pub width: usize,
    pub height: usize,
    pub pixels: std::sync::Arc<[bool]>,
}

impl EgoMask {
    pub fn new(width: usize, height: usize, pixels: Vec<bool>) -> Result<Self> {
        if width == 0 || height == 0 || width.checked_mul(height) != Some(pixels.len()) {
            return Err(Error::config("ego_mask", format!("{} pixels for a {width} x {height} mask", pixels.len())));
        }
        Ok(Self { width, height, pixels: pixels.into() })
    }

    #[inline(always)]
    fn ignores(&self, index: usize) -> bool {
        self.pixels.get(index).copied().unwrap_or(false)
    }
}

impl Default for ImageCrashCost {
    fn default() -> Self {
        Self { coeff: 0.9, threshold: 0.5, outside_cost: 0.0, sticky: true, footprint: None, memory: CostmapMemory::new(0), ego_mask: None }
    }
}

impl PartialEq for ImageCrashCost {
    fn eq(&self, other: &Self) -> bool {
        (self.coeff, self.threshold, self.outside_cost, self.sticky, self.footprint, self.memory.capacity(), &self.ego_mask)
            == (other.coeff, other.threshold, other.outside_cost, other.sticky, other.footprint, other.memory.capacity(), &other.ego_mask)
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
}

/// What pricing one point in eight lanes reads, fixed for a control step.
struct Lookup<'a> {
    data: &'a [f32],
    stride: f32x8,
    size: [f32x8; 2],
    threshold: f32x8,
    share: f32x8,
    remember: bool,
    ego: Option<&'a EgoMask>,
    /// The path the pricing runs on (for its gathers).
    simd: Simd,
}

impl ImageCrashCost {
    /// One checked point in eight lanes, from its homogeneous pixel (u w, v w, w) and its
    /// ground position (read only with a memory): the (hit, extra cost) masks.
    #[inline(always)]
    fn price_lanes(&self, k: &Lookup<'_>, hp: [f32x8; 3], x: f32x8, y: f32x8) -> (f32x8, f32x8) {
        let zero = f32x8::ZERO;
        // The gather reads pixel (0, 0) for lanes out of view (one vgatherdps on AVX2).
        let (inside, index) = pixels::view_lanes(hp, k.size, k.stride);
        let mut values = gather(k.simd, k.data, index);
        if let Some(ego) = k.ego {
            for l in 0..LANES {
                if ego.ignores(index[l] as usize) {
                    values[l] = 0.0;
                }
            }
        }
        let mut seen = inside;
        if k.remember && inside.to_bitmask() != (1 << LANES) - 1 {
            let (mask, xa, ya) = (inside.to_bitmask(), x.to_array(), y.to_array());
            let mut seen_bits = mask;
            for l in (0..LANES).filter(|l| mask & (1 << l) == 0) {
                if let Some(value) = self.memory.lookup(xa[l], ya[l]) {
                    values[l] = value;
                    seen_bits |= 1 << l;
                }
            }
            seen = f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| if seen_bits & (1 << l) != 0 { f32::from_bits(u32::MAX) } else { 0.0 }));
        }
        (seen & f32x8::from(values).simd_ge(k.threshold), seen.select(zero, k.share))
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
        if let (Some(map), Some(ego)) = (obs.context.costmap, &self.ego_mask) {
            if (ego.width, ego.height) != (map.width(), map.height()) {
                return Err(Error::shape("ego_mask", format!("({}, {}) to match the costmap", map.height(), map.width()),
                                        format!("({}, {})", ego.height, ego.width)));
            }
        }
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
        let share = self.outside_cost / footprint::points(self.footprint.as_ref()) as f32;
        crash_sum(states.len(), self.coeff, self.sticky, true, |t| {
            let s = &states[t];
            let (mut hit, mut extra) = (false, 0.0);
            let mut price = |h: [f32; 3], x: f32, y: f32| {
                let seen = homogeneous_pixel(&projection, h).and_then(|(u, v)| {
                    ctx.costmap.map(|m| {
                        let i = m.index(u, v);
                        if self.ego_mask.as_ref().is_some_and(|e| e.ignores(i)) { 0.0 } else { m.data()[i] }
                    })
                });
                match seen.or_else(|| self.memory.lookup(x, y)) {
                    Some(v) => hit |= v >= self.threshold,
                    None => extra += share,
                }
            };
            let base = homogeneous(&projection.rows, s[X], s[Y]);
            match &self.footprint {
                Some(f) => {
                    let (sn, cs) = math::sin_cos(s[YAW]);
                    let (fwd, left) = axes(&projection.rows, sn, cs);
                    let pixels = f.outline(base, fwd, left);
                    let ground = f.outline([s[X], s[Y]], [cs, sn], [-sn, cs]);
                    for (h, g) in pixels.iter().zip(&ground) {
                        price(*h, g[0], g[1]);
                    }
                }
                None => price(base, s[X], s[Y]),
            }
            (hit, extra)
        })
    }

    lanes_on_every_path!(ImageCrashCost);
}

/// The ground positions when no memory reads them (a constant: a repeat expression would be a loop).
const NO_GROUND: [[f32x8; 2]; footprint::OUTLINE] = [[f32x8::ZERO; 2]; footprint::OUTLINE];

impl ImageCrashCost {
    #[inline(always)]
    fn lanes(&self, simd: Simd, ctx: &CostContext<'_>, states: &[[Lanes; 7]], controls: &[[Lanes; 2]]) -> Lanes {
        let (Some(projection), Some(costmap)) = (ctx.projection, ctx.costmap) else { return [0.0; LANES] };
        let rows = projection.rows.map(|r| r.map(f32x8::splat));
        let zero = f32x8::ZERO;
        let remember = !self.memory.is_empty();
        if costmap.data().len() > 1 << 24 {
            // Past 2^24 pixels the vector index is inexact: price lane by lane.
            return super::scalar_lanes(self, ctx, states, controls);
        }
        let lookup = Lookup {
            data: costmap.data(),
            stride: f32x8::splat(costmap.width() as f32),
            size: [f32x8::splat(projection.width), f32x8::splat(projection.height)],
            threshold: f32x8::splat(self.threshold),
            share: f32x8::splat(self.outside_cost / footprint::points(self.footprint.as_ref()) as f32),
            remember,
            ego: self.ego_mask.as_ref(),
            simd,
        };
        crash_sum_lanes(states.len(), self.coeff, self.sticky, true, #[inline(always)] |t, _| {
            let s = &states[t];
            let (x0, y0) = (f32x8::from(s[X]), f32x8::from(s[Y]));
            let base = homogeneous(&rows, x0, y0);
            match &self.footprint {
                Some(f) => {
                    let (sn, cs) = math::sin_cos(f32x8::from(s[YAW]));
                    let (fwd, left) = axes(&rows, sn, cs);
                    let pixels = f.outline(base, fwd, left);
                    // Ground positions only for the memory's lookups.
                    let ground = if remember { f.outline([x0, y0], [cs, sn], [-sn, cs]) } else { NO_GROUND };
                    let (mut hit, mut extra) = (zero, zero);
                    for (hp, g) in pixels.iter().zip(&ground) {
                        let (h, e) = self.price_lanes(&lookup, *hp, g[0], g[1]);
                        hit |= h;
                        extra += e;
                    }
                    (hit, extra)
                }
                None => {
                    let (hit, extra) = self.price_lanes(&lookup, base, x0, y0);
                    (zero | hit, zero + extra)
                }
            }
        })
    }
}
