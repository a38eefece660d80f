//! Cost terms ("critics"). Each term prices a whole rollout, so a new term is one struct here
//! and never touches the sampler or the controller.
//!
//! The paper's running cost: l(x_t) = C_speed (v_d - v_x,t)^2 + C_crash I(x_t).

use crate::camera::Projection;
use crate::costmap::{ImageCostmap, WorldMap};
use crate::dynamics::{Control, State, VX, X, Y};

pub trait CostTerm: Send + Sync {
    /// The cost of one rollout; `states[t]` is the state after applying `controls[t]`.
    fn rollout_cost(&self, states: &[State], controls: &[Control]) -> f32;
}

/// C_speed (v_d - v_x)^2 at every step.
#[derive(Clone, Debug)]
pub struct SpeedCost {
    pub coeff: f32,
    pub desired: f32,
}

impl CostTerm for SpeedCost {
    #[inline]
    fn rollout_cost(&self, states: &[State], _: &[Control]) -> f32 {
        self.coeff * states.iter().map(|s| (self.desired - s[VX]).powi(2)).sum::<f32>()
    }
}

/// Sums C_crash over steps that are crashed, where `is_crash(t)` says whether step t is on a
/// high-cost cell and `extra(t)` adds any per-step cost. With `sticky`, every step after the
/// first crash counts as crashed.
#[inline(always)]
fn crash_sum(n: usize, coeff: f32, sticky: bool, mut step: impl FnMut(usize) -> (bool, f32)) -> f32 {
    let mut crashed = false;
    let mut total = 0.0;
    for t in 0..n {
        let (hit, extra) = step(t);
        crashed = hit || (sticky && crashed);
        total += extra + if crashed { coeff } else { 0.0 };
    }
    total
}

/// Image mode: each predicted position, relative to the pose at which the image was taken, is
/// projected through the camera into the costmap; a high-cost pixel costs C_crash.
#[derive(Clone, Debug)]
pub struct ImageCrashCost<'a> {
    pub costmap: ImageCostmap<'a>,
    pub projection: Projection,
    pub coeff: f32,
    pub threshold: f32,
    pub outside_cost: f32,
    pub sticky: bool,
}

impl CostTerm for ImageCrashCost<'_> {
    #[inline]
    fn rollout_cost(&self, states: &[State], _: &[Control]) -> f32 {
        crash_sum(states.len(), self.coeff, self.sticky, |t| {
            let s = &states[t];
            match self.projection.ground_pixel(s[X], s[Y]) {
                Some((u, v)) => (self.costmap.at(u, v) >= self.threshold, 0.0),
                None => (false, self.outside_cost),
            }
        })
    }
}

/// World mode: the track map value (0 centre, 1 border, above 1 off track) weighted by
/// `track_coeff`, and C_crash at or above the threshold.
#[derive(Clone, Debug)]
pub struct WorldMapCost<'a> {
    pub map: &'a WorldMap,
    pub track_coeff: f32,
    pub coeff: f32,
    pub threshold: f32,
    pub sticky: bool,
}

impl CostTerm for WorldMapCost<'_> {
    #[inline]
    fn rollout_cost(&self, states: &[State], _: &[Control]) -> f32 {
        crash_sum(states.len(), self.coeff, self.sticky, |t| {
            let v = self.map.value(states[t][X], states[t][Y]);
            (v >= self.threshold, self.track_coeff * v)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;

    fn at(x: f32, y: f32, vx: f32) -> State {
        [x, y, 0.0, 0.0, vx, 0.0, 0.0]
    }

    #[test]
    fn speed_cost_is_quadratic() {
        let c = SpeedCost { coeff: 1.8, desired: 5.0 };
        let cost = c.rollout_cost(&[at(0.0, 0.0, 4.0), at(0.0, 0.0, 7.0)], &[[0.0; 2]; 2]);
        assert!((cost - 1.8 * (1.0 + 4.0)).abs() < 1e-5);
    }

    #[test]
    fn image_crash_reads_the_projected_pixel_and_sticks() {
        let cam = Camera::autorally(160, 128).unwrap();
        let projection = cam.projection(0.0);
        // White (cost) left half of the image: points to the left of the car.
        let data: Vec<f32> = (0..128 * 160).map(|i| if i % 160 < 80 { 1.0 } else { 0.0 }).collect();
        let costmap = ImageCostmap::new(&data, 160, 128).unwrap();
        let term = ImageCrashCost { costmap, projection, coeff: 0.9, threshold: 0.5, outside_cost: 0.0, sticky: true };
        let right = [at(2.0, -0.5, 5.0), at(3.0, -0.5, 5.0)];
        assert_eq!(term.rollout_cost(&right, &[[0.0; 2]; 2]), 0.0);
        // Left, then right again: sticky crash pays on both steps.
        let left_then_right = [at(2.0, 0.5, 5.0), at(3.0, -0.5, 5.0)];
        assert!((term.rollout_cost(&left_then_right, &[[0.0; 2]; 2]) - 1.8).abs() < 1e-6);
        // Behind the camera: outside the image, free by default.
        assert_eq!(term.rollout_cost(&[at(-2.0, 0.5, 5.0)], &[[0.0; 2]]), 0.0);
        let strict = ImageCrashCost { outside_cost: 3.0, sticky: false, ..term };
        assert!((strict.rollout_cost(&[at(-2.0, 0.5, 5.0), at(2.0, 0.5, 5.0), at(3.0, -0.5, 5.0)], &[[0.0; 2]; 3]) - 3.9).abs() < 1e-6);
    }
}
