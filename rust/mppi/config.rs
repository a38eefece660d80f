//! MPPI configuration, with the paper's defaults (PAPER.md, "MPPI").

use crate::error::{check_non_negative, check_positive, Error, Result};

#[derive(Clone, Debug, PartialEq)]
// The bindings expose the fields as attributes; the struct stays plain Rust without the feature.
#[cfg_attr(feature = "python", pyo3::pyclass(get_all, set_all, from_py_object, module = "airl._core"))]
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
        }
    }
}

impl MppiConfig {
    pub fn validate(&self) -> Result<()> {
        if self.num_samples == 0 {
            return Err(Error::config("num_samples", "must be >= 1, got 0"));
        }
        if self.horizon == 0 {
            return Err(Error::config("horizon", "must be >= 1, got 0"));
        }
        if self.iterations == 0 {
            return Err(Error::config("iterations", "must be >= 1, got 0"));
        }
        if self.num_samples.saturating_mul(self.horizon) > 1 << 28 {
            return Err(Error::config("num_samples * horizon", "is too large (more than 2^28 sample-steps)"));
        }
        check_positive("dt", self.dt)?;
        check_positive("temperature", self.temperature)?;
        for (name, v) in [("noise_std[0]", self.noise_std[0]), ("noise_std[1]", self.noise_std[1])] {
            check_non_negative(name, v)?;
        }
        let k = self.num_samples as f32;
        if !(self.target_ess == 0.0 || (self.target_ess > 0.0 && self.target_ess <= k)) {
            return Err(Error::config("target_ess", format!("must be 0 (fixed temperature) or in (0, num_samples = {k}], got {}", self.target_ess)));
        }
        if self.delay_steps > self.horizon {
            return Err(Error::config("delay_steps", format!("must be in 0..=horizon ({}), got {}", self.horizon, self.delay_steps)));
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
