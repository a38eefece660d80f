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

use std::sync::Arc;

use rayon::prelude::*;
use wide::f32x8;

use crate::camera::{Camera, Projection};
use crate::costmap::{ImageCostmap, WorldMap};
use crate::dynamics::{BicycleModel, Control, Dynamics, Lanes, State, LANES, ROLL, VX, VY, YAW_RATE};
use crate::error::{check_finite, Error, Result};
pub use config::MppiConfig;
pub use cost::{CostTerm, ImageCrashCost, SpeedCost, WorldMapCost};
pub use sampler::NoiseSampler;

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
    extra_costs: Vec<Box<dyn CostTerm>>,
    sampler: NoiseSampler,
    pool: Option<rayon::ThreadPool>,
    /// The last two executed controls, oldest first.
    executed: [Control; 2],
    step: u64,
    work: Work,
    // Diagnostics of the last call.
    nominal: Vec<State>,
    nominal_pixels: Vec<Option<(f32, f32)>>,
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
}

impl Mppi {
    pub fn new(config: MppiConfig, model: BicycleModel, camera: Option<Camera>, world_map: Option<Arc<WorldMap>>) -> Result<Self> {
        config.validate()?;
        model.params().validate()?;
        if camera.is_some() && world_map.is_some() {
            return Err(Error::Usage("give either a camera (image mode) or a world map (world mode), not both".into()));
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
            sampler: NoiseSampler::new(config.seed, config.noise_std),
            executed: [[0.0; 2]; 2],
            step: 0,
            work: Work {
                plan: vec![[0.0; 2]; t],
                noise: vec![[[0.0; LANES]; 2]; k.div_ceil(LANES) * t],
                costs: vec![0.0; k],
                group_costs: vec![[0.0; LANES]; k.div_ceil(LANES)],
                ess: 0.0,
            },
            nominal: Vec::new(),
            nominal_pixels: Vec::new(),
            config,
            model,
            camera,
            world_map,
            extra_costs: Vec::new(),
            pool,
        })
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

    /// Adds a cost term to every rollout, beside the speed and crash terms.
    pub fn add_cost(&mut self, term: Box<dyn CostTerm>) {
        self.extra_costs.push(term);
    }

    /// Forgets the plan, the executed controls and the step counter.
    pub fn reset(&mut self) {
        self.work.plan.iter_mut().for_each(|u| *u = [0.0; 2]);
        self.work.costs.iter_mut().for_each(|c| *c = 0.0);
        self.work.ess = 0.0;
        self.executed = [[0.0; 2]; 2];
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
    /// Rollout costs S_k of the last iteration of the last call.
    pub fn sample_costs(&self) -> &[f32] {
        &self.work.costs
    }
    /// Effective sample size 1 / sum(w_k^2) of the last iteration, in [1, K].
    pub fn effective_sample_size(&self) -> f32 {
        self.work.ess
    }

    /// One control step: optimises the plan from `state` and returns the control to apply.
    /// In image mode `costmap` is required and must be as large as the camera image.
    pub fn command(&mut self, state: &State, costmap: Option<ImageCostmap<'_>>) -> Result<Control> {
        check_finite("state", state)?;
        let start: State;
        let mut image_term = None;
        let mut world_term = None;
        let mut projection: Option<Projection> = None;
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
            start = [0.0, 0.0, 0.0, state[ROLL], state[VX], state[VY], state[YAW_RATE]];
            let p = cam.projection(state[ROLL]);
            projection = Some(p);
            image_term = Some(ImageCrashCost {
                costmap: map,
                projection: p,
                coeff: self.config.crash_coeff,
                threshold: self.config.costmap_threshold,
                outside_cost: self.config.outside_image_cost,
                sticky: self.config.crash_sticky,
            });
        } else {
            if costmap.is_some() {
                return Err(Error::Usage("a costmap was given but this controller has no camera (image mode needs camera=...)".into()));
            }
            start = *state;
            world_term = self.world_map.as_deref().map(|map| WorldMapCost {
                map,
                track_coeff: self.config.track_coeff,
                coeff: self.config.crash_coeff,
                threshold: self.config.track_threshold,
                sticky: self.config.crash_sticky,
            });
        }
        let speed = SpeedCost { coeff: self.config.speed_coeff, desired: self.config.desired_speed };
        let mut terms: Vec<&dyn CostTerm> = vec![&speed];
        if let Some(t) = &image_term {
            terms.push(t);
        }
        if let Some(t) = &world_term {
            terms.push(t);
        }
        terms.extend(self.extra_costs.iter().map(|b| b.as_ref()));

        let ctx = Context {
            config: &self.config,
            model: &self.model,
            sampler: &self.sampler,
            step: self.step,
            executed: &self.executed,
            start: &start,
            terms: &terms,
        };
        let work = &mut self.work;
        for iteration in 0..self.config.iterations as u64 {
            match &self.pool {
                Some(p) => p.install(|| ctx.optimise(work, iteration)),
                None => ctx.optimise(work, iteration),
            }
        }

        let plan = &mut self.work.plan;
        let u0 = plan[0];
        self.nominal.resize(self.config.horizon, [0.0; 7]);
        self.model.rollout(&start, plan, self.config.dt, &mut self.nominal);
        self.nominal_pixels = match projection {
            Some(p) => self.nominal.iter().map(|s| p.ground_pixel(s[0], s[1])).collect(),
            None => Vec::new(),
        };
        // Warm start: shift by one step, repeating the last control.
        self.executed = [self.executed[1], u0];
        plan.rotate_left(1);
        let t = plan.len();
        plan[t - 1] = plan[t.saturating_sub(2)];
        self.step += 1;
        Ok(u0)
    }

}

/// Everything an optimisation iteration only reads.
struct Context<'a> {
    config: &'a MppiConfig,
    model: &'a BicycleModel,
    sampler: &'a NoiseSampler,
    step: u64,
    executed: &'a [Control; 2],
    start: &'a State,
    terms: &'a [&'a dyn CostTerm],
}

impl Context<'_> {
    /// One MPPI iteration: sample, roll out, weigh, update, smooth, clamp. Rollouts run in
    /// groups of [`LANES`] samples, structure of arrays, one group per rayon task.
    fn optimise(&self, work: &mut Work, iteration: u64) {
        let (k, t) = (self.config.num_samples, self.config.horizon);
        let (lo, hi) = (self.config.control_min, self.config.control_max);
        let pure_from = k - ((k as f32 * self.config.pure_noise_fraction) as usize).min(k - 1);
        let Work { plan, noise, costs, group_costs, ess } = work;
        let plan_now: &[Control] = plan;
        let (model, sampler, terms, start) = (self.model, self.sampler, self.terms, self.start);
        let dt = self.config.dt;
        let step = self.step;

        noise
            .par_chunks_mut(t)
            .zip(group_costs.par_iter_mut())
            .enumerate()
            .with_min_len(2)
            .for_each_init(
                || (vec![[[0.0f32; LANES]; 7]; t], vec![[[0.0f32; LANES]; 2]; t]),
                |(states, controls), (group, (noise, cost))| {
                    let first = group * LANES;
                    sampler.fill_lanes(step, iteration, first as u64, noise);
                    if group == 0 {
                        // Rollout 0 follows the plan itself.
                        noise.iter_mut().for_each(|e| {
                            e[0][0] = 0.0;
                            e[1][0] = 0.0;
                        });
                    }
                    // 1 for lanes sampled around the plan, 0 for pure-noise lanes.
                    let on_plan = f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| (first + l < pure_from) as u8 as f32));
                    let mut s: [Lanes; 7] = std::array::from_fn(|i| [start[i]; LANES]);
                    for i in 0..t {
                        for c in 0..2 {
                            let p = f32x8::splat(plan_now[i][c]);
                            let eps = f32x8::from(noise[i][c]);
                            let v = (on_plan * p + eps).max(f32x8::splat(lo[c])).min(f32x8::splat(hi[c]));
                            // The update moves the plan towards what was actually applied.
                            noise[i][c] = (v - p).to_array();
                            controls[i][c] = v.to_array();
                        }
                        model.step_lanes(&mut s, &controls[i], dt);
                        states[i] = s;
                    }
                    let mut total = [0.0f32; LANES];
                    for term in terms {
                        let c = term.rollout_cost_lanes(states, controls);
                        for l in 0..LANES {
                            total[l] += c[l];
                        }
                    }
                    // A NaN cost (a diverging rollout) must never win.
                    *cost = total.map(|v| if v.is_finite() { v } else { f32::MAX });
                },
            );
        for (dst, src) in costs.iter_mut().zip(group_costs.iter().flatten()) {
            *dst = *src;
        }

        // Weights exp(-(S - min S) / lambda), normalised; padding lanes weigh nothing.
        let min = costs.iter().copied().fold(f32::INFINITY, f32::min);
        let inv_lambda = 1.0 / self.config.temperature;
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
        smooth(&updated, self.executed, plan);
        for u in plan.iter_mut() {
            u[0] = u[0].clamp(lo[0], hi[0]);
            u[1] = u[1].clamp(lo[1], hi[1]);
        }
    }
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

#[cfg(test)]
mod tests;
