//! MPPI, as in AutoRally: warm start by shifting, rollout 0 noise-free, weights
//! exp(-(S - min S) / lambda), Savitzky-Golay smoothing padded with the last two executed
//! controls, and clamping to the bounds.
//!
//! Two modes, chosen by what the controller is built with:
//! - **image mode** (a [`Camera`]): rollouts start at the camera pose with only v_x, v_y, yaw
//!   rate and roll from the state, and are priced on a first-person costmap;
//! - **world mode** (a [`WorldMap`]): rollouts start at the full state and are priced on the
//!   metric track map (the expert that knows the map).

pub mod config;
pub mod cost;
pub mod sampler;

use std::marker::PhantomData;
use std::sync::Arc;

use rayon::prelude::*;
use crate::simd::{f32x16, f32x8, multiversion_module, Simd, WideLanes, WIDE};

use crate::camera::Camera;
use crate::costmap::{ImageCostmap, WorldMap};
use crate::dynamics::arith::{self, Arith};
use crate::dynamics::{BicycleModel, Control, DynamicBicycle, Dynamics, GenericModel, Integrator, KinematicBicycle, Lanes, State, LANES, ROLL, VX, VY, YAW_RATE};
use std::collections::VecDeque;
use crate::error::{check_finite, Error, Result};
pub use config::{Arithmetic, MppiConfig};
pub use cost::{ClearanceCost, CostContext, CostTerm, EgoMask, Footprint, ImageCrashCost, Mode, Observation, SpeedCost, WorldMapCost};
pub use sampler::{NoiseSampler, Sampler};

/// Savitzky-Golay smoothing window (AutoRally), applied to the updated plan.
const SAVGOL: [f32; 5] = [-3.0 / 35.0, 12.0 / 35.0, 17.0 / 35.0, 12.0 / 35.0, -3.0 / 35.0];
/// Groups of LANES samples per block of the weighted sum. Fixed, so the summation order, and
/// hence every bit of the result, does not depend on the number of threads.
const REDUCE_GROUPS: usize = 8;

pub struct Mppi {
    config: MppiConfig,
    model: BicycleModel,
    camera: Option<Camera>,
    world_map: Option<Arc<WorldMap>>,
    costs: Vec<Box<dyn CostTerm>>,
    sampler: NoiseSampler,
    pool: Option<rayon::ThreadPool>,
    /// The last max(2, delay_steps) executed controls, oldest first.
    executed: VecDeque<Control>,
    step: u64,
    work: Work,
    // Diagnostics of the last call.
    /// Where the last call's rollouts started (image mode: the camera pose's frame), and the
    /// command the actuators started from (the lag's).
    sampled_start: State,
    sampled_from: Control,
    nominal: Vec<State>,
    nominal_pixels: Vec<Option<(f32, f32)>>,
    /// The SIMD path of this controller's rollouts; None follows `simd::active()`.
    simd: Option<Simd>,
}

/// What one optimisation iteration reads and writes, reused across calls.
struct Work {
    /// The plan: T controls.
    plan: Vec<Control>,
    /// Per group of LANES samples, the applied perturbation of the plan: T entries of
    /// [throttle lanes, steering lanes].
    noise: Vec<[Lanes; 2]>,
    /// Per sample, the rollout cost S_k.
    costs: Vec<f32>,
    /// The same costs per group, as the rollouts produce them (padding lanes included).
    group_costs: Vec<Lanes>,
    ess: f32,
    /// The temperature the last iteration used (the fixed one, or the adapted one).
    temperature: f32,
    /// The plan the last iteration sampled around: with `noise`, every rollout's controls.
    sampled_plan: Vec<Control>,
}

impl Mppi {
    /// A controller with the default cost terms of its mode ([`cost::default_costs`]).
    pub fn new(config: MppiConfig, model: BicycleModel, camera: Option<Camera>, world_map: Option<Arc<WorldMap>>) -> Result<Self> {
        let costs = cost::default_costs(camera.is_some(), world_map.is_some());
        Self::with_costs(config, model, camera, world_map, costs)
    }

    /// A controller that sums the given cost terms. A term of the other mode (an image term
    /// without a camera, a world-map term without a map) is an error.
    pub fn with_costs(config: MppiConfig, model: BicycleModel, camera: Option<Camera>, world_map: Option<Arc<WorldMap>>, costs: Vec<Box<dyn CostTerm>>) -> Result<Self> {
        config.validate()?;
        model.params().validate()?;
        model.check_stable(config.dt)?;
        if camera.is_some() && world_map.is_some() {
            return Err(Error::Usage("give either a camera (image mode) or a world map (world mode), not both".into()));
        }
        for term in &costs {
            match term.mode() {
                Mode::Image if camera.is_none() => {
                    return Err(Error::config("costs", format!("{} reads the image costmap and needs camera=...", term.name())))
                }
                Mode::World if world_map.is_none() => {
                    return Err(Error::config("costs", format!("{} reads the world map and needs world_map=...", term.name())))
                }
                _ => {}
            }
        }
        let pool = match config.num_threads {
            0 => None,
            n => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| Error::config("num_threads", e.to_string()))?,
            ),
        };
        let (k, t) = (config.num_samples, config.horizon);
        Ok(Self {
            sampler: NoiseSampler::with_kind(config.seed, config.noise_std, config.sampler),
            executed: VecDeque::from(vec![[0.0; 2]; config.delay_steps.max(2)]),
            step: 0,
            work: Work {
                plan: vec![[0.0; 2]; t],
                noise: vec![[[0.0; LANES]; 2]; k.div_ceil(LANES) * t],
                costs: vec![0.0; k],
                group_costs: vec![[0.0; LANES]; k.div_ceil(LANES)],
                ess: 0.0,
                temperature: config.temperature,
                sampled_plan: Vec::new(),
            },
            sampled_start: [0.0; 7],
            sampled_from: [0.0; 2],
            nominal: Vec::new(),
            nominal_pixels: Vec::new(),
            simd: None,
            config,
            model,
            camera,
            world_map,
            costs,
            pool,
        })
    }

    /// The SIMD path this controller's rollouts run on (every path gives the same bits).
    pub fn simd(&self) -> Simd {
        self.simd.unwrap_or_else(crate::simd::active)
    }

    /// Runs this controller on another SIMD path (None: the process's, `simd::active()`); a
    /// path the CPU lacks is refused.
    pub fn set_simd(&mut self, simd: Option<Simd>) -> Result<()> {
        self.simd = simd.map(Simd::check).transpose()?;
        Ok(())
    }

    pub fn config(&self) -> &MppiConfig {
        &self.config
    }
    pub fn model(&self) -> &BicycleModel {
        &self.model
    }
    pub fn camera(&self) -> Option<&Camera> {
        self.camera.as_ref()
    }
    pub fn world_map(&self) -> Option<&WorldMap> {
        self.world_map.as_deref()
    }

    /// The cost terms, in the order they are summed.
    pub fn costs(&self) -> &[Box<dyn CostTerm>] {
        &self.costs
    }

    /// Adds a cost term to every rollout, beside the others.
    pub fn add_cost(&mut self, term: Box<dyn CostTerm>) -> Result<()> {
        let needs = match term.mode() {
            Mode::Image => self.camera.is_some(),
            Mode::World => self.world_map.is_some(),
            Mode::Any => true,
        };
        if !needs {
            return Err(Error::config("costs", format!("{} does not fit this controller's mode", term.name())));
        }
        self.costs.push(term);
        Ok(())
    }

    /// Forgets the plan, the executed controls and the step counter.
    pub fn reset(&mut self) {
        self.work.plan.iter_mut().for_each(|u| *u = [0.0; 2]);
        self.work.costs.iter_mut().for_each(|c| *c = 0.0);
        self.work.ess = 0.0;
        self.work.temperature = self.config.temperature;
        self.executed.iter_mut().for_each(|u| *u = [0.0; 2]);
        self.costs.iter_mut().for_each(|c| c.reset());
        self.step = 0;
        self.nominal.clear();
        self.nominal_pixels.clear();
    }

    /// The current plan (T controls), after the warm-start shift.
    pub fn plan(&self) -> &[Control] {
        &self.work.plan
    }
    /// The executed plan of the last call rolled out without noise: T states, in the vehicle
    /// frame at the image pose in image mode, in the world frame otherwise.
    pub fn nominal_trajectory(&self) -> &[State] {
        &self.nominal
    }
    /// Image mode: the nominal trajectory's pixels (`None` outside the image).
    pub fn nominal_pixels(&self) -> &[Option<(f32, f32)>] {
        &self.nominal_pixels
    }
    /// The sampled rollouts `indices` of the last iteration of the last call, each T states
    /// (in image mode, in the frame of the image pose), re-rolled from the controls they were
    /// priced on (the sampled plan plus the applied noise, through the actuator lag): the
    /// trajectories behind `sample_costs`, to within the rounding of plan + noise.
    pub fn sampled_rollouts(&self, indices: &[usize]) -> Result<Vec<Vec<State>>> {
        let (k, t) = (self.config.num_samples, self.config.horizon);
        if self.step == 0 {
            return Err(Error::Usage("sampled_rollouts: no command yet".into()));
        }
        let mut out = Vec::with_capacity(indices.len());
        let mut controls = vec![[0.0f32; 2]; t];
        for &i in indices {
            if i >= k {
                return Err(Error::config("indices", format!("must be < num_samples = {k}, got {i}")));
            }
            let (group, lane) = (i / LANES, i % LANES);
            for (s, u) in controls.iter_mut().enumerate() {
                let e = &self.work.noise[group * t + s];
                *u = [self.work.sampled_plan[s][0] + e[0][lane], self.work.sampled_plan[s][1] + e[1][lane]];
            }
            let mut states = vec![[0.0f32; 7]; t];
            let applied = lagged(&controls, self.sampled_from, lag_alpha(&self.config));
            self.model.rollout_with(self.config.arithmetic, &self.sampled_start, &applied, self.config.dt, &mut states);
            out.push(states);
        }
        Ok(out)
    }

    /// Rollout costs S_k of the last iteration of the last call.
    pub fn sample_costs(&self) -> &[f32] {
        &self.work.costs
    }
    /// Effective sample size 1 / sum(w_k^2) of the last iteration, in [1, K].
    pub fn effective_sample_size(&self) -> f32 {
        self.work.ess
    }
    /// The temperature lambda of the last iteration: `config.temperature`, or the one chosen
    /// for `target_ess`.
    pub fn temperature(&self) -> f32 {
        self.work.temperature
    }

    /// One control step: optimises the plan from `state` and returns the control to apply.
    /// In image mode `costmap` is required and must be as large as the camera image.
    pub fn command(&mut self, state: &State, costmap: Option<ImageCostmap<'_>>) -> Result<Control> {
        check_finite("state", state)?;
        let measured: State;
        let mut context = CostContext { costmap: None, projection: None, world_map: self.world_map.as_deref() };
        if let Some(cam) = &self.camera {
            let map = costmap.ok_or_else(|| Error::Usage("image mode needs a costmap for every command".into()))?;
            if map.width() != cam.width() as usize || map.height() != cam.height() as usize {
                return Err(Error::shape(
                    "costmap",
                    format!("({}, {}) to match the camera", cam.height(), cam.width()),
                    format!("({}, {})", map.height(), map.width()),
                ));
            }
            // Only the body velocities, yaw rate and roll come from the state estimate.
            measured = [0.0, 0.0, 0.0, state[ROLL], state[VX], state[VY], state[YAW_RATE]];
            context.costmap = Some(map);
            context.projection = Some(cam.projection(state[ROLL]));
        } else {
            if costmap.is_some() {
                return Err(Error::Usage("a costmap was given but this controller has no camera (image mode needs camera=...)".into()));
            }
            measured = *state;
        }
        let observation = Observation { context, state: &measured, dt: self.config.dt };
        for term in &mut self.costs {
            term.observe(&observation)?;
        }
        // The controls sent but not yet applied move the car before the next one acts.
        let mut start = measured;
        let pending = self.executed.len() - self.config.delay_steps;
        for u in self.executed.iter().skip(pending) {
            start = self.model.step_with(self.config.arithmetic, &start, u, self.config.dt);
        }
        let terms: Vec<&dyn CostTerm> = self.costs.iter().map(|b| b.as_ref()).collect();

        let ctx = Context {
            config: &self.config,
            model: &self.model,
            sampler: &self.sampler,
            step: self.step,
            executed: self.last_two(),
            start: &start,
            terms: &terms,
            context: &context,
            simd: self.simd(),
        };
        let work = &mut self.work;
        for iteration in 0..self.config.iterations as u64 {
            match &self.pool {
                Some(p) => p.install(|| ctx.optimise(work, iteration)),
                None => ctx.optimise(work, iteration),
            }
        }

        self.sampled_start = start;
        self.sampled_from = self.last_two()[1];
        let plan = &mut self.work.plan;
        let u0 = plan[0];
        self.nominal.resize(self.config.horizon, [0.0; 7]);
        let applied = lagged(plan, self.sampled_from, lag_alpha(&self.config));
        self.model.rollout_with(self.config.arithmetic, &start, &applied, self.config.dt, &mut self.nominal);
        self.nominal_pixels = match context.projection {
            Some(p) => self.nominal.iter().map(|s| p.ground_pixel(s[0], s[1])).collect(),
            None => Vec::new(),
        };
        // Warm start: shift by one step, repeating the last control.
        self.executed.pop_front();
        self.executed.push_back(u0);
        plan.rotate_left(1);
        let t = plan.len();
        plan[t - 1] = plan[t.saturating_sub(2)];
        self.step += 1;
        Ok(u0)
    }

    /// The last two executed controls, oldest first (the smoothing's padding).
    fn last_two(&self) -> [Control; 2] {
        let n = self.executed.len();
        [self.executed[n - 2], self.executed[n - 1]]
    }
}

/// Everything an optimisation iteration only reads.
struct Context<'a> {
    config: &'a MppiConfig,
    model: &'a BicycleModel,
    sampler: &'a NoiseSampler,
    step: u64,
    executed: [Control; 2],
    start: &'a State,
    terms: &'a [&'a dyn CostTerm],
    context: &'a CostContext<'a>,
    simd: Simd,
}

impl Context<'_> {
    /// One MPPI iteration: sample, roll out, weigh, update, smooth, clamp. Rollouts run in
    /// groups of [`LANES`] samples, structure of arrays, one group per rayon task.
    fn optimise(&self, work: &mut Work, iteration: u64) {
        let (k, t) = (self.config.num_samples, self.config.horizon);
        let (lo, hi) = (self.config.control_min, self.config.control_max);
        let pure_from = k - ((k as f32 * self.config.pure_noise_fraction) as usize).min(k - 1);
        let Work { plan, noise, costs, group_costs, ess, temperature, sampled_plan } = work;
        sampled_plan.clone_from(plan);
        let plan_now: &[Control] = plan;
        let (model, sampler, terms, start, context) = (self.model, self.sampler, self.terms, self.start, self.context);
        let dt = self.config.dt;
        let step = self.step;

        let alpha = lag_alpha(self.config);
        let from = self.executed[1];
        let simd = self.simd;
        let arithmetic = self.config.arithmetic;
        let rollouts = Rollouts { model, sampler, terms, start, context, plan_now, lo, hi, pure_from, alpha, from, dt, step, iteration, simd, arithmetic };
        // Two groups per task, side by side in the lanes (`Rollouts::pair`).
        noise
            .par_chunks_mut(PAIR * t)
            .zip(group_costs.par_chunks_mut(PAIR))
            .enumerate()
            .for_each_init(
                || Scratch::new(t),
                |scratch, (pair, (noise, cost))| rollouts.pair_kernel(pair, noise, cost, scratch),
            );
        for (dst, src) in costs.iter_mut().zip(group_costs.iter().flatten()) {
            *dst = *src;
        }

        // Weights exp(-(S - min S) / lambda), normalised; padding lanes weigh nothing.
        let min = costs.iter().copied().fold(f32::INFINITY, f32::min);
        *temperature = if self.config.target_ess > 0.0 { temperature_for_ess(costs, min, self.config.target_ess, self.simd) } else { self.config.temperature };
        let inv_lambda = 1.0 / *temperature;
        let mut weights = vec![0.0f32; group_costs.len() * LANES];
        for (w, c) in weights.iter_mut().zip(costs.iter()) {
            *w = (-(c - min) * inv_lambda).exp();
        }
        let norm: f64 = weights.iter().map(|w| *w as f64).sum();
        let inv_norm = (1.0 / norm) as f32;
        *ess = (norm * norm / weights.iter().map(|w| (*w as f64).powi(2)).sum::<f64>()) as f32;

        // The weighted noise sum over fixed blocks of groups, lanes kept apart until the end:
        // the summation order, and so every bit, does not depend on the thread count.
        let partials: Vec<Vec<[f32x8; 2]>> = noise
            .par_chunks(REDUCE_GROUPS * t)
            .zip(weights.par_chunks(REDUCE_GROUPS * LANES))
            .map(|(noise, w)| {
                let mut acc = vec![[f32x8::ZERO; 2]; t];
                for (eps, wg) in noise.chunks_exact(t).zip(w.chunks_exact(LANES)) {
                    let wg = f32x8::from(<Lanes>::try_from(wg).expect("LANES weights")) * f32x8::splat(inv_norm);
                    for (a, e) in acc.iter_mut().zip(eps) {
                        a[0] += wg * f32x8::from(e[0]);
                        a[1] += wg * f32x8::from(e[1]);
                    }
                }
                acc
            })
            .collect();
        let mut updated = plan.clone();
        for part in &partials {
            for (u, d) in updated.iter_mut().zip(part) {
                u[0] += d[0].to_array().iter().sum::<f32>();
                u[1] += d[1].to_array().iter().sum::<f32>();
            }
        }
        smooth(&updated, &self.executed, plan);
        for u in plan.iter_mut() {
            u[0] = u[0].clamp(lo[0], hi[0]);
            u[1] = u[1].clamp(lo[1], hi[1]);
        }
    }
}

/// What the rollouts of one iteration read: everything but the group's own buffers.
struct Rollouts<'a> {
    model: &'a BicycleModel,
    sampler: &'a NoiseSampler,
    terms: &'a [&'a dyn CostTerm],
    start: &'a State,
    context: &'a CostContext<'a>,
    plan_now: &'a [Control],
    lo: Control,
    hi: Control,
    pure_from: usize,
    alpha: f32,
    from: Control,
    dt: f32,
    step: u64,
    iteration: u64,
    simd: Simd,
    arithmetic: Arithmetic,
}

/// Groups per rollout task: [`WIDE`] lanes.
const PAIR: usize = WIDE / LANES;
const _: () = assert!(PAIR == 2, "Rollouts::pair draws two groups' noise");

/// One rayon worker's buffers for a pair of groups: each group's states and controls, as the
/// cost terms read them, and the noise of the spare group beside a lone last one.
struct Scratch {
    states: [Vec<[Lanes; 7]>; PAIR],
    controls: [Vec<[Lanes; 2]>; PAIR],
    spare: Vec<[Lanes; 2]>,
}

impl Scratch {
    fn new(t: usize) -> Self {
        Self {
            states: std::array::from_fn(|_| vec![[[0.0; LANES]; 7]; t]),
            controls: std::array::from_fn(|_| vec![[[0.0; LANES]; 2]; t]),
            spare: vec![[[0.0; LANES]; 2]; t],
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
            fn pair_kernel(&self, pair: usize, noise: &mut [[Lanes; 2]], cost: &mut [Lanes], scratch: &mut Scratch) {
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
fn lag_alpha(config: &MppiConfig) -> f32 {
    if config.actuator_lag > 0.0 { config.dt / (config.actuator_lag + config.dt) } else { 1.0 }
}

/// The controls the actuators reach through the first-order lag, from `from`, as the lanes
/// compute them (the same f32 operations, so the same bits).
fn lagged(controls: &[Control], from: Control, alpha: f32) -> Vec<Control> {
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

/// The effective sample size of the weights exp(-excess / lambda), `excess` = S - min, as
/// the exact reference computes it (libm's exp, summed in order).
#[doc(hidden)] // for rust/tests
pub fn ess_at(excess: &[f64], lambda: f32) -> f64 {
    let inv = 1.0 / lambda as f64;
    let (mut sum, mut sq) = (0.0f64, 0.0f64);
    for d in excess {
        let w = (-d * inv).exp();
        sum += w;
        sq += w * w;
    }
    sum * sum / sq
}

/// Half-width, relative to the target, of the band where [`ess_for_decision`] falls back to
/// the exact [`ess_at`]: a thousand times both computations' own error (about 1e-12).
const ESS_BAND: f64 = 1e-9;

/// A value of the effective sample size that compares with `target` as [`ess_at`]'s does.
/// On the AVX2 path: an estimate whose exponentials are within 1e-14 of e^x, trusted where it
/// lies outside the band around `target`, else `ess_at`'s value itself; on the baseline path,
/// `ess_at`'s. The bisection reads only these comparisons, so its temperature has the exact
/// computation's bits on every path, with a fraction of the libm calls on AVX2.
#[doc(hidden)] // for rust/tests
pub fn ess_for_decision(excess: &[f64], lambda: f32, target: f64, simd: Simd) -> f64 {
    let inv = 1.0 / lambda as f64;
    #[cfg(target_arch = "x86_64")]
    if simd == Simd::Avx2 && simd.is_supported() && inv.is_finite() && inv > 0.0 {
        // SAFETY: AVX2 and FMA were found on this CPU just above.
        let ess = unsafe { ess_estimate_avx2(excess, inv) };
        if (ess - target).abs() > ESS_BAND * target {
            return ess;
        }
    }
    let _ = (simd, inv);
    ess_at(excess, lambda)
}

/// The effective sample size of exp(-excess * inv), four lanes at a time: e^x by Cody-Waite
/// reduction by ln 2 and the degree-11 Taylor polynomial on |r| <= 0.35 (remainder below
/// 1e-14), x clamped at -700 (e^-700 < 1e-304, nothing beside the minimum's weight of 1), the
/// sums in lanes. An estimate: its bits are not `ess_at`'s, only its value within 1e-12.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[doc(hidden)] // for rust/tests
pub unsafe fn ess_estimate_avx2(excess: &[f64], inv: f64) -> f64 {
    use std::arch::x86_64::*;
    // fdlibm's split of ln 2: n * LN2_HI is exact for |n| < 2^20.
    const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-01;
    const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52: adding it rounds to an integer
    let (scale, floor) = (_mm256_set1_pd(-inv), _mm256_set1_pd(-700.0));
    let (log2e, round) = (_mm256_set1_pd(std::f64::consts::LOG2_E), _mm256_set1_pd(ROUND));
    let (hi, lo) = (_mm256_set1_pd(LN2_HI), _mm256_set1_pd(LN2_LO));
    let (round_bits, bias) = (_mm256_set1_epi64x(ROUND.to_bits() as i64), _mm256_set1_epi64x(1023));
    let (mut sum, mut sq) = (_mm256_setzero_pd(), _mm256_setzero_pd());
    let chunks = excess.chunks_exact(4);
    let tail = chunks.remainder();
    for d in chunks {
        let x = _mm256_max_pd(_mm256_mul_pd(_mm256_loadu_pd(d.as_ptr()), scale), floor);
        let shifted = _mm256_add_pd(_mm256_mul_pd(x, log2e), round);
        let n = _mm256_sub_pd(shifted, round);
        let r = _mm256_sub_pd(_mm256_sub_pd(x, _mm256_mul_pd(n, hi)), _mm256_mul_pd(n, lo));
        let mut p = _mm256_set1_pd(INV_FACTORIAL[11]);
        for k in (0..11).rev() {
            p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(INV_FACTORIAL[k]));
        }
        // 2^n from the exponent bits, n read off the shifted sum's mantissa: -1010 <= n <= 0.
        let two_n = _mm256_slli_epi64::<52>(_mm256_add_epi64(_mm256_sub_epi64(_mm256_castpd_si256(shifted), round_bits), bias));
        let w = _mm256_mul_pd(p, _mm256_castsi256_pd(two_n));
        sum = _mm256_add_pd(sum, w);
        sq = _mm256_fmadd_pd(w, w, sq);
    }
    let (mut s4, mut q4) = ([0.0f64; 4], [0.0f64; 4]);
    _mm256_storeu_pd(s4.as_mut_ptr(), sum);
    _mm256_storeu_pd(q4.as_mut_ptr(), sq);
    let (mut sum, mut sq) = ((s4[0] + s4[1]) + (s4[2] + s4[3]), (q4[0] + q4[1]) + (q4[2] + q4[3]));
    for d in tail {
        let w = (-d * inv).exp();
        sum += w;
        sq += w * w;
    }
    sum * sum / sq
}

/// 1 / k! for k = 0 ..= 11.
const INV_FACTORIAL: [f64; 12] = {
    let mut t = [1.0f64; 12];
    let mut k = 1;
    while k < 12 {
        t[k] = t[k - 1] / k as f64;
        k += 1;
    }
    t
};

/// The temperature whose effective sample size is `target` (within a factor 1.001 of
/// lambda), by bisection on log lambda: the sample size grows with lambda, from the number of
/// rollouts tied at the minimum to K. Deterministic: a fixed number of halvings.
#[doc(hidden)] // for rust/tests
pub fn temperature_for_ess(costs: &[f32], min: f32, target: f32, simd: Simd) -> f32 {
    // The scale of the spread: the mean excess over the minimum of the finite costs.
    let (mut sum, mut n) = (0.0f64, 0usize);
    for c in costs {
        if *c < f32::MAX {
            sum += (c - min) as f64;
            n += 1;
        }
    }
    let scale = if n > 0 && sum > 0.0 { (sum / n as f64) as f32 } else { return 1.0 };
    let target = target as f64;
    let excess: Vec<f64> = costs.iter().map(|c| (c - min) as f64).collect();
    let ess = |lambda: f32| ess_for_decision(&excess, lambda, target, simd);
    let (mut lo, mut hi) = ((scale * 1e-4).ln(), (scale * 1e4).ln());
    if ess(hi.exp()) <= target {
        return hi.exp();
    }
    if ess(lo.exp()) >= target {
        return lo.exp();
    }
    // 15 halvings of a range of ln(1e8) = 18.4 leave 5.6e-4.
    for _ in 0..15 {
        let mid = 0.5 * (lo + hi);
        if ess(mid.exp()) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).exp()
}

/// Savitzky-Golay smoothing of `plan` into `out`, padded in front with the last two executed
/// controls and at the back by repeating the last control.
pub fn smooth(plan: &[Control], executed: &[Control; 2], out: &mut [Control]) {
    let t = plan.len();
    let at = |i: isize| -> Control {
        if i < 0 {
            executed[(2 + i) as usize]
        } else {
            plan[(i as usize).min(t - 1)]
        }
    };
    for (i, o) in out.iter_mut().enumerate() {
        let mut acc = [0.0f32; 2];
        for (j, c) in SAVGOL.iter().enumerate() {
            let u = at(i as isize + j as isize - 2);
            acc[0] += c * u[0];
            acc[1] += c * u[1];
        }
        *o = acc;
    }
}

