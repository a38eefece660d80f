//! The pyo3 layer: `airl._core`. Bindings only: type conversion and error mapping at the
//! edge; every algorithm lives in the plain Rust modules.

mod camera;
mod convert;
mod costs;
mod dynamics;
mod errors;
mod mppi;
mod world;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<crate::dynamics::VehicleParams>()?;
    m.add_class::<dynamics::PyBicycleModel>()?;
    m.add_class::<camera::PyCamera>()?;
    m.add_class::<camera::PyWorldMap>()?;
    m.add_class::<crate::mppi::MppiConfig>()?;
    m.add_class::<mppi::PyMppi>()?;
    m.add_class::<costs::PySpeedCost>()?;
    m.add_class::<costs::PyImageCrashCost>()?;
    m.add_class::<costs::PyWorldMapCost>()?;
    m.add_class::<world::PyTrack>()?;
    m.add_class::<world::PyAppearance>()?;
    m.add_class::<world::PyRenderer>()?;
    Ok(())
}

/// Sets attributes from keyword arguments on a freshly built config object, so that
/// `MppiConfig(num_samples=1024)` works and a misspelt name is a TypeError, not a no-op.
fn apply_kwargs(obj: &Bound<'_, PyAny>, kwargs: Option<&Bound<'_, pyo3::types::PyDict>>) -> PyResult<()> {
    if let Some(kw) = kwargs {
        for (k, v) in kw.iter() {
            let name: String = k.extract()?;
            if !obj.hasattr(name.as_str())? || name.starts_with('_') {
                let type_name = obj.get_type().name()?.to_string();
                return Err(pyo3::exceptions::PyTypeError::new_err(format!("{type_name} has no field '{name}'")));
            }
            obj.setattr(name.as_str(), v)?;
        }
    }
    Ok(())
}
