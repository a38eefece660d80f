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
    use super::dynamics::PyVehicleParams;
    #[pymodule_export]
    use super::dynamics::PyBicycleModel;
    #[pymodule_export]
    use super::camera::PyCamera;
    #[pymodule_export]
    use super::costmap::PyWorldMap;
    #[pymodule_export]
    use super::mppi::PyMppiConfig;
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
