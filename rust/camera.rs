//! Cameras: a pinhole with intrinsics and a mount pose on the vehicle, or any 3x4 projection
//! matrix (affine and top-down cameras included). Both reduce to one 3x4 matrix `P` that maps
//! homogeneous vehicle-frame points to homogeneous pixels `(col, row, 1)`.
//!
//! The vehicle's roll tilts the camera with the body. The roll axis is the vehicle's x axis at
//! ground level (a simplification: the roll centre of a small car sits near the ground).
//!
//! The public API is f64 so that projecting world points far from the origin stays exact; the
//! MPPI hot path takes an f32 [`Projection`] made once per control step.

use nalgebra::{Matrix3, Matrix3x4, Matrix4, Rotation3, Vector3, Vector4};

use crate::error::{Error, Result};

/// The paper's image size (pixels): the camera, the networks and the costmap.
pub const IMAGE_WIDTH: u32 = 160;
pub const IMAGE_HEIGHT: u32 = 128;
/// The largest image side a camera accepts, and the most pixels (a 2048 x 2048 image): a
/// render, a costmap and the per-pixel rays stay within tens of MB.
pub const MAX_IMAGE_SIDE: u32 = 16384;
pub const MAX_IMAGE_PIXELS: u64 = 1 << 22;

/// The pinhole description a camera was built from, kept for display and for the Python API.
#[derive(Clone, Debug, PartialEq)]
pub struct Pinhole {
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Camera position in the vehicle frame (m): forward of the CG, left, and height above
    /// the ground.
    pub x: f64,
    pub y: f64,
    pub height: f64,
    /// Downward tilt (rad); 0 looks at the horizon.
    pub pitch: f64,
    /// Leftward pan (rad).
    pub yaw: f64,
}

impl Pinhole {
    /// AutoRally's camera (1280x1024, fx 817.5, fy 821.1, cx 621.3, cy 532.6) scaled to
    /// `width` x `height`, mounted 0.4 m ahead of the rear axle (0.17 m ahead of the CG for the
    /// default lr = 0.23 m), 0.33 m above the ground, with no pitch.
    pub fn autorally(width: u32, height: u32) -> Self {
        let sx = width as f64 / 1280.0;
        let sy = height as f64 / 1024.0;
        Pinhole {
            fx: 817.5 * sx,
            fy: 821.1 * sy,
            cx: 621.3 * sx,
            cy: 532.6 * sy,
            x: 0.17,
            y: 0.0,
            height: 0.33,
            pitch: 0.0,
            yaw: 0.0,
        }
    }

    pub fn intrinsics(&self) -> Matrix3<f64> {
        Matrix3::new(self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0)
    }

    /// Rotation from the vehicle frame (x forward, y left, z up) to the OpenCV camera frame
    /// (x right, y down, z along the optical axis).
    pub fn rotation(&self) -> Matrix3<f64> {
        // Mount: pan about the vehicle's z, then tilt about the panned y (positive = down).
        let mount = Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), self.pitch);
        let axes = Matrix3::new(0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0);
        axes * mount.matrix().transpose()
    }

    /// Translation t of the extrinsics [R | t], t = -R C.
    pub fn translation(&self) -> Vector3<f64> {
        -(self.rotation() * Vector3::new(self.x, self.y, self.height))
    }

    fn validate(&self) -> Result<()> {
        let all = [self.fx, self.fy, self.cx, self.cy, self.x, self.y, self.height, self.pitch, self.yaw];
        if let Some(v) = all.iter().find(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "camera parameter".into(), value: *v });
        }
        if self.fx <= 0.0 || self.fy <= 0.0 {
            return Err(Error::config("camera intrinsics", format!("fx and fy must be > 0, got {} and {}", self.fx, self.fy)));
        }
        Ok(())
    }
}

/// A camera: image size plus a 3x4 projection from the vehicle frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    width: u32,
    height: u32,
    matrix: Matrix3x4<f64>,
    pinhole: Option<Pinhole>,
}

impl Camera {
    pub fn pinhole(width: u32, height: u32, pinhole: Pinhole) -> Result<Self> {
        check_size(width, height)?;
        pinhole.validate()?;
        let mut rt = Matrix3x4::zeros();
        rt.fixed_view_mut::<3, 3>(0, 0).copy_from(&pinhole.rotation());
        rt.set_column(3, &pinhole.translation());
        let matrix = pinhole.intrinsics() * rt;
        Ok(Camera { width, height, matrix, pinhole: Some(pinhole) })
    }

    /// The AutoRally camera scaled to `width` x `height` ([`IMAGE_WIDTH`] x [`IMAGE_HEIGHT`] in the paper).
    pub fn autorally(width: u32, height: u32) -> Result<Self> {
        Self::pinhole(width, height, Pinhole::autorally(width, height))
    }

    /// A top-down camera over the ground: the vehicle's CG at pixel `origin_px` (col, row),
    /// forward up the image and left to the left, `px_per_m` (forward, sideways) pixels per
    /// metre; z is ignored, as on the ground. For a world drawn from above (a 2D simulator's
    /// map around the car).
    pub fn top_down(width: u32, height: u32, px_per_m: [f64; 2], origin_px: [f64; 2]) -> Result<Self> {
        for (i, v) in px_per_m.iter().enumerate() {
            if !(v.is_finite() && *v > 0.0 && *v <= 1e6) {
                return Err(Error::config("px_per_m", format!("entry {i} must be in (0, 1e6] px/m, got {v}")));
            }
        }
        if let Some(v) = origin_px.iter().find(|v| !(v.is_finite() && v.abs() <= 1e7)) {
            return Err(Error::config("origin_px", format!("must be finite pixels within 1e7, got {v}")));
        }
        let [fwd, side] = px_per_m;
        let [col, row] = origin_px;
        // col = col0 - side * y, row = row0 - fwd * x: forward is up, left is left.
        Self::from_matrix(width, height, [[0.0, -side, 0.0, col], [-fwd, 0.0, 0.0, row], [0.0, 0.0, 0.0, 1.0]])
    }

    /// Any 3x4 projection matrix, row-major, from homogeneous vehicle-frame points to
    /// homogeneous pixels. The sign is normalised so that points in front have w > 0.
    pub fn from_matrix(width: u32, height: u32, rows: [[f64; 4]; 3]) -> Result<Self> {
        check_size(width, height)?;
        let flat: Vec<f64> = rows.iter().flatten().copied().collect();
        if let Some(v) = flat.iter().find(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what: "projection matrix".into(), value: *v });
        }
        let mut matrix = Matrix3x4::from_row_slice(&flat);
        let m = matrix.fixed_view::<3, 3>(0, 0).into_owned();
        let det = m.determinant();
        // For a finite camera depth has the sign of det(M) * w; for an affine camera (last row
        // [0 0 0 w]) make w positive.
        let flip = if det.abs() > 1e-12 { det < 0.0 } else { matrix[(2, 3)] < 0.0 };
        if flip {
            matrix = -matrix;
        }
        if matrix.row(0).iter().chain(matrix.row(1).iter()).all(|v| *v == 0.0) || matrix.row(2).iter().all(|v| *v == 0.0) {
            return Err(Error::config("projection matrix", "is degenerate (a zero row)"));
        }
        Ok(Camera { width, height, matrix, pinhole: None })
    }

    pub fn width(&self) -> u32 {
        self.width
    }
    pub fn height(&self) -> u32 {
        self.height
    }
    pub fn matrix(&self) -> &Matrix3x4<f64> {
        &self.matrix
    }
    pub fn pinhole_params(&self) -> Option<&Pinhole> {
        self.pinhole.as_ref()
    }

    /// The projection for a body rolled by `roll` rad (positive: right side down), from
    /// road-aligned vehicle-frame points.
    #[inline]
    pub fn matrix_with_roll(&self, roll: f64) -> Matrix3x4<f64> {
        if roll == 0.0 {
            return self.matrix;
        }
        // A road-frame point seen from the rolled body: p_body = R_x(roll)^T p_road.
        let r = Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
        let mut t = Matrix4::identity();
        t.fixed_view_mut::<3, 3>(0, 0).copy_from(&r.matrix().transpose());
        self.matrix * t
    }

    /// Projects one vehicle-frame point. Returns `(col, row, valid)`; `valid` means in front
    /// of the camera and inside the image. Points behind the camera give NaN pixels.
    #[inline]
    pub fn project_with(&self, p: &Matrix3x4<f64>, point: [f64; 3]) -> (f64, f64, bool) {
        let h = p * Vector4::new(point[0], point[1], point[2], 1.0);
        if h.z <= 1e-9 {
            return (f64::NAN, f64::NAN, false);
        }
        let (u, v) = (h.x / h.z, h.y / h.z);
        (u, v, self.inside(u, v))
    }

    #[inline]
    fn inside(&self, u: f64, v: f64) -> bool {
        u >= 0.0 && v >= 0.0 && u < self.width as f64 && v < self.height as f64
    }

    /// Projects vehicle-frame points with the given body roll. (`#[inline]`: callers in other
    /// crates, the bindings and the benches, inline it as the one-crate build's LTO did.)
    #[inline]
    pub fn project(&self, points: &[[f64; 3]], roll: f64) -> Vec<(f64, f64, bool)> {
        let p = self.matrix_with_roll(roll);
        points.iter().map(|q| self.project_with(&p, *q)).collect()
    }

    /// Projects world-frame points seen from a vehicle at `pose = (x, y, yaw)` with `roll`.
    pub fn project_world(&self, points: &[[f64; 3]], pose: [f64; 3], roll: f64) -> Vec<(f64, f64, bool)> {
        let p = self.matrix_with_roll(roll);
        let (s, c) = pose[2].sin_cos();
        points
            .iter()
            .map(|q| {
                let (dx, dy) = (q[0] - pose[0], q[1] - pose[1]);
                self.project_with(&p, [c * dx + s * dy, -s * dx + c * dy, q[2]])
            })
            .collect()
    }

    /// Casts each pixel's ray to the ground plane z = 0 of the (road-aligned) vehicle frame.
    /// Returns the vehicle-frame ground point and whether the ray hits the ground in front of
    /// the camera (pixels above the horizon do not).
    pub fn ground_points(&self, pixels: &[[f64; 2]], roll: f64) -> Vec<([f64; 3], bool)> {
        let p = self.matrix_with_roll(roll);
        // Ground plane to image is the homography of P's columns 0, 1 and 3.
        let h = Matrix3::from_columns(&[p.column(0).into_owned(), p.column(1).into_owned(), p.column(3).into_owned()]);
        let Some(h_inv) = h.try_inverse() else {
            return vec![([f64::NAN; 3], false); pixels.len()];
        };
        pixels
            .iter()
            .map(|px| {
                let g = h_inv * Vector3::new(px[0], px[1], 1.0);
                if g.z.abs() < 1e-12 {
                    return ([f64::NAN; 3], false);
                }
                let (x, y) = (g.x / g.z, g.y / g.z);
                let depth = (p * Vector4::new(x, y, 0.0, 1.0)).z;
                if depth > 1e-9 {
                    ([x, y, 0.0], true)
                } else {
                    ([f64::NAN; 3], false)
                }
            })
            .collect()
    }

    /// The f32 projection MPPI uses for a whole control step.
    pub fn projection(&self, roll: f32) -> Projection {
        let p = self.matrix_with_roll(roll as f64);
        Projection {
            rows: std::array::from_fn(|r| std::array::from_fn(|c| p[(r, c)] as f32)),
            width: self.width as f32,
            height: self.height as f32,
        }
    }
}

fn check_size(width: u32, height: u32) -> Result<()> {
    if width == 0 || height == 0 || width > MAX_IMAGE_SIDE || height > MAX_IMAGE_SIDE || width as u64 * height as u64 > MAX_IMAGE_PIXELS {
        return Err(Error::config(
            "image size",
            format!("width and height must be in 1..={MAX_IMAGE_SIDE}, with at most {MAX_IMAGE_PIXELS} pixels, got {width}x{height}"),
        ));
    }
    Ok(())
}

/// A 3x4 projection in f32 for the hot loop, with the image bounds.
#[derive(Clone, Copy, Debug)]
pub struct Projection {
    pub rows: [[f32; 4]; 3],
    pub width: f32,
    pub height: f32,
}

impl Projection {
    /// Pixel `(col, row)` of a ground point `(x, y, 0)`, or `None` when it is behind the camera
    /// or outside the image.
    #[inline(always)]
    pub fn ground_pixel(&self, x: f32, y: f32) -> Option<(f32, f32)> {
        let [a, b, c] = &self.rows;
        let w = c[0] * x + c[1] * y + c[3];
        if w <= 1e-6 {
            return None;
        }
        let inv = 1.0 / w;
        let u = (a[0] * x + a[1] * y + a[3]) * inv;
        let v = (b[0] * x + b[1] * y + b[3]) * inv;
        if u >= 0.0 && v >= 0.0 && u < self.width && v < self.height {
            Some((u, v))
        } else {
            None
        }
    }
}
