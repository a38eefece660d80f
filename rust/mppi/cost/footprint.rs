//! The car's outline, for crash terms that check the body rather than one point.

use crate::error::{Error, Result};
use crate::simd::Real;

/// Points checked on a footprint: the four corners, then the middles of the front, rear,
/// left and right sides. Eight points are at most 0.5 m apart on the default body.
pub const OUTLINE: usize = 8;

/// A rectangle `length` x `width` (m) whose centre sits `offset` m ahead of the state's
/// reference point (the CG), aligned with the car's yaw. The simulator's body is 1.0 x 0.6 m,
/// centred between the axles: `offset = (lf - lr) / 2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    pub length: f32,
    pub width: f32,
    pub offset: f32,
}

/// The points checked per step: the footprint's outline, or the reference point alone.
pub fn points(footprint: Option<&Footprint>) -> usize {
    footprint.map_or(1, |_| OUTLINE)
}

impl Footprint {
    pub fn new(length: f32, width: f32, offset: f32) -> Result<Self> {
        for (name, v) in [("footprint length", length), ("footprint width", width)] {
            if !(v.is_finite() && v > 0.0 && v <= 100.0) {
                return Err(Error::config(name, format!("must be a finite number in (0, 100] m, got {v}")));
            }
        }
        if !(offset.is_finite() && offset.abs() <= 100.0) {
            return Err(Error::config("footprint offset", format!("must be a finite number in [-100, 100] m, got {offset}")));
        }
        Ok(Self { length, width, offset })
    }

    /// The [`OUTLINE`] points from the reference point `base` and the body's forward and left
    /// unit axes, in any space linear in the ground point: ground positions (base (x, y),
    /// axes (cos, sin) and (-sin, cos)), or homogeneous pixels (their images through the
    /// camera). Centre C = base + offset fwd, then C +- half length fwd +- half width left.
    #[inline(always)]
    pub fn outline<T: Real, const N: usize>(&self, base: [T; N], fwd: [T; N], left: [T; N]) -> [[T; N]; OUTLINE] {
        let (half_l, half_w, offset) = (T::splat(0.5 * self.length), T::splat(0.5 * self.width), T::splat(self.offset));
        let centre: [T; N] = std::array::from_fn(|i| base[i] + offset * fwd[i]);
        let along: [T; N] = std::array::from_fn(|i| half_l * fwd[i]);
        let across: [T; N] = std::array::from_fn(|i| half_w * left[i]);
        let front: [T; N] = std::array::from_fn(|i| centre[i] + along[i]);
        let rear: [T; N] = std::array::from_fn(|i| centre[i] - along[i]);
        let plus = |p: &[T; N]| std::array::from_fn(|i| p[i] + across[i]);
        let minus = |p: &[T; N]| std::array::from_fn(|i| p[i] - across[i]);
        [plus(&front), minus(&front), plus(&rear), minus(&rear), front, rear, plus(&centre), minus(&centre)]
    }
}
