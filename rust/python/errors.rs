//! The one place where core errors become Python exceptions.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::PyErr;

use crate::error::Error;

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            // Bad values, shapes and configurations, and calls that do not fit the controller's
            // mode, are all bad arguments.
            Error::Shape { .. } | Error::NonFinite { .. } | Error::Config { .. } | Error::Usage(_) => {
                PyValueError::new_err(e.to_string())
            }
        }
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
