//! The rollouts: K noisy copies of the plan, rolled through the motion model in groups of
//! [`LANES`] samples side by side, and priced by the cost terms. One kernel per model,
//! integrator, arithmetic and SIMD path.

use std::marker::PhantomData;

use crate::dynamics::arith::{self, Arith};
use crate::dynamics::{BicycleModel, Control, DynamicBicycle, Dynamics, GenericModel, Integrator, KinematicBicycle, Lanes, State, LANES, X, Y, YAW};
use crate::simd::{f32x16, f32x8, multiversion_module, Simd, WideLanes, WIDE};

use super::config::{Arithmetic, MppiConfig};
use super::cost::{CostContext, CostTerm};
use super::sampler::NoiseSampler;

/// What the rollouts of one iteration read: everything but the group's own buffers.
pub(super) struct Rollouts<'a> {
    pub(super) model: &'a BicycleModel,
    pub(super) sampler: &'a NoiseSampler,
    pub(super) terms: &'a [&'a dyn CostTerm],
    pub(super) start: &'a State,
    pub(super) context: &'a CostContext<'a>,
    pub(super) plan_now: &'a [Control],
    pub(super) lo: Control,
    pub(super) hi: Control,
    pub(super) pure_from: usize,
    pub(super) alpha: f32,
    pub(super) from: Control,
    pub(super) dt: f32,
    pub(super) step: u64,
    pub(super) iteration: u64,
    pub(super) simd: Simd,
    pub(super) arithmetic: Arithmetic,
}

/// Groups per rollout task: [`WIDE`] lanes.
pub(super) const PAIR: usize = WIDE / LANES;
const _: () = assert!(PAIR == 2, "Rollouts::pair draws two groups' noise");

/// One rayon worker's buffers for a pair of groups: each group's states and controls, as the
/// cost terms read them, and the noise of the spare group beside a lone last one.
pub(super) struct Scratch {
    states: [Vec<[Lanes; 7]>; PAIR],
    controls: [Vec<[Lanes; 2]>; PAIR],
    spare: Vec<[Lanes; 2]>,
}

impl Scratch {
    pub(super) fn new(t: usize) -> Self {
        Self {
            states: std::array::from_fn(|_| vec![[[0.0; LANES]; 7]; t]),
            controls: std::array::from_fn(|_| vec![[[0.0; LANES]; 2]; t]),
            spare: vec![[[0.0; LANES]; 2]; t],
        }
    }
}

impl Scratch {
    /// The positions (x, y, yaw lanes per step) of the last `groups` groups rolled out, into
    /// `out`: `groups` runs of T steps.
    pub(super) fn positions_into(&self, out: &mut [[Lanes; 3]]) {
        for (states, out) in self.states.iter().zip(out.chunks_mut(self.states[0].len())) {
            for (o, s) in out.iter_mut().zip(states) {
                *o = [s[X], s[Y], s[YAW]];
            }
        }
    }
}

/// One rollout kernel per (model, integrator) pair, arithmetic and SIMD path: the model's step
/// is inlined into the kernel with its integrator fixed, so each kernel holds one model's
/// arithmetic (one kernel holding all of them took the compiler minutes); with
/// [`Arithmetic::Exact`] these are the very operations, and so the bits, of the model's own
/// `step`. Each kernel is a module of its own (`multiversion_module!`), so the compiler builds
/// them in parallel.
macro_rules! rollout_kernels {
    (@kernel $name:ident: $arith:ident, $model:ty, $integrator:ident) => {
        multiversion_module!(pub(super) mod $name: fn(r: &Rollouts<'_>, m: &$model, pair: usize, noise: &mut [[Lanes; 2]], cost: &mut [Lanes], scratch: &mut Scratch) -> () {
            r.pair(&Stepper { model: m, integrator: Integrator::$integrator, arith: PhantomData::<arith::$arith> }, pair, noise, cost, scratch)
        });
    };
    ($($kernel:ident: $variant:ident($model:ty), $integrator:ident;)+) => {
        $(
            /// The kernel with either arithmetic, each a module (so a codegen unit) of its own.
            mod $kernel {
                use super::*;
                rollout_kernels!(@kernel exact: Exact, $model, $integrator);
                rollout_kernels!(@kernel fast: Fast, $model, $integrator);
            }
        )+

        impl Rollouts<'_> {
            /// The kernel of this model, integrator and arithmetic, on the chosen SIMD path.
            pub(super) fn pair_kernel(&self, pair: usize, noise: &mut [[Lanes; 2]], cost: &mut [Lanes], scratch: &mut Scratch) {
                match (self.model, self.model.integrator(), self.arithmetic) {
                    $(
                        (BicycleModel::$variant(m), Integrator::$integrator, Arithmetic::Exact) => $kernel::exact::call(self.simd, self, m, pair, noise, cost, scratch),
                        (BicycleModel::$variant(m), Integrator::$integrator, Arithmetic::Fast) => $kernel::fast::call(self.simd, self, m, pair, noise, cost, scratch),
                    )+
                }
            }
        }
    };
}

rollout_kernels! {
    kinematic_euler: Kinematic(KinematicBicycle), SemiImplicitEuler;
    kinematic_rk4: Kinematic(KinematicBicycle), Rk4;
    kinematic_midpoint: Kinematic(KinematicBicycle), Midpoint;
    dynamic_euler: Dynamic(DynamicBicycle), SemiImplicitEuler;
    dynamic_rk4: Dynamic(DynamicBicycle), Rk4;
    dynamic_midpoint: Dynamic(DynamicBicycle), Midpoint;
}

/// A model with its integrator and arithmetic, as a rollout kernel steps it.
struct Stepper<'a, M, A> {
    model: &'a M,
    integrator: Integrator,
    arith: PhantomData<A>,
}

impl<M: GenericModel, A: Arith> Stepper<'_, M, A> {
    #[inline(always)]
    fn step_wide(&self, s: &mut [WideLanes; 7], u: &[WideLanes; 2], dt: f32) {
        self.model.step_simd_with::<A, WIDE>(self.integrator, s, u, dt)
    }
}

impl Rollouts<'_> {
    /// Two groups of LANES rollouts side by side (the last may be alone, beside a spare group
    /// whose rollouts are dropped): noise, clamped controls, the model, the cost terms. Each
    /// lane computes what it would alone, so the bits do not depend on the pairing. The hot
    /// loop: compiled once per SIMD path (`multiversion!`), with all it calls inlined.
    #[inline(always)]
    fn pair<M: GenericModel, A: Arith>(&self, model: &Stepper<'_, M, A>, pair: usize, noise: &mut [[Lanes; 2]], cost: &mut [Lanes], scratch: &mut Scratch) {
        let (lo, hi) = (self.lo, self.hi);
        let t = self.plan_now.len();
        let Scratch { states, controls, spare } = scratch;
        let (na, nb) = if cost.len() == PAIR { noise.split_at_mut(t) } else { (noise, &mut spare[..]) };
        let noise = [na, nb];
        let first = pair * WIDE;
        let group_rng = |g: usize| self.sampler.lanes(self.step, self.iteration, (first + g * LANES) as u64);
        let mut rng = [group_rng(0), group_rng(1)];
        let mut reached = [f32x16::splat(self.from[0]), f32x16::splat(self.from[1])];
        // 1 for lanes sampled around the plan, 0 for pure-noise lanes.
        let on_plan = f32x16::from(std::array::from_fn::<f32, WIDE, _>(|l| (first + l < self.pure_from) as u8 as f32));
        let mut s: [WideLanes; 7] = std::array::from_fn(|i| [self.start[i]; WIDE]);
        for i in 0..t {
            // The noise is drawn in the loop, so that its independent arithmetic fills the
            // gaps of the model's dependent chain. (No closures here: one the compiler leaves
            // out of line runs on the baseline path.)
            let drawn = [self.sampler.draw(&mut rng[0]), self.sampler.draw(&mut rng[1])];
            let mut u = [f32x16::ZERO.to_array(), f32x16::ZERO.to_array()];
            for c in 0..2 {
                let mut eps = f32x16::concat(drawn[0][c], drawn[1][c]).to_array();
                if pair == 0 {
                    // Rollout 0 follows the plan itself.
                    eps[0] = 0.0;
                }
                let p = f32x16::splat(self.plan_now[i][c]);
                let v = (on_plan * p + f32x16::from(eps)).max(f32x16::splat(lo[c])).min(f32x16::splat(hi[c]));
                // The update moves the plan towards what was actually applied.
                for g in 0..PAIR {
                    noise[g][i][c] = (v - p).half(g);
                    controls[g][i][c] = v.half(g);
                }
                u[c] = v.to_array();
            }
            if self.alpha < 1.0 {
                // The actuators lag: the car gets what they reached.
                for c in 0..2 {
                    reached[c] += f32x16::splat(self.alpha) * (f32x16::from(u[c]) - reached[c]);
                    u[c] = reached[c].to_array();
                }
            }
            model.step_wide(&mut s, &u, self.dt);
            for g in 0..PAIR {
                for k in 0..7 {
                    states[g][i][k] = f32x16::from(s[k]).half(g);
                }
            }
        }
        for (g, cost) in cost.iter_mut().enumerate() {
            let mut total = f32x8::ZERO.to_array();
            for term in self.terms {
                let c = term.rollout_cost_lanes_on(self.simd, self.context, &states[g], &controls[g]);
                for l in 0..LANES {
                    total[l] += c[l];
                }
            }
            // A NaN cost (a diverging rollout) must never win.
            *cost = total.map(|v| if v.is_finite() { v } else { f32::MAX });
        }
    }
}

/// The lag's step dt / (lag + dt); 1 without a lag.
pub(super) fn lag_alpha(config: &MppiConfig) -> f32 {
    if config.actuator_lag > 0.0 { config.dt / (config.actuator_lag + config.dt) } else { 1.0 }
}

/// The controls the actuators reach through the first-order lag, from `from`, as the lanes
/// compute them (the same f32 operations, so the same bits).
pub(super) fn lagged(controls: &[Control], from: Control, alpha: f32) -> Vec<Control> {
    if alpha >= 1.0 {
        return controls.to_vec();
    }
    let mut reached = from;
    controls
        .iter()
        .map(|u| {
            for c in 0..2 {
                reached[c] += alpha * (u[c] - reached[c]);
            }
            reached
        })
        .collect()
}
