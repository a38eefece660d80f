//! One error enum for the whole core. The Python layer maps each variant to an exception type
//! in exactly one place (`python/errors.rs`).

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// An array or slice has the wrong number of elements or the wrong dimensions.
    #[error("{what}: expected shape {expected}, got {got}")]
    Shape { what: String, expected: String, got: String },
    /// A value is NaN or infinite where a finite number is needed.
    #[error("{what} must be finite, got {value}")]
    NonFinite { what: String, value: f64 },
    /// A configuration or parameter value is out of its valid range.
    #[error("invalid {what}: {reason}")]
    Config { what: String, reason: String },
    /// A call that needs a piece the controller was not built with (a camera, a costmap ...).
    #[error("{0}")]
    Usage(String),
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub fn shape(what: impl Into<String>, expected: impl Into<String>, got: impl Into<String>) -> Self {
        Error::Shape { what: what.into(), expected: expected.into(), got: got.into() }
    }
    pub fn config(what: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Config { what: what.into(), reason: reason.into() }
    }
}

/// Fails with [`Error::NonFinite`] naming the first non-finite element of `values`.
pub fn check_finite(what: &str, values: &[f32]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::NonFinite { what: format!("{what}[{i}]"), value: values[i] as f64 }),
    }
}

/// Fails with [`Error::Config`] unless `value` is finite and positive: at least the smallest
/// normal f32, since a division usually follows and a subnormal divisor overflows.
pub fn check_positive(what: &str, value: f32) -> Result<()> {
    if value.is_finite() && value >= f32::MIN_POSITIVE {
        Ok(())
    } else {
        Err(Error::config(what, format!("must be a finite number > 0 (at least {:e}), got {value}", f32::MIN_POSITIVE)))
    }
}

/// Fails with [`Error::Config`] unless `value` lies in `[lo, hi]` (and is finite).
pub fn check_range(what: &str, value: f32, lo: f32, hi: f32) -> Result<()> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(Error::config(what, format!("must be in [{lo}, {hi}], got {value}")))
    }
}

/// Fails with [`Error::Config`] unless `value` is finite and >= 0.
pub fn check_non_negative(what: &str, value: f32) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::config(what, format!("must be a finite number >= 0, got {value}")))
    }
}
