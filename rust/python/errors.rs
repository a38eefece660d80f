//! The one place where core errors become Python exceptions.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::{PyErr, PyResult};

use airl::error::Error;

/// The Python exception of a core error. Bad values, shapes and configurations, and calls
/// that do not fit the controller's mode, are all bad arguments.
pub fn py_err(e: Error) -> PyErr {
    match e {
        Error::Shape { .. } | Error::NonFinite { .. } | Error::Config { .. } | Error::Usage(_) => PyValueError::new_err(e.to_string()),
    }
}

/// `core_call().py()?`: a core result as a Python one (the core's error type and pyo3's are
/// both foreign to this crate, so `?` alone cannot convert).
pub trait Py<T> {
    fn py(self) -> PyResult<T>;
}

impl<T> Py<T> for airl::Result<T> {
    fn py(self) -> PyResult<T> {
        self.map_err(py_err)
    }
}

/// A wrong Python type or dtype.
pub fn type_error(what: &str, expected: &str, got: impl std::fmt::Display) -> PyErr {
    PyTypeError::new_err(format!("{what}: expected {expected}, got {got}"))
}

/// A wrong shape or layout.
pub fn value_error(what: &str, expected: &str, got: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{what}: expected {expected}, got {got}"))
}

/// An argument that moved: its old name, and where it lives now.
pub fn moved(old: &str, now: &str) -> PyErr {
    PyTypeError::new_err(format!("{old}: {now}"))
}

/// Two arguments given together where one would be ignored.
pub fn clash(what: &str, why: &str) -> PyErr {
    PyValueError::new_err(format!("{what}: {why}"))
}
