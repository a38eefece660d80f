//! The pyo3 layer: `airl._core`. Bindings only: type conversion and error mapping at the
//! edge; every algorithm lives in the plain Rust modules.

mod camera;
mod convert;
mod costmap;
mod costs;
mod dynamics;
mod errors;
mod mppi;
mod world;

use pyo3::prelude::*;

/// The extension module. Declarative, so that pyo3's introspection sees every class and
/// constant and `maturin generate-stubs` writes `_core.pyi` from it.
#[pymodule]
mod _core {
    #[pymodule_export]
    const DT: f64 = crate::DT_F64;
    #[pymodule_export]
    const IMAGE_WIDTH: u32 = crate::IMAGE_WIDTH;
    #[pymodule_export]
    const IMAGE_HEIGHT: u32 = crate::IMAGE_HEIGHT;
    #[allow(non_upper_case_globals)]
    #[pymodule_export]
    const __version__: &str = env!("CARGO_PKG_VERSION");

    #[pymodule_export]
    use crate::dynamics::VehicleParams;
    #[pymodule_export]
    use super::dynamics::PyBicycleModel;
    #[pymodule_export]
    use super::camera::PyCamera;
    #[pymodule_export]
    use super::costmap::PyWorldMap;
    #[pymodule_export]
    use crate::mppi::MppiConfig;
    #[pymodule_export]
    use super::mppi::PyMppi;
    #[pymodule_export]
    use super::costs::PySpeedCost;
    #[pymodule_export]
    use super::costs::PyImageCrashCost;
    #[pymodule_export]
    use super::costs::PyWorldMapCost;
    #[pymodule_export]
    use super::world::PyTrack;
    #[pymodule_export]
    use super::world::PyAppearance;
    #[pymodule_export]
    use super::world::PyRenderer;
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
