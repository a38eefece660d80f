//! One MPPI iteration: sample, roll out, weigh, update, smooth, clamp.

use rayon::prelude::*;

use super::rollout::{lag_alpha, Rollouts, Scratch, PAIR};
use super::{smooth, temperature_for_ess, CostContext, CostTerm, MppiConfig, NoiseSampler, Work};
use crate::dynamics::{BicycleModel, Control, Lanes, State, LANES};
use crate::simd::{f32x8, Simd};

/// Groups of LANES samples per block of the weighted sum. Fixed, so the summation order, and
/// hence every bit of the result, does not depend on the number of threads.
const REDUCE_GROUPS: usize = 8;

/// Everything an optimisation iteration only reads.
pub(super) struct Context<'a> {
    pub(super) config: &'a MppiConfig,
    pub(super) model: &'a BicycleModel,
    pub(super) sampler: &'a NoiseSampler,
    pub(super) step: u64,
    pub(super) executed: [Control; 2],
    pub(super) start: &'a State,
    pub(super) terms: &'a [&'a dyn CostTerm],
    pub(super) context: &'a CostContext<'a>,
    pub(super) simd: Simd,
}

impl Context<'_> {
    /// One MPPI iteration: sample, roll out, weigh, update, smooth, clamp. Rollouts run in
    /// groups of [`LANES`] samples, structure of arrays, one group per rayon task.
    pub(super) fn optimise(&self, work: &mut Work, iteration: u64) {
        let (k, t) = (self.config.num_samples, self.config.horizon);
        let (lo, hi) = (self.config.control_min, self.config.control_max);
        let pure_from = k - ((k as f32 * self.config.pure_noise_fraction) as usize).min(k - 1);
        let Work { plan, noise, costs, group_costs, ess, temperature, sampled_plan, weights, inv_norm: kept_inv_norm, trace } = work;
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
        // With kept rollouts, each pair also writes its positions for the visitation.
        let traces: Vec<Option<&mut [[Lanes; 3]]>> =
            if trace.is_empty() { (0..group_costs.len().div_ceil(PAIR)).map(|_| None).collect() } else { trace.chunks_mut(PAIR * t).map(Some).collect() };
        noise
            .par_chunks_mut(PAIR * t)
            .zip(group_costs.par_chunks_mut(PAIR))
            .zip(traces)
            .enumerate()
            .for_each_init(
                || Scratch::new(t),
                |scratch, (pair, ((noise, cost), trace))| {
                    rollouts.pair_kernel(pair, noise, cost, scratch);
                    if let Some(trace) = trace {
                        scratch.positions_into(trace);
                    }
                },
            );
        for (dst, src) in costs.iter_mut().zip(group_costs.iter().flatten()) {
            *dst = *src;
        }

        // Weights exp(-(S - min S) / lambda), normalised; padding lanes weigh nothing.
        let min = costs.iter().copied().fold(f32::INFINITY, f32::min);
        *temperature = if self.config.target_ess > 0.0 { temperature_for_ess(costs, min, self.config.target_ess, self.simd) } else { self.config.temperature };
        let inv_lambda = 1.0 / *temperature;
        weights.clear();
        weights.resize(group_costs.len() * LANES, 0.0);
        for (w, c) in weights.iter_mut().zip(costs.iter()) {
            *w = (-(c - min) * inv_lambda).exp();
        }
        let norm: f64 = weights.iter().map(|w| *w as f64).sum();
        let inv_norm = (1.0 / norm) as f32;
        *kept_inv_norm = inv_norm;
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
