use numpy::ndarray::{Ix1, Ix2};
use numpy::{PyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::camera::PyCamera;
use super::costmap::PyWorldMap;
use super::convert::{image_f32, to_numpy, vector};
use super::costs::cost_terms;
use super::dynamics::PyBicycleModel;
use super::errors::value_error;
use crate::costmap::ImageCostmap;
use crate::dynamics::{BicycleModel, State, VehicleParams};
use crate::mppi::{Mppi, MppiConfig};

#[pymethods]
impl MppiConfig {
    /// The paper's defaults; any field can be given by keyword.
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn py_new(py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Py<Self>> {
        let obj = Py::new(py, MppiConfig::default())?;
        super::apply_kwargs(obj.bind(py).as_any(), kwargs)?;
        obj.borrow(py).validate()?;
        Ok(obj)
    }

    fn __repr__(&self) -> String {
        format!("{self:?}")
    }

    fn __eq__(&self, other: &Self) -> bool {
        self == other
    }
}

/// MPPI. With a `camera` it plans in image space on a costmap given to every `command`; with
/// a `world_map` it plans on the metric track map (the expert); with neither, on speed alone.
#[pyclass(name = "Mppi", module = "airl._core")]
pub struct PyMppi {
    inner: Mppi,
}

#[pymethods]
impl PyMppi {
    #[new]
    #[pyo3(signature = (config = None, model = None, camera = None, world_map = None, costs = None))]
    fn new(
        config: Option<MppiConfig>,
        model: Option<PyRef<'_, PyBicycleModel>>,
        camera: Option<PyRef<'_, PyCamera>>,
        world_map: Option<PyRef<'_, PyWorldMap>>,
        costs: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let model = match model {
            Some(m) => m.inner.clone(),
            None => BicycleModel::kinematic(VehicleParams::default())?,
        };
        let (camera, world_map) = (camera.map(|c| c.inner.clone()), world_map.map(|m| m.inner.clone()));
        let config = config.unwrap_or_default();
        let inner = match costs {
            None => Mppi::new(config, model, camera, world_map)?,
            Some(list) => Mppi::with_costs(config, model, camera, world_map, cost_terms(list)?)?,
        };
        Ok(Self { inner })
    }

    /// One control step: returns `[throttle, steering]` (float32). `state` is
    /// `[x, y, yaw, roll, v_x, v_y, yaw_rate]`; in image mode only roll, v_x, v_y and yaw rate
    /// are read, and `costmap` (float32, (height, width) of the camera, C-contiguous) is
    /// required. The GIL is released while it runs.
    #[pyo3(signature = (state, costmap = None))]
    fn command<'py>(&mut self, py: Python<'py>, state: &Bound<'py, PyAny>, costmap: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let s: State = vector(state, "state")?;
        let u = match costmap {
            None => {
                let inner = &mut self.inner;
                py.detach(|| inner.command(&s, None))?
            }
            Some(obj) => {
                let arr = image_f32(obj, "costmap")?;
                let (h, w) = (arr.shape()[0], arr.shape()[1]);
                let data = arr.as_slice().map_err(|e| value_error("costmap", "a contiguous array", e))?;
                let inner = &mut self.inner;
                py.detach(|| {
                    let map = ImageCostmap::new(data, w, h)?;
                    inner.command(&s, Some(map))
                })?
            }
        };
        Ok(to_numpy(py, Ix1(2), u.to_vec()))
    }

    /// Forgets the plan and the executed controls.
    fn reset(&mut self) {
        self.inner.reset()
    }

    /// 'image', 'world' or 'speed'.
    #[getter]
    fn mode(&self) -> &'static str {
        if self.inner.camera().is_some() {
            "image"
        } else if self.inner.world_map().is_some() {
            "world"
        } else {
            "speed"
        }
    }

    #[getter]
    fn config(&self) -> MppiConfig {
        self.inner.config().clone()
    }

    #[getter]
    fn model(&self) -> PyBicycleModel {
        PyBicycleModel { inner: self.inner.model().clone() }
    }

    /// The current plan (T, 2), already shifted for the next step.
    #[getter]
    fn plan<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f32>> {
        let p = self.inner.plan();
        to_numpy(py, Ix2(p.len(), 2), p.as_flattened().to_vec())
    }

    /// The last command's plan rolled out without noise (T, 7): in the vehicle frame of the
    /// image pose in image mode, in the world frame otherwise. Empty before the first command.
    #[getter]
    fn nominal_trajectory<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f32>> {
        let n = self.inner.nominal_trajectory();
        to_numpy(py, Ix2(n.len(), 7), n.as_flattened().to_vec())
    }

    /// Image mode: the nominal trajectory as pixels (T, 2) of (col, row); NaN where a point
    /// falls outside the image. Empty in world mode.
    #[getter]
    fn nominal_pixels<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f32>> {
        let px = self.inner.nominal_pixels();
        let flat = px.iter().flat_map(|p| p.map_or([f32::NAN; 2], |(u, v)| [u, v])).collect();
        to_numpy(py, Ix2(px.len(), 2), flat)
    }

    /// Rollout costs S_k of the last iteration (K,).
    #[getter]
    fn sample_costs<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f32>> {
        let c = self.inner.sample_costs();
        to_numpy(py, Ix1(c.len()), c.to_vec())
    }

    /// 1 / sum(w_k^2) of the last iteration: from 1 (one rollout dominates) to K.
    #[getter]
    fn effective_sample_size(&self) -> f32 {
        self.inner.effective_sample_size()
    }

    /// The temperature lambda of the last iteration: the config's, or the one chosen for
    /// `target_ess`.
    #[getter]
    fn temperature(&self) -> f32 {
        self.inner.temperature()
    }

    /// The names of the cost terms, in the order they are summed.
    #[getter]
    fn cost_names(&self) -> Vec<&'static str> {
        self.inner.costs().iter().map(|c| c.name()).collect()
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!("Mppi(mode='{}', model='{}', num_samples={}, horizon={}, dt={})", self.mode(), self.inner.model().name(), c.num_samples, c.horizon, c.dt)
    }
}
