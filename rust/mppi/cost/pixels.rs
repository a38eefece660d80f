//! Where a checked ground point lands in the costmap: shared by the image terms and by the
//! visitation, so that what a term charges and what the visitation counts are the same pixels.

use crate::camera::Projection;
use crate::dynamics::LANES;
use crate::simd::{f32x8, Real};

/// The images (homogeneous pixel offsets) of the body's forward and left unit vectors for a
/// yaw of (sin, cos): the projection is linear in the ground point.
#[inline(always)]
pub(crate) fn axes<T: Real>(rows: &[[T; 4]; 3], sn: T, cs: T) -> ([T; 3], [T; 3]) {
    (std::array::from_fn(|i| rows[i][0] * cs + rows[i][1] * sn), std::array::from_fn(|i| rows[i][1] * cs - rows[i][0] * sn))
}

/// The homogeneous pixel (u w, v w, w) of the ground point (x, y).
#[inline(always)]
pub(crate) fn homogeneous<T: Real>(rows: &[[T; 4]; 3], x: T, y: T) -> [T; 3] {
    let [a, b, c] = rows;
    [a[0] * x + a[1] * y + a[3], b[0] * x + b[1] * y + b[3], c[0] * x + c[1] * y + c[3]]
}

/// The pixel of a homogeneous image point, as [`Projection::ground_pixel`] decides it.
#[inline(always)]
pub(crate) fn homogeneous_pixel(p: &Projection, h: [f32; 3]) -> Option<(f32, f32)> {
    if h[2] <= 1e-6 {
        return None;
    }
    let inv = 1.0 / h[2];
    let (u, v) = (h[0] * inv, h[1] * inv);
    (u >= 0.0 && v >= 0.0 && u < p.width && v < p.height).then_some((u, v))
}

/// Eight homogeneous pixels at once: the lanes in view, and each lane's flat index into a
/// row-major image of `stride` columns (0 for lanes out of view). `size` is (width, height).
/// The caller keeps the image below 2^24 pixels, where the index is exact in f32.
#[inline(always)]
pub(crate) fn view_lanes(hp: [f32x8; 3], size: [f32x8; 2], stride: f32x8) -> (f32x8, [i32; LANES]) {
    let (one, zero) = (f32x8::ONE, f32x8::ZERO);
    // `homogeneous_pixel` for eight points: lanes out of view are masked, not branched on.
    let front = hp[2].simd_gt(f32x8::splat(1e-6));
    let inv = one / front.select(hp[2], one);
    let (u, v) = (hp[0] * inv, hp[1] * inv);
    let inside = front & u.simd_ge(zero) & v.simd_ge(zero) & u.simd_lt(size[0]) & v.simd_lt(size[1]);
    // The index is made in the vector unit, floored by truncation (u, v >= 0).
    // SAFETY: lanes out of view are 0; in view, 0 <= u < width and 0 <= v < height (so
    // neither is NaN), and row * stride + col < 2^24.
    let (col, row) = unsafe { (inside.select(u, zero).trunc_in_range(), inside.select(v, zero).trunc_in_range()) };
    // black_box keeps the index arithmetic in the vector unit: left alone, the compiler
    // would redo it lane by lane for the loads that follow.
    let index = std::hint::black_box(unsafe { (row * stride + col).to_i32_in_range() });
    (inside, index)
}
