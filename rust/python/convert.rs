//! numpy <-> Rust at the edge: every input is checked here, with an error that says what was
//! expected, before the core sees it.

use numpy::ndarray::{Array, Dimension, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArray2, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;

use super::errors::{type_error, value_error};
use crate::dynamics::{BicycleModel, Integrator, VehicleParams};
use crate::world::{Border, Surface};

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
    };
}

named_enum!("integrator", Integrator { Integrator::SemiImplicitEuler => "semi_implicit_euler" | "euler", Integrator::Rk4 => "rk4" });
named_enum!("surface", Surface { Surface::Dirt => "dirt", Surface::Tarmac => "tarmac" });
named_enum!("border", Border { Border::Tubes => "tubes", Border::Lines => "lines", Border::None => "none" });

fn must_be_one_of(what: &str, names: &[&str], got: &str) -> PyErr {
    let names: Vec<String> = names.iter().map(|n| format!("'{n}'")).collect();
    pyo3::exceptions::PyValueError::new_err(format!("{what}: must be one of {}, got '{got}'", names.join(", ")))
}

/// A model by its registered name (`BicycleModel::NAMES`).
pub fn model(kind: &str, params: VehicleParams) -> PyResult<BicycleModel> {
    if !BicycleModel::NAMES.contains(&kind) {
        return Err(must_be_one_of("kind", BicycleModel::NAMES, kind));
    }
    Ok(BicycleModel::from_name(kind, params)?)
}
