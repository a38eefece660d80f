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
use pyo3::types::PyDict;

/// What this build runs on: `{"version", "arch", "simd", "simd_supported"}`. `simd` is the
/// path of the rollout kernels, chosen at import from the CPU (AVX2 where it has it, else the
/// baseline) or forced by the environment variable `AIRL_SIMD`; every path gives the same bits.
#[pyfunction]
fn build_info(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let info = PyDict::new(py);
    info.set_item("version", env!("CARGO_PKG_VERSION"))?;
    info.set_item("arch", std::env::consts::ARCH)?;
    info.set_item("simd", crate::simd::active().name())?;
    info.set_item("simd_supported", crate::simd::supported().iter().map(|s| s.name()).collect::<Vec<_>>())?;
    Ok(info)
}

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

    /// A bad `AIRL_SIMD` (an unknown path, or one this CPU lacks) fails the import with a
    /// ValueError that names the paths this CPU supports: never an illegal instruction.
    #[pymodule_init]
    fn init(_m: &pyo3::Bound<'_, pyo3::types::PyModule>) -> pyo3::PyResult<()> {
        if let Some(simd) = crate::simd::from_env()? {
            crate::simd::set_active(simd)?;
        }
        Ok(())
    }

    #[pymodule_export]
    use super::build_info;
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
