use numpy::PyArrayDyn;
use pyo3::prelude::*;
use crate::errors::Py as _;

use super::convert::{floats, opt, rows, to_numpy_bool, to_numpy_f64, vector_f64, Arg, Given};
use super::errors::value_error;
use airl::camera::{Camera, Pinhole, IMAGE_HEIGHT, IMAGE_WIDTH, MAX_IMAGE_SIDE};

/// A camera: a pinhole with a mount pose on the vehicle (AutoRally's by default), or any 3x4
/// projection matrix through `Camera.from_matrix`.
///
/// Pixels are continuous (col, row) coordinates with the origin at the top-left corner of the
/// image: pixel (i, j) covers [i, i + 1) x [j, j + 1) and its centre is (i + 0.5, j + 0.5). The
/// renderer casts each pixel's ray through its centre and a costmap lookup truncates to the
/// pixel that holds the point, so the two agree. (OpenCV puts pixel centres at integers: the
/// same numbers, read half a pixel apart.) The vehicle frame is x forward, y left, z up, at the
/// CG on the ground.
#[pyclass(name = "Camera", module = "airl._core", frozen)]
pub struct PyCamera {
    pub inner: Camera,
}

type Pixels<'py> = (Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<bool>>);
type Pair<'py> = (Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>);

#[pymethods]
impl PyCamera {
    /// Intrinsics left out default to AutoRally's 1280x1024 camera scaled to width x height
    /// (an argument given as None is refused: leave it out).
    /// The mount is in the vehicle frame (m, rad): forward of the CG, left, height above the
    /// ground, downward pitch, leftward yaw.
    #[new]
    #[pyo3(signature = (width: "int" = Given::OUT, height: "int" = Given::OUT, *, fx: "float" = Given::OUT,
                        fy: "float" = Given::OUT, cx: "float" = Given::OUT, cy: "float" = Given::OUT,
                        mount_x: "float" = Given::OUT, mount_y: "float" = Given::OUT, mount_height: "float" = Given::OUT,
                        pitch: "float" = Given::OUT, yaw: "float" = Given::OUT))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        width: Given<'_>,
        height: Given<'_>,
        fx: Given<'_>,
        fy: Given<'_>,
        cx: Given<'_>,
        cy: Given<'_>,
        mount_x: Given<'_>,
        mount_y: Given<'_>,
        mount_height: Given<'_>,
        pitch: Given<'_>,
        yaw: Given<'_>,
    ) -> PyResult<Self> {
        let (w, h) = image_size(width.or("width", IMAGE_WIDTH)?, height.or("height", IMAGE_HEIGHT)?)?;
        let d = Pinhole::autorally(w, h);
        let pinhole = Pinhole {
            fx: fx.or("fx", d.fx)?,
            fy: fy.or("fy", d.fy)?,
            cx: cx.or("cx", d.cx)?,
            cy: cy.or("cy", d.cy)?,
            x: mount_x.or("mount_x", d.x)?,
            y: mount_y.or("mount_y", d.y)?,
            height: mount_height.or("mount_height", d.height)?,
            pitch: pitch.or("pitch", d.pitch)?,
            yaw: yaw.or("yaw", d.yaw)?,
        };
        Ok(Self { inner: Camera::pinhole(w, h, pinhole).py()? })
    }

    /// A camera from any 3x4 matrix `matrix` mapping homogeneous vehicle-frame points (x, y, z, 1)
    /// to homogeneous pixels (col, row, 1), for an image of `width` x `height`: affine and
    /// top-down cameras included (give a top-down camera a zero z column: the planner's points
    /// lie on the ground). Pixels follow the class's convention (centres at +0.5).
    #[staticmethod]
    #[pyo3(signature = (matrix, width: "int", height: "int"))]
    fn from_matrix(matrix: &Bound<'_, PyAny>, width: &Bound<'_, PyAny>, height: &Bound<'_, PyAny>) -> PyResult<Self> {
        let (width, height) = (u32::arg(width, "width")?, u32::arg(height, "height")?);
        let (v, shape) = floats(matrix, "matrix")?;
        if shape != [3, 4] {
            return Err(value_error("matrix", "shape (3, 4)", format!("shape {shape:?}")));
        }
        let (w, h) = image_size(width, height)?;
        let m = std::array::from_fn(|r| std::array::from_fn(|c| v[r * 4 + c]));
        Ok(Self { inner: Camera::from_matrix(w, h, m).py()? })
    }

    /// A top-down camera over the ground, for a world drawn from above: the car's CG at pixel
    /// `origin_px = (col, row)`, forward up the image and left to the left, `px_per_m =
    /// (forward, sideways)` pixels per metre, an image of `size = (width, height)`; z is
    /// ignored, as on the ground. `Camera.top_down((10, 10), (48, 80), (96, 96))` sees 8 m
    /// ahead and 4.8 m to each side of a car near the bottom of a 96 x 96 image.
    #[staticmethod]
    #[pyo3(signature = (px_per_m: "tuple[float, float]", origin_px: "tuple[float, float]", size: "tuple[int, int]"))]
    fn top_down(px_per_m: &Bound<'_, PyAny>, origin_px: &Bound<'_, PyAny>, size: &Bound<'_, PyAny>) -> PyResult<Self> {
        let px_per_m = vector_f64::<2>(px_per_m, "px_per_m")?;
        let origin_px = vector_f64::<2>(origin_px, "origin_px")?;
        let (v, shape) = floats(size, "size")?;
        if shape != [2] || v.iter().any(|x| x.fract() != 0.0 || !(1.0..=MAX_IMAGE_SIDE as f64).contains(x)) {
            return Err(value_error("size", &format!("(width, height), whole numbers in 1..={MAX_IMAGE_SIDE}"), format!("{v:?}")));
        }
        let (w, h) = image_size(v[0] as u32, v[1] as u32)?;
        Ok(Self { inner: Camera::top_down(w, h, px_per_m, origin_px).py()? })
    }

    #[getter]
    fn width(&self) -> u32 {
        self.inner.width()
    }
    #[getter]
    fn height(&self) -> u32 {
        self.inner.height()
    }

    /// The 3x4 projection matrix at zero roll.
    #[getter]
    fn matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.matrix_with_roll(py, None)
    }

    /// The 3x4 projection matrix with the body rolled by `roll` rad.
    #[pyo3(signature = (roll: "float | None" = None))]
    fn matrix_with_roll<'py>(&self, py: Python<'py>, roll: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let m = self.inner.matrix_with_roll(opt(roll, "roll", 0.0)?);
        Ok(to_numpy_f64(py, &[3, 4], (0..3).flat_map(|r| (0..4).map(move |c| m[(r, c)])).collect()))
    }

    /// Pinhole cameras: the intrinsic matrix K (3x3); None for a matrix camera.
    #[getter]
    fn intrinsics<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArrayDyn<f64>>> {
        let k = self.inner.pinhole_params()?.intrinsics();
        Some(to_numpy_f64(py, &[3, 3], (0..3).flat_map(|r| (0..3).map(move |c| k[(r, c)])).collect()))
    }

    /// Pinhole cameras: the extrinsics (R 3x3, t 3) from the vehicle frame to OpenCV's camera
    /// frame, as `cv2.projectPoints` takes them (after `cv2.Rodrigues(R)`).
    #[getter]
    fn extrinsics<'py>(&self, py: Python<'py>) -> Option<Pair<'py>> {
        let p = self.inner.pinhole_params()?;
        let r = p.rotation();
        let t = p.translation();
        Some((
            to_numpy_f64(py, &[3, 3], (0..3).flat_map(|i| (0..3).map(move |j| r[(i, j)])).collect()),
            to_numpy_f64(py, &[3], t.iter().copied().collect()),
        ))
    }

    /// Projects points (N, 3) to pixels. Points are in the vehicle frame, or in the world
    /// frame when `pose = (x, y, yaw)` of the vehicle is given. Returns `(pixels (N, 2),
    /// valid (N,))`: valid means in front of the camera and inside the image; points behind
    /// the camera give NaN pixels.
    #[pyo3(signature = (points, roll: "float | None" = None, pose = None))]
    fn project<'py>(&self, py: Python<'py>, points: &Bound<'py, PyAny>, roll: Option<&Bound<'py, PyAny>>, pose: Option<&Bound<'py, PyAny>>) -> PyResult<Pixels<'py>> {
        let (pts, _) = rows::<3>(points, "points")?;
        check_finite_f64("points", pts.as_flattened())?;
        let roll = opt(roll, "roll", 0.0)?;
        let out = match pose {
            None => self.inner.project(&pts, roll),
            Some(p) => {
                let pose = vector_f64::<3>(p, "pose")?;
                check_finite_f64("pose", &pose)?;
                self.inner.project_world(&pts, pose, roll)
            }
        };
        let n = out.len();
        let px = out.iter().flat_map(|(u, v, _)| [*u, *v]).collect();
        Ok((to_numpy_f64(py, &[n, 2], px), to_numpy_bool(py, out.iter().map(|o| o.2).collect())))
    }

    /// Casts pixels (N, 2) as (col, row) to the ground plane. Returns `(points (N, 3), valid
    /// (N,))` in the vehicle frame; pixels above the horizon are not valid.
    #[pyo3(signature = (pixels, roll: "float | None" = None))]
    fn ground_points<'py>(&self, py: Python<'py>, pixels: &Bound<'py, PyAny>, roll: Option<&Bound<'py, PyAny>>) -> PyResult<Pixels<'py>> {
        let (px, _) = rows::<2>(pixels, "pixels")?;
        check_finite_f64("pixels", px.as_flattened())?;
        let roll = opt(roll, "roll", 0.0)?;
        let out = self.inner.ground_points(&px, roll);
        let n = out.len();
        let pts = out.iter().flat_map(|(g, _)| *g).collect();
        Ok((to_numpy_f64(py, &[n, 3], pts), to_numpy_bool(py, out.iter().map(|o| o.1).collect())))
    }

    /// Where trajectories put the car in this camera's image: `paths` (N, T, 3) or (T, 3) of
    /// (x, y, yaw) in the vehicle frame at the image's pose (the frame `Mppi`'s image-mode
    /// rollouts use), trajectory k weighing `weights[k]` (default 1 each). Counts the points
    /// `Mppi.visitation()` and `ImageCost` use: returns the same `(visits (H, W) float32,
    /// outside, skipped)`. `min_weight` is 0 unless given: every path counts (an expert's
    /// weighs 1, not a planner's share of 1).
    #[pyo3(signature = (paths, weights = None, *, roll: "float | None" = None, footprint: "tuple[float, float] | None" = None,
                        footprint_offset: "float | None" = None, min_weight: "float | None" = None))]
    #[allow(clippy::too_many_arguments)]
    fn visitation<'py>(&self, py: Python<'py>, paths: &Bound<'py, PyAny>, weights: Option<&Bound<'py, PyAny>>, roll: Option<&Bound<'py, PyAny>>,
                       footprint: Option<&Bound<'py, PyAny>>, footprint_offset: Option<&Bound<'py, PyAny>>, min_weight: Option<&Bound<'py, PyAny>>)
                       -> PyResult<(Bound<'py, PyArrayDyn<f32>>, f32, f32)> {
        let (v, shape) = floats(paths, "paths")?;
        let (n, t) = match shape.as_slice() {
            [t, 3] => (1, *t),
            [n, t, 3] => (*n, *t),
            _ => return Err(value_error("paths", "shape (N, T, 3) or (T, 3) of (x, y, yaw)", format!("shape {shape:?}"))),
        };
        if t == 0 {
            return Err(value_error("paths", "at least one step", "T = 0"));
        }
        if let Some(x) = v.iter().find(|x| !(x.is_finite() && x.abs() <= 1e6)) {
            return Err(value_error("paths", "finite coordinates within 1e6 m", x));
        }
        let weights: Vec<f32> = match weights {
            None => vec![1.0; n],
            Some(w) => {
                let (w, shape) = floats(w, "weights")?;
                if shape != [n] {
                    return Err(value_error("weights", &format!("shape ({n},), one per path"), format!("shape {shape:?}")));
                }
                if let Some(x) = w.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
                    return Err(value_error("weights", "finite numbers >= 0", x));
                }
                w.iter().map(|x| *x as f32).collect()
            }
        };
        let footprint = super::costs::footprint(footprint, footprint_offset)?;
        let min_weight = opt(min_weight, "min_weight", 0.0)?;
        let roll = opt(roll, "roll", 0.0)?;
        let steps: Vec<[f32; 3]> = v.chunks_exact(3).map(|c| [c[0] as f32, c[1] as f32, c[2] as f32]).collect();
        let projection = self.inner.projection(roll);
        let out = py.detach(|| {
            let groups = airl::mppi::visitation::groups_of(&steps, t);
            let mut padded = weights;
            padded.resize(n.div_ceil(airl::dynamics::LANES) * airl::dynamics::LANES, 0.0);
            airl::mppi::visitation::visitation(airl::simd::active(), &projection, footprint.as_ref(), &groups, t, &padded, min_weight)
        }).py()?;
        Ok((super::convert::to_numpy(py, numpy::ndarray::Ix2(out.height, out.width), out.map), out.outside, out.skipped))
    }

    fn __repr__(&self) -> String {
        match self.inner.pinhole_params() {
            Some(p) => format!(
                "Camera({}x{}, fx={:.2}, fy={:.2}, cx={:.2}, cy={:.2}, mount=({}, {}, {}), pitch={}, yaw={})",
                self.inner.width(), self.inner.height(), p.fx, p.fy, p.cx, p.cy, p.x, p.y, p.height, p.pitch, p.yaw
            ),
            None => format!("Camera.from_matrix({}x{})", self.inner.width(), self.inner.height()),
        }
    }
}

fn image_size(width: u32, height: u32) -> PyResult<(u32, u32)> {
    let side = 1..=MAX_IMAGE_SIDE;
    if !side.contains(&width) || !side.contains(&height) {
        return Err(value_error("image size", &format!("width and height in 1..={MAX_IMAGE_SIDE}"), format!("{width}x{height}")));
    }
    Ok((width, height))
}

fn check_finite_f64(what: &str, v: &[f64]) -> PyResult<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(value_error(what, "finite values", format!("{} at index {i}", v[i]))),
    }
}
