//! How a model's step does its arithmetic. [`Arithmetic::Exact`] is the operations the
//! simulator and the map expert have always run, so their bits never change (every dataset
//! and network was made with them). [`Arithmetic::Fast`] is the image-space planners': a
//! division by a parameter becomes a multiplication by its reciprocal, a pair of divisions by
//! one value shares one reciprocal, and the front wheel angle's sine and cosine skip the range
//! reduction (|delta| <= max_steer, within pi/4 for every car this project builds). Fast is
//! within a few f32 roundings of Exact per step (`rust/tests/dynamics.rs` bounds it); it is
//! the same for one lane or eight, on every SIMD path and thread count.

use std::f32::consts::FRAC_PI_4;

use crate::math;
use crate::simd::Real;

/// Which arithmetic a model steps with (`MppiConfig::arithmetic`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Arithmetic {
    /// The simulator's and the map expert's operations: their bits, always.
    Exact,
    /// Cheaper operations for planning (the image-space planners' default).
    #[default]
    Fast,
}

/// The operations that differ between [`Exact`] and [`Fast`], as types, so each rollout kernel
/// is compiled for one of them.
pub(crate) trait Arith: Copy + Send + Sync + 'static {
    /// `x / c` for a model parameter `c`.
    fn div_const<T: Real>(x: T, c: f32) -> T;
    /// `(a / d, b / d)`.
    fn div_pair<T: Real>(a: T, b: T, d: T) -> (T, T);
    /// (sin, cos) of the front wheel angle, |delta| <= `max_steer`.
    fn steer_sin_cos<T: Real>(delta: T, max_steer: f32) -> (T, T);
    /// The no-slip curvature tan(delta) / wheelbase from the angle's sine and cosine.
    fn curvature<T: Real>(sin: T, cos: T, wheelbase: f32) -> T;
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct Exact;

#[derive(Clone, Copy, Debug)]
pub(crate) struct Fast;

impl Arith for Exact {
    #[inline(always)]
    fn div_const<T: Real>(x: T, c: f32) -> T {
        x / T::splat(c)
    }
    #[inline(always)]
    fn div_pair<T: Real>(a: T, b: T, d: T) -> (T, T) {
        (a / d, b / d)
    }
    #[inline(always)]
    fn steer_sin_cos<T: Real>(delta: T, _max_steer: f32) -> (T, T) {
        math::sin_cos(delta)
    }
    #[inline(always)]
    fn curvature<T: Real>(sin: T, cos: T, wheelbase: f32) -> T {
        sin / cos / T::splat(wheelbase)
    }
}

impl Arith for Fast {
    #[inline(always)]
    fn div_const<T: Real>(x: T, c: f32) -> T {
        x * T::splat(1.0 / c)
    }
    #[inline(always)]
    fn div_pair<T: Real>(a: T, b: T, d: T) -> (T, T) {
        let inv = T::splat(1.0) / d;
        (a * inv, b * inv)
    }
    #[inline(always)]
    fn steer_sin_cos<T: Real>(delta: T, max_steer: f32) -> (T, T) {
        // One branch per step on a parameter, the same for every lane.
        if max_steer <= FRAC_PI_4 { math::sin_cos_reduced(delta) } else { math::sin_cos(delta) }
    }
    #[inline(always)]
    fn curvature<T: Real>(sin: T, cos: T, wheelbase: f32) -> T {
        sin / (cos * T::splat(wheelbase))
    }
}
