//! Cost terms ("critics"). Each term prices a whole rollout, so a new term is one struct here
//! and never touches the sampler or the controller.
//!
//! The paper's running cost: l(x_t) = C_speed (v_d - v_x,t)^2 + C_crash I(x_t).

use crate::camera::Projection;
use crate::costmap::{ImageCostmap, WorldMap};
use wide::f32x8;

use crate::dynamics::{Control, Lanes, State, LANES, VX, X, Y};

pub trait CostTerm: Send + Sync {
    /// The cost of one rollout; `states[t]` is the state after applying `controls[t]`.
    fn rollout_cost(&self, states: &[State], controls: &[Control]) -> f32;

    /// The costs of [`LANES`] rollouts stored as structure of arrays: `states[t][i][l]` is
    /// component i at step t of rollout l. The default calls [`CostTerm::rollout_cost`] per
    /// lane; the built-in terms override it with vectorisable loops.
    fn rollout_cost_lanes(&self, states: &[[Lanes; 7]], controls: &[[Lanes; 2]]) -> Lanes {
        let mut s = vec![[0.0f32; 7]; states.len()];
        let mut u = vec![[0.0f32; 2]; controls.len()];
        std::array::from_fn(|l| {
            for (dst, src) in s.iter_mut().zip(states) {
                *dst = std::array::from_fn(|i| src[i][l]);
            }
            for (dst, src) in u.iter_mut().zip(controls) {
                *dst = [src[0][l], src[1][l]];
            }
            self.rollout_cost(&s, &u)
        })
    }
}

/// Per-lane running sums of C_crash over crashed steps, with AutoRally's sticky crash flag,
/// plus any per-step extra cost. `step(t)` gives the lanes' (hit mask, extra cost) at step t.
#[inline(always)]
fn crash_sum_lanes(n: usize, coeff: f32, sticky: bool, mut step: impl FnMut(usize) -> (f32x8, f32x8)) -> Lanes {
    let keep = if sticky { f32x8::splat(f32::from_bits(u32::MAX)) } else { f32x8::ZERO };
    let mut crashed = f32x8::ZERO;
    let mut total = f32x8::ZERO;
    let coeff = f32x8::splat(coeff);
    for t in 0..n {
        let (hit, extra) = step(t);
        crashed = hit | (keep & crashed);
        total += extra + (crashed & coeff);
    }
    total.to_array()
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

    #[inline]
    fn rollout_cost_lanes(&self, states: &[[Lanes; 7]], _: &[[Lanes; 2]]) -> Lanes {
        let desired = f32x8::splat(self.desired);
        let mut sum = f32x8::ZERO;
        for s in states {
            let e = desired - f32x8::from(s[VX]);
            sum += e * e;
        }
        (f32x8::splat(self.coeff) * sum).to_array()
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

    #[inline]
    fn rollout_cost_lanes(&self, states: &[[Lanes; 7]], _: &[[Lanes; 2]]) -> Lanes {
        let [a, b, c] = self.projection.rows.map(|r| r.map(f32x8::splat));
        let (w, h) = (f32x8::splat(self.projection.width), f32x8::splat(self.projection.height));
        let data = self.costmap.data();
        let stride = self.costmap.width();
        let (eps, one, zero) = (f32x8::splat(1e-6), f32x8::ONE, f32x8::ZERO);
        let outside = f32x8::splat(self.outside_cost);
        crash_sum_lanes(states.len(), self.coeff, self.sticky, |t| {
            let (x, y) = (f32x8::from(states[t][X]), f32x8::from(states[t][Y]));
            // `ground_pixel` for eight points: lanes out of view are masked, not branched on.
            let z = c[0] * x + c[1] * y + c[3];
            let front = z.simd_gt(eps);
            let inv = one / front.select(z, one);
            let u = (a[0] * x + a[1] * y + a[3]) * inv;
            let v = (b[0] * x + b[1] * y + b[3]) * inv;
            let inside = front & u.simd_ge(zero) & v.simd_ge(zero) & u.simd_lt(w) & v.simd_lt(h);
            let mask = inside.to_bitmask();
            let (ua, va) = (u.to_array(), v.to_array());
            // The gather itself is scalar: eight loads.
            let values: [f32; LANES] = std::array::from_fn(|l| {
                if mask & (1 << l) != 0 {
                    data[va[l] as usize * stride + ua[l] as usize]
                } else {
                    0.0
                }
            });
            let hit = inside & f32x8::from(values).simd_ge(f32x8::splat(self.threshold));
            (hit, inside.select(zero, outside))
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

    #[inline]
    fn rollout_cost_lanes(&self, states: &[[Lanes; 7]], _: &[[Lanes; 2]]) -> Lanes {
        crash_sum_lanes(states.len(), self.coeff, self.sticky, |t| {
            // Bilinear lookups stay scalar; the sums are vectorised.
            let v = f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| self.map.value(states[t][X][l], states[t][Y][l])));
            (v.simd_ge(f32x8::splat(self.threshold)), f32x8::splat(self.track_coeff) * v)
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

    /// Random-ish rollouts in both layouts.
    #[allow(clippy::needless_range_loop)]
    fn rollouts(t: usize) -> (Vec<[Lanes; 7]>, Vec<Vec<State>>) {
        let mut lanes = vec![[[0.0f32; LANES]; 7]; t];
        for (i, s) in lanes.iter_mut().enumerate() {
            for l in 0..LANES {
                let k = (i * LANES + l) as f32;
                s[X][l] = -1.0 + 0.05 * i as f32 + 0.3 * l as f32;
                s[Y][l] = (0.37 * k).sin() * 2.0;
                s[VX][l] = 3.0 + (0.11 * k).cos();
            }
        }
        let aos = (0..LANES).map(|l| lanes.iter().map(|s| std::array::from_fn(|c| s[c][l])).collect()).collect();
        (lanes, aos)
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn lane_costs_equal_scalar_costs() {
        let cam = Camera::autorally(160, 128).unwrap();
        let data: Vec<f32> = (0..128 * 160).map(|i| ((i * 7919) % 3 == 0) as u8 as f32).collect();
        let map_data: Vec<f32> = (0..100).map(|i| (i % 7) as f32 * 0.3).collect();
        let world = WorldMap::new(map_data, 10, 10, [-2.0, -3.0], 0.5).unwrap();
        let terms: Vec<Box<dyn CostTerm + '_>> = vec![
            Box::new(SpeedCost { coeff: 1.8, desired: 5.0 }),
            Box::new(ImageCrashCost {
                costmap: ImageCostmap::new(&data, 160, 128).unwrap(),
                projection: cam.projection(0.03),
                coeff: 0.9,
                threshold: 0.5,
                outside_cost: 0.25,
                sticky: true,
            }),
            Box::new(WorldMapCost { map: &world, track_coeff: 0.5, coeff: 0.9, threshold: 1.0, sticky: false }),
        ];
        let (lanes, aos) = rollouts(60);
        let controls = vec![[[0.0f32; LANES]; 2]; 60];
        for term in &terms {
            let got = term.rollout_cost_lanes(&lanes, &controls);
            for l in 0..LANES {
                let want = term.rollout_cost(&aos[l], &[[0.0; 2]; 60]);
                assert!((got[l] - want).abs() <= 1e-5 * want.abs().max(1.0), "lane {l}: {} vs {want}", got[l]);
            }
        }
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
