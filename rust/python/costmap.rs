//! Bindings of `airl::costmap`: the metric world map.

use std::sync::Arc;

use numpy::{PyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use crate::errors::Py as _;

use super::convert::{finite_rows, image_f32, opt, to_numpy, vector, Arg};
use super::errors::value_error;
use airl::costmap::{WorldMap, DEFAULT_OUTSIDE_VALUE};

/// A metric grid map for world mode: `data[j, i]` is the value at world point
/// `(origin[0] + i * resolution, origin[1] + j * resolution)`, in the AutoRally convention
/// (0 on the centre line, 1 on the border, above 1 off the track).
#[pyclass(name = "WorldMap", module = "airl._core", frozen)]
pub struct PyWorldMap {
    pub inner: Arc<WorldMap>,
}

#[pymethods]
impl PyWorldMap {
    #[new]
    #[pyo3(signature = (data, origin, resolution: "float", outside_value: "float | None" = None))]
    fn new(data: &Bound<'_, PyAny>, origin: &Bound<'_, PyAny>, resolution: &Bound<'_, PyAny>, outside_value: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let outside_value = opt(outside_value, "outside_value", DEFAULT_OUTSIDE_VALUE)?;
        let resolution = f32::arg(resolution, "resolution")?;
        let arr = image_f32(data, "world map data")?;
        let shape = arr.shape().to_vec();
        let values = arr.as_slice().map_err(|e| value_error("world map data", "a contiguous array", e))?.to_vec();
        let origin = vector::<2>(origin, "origin")?;
        if !outside_value.is_finite() {
            return Err(value_error("outside_value", "a finite number", outside_value));
        }
        let mut map = WorldMap::new(values, shape[0], shape[1], origin, resolution).py()?;
        map.outside_value = outside_value;
        Ok(Self { inner: Arc::new(map) })
    }

    #[getter]
    fn shape(&self) -> (usize, usize) {
        (self.inner.rows(), self.inner.cols())
    }
    #[getter]
    fn origin(&self) -> (f32, f32) {
        let o = self.inner.origin();
        (o[0], o[1])
    }
    #[getter]
    fn resolution(&self) -> f32 {
        self.inner.resolution()
    }
    #[getter]
    fn outside_value(&self) -> f32 {
        self.inner.outside_value
    }

    /// Bilinear values at world points (N, 2).
    fn value<'py>(&self, py: Python<'py>, points: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let (pts, _) = finite_rows::<2>(points, "points")?;
        let v: Vec<f32> = pts.iter().map(|p| self.inner.value(p[0] as f32, p[1] as f32)).collect();
        Ok(to_numpy(py, numpy::ndarray::Ix1(v.len()), v))
    }

    fn __repr__(&self) -> String {
        format!("WorldMap(shape={:?}, origin={:?}, resolution={})", self.shape(), self.origin(), self.inner.resolution())
    }
}
