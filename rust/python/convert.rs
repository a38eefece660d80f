//! numpy <-> Rust at the edge: every input is checked here, with an error that says what was
//! expected, before the core sees it.

use numpy::ndarray::{Array, Dimension, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArray2, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use crate::errors::Py as _;

use super::errors::{type_error, value_error};
use airl::dynamics::Integrator;
use airl::mppi::{Arithmetic, Sampler};
use airl::world::{Border, Surface};

fn describe(obj: &Bound<'_, PyAny>) -> String {
    match obj.cast::<PyUntypedArray>() {
        Ok(a) => format!("an array of dtype {} and shape {:?}", a.dtype(), a.shape()),
        Err(_) => obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into()),
    }
}

/// Any float32/float64 array, or a (nested) sequence of numbers, as f64 values and a shape.
/// Small inputs only (states, controls, points): it copies, so any memory layout works.
pub fn floats(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<f64>, Vec<usize>)> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        let a = a.readonly();
        let v = a.as_array();
        return Ok((v.iter().copied().collect(), v.shape().to_vec()));
    }
    if let Ok(a) = obj.cast::<PyArrayDyn<f32>>() {
        let a = a.readonly();
        let v = a.as_array();
        return Ok((v.iter().map(|x| *x as f64).collect(), v.shape().to_vec()));
    }
    if obj.cast::<PyUntypedArray>().is_ok() {
        return Err(type_error(what, "a float32 or float64 array", describe(obj)));
    }
    // Lists and tuples of numbers, up to three levels deep.
    if let Ok(v) = obj.extract::<Vec<f64>>() {
        let n = v.len();
        return Ok((v, vec![n]));
    }
    if let Ok(v) = obj.extract::<Vec<Vec<f64>>>() {
        let cols = v.first().map_or(0, |r| r.len());
        if v.iter().any(|r| r.len() != cols) {
            return Err(value_error(what, "a rectangular sequence", "ragged rows"));
        }
        let rows = v.len();
        return Ok((v.into_iter().flatten().collect(), vec![rows, cols]));
    }
    if let Ok(v) = obj.extract::<Vec<Vec<Vec<f64>>>>() {
        let (a, b) = (v.len(), v.first().map_or(0, |r| r.len()));
        let c = v.first().and_then(|r| r.first()).map_or(0, |r| r.len());
        if v.iter().any(|r| r.len() != b || r.iter().any(|q| q.len() != c)) {
            return Err(value_error(what, "a rectangular sequence", "ragged rows"));
        }
        return Ok((v.into_iter().flatten().flatten().collect(), vec![a, b, c]));
    }
    Err(type_error(what, "a float array or a sequence of numbers", describe(obj)))
}

/// A vector of exactly N floats, in f64 (world poses keep their precision).
pub fn vector_f64<const N: usize>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; N]> {
    let (v, shape) = floats(obj, what)?;
    if shape != [N] {
        return Err(value_error(what, &format!("shape ({N},)"), format!("shape {shape:?}")));
    }
    Ok(std::array::from_fn(|i| v[i]))
}

/// A vector of exactly N floats, in the core's f32.
pub fn vector<const N: usize>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f32; N]> {
    Ok(vector_f64::<N>(obj, what)?.map(|v| v as f32))
}

/// Rows of N floats: shape (N,) gives one row, (M, N) gives M rows. Returns whether the input
/// was a single row.
pub fn rows<const N: usize>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<[f64; N]>, bool)> {
    let (v, shape) = floats(obj, what)?;
    let single = match shape.as_slice() {
        [n] if *n == N => true,
        [_, n] if *n == N => false,
        _ => return Err(value_error(what, &format!("shape ({N},) or (M, {N})"), format!("shape {shape:?}"))),
    };
    Ok((v.chunks_exact(N).map(|c| std::array::from_fn(|i| c[i])).collect(), single))
}

/// [`rows`] of finite coordinates within float32's range (the core computes in f32: 1e300
/// would become infinity there), refused with the first bad value otherwise.
pub fn finite_rows<const N: usize>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<[f64; N]>, bool)> {
    let (pts, single) = rows::<N>(obj, what)?;
    if let Some(v) = pts.iter().flatten().find(|v| !(v.is_finite() && v.abs() <= f32::MAX as f64)) {
        return Err(value_error(what, "finite coordinates within float32's range (|x| <= 3.4e38)", v));
    }
    Ok((pts, single))
}

/// A C-contiguous float32 2-D array, borrowed without a copy (the 50 Hz costmap path).
pub fn image_f32<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<PyReadonlyArray2<'py, f32>> {
    let Ok(untyped) = obj.cast::<PyUntypedArray>() else {
        return Err(type_error(what, "a numpy float32 array of shape (height, width)", describe(obj)));
    };
    if untyped.ndim() != 2 {
        return Err(value_error(what, "a 2-D array (height, width)", format!("shape {:?}", untyped.shape())));
    }
    let Ok(a) = obj.cast::<numpy::PyArray2<f32>>() else {
        return Err(type_error(what, "dtype float32 (use .astype(np.float32))", format!("dtype {}", untyped.dtype())));
    };
    if !untyped.is_c_contiguous() {
        return Err(value_error(what, "a C-contiguous array (use np.ascontiguousarray)", "a non-contiguous view"));
    }
    a.try_readonly().map_err(|e| value_error(what, "an array not borrowed mutably elsewhere", e))
}

/// An f32 array of the given shape as a numpy array.
pub fn to_numpy<'py, D: Dimension>(py: Python<'py>, shape: D, data: Vec<f32>) -> Bound<'py, PyArrayDyn<f32>> {
    Array::from_shape_vec(shape.into_dyn(), data).expect("shape matches data").into_pyarray(py)
}

pub fn to_numpy_f64<'py>(py: Python<'py>, shape: &[usize], data: Vec<f64>) -> Bound<'py, PyArrayDyn<f64>> {
    Array::from_shape_vec(IxDyn(shape), data).expect("shape matches data").into_pyarray(py)
}

pub fn to_numpy_bool<'py>(py: Python<'py>, data: Vec<bool>) -> Bound<'py, PyArrayDyn<bool>> {
    let n = data.len();
    Array::from_shape_vec(IxDyn(&[n]), data).expect("shape matches data").into_pyarray(py)
}

/// A core enum that Python names with a string (polars' `Wrap<T>`): every string-to-enum
/// table of the bindings is here, and a bad name is a ValueError listing the names.
pub struct Wrap<T>(pub T);

macro_rules! named_enum {
    ($what:literal, $t:ty { $($variant:path => $name:literal $(| $alias:literal)*),+ $(,)? }) => {
        impl Wrap<$t> {
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            pub fn name(v: $t) -> &'static str {
                match v { $($variant => $name),+ }
            }

            pub fn parse(s: &str) -> PyResult<$t> {
                match s {
                    $($name $(| $alias)* => Ok($variant),)+
                    other => Err(must_be_one_of($what, Self::NAMES, other)),
                }
            }
        }

        impl<'a, 'py> FromPyObject<'a, 'py> for Wrap<$t> {
            type Error = PyErr;

            fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
                let s: String = obj.extract().map_err(|_| type_error($what, "a string", describe(&obj)))?;
                Ok(Wrap(Self::parse(&s)?))
            }
        }

        /// As a config field (`py_config!`): set from its name, read back as its name.
        impl Arg for $t {
            fn arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self> {
                let s: String = obj.extract().map_err(|_| type_error(what, "a string", describe(obj)))?;
                Wrap::<$t>::parse(&s)
            }
        }

        impl Field for $t {
            type Out = &'static str;
            fn to_field(&self) -> &'static str {
                Wrap::<$t>::name(*self)
            }
        }
    };
}

named_enum!("integrator", Integrator { Integrator::SemiImplicitEuler => "semi_implicit_euler" | "euler", Integrator::Rk4 => "rk4", Integrator::Midpoint => "midpoint" | "rk2" });
named_enum!("sampler", Sampler { Sampler::Fast => "fast", Sampler::BoxMuller => "box_muller" });
named_enum!("arithmetic", Arithmetic { Arithmetic::Fast => "fast", Arithmetic::Exact => "exact" });
named_enum!("surface", Surface { Surface::Dirt => "dirt", Surface::Tarmac => "tarmac" });
named_enum!("border", Border { Border::Tubes => "tubes", Border::Lines => "lines", Border::None => "none" });

fn must_be_one_of(what: &str, names: &[&str], got: &str) -> PyErr {
    let names: Vec<String> = names.iter().map(|n| format!("'{n}'")).collect();
    pyo3::exceptions::PyValueError::new_err(format!("{what}: must be one of {}, got '{got}'", names.join(", ")))
}

/// A Python argument converted with an error that names it: ints refuse bools, floats and
/// negative or out-of-range values; floats refuse strings, bools and non-finite values.
pub trait Arg: Sized {
    fn arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self>;
}

fn int_arg(obj: &Bound<'_, PyAny>, what: &str, max: u128) -> PyResult<u128> {
    if obj.is_instance_of::<pyo3::types::PyBool>() || !obj.is_instance_of::<pyo3::types::PyInt>() {
        // numpy integers are ints too; anything else (floats, strings) is a type error
        if let Ok(i) = obj.call_method0("__index__") {
            if !obj.is_instance_of::<pyo3::types::PyBool>() {
                return int_arg(&i, what, max);
            }
        }
        return Err(type_error(what, "an int", describe(obj)));
    }
    let v: i128 = obj.extract().map_err(|_| value_error(what, &format!("an int in 0..={max}"), obj.repr().map(|r| r.to_string()).unwrap_or_default()))?;
    if v < 0 || v as u128 > max {
        return Err(value_error(what, &format!("an int in 0..={max}"), v));
    }
    Ok(v as u128)
}

impl Arg for usize {
    fn arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self> {
        Ok(int_arg(obj, what, usize::MAX as u128)? as usize)
    }
}

impl Arg for u64 {
    fn arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self> {
        Ok(int_arg(obj, what, u64::MAX as u128)? as u64)
    }
}

impl Arg for u32 {
    fn arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self> {
        Ok(int_arg(obj, what, u32::MAX as u128)? as u32)
    }
}

impl Arg for f64 {
    fn arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self> {
        let number = obj.is_instance_of::<pyo3::types::PyFloat>() || obj.is_instance_of::<pyo3::types::PyInt>() || obj.hasattr("__float__")?;
        if obj.is_instance_of::<pyo3::types::PyBool>() || obj.is_instance_of::<pyo3::types::PyString>() || !number
            || obj.is_instance_of::<pyo3::types::PyComplex>()
        {
            return Err(type_error(what, "a real number", describe(obj)));
        }
        let v: f64 = obj.extract().map_err(|_| type_error(what, "a real number", describe(obj)))?;
        if !v.is_finite() {
            return Err(value_error(what, "a finite number", v));
        }
        Ok(v)
    }
}

impl Arg for f32 {
    fn arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self> {
        let v = f64::arg(obj, what)?;
        if v.abs() > f32::MAX as f64 {
            return Err(value_error(what, "a number within float32's range", v));
        }
        Ok(v as f32)
    }
}

impl Arg for bool {
    fn arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self> {
        if !obj.is_instance_of::<pyo3::types::PyBool>() {
            return Err(type_error(what, "True or False", describe(obj)));
        }
        obj.extract()
    }
}

/// A config field as Python reads it: the value itself, or an enum's name.
pub trait Field {
    type Out;
    fn to_field(&self) -> Self::Out;
}

macro_rules! plain_field {
    ($($t:ty),+) => { $(impl Field for $t { type Out = $t; fn to_field(&self) -> $t { self.clone() } })+ };
}
plain_field!(usize, u64, u32, f64, f32, bool);

impl<const N: usize> Field for [f32; N] {
    type Out = [f32; N];
    fn to_field(&self) -> [f32; N] {
        *self
    }
}

impl<const N: usize> Arg for [f32; N] {
    fn arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Self> {
        if obj.is_instance_of::<pyo3::types::PyString>() {
            return Err(type_error(what, &format!("a sequence of {N} numbers"), describe(obj)));
        }
        let items: Vec<Bound<'_, PyAny>> = match obj.try_iter() {
            Ok(it) => it.collect::<PyResult<_>>()?,
            Err(_) => return Err(type_error(what, &format!("a sequence of {N} numbers"), describe(obj))),
        };
        if items.len() != N {
            return Err(value_error(what, &format!("{N} numbers"), format!("{} items", items.len())));
        }
        let mut out = [0.0f32; N];
        for (i, item) in items.iter().enumerate() {
            out[i] = f32::arg(item, &format!("{what}[{i}]"))?;
        }
        Ok(out)
    }
}

/// A vehicle state `[x, y, yaw, roll, v_x, v_y, yaw_rate]`, finite and physical: positions
/// within 10,000 km, angles within 1e6 rad, speeds and the yaw rate within 1000 (m/s, rad/s).
/// Beyond that the f32 arithmetic of a step loses the car.
pub fn state_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<airl::dynamics::State> {
    let s: airl::dynamics::State = vector(obj, what)?;
    check_state(&s, what)?;
    Ok(s)
}

pub fn check_state(s: &airl::dynamics::State, what: &str) -> PyResult<()> {
    airl::error::check_finite(what, s).py()?;
    let limits = [1e7f32, 1e7, 1e6, 1e6, 1e3, 1e3, 1e3];
    if let Some(i) = (0..7).find(|&i| s[i].abs() > limits[i]) {
        return Err(value_error(&format!("{what}[{i}]"), &format!("a value within +-{:e}", limits[i]), s[i]));
    }
    Ok(())
}

/// A control `[throttle, steering]`, finite (the models clamp it to [-1, 1]).
pub fn control_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<airl::dynamics::Control> {
    let u = vector::<2>(obj, what)?;
    airl::error::check_finite(what, &u).py()?;
    Ok(u)
}

/// An argument that may be left out (the core's default then stands) but, when given, must
/// be a value: `None` is refused with a TypeError naming the argument (pyo3 adds "argument
/// 'NAME': "), where a plain `Option` would take it as "left out" without a word. The
/// signature's default is `Given::OUT`.
pub struct Given<'py>(Option<Bound<'py, PyAny>>);

impl<'py> Given<'py> {
    pub const OUT: Self = Given(None);

    /// The value converted with its name, or `default` when left out.
    pub fn or<T: Arg>(&self, what: &str, default: T) -> PyResult<T> {
        match &self.0 {
            None => Ok(default),
            Some(o) => T::arg(o, what),
        }
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Given<'py> {
    type Error = PyErr;

    fn extract(obj: pyo3::Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if obj.is_none() {
            return Err(pyo3::exceptions::PyTypeError::new_err("expected a value, got None (leave the argument out for its default)"));
        }
        Ok(Given(Some(obj.to_owned())))
    }
}

/// An optional argument: `default` when None (the core's), else converted with its name.
pub fn opt<T: Arg>(obj: Option<&Bound<'_, PyAny>>, what: &str, default: T) -> PyResult<T> {
    match obj {
        None => Ok(default),
        Some(o) if o.is_none() => Ok(default),
        Some(o) => T::arg(o, what),
    }
}

mod config;
pub(crate) use config::{deprecated, py_config};
