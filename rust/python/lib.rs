//! The pyo3 layer: `airl._core`, a crate of its own over the core crate `airl`. Bindings
//! only: type conversion (`convert`) and error mapping (`errors`) at the edge; every algorithm
//! lives in the core, which knows no Python.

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
    info.set_item("simd", airl::simd::active().name())?;
    info.set_item("simd_supported", airl::simd::supported().iter().map(|s| s.name()).collect::<Vec<_>>())?;
    Ok(info)
}

/// The extension module. Declarative, so that pyo3's introspection sees every class and
/// constant and `maturin generate-stubs` writes `_core.pyi` from it.
#[pymodule]
mod _core {
    #[pymodule_export]
    const DT: f64 = airl::DT_F64;
    #[pymodule_export]
    const IMAGE_WIDTH: u32 = airl::IMAGE_WIDTH;
    #[pymodule_export]
    const IMAGE_HEIGHT: u32 = airl::IMAGE_HEIGHT;
    #[allow(non_upper_case_globals)]
    #[pymodule_export]
    const __version__: &str = env!("CARGO_PKG_VERSION");

    /// A bad `AIRL_SIMD` (an unknown path, or one this CPU lacks) fails the import with a
    /// ValueError that names the paths this CPU supports: never an illegal instruction.
    #[pymodule_init]
    fn init(_m: &pyo3::Bound<'_, pyo3::types::PyModule>) -> pyo3::PyResult<()> {
        use crate::errors::Py as _;
        if let Some(simd) = airl::simd::from_env().py()? {
            airl::simd::set_active(simd).py()?;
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
    use super::costs::PyImageCost;
    #[pymodule_export]
    use super::costs::PyWorldMapCost;
    #[pymodule_export]
    use super::costs::PyClearanceCost;
    #[pymodule_export]
    use super::world::PyTrack;
    #[pymodule_export]
    use super::world::PyAppearance;
    #[pymodule_export]
    use super::world::PyRenderer;
}
