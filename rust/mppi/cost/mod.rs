//! Cost terms ("critics", as Nav2 calls them). Each term owns its parameters and prices whole
//! rollouts; the controller sums the terms it was built with. A new term is one file here plus
//! one line in the Python conversion (`python/convert.rs`), and never touches the sampler or
//! the optimiser.
//!
//! The paper's running cost: l(x_t) = C_speed (v_d - v_x,t)^2 + C_crash I(x_t), summed over
//! the horizon (AutoRally averages it over T instead; that is the same weights with the
//! temperature scaled by T, so the project sums and says lambda in summed units).

mod clearance;
pub(crate) mod footprint;
mod image_crash;
mod image_cost;
pub(crate) mod pixels;
mod memory;
mod speed;
mod world_map;

pub use clearance::{squared_distance_within, ClearanceCost, ClearanceGrid, MAX_REACH_CELLS, MAX_STRIDE};
pub use footprint::Footprint;
pub use image_cost::ImageCost;
pub use image_crash::{EgoMask, ImageCrashCost};
pub use memory::CostmapMemory;
pub use speed::SpeedCost;
pub use world_map::WorldMapCost;

use crate::simd::{f32x8, Simd};

use crate::camera::Projection;
use crate::costmap::{ImageCostmap, WorldMap};
use crate::dynamics::{Control, Lanes, State};
use crate::error::Result;

/// Which controllers a term fits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Any controller (speed, control effort ...).
    Any,
    /// Image mode: the term reads the first-person costmap.
    Image,
    /// World mode: the term reads the metric world map.
    World,
}

/// What one control step gives every term, besides the rollouts: built once per `command`.
#[derive(Clone, Copy, Debug)]
pub struct CostContext<'a> {
    /// Image mode: this step's costmap and the projection at the measured roll.
    pub costmap: Option<ImageCostmap<'a>>,
    pub projection: Option<Projection>,
    /// World mode: the track map.
    pub world_map: Option<&'a WorldMap>,
}

/// What a stateful term sees once per control step, before the rollouts are priced.
#[derive(Clone, Copy, Debug)]
pub struct Observation<'a> {
    pub context: CostContext<'a>,
    /// The measured state handed to `command` (in image mode only its velocities and roll mean
    /// anything).
    pub state: &'a State,
    /// Seconds since the previous control step.
    pub dt: f32,
}

pub trait CostTerm: Send + Sync + std::fmt::Debug {
    /// A short name for messages.
    fn name(&self) -> &'static str;

    /// Which mode the term needs; a term of the other mode is refused when the controller is
    /// built.
    fn mode(&self) -> Mode {
        Mode::Any
    }

    /// Called once per control step before any rollout is priced: a term with memory updates
    /// it here. Stateless terms do nothing.
    fn observe(&mut self, _observation: &Observation<'_>) -> Result<()> {
        Ok(())
    }

    /// Forgets whatever `observe` kept.
    fn reset(&mut self) {}

    /// The cost of one rollout; `states[t]` is the state after applying `controls[t]`.
    fn rollout_cost(&self, ctx: &CostContext<'_>, states: &[State], controls: &[Control]) -> f32;

    /// The costs of [`crate::dynamics::LANES`] rollouts stored as structure of arrays:
    /// `states[t][i][l]` is component i at step t of rollout l. The default calls
    /// [`CostTerm::rollout_cost`] per lane; the built-in terms override it with vector loops
    /// that give the same result.
    fn rollout_cost_lanes(&self, ctx: &CostContext<'_>, states: &[[Lanes; 7]], controls: &[[Lanes; 2]]) -> Lanes {
        scalar_lanes(self, ctx, states, controls)
    }

    /// [`CostTerm::rollout_cost_lanes`] compiled for the SIMD path `simd`, which the optimiser
    /// calls. The default runs the baseline code; the built-in terms override it with
    /// `multiversion!` (a speed-up only: every path gives the same bits).
    fn rollout_cost_lanes_on(&self, simd: Simd, ctx: &CostContext<'_>, states: &[[Lanes; 7]], controls: &[[Lanes; 2]]) -> Lanes {
        let _ = simd;
        self.rollout_cost_lanes(ctx, states, controls)
    }
}

/// The `rollout_cost_lanes` and `rollout_cost_lanes_on` of a built-in term whose inherent
/// `#[inline(always)] fn lanes(&self, simd, ctx, states, controls) -> Lanes` holds the vector
/// loop; `simd` is the path its copy runs on (for [`crate::simd::gather`]).
macro_rules! lanes_on_every_path {
    ($term:ty) => {
        #[inline]
        fn rollout_cost_lanes(&self, ctx: &CostContext<'_>, states: &[[Lanes; 7]], controls: &[[Lanes; 2]]) -> Lanes {
            self.lanes($crate::simd::Simd::Baseline, ctx, states, controls)
        }

        fn rollout_cost_lanes_on(&self, simd: $crate::simd::Simd, ctx: &CostContext<'_>, states: &[[Lanes; 7]], controls: &[[Lanes; 2]]) -> Lanes {
            let term = self;
            // The path the copy below runs on, which `lanes` may use for instructions of its own.
            let path = if simd.is_supported() { simd } else { $crate::simd::Simd::Baseline };
            $crate::simd::multiversion!(path, fn(term: &$term, path: $crate::simd::Simd, ctx: &CostContext<'_>, states: &[[Lanes; 7]], controls: &[[Lanes; 2]]) -> Lanes {
                term.lanes(path, ctx, states, controls)
            })
        }
    };
}
pub(crate) use lanes_on_every_path;

/// [`CostTerm::rollout_cost`] lane by lane.
pub(crate) fn scalar_lanes<C: CostTerm + ?Sized>(term: &C, ctx: &CostContext<'_>, states: &[[Lanes; 7]], controls: &[[Lanes; 2]]) -> Lanes {
    let mut s = vec![[0.0f32; 7]; states.len()];
    let mut u = vec![[0.0f32; 2]; controls.len()];
    std::array::from_fn(|l| {
        for (dst, src) in s.iter_mut().zip(states) {
            *dst = std::array::from_fn(|i| src[i][l]);
        }
        for (dst, src) in u.iter_mut().zip(controls) {
            *dst = [src[0][l], src[1][l]];
        }
        term.rollout_cost(ctx, &s, &u)
    })
}

/// Per-lane running sums of C_crash over crashed steps, with AutoRally's sticky crash flag,
/// plus any per-step extra cost. `step(t, crashed)` gives the lanes' (hit mask, extra cost) at
/// step t; `crashed` is the mask of lanes already crashed, whose hits no longer matter when
/// the flag is sticky. With `settled` (and `sticky`) a crashed lane pays C_crash per step and
/// nothing else, and once every lane has crashed the rest of the horizon is not looked at.
#[inline(always)]
pub(crate) fn crash_sum_lanes(n: usize, coeff: f32, sticky: bool, settled: bool, mut step: impl FnMut(usize, f32x8) -> (f32x8, f32x8)) -> Lanes {
    let keep = if sticky { f32x8::splat(f32::from_bits(u32::MAX)) } else { f32x8::ZERO };
    let mut crashed = f32x8::ZERO;
    let mut total = f32x8::ZERO;
    let coeff = f32x8::splat(coeff);
    for t in 0..n {
        let before = keep & crashed;
        if settled && sticky && before.to_bitmask() == (1 << crate::dynamics::LANES) - 1 {
            total += coeff * f32x8::splat((n - t) as f32);
            break;
        }
        let (hit, extra) = step(t, before);
        let extra = if settled { before.select(f32x8::ZERO, extra) } else { extra };
        crashed = hit | before;
        total += extra + (crashed & coeff);
    }
    total.to_array()
}

/// Sums C_crash over crashed steps, where `step(t)` says whether step t is on a high-cost cell
/// and gives any per-step extra cost. With `sticky`, every step after the first crash counts
/// as crashed; with `settled` too, those steps are not looked at (see [`crash_sum_lanes`]).
#[inline(always)]
pub(crate) fn crash_sum(n: usize, coeff: f32, sticky: bool, settled: bool, mut step: impl FnMut(usize) -> (bool, f32)) -> f32 {
    let mut crashed = false;
    let mut total = 0.0;
    for t in 0..n {
        let before = sticky && crashed;
        if settled && before {
            total += coeff;
            continue;
        }
        let (hit, extra) = step(t);
        crashed = hit || before;
        total += extra + if crashed { coeff } else { 0.0 };
    }
    total
}

/// The terms a controller gets when none are given: the speed term, plus the image crash term
/// with a camera or the world-map term with a map (the paper's cost, as the project had it
/// before the terms were separate).
pub fn default_costs(image: bool, world: bool) -> Vec<Box<dyn CostTerm>> {
    let mut terms: Vec<Box<dyn CostTerm>> = vec![Box::new(SpeedCost::default())];
    if image {
        terms.push(Box::new(ImageCrashCost::default()));
    }
    if world {
        terms.push(Box::new(WorldMapCost::default()));
    }
    terms
}

