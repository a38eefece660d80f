//! World mode: the metric track map (0 centre line, 1 border, above 1 off the track), for the
//! expert that knows the map.

use crate::simd::{f32x8, Simd};

use super::{crash_sum, crash_sum_lanes, lanes_on_every_path, CostContext, CostTerm, Footprint, Mode};
use crate::dynamics::{Control, Lanes, State, LANES, X, Y, YAW};
use crate::error::{check_non_negative, Result};
use crate::math;

/// `track_coeff` times the map value at the reference point, per step, and C_crash where the
/// map value reaches `threshold` at the reference point or, with a footprint, at any point of
/// the car's outline.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldMapCost {
    /// Weight of the map value itself (AutoRally's track term; 0 in the paper's cost).
    pub track_coeff: f32,
    /// C_crash.
    pub coeff: f32,
    /// A map value at or above this is a crash (AutoRally's boundary threshold).
    pub threshold: f32,
    /// Once a rollout crashes, every later step pays C_crash too (AutoRally's crash flag).
    pub sticky: bool,
    /// The car's outline; `None` checks the reference point alone.
    pub footprint: Option<Footprint>,
}

impl Default for WorldMapCost {
    fn default() -> Self {
        Self { track_coeff: 0.0, coeff: 0.9, threshold: 1.0, sticky: true, footprint: None }
    }
}

impl WorldMapCost {
    pub fn validate(&self) -> Result<()> {
        check_non_negative("track_coeff", self.track_coeff)?;
        check_non_negative("crash coeff", self.coeff)?;
        check_non_negative("track threshold", self.threshold)
    }

    /// The largest map value over the outline at (x, y, yaw), for one lane.
    #[inline(always)]
    fn outline_max(map: &crate::costmap::WorldMap, f: &Footprint, x: f32, y: f32, yaw: f32) -> f32 {
        let (s, c) = math::sin_cos(yaw);
        f.outline([x, y], [c, s], [-s, c]).iter().fold(f32::NEG_INFINITY, |m, p| m.max(map.value(p[0], p[1])))
    }
}

impl CostTerm for WorldMapCost {
    fn name(&self) -> &'static str {
        "WorldMapCost"
    }

    fn mode(&self) -> Mode {
        Mode::World
    }

    #[inline]
    fn rollout_cost(&self, ctx: &CostContext<'_>, states: &[State], _: &[Control]) -> f32 {
        let Some(map) = ctx.world_map else { return 0.0 };
        crash_sum(states.len(), self.coeff, self.sticky, false, |t| {
            let s = &states[t];
            let v = map.value(s[X], s[Y]);
            let worst = match &self.footprint {
                Some(f) => Self::outline_max(map, f, s[X], s[Y], s[YAW]),
                None => v,
            };
            (worst >= self.threshold, self.track_coeff * v)
        })
    }

    lanes_on_every_path!(WorldMapCost);
}

impl WorldMapCost {
    #[inline(always)]
    fn lanes(&self, _: Simd, ctx: &CostContext<'_>, states: &[[Lanes; 7]], _: &[[Lanes; 2]]) -> Lanes {
        let Some(map) = ctx.world_map else { return [0.0; LANES] };
        crash_sum_lanes(states.len(), self.coeff, self.sticky, false, #[inline(always)] |t, _| {
            let s = &states[t];
            // Bilinear lookups stay scalar; the sums are vectorised.
            let v = f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| map.value(s[X][l], s[Y][l])));
            let worst = match &self.footprint {
                Some(f) => f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| Self::outline_max(map, f, s[X][l], s[Y][l], s[YAW][l]))),
                None => v,
            };
            (worst.simd_ge(f32x8::splat(self.threshold)), f32x8::splat(self.track_coeff) * v)
        })
    }
}
