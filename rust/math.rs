//! Fast, deterministic trigonometry for the rollout loop, generic over one lane (`f32`) or
//! eight (`f32x8`). libm's sinf/tanf/atanf are correctly rounded but scalar and cost 10-20 ns
//! each, and a rollout step needs several; these are within 1e-6 of them over the ranges the
//! models use (see the tests), branch-free, and give the same bits for one lane or eight.

use std::f32::consts::{FRAC_PI_2, FRAC_PI_6};

use crate::simd::Real;

/// Rounds to the nearest integer (ties to even) with two additions: adding 1.5 * 2^23 pushes
/// the fraction out of an f32's mantissa. Exact for |x| < 2^22.
#[inline(always)]
fn round_nearest<T: Real>(x: T) -> T {
    let magic = T::splat(12_582_912.0);
    (x + magic) - magic
}

/// (sin x, cos x). Accurate to about 1e-6 for |x| < 1e4 rad.
#[inline(always)]
pub fn sin_cos<T: Real>(x: T) -> (T, T) {
    // Cody-Waite reduction to r in [-pi/4, pi/4]: x = k pi/2 + r, with pi/2 split in three
    // so that k * P1 and k * P2 are exact (Cephes' constants).
    let k = round_nearest(x * T::splat(std::f32::consts::FRAC_2_PI));
    let r = ((x - k * T::splat(1.570_312_5)) - k * T::splat(4.837_513e-4)) - k * T::splat(7.549_79e-8);
    let (s, c) = sin_cos_reduced(r);
    // The quadrant q = k mod 4, in floating point so that it is the same code for one lane or
    // eight: floor(k / 4) = round(k / 4 - 3/8) for integral k.
    let q = k - T::splat(4.0) * round_nearest(k * T::splat(0.25) - T::splat(0.375));
    let swap = q.eq(T::splat(1.0)) | q.eq(T::splat(3.0));
    let (a, b) = (T::select(swap, c, s), T::select(swap, s, c));
    let sin = T::select(q.gt(T::splat(1.5)), -a, a);
    let cos = T::select(q.gt(T::splat(0.5)) & q.lt(T::splat(2.5)), -b, b);
    (sin, cos)
}

/// (sin r, cos r) for |r| <= pi/4, with no range reduction: Taylor series to r^7 and r^8,
/// truncation below 3e-7. [`sin_cos`]'s polynomials, so its bits on the reduced range.
#[inline(always)]
pub fn sin_cos_reduced<T: Real>(r: T) -> (T, T) {
    let r2 = r * r;
    let s = r + r * r2 * (T::splat(-1.0 / 6.0) + r2 * (T::splat(1.0 / 120.0) + r2 * T::splat(-1.0 / 5040.0)));
    let c = T::splat(1.0)
        + r2 * (T::splat(-0.5) + r2 * (T::splat(1.0 / 24.0) + r2 * (T::splat(-1.0 / 720.0) + r2 * T::splat(1.0 / 40320.0))));
    (s, c)
}

/// tan x for |x| < pi/2.
#[inline(always)]
pub fn tan<T: Real>(x: T) -> T {
    let (s, c) = sin_cos(x);
    s / c
}

/// atan x, accurate to about 1e-7 everywhere.
#[inline(always)]
pub fn atan<T: Real>(x: T) -> T {
    let abs = x.abs();
    let one = T::splat(1.0);
    let invert = abs.gt(one);
    let a = T::select(invert, one / abs.max(one), abs);
    // atan(a) = pi/6 + atan((a sqrt3 - 1) / (a + sqrt3)) brings a into [-tan(pi/12), tan(pi/12)].
    let sqrt3 = T::splat(1.732_050_8);
    let shift = a.gt(T::splat(0.267_949_2));
    let a = T::select(shift, (a * sqrt3 - one) / (a + sqrt3), a);
    let a2 = a * a;
    let r = a
        * (one + a2 * (T::splat(-1.0 / 3.0) + a2 * (T::splat(1.0 / 5.0) + a2 * (T::splat(-1.0 / 7.0) + a2 * T::splat(1.0 / 9.0)))));
    let r = T::select(shift, r + T::splat(FRAC_PI_6), r);
    let r = T::select(invert, T::splat(FRAC_PI_2) - r, r);
    T::select(x.lt(T::splat(0.0)), -r, r)
}
