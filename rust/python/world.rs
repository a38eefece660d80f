use numpy::ndarray::{Ix1, Ix2};
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use super::camera::PyWorldMap;
use super::convert::{rows, to_numpy};
use super::errors::value_error;
use crate::world::{self, Track, TrackPoint};

/// A track: a smooth centre line with a width profile, closed or open. `Track.preset("A")`
/// for the paper's tracks A-E, `Track.random(seed)` for unseen ones.
#[pyclass(name = "Track", module = "airl._core", frozen)]
pub struct PyTrack {
    pub inner: Track,
}

type Arr<'py> = Bound<'py, PyArrayDyn<f32>>;

#[pymethods]
impl PyTrack {
    /// A track through control points (M, 2) in metres, with a constant width (m).
    #[new]
    #[pyo3(signature = (points, closed = true, width = 3.0, name = "custom"))]
    fn new(points: &Bound<'_, PyAny>, closed: bool, width: f32, name: &str) -> PyResult<Self> {
        let (pts, _) = rows::<2>(points, "points")?;
        if !(width.is_finite() && width > 0.1) {
            return Err(value_error("width", "a finite width above 0.1 m", width));
        }
        Ok(Self { inner: Track::from_control_points(name, &pts, closed, |_| 0.5 * width)? })
    }

    /// One of the paper's tracks: "A" (training), "B", "C", "D", "E".
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        Ok(Self { inner: world::preset(name)? })
    }

    /// The names of the presets.
    #[staticmethod]
    fn presets() -> Vec<&'static str> {
        world::PRESETS.to_vec()
    }

    /// A random closed track from a seed (an int >= 0).
    #[staticmethod]
    #[pyo3(signature = (seed, length = 120.0, width = 3.0))]
    fn random(seed: &Bound<'_, PyAny>, length: f32, width: f32) -> PyResult<Self> {
        if seed.is_instance_of::<pyo3::types::PyBool>() || !seed.is_instance_of::<pyo3::types::PyInt>() {
            return Err(super::errors::type_error("seed", "an int", seed.get_type().name()?));
        }
        let seed: i128 = seed.extract()?;
        if !(0..=u64::MAX as i128).contains(&seed) {
            return Err(value_error("seed", "an int in [0, 2**64)", seed));
        }
        Ok(Self { inner: world::random(seed as u64, length, width)? })
    }

    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }
    #[getter]
    fn closed(&self) -> bool {
        self.inner.closed()
    }
    /// Centre-line length (m).
    #[getter]
    fn length(&self) -> f32 {
        self.inner.length()
    }
    /// Centre-line points (N, 2), 5 cm apart in arc length.
    #[getter]
    fn centre<'py>(&self, py: Python<'py>) -> Arr<'py> {
        let c = self.inner.centre();
        to_numpy(py, Ix2(c.len(), 2), c.as_flattened().to_vec())
    }
    /// Arc length of each centre-line point (N,).
    #[getter]
    fn arc_length<'py>(&self, py: Python<'py>) -> Arr<'py> {
        let n = self.inner.centre().len();
        to_numpy(py, Ix1(n), (0..n).map(|i| self.inner.arc_length(i)).collect())
    }
    /// Heading of the centre line (N,), rad.
    #[getter]
    fn headings<'py>(&self, py: Python<'py>) -> Arr<'py> {
        to_numpy(py, Ix1(self.inner.headings().len()), self.inner.headings().to_vec())
    }
    /// Half the width at each centre-line point (N,), m.
    #[getter]
    fn half_widths<'py>(&self, py: Python<'py>) -> Arr<'py> {
        to_numpy(py, Ix1(self.inner.half_widths().len()), self.inner.half_widths().to_vec())
    }

    /// The (left, right) borders, (N, 2) each, left of the driving direction first.
    fn borders<'py>(&self, py: Python<'py>) -> (Arr<'py>, Arr<'py>) {
        let (l, r) = self.inner.borders();
        (to_numpy(py, Ix2(l.len(), 2), l.as_flattened().to_vec()), to_numpy(py, Ix2(r.len(), 2), r.as_flattened().to_vec()))
    }

    /// Where points (N, 2) lie: a dict of (N,) arrays `s` (progress, m), `lateral` (signed,
    /// left positive), `half_width`, `heading`, `signed_distance` (to the nearer border,
    /// positive on the track) and `cost` (0 centre, 1 border).
    fn locate<'py>(&self, py: Python<'py>, points: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let (pts, _) = rows::<2>(points, "points")?;
        if pts.iter().flatten().any(|v| !v.is_finite()) {
            return Err(value_error("points", "finite values", "NaN or inf"));
        }
        let track = &self.inner;
        let found: Vec<TrackPoint> = py.detach(|| pts.par_iter().map(|p| track.locate([p[0] as f32, p[1] as f32])).collect());
        let n = found.len();
        let out = PyDict::new(py);
        let col = |f: fn(&TrackPoint) -> f32| to_numpy(py, Ix1(n), found.iter().map(f).collect());
        out.set_item("s", col(|p| p.s))?;
        out.set_item("lateral", col(|p| p.lateral))?;
        out.set_item("half_width", col(|p| p.half_width))?;
        out.set_item("heading", col(|p| p.heading))?;
        out.set_item("signed_distance", col(|p| p.signed_distance()))?;
        out.set_item("cost", col(|p| p.cost()))?;
        Ok(out)
    }

    /// The metric costmap for the map-based expert (0 centre, 1 border, above 1 off track).
    #[pyo3(signature = (resolution = 0.1, margin = 2.0))]
    fn world_map(&self, py: Python<'_>, resolution: f32, margin: f32) -> PyResult<PyWorldMap> {
        let track = &self.inner;
        let map = py.detach(|| track.world_map(resolution, margin))?;
        Ok(PyWorldMap { inner: std::sync::Arc::new(map) })
    }

    fn __repr__(&self) -> String {
        format!("Track('{}', {}, length={:.1} m)", self.inner.name(), if self.inner.closed() { "closed" } else { "open" }, self.inner.length())
    }
}
