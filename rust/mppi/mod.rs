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
mod optimise;
mod rollout;
pub mod sampler;
mod smoothing;
mod temperature;
pub mod visitation;

use std::sync::Arc;

use crate::simd::Simd;

use crate::camera::{Camera, Projection};
use crate::costmap::{ImageCostmap, WorldMap};
use crate::dynamics::{BicycleModel, Control, Lanes, State, LANES, ROLL, VX, VY, YAW_RATE};
use std::collections::VecDeque;
use crate::error::{check_finite, Error, Result};
pub use config::{Arithmetic, MppiConfig};
pub use cost::{ClearanceCost, CostContext, CostTerm, EgoMask, Footprint, ImageCost, ImageCrashCost, Mode, Observation, SpeedCost, WorldMapCost};
pub use sampler::{NoiseSampler, Sampler};
pub use smoothing::smooth;
#[cfg(target_arch = "x86_64")]
pub use temperature::ess_estimate_avx2;
pub use temperature::{ess_at, ess_for_decision, temperature_for_ess};
use optimise::Context;
use rollout::{lag_alpha, lagged};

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
    /// Image mode: the projection the last call priced its rollouts with.
    sampled_projection: Option<Projection>,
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
    /// Per sample, the last iteration's weight exp(-(S - min S) / lambda) before
    /// normalisation (padding lanes 0), and 1 / their sum.
    weights: Vec<f32>,
    inv_norm: f32,
    /// With [`Mppi::keep_rollouts`]: per group, T steps of the last iteration's (x, y, yaw)
    /// lanes; empty otherwise.
    trace: Vec<[Lanes; 3]>,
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
        check_modes(&costs, camera.is_some(), world_map.is_some())?;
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
                weights: Vec::new(),
                inv_norm: 0.0,
                trace: Vec::new(),
            },
            sampled_projection: None,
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
        check_modes(std::slice::from_ref(&term), self.camera.is_some(), self.world_map.is_some())?;
        self.costs.push(term);
        Ok(())
    }

    /// Replaces every cost term, keeping the plan (the warm start) and the executed controls:
    /// for a cost whose parameters change from step to step, as MaxEnt IRL's learned costmap
    /// and observed speed do. The new terms start with no memory of their own.
    pub fn set_costs(&mut self, costs: Vec<Box<dyn CostTerm>>) -> Result<()> {
        check_modes(&costs, self.camera.is_some(), self.world_map.is_some())?;
        self.costs = costs;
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
        self.sampled_projection = None;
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

    /// Keeps (or stops keeping) every rollout's positions of each call's last iteration, which
    /// [`Mppi::visitation`] reads: off by default, since writing them costs time per command.
    pub fn keep_rollouts(&mut self, keep: bool) {
        let groups = self.config.num_samples.div_ceil(LANES);
        self.work.trace = if keep { vec![[[0.0; LANES]; 3]; groups * self.config.horizon] } else { Vec::new() };
        self.sampled_projection = None;
    }

    /// Whether [`Mppi::keep_rollouts`] is on.
    pub fn keeps_rollouts(&self) -> bool {
        !self.work.trace.is_empty()
    }

    /// Image mode: where the last call's last iteration put the car in the costmap, each
    /// rollout weighted as MPPI weighed it (normalised: the weights sum to 1), counting the
    /// reference point or the `footprint`'s outline at every step ([`visitation::visitation`]).
    /// Rollouts whose weight is below `min_weight` are left out (`skipped`). Needs
    /// [`Mppi::keep_rollouts`] before the call.
    pub fn visitation(&self, footprint: Option<&Footprint>, min_weight: f32) -> Result<visitation::Visitation> {
        let Some(projection) = self.sampled_projection else {
            return Err(Error::Usage(if self.camera.is_none() {
                "visitation: image mode only (a controller with camera=...)".into()
            } else {
                "visitation: no command since keep_rollouts(true)".into()
            }));
        };
        if !self.keeps_rollouts() {
            return Err(Error::Usage("visitation: call keep_rollouts(true) before the command whose rollouts it counts".into()));
        }
        let w = &self.work;
        let weights: Vec<f32> = w.weights.iter().map(|x| x * w.inv_norm).collect();
        visitation::visitation(self.simd(), &projection, footprint, &w.trace, self.config.horizon, &weights, min_weight)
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
        self.sampled_projection = context.projection;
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

/// A term of the other mode (an image term without a camera, a world-map term without a
/// map) is an error naming it.
fn check_modes(terms: &[Box<dyn CostTerm>], camera: bool, world_map: bool) -> Result<()> {
    for term in terms {
        match term.mode() {
            Mode::Image if !camera => return Err(Error::config("costs", format!("{} reads the image costmap and needs camera=...", term.name()))),
            Mode::World if !world_map => return Err(Error::config("costs", format!("{} reads the world map and needs world_map=...", term.name()))),
            _ => {}
        }
    }
    Ok(())
}
