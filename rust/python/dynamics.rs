use numpy::ndarray::Ix2;
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use crate::errors::Py as _;
use rayon::prelude::*;

use super::convert::{self, floats, rows, to_numpy, Arg, Given, Wrap};
use super::errors::value_error;
use airl::dynamics::{BicycleModel, Dynamics, Integrator, State, VehicleParams};

convert::py_config! {
    /// Physical parameters, AutoRally-like by default (see PAPER.md, "The AutoRally platform").
    /// Each is checked against a physical range; `wheelbase` is lf + lr.
    PyVehicleParams(VehicleParams) as "VehicleParams" {
        /// Mass (kg).
        mass: f32,
        /// Yaw moment of inertia (kg m^2).
        iz: f32,
        /// CG to front axle (m).
        lf: f32,
        /// CG to rear axle (m).
        lr: f32,
        /// CG height above the ground (m).
        cg_height: f32,
        /// Wheel radius (m).
        wheel_radius: f32,
        /// Track width (m).
        track_width: f32,
        /// Front wheel angle at steering = 1 (rad).
        max_steer: f32,
        /// Longitudinal force at throttle = 1 (N).
        max_drive_force: f32,
        /// Braking force at throttle = -1 (N).
        max_brake_force: f32,
        /// Aerodynamic drag: force = drag * v_x |v_x| (N s^2 / m^2).
        drag: f32,
        /// Rolling resistance coefficient: force = c * m * g.
        rolling_resistance: f32,
        /// Magic-formula stiffness factor B (1/rad).
        tyre_b: f32,
        /// Magic-formula shape factor C.
        tyre_c: f32,
        /// Tyre-road friction coefficient mu.
        friction: f32,
        /// Roll stiffness (N m / rad).
        roll_stiffness: f32,
        /// Roll damping (N m s / rad).
        roll_damping: f32,
        /// Below this forward speed (m/s) the dynamic model blends into the kinematic one.
        low_speed: f32,
    }
    methods {
        /// lf + lr (m).
        #[getter]
        fn wheelbase(&self) -> f32 {
            self.inner.wheelbase()
        }

        /// The net longitudinal force (N) the models apply, for a foreign car model to match:
        /// `max_drive_force * throttle` for throttle >= 0, else `max_brake_force * throttle *
        /// s` (brakes, never reverses), minus `drag * v_x |v_x|` and `rolling_resistance *
        /// mass * 9.81 * s`, where `s = v_x / sqrt(v_x^2 + 0.01)` is a smooth sign.
        /// `throttle` in [-1, 1], `v_x` in m/s. The acceleration is this over `mass`.
        #[pyo3(signature = (throttle: "float", v_x: "float"))]
        fn longitudinal_force(&self, throttle: &Bound<'_, PyAny>, v_x: &Bound<'_, PyAny>) -> PyResult<f32> {
            let throttle = f32::arg(throttle, "throttle")?;
            let v_x = f32::arg(v_x, "v_x")?;
            if !(-1.0..=1.0).contains(&throttle) {
                return Err(value_error("throttle", "a float in [-1, 1]", throttle));
            }
            if !(v_x.abs() <= 1e3) {
                return Err(value_error("v_x", "a float in [-1000, 1000] m/s", v_x));
            }
            Ok(self.inner.longitudinal_force(throttle, v_x))
        }
    }
}

impl PyVehicleParams {
    /// No field has an old name.
    fn legacy_field(&mut self, _key: &str, _value: &Bound<'_, PyAny>) -> PyResult<bool> {
        Ok(false)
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
    fn new(kind: &str, params: Option<PyRef<'_, PyVehicleParams>>, integrator: Option<Wrap<Integrator>>, substeps: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let params = params.map_or_else(VehicleParams::default, |p| p.inner.clone());
        let mut model = BicycleModel::from_name(kind, params).py()?; // refuses a diverging model
        let changed = integrator.is_some() || substeps.is_some();
        if let Some(Wrap(i)) = integrator {
            model = model.with_integrator(i);
        }
        if let Some(n) = substeps {
            model = model.with_substeps(convert::Arg::arg(n, "substeps")?).py()?;
        }
        if changed {
            model.check_stable(airl::DT).py()?;
        }
        Ok(Self { inner: model })
    }

    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.name()
    }

    /// A read-only copy of the parameters.
    #[getter]
    fn params(&self) -> PyVehicleParams {
        PyVehicleParams::frozen(self.inner.params().clone())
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
    #[pyo3(signature = (state, control, dt: "float" = Given::OUT))]
    fn step<'py>(&self, py: Python<'py>, state: &Bound<'py, PyAny>, control: &Bound<'py, PyAny>, dt: Given<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let dt = dt_arg(dt)?;
        let s = convert::state_arg(state, "state")?;
        let u = convert::control_arg(control, "control")?;
        let next = self.inner.step(&s, &u, dt);
        airl::error::check_finite("the stepped state", &next).py()?;
        Ok(to_numpy(py, numpy::ndarray::Ix1(7), next.to_vec()))
    }

    /// The state derivative.
    fn derivative<'py>(&self, py: Python<'py>, state: &Bound<'py, PyAny>, control: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let s = convert::state_arg(state, "state")?;
        let u = convert::control_arg(control, "control")?;
        let d = self.inner.derivative(&s, &u);
        airl::error::check_finite("the derivative", &d).py()?;
        Ok(to_numpy(py, numpy::ndarray::Ix1(7), d.to_vec()))
    }

    /// Rolls control sequences out. `states` (7,) with `controls` (T, 2) gives (T, 7);
    /// `states` (N, 7) with `controls` (N, T, 2) gives (N, T, 7), in parallel, without the GIL.
    #[pyo3(signature = (states, controls, dt: "float" = Given::OUT))]
    fn rollout<'py>(&self, py: Python<'py>, states: &Bound<'py, PyAny>, controls: &Bound<'py, PyAny>, dt: Given<'py>) -> PyResult<Bound<'py, PyArrayDyn<f32>>> {
        let dt = dt_arg(dt)?;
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
            convert::check_state(s, "states")?;
        }
        airl::error::check_finite("controls", u.as_flattened()).py()?;
        let model = &self.inner;
        let out: Vec<f32> = py.detach(|| {
            let mut out = vec![[0.0f32; 7]; n * t];
            if t > 0 {
                out.par_chunks_mut(t).zip(u.par_chunks(t)).zip(s0.par_iter()).for_each(|((o, c), s)| model.rollout(s, c, dt, o));
            }
            out.into_flattened()
        });
        airl::error::check_finite("the rolled-out states", &out).py()?;
        let arr = to_numpy(py, Ix2(n * t, 7), out);
        let shape: Vec<usize> = if single { vec![t, 7] } else { vec![n, t, 7] };
        arr.reshape(shape)
    }

    fn __repr__(&self) -> String {
        format!("BicycleModel('{}', integrator='{}', substeps={})", self.inner.name(), self.integrator(), self.inner.substeps())
    }
}

/// A step length: positive (a normal float) and at most 1 s; the core's DT by default.
fn dt_arg(dt: Given<'_>) -> PyResult<f32> {
    let dt = dt.or("dt", airl::DT)?;
    airl::error::check_positive("dt", dt).py()?;
    if dt > 1.0 {
        return Err(super::errors::value_error("dt", "at most 1 s", dt));
    }
    Ok(dt)
}
