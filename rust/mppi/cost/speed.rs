//! C_speed (v_d - v_x)^2 at every step: the paper's speed term.

use crate::simd::{f32x8, Simd};

use super::{lanes_on_every_path, CostContext, CostTerm};
use crate::dynamics::{Control, Lanes, State, VX};
use crate::error::{Error, Result};

#[derive(Clone, Debug, PartialEq)]
pub struct SpeedCost {
    /// C_speed.
    pub coeff: f32,
    /// v_d (m/s): 5.0 off-road, 2.5 on-road.
    pub desired: f32,
}

impl Default for SpeedCost {
    fn default() -> Self {
        Self { coeff: 1.8, desired: 5.0 }
    }
}

impl SpeedCost {
    pub fn validate(&self) -> Result<()> {
        crate::error::check_non_negative("speed coeff", self.coeff)?;
        if !self.desired.is_finite() {
            return Err(Error::config("desired_speed", format!("must be finite, got {}", self.desired)));
        }
        Ok(())
    }
}

impl CostTerm for SpeedCost {
    fn name(&self) -> &'static str {
        "SpeedCost"
    }

    #[inline]
    fn rollout_cost(&self, _: &CostContext<'_>, states: &[State], _: &[Control]) -> f32 {
        self.coeff * states.iter().map(|s| (self.desired - s[VX]).powi(2)).sum::<f32>()
    }

    lanes_on_every_path!(SpeedCost);
}

impl SpeedCost {
    #[inline(always)]
    fn lanes(&self, _: Simd, _: &CostContext<'_>, states: &[[Lanes; 7]], _: &[[Lanes; 2]]) -> Lanes {
        let desired = f32x8::splat(self.desired);
        let mut sum = f32x8::ZERO;
        for s in states {
            let e = desired - f32x8::from(s[VX]);
            sum += e * e;
        }
        (f32x8::splat(self.coeff) * sum).to_array()
    }
}
