use numpy::ndarray::{Ix1, Ix2};
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use crate::errors::Py as _;
use pyo3::types::PyDict;
use rayon::prelude::*;

use super::camera::PyCamera;
use super::costmap::PyWorldMap;
use super::convert::{finite_rows, opt, rows, to_numpy, vector, Arg, Wrap};
use super::errors::value_error;
use airl::world::{self, render, Appearance, Border, Renderer, Surface, Track, TrackPoint};

/// A track: a smooth centre line with a width profile, closed or open, with its look and
/// desired speed. `Track.named("A")` (or `Track.preset("A")`) for the paper's tracks A-E,
/// `Track.random(seed)` (or `Track.named("random:SEED")`) for unseen ones.
#[pyclass(name = "Track", module = "airl._core", frozen)]
pub struct PyTrack {
    pub inner: Track,
}

type Arr<'py> = Bound<'py, PyArrayDyn<f32>>;

#[pymethods]
impl PyTrack {
    /// A track through control points (M, 2) in metres, with a constant width (m), its look
    /// (default: A's) and its desired speed (default: the paper's off-road 5 m/s).
    #[new]
    #[pyo3(signature = (points, closed = true, width: "float | None" = None, name = "custom", *, appearance = None, desired_speed: "float | None" = None))]
    fn new(
        points: &Bound<'_, PyAny>,
        closed: bool,
        width: Option<&Bound<'_, PyAny>>,
        name: &str,
        appearance: Option<PyAppearance>,
        desired_speed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (pts, _) = rows::<2>(points, "points")?;
        let width: f32 = opt(width, "width", world::RANDOM_WIDTH)?;
        if !(width > 0.1 && width <= 100.0) {
            return Err(value_error("width", "a width in (0.1, 100] m", width));
        }
        let desired_speed: Option<f32> = desired_speed.filter(|d| !d.is_none()).map(|d| f32::arg(d, "desired_speed")).transpose()?;
        let mut track = Track::from_control_points(name, &pts, closed, |_| 0.5 * width).py()?;
        if let Some(a) = appearance {
            track.set_appearance(a.inner);
        }
        if let Some(v) = desired_speed {
            track.set_desired_speed(v).py()?;
        }
        Ok(Self { inner: track })
    }

    /// One of the paper's tracks: "A" (training), "B", "C", "D", "E".
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        Ok(Self { inner: world::preset(name).py()? })
    }

    /// The names of the presets.
    #[staticmethod]
    fn presets() -> Vec<&'static str> {
        world::presets()
    }

    /// A track by name: a preset ("A"-"E") or "random:SEED" (`Track.random(SEED)`).
    #[staticmethod]
    fn named(name: &str) -> PyResult<Self> {
        Ok(Self { inner: world::named(name).py()? })
    }

    /// A random closed track from a seed (an int >= 0), of about `length` m (default 120) and
    /// `width` m (default 3), with its own random look.
    #[staticmethod]
    #[pyo3(signature = (seed: "int", length: "float | None" = None, width: "float | None" = None))]
    fn random(seed: &Bound<'_, PyAny>, length: Option<&Bound<'_, PyAny>>, width: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let (length, width) = (opt(length, "length", world::RANDOM_LENGTH)?, opt(width, "width", world::RANDOM_WIDTH)?);
        Ok(Self { inner: world::random(u64::arg(seed, "seed")?, length, width).py()? })
    }

    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }
    #[getter]
    fn closed(&self) -> bool {
        self.inner.closed()
    }
    /// The preset whose geometry this one shares under another look ("B" for D, "A" for E),
    /// else None.
    #[getter]
    fn copy_of(&self) -> Option<&'static str> {
        world::record(self.inner.name()).ok().and_then(|r| r.copy_of)
    }
    /// The desired speed v_d on this track (m/s): the preset's record, else 5 m/s.
    #[getter]
    fn desired_speed(&self) -> f32 {
        self.inner.desired_speed()
    }
    /// How it looks: the preset's record, a random track's own random look, else A's.
    #[getter]
    fn appearance(&self) -> PyAppearance {
        PyAppearance { inner: self.inner.appearance().clone() }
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
        let (pts, _) = finite_rows::<2>(points, "points")?;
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
    #[pyo3(signature = (resolution: "float | None" = None, margin: "float | None" = None))]
    fn world_map(&self, py: Python<'_>, resolution: Option<&Bound<'_, PyAny>>, margin: Option<&Bound<'_, PyAny>>) -> PyResult<PyWorldMap> {
        let (resolution, margin) = (opt(resolution, "resolution", 0.1)?, opt(margin, "margin", 2.0)?);
        let track = &self.inner;
        let map = py.detach(|| track.world_map(resolution, margin)).py()?;
        Ok(PyWorldMap { inner: std::sync::Arc::new(map) })
    }

    fn __repr__(&self) -> String {
        format!("Track('{}', {}, length={:.1} m)", self.inner.name(), if self.inner.closed() { "closed" } else { "open" }, self.inner.length())
    }
}

/// How a track looks: surface, border kind, lighting, camera noise. `Appearance.preset("C")`,
/// then `.replace(border="none", ...)` for variants.
#[pyclass(name = "Appearance", module = "airl._core", frozen, from_py_object)]
#[derive(Clone)]
pub struct PyAppearance {
    pub inner: Appearance,
}

#[pymethods]
impl PyAppearance {
    /// The largest shift of a look (`shifted`, `airl eval --shift`).
    #[classattr]
    const MAX_SHIFT: u32 = world::appearance::MAX_SHIFT;

    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        Ok(Self { inner: Appearance::preset(name).py()? })
    }

    /// A random look from a seed (an int >= 0), for unseen tracks.
    #[staticmethod]
    #[pyo3(signature = (seed: "int"))]
    fn random(seed: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self { inner: Appearance::random(u64::arg(seed, "seed")?) })
    }

    /// This look moved `shift` steps away from itself (0 unchanged, 4 strong, at most 6) along
    /// ground, track and border colour, light, sun, sky, exposure, noise and blur; the
    /// directions come from `seed`. The geometry and the true costmap never change.
    #[pyo3(signature = (shift: "int", seed: "int | None" = None))]
    fn shifted(&self, shift: &Bound<'_, PyAny>, seed: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        Ok(Self { inner: self.inner.shifted(u32::arg(shift, "shift")?, opt(seed, "seed", 0u64)?).py()? })
    }

    /// All fields as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let a = &self.inner;
        let d = PyDict::new(py);
        d.set_item("surface", Wrap::<Surface>::name(a.surface))?;
        d.set_item("border", Wrap::<Border>::name(a.border))?;
        d.set_item("track_colour", a.track_colour.to_vec())?;
        d.set_item("ground_colour", a.ground_colour.to_vec())?;
        d.set_item("sun_azimuth", a.sun_azimuth)?;
        d.set_item("sun_elevation", a.sun_elevation)?;
        d.set_item("brightness", a.brightness)?;
        d.set_item("tint", a.tint.to_vec())?;
        d.set_item("tree_shadows", a.tree_shadows)?;
        d.set_item("flat", a.flat)?;
        d.set_item("camera_noise", a.camera_noise)?;
        d.set_item("border_size", a.border_size)?;
        d.set_item("rut_depth", a.rut_depth)?;
        d.set_item("texture_seed", a.texture_seed)?;
        d.set_item("sky_top", a.sky_top.to_vec())?;
        d.set_item("sky_low", a.sky_low.to_vec())?;
        d.set_item("tube_colour", a.tube_colour.to_vec())?;
        d.set_item("line_colour", a.line_colour.to_vec())?;
        d.set_item("blur", a.blur)?;
        Ok(d)
    }

    /// A copy with some fields changed, by keyword (the names of `to_dict`).
    #[pyo3(signature = (**changes))]
    fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let mut a = self.inner.clone();
        if let Some(ch) = changes {
            for (k, v) in ch.iter() {
                let key: String = k.extract()?;
                match key.as_str() {
                    "surface" => a.surface = v.extract::<Wrap<Surface>>()?.0,
                    "border" => a.border = v.extract::<Wrap<Border>>()?.0,
                    "track_colour" => a.track_colour = <[f32; 3]>::arg(&v, "track_colour")?,
                    "ground_colour" => a.ground_colour = <[f32; 3]>::arg(&v, "ground_colour")?,
                    "tint" => a.tint = <[f32; 3]>::arg(&v, "tint")?,
                    "sun_azimuth" => a.sun_azimuth = f32::arg(&v, "sun_azimuth")?,
                    "sun_elevation" => a.sun_elevation = f32::arg(&v, "sun_elevation")?,
                    "brightness" => a.brightness = f32::arg(&v, "brightness")?,
                    "tree_shadows" => a.tree_shadows = f32::arg(&v, "tree_shadows")?,
                    "flat" => a.flat = bool::arg(&v, "flat")?,
                    "camera_noise" => a.camera_noise = f32::arg(&v, "camera_noise")?,
                    "border_size" => a.border_size = f32::arg(&v, "border_size")?,
                    "rut_depth" => a.rut_depth = f32::arg(&v, "rut_depth")?,
                    "texture_seed" => a.texture_seed = u64::arg(&v, "texture_seed")?,
                    "sky_top" => a.sky_top = <[f32; 3]>::arg(&v, "sky_top")?,
                    "sky_low" => a.sky_low = <[f32; 3]>::arg(&v, "sky_low")?,
                    "tube_colour" => a.tube_colour = <[f32; 3]>::arg(&v, "tube_colour")?,
                    "line_colour" => a.line_colour = <[f32; 3]>::arg(&v, "line_colour")?,
                    "blur" => a.blur = f32::arg(&v, "blur")?,
                    other => return Err(pyo3::exceptions::PyTypeError::new_err(format!("Appearance has no field '{other}'"))),
                }
            }
        }
        a.validate().py()?;
        Ok(Self { inner: a })
    }

    fn __repr__(&self) -> String {
        let a = &self.inner;
        format!("Appearance(surface='{}', border='{}', flat={}, sun_elevation={:.2})", Wrap::<Surface>::name(a.surface), Wrap::<Border>::name(a.border), a.flat, a.sun_elevation)
    }
}

/// Renders a track through a camera: first-person images with per-pixel labels, and
/// top-down views.
#[pyclass(name = "Renderer", module = "airl._core", frozen)]
pub struct PyRenderer {
    inner: Renderer,
}

type Image<'py> = Bound<'py, PyArrayDyn<u8>>;

#[pymethods]
impl PyRenderer {
    #[classattr]
    const DRIVABLE: u8 = render::LABEL_DRIVABLE;
    #[classattr]
    const BORDER: u8 = render::LABEL_BORDER;
    #[classattr]
    const OFF_TRACK: u8 = render::LABEL_OFF_TRACK;
    #[classattr]
    const SKY: u8 = render::LABEL_SKY;

    /// `appearance` defaults to the track's own (`Track.appearance`).
    #[new]
    #[pyo3(signature = (track, appearance = None, camera = None))]
    fn new(py: Python<'_>, track: PyRef<'_, PyTrack>, appearance: Option<PyAppearance>, camera: Option<PyRef<'_, PyCamera>>) -> PyResult<Self> {
        let appearance = match appearance {
            Some(a) => a.inner,
            None => track.inner.appearance().clone(),
        };
        let camera = match camera {
            Some(c) => c.inner.clone(),
            None => airl::camera::Camera::autorally(airl::IMAGE_WIDTH, airl::IMAGE_HEIGHT).py()?,
        };
        let t = &track.inner;
        let inner = py.detach(|| Renderer::new(t, appearance, camera)).py()?;
        Ok(Self { inner })
    }

    #[getter]
    fn appearance(&self) -> PyAppearance {
        PyAppearance { inner: self.inner.appearance().clone() }
    }

    #[getter]
    fn camera(&self) -> PyCamera {
        PyCamera { inner: self.inner.camera().clone() }
    }

    /// The camera image (H, W, 3) uint8 and labels (H, W) uint8 seen from `pose = (x, y,
    /// yaw)` with body `roll`; `frame` seeds the camera noise.
    #[pyo3(signature = (pose, roll: "float | None" = None, frame: "int | None" = None))]
    fn render<'py>(&self, py: Python<'py>, pose: &Bound<'py, PyAny>, roll: Option<&Bound<'py, PyAny>>, frame: Option<&Bound<'py, PyAny>>) -> PyResult<(Image<'py>, Image<'py>)> {
        let pose = vector::<3>(pose, "pose")?;
        let (roll, frame) = (opt(roll, "roll", 0.0f32)?, opt(frame, "frame", 0u64)?);
        let (w, h) = (self.inner.camera().width() as usize, self.inner.camera().height() as usize);
        let mut rgb = vec![0u8; w * h * 3];
        let mut labels = vec![0u8; w * h];
        let r = &self.inner;
        py.detach(|| r.render(pose, roll, frame, &mut rgb, Some(&mut labels))).py()?;
        Ok((to_numpy_u8(py, &[h, w, 3], rgb), to_numpy_u8(py, &[h, w], labels)))
    }

    /// A top-down view of `size = (width, height)` pixels of `resolution` m around `centre`.
    #[pyo3(signature = (centre, resolution: "float | None" = None, size: "tuple[int, int] | None" = None))]
    fn top_down<'py>(&self, py: Python<'py>, centre: &Bound<'py, PyAny>, resolution: Option<&Bound<'py, PyAny>>, size: Option<&Bound<'py, PyAny>>) -> PyResult<Image<'py>> {
        let c = vector::<2>(centre, "centre")?;
        if let Some(v) = c.iter().find(|v| !(v.is_finite() && v.abs() <= 1e6)) {
            return Err(value_error("centre", "finite world coordinates within 1e6 m", v));
        }
        let resolution = opt(resolution, "resolution", 0.1f32)?;
        let [w, h] = match size {
            None => [480, 480],
            Some(s) => <[f32; 2]>::arg(s, "size").and_then(|_| {
                let v: Vec<Bound<'_, PyAny>> = s.try_iter()?.collect::<PyResult<_>>()?;
                Ok([usize::arg(&v[0], "size[0]")?, usize::arg(&v[1], "size[1]")?])
            })?,
        };
        if w == 0 || h == 0 || w.checked_mul(h).map_or(true, |n| n > 16_000_000) {
            return Err(value_error("size", "between 1x1 and 16 megapixels", format!("{w}x{h}")));
        }
        let mut rgb = vec![0u8; w * h * 3];
        let r = &self.inner;
        py.detach(|| r.top_down(c, resolution, w, h, &mut rgb)).py()?;
        Ok(to_numpy_u8(py, &[h, w, 3], rgb))
    }
}

fn to_numpy_u8<'py>(py: Python<'py>, shape: &[usize], data: Vec<u8>) -> Image<'py> {
    use numpy::IntoPyArray;
    numpy::ndarray::Array::from_shape_vec(numpy::ndarray::IxDyn(shape), data).expect("shape matches data").into_pyarray(py)
}
