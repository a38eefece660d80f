use numpy::ndarray::Ix2;
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use super::convert::{self, floats, rows, to_numpy, vector, Wrap};
use super::errors::value_error;
use crate::dynamics::{BicycleModel, Dynamics, Integrator, State, VehicleParams};

#[pymethods]
impl VehicleParams {
    /// AutoRally-like defaults; any field can be given by keyword.
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn py_new(py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Py<Self>> {
        let obj = Py::new(py, VehicleParams::default())?;
        super::apply_kwargs(obj.bind(py).as_any(), kwargs)?;
        obj.borrow(py).validate()?;
        Ok(obj)
    }

    #[getter(wheelbase)]
    fn py_wheelbase(&self) -> f32 {
        self.wheelbase()
    }

    fn __repr__(&self) -> String {
        format!("{self:?}")
    }

    fn __eq__(&self, other: &Self) -> bool {
        self == other
    }
}

/// The vehicle model MPPI rolls out: `BicycleModel("kinematic")` or `BicycleModel("dynamic")`.
#[pyclass(name = "BicycleModel", module = "airl._core", frozen)]
pub struct PyBicycleModel {
    pub inner: BicycleModel,
}

#[pymethods]
impl PyBicycleModel {
    #[new]
    #[pyo3(signature = (kind = "kinematic", params = None, integrator = None, substeps = None))]
    fn new(kind: &str, params: Option<VehicleParams>, integrator: Option<Wrap<Integrator>>, substeps: Option<u32>) -> PyResult<Self> {
        let mut model = convert::model(kind, params.unwrap_or_default())?;
        if let Some(Wrap(i)) = integrator {
            model = model.with_integrator(i);
        }
        if let Some(n) = substeps {
            model = model.with_substeps(n)?;
        }
        Ok(Self { inner: model })
    }

    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.name()
    }

    #[getter]
    fn params(&self) -> VehicleParams {
        self.inner.params().clone()
    }

    #[getter]
    fn integrator(&self) -> &'static str {
        Wrap::<Integrator>::name(self.inner.integrator())
    }

    #[getter]
    fn substeps(&self) -> u32 {
        self.inner.substeps()
    }

    /// The state after one step of `dt` seconds.
    #[pyo3(signature = (state, control, dt = None))]
    fn step<'py>(&self, py: Python<'py>, state: &Bound<'py, PyAny>, control: &Bound<'py, PyAny>, dt: Option<f32>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let dt = dt.unwrap_or(crate::DT);
        let s: State = vector(state, "state")?;
        let u = vector::<2>(control, "control")?;
        crate::error::check_finite("state", &s)?;
        crate::error::check_finite("control", &u)?;
        crate::error::check_positive("dt", dt)?;
        Ok(to_numpy(py, numpy::ndarray::Ix1(7), self.inner.step(&s, &u, dt).to_vec()))
    }

    /// The state derivative.
    fn derivative<'py>(&self, py: Python<'py>, state: &Bound<'py, PyAny>, control: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let s: State = vector(state, "state")?;
        let u = vector::<2>(control, "control")?;
        Ok(to_numpy(py, numpy::ndarray::Ix1(7), self.inner.derivative(&s, &u).to_vec()))
    }

    /// Rolls control sequences out. `states` (7,) with `controls` (T, 2) gives (T, 7);
    /// `states` (N, 7) with `controls` (N, T, 2) gives (N, T, 7), in parallel, without the GIL.
    #[pyo3(signature = (states, controls, dt = None))]
    fn rollout<'py>(&self, py: Python<'py>, states: &Bound<'py, PyAny>, controls: &Bound<'py, PyAny>, dt: Option<f32>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let dt = dt.unwrap_or(crate::DT);
        crate::error::check_positive("dt", dt)?;
        let (s0, single) = rows::<7>(states, "states")?;
        let (u, shape) = floats(controls, "controls")?;
        let n = s0.len();
        let t = match (single, shape.as_slice()) {
            (true, [t, 2]) => *t,
            (false, [m, t, 2]) if *m == n => *t,
            _ => {
                let want = if single { "(T, 2) for one state".to_string() } else { format!("({n}, T, 2) for {n} states") };
                return Err(value_error("controls", &want, format!("shape {shape:?}")));
            }
        };
        let s0: Vec<State> = s0.iter().map(|r| std::array::from_fn(|i| r[i] as f32)).collect();
        let u: Vec<[f32; 2]> = u.chunks_exact(2).map(|c| [c[0] as f32, c[1] as f32]).collect();
        for s in &s0 {
            crate::error::check_finite("states", s)?;
        }
        crate::error::check_finite("controls", u.as_flattened())?;
        let model = &self.inner;
        let out: Vec<f32> = py.detach(|| {
            let mut out = vec![[0.0f32; 7]; n * t];
            if t > 0 {
                out.par_chunks_mut(t).zip(u.par_chunks(t)).zip(s0.par_iter()).for_each(|((o, c), s)| model.rollout(s, c, dt, o));
            }
            out.into_flattened()
        });
        let arr = to_numpy(py, Ix2(n * t, 7), out);
        let shape: Vec<usize> = if single { vec![t, 7] } else { vec![n, t, 7] };
        arr.reshape(shape)
    }

    fn __repr__(&self) -> String {
        format!("BicycleModel('{}', integrator='{}', substeps={})", self.inner.name(), self.integrator(), self.inner.substeps())
    }
}
