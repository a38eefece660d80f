//! The car's outline, for crash terms that check the body rather than one point.

use crate::error::{Error, Result};

/// A rectangle `length` x `width` (m) whose centre sits `offset` m ahead of the state's
/// reference point (the CG), aligned with the car's yaw. The simulator's body is 1.0 x 0.6 m,
/// centred between the axles: `offset = (lf - lr) / 2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    pub length: f32,
    pub width: f32,
    pub offset: f32,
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

    /// The checked points in the body frame, relative to the reference point: the four
    /// corners, then the middles of the front, rear, left and right sides. Eight points are
    /// at most 0.3 m apart on the default body, closer than a costmap pixel at 3 m.
    pub fn points(&self) -> [[f32; 2]; 8] {
        let (a, b, o) = (0.5 * self.length, 0.5 * self.width, self.offset);
        [[o + a, b], [o + a, -b], [o - a, b], [o - a, -b], [o + a, 0.0], [o - a, 0.0], [o, b], [o, -b]]
    }
}
