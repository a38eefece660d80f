//! MPPI configuration, with the paper's defaults (PAPER.md, "MPPI").

use crate::error::{check_non_negative, check_positive, Error, Result};
pub use super::sampler::Sampler;
pub use crate::dynamics::Arithmetic;

/// The bounds every config is held to, so that no setting allocates without limit or runs
/// without end.
pub const MAX_SAMPLES: usize = 1 << 20;
pub const MAX_HORIZON: usize = 10_000;
/// K x T: the noise buffer is 8 bytes per sample-step (128 MiB at the bound).
pub const MAX_SAMPLE_STEPS: usize = 1 << 24;
pub const MAX_ITERATIONS: usize = 100;

/// The most worker threads a config may ask for: 16 per core, at most 1024.
pub fn max_threads() -> usize {
    (16 * std::thread::available_parallelism().map_or(1, |n| n.get())).min(1024)
}

#[derive(Clone, Debug, PartialEq)]
pub struct MppiConfig {
    /// Sampled control sequences per iteration (K).
    pub num_samples: usize,
    /// Steps per rollout (T). 60 steps of 0.02 s is about 6 m at 5 m/s: all of the drivable
    /// view of the camera.
    pub horizon: usize,
    /// Step length (s): 50 Hz.
    pub dt: f32,
    /// Standard deviation of the control noise, `[throttle, steering]`.
    pub noise_std: [f32; 2],
    /// Temperature lambda of the weights exp(-(S - min S) / lambda).
    pub temperature: f32,
    /// Optimisation iterations per control step (AutoRally's `num_iters`; the paper's "K=2"
    /// most likely means 2).
    pub iterations: usize,
    /// Adapt the temperature at every iteration so that the effective sample size
    /// 1 / sum(w^2) is this many rollouts (0: keep `temperature` fixed). At rest the speed
    /// term's spread makes a fixed lambda put all the weight on a few rollouts; a target
    /// sample size keeps the average over many.
    pub target_ess: f32,
    /// Plan from the state this many steps of `dt` ahead, predicted with the controls already
    /// sent and not yet applied (the actuation delay; the simulator's is one step).
    pub delay_steps: usize,
    /// Share of rollouts that are pure noise around zero instead of around the current plan.
    pub pure_noise_fraction: f32,
    /// Lower and upper bounds of `[throttle, steering]`.
    pub control_min: [f32; 2],
    pub control_max: [f32; 2],
    /// Seed of the noise: the same seed and inputs give bit-identical commands.
    pub seed: u64,
    /// Worker threads; 0 uses rayon's global pool (all cores). The result never depends on it.
    pub num_threads: usize,
    /// The actuators' first-order lag (s; 0: none, the paper's): rollouts apply the commands
    /// through u_a += dt / (lag + dt) (u - u_a), from the last command sent. For a car whose
    /// throttle and steering respond slowly.
    pub actuator_lag: f32,
    /// How the control noise is drawn: [`Sampler::Fast`] for planning, [`Sampler::BoxMuller`]
    /// for the bits the map expert's datasets were collected with.
    pub sampler: Sampler,
    /// How the rollouts step the model: [`Arithmetic::Fast`] for planning, [`Arithmetic::Exact`]
    /// for the simulator's operations (the map expert's bits).
    pub arithmetic: Arithmetic,
}

impl Default for MppiConfig {
    fn default() -> Self {
        Self {
            num_samples: 2048,
            horizon: 60,
            dt: crate::DT,
            noise_std: [0.35, 0.3],
            temperature: 1.0,
            iterations: 1,
            target_ess: 0.0,
            delay_steps: 0,
            pure_noise_fraction: 0.01,
            control_min: [-1.0, -1.0],
            control_max: [1.0, 1.0],
            seed: 0,
            num_threads: 0,
            actuator_lag: 0.0,
            sampler: Sampler::default(),
            arithmetic: Arithmetic::default(),
        }
    }
}

impl MppiConfig {
    pub fn validate(&self) -> Result<()> {
        for (name, v, max) in [
            ("num_samples", self.num_samples, MAX_SAMPLES),
            ("horizon", self.horizon, MAX_HORIZON),
            ("iterations", self.iterations, MAX_ITERATIONS),
        ] {
            if !(1..=max).contains(&v) {
                return Err(Error::config(name, format!("must be in 1..={max}, got {v}")));
            }
        }
        if self.num_samples * self.horizon > MAX_SAMPLE_STEPS {
            return Err(Error::config(
                "num_samples * horizon",
                format!("must be at most {MAX_SAMPLE_STEPS}, got {} ({} MiB of noise)", self.num_samples * self.horizon, (self.num_samples * self.horizon * 8) >> 20),
            ));
        }
        if self.num_threads > max_threads() {
            // A bound, so that a typo cannot spawn thousands of threads: past a few per core they
            // only wait for the cores (each costs a stack), and the result never depends on it.
            return Err(Error::config(
                "num_threads",
                format!("must be in 0..={} (0 = all cores; at most 16 per core, since more only queue for the {} cores and each costs a stack), got {}",
                        max_threads(), max_threads() / 16, self.num_threads),
            ));
        }
        check_positive("dt", self.dt)?;
        if self.dt > 1.0 {
            return Err(Error::config("dt", format!("must be at most 1 s, got {}", self.dt)));
        }
        // The weights divide by lambda: a subnormal one overflows them.
        check_positive("temperature", self.temperature)?;
        for (name, v) in [("noise_std[0]", self.noise_std[0]), ("noise_std[1]", self.noise_std[1])] {
            check_non_negative(name, v)?;
            if v > 10.0 {
                return Err(Error::config(name, format!("must be at most 10 (the controls span [-1, 1]), got {v}")));
            }
        }
        let k = self.num_samples as f32;
        if !(self.target_ess == 0.0 || (self.target_ess > 0.0 && self.target_ess <= k)) {
            return Err(Error::config("target_ess", format!("must be 0 (fixed temperature) or in (0, num_samples = {k}], got {}", self.target_ess)));
        }
        if self.delay_steps > self.horizon {
            return Err(Error::config("delay_steps", format!("must be in 0..=horizon ({}), got {}", self.horizon, self.delay_steps)));
        }
        if !(0.0..=10.0).contains(&self.actuator_lag) {
            return Err(Error::config("actuator_lag", format!("must be in [0, 10] s, got {}", self.actuator_lag)));
        }
        if !(0.0..=1.0).contains(&self.pure_noise_fraction) {
            return Err(Error::config("pure_noise_fraction", format!("must be in [0, 1], got {}", self.pure_noise_fraction)));
        }
        for i in 0..2 {
            let (lo, hi) = (self.control_min[i], self.control_max[i]);
            if !(lo.is_finite() && hi.is_finite() && lo <= hi && lo >= -1.0 && hi <= 1.0) {
                return Err(Error::config(
                    "control bounds",
                    format!("need -1 <= control_min <= control_max <= 1, got [{lo}, {hi}] for control {i}"),
                ));
            }
        }
        Ok(())
    }
}
