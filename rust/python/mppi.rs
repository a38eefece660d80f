use std::sync::Mutex;

use numpy::ndarray::{Ix1, Ix2, Ix3};
use numpy::{PyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use crate::errors::Py as _;

use super::camera::PyCamera;
use super::costmap::PyWorldMap;
use super::convert::{image_f32, opt, state_arg, to_numpy, Arg};
use super::costs::cost_terms;
use super::dynamics::PyBicycleModel;
use super::errors::{clash, moved, type_error, value_error};
use airl::costmap::ImageCostmap;
use airl::dynamics::{BicycleModel, State, VehicleParams};
use airl::mppi::{Arithmetic, Mppi, MppiConfig, Sampler};

super::convert::py_config! {
    /// MPPI's optimiser settings, with the paper's defaults; any field can be given by keyword.
    /// The cost terms carry their own parameters (`airl.costs`).
    PyMppiConfig(MppiConfig) as "MppiConfig" {
        /// Sampled control sequences per iteration (K).
        num_samples: usize,
        /// Steps per rollout (T).
        horizon: usize,
        /// Step length (s).
        dt: f32,
        /// Standard deviation of the control noise, [throttle, steering].
        noise_std: [f32; 2],
        /// Temperature lambda of the weights exp(-(S - min S) / lambda).
        temperature: f32,
        /// Optimisation iterations per control step.
        iterations: usize,
        /// Adapt lambda each iteration to this effective sample size (0: keep `temperature`).
        target_ess: f32,
        /// Plan from the state this many steps ahead (the actuation delay).
        delay_steps: usize,
        /// Share of rollouts that are pure noise around zero.
        pure_noise_fraction: f32,
        /// Lower bounds of [throttle, steering].
        control_min: [f32; 2],
        /// Upper bounds of [throttle, steering].
        control_max: [f32; 2],
        /// Seed of the noise: the same seed and inputs give bit-identical commands.
        seed: u64,
        /// Worker threads; 0 uses all cores. The result never depends on it.
        num_threads: usize,
        /// The actuators' first-order lag (s; 0: none): rollouts apply the commands through it.
        actuator_lag: f32,
        /// How the control noise is drawn: 'fast' (the planners'), or 'box_muller' (the bits
        /// the map expert's datasets were collected with).
        sampler: Sampler,
        /// How the rollouts step the model: 'fast' (the planners': divisions by parameters as
        /// products, the steering angle's sine and cosine unreduced), or 'exact' (the
        /// simulator's operations, the map expert's bits).
        arithmetic: Arithmetic,
    }
}

impl PyMppiConfig {
    /// `MppiConfig(desired_speed=...)`, from before the cost terms carried their parameters:
    /// kept for a `Mppi` built without `costs`, whose speed term then takes it.
    /// The cost terms' other old fields point to the term that owns them now.
    fn legacy_field(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<bool> {
        let new_home = match key {
            "speed_coeff" => Some("SpeedCost(coeff=...)"),
            "crash_coeff" => Some("ImageCrashCost(coeff=...)"),
            "crash_sticky" => Some("ImageCrashCost(sticky=...)"),
            _ => None,
        };
        if let Some(term) = new_home {
            return Err(moved(
                &format!("MppiConfig({key}=...)"),
                &format!("the cost terms carry their parameters now; give {term} in Mppi(config, model, costs=[...])"),
            ));
        }
        if key != "desired_speed" {
            return Ok(false);
        }
        super::convert::deprecated(value.py(), "MppiConfig(desired_speed=...)", "give the speed term its desired speed: Mppi(config, model, costs=[SpeedCost(desired_speed=...), ...])")?;
        let v = f32::arg(value, "desired_speed")?;
        self.deprecated.retain(|(k, _)| *k != "desired_speed");
        self.deprecated.push(("desired_speed", v));
        Ok(true)
    }
}

/// MPPI. With a `camera` it plans in image space on a costmap given to every `command`; with
/// a `world_map` it plans on the metric track map (the expert); with neither, on speed alone.
///
/// One `Mppi` may be shared by threads: calls are serialised by a lock (waited for without
/// the GIL), so they run one at a time and property reads wait for a running command.
#[pyclass(name = "Mppi", module = "airl._core", frozen)]
pub struct PyMppi {
    inner: Mutex<Mppi>,
}

impl PyMppi {
    /// The controller, locked; the wait happens without the GIL, so a command running on
    /// another thread (which released it) can finish.
    fn with<T: Send>(&self, py: Python<'_>, f: impl FnOnce(&mut Mppi) -> T + Send) -> PyResult<T> {
        py.detach(|| {
            let mut guard = self.inner.lock().map_err(|_| pyo3::exceptions::PyRuntimeError::new_err("Mppi: an earlier call failed inside the controller; build a new one"))?;
            Ok(f(&mut guard))
        })
    }
}

#[pymethods]
impl PyMppi {
    #[new]
    #[pyo3(signature = (config = None, model = None, camera = None, world_map = None, costs = None, *, keep_rollouts: "bool | None" = None))]
    fn new(
        config: Option<PyRef<'_, PyMppiConfig>>,
        model: Option<PyRef<'_, PyBicycleModel>>,
        camera: Option<PyRef<'_, PyCamera>>,
        world_map: Option<PyRef<'_, PyWorldMap>>,
        costs: Option<&Bound<'_, PyAny>>,
        keep_rollouts: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let keep = opt(keep_rollouts, "keep_rollouts", false)?;
        let model = match model {
            Some(m) => m.inner.clone(),
            None => BicycleModel::kinematic(VehicleParams::default()).py()?,
        };
        let (camera, world_map) = (camera.map(|c| c.inner.clone()), world_map.map(|m| m.inner.clone()));
        let legacy_speed = config.as_ref().and_then(|c| c.deprecated.iter().find(|(k, _)| *k == "desired_speed").map(|(_, v)| *v));
        let config = config.map_or_else(MppiConfig::default, |c| c.inner.clone());
        let inner = match costs {
            None if legacy_speed.is_some() => {
                let mut terms = airl::mppi::cost::default_costs(camera.is_some(), world_map.is_some());
                let speed = airl::mppi::cost::SpeedCost { desired: legacy_speed.unwrap_or_default(), ..Default::default() };
                speed.validate().py()?;
                terms[0] = Box::new(speed);
                Mppi::with_costs(config, model, camera, world_map, terms).py()?
            }
            None => Mppi::new(config, model, camera, world_map).py()?,
            Some(_) if legacy_speed.is_some() => {
                return Err(clash(
                    "costs",
                    "the given terms are the whole cost, so the config's desired_speed (MppiConfig(desired_speed=...)) would be ignored; give it to the speed term: SpeedCost(desired_speed=...)",
                ))
            }
            Some(list) => Mppi::with_costs(config, model, camera, world_map, cost_terms(list)?).py()?,
        };
        let mut inner = inner;
        if keep {
            inner.keep_rollouts(true);
        }
        Ok(Self { inner: Mutex::new(inner) })
    }

    /// One control step: returns `[throttle, steering]` (float32). `state` is
    /// `[x, y, yaw, roll, v_x, v_y, yaw_rate]`; in image mode only roll, v_x, v_y and yaw rate
    /// are read, and `costmap` (float32, (height, width) of the camera, C-contiguous, values
    /// finite) is required. The costmap is copied (80 kB at 160x128) before the GIL is
    /// released, so another Python thread may write it meanwhile.
    #[pyo3(signature = (state, costmap = None))]
    fn command<'py>(&self, py: Python<'py>, state: &Bound<'py, PyAny>, costmap: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let s: State = state_arg(state, "state")?;
        let pixels = match costmap {
            None => None,
            Some(obj) => {
                let arr = image_f32(obj, "costmap")?;
                let (h, w) = (arr.shape()[0], arr.shape()[1]);
                let data = arr.as_slice().map_err(|e| value_error("costmap", "a contiguous array", e))?.to_vec();
                airl::error::check_finite("costmap", &data).py()?;
                Some((data, w, h))
            }
        };
        let u = self.with(py, |m| match &pixels {
            None => m.command(&s, None),
            Some((data, w, h)) => ImageCostmap::new(data, *w, *h).and_then(|map| m.command(&s, Some(map))),
        })?.py()?;
        airl::error::check_finite("the command", &u).py()?;
        Ok(to_numpy(py, Ix1(2), u.to_vec()))
    }

    /// Forgets the plan and the executed controls.
    fn reset(&self, py: Python<'_>) -> PyResult<()> {
        self.with(py, |m| m.reset())
    }

    /// Replaces every cost term (a list, as `costs=` takes), keeping the plan: the next command
    /// is warm-started as before. For terms whose parameters change between steps (a desired
    /// speed, a learned out-of-view cost); a term of the other mode is a ValueError.
    fn set_costs(&self, py: Python<'_>, costs: &Bound<'_, PyAny>) -> PyResult<()> {
        let terms = cost_terms(costs)?;
        self.with(py, move |m| m.set_costs(terms))?.py()
    }

    /// 'image', 'world' or 'speed'.
    #[getter]
    fn mode(&self, py: Python<'_>) -> PyResult<&'static str> {
        self.with(py, |m| {
            if m.camera().is_some() {
                "image"
            } else if m.world_map().is_some() {
                "world"
            } else {
                "speed"
            }
        })
    }

    /// A read-only copy of the settings in use (build a new `Mppi` to change them).
    #[getter]
    fn config(&self, py: Python<'_>) -> PyResult<PyMppiConfig> {
        Ok(PyMppiConfig::frozen(self.with(py, |m| m.config().clone())?))
    }

    #[getter]
    fn model(&self, py: Python<'_>) -> PyResult<PyBicycleModel> {
        Ok(PyBicycleModel { inner: self.with(py, |m| m.model().clone())? })
    }

    /// The current plan (T, 2), already shifted for the next step.
    #[getter]
    fn plan<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let p = self.with(py, |m| m.plan().to_vec())?;
        Ok(to_numpy(py, Ix2(p.len(), 2), p.as_flattened().to_vec()))
    }

    /// The last command's plan rolled out without noise (T, 7): in the vehicle frame of the
    /// image pose in image mode, in the world frame otherwise. Empty before the first command.
    #[getter]
    fn nominal_trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let n = self.with(py, |m| m.nominal_trajectory().to_vec())?;
        Ok(to_numpy(py, Ix2(n.len(), 7), n.as_flattened().to_vec()))
    }

    /// Image mode: the nominal trajectory as pixels (T, 2) of (col, row); NaN where a point
    /// falls outside the image. Empty in world mode.
    #[getter]
    fn nominal_pixels<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let px = self.with(py, |m| m.nominal_pixels().to_vec())?;
        let flat = px.iter().flat_map(|p| p.map_or([f32::NAN; 2], |(u, v)| [u, v])).collect();
        Ok(to_numpy(py, Ix2(px.len(), 2), flat))
    }

    /// The sampled rollouts `indices` (ints < K, at most K of them) of the last iteration,
    /// (n, T, 7): re-rolled from the controls they were priced on, the trajectories behind
    /// `sample_costs`; in the frame of the image pose in image mode, as
    /// `nominal_trajectory` (to within float rounding). For drawing a subsample coloured by cost.
    #[pyo3(signature = (indices: "Sequence[int]"))]
    fn sampled_rollouts<'py>(&self, py: Python<'py>, indices: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let mut picked = Vec::new();
        let kind = indices.get_type().name()?;
        for item in indices.try_iter().map_err(|_| type_error("indices", "a sequence of ints", &kind))? {
            picked.push(usize::arg(&item?, "indices")?);
            if picked.len() > 1 << 20 {
                return Err(value_error("indices", "at most num_samples of them", "more"));
            }
        }
        let (n, rollouts) = (picked.len(), self.with(py, |m| m.sampled_rollouts(&picked))?.py()?);
        let t = rollouts.first().map_or(0, |r| r.len());
        Ok(to_numpy(py, Ix3(n, t, 7), rollouts.into_iter().flatten().flatten().collect()))
    }

    /// Rollout costs S_k of the last iteration (K,).
    /// Image mode, with `keep_rollouts=True`: where the last command's last iteration put the
    /// car in the costmap, each rollout weighted as MPPI weighed it (the weights sum to 1),
    /// counting the reference point or the `footprint`'s outline at every step, each point
    /// 1 / points. Returns `(visits (H, W) float32, outside, skipped)`: the weight out of view,
    /// and that of the rollouts lighter than `min_weight`, left out. The visits and `outside`
    /// sum to horizon * (1 - skipped). With `ImageCost(footprint=...)` of the same footprint,
    /// the visits are the gradient of the weighted mean cost per pixel, over `coeff`.
    #[pyo3(signature = (*, footprint: "tuple[float, float] | None" = None, footprint_offset: "float | None" = None, min_weight: "float | None" = None))]
    fn visitation<'py>(&self, py: Python<'py>, footprint: Option<&Bound<'py, PyAny>>, footprint_offset: Option<&Bound<'py, PyAny>>,
                       min_weight: Option<&Bound<'py, PyAny>>) -> PyResult<(Bound<'py, PyArrayDyn<f32>>, f32, f32)> {
        let footprint = super::costs::footprint(footprint, footprint_offset)?;
        let min_weight = opt(min_weight, "min_weight", airl::mppi::visitation::MIN_WEIGHT)?;
        let v = self.with(py, |m| m.visitation(footprint.as_ref(), min_weight))?.py()?;
        Ok((to_numpy(py, Ix2(v.height, v.width), v.map), v.outside, v.skipped))
    }

    /// Whether the controller keeps its rollouts for `visitation()`.
    #[getter]
    fn keep_rollouts(&self, py: Python<'_>) -> PyResult<bool> {
        self.with(py, |m| m.keeps_rollouts())
    }

    #[getter]
    fn sample_costs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let c = self.with(py, |m| m.sample_costs().to_vec())?;
        Ok(to_numpy(py, Ix1(c.len()), c))
    }

    /// The SIMD path its rollouts run on (`airl.build_info()["simd"]`, the process's).
    #[getter]
    fn simd(&self, py: Python<'_>) -> PyResult<&'static str> {
        self.with(py, |m| m.simd().name())
    }

    /// 1 / sum(w_k^2) of the last iteration: from 1 (one rollout dominates) to K.
    #[getter]
    fn effective_sample_size(&self, py: Python<'_>) -> PyResult<f32> {
        self.with(py, |m| m.effective_sample_size())
    }

    /// The temperature lambda of the last iteration: the config's, or the one chosen for
    /// `target_ess`.
    #[getter]
    fn temperature(&self, py: Python<'_>) -> PyResult<f32> {
        self.with(py, |m| m.temperature())
    }

    /// The names of the cost terms, in the order they are summed.
    #[getter]
    fn cost_names(&self, py: Python<'_>) -> PyResult<Vec<&'static str>> {
        self.with(py, |m| m.costs().iter().map(|c| c.name()).collect())
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        self.with(py, |m| {
            let c = m.config();
            let mode = if m.camera().is_some() { "image" } else if m.world_map().is_some() { "world" } else { "speed" };
            format!("Mppi(mode='{mode}', model='{}', num_samples={}, horizon={}, dt={})", m.model().name(), c.num_samples, c.horizon, c.dt)
        })
    }
}
