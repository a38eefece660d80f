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
    /// Desired forward speed v_d (m/s): 5.0 off-road, 2.5 on-road.
    pub desired_speed: f32,
    /// C_speed in C_speed (v_d - v_x)^2.
    pub speed_coeff: f32,
    /// C_crash: the cost of a step on a high-cost pixel or past the track border.
    pub crash_coeff: f32,
    /// Image mode: a pixel at or above this value is high cost (binary costmaps are 0 or 1).
    pub costmap_threshold: f32,
    /// Image mode: the cost of a predicted position outside the image or behind the camera
    /// (0 in the paper: what the camera cannot see is not penalised).
    pub outside_image_cost: f32,
    /// World mode: weight of the map value itself (0 centre line, 1 border) per step.
    pub track_coeff: f32,
    /// World mode: a map value at or above this is a crash (AutoRally's boundary threshold).
    pub track_threshold: f32,
    /// Once a rollout crashes, every later step pays C_crash too (AutoRally's crash flag), so
    /// an early crash costs more than a late one.
    pub crash_sticky: bool,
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
            dt: 0.02,
            noise_std: [0.35, 0.3],
            temperature: 1.0,
            iterations: 1,
            desired_speed: 5.0,
            speed_coeff: 1.8,
            crash_coeff: 0.9,
            costmap_threshold: 0.5,
            outside_image_cost: 0.0,
            track_coeff: 0.0,
            track_threshold: 1.0,
            crash_sticky: true,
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
        for (name, v) in [
            ("noise_std[0]", self.noise_std[0]),
            ("noise_std[1]", self.noise_std[1]),
            ("speed_coeff", self.speed_coeff),
            ("crash_coeff", self.crash_coeff),
            ("outside_image_cost", self.outside_image_cost),
            ("track_coeff", self.track_coeff),
            ("track_threshold", self.track_threshold),
        ] {
            check_non_negative(name, v)?;
        }
        for (name, v) in [("desired_speed", self.desired_speed), ("costmap_threshold", self.costmap_threshold)] {
            if !v.is_finite() {
                return Err(Error::config(name, format!("must be finite, got {v}")));
            }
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
